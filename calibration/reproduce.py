"""`beancal reproduce`: the paper's whole method end to end on one experiment, and its report.

steel calibration (drop, slide, roll; single factor) -> bean-bean calibration (repose: steepest ascent, CCD,
quadratic surfaces, optimum, verification) -> a report folder: result JSON, CSV of every run, PNG figures and a
Markdown report with the side-by-side table (paper / ours / difference) and the paper check.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from calibration.bean_bean import FACTORS, PRESETS, calibrate_bean
from calibration.paper import paper_data
from calibration.paper_check import paper_checks
from calibration.sweep import RunCache, write_atomically
from rigs.contract import package_version

# Steel steps per preset: both run the paper's 7 levels x 10 repeats (about a minute with 2 jobs here), so the
# steel answers of "fast" and "paper" are identical and the presets differ only in the repose heaps.
STEEL_PRESETS = {"paper": {}, "fast": {}}


def public_bean_result(result: dict) -> dict:
    return {k: v for k, v in result.items() if not k.startswith("_")}


def ascent_figure(result: dict, path) -> Path:
    from calibration.figures import plt, save_atomically
    ref = _paper_table2()
    fig, ax = plt.subplots(figsize=(8.4, 3.8))
    steps = [a["step"] for a in result["ascent"]]
    for a in result["ascent"]:
        ax.plot([a["step"]] * len(a["angles_deg"]), a["angles_deg"], "o", ms=3, color="tab:blue", alpha=0.5)
    means = [a["angle_deg"] for a in result["ascent"]]
    ax.plot(steps, means, "s-", color="tab:blue", label="ours (mean of repeats)")
    # The CCD's replicated centre (the best step) is the run-to-run scatter: drawn at that step, and as a 95 %
    # bar on every step's mean, so that one reads which steps differ by more than the noise.
    centre = [r["angle_deg"] for r in result.get("ccd", {}).get("runs", [])
              if r["angle_deg"] is not None and not any(r["coded"])]
    if len(centre) >= 2:
        sd = float(np.std(centre, ddof=1))
        reps = [max(1, len(a["angles_deg"])) for a in result["ascent"]]
        ax.errorbar(steps, means, yerr=[1.96 * sd / np.sqrt(n) for n in reps], fmt="none", ecolor="tab:blue",
                    capsize=3, lw=1, label=f"95 % of the mean (CCD centre-point sd {sd:.2f} deg)")
        ax.plot([result["best_step"]] * len(centre), centre, "x", ms=5, color="tab:red",
                label=f"CCD centre runs ({len(centre)}, at step {result['best_step']})")
    if len(ref) == len(steps):
        ax.plot(steps, [r["angle_deg"] for r in ref], "^--", color="grey", label="paper, Table 2 (EDEM)")
    ax.axhline(result["measured_deg"], color="k", ls="--", lw=1, label=f"bench {result['measured_deg']:g} deg")
    ax.set_xlabel("steepest-ascent step (restitution, static, rolling friction rising)")
    ax.set_ylabel("angle of repose, deg")
    ax.set_title(f"steepest ascent, {result['setup']['n_seeds']} beans", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))   # beside the axes: it hid the data
    return save_atomically(fig, path)


def _paper_table2() -> list[dict]:
    from calibration.paper_check import _table
    t = _table("table2_steepest_ascent.csv", ["run", "A", "B", "C", "angle_deg", "delta_pct"])
    return [{"step": int(r[0]), "angle_deg": r[4], "delta_pct": r[5]} for r in t]


def bean_figures(result: dict, out: Path) -> list[str]:
    from rsm.plots import surface_plots
    paths = [str(ascent_figure(result, out / "ascent.png"))]
    for name, model in result["_models"].items():
        paths += [str(p) for p in surface_plots(model, result["ccd"]["bounds"], out / f"surface-{name}",
                                                 names=["restitution", "static friction", "rolling friction"],
                                                 response=name)]
    return paths


def _target_set_sentence(oa: dict, measured_deg: float) -> str:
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


def side_by_side(steel: dict, bean: dict) -> list[dict]:
    """Rows (quantity, paper, ours, difference) of every number the paper reports that we recompute."""
    ref = paper_data()["reference"]
    rows = []

    def row(what, paper, ours, unit="", rel=True):
        diff = None
        if isinstance(paper, (int, float)) and isinstance(ours, (int, float)) and math.isfinite(ours):
            diff = (ours - paper) / paper if rel and paper else ours - paper
        rows.append({"quantity": what, "paper": paper, "ours": ours, "unit": unit,
                     "difference": diff, "difference_kind": "relative" if rel else "absolute"})

    for s in steel["steps"]:
        short = s["param"].split(".")[1]
        p = ref["bean_steel"][short]
        row(f"bean-steel {short.replace('_', ' ')}", p["value"], s["value"] if s["value"] is not None else s["value_used"])
        row(f"  response curve R² ({s['rig']} test)", p["r2"], s["r2"], rel=False)
        row(f"  verification error vs bench {s['measured']:g}", 100 * p["relative_error"], 100 * s["relative_error"], "%",
            rel=False)
    t2 = _paper_table2()
    for a, p in zip(bean["ascent"], t2):
        row(f"steepest ascent step {a['step']} angle", p["angle_deg"], a["angle_deg"], "deg", rel=False)
    sa = ref["steepest_ascent"]
    row("steepest ascent: best step", sa["best_step"], bean["best_step"], rel=False)
    an = bean["fits"]["delta_pct"]["anova"]
    table5 = paper_data()["paper_claims"]["table5"]
    row("CCD delta model R²", table5["r2"], an["r2"], rel=False)
    # The two sums of squares behind R²: how much the factors move delta, and how much replicated centre points
    # scatter (the pure error; the paper's 1.89 over 8 df is a centre-point sd of 0.49 % in delta, ~0.15 deg).
    row("CCD delta model SS (9 df)", table5["model_ss"], an["anova"]["model"]["ss"], rel=False)
    if "pure_error" in an["anova"]:
        row("CCD delta pure-error SS (centre points)", table5["pure_error_ss"],
            an["anova"]["pure_error"]["ss"], rel=False)
    if "lack_of_fit" in an["anova"]:
        row("CCD delta model lack-of-fit p", table5["lack_of_fit_p"], an["anova"]["lack_of_fit"]["p"], rel=False)
    bb = ref["bean_bean"]
    for key, name in zip(FACTORS, ("restitution", "static_friction", "rolling_friction")):
        row(f"bean-bean {name.replace('_', ' ')} (delta surface, the paper's method)", bb[name],
            bean["verification"]["delta_surface"]["params"][key])
        row(f"bean-bean {name.replace('_', ' ')} (angle surface = 31.28 deg)", bb[name],
            bean["verification"]["angle_surface"]["params"][key])
    for which in ("delta_surface", "angle_surface"):
        v = bean["verification"][which]
        row(f"verification angle ({which.replace('_', ' ')})", bb["simulated_repose_deg"], v["mean_deg"], "deg", rel=False)
        row(f"verification error ({which.replace('_', ' ')})", 100 * bb["relative_error"], 100 * v["relative_error"], "%",
            rel=False)
    return rows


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
    lines += ["", "## Bean-bean response surfaces", ""]
    for name, f in bean["fits"].items():
        a = f["anova"]
        lof = a["anova"].get("lack_of_fit", {})
        lines.append(f"- **{name}** = {f['equation']}  (R² {a['r2']:.4f}, adj. {a['r2_adj']:.4f}, pred. "
                     f"{a['r2_pred']:.4f}; lack of fit p {_fmt(lof.get('p'))})")
    oa = bean["optimum_angle_surface"]
    lines += ["", _target_set_sentence(oa, bean["measured_deg"])]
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


def reproduce(data: dict, *, out: Path, preset: str = "fast", jobs=None, scheduler=None, progress=True,
              experiment_label: str = "embedded paper data (assets/paper.toml)", bean_overrides=None,
              steel_overrides=None, rig_overrides=None) -> dict:
    import time
    from calibration.figures import calibration_curve_figure
    from calibration.single_factor import calibrate_steel
    if preset not in PRESETS:
        raise ValueError(f"--preset = {preset!r}: must be one of {', '.join(PRESETS)}")
    start = time.perf_counter()
    out = Path(out)
    cache = RunCache(out / "cache")
    steel = calibrate_steel(data, cache=cache, out_dir=out, jobs=jobs, scheduler=scheduler, progress=progress,
                            steps_override=steel_overrides or STEEL_PRESETS[preset], rig_overrides=rig_overrides)
    figures = [str(calibration_curve_figure(s, out / f"curve-{s['param']}.png")) for s in steel["steps"]]
    bean = calibrate_bean(data, steel["params"], cache=cache, preset=preset, out_dir=out, jobs=jobs,
                          scheduler=scheduler, progress=progress, overrides=bean_overrides)
    figures += bean_figures(bean, out)
    result = {"preset": preset, "version": package_version(), "experiment": experiment_label, "out": str(out),
              "jobs": jobs, "params": {**steel["params"], **{k: bean["params"][k] for k in FACTORS}},
              "verification": {}, "steel": steel, "bean": public_bean_result(bean), "figures": figures}
    for s in steel["steps"]:
        result["verification"][s["rig"]] = {"observable": s["observable"], "measured": s["measured"],
                                            "simulated": s["verification_mean"], "relative_error": s["relative_error"]}
    chosen = bean["verification"]["angle_surface"] if bean["optimum_angle_surface"]["status"] == "ok" \
        else bean["verification"]["delta_surface"]
    result["verification"]["repose"] = {"observable": "repose_deg", "measured": chosen["measured_deg"],
                                        "simulated": chosen["mean_deg"], "relative_error": chosen["relative_error"]}
    result["side_by_side"] = side_by_side(steel, bean)
    result["paper_check"] = paper_checks()
    result["wall_s"] = time.perf_counter() - start
    write_atomically(out / "reproduce.json", json.dumps(result, indent=2, default=_json_default))
    write_atomically(out / "report.md", markdown_report(result))
    return result


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")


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
