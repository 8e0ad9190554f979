"""The emulator of a condition's mean: its predictive variance is that of the mean, not one run's scatter.

A synthetic stochastic simulator with a known mean function and known run scatter stands in for a rig (the
12-sphere bean's drops scatter ~30 %); the GUIDE's warning is that a GP with a white-noise kernel returns one
run's scatter from predict(return_std=True). These tests fail if that comes back."""
import math

import numpy as np
import pytest

from calibration.stats.mean_emulator import ConditionEmulator, mean_and_se, pooled_run_scatter, replicates_agree_exactly

THETA = np.linspace(0.3, 0.6, 7)[:, None]


def _runs(n, rel_sd, seed, zeros=0):
    """Rebound-like runs: mean 100 (theta / 0.45)^2 mm, log-normal relative scatter rel_sd; ``zeros`` runs of 0
    at every point (a bean that tumbled flat)."""
    rng = np.random.default_rng(seed)
    groups = []
    for t in THETA[:, 0]:
        v = 100 * (t / 0.45) ** 2 * np.exp(rng.normal(0, rel_sd, n))
        groups.append(np.concatenate([v, np.zeros(zeros)]))
    return groups


@pytest.mark.parametrize("n", [4, 8])
def test_predictive_sd_is_that_of_the_mean(n):
    """30 % scatter a run, n runs a point: the mean of a point is known to 0.3 / sqrt(n) (relative), and a GP
    pooling 7 smooth points knows it better still; one run's 0.3 would mean the noise leaked into the mean."""
    from scipy.stats import chi2
    emu = ConditionEmulator(["x"], [(0.3, 0.6)], transform_log=True, seed=0).fit(THETA, _runs(n, 0.3, 1))
    # The pooled estimate of one run's relative sd (sqrt(exp(0.09) - 1) = 0.307 for a log-normal 0.3) lies in
    # its own 99.8 % sampling interval over 7 (n - 1) degrees of freedom.
    dof, true_sd = 7 * (n - 1), math.sqrt(math.exp(0.09) - 1)
    assert emu.run_dof_ == dof
    assert math.sqrt(chi2.ppf(0.001, dof) / dof) < emu.run_sd_ / true_sd < math.sqrt(chi2.ppf(0.999, dof) / dof)
    sds = [math.sqrt(emu.predict(t)[1]) for t in THETA]
    assert max(sds) < 1.5 * emu.run_sd_ / math.sqrt(n) and max(sds) < 0.3 / 2
    # And it is right about the mean: within 3 of its own standard errors at every design point.
    for t, sd in zip(THETA, sds):
        truth = math.log(100 * (t[0] / 0.45) ** 2 * math.exp(0.3 ** 2 / 2))  # the mean of a log-normal
        assert abs(emu.predict(t)[0] - truth) < 3 * sd + 0.02


def test_without_replicates_the_scatter_is_estimated_then_left_out():
    """One run a point at 25 points: a white-noise term estimates the 30 % scatter, then leaves the kernel."""
    theta = np.linspace(0.3, 0.6, 25)[:, None]
    rng = np.random.default_rng(4)
    groups = [np.array([100 * (t / 0.45) ** 2 * math.exp(rng.normal(0, 0.3))]) for t in theta[:, 0]]
    emu = ConditionEmulator(["x"], [(0.3, 0.6)], transform_log=True, seed=0).fit(theta, groups)
    assert 0.15 < emu.run_sd_ < 0.45 and emu.run_dof_ == 0
    # Well below one run's 0.3 everywhere (a leaked white-noise term would put it above 0.3): the ends of the
    # range rest on fewer neighbours than the middle.
    sds = [math.sqrt(emu.predict(t)[1]) for t in THETA]
    assert max(sds) < 0.7 * 0.3 and max(sds[1:-1]) < 0.3 / 2


