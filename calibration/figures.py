"""Every figure of the workflow (matplotlib, Agg backend: no screen needed). Each function writes a PNG atomically."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402

from beans.atomic import atomic_path  # noqa: E402
from calibration.paper import paper_table2  # noqa: E402


def save_atomically(fig, path: str | Path, dpi: int = 130) -> Path:
    """Write a figure whole or not at all (beans.atomic), and close it."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return Path(path)


def save_all(figures: dict, out_dir) -> list[Path]:
    """Save {file name: figure} (as rsm.plots makes them) into ``out_dir``."""
    return [save_atomically(f, Path(out_dir) / name, dpi=120) for name, f in figures.items()]


def clump_figure(model, path):
    """The clump over the mean-size ellipsoid, seen from the side (x-z) and from the end (y-z)."""
    spec = model.spec
    a, b, c = spec.length_mm / 2, spec.width_mm / 2, spec.thickness_mm / 2
    centres, radii = model.fit.clump.centres, model.fit.clump.radii
    t = np.linspace(0, 2 * np.pi, 200)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), gridspec_kw={"width_ratios": [a, b]})
    for ax, (i, j, ei, ej, title) in zip(axes, [(0, 2, a, c, "side view (L x T)"), (1, 2, b, c, "end view (W x T)")]):
        ax.plot(ei * np.cos(t), ej * np.sin(t), "k-", lw=1.5, label="measured bean (ellipsoid)")
        for k, (cen, r) in enumerate(zip(centres, radii)):
            ax.add_patch(plt.Circle((cen[i], cen[j]), r, fill=False, color="tab:orange", lw=1,
                                    label="clump spheres" if k == 0 else None))
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.set_xlabel("mm")
        ax.set_xlim(-ei - 0.5, ei + 0.5)
        ax.set_ylim(-max(ej, radii.max()) - 0.5, max(ej, radii.max()) + 0.5)
    q = model.fit.quality()
    axes[0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=2, fontsize=8)
    fig.suptitle(f"{q['n_spheres']}-sphere bean: volume {q['volume_error_pct']:+.2f} %, inertia "
                 + ", ".join(f"{e:+.1f}" for e in q["inertia_errors_pct"])
                 + f" %, max surface deviation {q['max_surface_deviation_mm']:.2f} mm", fontsize=9)
    return save_atomically(fig, path)


def calibration_curve_figure(step: dict, path) -> Path:
    """Like the paper's Fig. 5: repeats as points, the fitted quadratic, the measurement and the solution."""
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    ax.plot(step["points"]["x"], step["points"]["y"], "o", ms=3, alpha=0.5, color="tab:blue", label="simulated runs")
    ax.plot(step["level_values"], step["level_means"], "s", ms=5, color="tab:blue", label="level means")
    lo, hi = step["range"]
    grid = np.linspace(lo, hi, 200)
    a, b, c = step["curve"]
    ax.plot(grid, np.polyval(step["curve"], grid), "-", color="tab:orange",
            label=f"fit {a:.4g}x² {b:+.4g}x {c:+.4g} (R² {step['r2']:.4f})")
    ax.axhline(step["measured"], color="k", ls="--", lw=1, label=f"measured {step['measured']:g}")
    used = step["value_used"]
    marker = "*" if step["status"] == "ok" else "x"
    ax.plot([used], [np.polyval(step["curve"], used)], marker, ms=12, color="tab:red",
            label=(f"solution {used:.4g}" if step["status"] == "ok" else f"not calibrated ({step['status']})"))
    ax.errorbar([used], [step["verification_mean"]], yerr=[step["verification_std"]], fmt="D", color="tab:green",
                ms=5, capsize=3, label=f"verification {step['verification_mean']:.4g} ({100 * step['relative_error']:.1f} %)")
    paper_value = step["paper"].get("value")
    if paper_value is not None:
        ax.axvline(paper_value, color="grey", ls=":", lw=1, label=f"paper's value {paper_value:g}")
    ax.set_xlabel(step["param"])
    ax.set_ylabel(step["observable"])
    ax.set_title(f"{step['rig']} test: {step['param']}", fontsize=10)
    ax.legend(fontsize=7, loc="best")
    return save_atomically(fig, path)

