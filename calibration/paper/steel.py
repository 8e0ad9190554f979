"""The paper's bean-steel calibration as a whole: its sequential pass, the set checked on every test, and further
passes until the set is consistent.

A pass: the three single-factor steps (``paper/steel_step.py``) in the paper's order. The first pass is the paper's:
what is not yet calibrated is zero ("the static and rolling friction have no effect on the height of pop-up"). Its
final set is then re-run on every test on the verifications' own seeds (paired), which measures each such
assumption; where a test misses its bench at the final set, the next pass solves every step again with the others
at their latest values, in a window around where the previous pass says the answer lies, until the set reproduces
all three tests at once (at most MAX_PASSES). The paper's sequential answer (the first pass) is kept beside the
consistent one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from beans import ContactPair, ContactParams
from calibration.data.experiment import Experiment
from calibration.data.limits import MAX_VERIFICATION_RUNS
from calibration.data.setups import build_rig
from calibration.errors import InputError
from calibration.paper.steel_plan import StepDefinition, allowed_error, paper_steps
from calibration.paper.steel_step import (
    MAX_ROUND_REPEATS,
    SOLUTION_SHARE,
    UNUSED_BEAN_BEAN,
    SteelStep,
    check_seed_stream,
    ci_text,
    near_sd,
    pass_suffix,
    run_step,
    runs_to_precision,
)
from calibration.run.runner import Runner
from calibration.run.spec import RunSpec
from calibration.stats.curve_root import runs_for_response_half_width
from calibration.stats.mean_emulator import replicates_agree_exactly
from calibration.stats.rules import summarize
from calibration.stats.verification import Verification
from rigs.contract import package_version

WINDOW_LEVELS = 5          # a later pass's first round: this many levels around where the last pass points
WINDOW_SHARE = 1 / 3       # ... over this share of the step's range

# A quadratic through five levels alone knows its value at the centre from ~1/2.4 of its runs (the variance of
# its prediction there is 2.43 sigma^2 / N for equal levels), where close levels beside a whole-range sweep lose
# ~1.25x: a later pass's window asks for runs accordingly (less the set check's, which are one of its levels).
WINDOW_INFLATION = 2.4
MAX_PASSES = 3             # the paper's pass and up to two more until the set is consistent

# An assumed "no effect" holds where the paired differences' 95 % CI lies within this share of the allowed
# verification error either side of 0 (an effect that small cannot move a calibration past its own CI), and fails
# where the CI excludes 0 and reaches beyond it.
NEGLIGIBLE_SHARE = 0.5

# What each step's rig is assumed not to feel, in the paper's words (its single-factor method rests on these).
ASSUMPTIONS = {
    "bean_steel.restitution": "the static and rolling friction have no effect on the rebound height",
    "bean_steel.static_friction": "the rolling friction has no effect on the sliding angle",
    "bean_steel.rolling_friction": "",   # the roll step runs with both others calibrated: nothing assumed
}


@dataclass(frozen=True)
class SetCheck:
    """One bench test re-run at a pass's whole parameter set, on the seeds of that step's own verification.

    paired : the per-seed differences (set minus step) summarised (``stats.rules.summarize``); None where the step
        already ran at the whole set (the same runs). assumption_holds : ``_assumption_verdict`` of the pairs (True,
        False, or None: undecided after MAX_VERIFICATION_RUNS pairs, or nothing assumed)."""

    param: str
    rig: str
    observable: str
    verification: Verification
    allowed_error: float
    assumption: str
    paired: dict | None
    assumption_holds: bool | None

    @property
    def failed(self) -> bool:
        return self.verification.fails(self.allowed_error)

    def to_dict(self) -> dict:
        return {"param": self.param, "rig": self.rig, "observable": self.observable,
                "verification": self.verification.to_dict(), "allowed_error": self.allowed_error,
                "failed": self.failed, "assumption": self.assumption, "paired_difference": self.paired,
                "assumption_holds": self.assumption_holds}


@dataclass(frozen=True)
class SteelPass:
    """The three steps in order and the set they give, checked as a whole on every test."""

    index: int
    params: dict
    steps: list[SteelStep]
    checks: list[SetCheck]

    @property
    def consistent(self) -> bool:
        """The set reproduces every test at once (no check failed) and every step calibrated."""
        return all(s.ok for s in self.steps) and not any(c.failed for c in self.checks)

    def to_dict(self) -> dict:
        return {"index": self.index, "params": dict(self.params), "consistent": self.consistent,
                "steps": [s.to_dict() for s in self.steps], "checks": [c.to_dict() for c in self.checks]}


@dataclass(frozen=True)
class SteelCalibration:
    """The bean-steel calibration: the calibrated values (dotted keys) and every step.

    params : the last pass's set (the consistent one where the passes reached it); ``steps`` its steps.
    passes : every pass; the first is the paper's sequential answer (``sequential``)."""

    params: dict
    steps: list[SteelStep]
    experiment: str = ""
    version: str = field(default_factory=package_version)
    passes: list[SteelPass] = field(default_factory=list)
    seed_stream: int = 0

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.steps)

    @property
    def consistent(self) -> bool:
        return bool(self.passes) and self.passes[-1].consistent

    @property
    def sequential(self) -> dict:
        """The paper's sequential answer: the first pass's values."""
        return dict(self.passes[0].params) if self.passes else dict(self.params)

    def warnings(self) -> list[str]:
        """What a reader must see first: failed verifications of the answer, a set that is not consistent, and
        the paper's assumptions that did not hold (with the paired difference that shows it)."""
        out = []
        last = self.passes[-1] if self.passes else None
        for s in self.steps:
            if s.verdict == "failed":
                out.append(f"VERIFICATION FAILED: {s.param} ({s.rig}): {s.reason}")
        if last is not None:
            for c in last.checks:
                if c.failed:
                    v = c.verification
                    out.append(f"VERIFICATION FAILED: the final set on the {c.rig} test reads {v.mean:.4g} "
                               f"(95 % CI {ci_text(v)}) against the bench's {v.bench:g}, "
                               f"{100 * v.relative_error:.1f} % off ({100 * c.allowed_error:.1f} % allowed)")
            if not last.consistent and len(self.passes) > 1:
                out.append(f"the set is not consistent after {len(self.passes)} passes: the tests pull the "
                           "parameters apart; a joint fit of the three tests is the next step")
        if self.passes:
            for c in self.passes[0].checks:
                if c.assumption_holds is False:
                    d = c.paired
                    out.append(f"the paper's assumption that {c.assumption} does not hold for this bean: at the "
                               f"calibrated set the {c.rig} test moves by {d['mean']:+.3g} (95 % CI "
                               f"{d['ci95'][0]:+.3g} to {d['ci95'][1]:+.3g}) on the same seeds"
                               + ("; the set was solved again with every parameter at its calibrated value"
                                  if len(self.passes) > 1 else ""))
        return out

    def to_dict(self) -> dict:
        return {"params": dict(self.params), "steps": [s.to_dict() for s in self.steps],
                "experiment": self.experiment, "version": self.version, "seed_stream": self.seed_stream,
                "consistent": self.consistent, "sequential": self.sequential,
                "passes": [p.to_dict() for p in self.passes], "warnings": self.warnings()}

    def save(self, folder) -> dict:
        """steel-calibration.json and a calibration curve per step in ``folder``; returns what the JSON holds."""
        from calibration.data.jsonio import write_json
        from calibration.paper.figures import steel_figures
        public = {**self.to_dict(), "figures": steel_figures(self, folder)}
        write_json(Path(folder) / "steel-calibration.json", public)
        return public


