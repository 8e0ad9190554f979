"""The trimmed mean of runs that catch (rules.trimmed_mean_and_se, rigs.trimmed): its location is scipy's, its
standard error Yuen's, it describes its own scatter on samples with a catching tail, and the waves use it on both
sides -- the lab's runs and the model's -- for the bed tests that declare it, and nowhere else."""
import math

import numpy as np
import pytest
from scipy import stats

from calibration.stats.mean_emulator import ConditionEmulator, mean_and_se, pooled_run_scatter
from calibration.stats.rules import TRIM_SHARE, summarize, trimmed_mean_and_se
from rigs import trimmed
from tests.helpers import SILO_PARAMS


def _catching(rng, n, catch=0.15, tail=12.0):
    """Onset-like runs: normal(40, 2.5) deg, and with probability ``catch`` a run that catches, late by Exp(tail)."""
    v = rng.normal(40.0, 2.5, n)
    return v + (rng.random(n) < catch) * rng.exponential(tail, n)


@pytest.mark.parametrize("n", [10, 27, 75])
def test_location_is_scipys_trimmed_mean_and_se_is_yuens(n):
    rng = np.random.default_rng(n)
    a, b = _catching(rng, n), _catching(rng, n) + 3.0
    (ma, sa), (mb, sb) = trimmed_mean_and_se(a), trimmed_mean_and_se(b)
    assert ma == pytest.approx(stats.trim_mean(a, TRIM_SHARE), rel=1e-12)
    # scipy's Yuen test (ttest_ind with trim) divides the trimmed means' difference by sqrt(d_a + d_b), the same d.
    t = stats.ttest_ind(a, b, trim=TRIM_SHARE).statistic
    assert t == pytest.approx((ma - mb) / math.sqrt(sa ** 2 + sb ** 2), rel=1e-9)


def test_a_sample_too_small_to_trim_is_summarised_as_its_mean():
    v = [1.0, 2.0, 4.0, 9.0]           # floor(0.2 * 4) = 0 runs cut
    s = summarize(v)
    assert trimmed_mean_and_se(v) == pytest.approx((s.mean, s.se))
    assert trimmed_mean_and_se([3.0]) == (3.0, None)


def test_its_se_describes_its_scatter_and_the_tail_costs_it_less_than_the_mean():
    """400 seeded samples of 10 catching runs (the bed roll's runs a point): the sd of the trimmed means across them is
    what their se says (within 15 %: the se of a 10-run sample is itself uncertain by ~25 %, averaged over 400), and
    smaller than the plain means' sd (the catches' count is what moves a plain mean)."""
    rng = np.random.default_rng(7)
    samples = [_catching(rng, 10) for _ in range(400)]
    tm = np.array([trimmed_mean_and_se(s)[0] for s in samples])
    se = np.array([trimmed_mean_and_se(s)[1] for s in samples])
    plain = np.array([s.mean() for s in samples])
    assert np.sqrt(np.mean(se ** 2)) == pytest.approx(tm.std(ddof=1), rel=0.15)
    assert tm.std(ddof=1) < 0.8 * plain.std(ddof=1)


def test_the_pooled_scatter_of_trimmed_groups_gives_their_se():
    """pooled_run_scatter(trimmed=True) is the sd that makes run_sd^2 / n each trimmed mean's variance (one group: its
    se^2 n exactly; on the log scale relative to the trimmed mean), so every emulator's per-point noise is right."""
    rng = np.random.default_rng(3)
    g = _catching(rng, 10)
    m, se = trimmed_mean_and_se(g)
    assert pooled_run_scatter([g], False, trimmed=True) == (pytest.approx(se * math.sqrt(10)), 9)
    assert pooled_run_scatter([g], True, trimmed=True)[0] == pytest.approx(se / m * math.sqrt(10))
    assert mean_and_se(g, True, trimmed=True) == pytest.approx((math.log(m), se / m))
    assert pooled_run_scatter([g], False) == (pytest.approx(float(np.std(g, ddof=1))), 9)   # untouched without