def steel_figures(steel, out_dir) -> list[str]:
    """One calibration curve per bean-steel step (a SteelCalibration)."""
    return [str(calibration_curve_figure(s.to_dict(), Path(out_dir) / f"curve-{s.param}.png")) for s in steel.steps]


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


def comparison_figures(comparisons: dict, out_dir) -> list:
    """Measured vs simulated across each condition variable (with 95 % bands), and residuals; one PNG per rig
    and observable. ``comparisons`` maps a label ("base", "with effect") to a Comparison."""
    from calibration.diagnosis.residuals import IMPLAUSIBLE
    first = next(iter(comparisons.values()))
    paths = []
    for group in first.summary["per_rig"]:
        rig, obs = group["rig"], group["observable"]
        variables = [t["variable"] for t in group["trends"]] or [None]
        fig, axes = plt.subplots(2, len(variables), figsize=(5 * len(variables), 6.5), squeeze=False)
        for col, var in enumerate(variables):
            ax, axr = axes[0, col], axes[1, col]
            for k, (label, comp) in enumerate(comparisons.items()):
                recs = [r for r in comp.records if r["rig"] == rig and r["observable"] == obs]
                xs = np.array([r["condition"].get(var, i) if var else i for i, r in enumerate(recs)], float)
                order = np.argsort(xs)
                recs = [recs[i] for i in order]
                xs = xs[order]
                sim = np.array([r["simulated_mean"] for r in recs])
                lo = np.array([r["simulated_ci95"][0] for r in recs])
                hi = np.array([r["simulated_ci95"][1] for r in recs])
                color = f"C{k + 1}"
                ax.plot(xs, sim, "-", color=color, label=f"model ({label})")
                ax.fill_between(xs, lo, hi, color=color, alpha=0.2)
                if k == 0:
                    meas = np.array([r["measured_mean"] for r in recs])
                    err = np.array([[r["measured_mean"] - r["measured_ci95"][0], r["measured_ci95"][1] - r["measured_mean"]]
                                    if math.isfinite(r["measured_ci95"][0]) else [0, 0] for r in recs]).T
                    ax.errorbar(xs, meas, yerr=err, fmt="ko", capsize=3, label="measured (95 % CI)")
                z = np.array([r["standardised_residual"] for r in recs])
                axr.plot(xs, z, "o-", color=color, label=label)
            axr.axhspan(-IMPLAUSIBLE, IMPLAUSIBLE, color="grey", alpha=0.15)
            axr.axhline(0, color="k", lw=0.8)
            ax.set_ylabel(obs); axr.set_ylabel("standardised residual")
            axr.set_xlabel(var or "condition")
            ax.legend(fontsize=8)
            ax.set_title(f"{rig}: {obs}", fontsize=10)
        paths.append(save_atomically(fig, Path(out_dir) / f"compare-{rig}-{obs}.png"))
    return paths


def before_after_figure(table: dict, path) -> Path:
    """RMS relative error per rig and overall, base model against the model with the effect."""
    labels = [f"{r['rig']}\n{r['observable']}" for r in table["per_rig"]] + ["overall"]
    before = [r["rms_relative_error_before"] for r in table["per_rig"]] + [table["overall_before"]]
    after = [r["rms_relative_error_after"] for r in table["per_rig"]] + [table["overall_after"]]
    x = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(1.8 * len(labels) + 2, 3.5))
    ax.bar(x - 0.2, 100 * np.array(before), 0.4, label="base model")
    ax.bar(x + 0.2, 100 * np.array(after), 0.4, label="with the effect")
    ax.set_xticks(x, labels)
    ax.set_ylabel("RMS relative error, %")
    ax.legend()
    return save_atomically(fig, path)


