"""Figures (matplotlib, Agg backend: no screen needed). Each function writes a PNG atomically."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from beans.atomic import atomic_path  # noqa: E402


def save_atomically(fig, path: str | Path) -> Path:
    """Write a figure whole or not at all (beans.atomic), and close it."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=130, bbox_inches="tight")
    finally:
        plt.close(fig)
    return Path(path)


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


def calibration_curve_figure(step: dict, path):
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
