"""Text and Markdown renderings of the paper's method: bean-steel and bean-bean calibrations, the response
surface fit (``rsm fit``), and the reproduce report and its summary.

Functions take results' JSON forms (dicts) and return text; nothing here computes a number that is not in the
result."""
from __future__ import annotations

import math
from pathlib import Path

from calibration.data.paper import paper_data
from calibration.paper.bean import FACTORS
from calibration.waves.render import format_waves


def format_steel(result: dict, out) -> str:
    """The bean-steel calibration: a row per step, with the paper's value and error beside ours."""
    lines = [f"bean-steel single-factor calibration ({result['experiment']}, beancal {result['version']})", ""]
    head = (f"{'parameter':28} {'range':>11} {'fitted curve (R²)':>44} {'value':>7} {'verification (95 % CI)':>28} "
            f"{'error':>6}   {'paper: value / error':>20}")
    lines += [head, "-" * len(head)]
    for s in result["steps"]:
        a, b, c = s["curve"]
        curve = f"{a:.4g}x² {b:+.4g}x {c:+.4g} ({s['r2']:.4f})"
        value = f"{s['value']:.4f}" if s["value"] is not None else "  -   "
        v = s.get("verification") or {}
        ci = v.get("ci95")
        ver = (f"{s['verification_mean']:.2f} ({ci[0]:.2f}-{ci[1]:.2f}, n {v['n']})" if ci
               else f"{s['verification_mean']:.2f} ± {s['verification_std']:.2f}")
        paper = f"{s['paper']['value']:g} / {100 * s['paper']['relative_error']:.1f} %"
        lines.append(f"{s['param']:28} {s['range'][0]:>5g}-{s['range'][1]:<5g} {curve:>44} {value:>7} {ver:>28} "
                     f"{100 * s['relative_error']:>5.1f}%   {paper:>20}")
        lines.append(f"{'':28} measured {s['observable']} = {s['measured']:g}")
        if s["status"] != "ok":
            lines.append(f"{'':28} NOT CALIBRATED ({s['status']}): {s['message']}; used {s['value_used']:.4g}")
    lines += ["", f"result: {out / 'steel-calibration.json'}; curves: {', '.join(result['figures'])}"]
    return "\n".join(lines)

def format_bean(r: dict, out) -> str:
    """The bean-bean calibration: the ascent, both surfaces, both verified optima, the notes."""
    lines = [f"bean-bean calibration ({r['preset']} preset, {r['setup']['n_seeds']} beans; bench {r['measured_deg']:g} deg)",
             "", "steepest ascent:", f"  {'step':>4} {'restitution':>11} {'static':>7} {'rolling':>8} {'angle deg':>10} {'delta %':>8}"]
    for a in r["ascent"]:
        p = a["params"]
        lines.append(f"  {a['step']:>4} {p[FACTORS[0]]:>11.3f} {p[FACTORS[1]]:>7.3f} {p[FACTORS[2]]:>8.4f} "
                     f"{a['angle_deg']:>10.2f} {a['delta_pct']:>8.2f}" + ("  <- best" if a["step"] == r["best_step"] else ""))
    for name, f in r["fits"].items():
        lines.append(f"{name} = {f['equation']}  (R² {f['anova']['r2']:.4f})")
    for which, v in r["verification"].items():
        p = v["params"]
        lines.append(f"{which.replace('_', ' ')} optimum: ({p[FACTORS[0]]:.3f}, {p[FACTORS[1]]:.3f}, {p[FACTORS[2]]:.4f}) "
                     f"-> verification {v['mean_deg']:.2f} ± {v['std_deg']:.2f} deg, error {100 * v['relative_error']:.1f} %")
    lines += [f"note: {n}" for n in r["notes"]]
    bb = paper_data()["reference"]["bean_bean"]
    lines.append(f"paper: ({bb['restitution']:g}, {bb['static_friction']:g}, {bb['rolling_friction']:g}) -> "
                 f"{bb['simulated_repose_deg']:g} deg, {100 * bb['relative_error']:.2f} %; "
                 f"result: {out / 'bean-calibration.json'}")
    return "\n".join(lines)

def target_set_sentence(oa: dict, measured_deg: float) -> str:
    """What the angle surface's target set says about uniqueness: no, one or many grid points."""
    n, tol = oa["target_set_size"], oa["tolerance_deg"]
    if n == 0:
        return (f"The angle surface does not reach the bench angle ({measured_deg:g} deg) within ±{tol} deg anywhere "
                f"in the design box (25³ grid points); the point reported is its closest approach, "
                f"{oa['value']:.2f} deg.")
    where = f"within ±{tol} deg on {n} of 25³ grid points in the design box"
    if n == 1:
        return f"The angle surface reaches the bench angle {where}: a single combination."
    return (f"The angle surface reaches the bench angle {where}: the calibration is not unique; "
            "the point reported is the member nearest the design centre.")

def _fmt(v, digits=4):
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else f"{v:.{digits}g}"
    return str(v)

