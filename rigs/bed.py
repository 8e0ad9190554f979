"""A bed of beans glued flat to a steel plate: the surface of the bean-bean bench tests (``bed_drop``,
``bed_slide``).

Many labs measure the bean-bean coefficients this way (the paper does not): beans are glued side by side,
lying flat, to a plate, and a bean is dropped on the bed or a sled of glued beans tilted on it. Here the bed's
beans are the same 12-sphere clumps as every other bean, with the beans' own coefficients, so a contact with
the bed is a bean-bean contact and the plate between them a bean-steel one.
"""
from __future__ import annotations

import math

import numpy as np

from beans.coefficients import BodyCoefficients

BED_GAP_MM = 1.0        # glue gap between neighbouring bed beans, mm
BED_YAW_JITTER_DEG = 5  # beans are glued by hand: each turned by up to this much about the vertical
# How a bed's beans are glued: by hand (each end-for-end at random, turned by up to BED_YAW_JITTER_DEG) or in a jig
# (all one way, straight). The setup key of the bed rigs that offer it is ``bed_pattern``.
BED_PATTERNS = ("hand", "aligned")


def bed_layout(model, rng: np.random.Generator, size_mm: float, width_mm: float | None = None,
               pattern: str = "hand") -> list[tuple[np.ndarray, tuple]]:
    """(centre m, quaternion xyzw) of the beans of a bed ``size_mm`` long (along x) and ``width_mm`` wide (along
    y; square when None) centred on the origin, the plate's top face at z = 0, one bean centred on the origin:
    beans lying flat (their thickness vertical), long axis along x, in rows along y with every other row shifted
    by half a bean (as beans glued close pack), each end-for-end at random and turned by up to
    ``BED_YAW_JITTER_DEG`` about the vertical (``pattern = hand``), or all one way and straight (``aligned``: glued
    in a jig; the rng is then not drawn). Seeded: the same ``rng`` state, the same bed."""
    if pattern not in BED_PATTERNS:
        raise ValueError(f"bed pattern = {pattern!r}: must be one of {', '.join(BED_PATTERNS)}")
    spec = model.spec
    pitch_x = (spec.length_mm + BED_GAP_MM) * 1e-3
    pitch_y = (spec.width_mm + BED_GAP_MM) * 1e-3
    half = size_mm * 5e-4
    half_y = (size_mm if width_mm is None else width_mm) * 5e-4
    lift = -float((model.centres_m[:, 2] - model.radii_m).min())  # lowest point on the plate
    out = []
    # Rows and columns counted from a bean centred on the origin (the bed's middle bean).
    rows = int(math.floor((half_y - spec.width_mm * 5e-4) / pitch_y))
    cols = int(math.floor(half / pitch_x)) + 1
    for row in range(-rows, rows + 1):
        y = row * pitch_y
        shift = 0.5 * pitch_x if row % 2 else 0.0
        for col in range(-cols, cols + 1):
            x = col * pitch_x + shift
            if abs(x) + spec.length_mm * 5e-4 > half:
                continue
            if pattern == "aligned":
                yaw = 0.0
            else:
                yaw = (math.pi if rng.random() < 0.5 else 0.0) + math.radians(BED_YAW_JITTER_DEG) * (2 * rng.random() - 1)
            out.append((np.array([x, y, lift]), (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))))
    return out


def bed_top_m(model) -> float:
    """Height of the bed's top (the highest point of a flat-lying bean) above the plate, m."""
    return float((model.centres_m[:, 2] + model.radii_m).max() - (model.centres_m[:, 2] - model.radii_m).min())


def create_bean_bed(client, model, coeffs: BodyCoefficients, layout, placed=None) -> list[int]:
    """The bed's beans as static 12-sphere bodies (glued: mass 0) with the beans' coefficients; ``placed``
    (rotation matrix, offset m) moves the whole bed (a tilted plate's), default where the layout puts it."""
    n = len(model.radii_m)
    shape = client.createCollisionShapeArray(shapeTypes=[client.GEOM_SPHERE] * n,
                                             radii=[float(r) for r in model.radii_m],
                                             collisionFramePositions=[list(map(float, c)) for c in model.centres_m])
    bodies = []
    for pos, q in layout:
        if placed is not None:
            rot, offset = placed
            pos = rot @ pos + offset
            q = client.multiplyTransforms([0, 0, 0], _quaternion_of(rot), [0, 0, 0], q)[1]
        body = client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=pos.tolist(),
                                      baseOrientation=list(q), useMaximalCoordinates=True)
        client.changeDynamics(body, -1, lateralFriction=coeffs.bean_friction, restitution=coeffs.bean_restitution,
                              rollingFriction=coeffs.bean_rolling_friction_m, spinningFriction=0.0)
        bodies.append(body)
    return bodies


def _quaternion_of(rot: np.ndarray) -> tuple:
    """xyzw quaternion of a rotation matrix (for ``create_bean_bed``'s placement)."""
    import trimesh
    m = np.eye(4)
    m[:3, :3] = rot
    w, x, y, z = trimesh.transformations.quaternion_from_matrix(m)
    return (x, y, z, w)