def diagnose_figure(result: dict, path) -> Path:
    """Held-out error of every candidate, and per held-out condition for the leader against the base model."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    names = ["base"] + [r["effect"] for r in result["ranking"]]
    errs = [result["base"]["heldout_error"]] + [r["heldout_error"] for r in result["ranking"]]
    axes[0].barh(names[::-1], 100 * np.array(errs[::-1]), color=["C0"] * (len(names) - 1) + ["C7"])
    axes[0].set_xlabel("held-out RMS relative error, %")
    axes[0].set_title(f"verdict: {result['verdict']}" + (f" ({result['best']})" if result["best"] else ""), fontsize=10)
    top = next((r for r in result["ranking"] if r["effect"] == result["best"]), result["ranking"][0])  # named, else first
    base_h = {(h["condition"], h["observable"]): h for h in result["base"]["heldout"]}
    labels = [h["condition"] for h in top["heldout"]]
    x = np.arange(len(labels))
    axes[1].bar(x - 0.2, [100 * base_h[(h["condition"], h["observable"])]["relative_error"] for h in top["heldout"]], 0.4,
                label="base model")
    axes[1].bar(x + 0.2, [100 * h["relative_error"] for h in top["heldout"]], 0.4, label=f"with {top['effect']}")
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
    axes[1].set_ylabel("held-out relative error, %")
    axes[1].legend(fontsize=8)
    return save_atomically(fig, path)


def waves_pairs_figure(result, path) -> Path:
    """Pairs plot of a waves calibration: the not-ruled-out set (grey), every heap run (coloured by wave) and the
    point answer (red star), for each pair of the three bean-bean parameters; the diagonal shows each
    parameter's plausible values against its box."""
    names = ["restitution", "static friction", "rolling friction"]
    keys = ["bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction"]
    bounds = np.asarray(result.set["bounds"])
    cloud = result.plausible
    fig, axes = plt.subplots(3, 3, figsize=(8.5, 8.5))
    colours = plt.cm.viridis(np.linspace(0, 0.85, max(1, len(result.waves))))
    point = [result.params[k] for k in keys]
    for i in range(3):
        for j in range(3):
            ax = axes[i, j]
            if i == j:
                ax.hist(cloud[:, i], bins=25, range=tuple(bounds[i]), color="0.6")
                ax.axvline(point[i], color="crimson")
                ax.set_yticks([])
            else:
                ax.scatter(cloud[:, j], cloud[:, i], s=2, color="0.75", rasterized=True, label="not ruled out")
                for w in range(len(result.waves)):
                    run = [d for d in result.design if d["wave"] == w + 1]
                    ax.scatter([d["params"][keys[j]] for d in run], [d["params"][keys[i]] for d in run], s=16,
                               color=colours[w], edgecolor="k", linewidth=0.3, label=f"wave {w + 1} heaps")
                ax.plot(point[j], point[i], "*", color="crimson", markersize=13, label="point answer")
                ax.set_xlim(*bounds[j])
                ax.set_ylim(*bounds[i])
            if i == 2:
                ax.set_xlabel(names[j])
            if j == 0 and i != 0:
                ax.set_ylabel(names[i])
    handles, labels = axes[0, 1].get_legend_handles_labels()
    fig.subplots_adjust(top=0.9)
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.945), ncol=len(labels), fontsize=8,
               frameon=False)
    what = f"the {result.measured_deg:g} deg heap does" if len(result.targets) <= 1 else \
        f"the {result.measured_deg:g} deg heap and {len(result.targets) - 1} more test(s) do"
    fig.suptitle(f"bean-bean parameters {what} not rule out: "
                 f"{result.set['fraction']:.0%} of the box ({result.setup['n_seeds']}-bean heaps)", y=0.975,
                 fontsize=10)
    return save_atomically(fig, path)
