"""Random sequential packing of sphere clumps into a cylinder: how the repose rig fills its tube."""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from beans import random_orientation
from rigs.contract import SimulationFailure

ATTEMPTS_PER_WINDOW = 200   # failed placements before the sampling window moves up half a bounding radius
EMPTY_WINDOW_MOVES = 12     # window moves without a placement (6 radii: far above the charge) before giving up


def rotation_matrix(q) -> np.ndarray:
    """The 3 x 3 rotation matrix of a quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def fill_cylinder(model, rng, n_beans: int, diameter_mm: float) -> list[tuple[np.ndarray, tuple]]:
    """Non-overlapping (centre m, quaternion xyzw) pairs of ``n_beans`` clumps inside a vertical cylinder of
    inner diameter ``diameter_mm`` standing on z = 0, bottom up: random sequential addition (seeded positions and
    orientations, each accepted only if none of its spheres overlaps another bean's or the wall), with a sampling
    window that moves up as each height fills.

    Raises SimulationFailure when no bean can be placed in ``EMPTY_WINDOW_MOVES`` window moves in a row (the
    window is then far above every bean placed, in empty tube): the bean does not fit the tube in practice.
    """
    radius = diameter_mm * 5e-4
    bound = float(np.max(np.linalg.norm(model.centres_m, axis=1) + model.radii_m))
    placed_spheres = np.zeros((0, 3))
    placed_radii = np.zeros(0)
    out = []
    tree = None
    z_floor = bound
    layer_attempts = empty_moves = 0
    while len(out) < n_beans:
        q = random_orientation(rng)
        rot = rotation_matrix(q)
        r = math.sqrt(rng.random()) * (radius - 0.0002)
        a = rng.random() * 2 * math.pi
        z = z_floor + rng.random() * 2 * bound
        centre = np.array([r * math.cos(a), r * math.sin(a), z])
        spheres = centre + model.centres_m @ rot.T
        # Inside the wall: every sphere's outer edge within the radius, and above the floor.
        if np.any(np.hypot(spheres[:, 0], spheres[:, 1]) + model.radii_m > radius - 1e-4) or \
                np.any(spheres[:, 2] - model.radii_m < 1e-4):
            layer_attempts += 1
        else:
            ok = True
            if tree is not None:
                kd, near_idx = tree
                tree_d, idx = kd.query(spheres, k=min(24, len(near_idx)), distance_upper_bound=2 * bound)
                idx = np.atleast_2d(idx)
                tree_d = np.atleast_2d(tree_d)
                for i in range(len(spheres)):
                    valid = idx[i] < len(near_idx)
                    if np.any(tree_d[i][valid] < model.radii_m[i] + placed_radii[near_idx[idx[i][valid]]] + 1e-4):
                        ok = False
                        break
            if ok:
                out.append((centre, q))
                placed_spheres = np.vstack([placed_spheres, spheres])
                placed_radii = np.concatenate([placed_radii, model.radii_m])
                # Only the spheres near the sampling window can be hit: index those (fast for tall columns).
                near = placed_spheres[:, 2] > z_floor - 2 * bound
                near_idx = np.flatnonzero(near)
                tree = (cKDTree(placed_spheres[near_idx]), near_idx)
                layer_attempts = empty_moves = 0
            else:
                layer_attempts += 1
        if layer_attempts > ATTEMPTS_PER_WINDOW:  # this height is full: move the sampling window up
            z_floor += 0.5 * bound
            layer_attempts = 0
            empty_moves += 1
            if empty_moves > EMPTY_WINDOW_MOVES:
                raise SimulationFailure(
                    f"the packing failed: no bean could be placed inside the {diameter_mm:g} mm tube in "
                    f"{EMPTY_WINDOW_MOVES * ATTEMPTS_PER_WINDOW} random positions and orientations in empty tube "
                    f"(after {len(out)} of {n_beans} beans); the bean (bounding sphere {2e3 * bound:.1f} mm) does not "
                    "fit: widen the tube or use a smaller bean")
            if len(placed_radii):
                near_idx = np.flatnonzero(placed_spheres[:, 2] > z_floor - 2 * bound)
                tree = (cKDTree(placed_spheres[near_idx]), near_idx) if len(near_idx) else None
    return out


DEPOSIT_GAP_M = 1e-4  # clearance left at every contact of a deposited bean (the engine closes it in a few steps)


def deposit_cylinder(model, rng, n_beans: int, diameter_mm: float, candidates: int = 64,
                     max_rounds: int = 40) -> list[tuple[np.ndarray, tuple]]:
    """Non-overlapping (centre m, quaternion xyzw) pairs of ``n_beans`` clumps in a vertical cylinder of inner
    diameter ``diameter_mm`` on z = 0, poured one by one: ``candidates`` seeded random orientations and
    horizontal positions are each lowered straight down until their first contact (the floor or a bean already
    in), and the one whose top ends lowest is kept (so beans settle into the hollows and mostly lie flat, as
    poured beans do). A column built this way stands near its settled height, where the random sequential
    addition of ``fill_cylinder`` packs ~0.3 and has to fall for 0.6 s.

    The lowered height is exact: for each of the bean's spheres i and each sphere j already in whose horizontal
    distance d is under r_i + r_j, the bean stands at least sqrt((r_i + r_j)^2 - d^2) above j; its height is
    the largest of these bounds and the floor's. Only spheres near the top of the column are searched; a
    candidate that would reach below them is searched again against all.
    """
    radius = diameter_mm * 5e-4
    radii = model.radii_m
    bound = float(np.max(np.linalg.norm(model.centres_m, axis=1) + radii))
    placed = np.zeros((0, 3))
    placed_r = np.zeros(0)
    out = []

    def lowered(offsets, centres_xy, pool, pool_r):
        """Centre heights at first contact of candidates (k, S, 3 offsets) lowered at (k, 2) positions."""
        z = np.max(radii[None, :] - offsets[:, :, 2], axis=1) + DEPOSIT_GAP_M  # the floor
        if len(pool):
            xy = centres_xy[:, None, :] + offsets[:, :, :2]                              # (k, S, 2)
            d2 = ((xy[:, :, None, :] - pool[None, None, :, :2]) ** 2).sum(axis=3)        # (k, S, P)
            reach = (radii[None, :, None] + pool_r[None, None, :] + DEPOSIT_GAP_M) ** 2
            lift = np.where(d2 < reach, pool[None, None, :, 2] - offsets[:, :, 2:3]
                            + np.sqrt(np.maximum(reach - d2, 0.0)), -np.inf)
            z = np.maximum(z, lift.max(axis=(1, 2)))
        return z

    for n in range(n_beans):
        top = float((placed[:, 2] + placed_r).max()) if len(placed) else 0.0
        band_low = top - 3 * bound
        in_band = placed[:, 2] + placed_r > band_low
        pool, pool_r = placed[in_band], placed_r[in_band]
        for _ in range(max_rounds):
            qs = [random_orientation(rng) for _ in range(candidates)]
            offsets = np.stack([model.centres_m @ rotation_matrix(q).T for q in qs])          # (k, S, 3)
            r = np.sqrt(rng.random(candidates)) * radius
            a = rng.random(candidates) * 2 * math.pi
            centres_xy = np.column_stack([r * np.cos(a), r * np.sin(a)])
            inside = np.all(np.hypot(*np.moveaxis(centres_xy[:, None, :] + offsets[:, :, :2], 2, 0))
                            + radii[None, :] <= radius - DEPOSIT_GAP_M, axis=1)
            if inside.any():
                break
        else:
            raise SimulationFailure(
                f"the packing failed: no bean could be placed inside the {diameter_mm:g} mm tube in "
                f"{max_rounds * candidates} random positions and orientations (after {n} of {n_beans} beans); "
                f"the bean (bounding sphere {2e3 * bound:.1f} mm) does not fit: widen the tube or use a smaller bean")
        offsets, centres_xy = offsets[inside], centres_xy[inside]
        qs = [q for q, ok in zip(qs, inside) if ok]
        z = lowered(offsets, centres_xy, pool, pool_r)
        deep = z + np.min(offsets[:, :, 2] - radii[None, :], axis=1) <= band_low + 2 * float(radii.max())
        if deep.any():  # these candidates reach below the searched band: search all spheres for them
            z[deep] = lowered(offsets[deep], centres_xy[deep], placed, placed_r)
        best = int(np.argmin(z + np.max(offsets[:, :, 2] + radii[None, :], axis=1)))
        centre = np.array([centres_xy[best, 0], centres_xy[best, 1], z[best]])
        out.append((centre, qs[best]))
        placed = np.vstack([placed, centre + offsets[best]])
        placed_r = np.concatenate([placed_r, radii])
    return out
