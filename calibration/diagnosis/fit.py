"""Fits and scores of a diagnosis: each model recalibrated on the emulated means, its held-out error, and the
smallest effect the data could have detected.

Calibration minimises the chi-square of the emulated means against the measured means (the measured mean's
standard error, plus the emulated mean's variance, plus a 1 % floor for what neither captures). Held-out error:
leave-one-condition-out over every rig with at least three conditions: calibrate on the others, predict the one
left out, RMS of the relative errors. The ranking and verdicts are in diagnosis/diagnose.py.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from calibration.diagnosis.plan import ModelSpec, Plan
from calibration.diagnosis.results import HeldOut, Score

FLOOR = 0.01  # relative floor on every condition's uncertainty (emulator and engine residue)


def detectable_lambda(alpha: float, power: float = 0.8) -> float:
    """The noncentrality at which the nested likelihood-ratio test (p = 1/2 P(chi2_1 > LR): sqrt(LR) > z_(1-alpha))
    rejects with probability ``power``: (z_(1-alpha) + z_power)^2; 10.0 at alpha 0.01, 13.8 at 0.002."""
    from scipy import stats
    return float((stats.norm.isf(alpha) + stats.norm.ppf(power)) ** 2)


def _first_crossing(x: np.ndarray, y: np.ndarray, level: float) -> float | None:
    """The smallest x at which y (sampled at increasing x) reaches ``level``, interpolated on log x; None when
    it never does."""
    above = np.flatnonzero(y >= level)
    if not above.size:
        return None
    i = int(above[0])
    if i == 0:
        return float(x[0])
    t = (level - y[i - 1]) / (y[i] - y[i - 1])
    return float(math.exp(math.log(x[i - 1]) + t * (math.log(x[i]) - math.log(x[i - 1]))))


def heldout_misfit(errors, noise_variances, rigs=None) -> float:
    """The held-out error beyond what noise alone gives: sqrt(max(mean(e^2 - noise^2), 0)), e the relative
    held-out errors, noise^2 the variance of each from the measured mean's se, the emulator and the left-out
    fit's parameters (score: parameter_covariance). With 10 replicates a condition the measured means alone
    are 8-12 % uncertain, so even the true model's held-out error is ~10 % and the raw error of a right effect
    falls by a fraction of what it explains; this is the part a model is answerable for (an unbiased estimate of
    its mean squared discrepancy, clipped at 0).

    With ``rigs`` (each condition's rig) the excess is clipped at 0 rig by rig before it is pooled: on a whole
    bench's set the drops' noise (a mean of ten 12-sphere drops ~5-10 % uncertain) overshoots their errors as often
    as not, and pooled unclipped it cancelled the rolls' 8 % misfit (measured: base model "beyond noise 0.0 %" with
    the rolls' held-out error 8.0 %, so no candidate could show a reduction). One rig alone: the same number."""
    e2, noise = np.square(np.asarray(errors, float)), np.asarray(noise_variances, float)
    labels = np.zeros(len(e2), int) if rigs is None else np.unique(np.asarray(rigs), return_inverse=True)[1]
    excess = sum(max(float(np.sum(e2[labels == g] - noise[labels == g])), 0.0) for g in np.unique(labels))
    return math.sqrt(excess / len(e2))


def heldout_error_by_rig(per_condition) -> dict:
    """{rig: RMS relative held-out error over its conditions}. The overall figure pools rigs whose noise differs
    several-fold: a 12-sphere drop's measured mean is ~10 % uncertain, a slide's ~1 %, so an effect that shows on
    the slides alone (cohesion) can cut their error by most of it and the overall error hardly at all."""
    by_rig: dict = {}
    for entry in per_condition:
        by_rig.setdefault(entry.rig, []).append(entry.relative_error)
    return {rig: float(np.sqrt(np.mean(np.square(e)))) for rig, e in by_rig.items()}


def condition_variance(y: float, se: float, log: bool) -> float:
    """The variance a fit gives a measured condition: its mean's se squared plus the FLOOR (relative: on the log
    scale as it stands, scaled by the mean otherwise)."""
    floor = FLOOR if log else FLOOR * abs(y)
    return se ** 2 + floor ** 2


def residuals_many(plan: Plan, thetas, names, emulators, use, measured=None):
    """(r, C) of the chi-square r' C^-1 r at parameter points (P, len(names)): r (P, K) the emulated minus the
    measured means, C (P, K, K) the measured means' variances (independent replicates) + the floor + the
    emulators' errors, correlated across a rig's conditions (common seeds: ``emulators.seed_correlation``). A run
    whose bean bounces high at one height tends to at every height (the orientation at impact), so much of an
    emulator's error is a common level that the base parameter absorbs; treating the errors as independent would
    count it against every shape. Each emulator is called once for all points (a fit's finite-difference gradient
    is P = parameters + 1 points)."""
    thetas = np.atleast_2d(np.asarray(thetas, float))
    column = {n: i for i, n in enumerate(names)}
    keys = [key for key, _ in plan.groups if key in use]
    r = np.empty((len(thetas), len(keys)))
    sd_emu = np.empty_like(r)
    diag = np.empty(len(keys))
    for i, key in enumerate(keys):
        emu = emulators[key]
        m, var = emu.predict_many(thetas[:, [column[n] for n in emu.names]])
        y, se = (plan.measured if measured is None else measured)[key]
        r[:, i], sd_emu[:, i], diag[i] = m - y, np.sqrt(var), condition_variance(y, se, emu.log)
    corr = np.array([[emulators[a].correlation_.get(b, 0.0) for b in keys] for a in keys])
    return r, np.diag(diag)[None] + corr[None] * sd_emu[:, :, None] * sd_emu[:, None, :]


_STEP = math.sqrt(np.finfo(float).eps)  # scipy's forward-difference step, relative to max(1, |x|)


def chi2_and_gradient(theta_all, plan: Plan, names, emulators, use, bounds, measured=None) -> tuple[float, np.ndarray]:
    """The chi-square r' C^-1 r (``residuals_many``) and its forward-difference gradient from one batched
    evaluation of the parameters + 1 points (the step and its flip at an upper bound as scipy's L-BFGS-B takes
    them by itself, which costs one emulator call per point and condition: most of a diagnosis's fitting time
    before)."""
    x = np.asarray(theta_all, float)
    h = _STEP * np.maximum(1.0, np.abs(x))
    h = np.where(x + h > bounds[:, 1], -h, h)
    fixed = bounds[:, 1] <= bounds[:, 0]  # a parameter held (a screened-out strength): no step, no slope
    h[fixed] = 1.0
    points = np.vstack([x, x + np.diag(np.where(fixed, 0.0, h))])
    r, cov = residuals_many(plan, points, names, emulators, use, measured)
    values = np.einsum("pk,pk->p", r, np.linalg.solve(cov, r[:, :, None])[:, :, 0])
    return float(values[0]), np.where(fixed, 0.0, (values[1:] - values[0]) / h)


def _fit_bounds(plan: Plan, model: ModelSpec, emulators, use) -> tuple[list, np.ndarray]:
    """The names and bounds a fit over ``use`` moves: the plan's, with a strength screened out of every rig used
    (screen.py) held at zero -- it moves nothing, so it stays there, not at whatever start the optimiser kept."""
    names, bounds = plan.names_bounds(model)
    if model.effect is not None and not any(model.strength_key in emulators[k].names for k in use):
        bounds = bounds.copy()
        bounds[-1] = 0.0
    return names, bounds


def fit(plan: Plan, model: ModelSpec, emulators, use, measured=None, starts=None,
        null: bool = False) -> tuple[dict, float]:
    """The model's best parameters over the conditions in ``use`` and their chi-square (L-BFGS-B from the centre,
    five seeded random starts and, with an effect, zero strength). ``null``: the effect's strength held at 0 (its
    null, where the model is the base model) on the same emulators: the nested fit its likelihood ratio is
    taken against."""
    names, bounds = _fit_bounds(plan, model, emulators, use)
    if null and model.effect is not None:
        bounds = bounds.copy()
        bounds[-1] = 0.0
    if starts is None:
        rng = np.random.default_rng(plan.seed)
        starts = [bounds.mean(axis=1)] + [bounds[:, 0] + rng.random(len(names)) * (bounds[:, 1] - bounds[:, 0])
                                          for _ in range(5)]
        if model.effect is not None:  # also start from zero strength, where the base model lives
            s = bounds.mean(axis=1).copy()
            s[-1] = 0.0
            starts.append(s)
    best = None
    for x0 in starts:
        res = optimize.minimize(chi2_and_gradient, np.clip(x0, bounds[:, 0], bounds[:, 1]), jac=True,
                                args=(plan, names, emulators, use, bounds, measured), method="L-BFGS-B",
                                bounds=bounds)
        if best is None or res.fun < best.fun:
            best = res
    return dict(zip(names, map(float, best.x))), float(best.fun)


def parameter_covariance(plan: Plan, theta: dict, names, bounds, emulators, use, step: float = 1e-3) -> np.ndarray:
    """The covariance of parameters fitted over the conditions in ``use`` (Gauss-Newton: (J' C^-1 J + P)^-1, J
    the emulated means' derivatives by central differences of ``step`` x each range, C the fit's covariance from
    ``residuals_many``). P is a box prior: each parameter's range as a uniform's variance (range^2 / 12), so a direction
    the conditions cannot pin is as uncertain as the box, not infinitely. A parameter with no range (a screened-out
    strength held at 0) gets zero variance."""
    x = np.array([theta[n] for n in names], float)
    width = bounds[:, 1] - bounds[:, 0]
    free = np.flatnonzero(width > 0)
    cov = np.zeros((len(names), len(names)))
    if not free.size:
        return cov
    hi = np.repeat(x[None, :], free.size, axis=0)
    lo = hi.copy()
    rows = np.arange(free.size)
    hi[rows, free] = np.minimum(x[free] + step * width[free], bounds[free, 1])
    lo[rows, free] = np.maximum(x[free] - step * width[free], bounds[free, 0])
    r, c = residuals_many(plan, np.vstack([x, hi, lo]), names, emulators, use)
    jac = ((r[1:1 + free.size] - r[1 + free.size:]) / (hi[rows, free] - lo[rows, free])[:, None]).T
    information = jac.T @ np.linalg.solve(c[0], jac) + np.diag(12.0 / width[free] ** 2)
    cov[np.ix_(free, free)] = np.linalg.inv(information)
    return cov


def prediction_variance(emu, theta: dict, names, cov: np.ndarray, step: float = 1e-3) -> float:
    """g' cov g: the variance of ``emu``'s mean (on its own scale) from the parameters' uncertainty ``cov``
    (``parameter_covariance``), g its gradient by central differences scaled to each parameter's sd."""
    x = np.array([theta[n] for n in names], float)
    sd = np.sqrt(np.diag(cov))
    moved = np.flatnonzero((sd > 0) & np.isin(names, emu.names))
    if not moved.size:
        return 0.0
    column = {n: i for i, n in enumerate(names)}
    h = step * sd[moved]
    points = np.repeat(x[None, :], 2 * moved.size, axis=0)
    points[np.arange(moved.size), moved] += h
    points[moved.size + np.arange(moved.size), moved] -= h
    m, _ = emu.predict_many(points[:, [column[n] for n in emu.names]])
    grad = np.zeros(len(names))
    grad[moved] = (m[:moved.size] - m[moved.size:]) / (2 * h)
    return float(grad @ cov @ grad)


def _predict(emu, theta_values) -> float:
    m, _ = emu.predict(np.array([theta_values[n] for n in emu.names]))
    return emu.natural(m)


def detectable_strength(plan: Plan, model: ModelSpec, emus: dict, base_theta: dict,
                        replicate_factors=(1, 2, 4), alpha: float = 0.01) -> dict:
    """The smallest strength of ``model``'s effect that these conditions would detect 80 % of the time at
    p < ``alpha``, now and with ``f`` times the replicates: {f: strength or None (not even at the top of its
    range)}.

    Noise-free data are made with the effect's own emulators at the base parameters found and strength s; the
    likelihood-ratio statistic of the effect against its own null (strength held at 0 on the same emulators, the
    nested fit ``score`` takes its LR against) on those data is the noncentrality lambda(s) of the test (its
    expected value under that truth, less 1). Until 2026-12-25 the null was fitted on the base model's emulators,
    which interpolate the same model differently (issue 49), and the difference counted as signal. The limits are
    still lower bounds: the data are made with the emulators the fits use, so their error at the truth is not
    seen (on the bed set cohesion between beans reads detectable from 1.52 bean weights, 1.48 before this change,
    and labs hidden at 1.5 were named 1 in 10: docs/diagnosis-rates.md). The test (the chi-square mixture:
    sqrt(LR) > z_(1-alpha)) detects with 80 % power once lambda >= ``detectable_lambda(alpha)``. f times the
    replicates divides the measured means' variance by f; the emulators' variance stays, so when it dominates
    more replicates help little (raise --max-repeats instead).
    """
    names, bounds = plan.names_bounds(model)
    keys = {k for k, _ in plan.groups}
    strengths = bounds[-1, 1] * np.geomspace(1 / 256, 1.0, 17)
    null_start = np.array([base_theta[n] for n in names[:-1]] + [0.0])
    out = {}
    for f in replicate_factors:
        lam = []
        for strength in strengths:
            truth = {**base_theta, model.strength_key: float(strength)}
            data = {}
            for key in keys:
                emu = emus[key]
                data[key] = (emu.predict(np.array([truth[n] for n in emu.names]))[0],
                             plan.measured[key][1] / math.sqrt(f))
            _, chi_base = fit(plan, model, emus, keys, data, starts=[null_start], null=True)
            _, chi_effect = fit(plan, model, emus, keys, data, starts=[np.array([truth[n] for n in names])])
            lam.append(max(chi_base - chi_effect, 0.0))
        out[f] = _first_crossing(strengths, np.array(lam), detectable_lambda(alpha))
    return out


# A fitted strength within this share of its range from 0 is at its null: the optimiser's tolerance, not an effect.
NULL_SHARE = 1e-6


def at_null(strength: float, bounds) -> bool:
    """Whether a fitted strength is its null (0), to within NULL_SHARE of its range ``bounds`` (low, high)."""
    return abs(strength) <= NULL_SHARE * max(abs(float(bounds[1]) - float(bounds[0])), 1e-300)


def _warm_starts(theta: dict, model: ModelSpec) -> list:
    """Where a leave-one-out fit starts: the full fit's optimum (one condition fewer moves it a little) and, with
    an effect, the same at zero strength (where the base model lives, in case the condition left out was the
    one that asked for the effect). Two starts instead of the full fit's seven."""
    x = np.array(list(theta.values()), float)
    if model.effect is None:
        return [x]
    zero = x.copy()
    zero[-1] = 0.0
    return [x, zero]


def score(plan: Plan, model: ModelSpec, emulators: dict) -> Score:
    """The model fitted to every condition (chi-square, BIC) and its leave-one-condition-out held-out error."""
    keys = [k for k, _ in plan.groups]
    theta, chi2_all = fit(plan, model, emulators, set(keys))
    null_chi2 = None
    if model.effect is not None:
        # The nested null on the candidate's own emulators: the base model as they interpolate it. A candidate's
        # likelihood ratio is taken against this, never against the base model's emulators, which interpolate the
        # same model differently (issue 49: a cohesion fit at strength 0.0 read 8 chi-square units better than the
        # base model's). The candidate's fit cannot be worse than its own null (a local minimum is replaced).
        theta_null, null_chi2 = fit(plan, model, emulators, set(keys), null=True)
        if null_chi2 <= chi2_all:
            theta, chi2_all = theta_null, null_chi2
    errors, noise = [], []
    per_condition = []
    for key, measured in plan.groups:
        if key[0].rig not in plan.heldout_rigs:
            continue
        emu = emulators[key]
        others = set(keys) - {key}
        theta_loo, _ = fit(plan, model, emulators, others, starts=_warm_starts(theta, model))
        pred = _predict(emu, theta_loo)
        mean = float(np.mean(measured))
        errors.append((pred - mean) / mean)
        # What noise alone would give: the measured mean's relative se, the emulator's error at the held-out
        # parameters, and those parameters' own uncertainty from the other conditions (a model with a strength
        # more predicts less sharply; without this term an exact emulator made the bigger model look worse;
        # all relative on the log scale, made relative otherwise).
        _, var = emu.predict(np.array([theta_loo[n] for n in emu.names]))
        names, bounds = _fit_bounds(plan, model, emulators, others)
        var_theta = prediction_variance(emu, theta_loo, names,
                                        parameter_covariance(plan, theta_loo, names, bounds, emulators, others))
        _, se = plan.measured[key]
        scale = 1.0 if emu.log else max(abs(mean), 1e-12)
        noise.append((se ** 2 + var + var_theta) / scale ** 2)
        per_condition.append(HeldOut(rig=key[0].rig, condition=key[0].label(), observable=key[1], measured=mean,
                                     predicted_heldout=pred, relative_error=(pred - mean) / mean,
                                     noise_relative_sd=math.sqrt(noise[-1])))
    n, k = len(keys), len(theta)
    params = plan.base.with_values(theta).with_values(model.fixed_values())
    return Score(effect=model.effect, theta=theta, params=params.as_dict(), chi2=chi2_all, n=n, k=k,
                 null_chi2=null_chi2,
                 at_null=model.effect is not None and at_null(theta[model.strength_key], plan.names_bounds(model)[1][-1]),
                 heldout_error=float(np.sqrt(np.mean(np.square(errors)))),
                 heldout_misfit=heldout_misfit(errors, noise, [c.rig for c in per_condition]),
                 heldout=tuple(per_condition), heldout_error_by_rig=heldout_error_by_rig(per_condition))