def markdown_report(result: dict) -> str:
    steel, bean = result["steel"], result["bean"]
    lines = [f"# beancal reproduce ({result['preset']} preset), beancal {result['version']}", "",
             f"Experiment: {result['experiment']}. Repose rig: {bean['setup']['n_seeds']} beans, tube "
             f"{bean['setup']['cylinder_diameter_mm']:g} mm, lift {bean['setup']['lift_speed_mm_s']:g} mm/s. "
             f"Wall time {result['wall_s'] / 60:.1f} min, {result['jobs']} job(s).", "",
             "## Side by side", "", "| quantity | paper | ours | difference |", "| --- | ---: | ---: | ---: |"]
    for r in result["side_by_side"]:
        d = r["difference"]
        dtxt = "-" if d is None else (f"{100 * d:+.1f} %" if r["difference_kind"] == "relative" else f"{d:+.4g}")
        unit = f" {r['unit']}" if r["unit"] else ""
        lines.append(f"| {r['quantity']} | {_fmt(r['paper'])}{unit} | {_fmt(r['ours'])}{unit} | {dtxt} |")
    lines += ["", "## Calibrated parameters", "", "| key | value |", "| --- | ---: |"]
    lines += [f"| `{k}` | {v:.4f} |" for k, v in result["params"].items()]
    if bean.get("method") == "waves":
        lines += ["", "## Bean-bean set (history matching in waves)", "", "```",
                  format_waves(bean, Path(result["out"])), "```"]
        return _markdown_tail(lines, result, steel, bean)
    lines += ["", "## Bean-bean response surfaces", ""]
    for name, f in bean["fits"].items():
        a = f["anova"]
        lof = a["anova"].get("lack_of_fit", {})
        lines.append(f"- **{name}** = {f['equation']}  (R² {a['r2']:.4f}, adj. {a['r2_adj']:.4f}, pred. "
                     f"{a['r2_pred']:.4f}; lack of fit p {_fmt(lof.get('p'))})")
    oa = bean["optimum_angle_surface"]
    lines += ["", target_set_sentence(oa, bean["measured_deg"])]
    return _markdown_tail(lines, result, steel, bean)

def _markdown_tail(lines: list, result: dict, steel: dict, bean: dict) -> str:
    """The full-scale check of the paper's bean-bean values (when run), warnings, the paper check and the
    figures: the end of every reproduce report."""
    check = result.get("bean_bean_check")
    if check:
        ci = check["ci95"]
        lines += ["", "## The paper's bean-bean values at full scale", "",
                  "| heaps | beans a heap | mean deg | sd deg | 95 % CI deg | bench deg | error | the paper's EDEM deg |",
                  "| ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: |",
                  f"| {check['n']} | {check['n_seeds']} | {check['mean']:.2f} | {_fmt(check['sd'], 3)} | "
                  f"{'-' if ci is None else f'{ci[0]:.2f}-{ci[1]:.2f}'} | {check['bench']:g} | "
                  f"{100 * check['relative_error']:.1f} % | {check['edem_deg']:g} |", "", check["sentence"] + "."]
    if bean["notes"] or any(s["status"] != "ok" for s in steel["steps"]):
        lines += ["", "## Warnings", ""]
        lines += [f"- {s['param']}: {s['message']}" for s in steel["steps"] if s["status"] != "ok"]
        lines += [f"- {n}" for n in bean["notes"]]
    if bean["failures"]:
        lines += [f"- {len(bean['failures'])} repose runs failed, e.g. {bean['failures'][0]['reason']}"]
    lines += ["", "## Paper check", "", "The paper's own derived numbers recomputed from its own inputs:", "",
              "| check | stated | recomputed | agrees | note |", "| --- | --- | --- | --- | --- |"]
    for c in result["paper_check"]:
        lines.append(f"| {c['what']} | {c['stated']} | {c['recomputed']} | {'yes' if c['agrees'] else '**no**'} | "
                     f"{c['note']} |")
    lines += ["", "## Figures", ""] + [f"![{Path(p).stem}]({Path(p).relative_to(result['out'])})" for p in result["figures"]]
    return "\n".join(lines) + "\n"

def format_summary(result: dict) -> str:
    lines = [f"beancal reproduce ({result['preset']}): {result['wall_s'] / 60:.1f} min; report {result['out']}/report.md",
             "", f"{'quantity':70} {'paper':>10} {'ours':>10} {'difference':>11}", "-" * 104]
    for r in result["side_by_side"]:
        d = r["difference"]
        dtxt = "-" if d is None else (f"{100 * d:+.1f} %" if r["difference_kind"] == "relative" else f"{d:+.4g}")
        lines.append(f"{r['quantity'][:70]:70} {_fmt(r['paper']):>10} {_fmt(r['ours']):>10} {dtxt:>11}")
    if result.get("bean_bean_check"):
        lines += ["", "bean-bean check: " + result["bean_bean_check"]["sentence"]]
    flags = [c for c in result["paper_check"] if not c["agrees"]]
    lines += ["", f"paper check: {len(flags)} of {len(result['paper_check'])} of the paper's derived numbers disagree "
              "with its own inputs (see the report)"]
    return "\n".join(lines)

def format_fit(fit) -> str:
    """An RsmFit: the equation in natural and coded units and the ANOVA table."""
    result = fit.to_dict()
    lines = [f"quadratic response surface of {result['response']} on "
             + ", ".join(f"{k} = {v}" for k, v in result["factors"].items()) + f" ({result['runs']} runs)",
             f"natural units: {result['response']} = {result['equation']}",
             "coded units (" + ", ".join(f"{k}: {c:.4g} ± {s:.4g}" for k, c, s in zip(
                 result["factors"], result["coding"]["center"], result["coding"]["step"])) + "):",
             "  " + ", ".join(f"{t} {v:.4f}" for t, v in result["coefficients_coded"].items()), "",
             fit.anova.format()]
    if "plots" in result:
        lines.append("plots: " + ", ".join(result["plots"]))
    return "\n".join(lines)
