"""Response-surface figures: surfaces and contours per factor pair, predicted vs actual, residuals.

Each function returns matplotlib figures keyed by a file name (no file is written here: the statistics package
does no I/O; calibration.plotting saves them atomically)."""
from __future__ import annotations

import itertools
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _file_slug(name: str) -> str:
    """A file-name part from a factor name: Markdown image links and shells both break on spaces."""
    return re.sub(r"[^A-Za-z0-9.-]+", "_", name).strip("_") or "x"


def surface_figures(model, bounds, *, names=None, response="response") -> dict:
    """{file name: figure}, one per factor pair: 3-D surface and contour map, the other factors at their centre
    (paper Fig. 7)."""
    b = np.asarray(bounds, float)
    k = len(b)
    names = names or [f"x{i}" for i in range(k)]
    centre = b.mean(axis=1)
    figures = {}
    for i, j in itertools.combinations(range(k), 2):
        gi, gj = np.meshgrid(np.linspace(*b[i], 40), np.linspace(*b[j], 40))
        X = np.tile(centre, (gi.size, 1))
        X[:, i], X[:, j] = gi.ravel(), gj.ravel()
        Z = model.predict(X).reshape(gi.shape)
        fig = plt.figure(figsize=(10, 4))
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        ax.plot_surface(gi, gj, Z, cmap="viridis", alpha=0.9)
        ax.set_xlabel(names[i]); ax.set_ylabel(names[j]); ax.set_zlabel(response)
        ax2 = fig.add_subplot(1, 2, 2)
        cs = ax2.contourf(gi, gj, Z, levels=15, cmap="viridis")
        ax2.contour(gi, gj, Z, levels=15, colors="k", linewidths=0.4)
        fig.colorbar(cs, ax=ax2, label=response)
        ax2.set_xlabel(names[i]); ax2.set_ylabel(names[j])
        others = ", ".join(f"{names[m]} = {centre[m]:.4g}" for m in range(k) if m not in (i, j))
        fig.suptitle(f"{response} over {names[i]} and {names[j]} ({others})", fontsize=10)
        figures[f"surface_{_file_slug(names[i])}_{_file_slug(names[j])}.png"] = fig
    return figures


def diagnostic_figures(model, X, y, *, response="response") -> dict:
    """{file name: figure}: predicted vs actual, and residuals vs predicted."""
    pred = model.predict(X)
    resid = np.asarray(y) - pred
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    lo, hi = min(pred.min(), np.min(y)), max(pred.max(), np.max(y))
    axes[0].plot(pred, y, "o")
    axes[0].plot([lo, hi], [lo, hi], "k--", lw=1)
    axes[0].set_xlabel(f"predicted {response}"); axes[0].set_ylabel(f"actual {response}")
    axes[1].plot(pred, resid, "o")
    axes[1].axhline(0, color="k", lw=1)
    axes[1].set_xlabel(f"predicted {response}"); axes[1].set_ylabel("residual")
    return {"predicted_vs_actual.png": fig}