def calibrate_steel(experiment: Experiment, runner: Runner, *, out_dir=None, rig_overrides: dict | None = None,
                    steps_override: dict | None = None, only: tuple[str, ...] | None = None,
                    effect_values: dict | None = None, seed_stream: int = 0,
                    max_passes: int = MAX_PASSES) -> SteelCalibration:
    """The paper's pass, the whole set checked on every test, and further passes until it is consistent.

    rig_overrides : {"drop": {...setup...}, ...} extra setup per rig (tests use smaller settings).
    steps_override : {"bean_steel.restitution": {"levels": 4, "repeats": 3, "low": .., "high": ..}, ...}.
    only : run just these parameters' steps (the others keep their zero / default values; one pass, no set check
        of the others' tests).
    effect_values : dotted effect keys (effects.NAME.KEY) active in every run, for calibrating the base
        parameters with an effect added.
    seed_stream : which disjoint block of seeds every run takes (0-MAX_SEED_STREAM).
    max_passes : passes at most (1: the paper's sequential answer alone, checked but not iterated).
    """
    check_seed_stream(seed_stream)
    if not isinstance(max_passes, int) or not 1 <= max_passes <= MAX_PASSES:
        raise InputError(f"max_passes = {max_passes!r}: must be an integer in 1-{MAX_PASSES}")
    definitions = [d for d in paper_steps(experiment, steps_override, rig_overrides)
                   if only is None or d.param in only]
    rigs = {d.param: build_rig(d.rig, d.setup, bean=experiment.bean) for d in definitions}
    found: dict[str, float] = {}
    passes: list[SteelPass] = []
    while len(passes) < max_passes:
        index = len(passes)
        previous = passes[-1] if passes else None
        steps = []
        for k, d in enumerate(definitions):
            base = _step_base(found, effect_values)
            window, prior = None, None
            if previous is not None:
                window = _window(d, previous.steps[k], previous.checks[k])
                check = previous.checks[k].verification
                # The last pass's set check is a level of this sweep where it ran at this base (the first step's):
                # its runs come free.
                if base.with_values({d.param: previous.params[d.param]}).as_dict() == check.params and check.n:
                    prior = (previous.params[d.param], list(check.values), list(check.seeds))
            step = run_step(d, rigs[d.param], base, runner, out_dir, stream=seed_stream, pass_index=index,
                             window=window, prior=prior)
            found[d.param] = step.value_used
            steps.append(step)
        checks = _set_checks(definitions, rigs, steps, _step_base(found, effect_values), runner, out_dir)
        passes.append(SteelPass(index, dict(found), steps, checks))
        if passes[-1].consistent or only is not None or not all(s.ok for s in steps):
            break
    return SteelCalibration(params={**found, **(effect_values or {})}, steps=passes[-1].steps,
                            experiment=experiment.source, passes=passes, seed_stream=seed_stream)