def test_common_seeds_keep_their_common_error():
    """Every point run with the same 8 seeds, whose errors are one common offset (what a drop's seed does across
    restitution values: correlation 0.99-1.00): averaging the 7 points does not shrink that offset, so the
    predictive sd must be at least one run's 0.3 / sqrt(8) = 0.106 everywhere, and the true mean must lie within
    3 of those sd (the offset is the mean of 8 draws of sd 0.3: ~0.1) plus 0.05 (the log of a mean of log-normal
    values sits sd^2 / 2 = 0.045 above the mean of their logs). Without common_seeds the GP takes the
    points as independent and reports less."""
    rng = np.random.default_rng(7)
    offsets = rng.normal(0, 0.3, 8)                     # one per seed, the same at every point
    groups = [100 * (t / 0.45) ** 2 * np.exp(offsets + rng.normal(0, 0.03, 8)) for t in THETA[:, 0]]
    common = ConditionEmulator(["x"], [(0.3, 0.6)], transform_log=True, seed=0, common_seeds=True).fit(THETA, groups)
    independent = ConditionEmulator(["x"], [(0.3, 0.6)], transform_log=True, seed=0).fit(THETA, groups)
    for t in THETA:
        m, v = common.predict(t)
        assert math.sqrt(v) >= 0.3 / math.sqrt(8) * 0.8     # the pooled sd is itself estimated (56 dof): 20 %
        assert abs(m - math.log(100 * (t[0] / 0.45) ** 2)) < 3 * math.sqrt(v) + 0.05
    assert independent.predict(THETA[3])[1] < common.predict(THETA[3])[1]


def test_zero_rebounds_are_data_not_nan():
    emu = ConditionEmulator(["x"], [(0.3, 0.6)], transform_log=True, seed=0).fit(THETA, _runs(6, 0.2, 5, zeros=2))
    m, v = emu.predict(THETA[3])
    assert math.isfinite(m) and math.isfinite(v)
    assert emu.natural(m) == pytest.approx(100 * 0.75 * math.exp(0.02), rel=0.15)  # 6 of 8 runs at ~100 mm
    assert mean_and_se([0.0, 0.0], True)[0] < -10 and math.isfinite(mean_and_se([0.0, 0.0], True)[1])


def test_pooled_scatter_needs_replicates():
    assert pooled_run_scatter([np.array([1.0]), np.array([2.0])], False) == (None, 0)
    sd, dof = pooled_run_scatter([np.array([1.0, 3.0]), np.array([2.0, 4.0])], False)
    assert sd == pytest.approx(math.sqrt(2.0)) and dof == 2


def test_quadratic_emulator_recovers_a_quadratic_and_its_heldout_check_is_honest():
    """A quadratic mean with run noise (sd 1): the quadratic emulator's mean is within 3 of its own sd of the truth
    at new points, leave-one-out coverage within 2 sd is near 95 % (>= 80 % over 30 points), and its held-out rmse
    is near the run noise (one run a point: rmse >= 1 and <= 2); a GP on the same data does no better than 1."""
    from calibration.stats.mean_emulator import QuadraticEmulator, heldout_check
    rng = np.random.default_rng(0)
    bounds = np.array([[0.0, 1.0], [0.0, 2.0]])
    f = lambda x: 3.0 + 2.0 * x[:, 0] - 1.5 * x[:, 0] ** 2 + 0.8 * x[:, 0] * x[:, 1] + 0.5 * x[:, 1] ** 2
    X = rng.uniform(bounds[:, 0], bounds[:, 1], (30, 2))
    groups = [np.array([v]) for v in f(X) + rng.normal(0, 1.0, 30)]
    groups[:5] = [np.concatenate([g, [f(X[i:i + 1])[0] + rng.normal(0, 1.0)]]) for i, g in enumerate(groups[:5])]
    em = QuadraticEmulator(["a", "b"], bounds, transform_log=False).fit(X, groups)
    new = rng.uniform(bounds[:, 0], bounds[:, 1], (50, 2))
    m, v = em.predict_many(new)
    assert np.all(np.abs(m - f(new)) <= 3 * np.sqrt(v) + 1e-9)
    check = heldout_check(lambda: QuadraticEmulator(["a", "b"], bounds, transform_log=False), X, groups)
    assert check["points"] == 30 and check["coverage"] >= 0.8 and 0.6 <= check["rmse"] <= 2.0
    gp = heldout_check(lambda: ConditionEmulator(["a", "b"], bounds, transform_log=False, seed=0), X, groups)
    assert gp["rmse"] >= 0.6
    with pytest.raises(ValueError, match="needs at least 8 design points"):
        QuadraticEmulator(["a", "b"], bounds, transform_log=False).fit(X[:5], groups[:5])


