"""Matplotlib set up for headless machines (the Agg backend: no screen needed) and figures saved atomically.

The one place figures are written; each stage draws its own (``paper/figures.py``, ``waves/figures.py``,
``diagnosis/figures.py``, ``clump/figures.py``)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from beans.atomic import atomic_path  # noqa: E402

__all__ = ["plt", "save_atomically", "save_all"]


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