def _step_base(found: dict, effect_values: dict | None) -> ContactParams:
    """What is not yet calibrated is zero (the paper's practice); found values are fixed (a later pass: all)."""
    values = {"bean_steel.static_friction": 0.0, "bean_steel.rolling_friction": 0.0,
              "bean_steel.restitution": 0.5, **found}
    return ContactParams(bean_bean=UNUSED_BEAN_BEAN, bean_steel=ContactPair(0.5, 0.0, 0.0)).with_values(
        {**values, **(effect_values or {})})


def _window(d: StepDefinition, step: SteelStep, check: SetCheck) -> tuple[float, float, int, int]:
    """A later pass's first round: WINDOW_LEVELS levels over WINDOW_SHARE of the range, centred where the last
    pass's curve says the bench is reached from what its whole set read on this test (Newton's step on its slope)."""
    slope = (step.interval or {}).get("slope") or (2 * step.curve[0] * step.value_used + step.curve[1])
    shift = (d.measured - check.verification.mean) / slope if slope and check.verification.mean is not None else 0.0
    half = WINDOW_SHARE * (d.high - d.low) / 2
    centre = min(d.high - half, max(d.low + half, step.value_used + shift))
    # As many runs as the last pass's close rounds needed near its solution: a narrow window through 10 drops a
    # level turned or missed the bench by noise alone (measured on the default bean).
    samples = _level_samples(step)
    if replicates_agree_exactly(samples, False):
        # Runs that did not scatter (the slide, the roll: seeds agree to 1e-10): two seeds a level show it again
        # at a fifth of the cost.
        return centre - half, centre + half, WINDOW_LEVELS, 2
    wanted = runs_for_response_half_width(near_sd(step.level_values, samples, step.value_used),
                                          SOLUTION_SHARE * allowed_error(d) * abs(d.measured),
                                          inflation=WINDOW_INFLATION) - check.verification.n
    repeats = int(min(MAX_ROUND_REPEATS, max(d.repeats, math.ceil(wanted / WINDOW_LEVELS))))
    return centre - half, centre + half, WINDOW_LEVELS, repeats