def test_the_run_scatter_can_be_taken_at_its_upper_confidence_bound():
    """Three replicate pairs (3 dof): the 80 % upper bound of one run's sd is s x sqrt(3 / chi2.ppf(0.2, 3)),
    1.73 s; without sd_upper the emulator keeps s itself."""
    from scipy.stats import chi2
    X = np.array([[0.1, 0.2], [0.5, 0.5], [0.9, 0.7], [0.3, 0.9]])
    groups = [np.array([10.0, 12.0]), np.array([20.0, 19.0]), np.array([30.0, 33.0]), np.array([15.0])]
    bounds = np.array([[0.0, 1.0], [0.0, 1.0]])
    plain = ConditionEmulator(["a", "b"], bounds, transform_log=False, seed=0).fit(X, groups)
    upper = ConditionEmulator(["a", "b"], bounds, transform_log=False, seed=0).fit(X, groups, sd_upper=0.8)
    s = math.sqrt((2.0 + 0.5 + 4.5) / 3)  # pooled over the three pairs
    assert plain.run_sd_ == pytest.approx(s)
    assert upper.run_sd_ == pytest.approx(s * math.sqrt(3 / chi2.ppf(0.2, 3)))
    assert upper.run_sd_ / plain.run_sd_ == pytest.approx(1.73, abs=0.01)


def test_exactly_agreeing_replicates_do_not_make_a_wiggly_emulator():
    """A glued slider's runs are deterministic: two seeds give the same angle. These are the slide angles (deg)
    of a 4 x 4 design over (steel friction 0.27-0.72, viscous rolling resistance 0-10 /s, which does nothing
    to a slide but 0.01-0.1 deg wiggles), 300 g on the carrier, 2 seeds each. Taken as a scatter of exactly zero,
    the GP bent its length scales to interpolate the wiggles and was unsure by up to 2.9 deg between the points,
    predicting 16.3 deg at (0.316, 1.2) where the slide reads ~17.6 (atan): a diagnose fit that minimises chi2
    with the emulator's variance went there and the do-nothing effect "explained" load-dependent friction data
    (chi2 17.6 against the base model's 679). The white-noise term now takes the wiggles: sd <= 0.05 deg
    everywhere (measured 0.006), and the prediction within 0.1 deg of 17.63 (measured 17.627)."""
    mu = np.linspace(0.27, 0.72, 4)
    beta = 10 * np.linspace(0, 1, 4) ** 2
    design = np.array([[m, b] for m in mu for b in beta])
    angles = [15.21, 15.21, 15.22, 15.23, 22.84, 22.84, 22.85, 22.88, 29.7, 29.7, 29.73, 29.77,
              35.74, 35.74, 35.76, 35.87]
    emulator = ConditionEmulator(["mu", "beta"], [(0.27, 0.72), (0.0, 10.0)], False, 0,
                                 common_seeds=True).fit(design, [np.full(2, a) for a in angles])
    grid = np.array([[m, b] for m in np.linspace(0.27, 0.72, 31) for b in np.linspace(0.0, 10.0, 31)])
    _, var = emulator.predict_many(grid)
    assert np.sqrt(var).max() <= 0.05
    mean, _ = emulator.predict(np.array([0.316, 1.2]))
    assert mean == pytest.approx(17.63, abs=0.1)


