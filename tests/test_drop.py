"""The free-fall rig."""
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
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


def test_a_bean_bouncing_off_the_plates_edge_is_a_rebound_not_a_failure():
    """From 1 m with the paper's bean-steel values (friction makes it tumble) the 12-sphere bean leaves the 1 m
    plate sideways in about 2 of 10 drops (seeds 2 and 3; before, those runs failed as "beans left the world").
    Its rebound is read in flight beside the plate, so it is the rebound the same seed gives on a 5 m plate (the
    same steps until it falls past the edge; the plate's size moves the contact arithmetic in the 15th digit)."""
    paper = ContactParams(ContactPair(0.39, 0.53, 0.092), ContactPair(0.445, 0.452, 0.091))
    for seed in (2, 3):
        small = DropRig(drop_height_mm=1000.0).run(paper, seed=seed)
        large = DropRig(drop_height_mm=1000.0, plate_size_mm=5000.0).run(paper, seed=seed)
        assert small.ok and large.ok, (small.reason, large.reason)
        assert small.values["rebound_mm"] == pytest.approx(large.values["rebound_mm"], rel=1e-9)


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


@pytest.mark.parametrize("e", [0.3, 0.6])
def test_sphere_dropped_on_the_top_of_a_bed_sphere_rebounds_to_e_squared_h(e):
    """A head-on impact on a glued bean of the bed: the bean-bean restitution alone sets the rebound, e^2 H
    from the bed's top (the same 1 % as on the plate: exact restitution at ERP 0, sampling and phase jitter)."""
    from rigs import BedDropRig
    rig = BedDropRig(bean=SPHERE, aim="centre", bed_size_mm=40.0)
    params = ContactParams(ContactPair(e, 0.0, 0.0), ContactPair(0.9, 0.0, 0.0))
    obs = rig.run(params, seed=0)
    assert obs.ok, obs.reason
    assert obs.values["rebound_mm"] == pytest.approx(e * e * 360.0, rel=0.01)


def test_bean_bed_drop_follows_bean_bean_restitution_not_the_plates():
    """Default 12-sphere beans, released at random over the bed, 8 paired seeds. Raising the bean-bean
    restitution 0.3 -> 0.6 must raise the mean rebound by more than 2x (head-on it would be 4x; spin and
    oblique impacts on the rounded bed take a share), and the plate's restitution must not matter: with the
    bed dense, the plate under it is never hit (the same seeds give the same rebounds to 1e-9)."""
    from rigs import BedDropRig
    rig = BedDropRig(bed_size_mm=60.0)

    def rebounds(e_bb, e_bs):
        runs = [rig.run(ContactParams(ContactPair(e_bb, 0.5, 0.05), ContactPair(e_bs, 0.45, 0.09)), seed=s)
                for s in range(8)]
        assert all(r.ok for r in runs), [r.reason for r in runs]
        return np.array([r.values["rebound_mm"] for r in runs])

    low, high = rebounds(0.3, 0.45), rebounds(0.6, 0.45)
    assert high.mean() > 2.0 * low.mean()
    assert np.allclose(rebounds(0.3, 0.7), low, rtol=0, atol=1e-9)


def test_bed_drop_setup_names_the_field():
    from rigs import BedDropRig
    with pytest.raises(ValueError, match=r"bed_drop.aim = 'middle': must be 'random' or 'centre'"):
        BedDropRig(aim="middle")
    with pytest.raises(ValueError, match="bed_size_mm"):
        BedDropRig(bed_size_mm=5.0)
