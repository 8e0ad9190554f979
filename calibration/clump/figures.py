"""The clump over the measured bean (``beancal bean --figure``)."""
from __future__ import annotations

import numpy as np

from calibration.plotting import plt, save_atomically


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