def test_which_replicates_count_as_exact():
    """A glued slider's two seeds agree to the last digit; a 12-sphere drop's scatter 30 %; one run a point says
    nothing either way. Both the emulator and diagnose's grid refinement take this one rule."""
    assert replicates_agree_exactly([np.full(2, a) for a in (15.21, 22.84, 29.7)], log=False)
    assert not replicates_agree_exactly(_runs(2, 0.3, 0), log=True)
    assert not replicates_agree_exactly([np.array([a]) for a in (15.21, 22.84, 29.7)], log=False)
    # a scatter of 1 % of the means' spread is small but real: not deterministic
    assert not replicates_agree_exactly([np.array([a, a + 0.07]) for a in (15.21, 22.84, 29.7)], log=False)


def test_deterministic_runs_are_never_predicted_surer_than_the_emulator_misses_its_own_points():
    """Exact runs of a smooth response plus the engine's small jitter (a deterministic function of the
    parameters, but no smooth one at a 4 x 4 design's resolution; sd 0.05 here). The white-noise level the GP
    fits is what it misses at its design points, and it floors every prediction's variance: without that floor
    the GP's own variance near its exact points covers the truth within 2 sd at only 23-70 % of off-design
    points (median 0.40 over seeds 0-5), with it 49-100 % (median 0.79). Asserted: the median over the six
    seeds >= 0.6, between the two; every sd at least the floor, and the floor within a factor 2.5 of the jitter
    (measured 0.021-0.079 for 0.05: 16 points estimate it roughly)."""
    coverage = []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        design = np.array([[a, b] for a in np.linspace(0, 1, 4) for b in np.linspace(0, 1, 4)])

        def smooth(x):
            return 10 * x[:, 0] + 3 * x[:, 1] ** 2
        values = smooth(design) + 0.05 * rng.standard_normal(len(design))
        emulator = ConditionEmulator(["a", "b"], [(0, 1), (0, 1)], False, 0,
                                     common_seeds=True).fit(design, [np.full(2, v) for v in values])
        assert 0.05 / 2.5 <= math.sqrt(emulator.misfit_var_) <= 0.05 * 2.5
        points = rng.uniform(size=(400, 2))
        truth = smooth(points) + 0.05 * rng.standard_normal(len(points))
        mean, var = emulator.predict_many(points)
        assert var.min() >= emulator.misfit_var_
        coverage.append(float(np.mean(np.abs(truth - mean) <= 2 * np.sqrt(var))))
    assert np.median(coverage) >= 0.6


@pytest.mark.parametrize("replicated", [True, False])
def test_the_fast_posterior_is_scikit_learns(replicated):
    """``predict`` evaluates the fitted GP's posterior itself (a diagnosis calls it millions of times; the
    estimator's input validation was most of the cost): the same mean and sd as
    ``GaussianProcessRegressor.predict`` to rounding, in 2-D, with replicates (a known noise per point) and
    without (the white-noise probe first), and between the design points as well as at them."""
    rng = np.random.default_rng(3)
    design = np.array(np.meshgrid(np.linspace(0.3, 0.6, 4), np.linspace(0.0, 1.0, 4))).reshape(2, -1).T
    groups = [100 * (1 + t[0] + 0.5 * t[1] ** 2) * np.exp(rng.normal(0, 0.1, 3 if replicated else 1))
              for t in design]
    emu = ConditionEmulator(["a", "s"], [(0.3, 0.6), (0.0, 1.0)], transform_log=True, seed=0).fit(design, groups)
    assert emu._posterior is not None
    points = np.column_stack([rng.uniform(0.3, 0.6, 50), rng.uniform(0.0, 1.0, 50)])
    points = np.vstack([points, design])
    units = emu._unit(points)
    mine_m, mine_s = emu._posterior.mean_std(units)
    sk_m, sk_s = emu.gp_.predict(units, return_std=True)
    assert np.allclose(mine_m, sk_m, rtol=1e-10, atol=1e-12)
    assert np.allclose(mine_s, sk_s, rtol=1e-7, atol=1e-10)
    m, v = emu.predict(points[0])
    assert m == pytest.approx(sk_m[0] * emu.scale_ + emu.mu_, rel=1e-12)


