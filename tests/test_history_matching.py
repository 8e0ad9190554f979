"""History matching on functions whose answer is known: a linear mean with run noise, as a heap's angle."""
import math

import numpy as np
import pytest

from calibration.history_matching import history_match, maximin_subset, point_answer, principal_axes, space_filling

NAMES = ("a", "b", "c")
BOUNDS = np.array([[0.3, 0.6], [0.3, 0.6], [0.05, 0.13]])
SLOPE = np.array([10.0, 15.0, 5.0])  # deg per box width: b matters most, c least


def noisy_angle(noise_sd, seed):
    rng = np.random.default_rng(seed)

    def mean(points):
        unit = (np.asarray(points) - BOUNDS[:, 0]) / (BOUNDS[:, 1] - BOUNDS[:, 0])
        return 20.0 + unit @ SLOPE

    def simulate(points, wave):
        return list(mean(points) + rng.normal(0, noise_sd, len(points)))
    return mean, simulate


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_truth_stays_in_the_set_and_the_set_pins_the_gradient(seed):
    """A heap-like simulator (one run scatters 1.8 deg): the true point is never ruled out, the waves shrink
    the set below half the box, and its narrowest axis is the gradient's direction (what the angle pins),
    within 25 deg (the set is cut by the box's faces, which tilts its axes a little)."""
    mean, simulate = noisy_angle(1.8, seed)
    truth = np.array([0.45, 0.47, 0.09])
    target = float(mean(truth[None, :])[0])
    res = history_match(simulate, NAMES, BOUNDS, target, obs_sd=0.5, wave_sizes=(10, 8, 8), seed=seed)
    assert res.contains(truth)[0]  # not ruled out by any wave
    assert res.fraction < 0.5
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
