"""Figures of the paper's method: the bean-steel calibration curves (the paper's Fig. 5), the steepest
ascent against the paper's Table 2, and the bean-bean response surfaces."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from calibration.data.paper import paper_table2
from calibration.plotting import plt, save_all, save_atomically
from calibration.stats.rules import Z_95, summarize


def calibration_curve_figure(step: dict, path, sequential: float | None = None) -> Path:
    """Like the paper's Fig. 5: runs as points, the level means, the fitted quadratic, the measurement, the solution
    with its 95 % CI (a horizontal bar) and the verification's mean with its 95 % CI; ``sequential`` marks the paper's
    sequential answer where a later pass moved it."""
    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    ax.plot(step["points"]["x"], step["points"]["y"], "o", ms=2.5, alpha=0.25, color="tab:blue", label="simulated runs")
    ax.scatter(step["level_values"], step["level_means"], s=[10 + min(n, 300) / 4 for n in step["level_runs"]],
               marker="s", color="tab:blue", zorder=3, label="level means (size: runs)")
    lo, hi = min(step["level_values"]), max(step["level_values"])
    grid = np.linspace(lo, hi, 200)
    a, b, c = step["curve"]
    ax.plot(grid, np.polyval(step["curve"], grid), "-", color="tab:orange",
            label=f"fit {a:.4g}x² {b:+.4g}x {c:+.4g} (R² {step['r2']:.4f})")
    ax.axhline(step["measured"], color="k", ls="--", lw=1, label=f"measured {step['measured']:g}")
    used = step["value_used"]
    ok = step["status"] == "ok"
    ci = step.get("ci95")
    if ok and ci and None not in ci:
        ax.errorbar([used], [step["measured"]], xerr=[[max(0.0, used - ci[0])], [max(0.0, ci[1] - used)]], fmt="*", ms=12,
                    color="tab:red", capsize=4, zorder=4,
                    label=f"solution {used:.4g} (95 % CI {ci[0]:.4g}-{ci[1]:.4g})")
    else:
        ax.plot([used], [np.polyval(step["curve"], used)], "*" if ok else "x", ms=12, color="tab:red",
                label=(f"solution {used:.4g}" if ok else f"not calibrated ({step['status']})"))
    v = step.get("verification") or {}
    vci = v.get("ci95")
    yerr = ([[max(0.0, step["verification_mean"] - vci[0])], [max(0.0, vci[1] - step["verification_mean"])]] if vci
            else [[step["verification_std"]], [step["verification_std"]]])
    failed = step.get("verdict") == "failed"
    ax.errorbar([used], [step["verification_mean"]], yerr=yerr, fmt="D", color="tab:red" if failed else "tab:green",
                ms=5, capsize=3, zorder=5, label=f"verification {step['verification_mean']:.4g} ± 95 % CI, n {v.get('n', '?')} "
                                       f"({100 * step['relative_error']:.1f} %{', FAILED' if failed else ''})")
    if sequential is not None and abs(sequential - used) > 1e-12:
        ax.axvline(sequential, color="tab:purple", ls="-.", lw=1, label=f"the paper's sequential answer {sequential:.4g}")
    paper_value = step["paper"].get("value")
    if paper_value is not None:
        ax.axvline(paper_value, color="grey", ls=":", lw=1, label=f"paper's value {paper_value:g}")
    ax.set_xlabel(step["param"])
    ax.set_ylabel(step["observable"])
    title = f"{step['rig']} test: {step['param']}"
    if step.get("pass_index"):
        title += f" (pass {step['pass_index'] + 1}: the others at their calibrated values)"
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6.5, loc="best")
    return save_atomically(fig, path)


def steel_figures(steel, out_dir) -> list[str]:
    """One calibration curve per bean-steel step of the answer (a SteelCalibration), the paper's sequential
    value marked where a later pass moved it."""
    first = steel.sequential
    return [str(calibration_curve_figure(s.to_dict(), Path(out_dir) / f"curve-{s.param}.png",
                                         sequential=first.get(s.param) if len(steel.passes) > 1 else None))
            for s in steel.steps]


def bean_figures(bean, out: Path) -> list[str]:
    """The steepest ascent and both response surfaces of a BeanCalibration."""
    from rsm.plots import surface_figures
    paths = [str(ascent_figure(bean.to_dict(), Path(out) / "ascent.png"))]
    for name, model in bean.models.items():
        figs = surface_figures(model, bean.ccd["bounds"], names=["restitution", "static friction", "rolling friction"],
                               response=name)
        paths += [str(p) for p in save_all(figs, Path(out) / f"surface-{name}")]
    return paths

def ascent_figure(result: dict, path) -> Path:
    ref = paper_table2()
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
        sd = summarize(centre).sd
        reps = [max(1, len(a["angles_deg"])) for a in result["ascent"]]
        ax.errorbar(steps, means, yerr=[Z_95 * sd / np.sqrt(n) for n in reps], fmt="none", ecolor="tab:blue",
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


def rsm_fit_figures(fit, out_dir):
    """The surface/contour and diagnostic PNGs of an ``RsmFit`` in ``out_dir``; returns the fit with their paths."""
    import dataclasses

    from rsm.plots import diagnostic_figures, surface_figures
    bounds = np.column_stack([fit.X.min(axis=0), fit.X.max(axis=0)])
    factors = list(fit.factors.values())
    figs = {**surface_figures(fit.model, bounds, names=factors, response=fit.response),
            **diagnostic_figures(fit.model, fit.X, fit.y, response=fit.response)}
    return dataclasses.replace(fit, plots=[str(p) for p in save_all(figs, out_dir)])


def table4_figures(out_dir) -> list[str]:
    """The paper's own CCD (Table 4, as printed) refitted: its delta surfaces and fit diagnostics (the numbers are
    in ``paper_checks``; these are what the paper's Figs. 7-9 would show of the printed data)."""
    from importlib import resources

    from calibration.paper.rsm_fit import rsm_fit
    from rsm.plots import diagnostic_figures, surface_figures
    with resources.as_file(resources.files("beancal_assets").joinpath("table4_ccd.csv")) as table:
        fit = rsm_fit(str(table), ["A", "B", "C"], "delta_pct")
    bounds = np.column_stack([fit.X.min(axis=0), fit.X.max(axis=0)])
    names = ["restitution", "static friction", "rolling friction"]   # bean-bean, as in the paper
    response = "delta % (Table 4)"
    figs = {**surface_figures(fit.model, bounds, names=names, response=response),
            **diagnostic_figures(fit.model, fit.X, fit.y, response=response)}
    return [str(p) for p in save_all(figs, Path(out_dir))]


