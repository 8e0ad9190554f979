"""Reading a heap from the engine: every sphere where it is now, the heap's shape from the bean positions, and
the rule that says it has stopped changing (the repose rig's settle and measurement)."""
from __future__ import annotations

import numpy as np

from rigs.camera import view_coordinates
from rigs.image import particle_angle
from rigs.packing import rotation_matrix


def sphere_positions(client, beans, model):
    """(spheres (N*S, 3) m, radii (N*S,) m, orientations): every sphere of every bean where it is now."""
    states = [client.getBasePositionAndOrientation(b) for b in beans]
    pos = np.array([p for p, _ in states])
    orns = [q for _, q in states]
    rot = np.stack([rotation_matrix(q) for q in orns])                       # (N, 3, 3)
    spheres = (pos[:, None, :] + np.einsum("nij,sj->nsi", rot, model.centres_m)).reshape(-1, 3)
    return spheres, np.tile(model.radii_m, len(beans)), orns


def heap_shape(client, beans, model, azimuths):
    """(particle angle deg or None, heap height mm or None): the heap's shape now, mean over the views."""
    spheres, radii, _ = sphere_positions(client, beans, model)
    try:
        views = [particle_angle(view_coordinates(spheres, a), radii) for a in azimuths]
    except ValueError:  # no heap with two flanks yet
        return None, None
    return (round(float(np.mean([v["repose_deg"] for v in views])), 4),
            round(float(np.mean([v["height_mm"] for v in views])), 4))


def shape_holds(trace, span: int) -> bool:
    """True once the last ``span`` + 1 shape checks (0.1 s) agree: angle within 0.1 deg, height within 0.2 mm."""
    last = trace[-(span + 1):]
    if len(last) < span + 1 or any(row[1] is None for row in last):
        return False
    angles, heights = [row[1] for row in last], [row[2] for row in last]
    return max(angles) - min(angles) <= 0.1 and max(heights) - min(heights) <= 0.2
