"""Every text and Markdown rendering of results: run tables, sweeps, calibrations, the reproduce report, response
surfaces, the clump, the effect catalogue, comparisons and diagnoses. Functions take results' JSON forms (dicts)
and return text; nothing here computes a number that is not in the result."""
from __future__ import annotations

import math
from pathlib import Path

from calibration.bean_bean import FACTORS
from calibration.diagnosis.diagnose import CLEARLY_BETTER_CHI2
from calibration.paper import paper_data


def format_run_table(summary: dict) -> str:
    """The repeats of one rig: a row per seed, then mean and sd."""
    names = list(summary["observables"])
    lines = [f"{summary['rig']} test, {len(summary['seeds'])} repeats (beancal {summary['version']})"]
    setup = {k: v for k, v in summary["setup"].items() if k != "bean"}
    lines.append("setup:  " + ", ".join(f"{k}={v}" for k, v in setup.items()))
    lines.append("params: " + ", ".join(f"{k}={v:g}" for k, v in summary["params"].items()))
    header = f"{'seed':>6}  " + "  ".join(f"{n:>16}" for n in names)
    lines += [header, "-" * len(header)]
    for i, seed in enumerate(summary["seeds"]):
        cells = []
        for n in names:
            v = summary["observables"][n]["values"][i]
            cells.append(f"{v:16.4f}" if v is not None else f"{'failed':>16}")
        lines.append(f"{seed:>6}  " + "  ".join(cells))
    lines.append("-" * len(header))
    for stat in ("mean", "std"):
        cells = []
        for n in names:
            v = summary["observables"][n][stat]
            cells.append(f"{v:16.4f}" if v is not None else f"{'-':>16}")
        lines.append(f"{stat:>6}  " + "  ".join(cells))
    for f in summary["failures"]:
        lines.append(f"seed {f['seed']} failed: {f['reason']}")
    for seed, phases in zip(summary["seeds"], summary.get("phases", [])):
        if phases:
            lines.append(f"seed {seed} phases (simulated / wall s): " + ", ".join(
                f"{name} {p['simulated_s']:.2f} / {p['wall_s']:.1f}" for name, p in phases.items()))
    return "\n".join(lines)


def format_sweep(summary: dict, observables) -> str:
    """A sweep's per-point summary: a row per point, mean ± sd of each observable."""
    lines = [f"{summary['rig']} sweep: {summary['runs']} runs ({summary['computed']} computed, "
             f"{summary['cached']} from cache, {summary['failed']} failed) -> {summary['out']}"]
    keys = list(summary["points"][0]["values"]) if summary["points"] else []
    header = "  ".join([f"{k:>26}" for k in keys] + [f"{'ok/failed':>9}"] + [f"{n + ' mean ± sd':>30}" for n in observables])
    lines += [header, "-" * len(header)]
    for p in summary["points"]:
        cells = [f"{p['values'][k]:>26.6g}" for k in keys] + [f"{p['ok']:>4}/{p['failed']:<4}"]
        for n in observables:
            m, s = p[n]["mean"], p[n]["std"]
            cells.append(f"{m:>19.4f} ± {s:<8.4f}" if m is not None and s is not None
                         else f"{(f'{m:.4f}' if m is not None else '-'):>30}")
        lines.append("  ".join(cells))
    for reason, count in summary["failure_reasons"].items():
        lines.append(f"failed x{count}: {reason}")
    return "\n".join(lines)


