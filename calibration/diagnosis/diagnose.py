"""Diagnose which physical effect the base model lacks, by recalibration and held-out prediction.

The base model and each candidate effect are recalibrated on the measurements through per-condition emulators
(diagnosis/emulate.py).

Held-out error: leave-one-condition-out over every rig with at least three conditions: calibrate on the others,
predict the one left out, RMS of the relative errors. Information criteria come from the fit to all conditions:
BIC = chi2 + k ln n; an effect is nested in the base model at zero strength, a boundary of its range, so the
likelihood-ratio statistic LR = chi2_base - chi2_effect is referred to the mixture 1/2 chi2_0 + 1/2 chi2_1
(Self & Liang 1987): p = 1/2 P(chi2_1 > LR).

A candidate *explains* the data when it cuts the held-out error by at least 30 % and its likelihood-ratio test
against the base model has p < 0.01. Verdicts: ``effect`` (one candidate explains and clearly beats the next: its
held-out error at most 2/3 of the runner-up's); ``ambiguous`` (several explain, about equally: extra conditions
that tell them apart are recommended); ``none`` (no candidate explains, and the base model's chi-square is
consistent with noise, p > 0.01); ``unexplained`` (the base model fails, p <= 0.01, and no candidate explains).
A misfit the base model's own chi-square cannot reject can still be explained by an effect: with the emulators'
variance that of the mean (diagnosis/mean_emulator.py), the nested test is the sharper of the two, and it decides.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from scipy import stats

from beans import ContactParams
from beans.effects import REGISTRY
from calibration.diagnosis.emulate import Diagnosis, ModelSpec
from calibration.diagnosis.measurements import MeasurementSet
from calibration.errors import InputError
from calibration.runner import Runner
from rigs.contract import package_version


@dataclass(frozen=True)
class DiagnosisReport:
    """Which missing effect explains the misfit: the verdict, the ranked candidates, the recalibrated base model,
    where the base model fails (in words), and, for an ambiguous verdict, where to measure next."""

    verdict: str                 # "effect", "none", "ambiguous" or "unexplained"
    best: str | None
    ranking: list                # per candidate: effect, params, held-out errors, delta BIC, p value, ...
    base: dict                   # the base model recalibrated: params, chi2, dof, p value, held-out error
    ambiguous_between: list
    settings: dict
    where_it_fails: list = field(default_factory=list)
    measurements: str = ""
    recommendation: list | None = None
    version: str = field(default_factory=package_version)

    def to_dict(self) -> dict:
        out = {"verdict": self.verdict, "best": self.best, "ranking": self.ranking, "base": self.base,
               "ambiguous_between": self.ambiguous_between, "settings": self.settings,
               "where_it_fails": self.where_it_fails, "version": self.version, "measurements": self.measurements}
        if self.recommendation is not None:
            out["recommendation"] = self.recommendation
        return out

    def public(self) -> dict:
        """The short form ``diagnose --json`` prints."""
        out = {"verdict": self.verdict, "best": self.best, "where_it_fails": self.where_it_fails,
               "version": self.version, "measurements": self.measurements,
               "ranking": [{k: r[k] for k in ("effect", "params", "heldout_error_base", "heldout_error", "delta_bic",
                                              "p_value")} for r in self.ranking]}
        full = self.to_dict()
        out.update({k: full[k] for k in ("ambiguous_between", "recommendation", "base", "settings") if k in full})
        return out


def diagnose(measurements: MeasurementSet, params: ContactParams, runner: Runner, *, candidates: list[str] | None = None,
             repeats: int = 2, per_axis: int = 4, seed: int = 0, setup_overrides: dict | None = None,
             max_repeats: int | None = None) -> DiagnosisReport:
    """Recalibrate the base model and each candidate effect on ``measurements``, rank them by held-out error and
    give a verdict (module docstring). ``params`` are the starting values (their effects are dropped);
    ``candidates`` default to every known effect; ``repeats`` seeds at first (then up to ``max_repeats``, default
    emulate.MAX_REPEATS, while the emulated means are less sure than a third of the data's) per emulator design point on a grid of
    ``per_axis`` points per parameter."""
    from calibration.diagnosis.compare import compare
    from calibration.diagnosis.recommend import recommend_conditions
    candidates = list(REGISTRY.names()) if candidates is None else list(candidates)
    for name in candidates:
        try:
            REGISTRY.get(name)
        except ValueError as exc:
            raise InputError(str(exc)) from None
    if repeats < 1 or per_axis < 3:
        raise InputError(f"repeats = {repeats}, grid = {per_axis}: repeats must be >= 1 and the grid >= 3")
    d = Diagnosis(measurements, params, runner, repeats=repeats, per_axis=per_axis, seed=seed, max_repeats=max_repeats,
                  setup_overrides=setup_overrides)
    if runner.progress:  # the cost before the work (the cache may hold part of it)
        import sys
        first, most = d.planned_runs(candidates)
        print(f"diagnose: {len(candidates)} candidates; emulators need {first} runs at {repeats} seeds a design point, "
              f"up to {most} if the scatter asks for {d.max_repeats}", file=sys.stderr)
    where = compare(measurements, params, runner, repeats=max(repeats, 2), setup_overrides=setup_overrides)
    ranked = rank_candidates(d, candidates)
    recommendation = None
    if ranked["verdict"] == "ambiguous":
        recommendation = recommend_conditions(measurements, ranked, runner, setup_overrides=setup_overrides)
    return DiagnosisReport(**ranked, where_it_fails=[s["text"] for s in where.base.summary["where_it_fails"]],
                           measurements=measurements.source, recommendation=recommendation)


def rank_candidates(d: Diagnosis, candidates: list[str]) -> dict:
    """Score the base model and every candidate with ``d``; the ranking, the verdict and the base model's fit."""
    base_score = d.score(ModelSpec(None, {}))
    dof = max(base_score["n"] - base_score["k"], 1)
    base_p = float(stats.chi2.sf(base_score["chi2"], dof))
    ranking = []
    for name in candidates:
        cls = REGISTRY.get(name)
        fixed = {k: p.default for k, p in cls.parameters.items() if k != cls.strength}
        spec = ModelSpec(name, fixed)
        if not d.influences(spec):
            # Even at full strength it leaves every measured condition unchanged: it cannot explain anything,
            # and the extra parameter costs ln n in BIC. No emulator is needed.
            ranking.append({"effect": name, "params": base_score["params"], "heldout_error_base": base_score["heldout_error"],
                            "heldout_error": base_score["heldout_error"], "delta_bic": math.log(base_score["n"]),
                            "p_value": 1.0, "chi2": base_score["chi2"], "heldout": base_score["heldout"],
                            "reduction": 0.0, "note": "no influence on the measured conditions even at full strength"})
            continue
        s = d.score(spec)
        lr = max(base_score["chi2"] - s["chi2"], 0.0)
        p_value = 0.5 * float(stats.chi2.sf(lr, 1)) if lr > 0 else 1.0
        ranking.append({"effect": name, "params": s["params"], "heldout_error_base": base_score["heldout_error"],
                        "heldout_error": s["heldout_error"], "delta_bic": s["bic"] - base_score["bic"],
                        "p_value": p_value, "chi2": s["chi2"], "heldout": s["heldout"],
                        "reduction": 1 - s["heldout_error"] / base_score["heldout_error"]
                        if base_score["heldout_error"] > 0 else 0.0})
    ranking.sort(key=lambda r: r["heldout_error"])
    explaining = [r for r in ranking if r["reduction"] >= 0.3 and r["p_value"] < 0.01]
    if not explaining:
        verdict, best = ("none" if base_p > 0.01 else "unexplained"), None
    elif len(explaining) == 1 or explaining[0]["heldout_error"] <= (2 / 3) * explaining[1]["heldout_error"]:
        verdict, best = "effect", explaining[0]["effect"]
    else:
        verdict, best = "ambiguous", None
    return {"verdict": verdict, "best": best, "ranking": ranking,
            "base": {"params": base_score["params"], "chi2": base_score["chi2"], "dof": dof, "p_value": base_p,
                     "heldout_error": base_score["heldout_error"], "heldout": base_score["heldout"]},
            "ambiguous_between": [r["effect"] for r in explaining] if verdict == "ambiguous" else [],
            "settings": {"repeats": d.repeats, "max_repeats": d.max_repeats, "per_axis": d.per_axis, "seed": d.seed,
                         "repeats_used": {f"{effect or 'base'} / {rig}": n for (effect, rig), n in d.repeats_used.items()},
                         "heldout_rigs": d.heldout_rigs, "calibrated": d.base_keys}}
