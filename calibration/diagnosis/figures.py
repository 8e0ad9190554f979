"""Figures of the model checks: measured against simulated per rig, before and after an effect, and the
diagnosis's candidates."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from calibration.plotting import plt, save_atomically
from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF


def comparison_figures(comparisons: dict, out_dir) -> list:
    """Measured vs simulated across each condition variable (with 95 % bands), and residuals; one PNG per rig
    and observable. ``comparisons`` maps a label ("base", "with effect") to a Comparison."""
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
            axr.axhspan(-IMPLAUSIBILITY_CUTOFF, IMPLAUSIBILITY_CUTOFF, color="grey", alpha=0.15)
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

def diagnose_figure(result, path) -> Path:
    """Held-out error of every candidate, and per held-out condition for the leader against the base model
    (``result``: a DiagnosisReport)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    names = ["base"] + [r.effect for r in result.ranking]
    errs = [result.base.heldout_error] + [r.heldout_error for r in result.ranking]
    axes[0].barh(names[::-1], 100 * np.array(errs[::-1]), color=["C0"] * (len(names) - 1) + ["C7"])
    axes[0].set_xlabel("held-out RMS relative error, %")
    axes[0].set_title(f"verdict: {result.verdict}" + (f" ({result.best})" if result.best else ""), fontsize=10)
    top = next((r for r in result.ranking if r.effect == result.best), result.ranking[0])  # named, else first
    base_h = {(h.condition, h.observable): h for h in result.base.heldout}
    labels = [h.condition for h in top.heldout]
    x = np.arange(len(labels))
    axes[1].bar(x - 0.2, [100 * base_h[(h.condition, h.observable)].relative_error for h in top.heldout], 0.4,
                label="base model")
    axes[1].bar(x + 0.2, [100 * h.relative_error for h in top.heldout], 0.4, label=f"with {top.effect}")
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
    axes[1].set_ylabel("held-out relative error, %")
    axes[1].legend(fontsize=8)
    return save_atomically(fig, path)
