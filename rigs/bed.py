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


def bed_layout(model, rng: np.random.Generator, size_mm: float) -> list[tuple[np.ndarray, tuple]]:
    """(centre m, quaternion xyzw) of the beans of a square bed of side ``size_mm`` centred on the origin, the
    plate's top face at z = 0, one bean centred on the origin: beans lying flat (their thickness vertical), long axis along x, in rows along y
    with every other row shifted by half a bean (as beans glued close pack), each end-for-end at random and
    turned by up to ``BED_YAW_JITTER_DEG`` about the vertical. Seeded: the same ``rng`` state, the same bed."""
    spec = model.spec
    pitch_x = (spec.length_mm + BED_GAP_MM) * 1e-3
    pitch_y = (spec.width_mm + BED_GAP_MM) * 1e-3
    half = size_mm * 5e-4
    lift = -float((model.centres_m[:, 2] - model.radii_m).min())  # lowest point on the plate
    out = []
    # Rows and columns counted from a bean centred on the origin (the bed's middle bean).
    rows = int(math.floor((half - spec.width_mm * 5e-4) / pitch_y))
    cols = int(math.floor(half / pitch_x)) + 1
    for row in range(-rows, rows + 1):
        y = row * pitch_y
        shift = 0.5 * pitch_x if row % 2 else 0.0
        for col in range(-cols, cols + 1):
            x = col * pitch_x + shift
            if abs(x) + spec.length_mm * 5e-4 > half:
                continue
            yaw = (math.pi if rng.random() < 0.5 else 0.0) + math.radians(BED_YAW_JITTER_DEG) * (2 * rng.random() - 1)
            out.append((np.array([x, y, lift]), (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))))
    return out


def bed_top_m(model) -> float:
    """Height of the bed's top (the highest point of a flat-lying bean) above the plate, m."""
    return float((model.centres_m[:, 2] + model.radii_m).max() - (model.centres_m[:, 2] - model.radii_m).min())


def create_bean_bed(client, model, coeffs: BodyCoefficients, layout) -> list[int]:
    """The bed's beans as static 12-sphere bodies (glued: mass 0) with the beans' coefficients."""
    n = len(model.radii_m)
    shape = client.createCollisionShapeArray(shapeTypes=[client.GEOM_SPHERE] * n,
                                             radii=[float(r) for r in model.radii_m],
                                             collisionFramePositions=[list(map(float, c)) for c in model.centres_m])
    bodies = []
    for pos, q in layout:
        body = client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, basePosition=pos.tolist(),
                                      baseOrientation=list(q), useMaximalCoordinates=True)
        client.changeDynamics(body, -1, lateralFriction=coeffs.bean_friction, restitution=coeffs.bean_restitution,
                              rollingFriction=coeffs.bean_rolling_friction_m, spinningFriction=0.0)
        bodies.append(body)
    return bodies
