"""Emulators and recalibration for diagnosis: each measured condition's response over the model's own parameters.

For the base model and for each candidate effect, the parameters the data can inform (bean-steel restitution
from drop tests, static friction from slide tests, rolling friction from roll tests) and the effect's strength
are recalibrated on the measurements. To keep that affordable each measured condition gets an emulator of its
mean response (diagnosis/mean_emulator.py: a Gaussian process over the replicate means of a small grid over the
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
from calibration.diagnosis.mean_emulator import ConditionEmulator, mean_and_se, pooled_run_scatter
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

    @property
    def strength_key(self) -> str | None:
        return None if self.effect is None else f"effects.{self.effect}.{REGISTRY.get(self.effect).strength}"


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
        self.setup_overrides = setup_overrides
        self.groups = list(measurements.groups.items())  # [((cond, obs), values)]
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
            for key in keys:
                cond, obs = key
                groups = [np.array([o.values[obs] for o in runs[(j, cond)] if o.ok]) for j in range(len(design))]
                if sum(len(g) for g in groups) < 3:
                    raise CalibrationFailure(f"diagnose: too few successful runs to emulate {cond.label()}")
                emulators[key] = ConditionEmulator(names, bounds, obs in POSITIVE, self.seed).fit(design, groups)
            self.repeats_used[(model.effect, rig)] = repeats
        return emulators

    def planned_runs(self, candidates: list[str]) -> tuple[int, int]:
        """(runs at the first seeds, runs at most) that the emulators of the base model and of ``candidates``
        need, before any is simulated (the cache may already hold some)."""
        first = most = 0
        for effect in [None, *candidates]:
            points = (2 * self.per_axis - 1) if effect is None else self.per_axis ** 2
            n = sum(points * sum(1 for (c, _), _ in self.groups if c.rig == rig) for rig in self.rigs)
            first, most = first + n * self.repeats, most + n * self.max_repeats
        return first, most

    def _batch(self, conds, params, seeds) -> dict:
        """{(design index, condition): [observation, ...]}: every design point x condition x seed as one batch."""
        index = [(j, cond) for j in range(len(params)) for cond in conds]
        rigs = {cond: build_rig(cond, self.setup_overrides) for cond in conds}
        specs = [RunSpec.of(rigs[cond], params[j], seed, point=i) for i, (j, cond) in enumerate(index)
                 for seed in seeds]
        done = self.runner.run(specs, label=f"diagnose {specs[0].rig} emulator runs")  # conds: one rig's
        return {key: done.at(i) for i, key in enumerate(index)}

    def _repeats_needed(self, keys, design, runs, repeats) -> int:
        """Seeds a point needs so that run sd / sqrt(seeds) <= measured se / 3 at every condition (on the
        emulator's scale); the measured se of a single replicate is unknown, so such a condition asks nothing."""
        needed = repeats
        for cond, obs in keys:
            log = obs in POSITIVE
            groups = [[o.values[obs] for o in runs[(j, cond)] if o.ok] for j in range(len(design))]
            sd, _ = pooled_run_scatter(groups, log)
            _, se = mean_and_se(self.meas.groups[(cond, obs)], log)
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

    def _chi2(self, theta_all, names, emulators, use):
        values = dict(zip(names, theta_all))
        total = 0.0
        for key, measured in self.groups:
            if key not in use:
                continue
            emu = emulators[key]
            m, var = emu.predict(np.array([values[n] for n in emu.names]))
            y, se = mean_and_se(measured, emu.log)
            floor = FLOOR if emu.log else FLOOR * abs(y)
            total += (m - y) ** 2 / (se ** 2 + var + floor ** 2)
        return total

    def _fit(self, model, emulators, use):
        names, bounds = self._names_bounds(model)
        rng = np.random.default_rng(self.seed)
        starts = [bounds.mean(axis=1)] + [bounds[:, 0] + rng.random(len(names)) * (bounds[:, 1] - bounds[:, 0])
                                          for _ in range(5)]
        if model.effect is not None:  # also start from zero strength, where the base model lives
            s = bounds.mean(axis=1).copy()
            s[-1] = 0.0
            starts.append(s)
        best = None
        for x0 in starts:
            res = optimize.minimize(self._chi2, x0, args=(names, emulators, use), method="L-BFGS-B", bounds=bounds)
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

    def score(self, model: ModelSpec) -> dict:
        emulators = self._emulators(model)
        keys = [k for k, _ in self.groups]
        theta, chi2 = self._fit(model, emulators, set(keys))
        errors = []
        per_condition = []
        for key, measured in self.groups:
            if key[0].rig not in self.heldout_rigs:
                continue
            emu = emulators[key]
            theta_loo, _ = self._fit(model, emulators, set(keys) - {key})
            pred = self._predict(emu, theta_loo)
            mean = float(np.mean(measured))
            errors.append((pred - mean) / mean)
            per_condition.append({"condition": key[0].label(), "observable": key[1], "measured": mean,
                                  "predicted_heldout": pred, "relative_error": (pred - mean) / mean})
        n, k = len(keys), len(theta)
        params = self.base.with_values(theta)
        if model.effect is not None:
            params = params.with_values({f"effects.{model.effect}.{kk}": v for kk, v in model.effect_values.items()})
        return {"effect": model.effect, "theta": theta, "params": params.as_dict(), "chi2": chi2, "n": n, "k": k,
                "bic": chi2 + k * math.log(n), "heldout_error": float(np.sqrt(np.mean(np.square(errors)))),
                "heldout": per_condition}
