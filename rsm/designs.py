"""Experimental designs in coded and natural units: steepest-ascent paths, central composite and Box-Behnken.

The CCD and Box-Behnken point sets come from pyDOE3 (``ccdesign``, ``bbdesign``); this module adds the
rotatable alpha for any number of factors, any number of centre points, and the coded <-> natural mapping.
All functions return (N, k) float arrays.
"""
from __future__ import annotations

import numpy as np


def steepest_ascent_path(start, end, n_steps: int) -> np.ndarray:
    """``n_steps`` equally spaced points from ``start`` to ``end`` inclusive, shape (n_steps, k).

    The paper's Table 2: ``steepest_ascent_path((0.34, 0.30, 0.065), (0.52, 0.60, 0.125), 7)``.
    """
    start, end = np.asarray(start, float), np.asarray(end, float)
    if start.ndim != 1 or start.shape != end.shape:
        raise ValueError(f"steepest_ascent_path: start and end need the same 1-D shape, got {start.shape}, {end.shape}")
    if not isinstance(n_steps, int) or n_steps < 2:
        raise ValueError(f"steepest_ascent_path: n_steps = {n_steps!r}: must be an integer >= 2")
    return start + np.linspace(0.0, 1.0, n_steps)[:, None] * (end - start)


def rotatable_alpha(n_factors: int) -> float:
    """Axial distance of a rotatable CCD with a full factorial cube: (2**k) ** (1/4); 1.682 for 3 factors."""
    return float((2 ** n_factors) ** 0.25)


def central_composite(n_factors: int, *, center_points: int = 6, alpha: float | str = "rotatable",
                      face: str = "circumscribed") -> np.ndarray:
    """A central composite design in coded units: 2**k cube points, 2k axial points, then the centre points.

    The paper's (Tables 3-4): ``central_composite(3, center_points=9)`` -> 8 + 6 + 9 = 23 runs, alpha 1.682.

    alpha : "rotatable", "face" (alpha = 1) or a number.
    face : "circumscribed" (axial points outside the cube) or "inscribed" (scaled inside).
    """
    from pyDOE3 import ccdesign
    if not isinstance(n_factors, int) or n_factors < 2:
        raise ValueError(f"central_composite: n_factors = {n_factors!r}: must be an integer >= 2")
    if not isinstance(center_points, int) or center_points < 0:
        raise ValueError(f"central_composite: center_points = {center_points!r}: must be an integer >= 0")
    cube = np.asarray(ccdesign(n_factors, center=(0, 0), alpha="r", face="ccc"))[: 2 ** n_factors]
    if alpha == "rotatable":
        a = rotatable_alpha(n_factors)
    elif alpha == "face":
        a = 1.0
    else:
        a = float(alpha)
        if not a > 0:
            raise ValueError(f"central_composite: alpha = {alpha!r}: must be 'rotatable', 'face' or a number > 0")
    axial = np.zeros((2 * n_factors, n_factors))
    for i in range(n_factors):
        axial[2 * i, i], axial[2 * i + 1, i] = -a, a
    design = np.vstack([cube, axial, np.zeros((center_points, n_factors))])
    if face == "inscribed":
        design = design / a
    elif face != "circumscribed":
        raise ValueError(f"central_composite: face = {face!r}: must be 'circumscribed' or 'inscribed'")
    return design


def box_behnken(n_factors: int, *, center_points: int = 3) -> np.ndarray:
    """A Box-Behnken design in coded units (pyDOE3's bbdesign), shape (N, k)."""
    from pyDOE3 import bbdesign
    if not isinstance(n_factors, int) or n_factors < 3:
        raise ValueError(f"box_behnken: n_factors = {n_factors!r}: must be an integer >= 3")
    return np.asarray(bbdesign(n_factors, center=center_points), float)


def to_natural(coded, center, step) -> np.ndarray:
    """natural = center + coded * step (step = natural distance of coded 1), shapes (N, k), (k,), (k,)."""
    coded = np.atleast_2d(np.asarray(coded, float))
    center, step = np.asarray(center, float), np.asarray(step, float)
    if center.shape != (coded.shape[1],) or step.shape != center.shape:
        raise ValueError(f"to_natural: center and step need shape ({coded.shape[1]},)")
    return center + coded * step


def to_coded(natural, center, step) -> np.ndarray:
    """coded = (natural - center) / step."""
    natural = np.atleast_2d(np.asarray(natural, float))
    center, step = np.asarray(center, float), np.asarray(step, float)
    if center.shape != (natural.shape[1],) or step.shape != center.shape:
        raise ValueError(f"to_coded: center and step need shape ({natural.shape[1]},)")
    if np.any(step == 0):
        raise ValueError("to_coded: a step of 0 cannot be coded")
    return (natural - center) / step
