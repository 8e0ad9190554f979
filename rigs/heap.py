"""Reading a heap from the engine: every sphere where it is now, the heap's shape from the bean positions, the
rule that says it has stopped changing, and the settle that applies it (the repose rig's settle and measurement)."""
from __future__ import annotations

import math
import time

import numpy as np

from rigs.camera import view_coordinates
from rigs.contract import SimulationFailure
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


def column_surface_mm(spheres: np.ndarray, radii: np.ndarray, diameter_mm: float, bin_mm: float = 3.0) -> float:
    """The height of a charge's top surface in a tube (mm), as a ruler laid on it reads it: the highest sphere top
    in each ``bin_mm`` square of the tube's cross-section, averaged over the squares the charge reaches (the
    surface of a poured column is uneven by about a bean; one bean sticking up moves the mean by little)."""
    x, y = spheres[:, 0] * 1e3, spheres[:, 1] * 1e3
    top = (spheres[:, 2] + radii) * 1e3
    inside = np.hypot(x, y) < diameter_mm / 2
    if not inside.any():
        raise ValueError("no bean in the tube")
    keys = np.floor(np.column_stack([x[inside], y[inside]]) / bin_mm).astype(int)
    _, which = np.unique(keys, axis=0, return_inverse=True)
    surface = np.full(which.max() + 1, -np.inf)
    np.maximum.at(surface, which.ravel(), top[inside])
    return float(surface.mean())


def share_out_of_tube(pos_m: np.ndarray, rim_m: float, radius_m: float) -> float:
    """The share of beans out of a lifted tube: a bean's centre below the rim or outside the wall's radius. It
    rises from 0 at the start of the lift to 1 once the rim clears the heap."""
    inside = (np.hypot(pos_m[:, 0], pos_m[:, 1]) < radius_m) & (pos_m[:, 2] > rim_m)
    return float(1.0 - inside.mean())


def lift_at_share(trace: list, share: float) -> float:
    """The lift (mm) at which the share of beans out of the tube first reached ``share``, interpolated linearly
    between the trace's checks ([lift mm, share out] rows, lift rising)."""
    lifts = np.array([row[0] for row in trace], float)
    shares = np.array([row[1] for row in trace], float)
    reached = np.nonzero(shares >= share)[0]
    if not len(reached):
        raise ValueError(f"the share of beans out of the tube never reached {share:g} during the lift")
    i = int(reached[0])
    if i == 0:
        return float(lifts[0])
    s0, s1 = shares[i - 1], shares[i]
    return float(lifts[i - 1] + (share - s0) / (s1 - s0) * (lifts[i] - lifts[i - 1]))


def settle_heap(world, tube, world_box, beans, model, azimuths, *, speed_mm_s: float, max_s: float, until: str):
    """Until the mean bean speed stays below ``speed_mm_s`` for 0.1 s or, with ``until='shape'``, earlier once the
    heap's shape holds (its particle angle, mean of the views, within 0.1 deg and its height within 0.2 mm over
    0.1 s); a heap still flowing after ``max_s``, or one whose energy rises again without input, is a failed run.
    Returns the phase's times and the trace of the heap's shape every 0.05 s."""
    dt = world.settings.time_step_s
    t0 = time.perf_counter()
    threshold = speed_mm_s * 1e-3
    steps, calm, settled, min_speed = 0, 0, False, math.inf
    hold = max(1, int(0.1 / dt))
    every = max(1, int(round(0.05 / dt)))  # shape checks, steps apart
    trace = []
    while steps * dt < max_s:
        tube.hold()
        world.step()
        steps += 1
        if steps % 10 and steps % every:
            continue
        _, vel = world.bean_states(*world_box)
        speed = float(np.sqrt((vel ** 2).sum(axis=1)).mean())
        if steps % every == 0:
            trace.append([round(steps * dt, 6), *heap_shape(world.client, beans, model, azimuths),
                          round(speed * 1e3, 3)])
            if until == "shape" and shape_holds(trace, int(round(0.1 / (every * dt)))):
                settled = True
                break
        if steps % 10:
            continue
        if speed > 10 * min_speed + 0.05 and min_speed < threshold:
            raise SimulationFailure(f"kinetic energy rose without input (mean speed {speed:.3f} m/s after "
                                    f"{min_speed:.4f} m/s)")
        min_speed = min(min_speed, speed)
        calm = calm + 10 if speed < threshold else 0
        if calm >= hold:
            settled = True
            break
    if not settled:
        raise SimulationFailure(f"the heap was still moving after {max_s} s of settling "
                                f"(mean bean speed {speed * 1e3:.1f} mm/s)")
    return {"wall_s": time.perf_counter() - t0, "simulated_s": steps * dt}, trace
