"""A diagnosis's fits (diagnosis/fit.py): the chi-square's gradient and minimum, and the held-out noise.

The held-out noise is what a right model's held-out errors scatter by (fit.score, fit.parameter_covariance):
heldout_misfit subtracts each held-out condition's noise variance from its squared error, so the noise must be
the whole variance a true model's leave-one-out prediction has: the measured mean's, the emulator's, and the
left-out fit's parameters' own. Checked on a linear model with Gaussian data, where all three are known exactly.
"""
from types import SimpleNamespace

import numpy as np
import pytest

from calibration.diagnosis.fit import FLOOR, chi2_and_gradient, fit, parameter_covariance, prediction_variance


class _Line:
    """An exact 'emulator' of a mean linear in two parameters, on the log scale (the 1 % floor then adds a
    fixed 0.01 sd, negligible beside the data's 0.2)."""

    names = ["a", "s"]
    log = True
    correlation_: dict = {}

    def __init__(self, c, b):
        self.c, self.b = c, np.asarray(b, float)

    def predict_many(self, thetas):
        thetas = np.atleast_2d(np.asarray(thetas, float))
        return self.c + thetas @ self.b, np.zeros(len(thetas))

    def predict(self, theta):
        m, v = self.predict_many(theta)
        return float(m[0]), float(v[0])


SLOPES = [(1.0, 0.0), (1.0, 0.4), (1.0, 0.9), (0.8, 1.5), (1.2, -0.7), (0.5, 2.0)]
SE = [0.2, 0.25, 0.2, 0.3, 0.2, 0.25]
TRUTH = np.array([0.3, 0.5])
WIDE = np.array([[-20.0, 20.0], [-20.0, 20.0]])  # a box so wide its prior does not matter


def _plan(y, bounds=WIDE):
    keys = [(f"condition {i}", "obs") for i in range(len(SLOPES))]
    return SimpleNamespace(groups=[(k, None) for k in keys], measured={k: (v, se) for k, v, se in zip(keys, y, SE)},
                           names_bounds=lambda model: (["a", "s"], bounds), seed=0), keys


EMUS = [_Line(0.1 * i, b) for i, b in enumerate(SLOPES)]


def test_the_fit_is_weighted_least_squares_and_its_gradient_the_analytic_one():
    """On exact linear emulators the chi-square is r' W r with W the inverse of the se^2 + floor^2: its gradient
    is 2 X' W r (the batched forward difference within 1e-6 relative: its truncation error is ~1e-8 of the
    curvature) and the fit's minimum the weighted least-squares solution (to 1e-5, L-BFGS-B's tolerance). A
    parameter held (zero-width bounds, a screened-out strength) has no slope and does not move."""
    y = [0.3, -0.1, 0.8, 1.1, 0.0, 1.6]
    plan, keys = _plan(y)
    emus = dict(zip(keys, EMUS))
    x = np.array(SLOPES)
    c = np.array([e.c for e in EMUS])
    w = np.diag([1 / (se ** 2 + FLOOR ** 2) for se in SE])
    theta = np.array([0.2, 0.7])
    value, grad = chi2_and_gradient(theta, plan, ["a", "s"], emus, set(keys), WIDE)
    r = c + x @ theta - np.array(y)
    assert value == pytest.approx(r @ w @ r, rel=1e-12)
    assert grad == pytest.approx(2 * x.T @ w @ r, rel=1e-6)
    best, _ = fit(plan, SimpleNamespace(effect=None), emus, set(keys), starts=[np.zeros(2)])
    exact = np.linalg.solve(x.T @ w @ x, x.T @ w @ (np.array(y) - c))
    assert [best["a"], best["s"]] == pytest.approx(exact, abs=1e-5)
    held = np.array([[-20.0, 20.0], [0.0, 0.0]])
    value, grad = chi2_and_gradient(np.array([0.2, 0.0]), plan, ["a", "s"], emus, set(keys), held)
    assert grad[1] == 0.0 and grad[0] != 0.0
    plan, _ = _plan(y, held)
    best, _ = fit(plan, SimpleNamespace(effect=None), emus, set(keys), starts=[np.zeros(2)])
    assert best["s"] == 0.0
    assert best["a"] == pytest.approx((x[:, 0] @ w @ (np.array(y) - c)) / (x[:, 0] @ w @ x[:, 0]), abs=1e-5)


def test_parameter_covariance_is_the_least_squares_one():
    """Gauss-Newton on an exact linear model is the weighted least-squares covariance (X' W X)^-1 (the floor in
    the weights); a box adds its uniform's precision 12 / range^2 to each parameter."""
    plan, keys = _plan([0.0] * 6)
    emus = dict(zip(keys, EMUS))
    x = np.array(SLOPES)
    w = np.diag([1 / (se ** 2 + FLOOR ** 2) for se in SE])
    cov = parameter_covariance(plan, {"a": 0.3, "s": 0.5}, ["a", "s"], WIDE, emus, set(keys))
    assert cov == pytest.approx(np.linalg.inv(x.T @ w @ x + np.diag([12 / 40 ** 2] * 2)), rel=1e-6)
    narrow = np.array([[0.0, 1.0], [0.0, 0.0]])  # s held at 0 (a screened-out strength), a in [0, 1]
    cov = parameter_covariance(plan, {"a": 0.3, "s": 0.0}, ["a", "s"], narrow, emus, set(keys))
    assert cov[1, 1] == 0.0 and cov[0, 1] == 0.0
    assert cov[0, 0] == pytest.approx(1 / (x[:, 0] @ w @ x[:, 0] + 12.0), rel=1e-6)


def test_heldout_errors_scatter_by_the_noise_the_score_gives_them():
    """Over 400 seeded data sets from the true line, the leave-one-out error of each condition, squared, averages
    its noise variance se^2 + g' Cov g (ratio 1 within 12 %, three times its spread: over seeds of 200 sets the
    ratio's sd was 0.055 (0.85-1.02), at 400 sets 0.987-1.006 over four seeds; the floor's 0.01 adds 0.3 %).
    Without the parameters' term the ratio is ~1.6 (1.33-1.68 measured): a true model would then show a misfit
    beyond noise."""
    rng = np.random.default_rng(0)
    ratios, without = [], []
    for _ in range(400):
        y = [e.predict(TRUTH)[0] + rng.normal(0, se) for e, se in zip(EMUS, SE)]
        plan, keys = _plan(y)
        emus = dict(zip(keys, EMUS))
        for key, emu, se in zip(keys, EMUS, SE):
            others = set(keys) - {key}
            theta, _ = fit(plan, SimpleNamespace(effect=None), emus, others, starts=[TRUTH])
            err2 = (emu.predict([theta["a"], theta["s"]])[0] - plan.measured[key][0]) ** 2
            var = prediction_variance(emu, theta, ["a", "s"],
                                      parameter_covariance(plan, theta, ["a", "s"], WIDE, emus, others))
            ratios.append(err2 / (se ** 2 + var))
            without.append(err2 / se ** 2)
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.12)
    assert np.mean(without) >= 1.3