def _level_samples(step: SteelStep) -> list[list[float]]:
    """A finished step's runs grouped by level, in its levels' order (from its points)."""
    by_level: dict[float, list[float]] = {}
    for x, y in zip(step.points["x"], step.points["y"]):
        by_level.setdefault(x, []).append(y)
    return [by_level.get(x, []) for x in step.level_values]


def _set_checks(definitions, rigs, steps, full: ContactParams, runner: Runner, out_dir) -> list[SetCheck]:
    """Every step's test at the whole set ``full``, on the seeds of that step's verification (paired), with more
    seeds if its scatter asks. Where the step assumed a parameter has no effect, the paired differences (set minus
    step) measure it, with more pairs (doubling, at most MAX_VERIFICATION_RUNS) until they say yes or no
    (``_assumption_verdict``): on a tumbling clump friction reshuffles the bounce, so a drop's pairs scatter almost
    as much as its runs (sd ~26 mm) and 100 pairs could not tell a 4 mm shift from none."""
    out = []
    for d, step in zip(definitions, steps):
        v = step.verification
        assumption = ASSUMPTIONS.get(d.param, "")
        if full.as_dict() == v.params:       # the step ran at the whole set already: the same runs
            out.append(SetCheck(d.param, step.rig, d.observable, v, allowed_error(d), assumption, None, None))
            continue
        seeds = list(v.seeds)

        def seed_at(j, seeds=seeds):
            return seeds[j] if j < len(seeds) else seeds[-1] + 1 + j - len(seeds)
        rig = rigs[d.param]
        suffix, label = pass_suffix(step.pass_index), f" (pass {step.pass_index + 1})" if step.pass_index else ""
        csv = None if out_dir is None else out_dir / f"set-check-{d.param}{suffix}.csv"
        specs, runs, values = runs_to_precision(rig, full, d.observable, seed_at, len(seeds),
                                                 allowed_error(d) * abs(d.measured), runner, csv,
                                                 f"{d.rig} at the whole set{label}")
        margin = NEGLIGIBLE_SHARE * allowed_error(d) * abs(d.measured)
        step_params = ContactParams.from_dict(v.params)
        n = len(specs)
        while True:
            at_set = _values_by_seed(runs, d.observable)
            at_step = _values_by_seed(runner.run([RunSpec.of(rig, step_params, seed_at(j)) for j in range(n)],
                                                 label=f"{d.rig} at the step's values{label}"), d.observable)
            paired = summarize([at_set[sd] - at_step[sd] for sd in at_set if sd in at_step])
            holds = _assumption_verdict(paired, margin)
            if not assumption or holds is not None or n >= MAX_VERIFICATION_RUNS:
                break
            n = min(MAX_VERIFICATION_RUNS, 2 * n)
            specs = [RunSpec.of(rig, full, seed_at(j)) for j in range(n)]
            runs = runner.run(specs, out_csv=csv, label=f"{d.rig} at the whole set{label}, more pairs")
            values = np.array(runs.values(0, d.observable), float)
        check = Verification(d.measured, tuple(map(float, values)), tuple(s.seed for s in specs), full.as_dict(),
                             d.observable)
        out.append(SetCheck(d.param, step.rig, d.observable, check, allowed_error(d), assumption,
                            paired.to_dict() if paired.n else None, holds if assumption else None))
    return out


def _values_by_seed(runs, observable: str) -> dict[int, float]:
    return {s.seed: float(o.values[observable]) for s, o in zip(runs.specs, runs.observations) if o.ok}


def _assumption_verdict(paired, margin: float) -> bool | None:
    """Does an assumed "no effect" hold, from the paired differences' 95 % CI: True where it lies within +-margin
    (an effect too small to matter for the calibration), False where it excludes 0 and reaches beyond the margin,
    None (undecided) where it holds 0 but is wider than the margin. One pair (no CI): its difference against the
    margin; an exact (deterministic) difference likewise."""
    if paired.mean is None:
        return None
    if paired.ci95 is None or paired.sd == 0.0:
        return abs(paired.mean) <= margin
    lo, hi = paired.ci95
    if -margin <= lo and hi <= margin:
        return True
    if lo > 0.0 or hi < 0.0:
        return False
    return None