def test_an_emulator_of_trimmed_means_is_surer_on_catching_runs():
    """A known linear mean on 9 points, 10 catching runs each: emulating the trimmed means puts each point's noise at
    the trimmed se, and the fitted run scatter is below the plain one's (whose catches' count noise it must carry)."""
    rng = np.random.default_rng(11)
    thetas = np.linspace(0.0, 1.0, 9)[:, None]
    groups = [_catching(rng, 10) + 10.0 * t for t in thetas[:, 0]]
    fit = lambda trim: ConditionEmulator(["x"], [[0.0, 1.0]], False, seed=0, trimmed=trim).fit(thetas, groups)  # noqa: E731
    plain, trim = fit(False), fit(True)
    assert trim.run_sd_ < plain.run_sd_
    truth = 40.0 + 10.0 * 0.5   # the core's mean at 0.5; the trimmed mean sits near it, the plain one a catch above
    assert abs(trim.predict([0.5])[0] - truth) < abs(plain.predict([0.5])[0] - truth)


def test_the_bed_tests_declare_it_and_the_steel_slide_does_not():
    assert trimmed("bed_roll", "roll_time_s") and trimmed("bed_slide", "slide_angle_deg")
    assert not trimmed("slide", "slide_angle_deg") and not trimmed("bed_drop", "rebound_mm")
    assert not trimmed("repose", "repose_deg") and not trimmed("no_such_rig", "roll_time_s")


def test_the_waves_match_the_labs_trimmed_mean_for_the_bed_roll_and_sled():
    from calibration import Condition, MeasurementSet
    from calibration.data.experiment import Experiment
    from calibration.waves.targets import matched_tests
    rng = np.random.default_rng(5)
    sled, roll, drop = (_catching(rng, 30), np.exp(rng.normal(-1.63, 0.01, 20)), rng.normal(60.0, 8.0, 20))
    meas = MeasurementSet({(Condition("bed_slide", ()), "slide_angle_deg"): sled,
                           (Condition("bed_roll", ()), "roll_time_s"): roll,
                           (Condition("bed_drop", (("bed_size_mm", 60.0),)), "rebound_mm"): drop}, "bench")
    by_rig = {t.rig.name: t.target for t in matched_tests(Experiment.paper(), {}, meas)}
    assert by_rig["bed_slide"].trimmed and by_rig["bed_roll"].trimmed and not by_rig["bed_drop"].trimmed
    assert (by_rig["bed_slide"].value, by_rig["bed_slide"].sd) == pytest.approx(trimmed_mean_and_se(sled))
    assert by_rig["bed_drop"].value == pytest.approx(drop.mean())


def test_diagnose_measures_a_bed_sled_by_its_trimmed_mean_and_a_bed_drop_by_its_mean():
    """The same rule in a diagnosis's plan: each condition's measured mean and se are what the waves would take."""
    from calibration import Condition, MeasurementSet
    from calibration.diagnosis.plan import make_plan
    from calibration.stats.mean_emulator import mean_and_se as emulator_scale
    rng = np.random.default_rng(9)
    for rig, obs, key, log in (("bed_slide", "slide_angle_deg", "tilt_rate_deg_s", False),
                               ("bed_drop", "rebound_mm", "drop_height_mm", True)):
        groups = {(Condition(rig, ((key, float(v)),)), obs): _catching(rng, 20) for v in (2, 5, 10)}
        plan = make_plan(MeasurementSet(groups, rig), SILO_PARAMS)
        for k, values in groups.items():
            assert plan.measured[k] == pytest.approx(emulator_scale(values, log, trimmed=rig == "bed_slide"))
            assert (plan.measured[k] != pytest.approx(emulator_scale(values, log))) == (rig == "bed_slide")
