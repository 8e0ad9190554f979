"""The roll down an incline of glued beans (rigs/bed_roll.py), on the default 12-sphere bean unless a check needs a
sphere."""
import math

import pytest

from beans import BeanSpec, ContactPair, ContactParams
from rigs import RIGS, check_rig

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
BedRollRig = RIGS["bed_roll"]


def _params(mu_r, mu_s=0.45, e=0.43):
    return ContactParams(ContactPair(e, mu_s, mu_r), ContactPair(0.445, 0.452, 0.091))


@pytest.mark.parametrize("incline", [25.0, 50.0])
def test_energy_balance_is_exact_for_a_sphere_on_a_flat_bean_surface(incline):
    # A sphere rolling without slip on a flat surface with Bullet's rolling friction mu_r R (both bodies the
    # beans' coefficients: the bean-bean pair) has the constant deceleration torque the derived reading assumes,
    # so it returns mu_r. Measured within 1 % at 25-50 deg (the mark's crossing time is interpolated between state
    # checks, 1 ms apart, on a ~0.3 s roll); 2 % allows for that and the sphere's 1 um drop onto the surface.
    for mu in (0.05, 0.15):
        obs = BedRollRig(bed="flat", bean=SPHERE, incline_deg=incline, run_mm=150.0).run(_params(mu), seed=0)
        assert obs.ok, obs.reason
        assert obs.values["rolling_friction_incline"] == pytest.approx(mu, rel=0.02)


def test_the_bed_only_takes_energy():
    # Riding over the bed beans' ends can only lose energy: the time on the bed is longer than on a flat
    # bean-coated plate at the same values and the effective coefficient higher (measured over 150 mm: 0.53 s
    # against 0.29 s; over the default 40 mm: 0.25 and 0.24 s against 0.15 s, effective coefficient 0.47 against 0.09).
    params = _params(0.095)
    flat = BedRollRig(bed="flat").run(params, seed=3)
    for seed in (3, 4):
        bed = BedRollRig().run(params, seed=seed)
        assert bed.ok, bed.reason
        assert bed.values["roll_time_s"] > flat.values["roll_time_s"]
        assert bed.values["rolling_friction_incline"] > flat.values["rolling_friction_incline"]


def test_time_rises_with_rolling_friction_far_more_than_with_static_friction():
    # Across the ascent box (rolling 0.065-0.125, static 0.3-0.6), 20 seeds a point (bench/bench_bean_bean_tests.py,
    # 2026-12-25): over the default 40 mm rolling friction moves the log time +0.133 (6.7 run sds of 0.020), static
    # friction +0.006 (0.3 sd). Three seeds a point: the rolling effect is then ~8 se (se of a difference of two
    # 3-run means 0.016), so a mean over the same seeds must show more than 0.08 (3 se under it); the static one
    # must stay under half of the rolling one (it is a twentieth).
    seeds = (0, 1, 2)
    rig = BedRollRig()

    def mean_log(params):
        runs = [rig.run(params, seed=s) for s in seeds]
        assert all(r.ok for r in runs), [r.reason for r in runs]
        return sum(math.log(r.values["roll_time_s"]) for r in runs) / len(runs)

    rolling = mean_log(_params(0.125)) - mean_log(_params(0.065))
    static = mean_log(_params(0.095, mu_s=0.6)) - mean_log(_params(0.095, mu_s=0.3))
    assert rolling > 0.08
    assert abs(static) < 0.5 * rolling


def test_contract_and_failed_runs():
    check_rig(BedRollRig(run_mm=60.0), _params(0.095), seeds=(0,))
    stuck = BedRollRig(incline_deg=20.0).run(_params(0.125), seed=0)
    assert stuck.status == "failed" and "stopped" in stuck.reason and "steeper incline" in stuck.reason
    slow = BedRollRig(max_time_s=0.1).run(_params(0.095), seed=0)
    assert slow.status == "failed" and "short of the 40 mm mark" in slow.reason


def test_setup_and_bounds_name_the_field():
    with pytest.raises(ValueError, match="bed_roll.incline_deg"):
        BedRollRig(incline_deg=10.0)
    with pytest.raises(ValueError, match="bed_roll.bed_width_mm"):
        BedRollRig(bed_width_mm=15.0)
    with pytest.raises(ValueError, match="bed_roll.bed = 'steel'"):
        BedRollRig(bed="steel")
    bounds = BedRollRig().measurement_bounds()["roll_time_s"]
    # No roll beats a frictionless slide: 40 mm at 35 deg takes at least sqrt(2 d / (g sin beta)) = 0.119 s.
    assert bounds.violation(0.115) and not bounds.violation(0.125)
