"""History matching on functions whose answer is known: a linear mean with run noise, as a heap's angle."""
import math

import numpy as np
import pytest

from tests.helpers import BOUNDS, NAMES, SLOPE, noisy_angle
from calibration.stats.history_matching import history_match, maximin_subset, space_filling
from calibration.stats.match_set import point_answer, principal_axes

@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_truth_stays_in_the_set_and_the_set_pins_the_gradient(seed):
    """A heap-like simulator (one run scatters 1.8 deg): the true point is never ruled out, the waves shrink
    the set below 3/4 of the box (40 trials: median 0.41, 90th percentile 0.72, with the run scatter taken at its
    80 % upper bound from wave 1's three replicate pairs), and its narrowest axis is the gradient's direction (what the angle pins),
    within 25 deg (the set is cut by the box's faces, which tilts its axes a little)."""
    mean, simulate = noisy_angle(1.8, seed)
    truth = np.array([0.45, 0.47, 0.09])
    target = float(mean(truth[None, :])[0])
    res = history_match(simulate, NAMES, BOUNDS, target, obs_sd=0.5, wave_sizes=(10, 8, 8), seed=seed,
                        check_emulators=seed == 0)
    assert res.contains(truth)[0]  # not ruled out by any wave
    if seed == 0:
        # The mean is linear: a quadratic fits it as well as the GP; both predict left-out points to about the
        # run scatter (1.8) and cover most of them within 2 sd.
        check = res.emulator_check["value"]
        for kind in ("gp", "quadratic"):
            assert 1.2 <= check[kind]["rmse"] <= 3.0 and check[kind]["coverage"] >= 0.75
    assert res.fraction < 0.75
    narrow = np.array([principal_axes(res)[0]["direction"][n] for n in NAMES])
    cos = abs(narrow @ SLOPE) / np.linalg.norm(SLOPE)
    assert math.degrees(math.acos(min(cos, 1.0))) < 25.0
    x, how = point_answer(res)
    assert abs(float(mean(x[None, :])[0]) - target) < 3 * 0.5 + 1.0
    assert how.startswith("the member nearest the centroid of the members")


def test_a_target_outside_the_models_reach_rules_out_everything():
    mean, simulate = noisy_angle(0.5, 0)
    res = history_match(simulate, NAMES, BOUNDS, 60.0, obs_sd=0.5, wave_sizes=(10, 6), seed=0)
    assert res.fraction == 0.0 and "ruled out" in res.stop_reason
    with pytest.raises(ValueError, match="empty"):
        point_answer(res)


def test_waves_are_seeded_and_spread():
    a = space_filling(8, BOUNDS, 3)
    assert np.array_equal(a, space_filling(8, BOUNDS, 3))
    assert np.all((a >= BOUNDS[:, 0]) & (a <= BOUNDS[:, 1]))
    # Latin hypercube: one point in each eighth of every parameter's range.
    for i in range(3):
        bins = np.floor((a[:, i] - BOUNDS[i, 0]) / (BOUNDS[i, 1] - BOUNDS[i, 0]) * 8).astype(int)
        assert sorted(bins) == list(range(8))
    cloud = space_filling(500, BOUNDS, 4)
    pick = maximin_subset(cloud, 4, BOUNDS, a)
    unit = lambda p: (p - BOUNDS[:, 0]) / (BOUNDS[:, 1] - BOUNDS[:, 0])
    # The first pick is the cloud point farthest from every point already run.
    d_first = np.min(np.linalg.norm(unit(pick[0])[None] - unit(a), axis=1))
    d_all = np.min(np.linalg.norm(unit(cloud)[:, None] - unit(a)[None], axis=2), axis=1)
    assert d_first == pytest.approx(d_all.max())


