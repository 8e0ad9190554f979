"""The pairs plot of a waves calibration."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from calibration.plotting import plt, save_atomically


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
