"""Bullet's per-contact combination rules, checked by experiment, and the per-pair solve."""
import math

import pytest

from beans import ContactPair, ContactParams, UnrepresentableContact, solve_body_coefficients
from rigs.world import World, WorldSettings

DT = 1e-4


def _plate(c, **dyn):
    plate = c.createMultiBody(0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[1, 1, 0.005]),
                              basePosition=[0, 0, -0.005])
    c.changeDynamics(plate, -1, **dyn)
    return plate


def _free(c, shape, mass, pos, **dyn):
    body = c.createMultiBody(mass, shape, basePosition=pos, useMaximalCoordinates=True)
    c.changeDynamics(body, -1, linearDamping=0, angularDamping=0,
                     activationState=c.ACTIVATION_STATE_DISABLE_SLEEPING, **dyn)
    return body


def _slide_distance(f0, f1, tilt_deg, seconds=0.5):
    """A 10 mm cube on a plate with gravity tilted by tilt_deg: distance slid, m."""
    with World(WorldSettings(time_step_s=DT, gravity_m_s2=9.81)) as w:
        c = w.client
        t = math.radians(tilt_deg)
        c.setGravity(9.81 * math.sin(t), 0, -9.81 * math.cos(t))
        _plate(c, lateralFriction=f1, restitution=0.0)
        box = _free(c, c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.005] * 3), 1e-3, [0, 0, 0.005],
                    lateralFriction=f0, restitution=0.0)
        for _ in range(int(seconds / DT)):
            c.stepSimulation()
        return c.getBasePositionAndOrientation(box)[0][0]


def test_friction_combines_as_product():
    # f0 = 0.8, f1 = 0.5: product 0.4 -> onset at 21.8 deg; the mean (0.65 -> 33 deg) or the minimum
    # (0.5 -> 26.6 deg) would both hold the cube at 23.5 deg.
    assert abs(_slide_distance(0.8, 0.5, 20.0)) < 1e-4
    assert _slide_distance(0.8, 0.5, 23.5) > 5e-3


def test_restitution_combines_as_product():
    with World(WorldSettings(time_step_s=DT)) as w:
        c = w.client
        _plate(c, restitution=0.8)
        r = 0.003
        ball = _free(c, c.createCollisionShape(c.GEOM_SPHERE, radius=r), 1e-4, [0, 0, r + 0.1], restitution=0.5)
        v_in = None
        for _ in range(int(0.5 / DT)):
            before = c.getBaseVelocity(ball)[0][2]
            c.stepSimulation()
            after = c.getBaseVelocity(ball)[0][2]
            if after > 0 > before:
                v_in, v_out = before, after
                break
    # 0.5 x 0.8 = 0.4; the mean (0.65) or the minimum (0.5) are far outside the 0.01 tolerance, which covers
    # the one step of gravity (g dt / v = 0.07 %) and the solver's residual.
    assert v_out / -v_in == pytest.approx(0.4, abs=0.01)


def test_rolling_friction_combines_as_r0_f1_plus_r1_f0():
    r0, f0, r1, f1 = 1e-4, 0.5, 2e-4, 0.8
    R, v0 = 0.003, 0.3
    with World(WorldSettings(time_step_s=DT)) as w:
        c = w.client
        _plate(c, lateralFriction=f1, rollingFriction=r1, restitution=0.0)
        ball = _free(c, c.createCollisionShape(c.GEOM_SPHERE, radius=R), 1e-4, [0, 0, R],
                     lateralFriction=f0, rollingFriction=r0, restitution=0.0)
        c.resetBaseVelocity(ball, [v0, 0, 0], [0, v0 / R, 0])
        for _ in range(int(2.0 / DT)):
            c.stepSimulation()
        x = c.getBasePositionAndOrientation(ball)[0][0]
        v = c.getBaseVelocity(ball)[0][0]
    rho = r0 * f1 + r1 * f0  # 1.8e-4 m
    # A rolling sphere with a constant resisting torque rho * m g decelerates at rho g / (1.4 R), so it stops
    # after 1.4 R v0^2 / (2 rho g) = 107 mm. The mean rule (1.5e-4 m) would give 128 mm; 3 % covers the
    # time discretisation (measured 0.8 % at dt = 0.1 ms).
    assert abs(v) < 1e-6
    assert x == pytest.approx(1.4 * R * v0 ** 2 / (2 * rho * 9.81), rel=0.03)


def _params(bb, bs):
    return ContactParams(bean_bean=ContactPair(*bb), bean_steel=ContactPair(*bs))


@pytest.mark.parametrize("bb,bs", [
    ((0.39, 0.53, 0.092), (0.445, 0.452, 0.091)),   # the paper's calibrated values
    ((0.2, 0.1, 0.0), (0.9, 1.2, 0.3)),
    ((1.0, 2.0, 0.01), (0.3, 0.3, 0.2)),
])
def test_solve_reproduces_every_pair(bb, bs):
    R = 2.85e-3
    coeffs = solve_body_coefficients(_params(bb, bs), R)
    got = coeffs.pair_values()
    for name, pair in (("bean_bean", bb), ("bean_steel", bs)):
        assert got[name]["restitution"] == pytest.approx(pair[0], rel=1e-12)
        assert got[name]["friction"] == pytest.approx(pair[1], rel=1e-12)
        assert got[name]["rolling_friction_m"] == pytest.approx(pair[2] * R, rel=1e-12, abs=1e-18)


def test_single_bean_worlds_solve_even_with_zero_friction():
    coeffs = solve_body_coefficients(_params((0.5, 0.0, 0.0), (0.445, 0.0, 0.091)), 2.85e-3,
                                     bean_bean_contacts=False)
    bs = coeffs.pair_values()["bean_steel"]
    assert bs["friction"] == 0.0 and bs["restitution"] == pytest.approx(0.445)
    assert bs["rolling_friction_m"] == pytest.approx(0.091 * 2.85e-3)


def test_impossible_requests_are_refused_with_reason():
    with pytest.raises(UnrepresentableContact, match="bean_bean.static_friction = 0"):
        solve_body_coefficients(_params((0.5, 0.0, 0.0), (0.5, 0.4, 0.0)), 2.85e-3)
    # Bean-bean rolling friction needs r_b > 0, which already gives bean-steel r_b * f_s: a smaller
    # bean-steel rolling friction would need a negative steel coefficient.
    with pytest.raises(UnrepresentableContact, match="smallest reproducible bean_steel.rolling_friction"):
        solve_body_coefficients(_params((0.5, 0.1, 0.2), (0.5, 1.0, 0.0)), 2.85e-3)


def test_a_rig_reports_an_unrepresentable_point_as_a_failed_run():
    """A design point PyBullet cannot represent (a CCD's axial point can be one) is a failed run with the
    reason, so a sweep lists it instead of crashing; it never reaches the engine."""
    from rigs import ReposeRig
    obs = ReposeRig(n_seeds=10).run(_params((0.5, 0.1, 0.2), (0.5, 1.0, 0.0)), seed=0)
    assert not obs.ok and obs.values == {}
    assert obs.reason.startswith("not representable in PyBullet") and "bean_steel.rolling_friction" in obs.reason