@pytest.mark.parametrize("seed", [0, 1])
def test_a_second_measurement_pins_what_the_first_leaves_free(seed):
    """Two targets matched jointly: the angle (mostly b) and a bed-drop-like rebound that depends on a alone
    (log scale, 40 % run scatter, 4 runs a point, its mean known to 5 %). Parameter a's plausible range shrinks
    to at most half of what the angle alone leaves, the truth stays in the set, and the joint I is the larger
    of the two targets' at every member."""
    from calibration.stats.history_matching import Target
    mean, simulate_angle = noisy_angle(1.8, seed)
    rng = np.random.default_rng(100 + seed)
    truth = np.array([0.45, 0.47, 0.09])

    def rebound(points):
        return 10.0 * np.exp(2.0 * (np.asarray(points)[:, 0] - 0.3) / 0.3)  # 10 -> 74 mm over a's range

    def simulate(points, wave):
        angles = simulate_angle(points, wave)
        return [{"angle": a, "rebound": list(r * np.exp(rng.normal(0, 0.4, 4)))}
                for a, r in zip(angles, rebound(points))]

    target = float(mean(truth[None, :])[0])
    # What a bench would measure: the mean of log-normal runs, exp(s^2 / 2) above the median.
    measured = float(rebound(truth[None, :])[0]) * math.exp(0.4 ** 2 / 2)
    alone = history_match(simulate_angle, NAMES, BOUNDS, target, obs_sd=0.5, wave_sizes=(10, 8, 8), seed=seed)
    joint = history_match(simulate, NAMES, BOUNDS,
                          [Target("angle", target, 0.5), Target("rebound", measured, 0.05 * measured, log=True)],
                          wave_sizes=(10, 8, 8), seed=seed)
    width = lambda r: r.ranges()["a"][1] - r.ranges()["a"][0]
    assert width(joint) <= 0.5 * width(alone)
    assert joint.contains(truth)[0]
    assert np.allclose(joint.implausibility, np.maximum(joint.by_target["angle"], joint.by_target["rebound"]))
    assert joint.waves[0].to_dict()["targets"]["rebound"]["runs"] == 4 * 13  # 10 points + 3 replicated


def test_targets_are_checked():
    from calibration.stats.history_matching import Target
    with pytest.raises(ValueError, match="rebound.*must be > 0"):
        Target("rebound", 0.0, log=True)
    with pytest.raises(ValueError, match="own name"):
        history_match(lambda p, w: [], NAMES, BOUNDS, [Target("a", 1.0), Target("a", 2.0)])


def test_the_heldout_widening_makes_an_emulator_as_unsure_as_its_left_out_errors():
    """heldout_variance_scale: errors within what their variances say leave the emulator alone; errors larger
    than that widen it exactly as far as makes the mean standardised squared error 1."""
    from calibration.stats.mean_emulator import heldout_variance_scale
    calm = [(0.5, 1.0, 0.2), (-0.8, 1.0, 0.2), (0.3, 1.0, 0.2)]
    assert heldout_variance_scale(calm) == 1.0 and heldout_variance_scale([]) == 1.0
    wild = [(3.0, 1.0, 0.2), (-2.5, 0.5, 0.2), (0.2, 1.0, 0.2)]
    s = heldout_variance_scale(wild)
    assert s > 1.0
    assert np.mean([e * e / (s * v + own) for e, v, own in wild]) == pytest.approx(1.0, rel=1e-6)