def test_every_reading_effect_reads_each_run_along_the_line_it_declares():
    """The line a diagnosis composes with the base model's emulator (Effect.affine_reading) is the reading the
    runs get (Effect.reads): for every measurement effect of the catalogue, on a rebound of 37.5 mm from 400 mm,
    at three strengths, to rounding. Physics effects declare no reading."""
    from beans.effects import REGISTRY
    measurement = [REGISTRY.get(n) for n in REGISTRY.names() if REGISTRY.get(n).kind == "measurement"]
    assert {cls.name for cls in measurement} >= {"rebound_reading_offset", "rebound_reading_scale"}
    run = {"rebound_mm": 37.5, "restitution_eq7": math.sqrt(37.5 / 400.0)}
    for cls in measurement:
        for strength in (0.0, 0.5 * cls.parameters[cls.strength].high, cls.parameters[cls.strength].high):
            read = cls(**{cls.strength: strength}).reads("drop", run)
            slope, intercept = cls.affine_reading("rebound_mm", strength)
            assert read["rebound_mm"] == pytest.approx(slope * 37.5 + intercept, rel=1e-12)
            assert read["restitution_eq7"] == pytest.approx(math.sqrt(read["rebound_mm"] / 400.0), rel=1e-12)
            assert cls.affine_reading("restitution_eq7", strength) is None   # derived, never measured
    physics = [REGISTRY.get(n) for n in REGISTRY.names() if REGISTRY.get(n).kind == "physics"]
    assert physics and all(cls.affine_reading("rebound_mm", 1.0) is None for cls in physics)


def test_a_read_mean_is_the_true_mean_read_with_its_variance_carried_through():
    """The composed emulator of a reading offset b on a log-scale mean x: log(x + b) with variance
    (x / (x + b))^2 var(log x) (delta method), at once for many points; the same by Monte Carlo through the true
    mean's Gaussian posterior (20 000 draws: within 3 %, the draws' own error ~1 % plus the delta method's
    curvature at a 5 % sd). A scale s adds log(1 + s) and leaves the variance; offset 0 is the true mean itself."""
    from calibration.stats.mean_emulator import ReadingEmulator
    true = ConditionEmulator(["e"], [(0.3, 0.6)], transform_log=True, seed=0).fit(THETA, _runs(4, 0.1, 2))
    offset = ReadingEmulator(true, "offset_mm", (0.0, 30.0), lambda b: (1.0, b))
    scale = ReadingEmulator(true, "scale_pct", (0.0, 20.0), lambda s: (1.0 + s / 100.0, 0.0 * s))
    points = np.array([[0.35, 0.0], [0.45, 8.0], [0.55, 30.0]])
    m_true, v_true = true.predict_many(points[:, :1])
    m, v = offset.predict_many(points)
    x = np.exp(m_true)
    assert m == pytest.approx(np.log(x + points[:, 1]), rel=1e-12)
    assert v == pytest.approx((x / (x + points[:, 1])) ** 2 * v_true, rel=1e-12)
    assert offset.predict(points[0]) == pytest.approx((m_true[0], v_true[0]), rel=1e-12)
    rng = np.random.default_rng(0)
    for (mt, vt, b), vd in zip(zip(m_true, v_true, points[:, 1]), v):
        draws = np.log(np.exp(mt + math.sqrt(vt) * rng.standard_normal(20000)) + b)
        assert draws.var() == pytest.approx(vd, rel=0.03)
    ms, vs = scale.predict_many(np.column_stack([points[:, 0], np.full(3, 10.0)]))  # every rebound 10 % high
    assert ms == pytest.approx(m_true + math.log(1.1), rel=1e-12) and vs == pytest.approx(v_true, rel=1e-12)
    assert offset.names == ["e", "offset_mm"] and offset.log
