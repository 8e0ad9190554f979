import math

import pytest
import trimesh

from beans import BeanSpec, BodyCoefficients, build_bean_model, create_bean_body
from rigs.parts import check_part_aabb, create_static_part
from rigs.world import World, WorldSettings


def test_two_worlds_do_not_interfere_and_closing_frees():
    with World() as a, World() as b:
        assert a.client._client != b.client._client
        ball = a.client.createMultiBody(1e-3, a.client.createCollisionShape(a.client.GEOM_SPHERE, radius=0.01),
                                        basePosition=[0, 0, 1])
        assert a.client.getNumBodies() == 1 and b.client.getNumBodies() == 0
        for _ in range(100):
            a.client.stepSimulation()
        assert a.client.getBasePositionAndOrientation(ball)[0][2] < 1.0
    with pytest.raises(RuntimeError, match="not open"):
        a.client


def test_a_world_binds_each_engine_function_once_and_still_disconnects():
    """The world's client keeps the functions it binds to its server (a new binding on every lookup was 10 % of
    a slide run), each bound to its own server, and closing still disconnects it."""
    import pybullet
    with World() as a, World() as b:
        assert a.client.stepSimulation is a.client.stepSimulation
        assert a.client.getNumBodies is not b.client.getNumBodies
        a.client.createMultiBody(1e-3, a.client.createCollisionShape(a.client.GEOM_SPHERE, radius=0.01))
        assert (a.client.getNumBodies(), b.client.getNumBodies()) == (1, 0)
        server = a.client._client
    assert not pybullet.isConnected(physicsClientId=server)


def test_settings_validation_names_field():
    with pytest.raises(ValueError, match="time_step_s"):
        WorldSettings(time_step_s=0.5)


@pytest.mark.parametrize("mesh", [
    trimesh.creation.box([0.2, 0.1, 0.01]),
    trimesh.creation.cylinder(radius=0.02, height=0.05),
    trimesh.creation.annulus(r_min=0.018, r_max=0.020, height=0.05),  # concave: the repose cylinder's shape
])
def test_static_parts_have_the_mesh_aabb(mesh):
    with World() as w:
        create_static_part(w.client, mesh, friction=0.5, restitution=0.5, rolling_friction_m=0.0,
                           position_m=(0.1, 0.0, 0.02), name="test part")


def test_aabb_check_catches_a_missing_half():
    with World() as w:
        c = w.client
        half = trimesh.creation.box([0.1, 0.1, 0.01])
        body = create_static_part(c, half, friction=0.5, restitution=0.5, rolling_friction_m=0.0)
        with pytest.raises(RuntimeError, match="does not match"):
            check_part_aabb(c, body, trimesh.creation.box([0.2, 0.1, 0.01]), (0, 0, 0), (0, 0, 0, 1))


def test_bean_body_keeps_mass_and_clump_inertia():
    model = build_bean_model(BeanSpec())
    with World() as w:
        body = create_bean_body(w.client, model, BodyCoefficients(1, 1, 0, 0.5, 0.5, 0), position_m=(0, 0, 0.1))
        info = w.client.getDynamicsInfo(body, -1)
    # PyBullet zeroes the mass when the inertia is set alone (beans/body.py); the factory must not.
    assert info[0] == pytest.approx(model.mass_kg)
    assert info[2] == pytest.approx(tuple(model.inertia_kg_m2), rel=1e-6)


def test_pybullet_compound_keeps_only_16_children():
    """The reason bean clumps are capped at 16 spheres and the slide rig's beans share one 16-child shape:
    createCollisionShapeArray silently drops children beyond 16 (the AABB stops at the 16th sphere)."""
    with World() as w:
        c = w.client
        for n, expect_hi_mm in ((16, 5 * 15 + 2), (20, 5 * 15 + 2)):
            shape = c.createCollisionShapeArray(shapeTypes=[c.GEOM_SPHERE] * n, radii=[0.002] * n,
                                                collisionFramePositions=[[0.005 * i, 0, 0] for i in range(n)])
            body = c.createMultiBody(1e-3, shape, useMaximalCoordinates=True)
            assert c.getAABB(body)[1][0] * 1e3 == pytest.approx(expect_hi_mm, abs=0.01)
    with pytest.raises(ValueError, match="16"):
        BeanSpec(n_spheres=20)