def bean_bean_check_figure(check: dict, path) -> Path:
    """The full-scale heaps at the paper's bean-bean values (a BeanBeanCheck's dict): each heap, their mean with its
    95 % CI, the bench's angle and the paper's EDEM angle."""
    fig, ax = plt.subplots(figsize=(5.6, 3.4))
    angles = check["angles_deg"]
    ax.plot(angles, np.zeros(len(angles)), "o", ms=7, alpha=0.6, color="tab:blue",
            label=f"heaps ({check['n']} x {check['n_seeds']} beans)")
    if check["ci95"] is not None:
        lo, hi = check["ci95"]
        ax.errorbar([check["mean"]], [0.5], xerr=[[check["mean"] - lo], [hi - check["mean"]]], fmt="s", color="tab:blue",
                    capsize=4, label=f"mean {check['mean']:.2f} deg, 95 % CI {lo:.2f}-{hi:.2f}")
    else:
        ax.plot([check["mean"]], [0.5], "s", color="tab:blue", label=f"mean {check['mean']:.2f} deg (one heap: no CI)")
    ax.axvline(check["bench"], color="k", ls="--", lw=1, label=f"bench {check['bench']:g} deg")
    ax.axvline(check["edem_deg"], color="grey", ls=":", lw=1.5, label=f"the paper's EDEM {check['edem_deg']:g} deg")
    ax.set_ylim(-0.8, 1.6)
    ax.set_yticks([])
    ax.set_xlabel("angle of repose, deg")
    p = check["params"]
    ax.set_title("the paper's bean-bean values (" + ", ".join(f"{v:g}" for v in p.values())
                 + f") on {check['n_seeds']}-bean heaps", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    return save_atomically(fig, path)
