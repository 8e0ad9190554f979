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
    # against 0.29 s; over the default 30 mm: 0.196 and 0.192 s against 0.131 s, effective coefficient 0.43 and 0.42
    # against 0.09).
    params = _params(0.095)
    flat = BedRollRig(bed="flat").run(params, seed=3)
    for seed in (3, 4):
        bed = BedRollRig().run(params, seed=seed)
        assert bed.ok, bed.reason
        assert bed.values["roll_time_s"] > flat.values["roll_time_s"]
        assert bed.values["rolling_friction_incline"] > flat.values["rolling_friction_incline"]


def test_time_rises_with_rolling_friction_far_more_than_with_static_friction_or_restitution():
    # Across the ascent box (rolling 0.065-0.125, static 0.3-0.6, restitution 0.3-0.6), 20 seeds a point
    # (bench/bench_bean_bean_tests.py, "bed_roll 35 deg, 30 mm", 2026-12-25): over the default 30 mm rolling friction
    # moves the log time +0.098 (7.5 run sds of 0.013), static friction -0.031 (the start's slip), restitution +0.001.
    # Three seeds a point (the same three at every point): the se of a difference of two 3-run means is at most
    # 0.011, so the rolling effect must show more than 0.065 (3 se under it); static friction's must stay under half
    # of it and restitution's under a quarter (measured on these seeds: +0.111, -0.025, +0.003).
    seeds = (0, 1, 2)
    rig = BedRollRig()

    def mean_log(params):
        runs = [rig.run(params, seed=s) for s in seeds]
        assert all(r.ok for r in runs), [r.reason for r in runs]
        return sum(math.log(r.values["roll_time_s"]) for r in runs) / len(runs)

    rolling = mean_log(_params(0.125)) - mean_log(_params(0.065))
    static = mean_log(_params(0.095, mu_s=0.6)) - mean_log(_params(0.095, mu_s=0.3))
    restitution = mean_log(_params(0.095, e=0.6)) - mean_log(_params(0.095, e=0.3))
    assert rolling > 0.065
    assert abs(static) < 0.5 * rolling
    assert abs(restitution) < 0.25 * rolling


def test_contract_and_failed_runs():
    check_rig(BedRollRig(run_mm=60.0), _params(0.095), seeds=(0,))
    stuck = BedRollRig(incline_deg=20.0).run(_params(0.125), seed=0)
    assert stuck.status == "failed" and "stopped" in stuck.reason and "steeper incline" in stuck.reason
    slow = BedRollRig(max_time_s=0.1).run(_params(0.095), seed=0)
    assert slow.status == "failed" and "short of the 30 mm mark" in slow.reason


def test_setup_and_bounds_name_the_field():
    with pytest.raises(ValueError, match="bed_roll.incline_deg"):
        BedRollRig(incline_deg=10.0)
    with pytest.raises(ValueError, match="bed_roll.bed_width_mm"):
        BedRollRig(bed_width_mm=15.0)
    with pytest.raises(ValueError, match="bed_roll.bed = 'steel'"):
        BedRollRig(bed="steel")
    bounds = BedRollRig().measurement_bounds()["roll_time_s"]
    # No roll beats a frictionless slide: 30 mm at 35 deg takes at least sqrt(2 d / (g sin beta)) = 0.103 s.
    assert bounds.violation(0.100) and not bounds.violation(0.106)
