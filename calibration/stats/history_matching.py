"""History matching in waves: rule out the parameters a stochastic simulator cannot reconcile with a measurement.

The method of Vernon, Goldstein & Bower (2010, Bayesian Analysis 5, 619-669; the R package hmer): an emulator of
the simulator's *mean* output is fitted to the runs made so far, and a parameter point x is implausible when

    I(x) = |z - E[f(x)]| / sqrt(V_obs + V_em(x) + V_disc) > cutoff      (3 by default; Pukelsheim's 3-sigma rule)

with z the measurement, V_obs the variance of the measured mean, V_em(x) the emulator's variance of the model's
mean at x (not one run's scatter: calibration/stats/mean_emulator.py) and V_disc a model discrepancy.
Each wave runs new points only inside the region not yet ruled out, so the emulator becomes accurate where it
matters; the waves stop when that region stops shrinking or the emulator there is already more certain than the
measurement. The answer is the not-ruled-out set, not a point.

The waves are not nested: every wave's emulators are fitted to every run made so far (the first wave's cover the
whole box), so each wave judges the whole box again and the region is what the latest emulators leave. Nested
waves (a point ruled out stays out, hmer's default) let one overconfident first-wave emulator end a truth for good:
on the virtual labs 2 and 3 an 11-point emulator of the heap's lift or bulk density ruled the truth out in wave 1
(I 3.1, 3.7) that the next waves' emulators, with twice the runs, put back inside (I 1.4-1.8).

Several measurements (the heap's angle, a bed drop's rebound, a sled's onset angle) are matched jointly: each has
its own emulator, and a point is ruled out when any of them rules it out (the largest I, Vernon et al.'s I_M),
so a test that pins what the heap leaves free shrinks the set along that direction.

Nothing here knows about rigs: ``simulate(points, wave)`` returns each point's runs, so the method is tested on
functions whose answer is known (tests/test_history_matching.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from calibration.stats.blas import on_one_blas_thread
from calibration.stats.designs import maximin_subset, space_filling  # noqa: F401  (re-exported)
from calibration.stats.mean_emulator import (DEFAULT_WIDENING_RULE, ConditionEmulator, QuadraticEmulator,
                                              heldout_check, heldout_errors, heldout_variance_scale)
from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF

CLOUD = 20000          # candidate points per wave to map the not-ruled-out region
SHRINK_STOP = 0.10     # stop when a wave shrinks the region by less than this fraction of it
# One run's scatter is taken at this upper confidence bound of what the replicates measure (few dof: wave 1 has
# three replicate pairs), so a low draw of the scatter does not make the emulators overconfident.
SD_UPPER = 0.8


@dataclass(frozen=True)
class Target:
    """One measured mean the model must reproduce: a heap's angle, a bed drop's rebound, a sled's onset angle.

    sd : standard error of the measured mean, natural units; None: the model's run scatter / sqrt(repeats) (the
        bench's repeatability taken as the model's, when the bench reports no spread).
    log : emulate the log of the model's mean (heights and distances: their scatter grows with their size); the
        measured mean and its sd then enter on that scale (sd / value).
    trimmed : value and sd are the measured runs' trimmed mean and its se, and the model's runs are summarised
        the same way (runs that catch: rigs.trimmed; rules.trimmed_mean_and_se).
    discrepancy_sd : model discrepancy on the emulator's scale (deg, or relative for a log target).
    """

    name: str
    value: float
    sd: float | None = None
    repeats: int = 10
    log: bool = False
    discrepancy_sd: float = 0.0
    trimmed: bool = False

    def __post_init__(self):
        if self.log and not self.value > 0:
            raise ValueError(f"target {self.name}: value = {self.value}: a log-scale target must be > 0")
        if self.sd is not None and not self.sd >= 0:
            raise ValueError(f"target {self.name}: sd = {self.sd}: must be >= 0")

    @property
    def z(self) -> float:
        return math.log(self.value) if self.log else self.value

    def v_obs(self, run_sd: float) -> float:
        """Variance of the measured mean on the emulator's scale."""
        if self.sd is None:
            return run_sd ** 2 / self.repeats
        return (self.sd / self.value if self.log else self.sd) ** 2


