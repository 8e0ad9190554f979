"""The free-fall rig."""
from dataclasses import dataclass
from typing import ClassVar

import pytest

from beans import BeanSpec, ContactPair, ContactParams
from rigs import DropRig, Rig, SimulationFailure, check_rig

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)


@pytest.mark.parametrize("e", [0.3, 0.445, 0.6])
def test_sphere_rebounds_to_e_squared_h(e):
    rig = DropRig(bean=SPHERE)
    params = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(e, 0.0, 0.0))
    obs = rig.run(params, seed=0)
    assert obs.ok, obs.reason
    # With contact ERP 0 Bullet's restitution is exact to 0.3 % in speed; the peak is sampled once a step
    # (0.1 ms: < 0.01 mm near the apex) and the release is raised by < 0.3 mm of phase jitter. 1 % in height
    # covers all three with margin; PyBullet's default ERP would give +20-30 % and fail.
    assert obs.values["rebound_mm"] == pytest.approx(e * e * 360.0, rel=0.01)
    assert obs.values["restitution_eq7"] == pytest.approx(e, rel=0.005)


def test_bean_drop_passes_the_rig_contract(drop_params):
    rig = DropRig()
    first, second = check_rig(rig, drop_params, seeds=(0, 1))
    assert first.values != second.values  # different orientations bounce differently
    assert 0 < first.values["rebound_mm"] < 360
    assert first.setup["drop_height_mm"] == 360.0 and first.setup["bean"]["n_spheres"] == 12
    assert first.metadata["first_impact_s"] == pytest.approx((2 * 0.36 / 9.81) ** 0.5, abs=0.01)


def test_drop_setup_validation():
    with pytest.raises(ValueError, match="drop_height_mm"):
        DropRig(drop_height_mm=-5)


@dataclass(frozen=True)
class _ExplodingRig(Rig):
    name: ClassVar[str] = "exploding"
    observables: ClassVar[tuple[str, ...]] = ("x",)
    mode: str = "raise"

    def _simulate(self, params, seed):
        if self.mode == "raise":
            raise SimulationFailure("energy rose to 1.5 x its initial value")
        return {"x": float("nan")}, {}


def test_failed_runs_carry_reason_and_no_number(drop_params):
    obs = _ExplodingRig().run(drop_params, seed=3)
    assert obs.status == "failed" and "energy rose" in obs.reason and obs.values == {}
    nan = _ExplodingRig(mode="nan").run(drop_params, seed=3)
    assert nan.status == "failed" and "non-finite" in nan.reason and nan.values == {}
    with pytest.raises(AssertionError, match="failed"):
        check_rig(_ExplodingRig(), drop_params)
