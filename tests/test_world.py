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