@dataclass
class Wave:
    points: np.ndarray               # (n, d) parameters run in this wave
    values: list                     # per point: {target: [run values]} (an empty list: the run failed)
    fraction: float                  # of the box not ruled out after this wave's emulators
    emulators: dict = field(repr=False)      # target name -> ConditionEmulator fitted after this wave
    v_obs: dict                      # target name -> variance of the measured mean (emulator scale)
    run_sd: dict                     # target name -> one run's scatter as its emulator estimates it
    emulator_sd_max: dict            # target name -> largest emulator sd over the not-ruled-out region
    var_scale: dict = field(default_factory=dict)  # target name -> held-out widening of its emulator's variance

    def to_dict(self) -> dict:
        first = next(iter(self.emulators))
        out = {"runs": len(self.points), "failed": sum(not v[first] for v in self.values), "fraction": self.fraction,
               "emulator_sd_max": self.emulator_sd_max[first], "run_sd": self.run_sd[first]}
        if len(self.emulators) > 1:
            out["targets"] = {k: {"runs": sum(len(v[k]) for v in self.values), "run_sd": self.run_sd[k],
                                  "emulator_sd_max": self.emulator_sd_max[k], "var_scale": self.var_scale.get(k, 1.0)}
                              for k in self.emulators}
        return out


@dataclass
class MatchResult:
    names: list
    bounds: np.ndarray
    targets: list                    # [Target]; the first is the primary one (the heap's angle)
    waves: list
    plausible: np.ndarray            # (m, d) candidate points not ruled out by any wave
    implausibility: np.ndarray       # (m,) their joint I (the largest over the targets) by the last emulators
    stop_reason: str = ""
    by_target: dict = field(default_factory=dict)  # target name -> (m,) I by that target alone
    # target name -> {"gp": ..., "quadratic": ...}: leave-one-point-out errors of the emulator used (a GP) and of
    # a quadratic with its residual variance, on every run made (mean_emulator.heldout_check)
    emulator_check: dict = field(default_factory=dict)

    @property
    def target(self) -> float:
        return self.targets[0].value

    @property
    def obs_sd(self) -> float:
        """Standard error of the primary measured mean (natural units for a linear target)."""
        return math.sqrt(self.waves[-1].v_obs[self.targets[0].name]) if self.waves else float("nan")

    @property
    def emulator(self) -> ConditionEmulator:
        return self.waves[-1].emulators[self.targets[0].name]

    nested: bool = False             # a point ruled out by any wave stays out (history_match's ``nested``)

    def contains(self, points, cutoff: float = IMPLAUSIBILITY_CUTOFF) -> np.ndarray:
        """Whether each point is in the set: not ruled out by the last wave's emulators (nested: by any wave's)."""
        points = np.atleast_2d(np.asarray(points, float))
        ok = np.ones(len(points), bool)
        for w in (self.waves if self.nested else self.waves[-1:]):
            ok &= joint_implausibility(w, self.targets, points)[0] <= cutoff
        return ok

    @property
    def fraction(self) -> float:
        return self.waves[-1].fraction if self.waves else 1.0

    def ranges(self) -> dict:
        if not len(self.plausible):
            return {}
        return {n: [float(self.plausible[:, i].min()), float(self.plausible[:, i].max())]
                for i, n in enumerate(self.names)}

    def all_runs(self) -> tuple[np.ndarray, list]:
        pts = np.concatenate([w.points for w in self.waves]) if self.waves else np.zeros((0, len(self.names)))
        return pts, [v for w in self.waves for v in w.values]