def _sphere_rebound_ratio(settings: WorldSettings, *, floor_maximal: bool) -> float:
    """Peak rebound height / drop height of a 5 mm sphere (e = 0.3, floor e = 1, so e_pair = 0.3) dropped 100 mm."""
    radius, drop = 0.005, 0.1
    with World(settings) as w:
        c = w.client
        floor = c.createMultiBody(0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.2, 0.2, 0.01]),
                                  basePosition=[0, 0, -0.01], useMaximalCoordinates=floor_maximal)
        ball = c.createMultiBody(1e-3, c.createCollisionShape(c.GEOM_SPHERE, radius=radius),
                                 basePosition=[0, 0, radius + drop], useMaximalCoordinates=True)
        c.changeDynamics(ball, -1, restitution=0.3, lateralFriction=0.0)
        c.changeDynamics(floor, -1, restitution=1.0, lateralFriction=0.0)
        peak, touched = 0.0, False
        for _ in range(int(0.5 / settings.time_step_s)):
            c.stepSimulation()
            gap = c.getBasePositionAndOrientation(ball)[0][2] - radius
            touched = touched or gap < 0.001
            if touched:
                if c.getBaseVelocity(ball)[0][2] < 0 and gap > 0.002:
                    break  # falling again after the first rebound
                peak = max(peak, gap)
    return peak / drop


def test_split_impulse_keeps_restitution_exact_with_baumgarte_on():
    """Analytic answer: the rebound height ratio is e^2 = 0.09. The tolerance, 10 %, covers the 1 ms step's
    discretisation of the impact (the sphere meets the floor up to one step early, and speculative contacts
    stop it short by up to g dt^2); measured 0.085. Without split impulse the same world gives 0.19 (ERP feeds
    the impact's penetration back as velocity), and a multibody floor falls back to that path."""
    base = dict(time_step_s=1e-3, contact_erp=0.2, solver_iterations=50)
    split = _sphere_rebound_ratio(WorldSettings(split_impulse=True, **base), floor_maximal=True)
    assert split == pytest.approx(0.09, rel=0.10)
    inflated = _sphere_rebound_ratio(WorldSettings(split_impulse=False, **base), floor_maximal=True)
    assert inflated > 1.5 * 0.09
    multibody_floor = _sphere_rebound_ratio(WorldSettings(split_impulse=True, **base), floor_maximal=False)
    assert multibody_floor > 1.5 * 0.09


def test_solver_residual_threshold_is_validated():
    with pytest.raises(ValueError, match="solver_residual_threshold"):
        WorldSettings(solver_residual_threshold=-1.0)


def _box_slide_m(settings: WorldSettings, tilt_deg: float, *, floor_maximal: bool) -> float:
    """How far a 10 mm cube (pair friction 0.5) slides in 1 s on a plane tilted by tilt_deg (gravity tilted)."""
    with World(settings) as w:
        c = w.client
        g, tilt = settings.gravity_m_s2, math.radians(tilt_deg)
        c.setGravity(g * math.sin(tilt), 0.0, -g * math.cos(tilt))
        floor = c.createMultiBody(0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[2, 2, 0.01]),
                                  basePosition=[0, 0, -0.01], useMaximalCoordinates=floor_maximal)
        box = c.createMultiBody(1e-3, c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.005] * 3),
                                basePosition=[0, 0, 0.005], useMaximalCoordinates=True)
        c.changeDynamics(floor, -1, lateralFriction=1.0, restitution=0.0)
        c.changeDynamics(box, -1, lateralFriction=0.5, restitution=0.0)  # Bullet multiplies: pair mu 0.5
        for _ in range(int(1.0 / settings.time_step_s)):
            c.stepSimulation()
        return c.getBasePositionAndOrientation(box)[0][0]


def test_rigid_floor_holds_below_the_friction_angle_at_the_repose_settings():
    """Analytic answer: below atan(0.5) = 26.57 deg a block does not move; above it, it slides
    g (sin - mu cos) t^2 / 2. At the repose rig's settings (dt 1 ms, contact ERP 0.2) a rigid-body floor holds
    the block at 26 deg (measured 0.37 mm in 1 s: the contact's settling; 1 mm allowed) and lets it slide at
    30 deg within 5 % of the analytic 329 mm (measured 318 mm, i.e. mu 0.503). A multibody floor, which
    PyBullet solves in its multibody solver, lets it creep 6 mm at 26 deg (0.2 mm at dt 0.5 ms): the
    reason the repose rig's floor is a rigid body."""
    settings = WorldSettings(time_step_s=1e-3, contact_erp=0.2, solver_iterations=50,
                             contact_breaking_threshold_m=3e-4)
    assert abs(_box_slide_m(settings, 26.0, floor_maximal=True)) < 1e-3
    tilt = math.radians(30.0)
    analytic = settings.gravity_m_s2 * (math.sin(tilt) - 0.5 * math.cos(tilt)) / 2
    assert _box_slide_m(settings, 30.0, floor_maximal=True) == pytest.approx(analytic, rel=0.05)
    assert _box_slide_m(settings, 26.0, floor_maximal=False) > 3e-3
