"""Diagnose which physical effect the base model lacks, by recalibration and held-out prediction.

A pipeline of stages: the plan (diagnosis/plan.py), the screen of each candidate on each rig (screen.py: one
that cannot move a rig's conditions by a measured se builds no emulators there), the runs and the emulators of each condition's mean
(emulators.py), the fits and held-out scores (fit.py), the ranking and verdict (ranking.py), and for an
ambiguous verdict where to measure next (recommend.py). Each stage takes what it needs (the plan, the runner, the
models' emulators built once by emulate.build_models) and returns its result.

Held-out error: leave-one-condition-out over every rig with at least three conditions: calibrate on the others,
predict the one left out, RMS of the relative errors. Information criteria come from the fit to all conditions:
BIC = chi2 + k ln n; an effect is nested in the base model at zero strength, a boundary of its range, so the
likelihood-ratio statistic LR = chi2_base - chi2_effect is referred to the mixture 1/2 chi2_0 + 1/2 chi2_1
(Self & Liang 1987): p = 1/2 P(chi2_1 > LR).

The ranking and the verdict, and the rules they follow, are in diagnosis/ranking.py.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from beans import ContactParams
from beans.effects import REGISTRY
from calibration.data.measurements import MeasurementSet
from calibration.diagnosis.compare import compare
from calibration.diagnosis.emulate import BASE_MODEL_SPEC, acting_rigs, acts, build_models, screen_candidates
from calibration.diagnosis.emulators import planned_seconds
from calibration.diagnosis.fit import score
from calibration.diagnosis.plan import ModelSpec, Plan, make_plan
from calibration.diagnosis.ranking import detection_limits, rank_candidates
from calibration.diagnosis.recommend import models_to_tell_apart, recommend_conditions
from calibration.diagnosis.results import BaseFit, CandidateRank
from calibration.errors import InputError
from calibration.log import logger
from calibration.run.runner import Runner
from calibration.stats.blas import on_one_blas_thread
from rigs.contract import package_version


@dataclass(frozen=True)
class DiagnosisReport:
    """Which missing effect explains the misfit: the verdict, the ranked candidates, the recalibrated base model,
    where the base model fails (in words), and, for an ambiguous verdict or a named effect not yet confirmed, where
    to measure next. Typed down to each candidate's row (results.py); ``to_dict`` is the JSON edge."""

    verdict: str                 # "effect", "none", "ambiguous" or "unexplained"
    best: str | None
    ranking: tuple[CandidateRank, ...]   # best first
    base: BaseFit                # the base model recalibrated
    ambiguous_between: tuple[str, ...]
    settings: dict
    where_it_fails: tuple[str, ...] = ()
    measurements: str = ""
    recommendation: list | None = None       # rows of recommend_conditions
    recommended_between: tuple[str, ...] | None = None  # the model told apart, then its rivals (recommend.py)
    power: list | None = None    # for a verdict "none": the smallest strength of each candidate these data detect
    version: str = field(default_factory=package_version)

    def candidate(self, name: str) -> CandidateRank:
        return next(r for r in self.ranking if r.effect == name)

    def save(self, folder) -> dict:
        """diagnose.json, diagnose.md and diagnose.png in ``folder``; returns what the JSON holds."""
        from pathlib import Path

        from beans.atomic import write_atomically
        from calibration.data.jsonio import write_json
        from calibration.diagnosis.figures import diagnose_figure
        from calibration.diagnosis.render import diagnose_markdown
        folder = Path(folder)
        figures = [str(diagnose_figure(self, folder / "diagnose.png"))]
        result = {**self.to_dict(), "figures": figures}
        write_json(folder / "diagnose.json", result)
        write_atomically(folder / "diagnose.md", diagnose_markdown(self, figures))
        return result

    def to_dict(self, short: bool = False) -> dict:
        """The whole report; with ``short``, the form ``diagnose --json`` prints (the ranking's main columns)."""
        if short:
            return self._short()
        out = {"verdict": self.verdict, "best": self.best, "ranking": [r.to_dict() for r in self.ranking],
               "base": self.base.to_dict(), "ambiguous_between": list(self.ambiguous_between),
               "settings": self.settings, "where_it_fails": list(self.where_it_fails), "version": self.version,
               "measurements": self.measurements}
        if self.recommendation is not None:
            out["recommendation"] = self.recommendation
            out["recommended_between"] = None if self.recommended_between is None else list(self.recommended_between)
        if self.power is not None:
            out["power"] = self.power
        return out

    def _short(self) -> dict:
        out = {"verdict": self.verdict, "best": self.best, "where_it_fails": list(self.where_it_fails),
               "version": self.version, "measurements": self.measurements,
               "ranking": [{k: getattr(r, k) for k in ("effect", "params", "heldout_error_base", "heldout_error",
                                                       "heldout_error_by_rig", "heldout_misfit", "reduction",
                                                       "delta_bic", "p_value")}
                           for r in self.ranking]}
        full = self.to_dict()
        out.update({k: full[k] for k in ("ambiguous_between", "recommendation", "recommended_between", "power", "base",
                                         "settings")
                    if k in full})
        return out