def implausibility(emulator: ConditionEmulator, points: np.ndarray, target: float, v_obs: float,
                   v_disc: float = 0.0, var_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(I, emulator sd) at each point: the emulator's mean and the variance of that mean against the target
    (on the emulator's scale).

    The variance is at least run scatter^2 / runs: no emulator knows the mean anywhere better than the mean of
    all its runs would (a GP fitted to noise alone turns flat, and takes its prior mean, the runs' average, as
    exact: 0.12 deg where 9 runs of sd 8.5 deg say 2.8)."""
    mean, var = emulator.predict_many(points)
    var = np.maximum(var * var_scale, emulator.run_sd_ ** 2 / max(1, emulator.n_runs_))
    return np.abs(target - mean) / np.sqrt(v_obs + var + v_disc), np.sqrt(var)


def joint_implausibility(wave: Wave, targets: list, points: np.ndarray) -> tuple[np.ndarray, dict, dict]:
    """(joint I, {target: I}, {target: emulator sd}) at each point by one wave's emulators. The joint I is the
    largest over the targets (Vernon et al.'s I_M): a point is ruled out when any measurement rules it out."""
    by, sds = {}, {}
    for t in targets:
        by[t.name], sds[t.name] = implausibility(wave.emulators[t.name], points, t.z, wave.v_obs[t.name],
                                                 t.discrepancy_sd ** 2, wave.var_scale.get(t.name, 1.0))
    return np.max(np.stack(list(by.values())), axis=0), by, sds


def _as_runs(value, targets: list) -> dict:
    """One point's result as {target: [run values]}: a bare number (or None, a failed run) belongs to the only
    target; a dict may give one number or a list of replicate runs per target."""
    if not isinstance(value, dict):
        if len(targets) != 1:
            raise ValueError("simulate must return {target name: values} per point when there are several targets")
        value = {targets[0].name: value}
    out = {}
    for t in targets:
        v = value.get(t.name)
        runs = [] if v is None else [v] if np.isscalar(v) else list(v)
        out[t.name] = [float(x) for x in runs if x is not None and math.isfinite(float(x))]
    return out


@on_one_blas_thread
def history_match(simulate: Callable[[np.ndarray, int], list], names, bounds, target, *,
                  obs_sd: float | None = None, obs_repeats: int = 10, wave_sizes=(8, 6, 6), cutoff: float = IMPLAUSIBILITY_CUTOFF,
                  discrepancy_sd: float = 0.0, replicated_points: int = 3, replicate_runs: int = 1,
                  seed: int = 0, check_emulators: bool = False, heldout_widening: bool = True,
                  nested: bool = False, widening_rule: str = DEFAULT_WIDENING_RULE) -> MatchResult:
    """Waves of runs until the not-ruled-out region stops shrinking.

    target : the measured mean (a number: one target, with obs_sd, obs_repeats and discrepancy_sd), or a list of
        Target, all matched jointly (a point must be plausible for every one).
    simulate(points, wave) -> per point its result (a point listed twice is two runs): for one target a number
        or None (a failed run); for several, {target name: a number, a list of replicate runs, or None}.
    wave_sizes : design points per wave; wave 1 also reruns its first ``replicated_points`` points
        ``replicate_runs`` more times, so one run's scatter is measured, not guessed.
    check_emulators : after the last wave, compare the GP emulator with a quadratic by leave-one-point-out
        errors on every run (``MatchResult.emulator_check``; one GP fit a design point, seconds).
    heldout_widening, widening_rule : widen each wave's emulators by their held-out errors (``fit_target``), by
        that rule (mean_emulator.WIDENING_RULES); False or another rule to measure them (bench_heldout_widening).
    nested : a point ruled out by one wave stays out (classical waves); False: each wave's emulators judge the
        whole box again (module docstring). True only to measure the difference (bench_heldout_widening).
    """
    heldout_variance_scale([], widening_rule)   # a rule it does not know is refused before any run
    bounds, rng_seed, waves = np.asarray(bounds, float), int(seed), []
    targets = list(target) if isinstance(target, (list, tuple)) else [
        Target("value", float(target), obs_sd, obs_repeats, discrepancy_sd=discrepancy_sd)]
    if not targets or len({t.name for t in targets}) != len(targets):
        raise ValueError("history matching needs at least one target, each with its own name")
    cloud = space_filling(CLOUD, bounds, rng_seed + 1)
    region = cloud
    stop = f"ran the {len(wave_sizes)} waves allowed"
    I, by = np.zeros(len(cloud)), {}
    in_region = np.ones(len(cloud), bool)
    for w, size in enumerate(wave_sizes):
        if w == 0:
            points = space_filling(size, bounds, rng_seed)
            # Replicates measure one run's scatter directly: with one run a point a GP's white-noise term can
            # collapse and the emulator interpolate the noise (seen here: 0.0003 deg on heaps of sd 1.8).
            points = np.concatenate([points] + [points[:replicated_points]] * replicate_runs)
        else:
            done = np.concatenate([wv.points for wv in waves])
            points = maximin_subset(region, size, bounds, done)
        values = [_as_runs(v, targets) for v in simulate(points, w)]
        all_pts = np.concatenate([wv.points for wv in waves] + [points])
        all_vals = [v for wv in waves for v in wv.values] + values
        emulators, run_sds, v_obs, scale = {}, {}, {}, {}
        for t in targets:
            emulators[t.name], scale[t.name] = fit_target(t, names, bounds, all_pts, [v[t.name] for v in all_vals],
                                                          rng_seed, heldout_widening, widening_rule)
            run_sds[t.name] = emulators[t.name].run_sd_
            v_obs[t.name] = t.v_obs(run_sds[t.name])
        wave = Wave(points, values, 0.0, emulators, v_obs, run_sds, {}, scale)
        I, by, sds = joint_implausibility(wave, targets, cloud)
        # Not nested by default: these emulators stand on every run so far, the first wave's across the whole box
        # too, so outside the last region they are less sure (wider), not blind; a point an earlier wave's fewer
        # runs ruled out comes back when they say so.
        keep = (I <= cutoff) & in_region if nested else I <= cutoff
        in_region = keep
        previous = waves[-1].fraction if waves else 1.0
        wave.fraction = float(keep.mean())
        wave.emulator_sd_max = {k: float(s[keep].max()) if keep.any() else 0.0 for k, s in sds.items()}
        region = cloud[keep]
        waves.append(wave)
        if not keep.any():
            stop = "every point is ruled out: the model cannot reach the measurements inside the box"
            break
        # A region that grew back (not nested) is not converged: the next wave runs where it reopened.
        if w > 0 and 0 <= previous - wave.fraction < SHRINK_STOP * previous:
            stop = f"wave {w + 1} shrank the region by less than {SHRINK_STOP:.0%} of it"
            break
        if all(wave.emulator_sd_max[t.name] < math.sqrt(v_obs[t.name]) for t in targets):
            first = targets[0].name
            stop = (f"the emulator's sd ({wave.emulator_sd_max[first]:.3g}) is below the measurement's "
                    f"({math.sqrt(v_obs[first]):.3g}) everywhere in the region"
                    + (", and so for every other target" if len(targets) > 1 else ""))
            break
    keep = in_region
    check = {t.name: emulator_comparison(t, names, bounds, all_pts, [v[t.name] for v in all_vals], rng_seed)
             for t in targets} if check_emulators else {}
    return MatchResult(list(names), bounds, targets, waves, cloud[keep], I[keep], stop,
                       {k: v[keep] for k, v in by.items()}, check, nested)


def emulator_comparison(t: Target, names, bounds, points: np.ndarray, runs: list, seed: int) -> dict:
    """Held-out (leave-one-point-out) errors of the GP emulator and of a quadratic on the same runs: the issue's
    "a quadratic where that fits as well". On the small-heaps preset's 27 heaps: GP rmse 2.35 deg, quadratic 3.58 deg,
    both covering 89 % of the points within 2 sd; one heap scatters 2.2 deg (docs/waves.md)."""
    thetas, groups = _grouped(points, runs)
    out = {}
    for kind, make in (("gp", lambda: ConditionEmulator(names, bounds, transform_log=t.log, seed=seed, trimmed=t.trimmed)),
                       ("quadratic", lambda: QuadraticEmulator(names, bounds, transform_log=t.log, trimmed=t.trimmed))):
        out[kind] = heldout_check(make, thetas, groups)
    return out


def fit_target(t: Target, names, bounds, points: np.ndarray, runs: list, seed: int,
               widen: bool = True, rule: str = DEFAULT_WIDENING_RULE) -> tuple[ConditionEmulator, float]:
    """(The emulator of one target's mean over every run so far (the runs at one point are its replicates), the
    widening its held-out errors ask of its variance: ``heldout_variance_scale``). Unwidened, a first wave's
    11-point emulator of a heap's lift 8 % off at the truth, 3.3 of its sds, ruled the truth out (lab 2, 2026-12-24)."""
    ok = [i for i, r in enumerate(runs) if r]
    if len(ok) < len(names) + 2:
        raise ValueError(f"history matching: {t.name}: runs succeeded at only {len(ok)} of {len(runs)} points, "
                         "too few to emulate")
    thetas, groups = _grouped(points[ok], [runs[i] for i in ok])
    fallback = None
    if not any(len(g) > 1 for g in groups):
        # No replicate survived (failed runs): a linear fit's residual scatter stands in for one run's. It
        # holds the linear model's misfit too, so it errs wide (a larger set), never narrow.
        X = np.column_stack([np.ones(len(thetas)), (thetas - bounds[:, 0]) / (bounds[:, 1] - bounds[:, 0])])
        y = np.array([np.log(max(g[0], 1e-9)) if t.log else g[0] for g in groups])
        resid = y - X @ np.linalg.lstsq(X, y, rcond=None)[0]
        fallback = float(math.sqrt((resid ** 2).sum() / max(1, len(y) - X.shape[1])))
    def fit(th, gr):
        return ConditionEmulator(names, bounds, transform_log=t.log, seed=seed, trimmed=t.trimmed).fit(
            th, gr, run_sd=fallback, sd_upper=SD_UPPER)
    emulator = fit(thetas, groups)
    if not widen:
        return emulator, 1.0
    errors, _ = heldout_errors(fit, thetas, groups, t.log, emulator.run_sd_, t.trimmed)
    return emulator, heldout_variance_scale(errors, rule)


def _grouped(points: np.ndarray, runs: list) -> tuple[np.ndarray, list]:
    """Runs at the same point (listed once with several runs, or several times) as one group of replicates (the
    emulator models each point's mean)."""
    unique, which = np.unique(points, axis=0, return_inverse=True)
    which = np.asarray(which).ravel()
    groups = [[] for _ in range(len(unique))]
    for r, k in zip(runs, which):
        groups[k].extend(r)
    return unique, [np.array(g, float) for g in groups]
