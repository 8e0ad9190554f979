"""Emulators and recalibration for diagnosis: each measured condition's response over the model's own parameters.

For the base model and for each candidate effect, the parameters the data can inform (bean-steel restitution
from drop tests, static friction from slide tests, rolling friction from roll tests) and the effect's strength
are recalibrated on the measurements. To keep that affordable each measured condition gets an emulator of its
mean response (calibration/mean_emulator.py: a Gaussian process over the replicate means of a small grid over the
model's own parameters of that rig, 1-D for the base model, 2-D with an effect; its variance is that of the
mean). Calibration then minimises the chi-square of the emulated means against the measured means (the measured
mean's standard error, plus the emulated mean's variance, plus a 1 % floor for what neither captures).

Held-out error: leave-one-condition-out over every rig with at least three conditions: calibrate on the others,
predict the one left out, RMS of the relative errors. The ranking and verdicts are in diagnosis/diagnose.py.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from beans import ContactParams
from beans.effects import REGISTRY
from calibration.mean_emulator import ConditionEmulator, mean_and_se, pooled_run_scatter, replicates_agree_exactly
from calibration.diagnosis.measurements import MeasurementSet, build_rig
from calibration.diagnosis.simulate import simulate_conditions
from calibration.errors import CalibrationFailure, InputError
from calibration.runner import Runner, RunSpec

RIG_PARAMETER = {"drop": "bean_steel.restitution", "slide": "bean_steel.static_friction",
                 "roll": "bean_steel.rolling_friction"}
POSITIVE = {"rebound_mm", "roll_distance_mm"}  # emulated on a log scale
FLOOR = 0.01  # relative floor on every condition's uncertainty (emulator and engine residue)
MIN_HELDOUT_CONDITIONS = 3
MAX_REPEATS = 8  # the run budget: seeds a design point may get while the emulated mean is less sure than the data


def parameter_bounds(key: str, value: float) -> tuple[float, float]:
    """The window a recalibration may move a base parameter in."""
    if key.endswith("restitution"):
        return max(0.05, 0.5 * value), min(1.0, 1.5 * value)
    if key.endswith("static_friction"):
        return 0.6 * value, 1.6 * value
    return 0.4 * value, 2.5 * value


@dataclass
class ModelSpec:
    """The base model (effect None) or the base model plus one effect, with the parameters to calibrate."""

    effect: str | None
    effect_values: dict  # the effect's fixed parameters (its strength is calibrated)

    @classmethod
    def candidate(cls, effect: str, values: dict | None = None) -> "ModelSpec":
        """A catalogue effect as a candidate: its strength calibrated, its other parameters at their defaults
        (or ``values``)."""
        effect_cls = REGISTRY.get(effect)
        fixed = {k: p.default for k, p in effect_cls.parameters.items() if k != effect_cls.strength}
        return cls(effect, {**fixed, **(values or {})})

    @property
    def strength_key(self) -> str | None:
        return None if self.effect is None else f"effects.{self.effect}.{REGISTRY.get(self.effect).strength}"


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


def heldout_misfit(errors, noise_variances) -> float:
    """The held-out error beyond what noise alone gives: sqrt(max(mean(e^2 - noise^2), 0)), e the relative
    held-out errors, noise^2 the variance of each from the measured mean's se and the emulator. With 10
    replicates a condition the measured means alone are 8-12 % uncertain, so even the true model's held-out
    error is ~10 % and the raw error of a right effect falls by a fraction of what it explains; this is the part
    a model is answerable for (an unbiased estimate of its mean squared discrepancy, clipped at 0)."""
    excess = float(np.mean(np.square(errors) - np.asarray(noise_variances)))
    return math.sqrt(max(excess, 0.0))


def heldout_error_by_rig(per_condition: list[dict]) -> dict:
    """{rig: RMS relative held-out error over its conditions}. The overall figure pools rigs whose noise differs
    several-fold: a 12-sphere drop's measured mean is ~10 % uncertain, a slide's ~1 %, so an effect that shows on
    the slides alone (cohesion) can cut their error by most of it and the overall error hardly at all."""
    by_rig: dict = {}
    for entry in per_condition:
        by_rig.setdefault(entry["rig"], []).append(entry["relative_error"])
    return {rig: float(np.sqrt(np.mean(np.square(e)))) for rig, e in by_rig.items()}


def seed_correlation(keys, n_points: int, runs: dict) -> np.ndarray:
    """Correlation across conditions of the runs' deviations from their design point's mean, pooled over the
    design points, pairing runs by seed (every condition and point has the same seeds): how much an emulator's
    error at one condition goes with its error at another. Complete seeds only, so the matrix is a correlation
    matrix (positive semi-definite); the identity when fewer than three seeds pair up."""
    deviations = []
    for j in range(n_points):
        by_seed = [{o.seed: o.values[obs] for o in runs[(j, cond)] if o.ok} for cond, obs in keys]
        seeds = sorted(set.intersection(*(set(d) for d in by_seed)))
        if len(seeds) < 2:
            continue
        block = np.array([[math.log(max(d[s], 1e-9)) if obs in POSITIVE else d[s] for s in seeds]
                          for d, (_, obs) in zip(by_seed, keys)])
        deviations.append(block - block.mean(axis=1, keepdims=True))
    if not deviations or sum(b.shape[1] for b in deviations) < 3:
        return np.eye(len(keys))
    d = np.concatenate(deviations, axis=1)
    ss = np.sqrt((d ** 2).sum(axis=1))
    ss[ss == 0] = 1.0
    corr = (d @ d.T) / np.outer(ss, ss)
    np.fill_diagonal(corr, 1.0)
    return corr


def _design(bounds, per_axis, strength_axis=None):
    """A full grid; the effect-strength axis (if any) spaced quadratically from 0, where a nested effect's
    interesting values are (a weak effect is the common case, and the response is most curved there)."""
    axes = [np.linspace(lo, hi, per_axis) for lo, hi in bounds]
    if strength_axis is not None:
        lo, hi = bounds[strength_axis]
        axes[strength_axis] = lo + (hi - lo) * np.linspace(0, 1, per_axis) ** 2
    return np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(bounds), -1).T


class Diagnosis:
    """Runs the simulations for the emulators of every model and scores the models."""

    def __init__(self, measurements: MeasurementSet, base: ContactParams, runner: Runner, *, repeats=2, per_axis=5,
                 seed=0, setup_overrides=None, max_repeats: int | None = None):
        self.meas, self.base, self.runner = measurements, base.without_effects(), runner
        self.repeats, self.per_axis, self.seed = repeats, per_axis, seed
        self.max_repeats = max(repeats, MAX_REPEATS if max_repeats is None else max_repeats)
        self.repeats_used: dict = {}  # (effect, rig) -> seeds a design point got
        self.design_points: dict = {}  # (effect, rig) -> points of its emulators' grid (more when refined)
        self._emulator_memo: dict = {}
        self.setup_overrides = setup_overrides
        self.groups = list(measurements.groups.items())  # [((cond, obs), values)]
        self._measured = {key: mean_and_se(values, key[1] in POSITIVE) for key, values in self.groups}
        self.rigs = sorted({c.rig for (c, _), _ in self.groups})
        unsupported = [r for r in self.rigs if r not in RIG_PARAMETER]
        if unsupported:
            raise InputError(f"diagnose supports the rigs {', '.join(RIG_PARAMETER)}; got {', '.join(unsupported)}")
        self.base_keys = [RIG_PARAMETER[r] for r in self.rigs]
        self.base_bounds = {k: parameter_bounds(k, self.base.get(k)) for k in self.base_keys}
        counts = {r: sum(1 for (c, _), _ in self.groups if c.rig == r) for r in self.rigs}
        self.heldout_rigs = [r for r, n in counts.items() if n >= MIN_HELDOUT_CONDITIONS]
        if not self.heldout_rigs:
            raise InputError(f"diagnose needs at least {MIN_HELDOUT_CONDITIONS} conditions of one rig to hold some "
                             f"out; got {counts}")

    # -- emulators ----------------------------------------------------------------------------------
    def _emulators(self, model: ModelSpec) -> dict:
        """{(condition, observable): emulator of its mean}, from one batch of runs per rig: every design point x
        condition x seed, the same seeds everywhere (common random numbers). Seeds are added, up to
        ``max_repeats`` a point, until the emulated mean is three times as sure as the measurement
        (run sd / sqrt(repeats) <= measured se / 3) at every condition of the rig."""
        emulators = {}
        for rig in self.rigs:
            names = [RIG_PARAMETER[rig]]
            bounds = [self.base_bounds[RIG_PARAMETER[rig]]]
            if model.effect is not None:
                cls = REGISTRY.get(model.effect)
                names.append(model.strength_key)
                bounds.append((0.0, cls.parameters[cls.strength].high))
            design = _design(bounds, self.per_axis if len(names) > 1 else 2 * self.per_axis - 1,
                             strength_axis=1 if model.effect is not None else None)
            keys = [k for k, _ in self.groups if k[0].rig == rig]
            conds = list(dict.fromkeys(c for c, _ in keys))
            fixed = {} if model.effect is None else {f"effects.{model.effect}.{k}": v
                                                     for k, v in model.effect_values.items()}
            params = [self.base.with_values({**dict(zip(names, theta)), **fixed}) for theta in design]
            runs, repeats = {}, 0
            target = self.repeats
            while repeats < target:
                runs.update(self._batch(conds, params, range(repeats, target)))
                repeats = target
                target = min(self.max_repeats, max(target, self._repeats_needed(keys, design, runs, repeats)))
            rig_emulators = self._fit_emulators(keys, names, bounds, design, runs)
            if model.effect is not None and self._points_limited(keys, design, runs, rig_emulators):
                design, runs = self._refined(bounds, names, fixed, conds, design, runs)
                rig_emulators = self._fit_emulators(keys, names, bounds, design, runs)
            emulators.update(rig_emulators)
            for key, row in zip(keys, seed_correlation(keys, len(design), runs)):
                emulators[key].correlation_ = dict(zip(keys, row))
            self.repeats_used[(model.effect, rig)] = repeats
            self.design_points[(model.effect, rig)] = len(design)
        return emulators

    def planned_runs(self, candidates: list[str]) -> tuple[int, int]:
        """(runs at the first seeds, runs at most) that the emulators of the base model and of ``candidates``
        need, before any is simulated (the cache may already hold some)."""
        first, most = self._planned_by_rig(candidates)
        return sum(first.values()), sum(most.values())

    def _planned_by_rig(self, candidates):
        first, most = {}, {}
        for effect in [None, *candidates]:
            points = (2 * self.per_axis - 1) if effect is None else self.per_axis ** 2
            for rig in self.rigs:
                n = points * sum(1 for (c, _), _ in self.groups if c.rig == rig)
                first[rig] = first.get(rig, 0) + n * self.repeats
                most[rig] = most.get(rig, 0) + n * self.max_repeats
        return first, most

    def planned_seconds(self, candidates: list[str], workers: int | None = None) -> tuple[float, float]:
        """(wall seconds at the first seeds, at most) for the runs ``planned_runs`` counts, on ``workers``
        processes (default the Runner's local workers), from one run of each measured condition at the base parameters (made now, or its time as
        recorded in the cache when it was made) -- an estimate before any emulator run; cached runs cost nothing,
        so a rerun takes less."""
        import os
        pilot = simulate_conditions(self.meas.conditions(), self.base, self.runner.quiet(), repeats=1,
                                    setup_overrides=self.setup_overrides)
        per_run = {}
        for rig in self.rigs:
            times = [o.metadata.get("wall_s", 0.0) for c, obs in pilot.items() if c.rig == rig for o in obs]
            per_run[rig] = float(np.median(times)) if times else 0.0
        workers = workers or self.runner.jobs or os.cpu_count() or 1
        first, most = self._planned_by_rig(candidates)
        return (sum(first[r] * per_run[r] for r in self.rigs) / workers,
                sum(most[r] * per_run[r] for r in self.rigs) / workers)

    def _batch(self, conds, params, seeds) -> dict:
        """{(design index, condition): [observation, ...]}: every design point x condition x seed as one batch."""
        index = [(j, cond) for j in range(len(params)) for cond in conds]
        rigs = {cond: build_rig(cond, self.setup_overrides) for cond in conds}
        specs = [RunSpec.of(rigs[cond], params[j], seed, point=i) for i, (j, cond) in enumerate(index)
                 for seed in seeds]
        done = self.runner.run(specs, label=f"diagnose {specs[0].rig} emulator runs")  # conds: one rig's
        return {key: done.at(i) for i, key in enumerate(index)}

    def _fit_emulators(self, keys, names, bounds, design, runs) -> dict:
        """{key: ConditionEmulator} of one rig's conditions from the runs at ``design``."""
        out = {}
        for key in keys:
            cond, obs = key
            groups = [np.array([o.values[obs] for o in runs[(j, cond)] if o.ok]) for j in range(len(design))]
            if sum(len(g) for g in groups) < 3:
                raise CalibrationFailure(f"diagnose: too few successful runs to emulate {cond.label()}")
            out[key] = ConditionEmulator(names, bounds, obs in POSITIVE, self.seed, common_seeds=True).fit(design, groups)
        return out

    def _points_limited(self, keys, design, runs, emulators) -> bool:
        """Whether more design points, not more seeds, would make these emulators surer: the seeds agree exactly
        at every condition (a glued slider, a one-sphere bean), or at some condition they agree exactly and the
        emulator misses its own design points by more than a third of the measured se there (the accuracy the
        seeds are chosen for). A 12-sphere bean's roll is deterministic at most conditions, and on a 4 x 4 grid
        the viscous-rolling-resistance emulators missed their points by 8-13 % against a measured 1-2 %: the
        roll case came out `ambiguous` in 8 of 10 labs."""
        exact = [replicates_agree_exactly([[o.values[obs] for o in runs[(j, cond)] if o.ok]
                                           for j in range(len(design))], obs in POSITIVE) for cond, obs in keys]
        if all(exact):
            return True
        return any(is_exact and emulators[key].misfit_var_ > (self._measured[key][1] / 3) ** 2
                   for key, is_exact in zip(keys, exact))

    def _refined(self, bounds, names, fixed, conds, design, runs):
        """For deterministic runs: the grid refined to 2 per_axis - 1 points a side (the coarse points are among
        them and keep their seeds, which tell the emulator the runs are exact), one seed at each new point. On a
        4 x 4 grid the strength axis has 4 levels, too few for a sharply curved effect (load-dependent friction
        failed its own fit in 2 of 10 virtual labs); 7 x 7 costs 33 more runs a condition."""
        fine = _design(bounds, 2 * self.per_axis - 1, strength_axis=1)
        params = [self.base.with_values({**dict(zip(names, theta)), **fixed}) for theta in fine]
        fresh = self._batch(conds, params, range(1))
        merged = {}
        for j, theta in enumerate(fine):
            coarse = [i for i, c in enumerate(design) if np.allclose(c, theta, rtol=1e-9, atol=1e-12)]
            for cond in conds:
                merged[(j, cond)] = runs[(coarse[0], cond)] if coarse else fresh[(j, cond)]
        return fine, merged

    def _repeats_needed(self, keys, design, runs, repeats) -> int:
        """Seeds a point needs so that run sd / sqrt(seeds) <= measured se / 3 at every condition (on the
        emulator's scale); the measured se of a single replicate is unknown, so such a condition asks nothing."""
        needed = repeats
        for cond, obs in keys:
            log = obs in POSITIVE
            groups = [[o.values[obs] for o in runs[(j, cond)] if o.ok] for j in range(len(design))]
            sd, _ = pooled_run_scatter(groups, log)
            _, se = self._measured[(cond, obs)]
            if sd and se > 0:
                needed = max(needed, math.ceil((3 * sd / se) ** 2))
        return needed

    # -- calibration -----------------------------------------------------------------------------------
    def _names_bounds(self, model):
        names = list(self.base_keys)
        bounds = [self.base_bounds[k] for k in names]
        if model.effect is not None:
            cls = REGISTRY.get(model.effect)
            names.append(model.strength_key)
            bounds.append((0.0, cls.parameters[cls.strength].high))
        return names, np.asarray(bounds, float)

    def _chi2(self, theta_all, names, emulators, use, measured=None):
        """chi2 = r' C^-1 r over the conditions in ``use``: r the emulated minus the measured means, C the measured
        means' variances (independent replicates) + the floor + the emulators' errors, correlated across a rig's
        conditions (common seeds: ``seed_correlation``). A run whose bean bounces high at one height tends to at
        every height (the orientation at impact), so much of an emulator's error is a common level that the
        base parameter absorbs; treating the errors as independent would count it against every shape."""
        r, cov = self._residuals(theta_all, names, emulators, use, measured)
        return float(r @ np.linalg.solve(cov, r))

    def best_fit(self, model: ModelSpec, keys=None, values: dict | None = None) -> tuple[dict, float]:
        """The model's best parameters and chi-square over ``keys`` (default: every measured condition), with the
        measured (mean, se) of some keys given by ``values`` instead (on the emulators' scale: the log of the mean
        and the relative se for heights and distances). What a model would make of a measurement not yet taken
        (recommend.py)."""
        use = set(keys) if keys is not None else {k for k, _ in self.groups}
        return self._fit(model, self.emulators(model), use, {**self._measured, **(values or {})})

    def emulated_mean(self, model: ModelSpec, theta: dict, key) -> tuple[float, float]:
        """The emulated mean of condition ``key`` at parameters ``theta`` and its variance, on the emulators' scale."""
        emu = self.emulators(model)[key]
        return emu.predict(np.array([theta[n] for n in emu.names]))

    def _residuals(self, theta_all, names, emulators, use, measured=None):
        """(r, C) of ``_chi2``."""
        values = dict(zip(names, theta_all))
        keys = [key for key, _ in self.groups if key in use]
        r = np.empty(len(keys))
        sd_emu = np.empty(len(keys))
        diag = np.empty(len(keys))
        for i, key in enumerate(keys):
            emu = emulators[key]
            m, var = emu.predict(np.array([values[n] for n in emu.names]))
            y, se = (self._measured if measured is None else measured)[key]
            floor = FLOOR if emu.log else FLOOR * abs(y)
            r[i], sd_emu[i], diag[i] = m - y, math.sqrt(var), se ** 2 + floor ** 2
        corr = np.array([[emulators[a].correlation_.get(b, 0.0) for b in keys] for a in keys])
        return r, np.diag(diag) + corr * np.outer(sd_emu, sd_emu)

    def _fit(self, model, emulators, use, measured=None, starts=None):
        names, bounds = self._names_bounds(model)
        if starts is None:
            rng = np.random.default_rng(self.seed)
            starts = [bounds.mean(axis=1)] + [bounds[:, 0] + rng.random(len(names)) * (bounds[:, 1] - bounds[:, 0])
                                              for _ in range(5)]
            if model.effect is not None:  # also start from zero strength, where the base model lives
                s = bounds.mean(axis=1).copy()
                s[-1] = 0.0
                starts.append(s)
        best = None
        for x0 in starts:
            res = optimize.minimize(self._chi2, np.clip(x0, bounds[:, 0], bounds[:, 1]),
                                    args=(names, emulators, use, measured), method="L-BFGS-B", bounds=bounds)
            if best is None or res.fun < best.fun:
                best = res
        return dict(zip(names, map(float, best.x))), float(best.fun)

    def _predict(self, emu, theta_values):
        m, _ = emu.predict(np.array([theta_values[n] for n in emu.names]))
        return emu.natural(m)

    def influences(self, model: ModelSpec) -> bool:
        """Whether the effect at full strength changes any measured condition at all (at the base values)."""
        cls = REGISTRY.get(model.effect)
        fixed = {f"effects.{model.effect}.{k}": v for k, v in model.effect_values.items()}
        conds = [c for c in self.meas.conditions()]
        off = simulate_conditions(conds, self.base, self.runner, repeats=1, setup_overrides=self.setup_overrides)
        full = self.base.with_values({**fixed, model.strength_key: cls.parameters[cls.strength].high})
        on = simulate_conditions(conds, full, self.runner, repeats=1, setup_overrides=self.setup_overrides)
        return any(a.values != b.values for c in conds for a, b in zip(off[c], on[c]))

    def emulators(self, model: ModelSpec) -> dict:
        """The model's emulators, built (and their runs made) on first use."""
        key = (model.effect, tuple(sorted(model.effect_values.items())))
        if key not in self._emulator_memo:
            self._emulator_memo[key] = self._emulators(model)
        return self._emulator_memo[key]

    def detectable_strength(self, model: ModelSpec, base_theta: dict, replicate_factors=(1, 2, 4),
                            alpha: float = 0.01) -> dict:
        """The smallest strength of ``model``'s effect that these conditions would detect 80 % of the time at
        p < ``alpha``, now and with ``f`` times the replicates: {f: strength or None (not even at the top of its
        range)}.

        Noise-free data are made with the effect's own emulators at the base parameters found and strength s; the
        likelihood-ratio statistic of the base model against the effect on those data is the noncentrality
        lambda(s) of the test (its expected value under that truth, less 1). The test (the chi-square mixture:
        sqrt(LR) > z_(1-alpha)) detects with 80 % power once lambda >= ``detectable_lambda(alpha)``. f times the replicates divides the measured means' variance by f; the emulators'
        variance stays, so when it dominates more replicates help little (raise --max-repeats instead).
        """
        base, emus_base = ModelSpec(None, {}), self.emulators(ModelSpec(None, {}))
        emus = self.emulators(model)
        names, bounds = self._names_bounds(model)
        keys = {k for k, _ in self.groups}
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
                                 self._measured[key][1] / math.sqrt(f))
                _, chi_base = self._fit(base, emus_base, keys, data, starts=[base_start])
                _, chi_effect = self._fit(model, emus, keys, data,
                                          starts=[np.array([truth[n] for n in names])])
                lam.append(max(chi_base - chi_effect, 0.0))
            out[f] = _first_crossing(strengths, np.array(lam), detectable_lambda(alpha))
        return out

    def score(self, model: ModelSpec) -> dict:
        emulators = self.emulators(model)
        keys = [k for k, _ in self.groups]
        theta, chi2 = self._fit(model, emulators, set(keys))
        errors, noise = [], []
        per_condition = []
        for key, measured in self.groups:
            if key[0].rig not in self.heldout_rigs:
                continue
            emu = emulators[key]
            theta_loo, _ = self._fit(model, emulators, set(keys) - {key})
            pred = self._predict(emu, theta_loo)
            mean = float(np.mean(measured))
            errors.append((pred - mean) / mean)
            # What noise alone would give: the measured mean's relative se and the emulator's error at the
            # held-out parameters (both relative on the log scale; made relative otherwise).
            _, var = emu.predict(np.array([theta_loo[n] for n in emu.names]))
            _, se = self._measured[key]
            scale = 1.0 if emu.log else max(abs(mean), 1e-12)
            noise.append((se ** 2 + var) / scale ** 2)
            per_condition.append({"rig": key[0].rig, "condition": key[0].label(), "observable": key[1], "measured": mean,
                                  "predicted_heldout": pred, "relative_error": (pred - mean) / mean,
                                  "noise_relative_sd": math.sqrt(noise[-1])})
        n, k = len(keys), len(theta)
        params = self.base.with_values(theta)
        if model.effect is not None:
            params = params.with_values({f"effects.{model.effect}.{kk}": v for kk, v in model.effect_values.items()})
        return {"effect": model.effect, "theta": theta, "params": params.as_dict(), "chi2": chi2, "n": n, "k": k,
                "bic": chi2 + k * math.log(n), "heldout_error": float(np.sqrt(np.mean(np.square(errors)))),
                "heldout_misfit": heldout_misfit(errors, noise), "heldout": per_condition,
                "heldout_error_by_rig": heldout_error_by_rig(per_condition)}
