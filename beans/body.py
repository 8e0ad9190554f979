"""The body factory: a BeanModel becomes a PyBullet compound body."""
from __future__ import annotations

import numpy as np

from beans.coefficients import BodyCoefficients
from beans.model import BeanModel


def create_bean_body(client, model: BeanModel, coefficients: BodyCoefficients, *,
                     position_m, orientation_xyzw=(0.0, 0.0, 0.0, 1.0)) -> int:
    """Create one bean as a compound of sphere children and return its body id.

    The body uses maximal coordinates (a plain btRigidBody: about 18x faster than the multibody form for
    1000 beans here), the clump's own mass and principal inertia (not Bullet's estimate from the shape's
    bounding box), no velocity damping (PyBullet's default 0.04 would eat energy in flight) and no sleeping
    (a bean resting before the plate tilts must still feel the tilt).
    """
    n = len(model.radii_m)
    shape = client.createCollisionShapeArray(
        shapeTypes=[client.GEOM_SPHERE] * n,
        radii=[float(r) for r in model.radii_m],
        collisionFramePositions=[list(map(float, c)) for c in model.centres_m],
    )
    body = client.createMultiBody(
        baseMass=float(model.mass_kg),
        baseCollisionShapeIndex=shape,
        basePosition=list(map(float, position_m)),
        baseOrientation=list(map(float, orientation_xyzw)),
        useMaximalCoordinates=True,
    )
    # Mass must be passed again with the inertia: for a maximal-coordinates body PyBullet 3.2.7 sets the
    # mass to 0 (a static body) when localInertiaDiagonal comes alone (tests/test_body.py checks).
    client.changeDynamics(
        body, -1,
        mass=float(model.mass_kg),
        localInertiaDiagonal=[float(v) for v in model.inertia_kg_m2],
        lateralFriction=coefficients.bean_friction,
        restitution=coefficients.bean_restitution,
        rollingFriction=coefficients.bean_rolling_friction_m,
        spinningFriction=0.0,
        linearDamping=0.0, angularDamping=0.0,
        activationState=client.ACTIVATION_STATE_DISABLE_SLEEPING,
    )
    return body


def random_orientation(rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A rotation drawn uniformly (Shoemake's method) as an (x, y, z, w) quaternion."""
    u1, u2, u3 = rng.random(3)
    a, b = np.sqrt(1 - u1), np.sqrt(u1)
    q = (a * np.sin(2 * np.pi * u2), a * np.cos(2 * np.pi * u2), b * np.sin(2 * np.pi * u3), b * np.cos(2 * np.pi * u3))
    return tuple(float(v) for v in q)