@on_one_blas_thread
def diagnose(measurements: MeasurementSet, params: ContactParams, runner: Runner, *, candidates: list[str] | None = None,
             repeats: int = 2, per_axis: int = 4, seed: int = 0, setup_overrides: dict | None = None,
             max_repeats: int | None = None) -> DiagnosisReport:
    """Recalibrate the base model and each candidate effect on ``measurements``, rank them by held-out error and
    give a verdict (module docstring). ``params`` are the starting values (their effects are dropped);
    ``candidates`` default to the catalogue's default candidates (REGISTRY.default_candidates); ``repeats`` seeds
    at first (then up to ``max_repeats``, default plan.MAX_REPEATS, while the emulated means are less sure than a
    third of the data's) per emulator design point on a grid of ``per_axis`` points per parameter."""
    candidates = REGISTRY.default_candidates() if candidates is None else list(candidates)
    for name in candidates:
        try:
            REGISTRY.get(name)
        except ValueError as exc:
            raise InputError(str(exc)) from None
    if repeats < 1 or per_axis < 3:
        raise InputError(f"repeats = {repeats}, grid = {per_axis}: repeats must be >= 1 and the grid >= 3")
    plan = make_plan(measurements, params, repeats=repeats, per_axis=per_axis, seed=seed, max_repeats=max_repeats,
                     setup_overrides=setup_overrides)
    # Screen every candidate first (a few runs each): one that cannot act on a rig builds no emulators there.
    screens = screen_candidates(plan, runner, candidates)
    screened_out = [f"{name} on {rig} ({r.shift:.2g} se)" for name in candidates
                    for rig, r in screens[name].items() if not r.acts]
    if runner.progress:  # the cost before the work (the cache may hold part of it)
        import os
        if screened_out:
            logger.info("diagnose: screened out (at its strongest, moves the rig's conditions by less than one "
                        f"measured se; no emulators): {', '.join(screened_out)}")
        first, most = plan.planned_runs(candidates, acting_rigs(screens))
        first_s, most_s = planned_seconds(plan, runner, candidates, 1 if runner.scheduler else None,
                                          acting_rigs(screens))
        where_runs = ("of one core's time, shared by the cluster's workers" if runner.scheduler
                      else f"on {runner.jobs or os.cpu_count() or 1} local worker(s)")
        logger.info(f"diagnose: {len(candidates)} candidates; emulators need {first} runs at {repeats} seeds a design "
                    f"point (~{_duration(first_s)} {where_runs}), up to {most} if the scatter asks for "
                    f"{plan.max_repeats} (~{_duration(most_s)}); runs already in the cache cost nothing")
    # Where the starting model fails, with as many seeds as `compare` takes by default (2 seeds leave every
    # simulated mean so uncertain that nothing looks implausible).
    where = compare(measurements, params, runner, repeats=max(repeats, 10), setup_overrides=setup_overrides)
    ranked, built = rank_on(plan, runner, candidates, screens)
    recommendation = power = None
    between = models_to_tell_apart(ranked)
    if between is not None:
        # Under `none` ranked by the separation before refitting only: refitting needs both models' emulators at
        # every candidate condition (~370 more runs of a 12-sphere drop set), a lot for a verdict of nothing.
        recommendation = recommend_conditions(measurements, ranked, runner, setup_overrides=setup_overrides,
                                              refit_plan=None if ranked.verdict == "none" else plan, between=between)
    if ranked.verdict == "none":
        power = detection_limits(plan, ranked, built)
    return DiagnosisReport(verdict=ranked.verdict, best=ranked.best, ranking=ranked.ranking, base=ranked.base,
                           ambiguous_between=ranked.ambiguous_between, settings=ranked.settings,
                           where_it_fails=tuple(s["text"] for s in where.base.summary["where_it_fails"]),
                           measurements=measurements.source, recommendation=recommendation, power=power,
                           recommended_between=between)


def rank_on(plan: Plan, runner: Runner, candidates: list[str], screens: dict | None = None):
    """The ranking stage from a plan: the candidates screened (unless ``screens`` are given), the base model's and
    each acting candidate's emulators built once, every model scored (fit.score) and ranked (ranking.py). Returns
    the Ranking and the emulators built (build_models's), which the detection limits reuse."""
    screens = screen_candidates(plan, runner, candidates) if screens is None else screens
    acting = [name for name in candidates if acts(screens[name])]
    built = build_models(plan, runner, [BASE_MODEL_SPEC] + [ModelSpec.candidate(name) for name in acting], screens)
    scores = {name: score(plan, ModelSpec.candidate(name), built[name].emulators) if name in acting else None
              for name in candidates}
    base = score(plan, BASE_MODEL_SPEC, built[None].emulators)
    return rank_candidates(plan, base, scores, {name: screens[name] for name in candidates}, built), built


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min" if seconds < 5400 else f"{seconds / 3600:.1f} h"


