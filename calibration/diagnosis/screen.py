"""Screening: can a candidate effect move a rig's measured conditions at all, before its emulators cost runs?

For each candidate and each measured rig, SCREEN_SEEDS runs of every condition at the base parameters and the
same seeds with the effect at the top of its strength range. A condition's shift is the mean of the paired
differences (on the emulators' scale: log for lengths), bounded above by its 95 % interval (``summarize``: with
three seeds that bound is wide for a scattering drop and exact for a deterministic slide). The bound is measured
in the uncertainty a fit gives that condition (the measured mean's se and the fit's floor, fit.residuals), and
summed in quadrature over the rig's conditions: an effect whose bound stays below SCREEN_MIN_SHIFT there cannot
change any chi-square on that rig by as much as 1 and gets no emulators of its own on it (the base model's serve:
the effect's strength does not enter). One that acts on no rig is reported as "cannot act on these tests", with
the number. The catalogue's signatures say which tests an effect should feel; this measures it.

The base runs are the same specs for every candidate, so the runner's cache makes them once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from calibration.diagnosis.fit import condition_variance
from calibration.diagnosis.plan import ModelSpec, Plan
from calibration.diagnosis.simulate import simulate_conditions
from calibration.run.runner import Runner
from calibration.stats.mean_emulator import TINY
from calibration.stats.rules import SCREEN_MIN_SHIFT, SCREEN_SEEDS, summarize
from rigs import log_scale


@dataclass(frozen=True)
class RigScreen:
    """What the strongest setting of one effect does to one rig's conditions."""

    rig: str
    acts: bool
    shift: float          # sqrt(sum over conditions of (bound on |shift| / the fit's uncertainty)^2)
    largest: str          # the condition (and observable) with the largest bound
    runs: int             # runs made for the screen (the base's, shared, and the effect's)

    def to_dict(self) -> dict:
        return {"rig": self.rig, "acts": self.acts, "shift_in_measured_se": self.shift, "largest_at": self.largest,
                "runs": self.runs}


def _scaled(value: float, log: bool) -> float:
    return math.log(max(value, TINY)) if log else value


def shift_bound(off: list, on: list, observable: str) -> float | None:
    """The upper 95 % bound on |mean paired shift| of ``observable`` between runs ``off`` and ``on`` (paired by
    seed, failed runs left out) on the emulators' scale; None when fewer than two seeds pair up (nothing can be
    said: the effect is then taken to act)."""
    log = log_scale(observable)
    before = {o.seed: o.values[observable] for o in off if o.ok}
    after = {o.seed: o.values[observable] for o in on if o.ok}
    seeds = sorted(set(before) & set(after))
    if len(seeds) < 2:
        return None
    diffs = [_scaled(after[s], log) - _scaled(before[s], log) for s in seeds]
    s = summarize(diffs)
    return max(abs(s.ci95[0]), abs(s.ci95[1]))


def screen_model(plan: Plan, runner: Runner, model: ModelSpec, seeds: int = SCREEN_SEEDS) -> dict[str, RigScreen]:
    """{rig: RigScreen} for ``model``'s effect at the top of its strength range against the base model."""
    conds = list(plan.meas.conditions())
    strongest = plan.base.with_values({**model.fixed_values(), model.strength_key: model.strength_bounds()[1]})
    off = simulate_conditions(conds, plan.base, runner, repeats=seeds, setup_overrides=plan.setup_overrides)
    on = simulate_conditions(conds, strongest, runner, repeats=seeds, setup_overrides=plan.setup_overrides)
    out = {}
    for rig in plan.rigs:
        keys = plan.rig_keys(rig)
        terms, worst = [], ("", -1.0)
        for cond, obs in keys:
            bound = shift_bound(off[cond], on[cond], obs)
            y, se = plan.measured[(cond, obs)]
            sigma = math.sqrt(condition_variance(y, se, log_scale(obs)))
            term = math.inf if bound is None else bound / sigma if sigma > 0 else (math.inf if bound > 0 else 0.0)
            terms.append(term)
            if term > worst[1]:
                worst = (f"{cond.label()} {obs}", term)
        total = float(math.sqrt(np.sum(np.square(terms)))) if terms else 0.0
        n_conds = len({c for c, _ in keys})
        out[rig] = RigScreen(rig, bool(total >= SCREEN_MIN_SHIFT), total, worst[0], 2 * seeds * n_conds)
    return out
