"""An emulator of a condition's *mean* response, with the uncertainty of that mean -- not one run's scatter.

A rig with a 12-sphere bean is a stochastic simulator: one drop scatters 20-35 % across seeds (the orientation at
impact). A GP fitted to single runs with a white-noise kernel interpolates that noise, and its
``predict(return_std=True)`` returns one run's scatter, which then swamps every chi-square. Here:

- each design point contributes the mean of its runs; the run scatter is pooled over the design points of the
  condition (on the log scale for heights and distances: relative scatter, roughly constant across parameters),
  and the variance of each point's mean, scatter^2 / runs, is the GP's known per-point noise (``alpha``);
- the kernel has no white-noise term, so the predictive variance is that of the mean function -- but not less
  than run scatter^2 / runs when every design point is run with the same seeds (common random numbers), and one
  seed's drop at restitution 0.40 and 0.54 correlates 0.99-1.00, so the points' errors are one common error
  that the GP, which takes them as independent, would wrongly average away (by ~2.3x in variance at 7 points,
  8 seeds: the true model then failed its own fit at 15 replicates, docs/diagnosis-rates.md);
- without replicates (one run a point) the run scatter is estimated by a white-noise term first and then, as
  above, kept out of the predictive variance;
- heights and distances are emulated as the log of the mean (a rebound of 0 is data: it lowers the mean).
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from calibration.stats.gp_posterior import GPPosterior
from calibration.stats.rules import summarize, trimmed_mean_and_se

TINY = 1e-9          # floor on a mean before its log (mm), and relative floor on a known noise variance
EXACT_REPLICATES = 1e-6  # replicate scatter below this share of the design means' spread: deterministic runs


def mean_and_se(values, log: bool, trimmed: bool = False) -> tuple[float, float]:
    """A sample's mean and the standard error of that mean, on the emulator's scale (log of the mean, with the
    delta-method standard error se / mean, for heights and distances). One value has standard error 0.
    trimmed: the trimmed mean and its se (rules.trimmed_mean_and_se; runs that catch, rigs.trimmed)."""
    mean, se = trimmed_mean_and_se(values) if trimmed else (lambda s: (s.mean, s.se))(summarize(values))
    # One value's se is unknown (None by the shared rule); here it counts as 0: it asks no seeds and leaves only
    # the emulator's variance and the floor in a chi-square.
    se = se or 0.0
    if not log:
        return mean, se
    m = max(mean, TINY)
    return math.log(m), se / m


def pooled_run_scatter(groups: list[np.ndarray], log: bool, trimmed: bool = False) -> tuple[float | None, int]:
    """(sd of one run, degrees of freedom) pooled over groups of replicates; relative sd on the log scale.
    None when no group has two runs. trimmed: each group's sd is the one that gives its trimmed mean's se as
    sd / sqrt(n) (se sqrt(n)), so every ``run_sd^2 / runs`` downstream is the trimmed mean's variance."""
    ss, dof = 0.0, 0
    for v in groups:
        v = np.asarray(v, float)
        if len(v) < 2:
            continue
        dof += len(v) - 1
        if trimmed:
            m, se = trimmed_mean_and_se(v)
            ss += (len(v) - 1) * len(v) * (se / max(m, TINY) if log else se) ** 2
            continue
        m = v.mean()
        dev = (v / max(m, TINY) - 1.0) if log else (v - m)
        ss += float((dev ** 2).sum())
    return (math.sqrt(ss / dof), dof) if dof else (None, 0)


def replicates_agree_exactly(groups: list, log: bool, trimmed: bool = False) -> bool:
    """Whether the replicates at every design point agree exactly (a glued slider, a one-sphere bean): their
    pooled scatter is below ``EXACT_REPLICATES`` of the spread of the points' means, on the emulator's scale.
    Such runs are deterministic: more seeds teach nothing, and the replicates' zero scatter is not the
    uncertainty of the mean between design points. False when no point has two runs."""
    sd, dof = pooled_run_scatter(groups, log, trimmed)
    if sd is None or dof == 0:
        return False
    means = [mean_and_se(g, log, trimmed)[0] for g in groups if len(g)]
    return sd <= EXACT_REPLICATES * (float(np.std(means)) or 1.0)