def format_steel(result: dict, out) -> str:
    """The bean-steel calibration: a row per step, with the paper's value and error beside ours."""
    lines = [f"bean-steel single-factor calibration ({result['experiment']}, beancal {result['version']})", ""]
    head = (f"{'parameter':28} {'range':>11} {'fitted curve (R²)':>44} {'value':>7} {'verification':>18} "
            f"{'error':>6}   {'paper: value / error':>20}")
    lines += [head, "-" * len(head)]
    for s in result["steps"]:
        a, b, c = s["curve"]
        curve = f"{a:.4g}x² {b:+.4g}x {c:+.4g} ({s['r2']:.4f})"
        value = f"{s['value']:.4f}" if s["value"] is not None else "  -   "
        ver = f"{s['verification_mean']:.2f} ± {s['verification_std']:.2f}"
        paper = f"{s['paper']['value']:g} / {100 * s['paper']['relative_error']:.1f} %"
        lines.append(f"{s['param']:28} {s['range'][0]:>5g}-{s['range'][1]:<5g} {curve:>44} {value:>7} {ver:>18} "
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


def format_waves(r: dict, out) -> str:
    """A waves calibration: each wave's runs and the share of the box left, the set, what the angle pins, the
    point and its verification."""
    v, st = r["verification"], r["set"]
    lines = [f"bean-bean calibration by history matching ({r['preset']} preset, {r['setup']['n_seeds']} beans; bench "
             f"{r['measured_deg']:g} deg, its mean's sd taken as {st['bench_sd_deg']:.2f} deg; cutoff I > {st['cutoff']:g})",
             "", f"  {'wave':>4} {'heaps':>6} {'failed':>6} {'box left':>9} {'emulator sd':>12} {'run sd':>7}"]
    for i, w in enumerate(r["waves"]):
        lines.append(f"  {i + 1:>4} {w['runs']:>6} {w['failed']:>6} {w['fraction']:>8.1%} {w['emulator_sd_max']:>9.2f} deg "
                     f"{w['run_sd']:>5.2f} deg")
    lines.append(f"stopped: {r['stop_reason']}")
    if len(r.get("targets", [])) > 1:
        lines.append("matched jointly (a point must reproduce every one):")
        tests = v.get("tests", {})
        for t in r["targets"]:
            se = "" if t["se"] is None else f" ± {t['se']:.3g} (se, {t['repeats']} replicates)"
            at = tests.get(t["name"])
            check = "" if not at or "mean" not in at else (f"; at the point {at['mean']:.3g} (95 % CI {at['ci95'][0]:.3g}-"
                                                          f"{at['ci95'][1]:.3g}, n {at['n']})")
            lines.append(f"  {t['name']}: measured {t['measured']:.4g}{se}, {t['runs_per_point']} run(s) a point{check}")
    for name, check in r.get("emulator_check", {}).items():
        gp, quad = check["gp"], check["quadratic"]
        if gp["rmse"] is not None:
            q = "cannot be fitted (too few points)" if quad["rmse"] is None else \
                f"a quadratic {quad['rmse']:.3g} ({quad['coverage']:.0%})"
            lines.append(f"emulator check, {name}, each design point left out: GP rmse {gp['rmse']:.3g} "
                         f"({gp['coverage']:.0%} within 2 sd), {q}")
    lines.append(f"not ruled out: {st['fraction']:.1%} of the box; ranges " + ", ".join(
        f"{k.split('.')[1].replace('_', ' ')} {lo:.3g}-{hi:.3g}" for k, (lo, hi) in st["ranges"].items()))
    lines += [f"  {t}" for t in r["identifiability"]["text"]]
    p = r["params"]
    lines.append(f"point ({r['point_rule']}): ({p[FACTORS[0]]:.3f}, {p[FACTORS[1]]:.3f}, {p[FACTORS[2]]:.4f}) -> "
                 f"verification {v['mean']:.2f} ± {v['sd']:.2f} deg (n {v['n']}, 95 % CI {v['ci95'][0]:.2f}-"
                 f"{v['ci95'][1]:.2f}), error {100 * v['relative_error']:.1f} %")
    lines += [f"note: {n}" for n in r["notes"]]
    lines.append(f"{r['runs']} {'heaps' if len(r.get('targets', [])) <= 1 else 'runs'} in {r['wall_s'] / 60:.1f} min; plausible points: {st['points_csv']}; "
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
    """Warnings, the paper check and the figures: the end of every reproduce report."""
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
             "", f"{'quantity':62} {'paper':>10} {'ours':>10} {'difference':>11}", "-" * 96]
    for r in result["side_by_side"]:
        d = r["difference"]
        dtxt = "-" if d is None else (f"{100 * d:+.1f} %" if r["difference_kind"] == "relative" else f"{d:+.4g}")
        lines.append(f"{r['quantity'][:62]:62} {_fmt(r['paper']):>10} {_fmt(r['ours']):>10} {dtxt:>11}")
    flags = [c for c in result["paper_check"] if not c["agrees"]]
    lines += ["", f"paper check: {len(flags)} of {len(result['paper_check'])} of the paper's derived numbers disagree "
              "with its own inputs (see the report)"]
    return "\n".join(lines)





def compare_text(out: dict) -> str:
    """A ModelCheck's JSON form as a table per condition, RMS errors and sentences; with an effect, before/after."""
    lines = [f"compare: {out['measurements']} ({len(out['conditions'])} conditions, {out['repeats']} simulated seeds each)",
             f"{'condition':44} {'observable':>16} {'measured (95% CI)':>26} {'simulated (95% CI)':>26} {'z':>7} {'I>3':>4}"]
    for r in out["conditions"]:
        m = f"{r['measured_mean']:.3g} ({r['measured_ci95'][0]:.3g}-{r['measured_ci95'][1]:.3g})"
        s = f"{r['simulated_mean']:.3g} ({r['simulated_ci95'][0]:.3g}-{r['simulated_ci95'][1]:.3g})"
        lines.append(f"{r['label'][:44]:44} {r['observable']:>16} {m:>26} {s:>26} {r['standardised_residual']:>7.2f} "
                     f"{'yes' if r['implausible'] else '':>4}")
    for g in out["per_rig"]:
        lines.append(f"{g['rig']} {g['observable']}: RMS relative error {100 * g['rms_relative_error']:.1f} %")
    lines.append(f"overall RMS relative error {100 * out['rms_relative_error']:.1f} %")
    lines += ["", *out["sentences"]]
    if "error_before_after" in out:
        t = out["error_before_after"]
        lines.append(f"\nwith {out['with_effect']['effect']} ({out['with_effect']['how']}): overall RMS relative error "
                     f"{_pct(t['overall_before'])} -> {_pct(t['overall_after'])}")
        for r in t["per_rig"]:
            lines.append(f"  {r['rig']} {r['observable']}: {_pct(r['rms_relative_error_before'])} -> "
                         f"{_pct(r['rms_relative_error_after'])}, implausible {r['implausible_before']} -> {r['implausible_after']}")
    lines += [f"note: {n}" for n in out.get("notes", [])]
    return "\n".join(lines)


def _pct(fraction) -> str:
    """A relative error as a percentage; "n/a" where there is none (every run failed: see the notes)."""
    return f"{100 * fraction:.1f} %" if fraction is not None and math.isfinite(fraction) else "n/a"


def compare_markdown(out: dict) -> str:
    lines = ["# Model vs measurements", "", f"Measurements: `{out['measurements']}`; beancal {out['version']}.", "",
             "## Where the model fails", ""] + [f"- {s}" for s in out["sentences"]] + [
             "", "## Per condition", "", "| condition | observable | measured (95 % CI) | simulated (95 % CI) | z | implausible |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in out["conditions"]:
        lines.append(f"| {r['label']} | {r['observable']} | {r['measured_mean']:.4g} ({r['measured_ci95'][0]:.4g}–{r['measured_ci95'][1]:.4g}) "
                     f"| {r['simulated_mean']:.4g} ({r['simulated_ci95'][0]:.4g}–{r['simulated_ci95'][1]:.4g}) "
                     f"| {r['standardised_residual']:.2f} | {'yes' if r['implausible'] else ''} |")
    lines += ["", f"Overall RMS relative error: {_pct(out['rms_relative_error'])}."]
    lines += [f"Note: {n}" for n in out.get("notes", [])]
    if "error_before_after" in out:
        t = out["error_before_after"]
        lines += ["", f"## With {out['with_effect']['effect']} ({out['with_effect']['how']})", "",
                  "| rig | observable | RMS rel. error before | after | implausible before | after |", "| --- | --- | --- | --- | --- | --- |"]
        for r in t["per_rig"]:
            lines.append(f"| {r['rig']} | {r['observable']} | {_pct(r['rms_relative_error_before'])} | "
                         f"{_pct(r['rms_relative_error_after'])} | {r['implausible_before']} | {r['implausible_after']} |")
        lines.append(f"| overall | | {_pct(t['overall_before'])} | {_pct(t['overall_after'])} | | |")
    lines += ["", *[f"![]({Path(f).name})" for f in out.get("figures", [])]]
    return "\n".join(lines) + "\n"


def diagnose_text(result: dict) -> str:
    """A DiagnosisReport's JSON form: the verdict, where the base model fails, the ranking, what to do next."""
    lines = [f"verdict: {result['verdict']}" + (f" -- {result['best']}" if result["best"] else ""), ""]
    lines += ["where the base model fails:"] + [f"  {s}" for s in result["where_it_fails"] or ["nowhere beyond the scatter"]]
    b = result["base"]
    lines += ["", f"base model recalibrated: chi2 {b['chi2']:.1f} on {b['dof']} dof (p = {b['p_value']:.3g}), "
                  f"held-out error {100 * b['heldout_error']:.1f} %, beyond noise {100 * b['heldout_misfit']:.1f} %", "",
              "held-out error: leave one condition out, predict it; beyond noise: the part the measured means' and",
              "the emulators' uncertainty do not account for (what a model answers for); reduction: of that part.", "",
              f"{'candidate':32} {'held-out error':>15} {'beyond noise':>13} {'reduction':>10} {'delta BIC':>10} "
              f"{'p':>10}"]
    for r in result["ranking"]:
        lines.append(f"{r['effect']:32} {100 * r['heldout_error']:>14.1f}% {100 * r['heldout_misfit']:>12.1f}% "
                     f"{100 * r['reduction']:>9.0f}% {r['delta_bic']:>10.1f} {r['p_value']:>10.2g}")
    if result["verdict"] == "effect":
        from beans.effects import REGISTRY
        cls = REGISTRY.get(result["best"])
        # the named effect's row: a candidate with a lower chi2 that failed the held-out guard can rank above it
        top = next(r for r in result["ranking"] if r["effect"] == result["best"])
        lines += ["", f"{result['best']}: {cls.summary}", "  calibrated: " + ", ".join(
            f"{k} = {v:.4g}" for k, v in top["params"].items() if k.startswith("effects.") or k in result["settings"]["calibrated"]),
                  f"  {cls.explanation}", f"  reference: {cls.reference}"]
        if len(b.get("heldout_error_by_rig", {})) > 1:
            after = top["heldout_error_by_rig"]
            lines += ["  held-out error by rig, base model -> with it: " + ", ".join(
                f"{rig} {100 * e:.1f} % -> {100 * after[rig]:.1f} %" for rig, e in b["heldout_error_by_rig"].items())]
        if cls.look_alikes:
            lines += [f"  rule out first: {cls.look_alikes}"]
    if result.get("power"):
        lines += ["", "what these data would have detected (80 % of the time at the verdict's p < "
                      f"{result['settings'].get('p_threshold', 0.01):.2g}), the smallest strength:"]
        lines += [f"  {_detection_text(entry)}" for entry in result["power"]]
        lines += ["  (a wider range of the condition, e.g. drop heights to 1000 mm, also sharpens the test: an effect",
                  "  that grows with speed or distance shows most at the ends)"]
    if result.get("ambiguous_between"):
        lines += ["", "candidates that fit about equally: " + ", ".join(result["ambiguous_between"]),
                  "measure next where they disagree most:"]
        a, b = result["ambiguous_between"][:2]
        recommended = result.get("recommendation", [])
        for r in recommended:
            unit = r["observable"].rsplit("_", 1)[-1]
            apart = f"{r['relative_difference'] * 100:.0f} % apart"
            if r.get("separation_se") is not None:
                apart += f"; {r['separation_se']:.1f} standard errors of a mean of your replicates"
            if r.get("separation_after_refit_se") is not None:
                apart += f", {r['separation_after_refit_se']:.1f} once both models are refitted to it"
            lines.append(f"  {r['condition']}: {r['observable']} {r[a]:.4g} {unit} with {a}, {r[b]:.4g} with {b} "
                         f"({apart})")
        best = max((r["separation_after_refit_se"] for r in recommended
                    if r.get("separation_after_refit_se") is not None), default=None)
        if best is not None and best ** 2 < CLEARLY_BETTER_CHI2:
            lines += [f"  no single condition in the spans separates them by fit once both are refitted (the best by "
                      f"{best:.1f} se, a chi-square gap of {best ** 2:.1f} where {CLEARLY_BETTER_CHI2:g} names one); "
                      "these are ranked by how far apart the two predict them before refitting, which the held-out "
                      "check tests"]
    return "\n".join(lines)


def _detection_text(entry: dict) -> str:
    """One candidate's detection limit in words (diagnose.detection_limits)."""
    name, unit = entry["strength"].split(".")[-1], entry["unit"]
    low, high = entry["range"]
    if entry["detectable"] is None:
        return f"{entry['effect']}: {entry.get('note', 'not testable here')}"

    def at(v):
        return f"not even at {high:g} {unit} (the top of its range)" if v is None else f"{name} >= {v:.3g} {unit}"
    limits = entry["detectable"]
    text = (f"{entry['effect']}: {at(limits['1x replicates'])}; with 2x the replicates {at(limits['2x replicates'])},"
            f" 4x {at(limits['4x replicates'])} (range {low:g}-{high:g} {unit})")
    if entry.get("emulator_limited"):
        text += "; the emulators' uncertainty limits this: raise --max-repeats"
    return text


def diagnose_markdown(result: dict) -> str:
    text = diagnose_text(result)
    figs = "".join(f"\n![]({Path(f).name})\n" for f in result.get("figures", []))
    return "# Diagnosis\n\n```\n" + text + "\n```\n" + figs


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


def format_bean_model(report: dict) -> str:
    """The clump fit's quality and both masses (``beancal bean``)."""
    b = report["bean"]
    out = []
    q, m = report["clump_fit"], report["mass"]
    out.append(f"{q['n_spheres']}-sphere clump for a {b['length_mm']} x {b['width_mm']} x {b['thickness_mm']} mm bean")
    out.append(f"  volume error            {q['volume_error_pct']:+.2f} %  ({q['clump_volume_mm3']:.1f} vs "
               f"{q['mesh_volume_mm3']:.1f} mm^3)")
    out.append("  principal inertia errors " + ", ".join(f"{e:+.2f} %" for e in q["inertia_errors_pct"]))
    out.append(f"  max surface deviation   {q['max_surface_deviation_mm']:.3f} mm")
    out.append(f"  rolling radius R        {q['rolling_radius_mm']:.3f} mm (rolling friction length = mu_r * R)")
    out.append(f"  mass from density       {m['mass_from_density_g']:.4f} g "
               f"({m['density_vs_weighed_pct']:+.1f} % of the weighed mass)")
    out.append(f"  mass from 1000-seed wt  {m['mass_from_thousand_seed_weight_g']:.4f} g")
    out.append(f"  mass used               {m['mass_used_g']:.4f} g ({m['mass_used']})")
    if "figure" in report:
        out.append(f"  figure                  {report['figure']}")
    return "\n".join(out)


def format_effects(catalogue: list[dict]) -> str:
    """The effect catalogue: each effect's parameters with bounds and units, its physics and a reference."""
    lines = []
    for e in catalogue:
        lines.append(f"{e['name']}: {e['summary']}")
        for key, p in e["parameters"].items():
            lines.append(f"    {p['key']:52s} [{p['low']:g}, {p['high']:g}] {p['unit']}, default {p['default']:g}: {p['help']}")
        lines.append(f"  {e['explanation']}")
        lines.append(f"  reference: {e['reference']}\n")
    return "\n".join(lines)
