"""One step of the paper's single-factor bean-steel calibration: one parameter on the rig sensitive to it.

A sweep of ``levels`` values x ``repeats`` seeds, the parameters found before fixed; a quadratic response curve
through the level means (the paper's eqs. 8, 9, 11); its inverse at the measured value and that value's own 95 % CI
(a bootstrap over the runs, ``stats.curve_root``). Where the CI, mapped onto the response through the curve's slope,
is wider than SOLUTION_SHARE of the allowed verification error (the paper's own, unless the experiment says), a round
of close levels around the solution adds as many runs as its scatter asks (levels near the solution weigh most:
each level's mean counts by its runs). Then a verification at the solution with fresh seeds, flagged as failed when
its CI excludes the bench and its error exceeds the allowed one, with the likely reason and what to run. When the
measurement lies outside the simulated response, or the curve reaches it twice, the step says so and suggests a
range; it never extrapolates silently.

Seeds: every level of every round of every pass has its own block (``steel_seed``): levels that share seeds share
their orientations' luck, which the whole curve then inherits (issue 42: the solution moved 2.4x as much). A seed
stream moves every block, for a repeat of the whole calibration on disjoint seeds. The passes and the whole set's
checks are ``paper/steel.py``'s.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from beans import ContactPair, ContactParams
from calibration.data.limits import MAX_SEED_STREAM, MAX_STEP_REPEATS, MAX_VERIFICATION_RUNS
from calibration.data.seeds import STEEL_VERIFY_ROUND, steel_seed
from calibration.errors import CalibrationFailure, InputError
from calibration.paper.steel_plan import StepDefinition, allowed_error
from calibration.run.runner import Runner
from calibration.run.spec import RunSpec
from calibration.stats.curve_root import (
    RootInterval,
    bootstrap_root,
    fit_quadratic,
    invert_quadratic,
    runs_for_response_half_width,
)
from calibration.stats.mean_emulator import pooled_run_scatter
from calibration.stats.rules import Z_95
from calibration.stats.verification import Verification, runs_for_half_width

# Bean-bean contacts never happen in a single-bean rig; restitution cannot be 0 (its range is (0, 1]).
UNUSED_BEAN_BEAN = ContactPair(restitution=0.5, static_friction=0.0, rolling_friction=0.0)

# The calibrated value's 95 % CI, mapped onto the response through the curve's slope, may be at most this share of
# the paper's own verification error (3.5 / 4.8 / 4.6 % of the bench value). At the whole error (the floor)
# a verification sized to the same error fails by chance ~17 % of the time (both halves add in quadrature); at 0.7
# ~11 %, for ~2x the drops near the solution (~550 at the 12-sphere bean's 19 mm scatter a drop).
SOLUTION_SHARE = 0.7
MAX_ROUNDS = 4             # a step's sweeps: the paper's levels, then up to three rounds of close levels
CLOSE_LEVELS = 3           # a close round: the solution and one either side
MAX_ROUND_REPEATS = 400    # runs a level of a close round (~30 s of drops on 2 cores)

VERIFY_ROUND = STEEL_VERIFY_ROUND   # a pass's verifications and the set checks paired with them


def check_seed_stream(value, name: str = "seed_stream") -> int:
    """A seed stream as given by a user: an integer in 0-MAX_SEED_STREAM, else InputError naming it (``name``: how
    the caller calls it, the CLI's flag)."""
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= MAX_SEED_STREAM:
        raise InputError(f"{name} = {value!r}: must be an integer in 0-{MAX_SEED_STREAM} (each stream is a "
                         "disjoint set of seeds for the whole bean-steel calibration)")
    return value


@dataclass(frozen=True)
class SteelStep:
    """The outcome of one single-factor step: its sweeps, the curve, the solution with its CI, the verification."""

    param: str
    rig: str
    observable: str
    range: list
    levels: int
    repeats: int
    level_values: list        # every level of every round, in the order run
    level_means: list
    level_runs: list          # successful runs a level
    points: dict              # every successful run: {"x": [...], "y": [...], "seed": [...]}
    rounds: list              # {"window": [lo, hi], "levels": n, "repeats": n} a sweep round
    failed_runs: int
    curve: list               # [a, b, c] of a x^2 + b x + c (weighted by each level's runs)
    r2: float
    status: str               # "ok", "outside" or "not_monotonic"
    message: str
    value: float | None       # the solution (None when not calibrated)
    value_used: float         # the solution, or the closest level when not calibrated (flagged)
    interval: dict | None     # RootInterval.to_dict(): the solution's 95 % CI and its width on the response
    measured: float
    verification_mean: float
    verification_std: float
    relative_error: float
    verification_seeds: list
    sweep_seeds: list
    fixed_params: dict
    setup: dict
    paper: dict
    pass_index: int = 0
    verdict: str = "passed"   # "passed", "failed" (CI excludes the bench and the error exceeds the paper's)
    reason: str = ""          # why it likely failed, and what to run
    verification: Verification | None = None   # the same runs as verification_mean/_std, with their CI

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def ci95(self) -> tuple | None:
        return None if self.interval is None else tuple(self.interval["ci95"])

    def to_dict(self) -> dict:
        out = asdict(self)
        out["verification"] = None if self.verification is None else self.verification.to_dict()
        out["ci95"] = None if self.interval is None else list(self.interval["ci95"])
        return out


def ci_text(v: Verification) -> str:
    return "-" if v.ci95 is None else f"{v.ci95[0]:.4g}-{v.ci95[1]:.4g}"


def runs_to_precision(rig, params: ContactParams, observable: str, seeds, n0: int, target: float,
                       runner: Runner, out_csv, label: str):
    """Runs at ``params`` on ``seeds(j)`` for j = 0..: n0 first, then as many more as the scatter they show asks for
    a 95 % CI half-width of ``target`` (``runs_for_half_width``), at most MAX_VERIFICATION_RUNS, at most doubling a
    round (from at least 10: a scatter guessed from a few runs is itself unsure; a first guess from 2 drops asked
    the whole cap where ~200 were enough). Returns (specs, runs, values)."""
    n = n0
    while True:
        specs = [RunSpec.of(rig, params, seeds(j)) for j in range(n)]
        runs = runner.run(specs, out_csv=out_csv, label=label)
        values = np.array(runs.values(0, observable), float)
        wanted = runs_for_half_width(values, target) + (n - len(values))   # failed runs are made up for
        if wanted <= n or n >= MAX_VERIFICATION_RUNS:
            return specs, runs, values
        n = min(MAX_VERIFICATION_RUNS, wanted, max(2 * n, 10))


def verify(d: StepDefinition, rig, params: ContactParams, runner: Runner, out_dir, *, stream: int = 0,
            pass_index: int = 0):
    """The step's verification at its solution on its own seed block: ``d.repeats`` runs, then more until the 95 % CI
    half-width is within the paper's verification error for this test. (specs, runs, values)."""
    return runs_to_precision(
        rig, params, d.observable, lambda j: steel_seed(stream, pass_index, VERIFY_ROUND, 0, j), d.repeats,
        allowed_error(d) * abs(d.measured), runner,
        None if out_dir is None else out_dir / f"verify-{d.param}{pass_suffix(pass_index)}.csv",
        f"{d.param} verification" + (f" (pass {pass_index + 1})" if pass_index else ""))


def pass_suffix(pass_index: int) -> str:
    return "" if pass_index == 0 else f"-pass{pass_index + 1}"


def near_sd(levels_x, level_runs, value: float) -> float:
    """The runs' scatter near the solution: the pooled sd (``mean_emulator.pooled_run_scatter``) of the (up to)
    three levels nearest it; 0 where none of them has two runs."""
    order = np.argsort(np.abs(np.asarray(levels_x) - value))[:3]
    sd, _ = pooled_run_scatter([level_runs[i] for i in order], False)
    return 0.0 if sd is None else float(sd)


def _sweep_round(d: StepDefinition, rig, base: ContactParams, runner: Runner, out_dir, *, stream: int,
                 pass_index: int, round_index: int, plan: tuple):
    """One round's sweep over ``plan`` = (low, high, levels, repeats), every level on its own seeds; returns the
    batch and, for each level that gave a result, (x, [(seed, value), ...])."""
    key, r = d.param, round_index
    lo, hi, n_levels, repeats = plan
    grid = np.linspace(lo, hi, n_levels)
    specs = [RunSpec.of(rig, base.with_values({key: float(x)}), steel_seed(stream, pass_index, r, i, j), point=i)
             for i, x in enumerate(grid) for j in range(repeats)]
    label = f"{key} sweep" + (f" (pass {pass_index + 1})" if pass_index else "") + (f", round {r + 1}" if r else "")
    sweep = runner.run(specs, out_csv=None if out_dir is None else
                       out_dir / f"runs-{key}{pass_suffix(pass_index)}{'' if r == 0 else f'-round{r + 1}'}.csv",
                       label=label)
    levels = []
    for i, x in enumerate(grid):
        ok = [(s.seed, float(o.values[d.observable])) for s, o in zip(sweep.specs, sweep.observations)
              if s.point == i and o.ok]
        if ok:
            levels.append((float(x), ok))
    return sweep, levels


def run_step(d: StepDefinition, rig, base: ContactParams, runner: Runner, out_dir, *, stream: int = 0,
              pass_index: int = 0, window: tuple | None = None, prior: tuple | None = None) -> SteelStep:
    """Rounds of sweeps until the solution's CI maps within SOLUTION_SHARE of the paper's error on the response (or
    MAX_ROUNDS), then the verification. ``window``: the first round's (low, high, levels, repeats) (default the
    step's range, levels and repeats); ``prior``: (x, values, seeds) of runs already made at this base, a level."""
    key = d.param
    target_half = SOLUTION_SHARE * allowed_error(d) * abs(d.measured)
    plan = window or (d.low, d.high, d.levels, d.repeats)
    levels_x: list[float] = []
    level_runs: list[list[float]] = []
    xs, ys, seeds, rounds = [], [], [], []
    if prior is not None and prior[1]:
        levels_x.append(float(prior[0]))
        level_runs.append(list(prior[1]))
        xs += [float(prior[0])] * len(prior[1])
        ys += list(prior[1])
        seeds += list(prior[2])
    failed = 0
    value = interval = None
    status, message, coeffs, r2 = "outside", "", np.zeros(3), float("nan")
    for r in range(MAX_ROUNDS):
        lo, hi, n_levels, repeats = plan
        sweep, new_levels = _sweep_round(d, rig, base, runner, out_dir, stream=stream, pass_index=pass_index,
                                         round_index=r, plan=plan)
        failed += sweep.failed
        rounds.append({"window": [float(lo), float(hi)], "levels": int(n_levels), "repeats": int(repeats)})
        for x, ok in new_levels:
            levels_x.append(x)
            level_runs.append([v for _, v in ok])
            xs += [x] * len(ok)
            ys += [v for _, v in ok]
            seeds += [sd for sd, _ in ok]
        if len(levels_x) < 3:
            reasons = "; ".join(sorted(sweep.failure_reasons()))[:300]
            raise CalibrationFailure(f"{key}: only {len(levels_x)} levels gave a result; cannot fit a curve "
                                     f"(failures: {reasons})")
        weights = np.array([len(v) for v in level_runs], float)
        coeffs, r2 = fit_quadratic(levels_x, [float(np.mean(v)) for v in level_runs], weights)
        # Solved only where runs were made: a curve through a narrow window is not extrapolated over the range.
        span = (max(d.low, min(levels_x)), min(d.high, max(levels_x)))
        value, status, message = invert_quadratic(coeffs, d.measured, *span)
        if value is None:
            if span[1] - span[0] < (d.high - d.low) * (1 - 1e-9) and r + 1 < MAX_ROUNDS:
                plan = (d.low, d.high, d.levels, d.repeats)   # a later pass's window missed: the whole range
                continue
            break
        interval = bootstrap_root(levels_x, level_runs, d.measured, *span, value,
                                  seed=steel_seed(stream, pass_index, r, 99, 999))
        if interval.response_half_width <= target_half or r + 1 == MAX_ROUNDS or interval.resamples == 0:
            break   # precise enough, out of rounds, or no scatter seen to size a round by (one run a level)
        plan = _close_round(d, value, interval, levels_x, level_runs, target_half)
    if value is None:
        # Not calibrated: carry on with the level whose mean is closest to the measurement, flagged.
        used = levels_x[int(np.argmin([abs(np.mean(v) - d.measured) for v in level_runs]))]
    else:
        used = value
    params = base.with_values({key: used})
    vspecs, vruns, vvals = verify(d, rig, params, runner, out_dir, stream=stream, pass_index=pass_index)
    verification = Verification(d.measured, tuple(map(float, vvals)), tuple(s.seed for s in vspecs),
                                {**base.as_dict(), key: used}, d.observable,
                                predicted=(float(np.polyval(coeffs, used)),
                                           None if interval is None else interval.response_half_width / Z_95))
    vmean = float(vvals.mean()) if len(vvals) else float("nan")
    verdict, reason = _verdict(d, verification, interval, target_half, status)
    return SteelStep(
        param=key, rig=rig.name, observable=d.observable, range=[d.low, d.high], levels=d.levels,
        repeats=d.repeats, level_values=levels_x, level_means=[float(np.mean(v)) for v in level_runs],
        level_runs=[len(v) for v in level_runs], points={"x": xs, "y": ys, "seed": seeds}, rounds=rounds,
        failed_runs=failed + vruns.failed, curve=[float(c) for c in coeffs], r2=r2, status=status,
        message=message, value=used if value is not None else None, value_used=used,
        interval=None if interval is None else interval.to_dict(), measured=d.measured,
        verification_mean=vmean, verification_std=verification.sd or 0.0,
        relative_error=abs(vmean - d.measured) / abs(d.measured),
        verification_seeds=[s.seed for s in vspecs], sweep_seeds=seeds,
        fixed_params={k: v for k, v in base.as_dict().items() if k != key}, setup=rig.setup(), paper=d.paper,
        pass_index=pass_index, verdict=verdict, reason=reason, verification=verification)


def _close_round(d: StepDefinition, value: float, interval: RootInterval, levels_x, level_runs,
                 target_half: float) -> tuple[float, float, int, int]:
    """CLOSE_LEVELS levels around the solution, half a CI (at least a twentieth of the range) either side, with as
    many runs as the scatter near it asks for the target (``runs_for_response_half_width``), less those already
    that close; at least as many again as are there when the formula says enough (the CI says otherwise)."""
    lo_ci, hi_ci = interval.ci95
    half = max((d.high - d.low) / 20, (hi_ci - lo_ci) / 2 if None not in (lo_ci, hi_ci) else (d.high - d.low) / 6)
    lo, hi = max(d.low, value - half), min(d.high, value + half)
    have = sum(len(v) for x, v in zip(levels_x, level_runs) if lo <= x <= hi)
    wanted = runs_for_response_half_width(near_sd(levels_x, level_runs, value), target_half) - have
    wanted = max(wanted, have, CLOSE_LEVELS * d.repeats)
    return lo, hi, CLOSE_LEVELS, int(min(MAX_ROUND_REPEATS, math.ceil(wanted / CLOSE_LEVELS)))


def _verdict(d: StepDefinition, v: Verification, interval: RootInterval | None, target_half: float,
             status: str) -> tuple[str, str]:
    """("passed" | "failed", the likely reason and what to run) of a step's verification."""
    allowed = allowed_error(d)
    if not v.fails(allowed):
        return "passed", ""
    name = d.param.split(".")[1]
    if v.mean is None:
        return "failed", "no verification run succeeded (see the verification CSV for the reasons)"
    head = (f"the verification reads {v.mean:.4g} (95 % CI {ci_text(v)}, n {v.n}) against the bench's "
            f"{d.measured:g}, {100 * v.relative_error:.1f} % off where {100 * allowed:.1f} % is allowed")
    predicted, predicted_se = v.predicted
    if status != "ok":
        why = (f"reason: the bench value is not reached on the range ({status}); run: the range the step suggests "
               f"([calibration.bean_steel.{name}] range)")
    elif interval is not None and interval.response_half_width > target_half:
        why = (f"likely reason: the calibrated value is itself unsure (its 95 % CI maps to ±"
               f"{interval.response_half_width:.3g} on the {d.observable}, more than the {target_half:.3g} aimed for "
               f"after {MAX_ROUNDS} rounds); run: more repeats ([calibration.bean_steel.{name}] repeats = "
               f"{min(MAX_STEP_REPEATS, 2 * d.repeats)}) or another seed stream (--seed-stream) to compare")
    elif v.se is not None and abs(v.mean - predicted) > Z_95 * math.hypot(v.se, predicted_se or 0.0):
        # A third of the range around the value: where a quadratic is close to any smooth response.
        x, half = v.params[d.param], (d.high - d.low) / 6
        why = (f"likely reason: the quadratic curve does not follow the response at the solution (it predicts "
               f"{predicted:.4g}, the verification reads {v.mean:.4g}); run: a narrower range around the value "
               f"([calibration.bean_steel.{name}] range = [{max(d.low, x - half):.4g}, {min(d.high, x + half):.4g}])")
    else:
        why = ("likely reason: chance (the solution and the verification are each sized to a 95 % CI, so about one "
               "calibration in ten misses this way); run: the calibration again on another seed stream "
               "(--seed-stream N) and compare the values")
    return "failed", f"{head}; {why}"