class ConditionEmulator:
    """GP emulator of one condition's mean observable over the model's parameters for that rig (unit-cube inputs).

    ``fit(thetas, groups)``: thetas (P, d) design points, groups a list of P arrays of run values. Fitted
    attributes: ``run_sd_`` (one run's scatter on the emulator's scale), ``run_dof_`` (its degrees of freedom; 0
    when estimated from a white-noise term), ``gp_``.
    """

    def __init__(self, names, bounds, transform_log: bool, seed: int, common_seeds: bool = False,
                 trimmed: bool = False):
        """common_seeds: every design point was run with the same seeds (diagnose does), so their errors are one
        common error and the predictive variance is at least run scatter^2 / runs. trimmed: emulate each point's
        trimmed mean (runs that catch: rigs.trimmed)."""
        self.names, self.bounds, self.log, self.seed = list(names), np.asarray(bounds, float), transform_log, seed
        self.common_seeds, self.trimmed = common_seeds, trimmed

    def _unit(self, theta):
        return (np.asarray(theta, float) - self.bounds[:, 0]) / (self.bounds[:, 1] - self.bounds[:, 0])

    def fit(self, thetas, groups, run_sd: float | None = None, sd_upper: float | None = None):
        """run_sd: one run's scatter on the emulator's scale, known from elsewhere; used when no design point
        has replicates (instead of the white-noise term, which can collapse when the points are few).
        sd_upper: take for one run's scatter the upper confidence bound of this level (e.g. 0.8) of the scatter
        the replicates measure, not the estimate itself: three replicate pairs (3 dof) put s anywhere in
        0.2-1.8 sigma (95 %), and an s of 0.3 sigma made a history match rule out the truth (I 9.2 at it)."""
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
        keep = [i for i, g in enumerate(groups) if len(g)]
        X = self._unit(np.asarray(thetas, float)[keep])
        counts = np.array([len(groups[i]) for i in keep], float)
        self.n_runs_ = int(counts.sum())
        y = np.array([mean_and_se(groups[i], self.log, self.trimmed)[0] for i in keep])
        self.mu_, self.scale_ = float(y.mean()), float(y.std()) or 1.0
        yn = (y - self.mu_) / self.scale_
        d = X.shape[1]
        mean_kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF([0.5] * d, (0.05, 20.0))
        sd, dof = pooled_run_scatter([groups[i] for i in keep], self.log, self.trimmed)
        deterministic = replicates_agree_exactly([groups[i] for i in keep], self.log, self.trimmed)
        if deterministic:
            # Replicates that agree exactly (a glued slider, a one-sphere bean) say the runs are deterministic, not
            # that the mean is known exactly between design points: a noise-free GP bends its length scales to
            # interpolate the engine's 0.01-deg wiggles and is then unsure by degrees between the points (a fit
            # that minimises chi2 with the emulator's variance in it goes there). The white-noise term takes the
            # wiggles, as without replicates.
            sd, dof = None, 0
        if sd is not None and sd_upper is not None:
            from scipy.stats import chi2
            sd *= math.sqrt(dof / chi2.ppf(1.0 - sd_upper, dof))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if sd is None and run_sd is not None:
                sd = float(run_sd)
            elif sd is None:
                # No replicates: the white-noise term estimates one run's scatter, then leaves the kernel.
                probe = GaussianProcessRegressor(mean_kernel + WhiteKernel(1e-2, (1e-10, 1.0)), n_restarts_optimizer=2,
                                                 random_state=self.seed).fit(X, yn)
                sd = math.sqrt(probe.kernel_.k2.noise_level) * self.scale_
                mean_kernel = probe.kernel_.k1
            self.run_sd_, self.run_dof_ = float(sd), dof
            # Only a scatter measured from replicates is the seeds' error; without replicates the white-noise term
            # also holds the GP's misfit (a deterministic stand-in's whole "scatter"), which is no common error.
            self.common_var_ = float(sd) ** 2 / float(np.median(counts)) if self.common_seeds and dof > 0 else 0.0
            # Deterministic runs: the white-noise level is what the smooth mean misses at its own design points,
            # so no prediction is surer than that (the error of an emulator of exact runs is its misfit).
            self.misfit_var_ = float(sd) ** 2 if deterministic else 0.0
            # A copy of a deterministic run is the same run: it does not average the wiggles the white-noise term
            # holds, so every point of exact runs counts once (one seed at most points, two where exactness was
            # checked: emulators.probe_points).
            alpha = np.maximum((sd / self.scale_) ** 2 / (1.0 if deterministic else counts), TINY)
            self.gp_ = GaussianProcessRegressor(mean_kernel, alpha=alpha, n_restarts_optimizer=2,
                                                random_state=self.seed, optimizer=None if dof == 0 else "fmin_l_bfgs_b")
            self.gp_.fit(X, yn)
        self._posterior = GPPosterior.of(self.gp_)
        return self

    def _mean_std(self, units: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The GP's posterior mean and sd at points on the unit cube (P, d), normalised scale."""
        posterior = getattr(self, "_posterior", None)
        if posterior is not None:
            return posterior.mean_std(units)
        return self.gp_.predict(units, return_std=True)

    def predict(self, theta) -> tuple[float, float]:
        """(mean, variance of the mean) on the emulator's scale at one parameter point; the variance at least
        that of the mean of the common seeds (module docstring)."""
        m, s = self._mean_std(self._unit(theta)[None, :])
        return (float(m[0]) * self.scale_ + self.mu_,
                max((float(s[0]) * self.scale_) ** 2, self.common_var_, self.misfit_var_))

    def predict_many(self, thetas) -> tuple[np.ndarray, np.ndarray]:
        """(means, variances of the means) at many parameter points (P, d), as ``predict`` at each."""
        m, s = self._mean_std(self._unit(np.asarray(thetas, float)))
        return m * self.scale_ + self.mu_, np.maximum((s * self.scale_) ** 2, max(self.common_var_, self.misfit_var_))

    def natural(self, value: float) -> float:
        return math.exp(value) if self.log else value


class ReadingEmulator:
    """A condition's mean *as a bench reads it* (a measurement effect's reading), composed from the emulator of the
    true mean: the reading is a line in the true value (``Effect.affine_reading``), the same line for every run, so
    the read mean is that line at the true mean -- exactly, with no runs and no second axis to learn. On the log
    scale the variance follows by the delta method: d log(a x + b) / d log x = a x / (a x + b).

    Emulating the read mean over (base parameter, strength) with a 2-D GP instead made the fits wrong where the
    true rebound is small: log(rebound + offset) is sharply curved in the offset there, the kernel learnt on a
    4 x 4 start had length 0.10 along it and the 20 mm drop's emulator was unsure by 0.57-0.81 in log rebound,
    which pulled a fit that holds the emulators' variance in its chi-square to that corner (docs/diagnosis-rates.md,
    "Measurement effects composed, not emulated")."""

    def __init__(self, true_mean, strength_name: str, strength_bounds, line):
        """true_mean: the emulator of the true mean (same interface); line(strength) -> (slope, intercept)."""
        self.true_mean, self.line = true_mean, line
        self.names = [*true_mean.names, strength_name]
        self.bounds = np.vstack([true_mean.bounds, np.asarray(strength_bounds, float)[None, :]])
        self.log = true_mean.log
        self.correlation_ = getattr(true_mean, "correlation_", {})

    def predict_many(self, thetas) -> tuple[np.ndarray, np.ndarray]:
        thetas = np.atleast_2d(np.asarray(thetas, float))
        m, v = self.true_mean.predict_many(thetas[:, :-1])
        slope, intercept = (np.broadcast_to(np.asarray(t, float), m.shape) for t in self.line(thetas[:, -1]))
        if not self.log:
            return slope * m + intercept, slope ** 2 * v
        x = np.exp(m)
        read = np.maximum(slope * x + intercept, TINY)
        return np.log(read), (slope * x / read) ** 2 * v

    def predict(self, theta) -> tuple[float, float]:
        m, v = self.predict_many(np.asarray(theta, float)[None, :])
        return float(m[0]), float(v[0])

    def natural(self, value: float) -> float:
        return math.exp(value) if self.log else value


class QuadraticEmulator:
    """A full quadratic in the (unit-cube) parameters fitted by weighted least squares to the design points'
    means (scikit-learn's PolynomialFeatures builds the terms), with the same interface as ConditionEmulator.

    Its variance of the mean at x is s^2 f(x)' (F' W F)^-1 f(x), s^2 the residual variance of the fit per run
    (which holds the run scatter and any lack of fit: a quadratic that misses the shape says so by a larger s),
    never less than run scatter^2 / runs. With fewer distinct points than terms + 2 it cannot be fitted."""

    def __init__(self, names, bounds, transform_log: bool, seed: int = 0, trimmed: bool = False):
        self.names, self.bounds, self.log, self.seed = list(names), np.asarray(bounds, float), transform_log, seed
        self.trimmed = trimmed

    def _features(self, theta):
        from sklearn.preprocessing import PolynomialFeatures
        unit = (np.atleast_2d(np.asarray(theta, float)) - self.bounds[:, 0]) / (self.bounds[:, 1] - self.bounds[:, 0])
        return PolynomialFeatures(degree=2).fit_transform(unit - 0.5)

    def fit(self, thetas, groups, run_sd: float | None = None):
        keep = [i for i, g in enumerate(groups) if len(g)]
        F = self._features(np.asarray(thetas, float)[keep])
        if len(keep) < F.shape[1] + 2:
            raise ValueError(f"a quadratic in {len(self.names)} parameters has {F.shape[1]} terms: it needs at least "
                             f"{F.shape[1] + 2} design points, got {len(keep)}")
        counts = np.array([len(groups[i]) for i in keep], float)
        y = np.array([mean_and_se(groups[i], self.log, self.trimmed)[0] for i in keep])
        sw = np.sqrt(counts)
        coef, *_ = np.linalg.lstsq(F * sw[:, None], y * sw, rcond=None)
        resid = y - F @ coef
        dof = len(y) - F.shape[1]
        between = float((counts * resid ** 2).sum() / dof)       # per-run variance seen by the fit
        sd, within_dof = pooled_run_scatter([groups[i] for i in keep], self.log, self.trimmed)
        if sd is None:
            sd = float(run_sd) if run_sd is not None else math.sqrt(between)
        self.coef_, self.run_sd_, self.run_dof_, self.n_runs_ = coef, float(sd), within_dof, int(counts.sum())
        self.s2_ = max(between, float(sd) ** 2)                 # lack of fit widens, never narrows
        self.cov_ = np.linalg.pinv((F * counts[:, None]).T @ F)
        return self

    def predict_many(self, thetas) -> tuple[np.ndarray, np.ndarray]:
        F = self._features(thetas)
        var = self.s2_ * np.einsum("ij,jk,ik->i", F, self.cov_, F)
        return F @ self.coef_, np.maximum(var, self.run_sd_ ** 2 / max(1, self.n_runs_))

    def predict(self, theta) -> tuple[float, float]:
        m, v = self.predict_many(np.asarray(theta, float)[None, :])
        return float(m[0]), float(v[0])

    def natural(self, value: float) -> float:
        return math.exp(value) if self.log else value


def heldout_errors(fit, thetas, groups, log: bool, run_sd: float | None, trimmed: bool = False) -> tuple[list, int]:
    """Leave-one-point-out: each design point's mean predicted by ``fit(thetas, groups)`` (an emulator fitted with
    that point's runs left out; ``trimmed``: its trimmed mean). Returns ([(error, emulator variance, the point mean's own variance)], failed
    fits); ``run_sd`` (else each fit's) gives the point mean's own variance, run_sd^2 / its runs."""
    thetas = np.asarray(thetas, float)
    out, failed = [], 0
    for j in range(len(groups)):
        if not len(groups[j]):
            continue
        rest = [g if i != j else np.array([]) for i, g in enumerate(groups)]
        try:
            em = fit(thetas, rest)
        except (ValueError, np.linalg.LinAlgError):
            failed += 1
            continue
        m, v = em.predict_many(thetas[j][None, :])
        out.append((float(m[0]) - mean_and_se(groups[j], log, trimmed)[0], float(v[0]),
                    (run_sd or em.run_sd_) ** 2 / len(groups[j])))
    return out, failed


# How held-out errors set the widening: "mean", their mean e^2 / (s v + own) made 1 (the waves' rule); "median", their
# median made chi2(1)'s, 0.455, robust to a few points no smooth emulator predicts (bench/bench_heldout_widening.py).
WIDENING_RULES = ("mean", "median")
DEFAULT_WIDENING_RULE = WIDENING_RULES[0]


def heldout_variance_scale(errors: list, rule: str = DEFAULT_WIDENING_RULE) -> float:
    """The factor s >= 1 on the emulator's variance that makes the held-out errors' e^2 / (s v + own) as large as
    their variances say: on average 1 (``rule`` "mean") or at the median chi2(1)'s median ("median"); 1 when they
    are already no larger. An emulator that is surer than its own held-out errors show is made as unsure as they
    are (Bastos & O'Hagan 2009's leave-one-out diagnostic, used to widen)."""
    if rule not in WIDENING_RULES:
        raise ValueError(f"widening rule = {rule!r}: must be one of {', '.join(WIDENING_RULES)}")
    if not errors:
        return 1.0
    e, v, own = (np.array(x, float) for x in zip(*errors))
    e2 = e ** 2
    from scipy.stats import chi2
    statistic, expected = (np.mean, 1.0) if rule == "mean" else (np.median, chi2.ppf(0.5, 1))
    excess = lambda s: float(statistic(e2 / np.maximum(s * v + own, 1e-300))) - expected  # noqa: E731
    if excess(1.0) <= 0 or not np.any(v > 0):
        return 1.0
    from scipy.optimize import brentq
    hi = 2.0
    while excess(hi) > 0 and hi < 1e8:
        hi *= 4
    return float(brentq(excess, 1.0, hi)) if excess(hi) <= 0 else hi


def heldout_check(make, thetas, groups) -> dict:
    """Leave-one-point-out errors of an emulator (``make()`` returns an unfitted one): each design point's mean
    predicted from the others. Returns {rmse (of prediction minus the point's mean, emulator scale), coverage
    (share of points within 2 sd, the sd holding the emulator's variance and the point mean's own), points,
    failed (points where the fit failed)}."""
    log, trimmed = make().log, make().trimmed
    sd_all, _ = pooled_run_scatter(groups, log, trimmed)
    errors, failed = heldout_errors(lambda t, g: make().fit(t, g, run_sd=sd_all), thetas, groups, log, sd_all, trimmed)
    if not errors:
        return {"rmse": None, "coverage": None, "points": 0, "failed": failed}
    e = np.array([x[0] for x in errors])
    z = np.abs(e) / np.sqrt([v + own for _, v, own in errors])
    return {"rmse": float(np.sqrt(np.mean(e ** 2))), "coverage": float(np.mean(z <= 2.0)),
            "points": len(errors), "failed": failed}
