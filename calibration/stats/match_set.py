"""What a history-matching set says beyond its members: the point reported with it and its principal axes (the
combinations of parameters the measurements pin and those they leave free). The set itself:
calibration/stats/history_matching.py."""
from __future__ import annotations

import math

import numpy as np

from calibration.stats.history_matching import MatchResult


def point_answer(result: MatchResult) -> tuple[np.ndarray, str]:
    """The point reported with the set: of the members with I <= 1 (else <= 2, else all members), the one nearest
    their centroid (box-scaled), so it sits inside the set rather than on its edge. Not the least implausible
    point: with the measurement at the edge of the model's reach that lies in a corner of the box, where the
    emulator extrapolates (a 250-bean calibration's did: verified 3 deg below the bench)."""
    if not len(result.plausible):
        raise ValueError("no plausible point: the set is empty")
    width = result.bounds[:, 1] - result.bounds[:, 0]
    for level in (1.0, 2.0, math.inf):
        core = result.plausible[result.implausibility <= level]
        if len(core):
            break
    centre = core.mean(axis=0)
    i = int(np.argmin(np.linalg.norm((core - centre) / width, axis=1)))
    which = "members" if level == math.inf else f"members with I <= {level:g}"
    return core[i], f"the member nearest the centroid of the {which}"


def principal_axes(result: MatchResult) -> list[dict]:
    """The set's principal axes in box-scaled units, narrowest first: a narrow axis is a combination of the
    parameters the measurement pins, a wide one a combination it leaves free. Each: {direction {name: weight}
    (unit length, natural units per box width), spread (sd of the set along it, as a fraction of the box)}."""
    width = result.bounds[:, 1] - result.bounds[:, 0]
    u = (result.plausible - result.bounds[:, 0]) / width
    if len(u) < len(result.names) + 1:
        return []
    evals, evecs = np.linalg.eigh(np.cov(u.T))
    out = []
    for k in np.argsort(evals):
        v = evecs[:, k]
        v = v * np.sign(v[np.argmax(np.abs(v))])
        out.append({"direction": dict(zip(result.names, map(float, v))), "spread": float(math.sqrt(max(evals[k], 0)))})
    return out
