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
    held-out errors, noise^2 the variance of each from the measured mean's se and the emulator. With 10
    replicates a condition the measured means alone are 8-12 % uncertain, so even the true model's held-out
    error is ~10 % and the raw error of a right effect falls by a fraction of what it explains; this is the part
    a model is answerable for (an unbiased estimate of its mean squared discrepancy, clipped at 0).

    With ``rigs`` (each condition's rig) the excess is clipped at 0 rig by rig before it is pooled: on a whole
    bench's set the drops' noise (a mean of ten 12-sphere drops ~5-10 % uncertain) overshoots their errors as often
    as not, and pooled unclipped it cancelled the rolls' 8 % misfit (measured: base model "beyond noise 0.0 %" with
    the rolls' held-out error 8.0 %, so no candidate could show a reduction). One rig alone: the same number."""
    e2, noise = np.square(np.asarray(errors, float)), np.asarray(noise_variances, float)
    labels = np.zeros(len(e2), int) if rigs is None else np.unique(np.asarray(rigs), return_inverse=True)[1]
    excess = sum(max(float(np.sum(e2[labels == g] - noise[labels == g])), 0.0) for g in np.unique(labels))
    return math.sqrt(excess / len(e2))


def heldout_error_by_rig(per_condition: list[dict]) -> dict:
    """{rig: RMS relative held-out error over its conditions}. The overall figure pools rigs whose noise differs
    several-fold: a 12-sphere drop's measured mean is ~10 % uncertain, a slide's ~1 %, so an effect that shows on
    the slides alone (cohesion) can cut their error by most of it and the overall error hardly at all."""
    by_rig: dict = {}
    for entry in per_condition:
        by_rig.setdefault(entry["rig"], []).append(entry["relative_error"])
    return {rig: float(np.sqrt(np.mean(np.square(e)))) for rig, e in by_rig.items()}


def condition_variance(y: float, se: float, log: bool) -> float:
    """The variance a fit gives a measured condition: its mean's se squared plus the FLOOR (relative: on the log
    scale as it stands, scaled by the mean otherwise)."""
    floor = FLOOR if log else FLOOR * abs(y)
    return se ** 2 + floor ** 2


def residuals(plan: Plan, theta_all, names, emulators, use, measured=None):
    """(r, C) of ``chi2``: r the emulated minus the measured means, C the measured means' variances (independent
    replicates) + the floor + the emulators' errors, correlated across a rig's conditions (common seeds:
    ``emulators.seed_correlation``). A run whose bean bounces high at one height tends to at every height (the
    orientation at impact), so much of an emulator's error is a common level that the base parameter absorbs;
    treating the errors as independent would count it against every shape."""
    values = dict(zip(names, theta_all))
    keys = [key for key, _ in plan.groups if key in use]
    r = np.empty(len(keys))
    sd_emu = np.empty(len(keys))
    diag = np.empty(len(keys))
    for i, key in enumerate(keys):
        emu = emulators[key]
        m, var = emu.predict(np.array([values[n] for n in emu.names]))
        y, se = (plan.measured if measured is None else measured)[key]
        r[i], sd_emu[i], diag[i] = m - y, math.sqrt(var), condition_variance(y, se, emu.log)
    corr = np.array([[emulators[a].correlation_.get(b, 0.0) for b in keys] for a in keys])
    return r, np.diag(diag) + corr * np.outer(sd_emu, sd_emu)


def chi2(theta_all, plan: Plan, names, emulators, use, measured=None) -> float:
    """chi2 = r' C^-1 r over the conditions in ``use`` (``residuals``)."""
    r, cov = residuals(plan, theta_all, names, emulators, use, measured)
    return float(r @ np.linalg.solve(cov, r))


def fit(plan: Plan, model: ModelSpec, emulators, use, measured=None, starts=None) -> tuple[dict, float]:
    """The model's best parameters over the conditions in ``use`` and their chi-square (L-BFGS-B from the centre,
    five seeded random starts and, with an effect, zero strength)."""
    names, bounds = plan.names_bounds(model)
    if model.effect is not None and not any(model.strength_key in emulators[k].names for k in use):
        # Screened out of every rig used (screen.py): the strength moves nothing, so it stays at zero, not at
        # whatever start the optimiser happened to keep.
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
        res = optimize.minimize(chi2, np.clip(x0, bounds[:, 0], bounds[:, 1]),
                                args=(plan, names, emulators, use, measured), method="L-BFGS-B", bounds=bounds)
        if best is None or res.fun < best.fun:
            best = res
    return dict(zip(names, map(float, best.x))), float(best.fun)


def _predict(emu, theta_values) -> float:
    m, _ = emu.predict(np.array([theta_values[n] for n in emu.names]))
    return emu.natural(m)


def detectable_strength(plan: Plan, model: ModelSpec, emus_base: dict, emus: dict, base_theta: dict,
                        replicate_factors=(1, 2, 4), alpha: float = 0.01) -> dict:
    """The smallest strength of ``model``'s effect that these conditions would detect 80 % of the time at
    p < ``alpha``, now and with ``f`` times the replicates: {f: strength or None (not even at the top of its
    range)}.

    Noise-free data are made with the effect's own emulators at the base parameters found and strength s; the
    likelihood-ratio statistic of the base model against the effect on those data is the noncentrality
    lambda(s) of the test (its expected value under that truth, less 1). The test (the chi-square mixture:
    sqrt(LR) > z_(1-alpha)) detects with 80 % power once lambda >= ``detectable_lambda(alpha)``. f times the
    replicates divides the measured means' variance by f; the emulators' variance stays, so when it dominates
    more replicates help little (raise --max-repeats instead).
    """
    base = ModelSpec(None, {})
    names, bounds = plan.names_bounds(model)
    keys = {k for k, _ in plan.groups}
    strengths = bounds[-1, 1] * np.geomspace(1 / 256, 1.0, 17)
    base_start = np.array([base_theta[n] for n in names[:-1]])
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
            _, chi_base = fit(plan, base, emus_base, keys, data, starts=[base_start])
            _, chi_effect = fit(plan, model, emus, keys, data, starts=[np.array([truth[n] for n in names])])
            lam.append(max(chi_base - chi_effect, 0.0))
        out[f] = _first_crossing(strengths, np.array(lam), detectable_lambda(alpha))
    return out


def score(plan: Plan, model: ModelSpec, emulators: dict) -> dict:
    """The model fitted to every condition (chi-square, BIC) and its leave-one-condition-out held-out error."""
    keys = [k for k, _ in plan.groups]
    theta, chi2_all = fit(plan, model, emulators, set(keys))
    errors, noise = [], []
    per_condition = []
    for key, measured in plan.groups:
        if key[0].rig not in plan.heldout_rigs:
            continue
        emu = emulators[key]
        theta_loo, _ = fit(plan, model, emulators, set(keys) - {key})
        pred = _predict(emu, theta_loo)
        mean = float(np.mean(measured))
        errors.append((pred - mean) / mean)
        # What noise alone would give: the measured mean's relative se and the emulator's error at the
        # held-out parameters (both relative on the log scale; made relative otherwise).
        _, var = emu.predict(np.array([theta_loo[n] for n in emu.names]))
        _, se = plan.measured[key]
        scale = 1.0 if emu.log else max(abs(mean), 1e-12)
        noise.append((se ** 2 + var) / scale ** 2)
        per_condition.append({"rig": key[0].rig, "condition": key[0].label(), "observable": key[1], "measured": mean,
                              "predicted_heldout": pred, "relative_error": (pred - mean) / mean,
                              "noise_relative_sd": math.sqrt(noise[-1])})
    n, k = len(keys), len(theta)
    params = plan.base.with_values(theta).with_values(model.fixed_values())
    return {"effect": model.effect, "theta": theta, "params": params.as_dict(), "chi2": chi2_all, "n": n, "k": k,
            "bic": chi2_all + k * math.log(n), "heldout_error": float(np.sqrt(np.mean(np.square(errors)))),
            "heldout_misfit": heldout_misfit(errors, noise, [c["rig"] for c in per_condition]),
            "heldout": per_condition,
            "heldout_error_by_rig": heldout_error_by_rig(per_condition)}