def test_the_median_rule_widens_for_the_many_not_for_a_few_wild_points():
    """The robust rule (WIDENING_RULES' "median"): the median standardised squared error is made chi2(1)'s median,
    0.455, so three wild points of nineteen (z 3) widen by the mean rule and not by the median one, while errors
    that are all twice their sd widen by both (by the median rule to exactly (4 - 0.455 own) / (0.455 v))."""
    from scipy.stats import chi2

    from calibration.stats.history_matching import Target
    from calibration.stats.mean_emulator import heldout_variance_scale
    calm = [(0.5 * (-1) ** k, 1.0, 0.0) for k in range(16)]           # z 0.5: under what their variances say
    few_wild = calm + [(3.0, 1.0, 0.0)] * 3
    assert heldout_variance_scale(few_wild, "mean") > 1.5
    assert heldout_variance_scale(few_wild, "median") == 1.0
    all_wide = [(2.0 * (-1) ** k, 1.0, 0.2) for k in range(19)]
    med = chi2.ppf(0.5, 1)
    assert heldout_variance_scale(all_wide, "median") == pytest.approx((4.0 - med * 0.2) / med, rel=1e-6)
    assert heldout_variance_scale(all_wide, "mean") == pytest.approx(4.0 - 0.2, rel=1e-6)
    with pytest.raises(ValueError, match="widening rule = 'max': must be one of mean, median"):
        heldout_variance_scale(calm, "max")
    with pytest.raises(ValueError, match="widening rule = 'max'"):
        history_match(lambda p, w: [], NAMES, BOUNDS, [Target("a", 1.0)], widening_rule="max")


def test_a_curved_reading_is_widened_in_the_first_wave_and_every_wave_records_its_widening():
    """A reading with curvature a GP of 11 points cannot know (the first wave): its held-out errors exceed its
    variances and the emulator is widened (scale > 1.5; the run scatter is 0.3 against a 20-unit swing); switched
    off, no wave widens. Rates over 60 seeded trials of a lab-like simulator, widened against not:
    bench/bench_heldout_widening.py (BENCHMARKS)."""
    from calibration.stats.history_matching import Target
    rng = np.random.default_rng(3)

    def simulate(points, wave):
        x = (np.asarray(points) - BOUNDS[:, 0]) / (BOUNDS[:, 1] - BOUNDS[:, 0])
        curved = 30 + 20 * np.sin(5 * x[:, 0]) * x[:, 1] + 8 * x[:, 2] ** 2
        return [{"curved": [c + rng.normal(0, 0.3)]} for c in curved]
    res = history_match(simulate, NAMES, BOUNDS, [Target("curved", 40.0, 0.3)], wave_sizes=(8, 6), seed=0)
    scales = [w.var_scale["curved"] for w in res.waves]
    assert scales[0] > 1.5 and all(s >= 1.0 for s in scales)
    off = history_match(simulate, NAMES, BOUNDS, [Target("curved", 40.0, 0.3)], wave_sizes=(8,), seed=0,
                        heldout_widening=False)
    assert off.waves[0].var_scale["curved"] == 1.0


def test_the_waves_rejudge_the_whole_box_unless_nested():
    """Re-judged waves (the default): the set is exactly what the last wave's emulators leave of the cloud, and a
    point an earlier wave ruled out can be in it; nested: a member survives every wave. Rates (truth kept, box
    left) of both over 60 seeded lab-like trials: bench/bench_heldout_widening.py."""
    from calibration.stats.history_matching import CLOUD, joint_implausibility
    from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF
    seed = 1                                    # (seeds 0-3: 0, 241, 203 and 4 points back in the last wave)
    cloud = space_filling(CLOUD, BOUNDS, seed + 1)                      # history_match's cloud
    for nested in (False, True):
        mean, simulate = noisy_angle(1.8, seed)
        target = float(mean(np.array([[0.45, 0.47, 0.09]]))[0])
        res = history_match(simulate, NAMES, BOUNDS, target, obs_sd=0.5, wave_sizes=(10, 8, 8), seed=seed,
                            nested=nested)
        by_wave = [joint_implausibility(w, res.targets, cloud)[0] <= IMPLAUSIBILITY_CUTOFF for w in res.waves]
        members = res.contains(cloud)
        assert res.nested == nested and members.sum() == len(res.plausible)
        assert np.array_equal(members, np.logical_and.reduce(by_wave) if nested else by_wave[-1])
        assert res.fraction == pytest.approx(members.mean())
        back = members & ~np.logical_and.reduce(by_wave[:-1])          # ruled out before, in the set now
        assert (back.sum() > 100) if not nested else not back.any()
