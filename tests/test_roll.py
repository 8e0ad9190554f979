"""The incline roll rig."""
import math

import pytest

from beans import BeanSpec, ContactPair, ContactParams
from rigs import RollRig, check_rig

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)


def _params(mu_r):
    return ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.445, 0.452, mu_r))


def test_distance_falls_as_rolling_friction_rises():
    rig = RollRig()
    distances = [rig.run(_params(mu), seed=0).values["roll_distance_mm"] for mu in (0.06, 0.09, 0.12)]
    assert distances[0] > distances[1] > distances[2] > 0
    # At constant resisting torque the plane distance goes as 1/mu_r: 0.06 -> 0.12 should about halve it.
    assert 1.8 < distances[0] / distances[2] < 3.0


def test_eq10_is_an_upper_bound_that_a_sphere_approaches_on_a_shallow_incline():
    # For a sphere (R = its radius) with Bullet's rolling friction mu_r R, eq. (10) is the exact energy
    # balance except for the energy lost where the incline meets the plane, which only shortens L: so
    # X_eq10 >= mu_r, and at 5 deg the loss is small (measured 4-5 %, hence 8 %).
    for mu in (0.02, 0.04):
        obs = RollRig(bean=SPHERE, incline_deg=5.0).run(_params(mu), seed=0)
        assert obs.ok, obs.reason
        x = obs.values["rolling_friction_eq10"]
        assert mu <= x <= mu * 1.08
        ideal_l = 50.0 * (math.sin(math.radians(5)) / mu - math.cos(math.radians(5)))
        assert obs.values["roll_distance_mm"] == pytest.approx(ideal_l, rel=0.1)


def test_roll_contract_and_failures():
    check_rig(RollRig(), _params(0.09), seeds=(0,))
    slow = RollRig(max_time_s=0.3).run(_params(0.06), seed=0)
    assert slow.status == "failed" and "still moving" in slow.reason
    with pytest.raises(ValueError, match="incline_deg"):
        RollRig(incline_deg=80)
