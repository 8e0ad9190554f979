"""Space-filling designs for the waves: a seeded Latin hypercube first wave and maximin picks from a candidate cloud."""
from __future__ import annotations

import numpy as np
from scipy.stats import qmc


def space_filling(n: int, bounds: np.ndarray, seed: int) -> np.ndarray:
    """n points of a scrambled Latin hypercube over the box (scipy.stats.qmc), seeded."""
    unit = qmc.LatinHypercube(d=len(bounds), seed=seed).random(n)
    return qmc.scale(unit, bounds[:, 0], bounds[:, 1])


def maximin_subset(candidates: np.ndarray, n: int, bounds: np.ndarray, existing: np.ndarray) -> np.ndarray:
    """n of the candidates chosen greedily, each the farthest (in box-scaled units) from the points already
    run and chosen: the next wave spreads over the region instead of clustering where the cloud is dense."""
    width = bounds[:, 1] - bounds[:, 0]
    cu = (candidates - bounds[:, 0]) / width
    chosen = []
    ref = (existing - bounds[:, 0]) / width if len(existing) else np.zeros((0, len(bounds)))
    dmin = np.full(len(cu), np.inf) if not len(ref) else \
        np.min(np.linalg.norm(cu[:, None, :] - ref[None, :, :], axis=2), axis=1)
    for _ in range(min(n, len(cu))):
        i = int(np.argmax(dmin))
        chosen.append(i)
        dmin = np.minimum(dmin, np.linalg.norm(cu - cu[i], axis=1))
    return candidates[chosen]
