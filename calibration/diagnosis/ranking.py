"""Ranking the candidates and the verdict, from the scores of the base model and of each candidate effect.

Held-out errors are against measured means that are themselves uncertain (8-12 % with 10 replicates of a
12-sphere bean's drop), so even the true model's held-out error is about that large. What a model answers for is
the *held-out misfit*, the held-out error beyond that noise (fit.heldout_misfit).

A candidate *explains* the data when (1) its likelihood-ratio test against the base model has p < 0.01 / m, m
the number of candidates tested (Bonferroni: the chance that any of them passes by noise alone stays below 1 %;
every candidate adds one parameter to a nested model), (2) the recalibrated model with it fits, its
chi-square consistent with noise (p > 0.01), and (3) it does not predict held-out conditions worse than the base
model (held-out misfit not larger: the guard against a fit that does not generalise). A held-out criterion
with a margin (an earlier rule asked a 30 % cut) cannot be met with such data even by the true model: on drop
sets of 5 heights x 10 replicates the right effect had LR p 0.0005-0.03 yet cut the held-out misfit 1-13 %
(docs/diagnosis-rates.md). Candidates are ranked by chi-square (all have the same number of parameters, so this is the
BIC order), each taken as the base model's less the candidate's likelihood ratio against its own nested null:
the candidate's fit with its strength held at 0 on its own emulators (fit.score's ``null_chi2``), so that a
candidate whose best strength is its null has a ratio of exactly 0 and never explains (issue 49).
Verdicts: ``effect`` (one candidate explains and clearly beats the next whose likelihood ratio is significant:
a chi-square lower by at least 4.6, a likelihood ratio of 10); ``ambiguous`` (several improve on the base model about equally: extra conditions that tell them apart are recommended); ``none`` (no candidate
explains, and the base model's chi-square is consistent with noise, p > 0.01); ``unexplained`` (the base model
fails, p <= 0.01, and no candidate explains). The chi-squares count the emulators' errors with their correlation
across conditions (common seeds).
"""
from __future__ import annotations

import math

from scipy import stats

from beans.effects import REGISTRY
from calibration.diagnosis.emulate import ModelEmulators
from calibration.diagnosis.fit import detectable_strength
from calibration.diagnosis.plan import ModelSpec, Plan
from calibration.diagnosis.results import BaseFit, CandidateRank, Ranking, Score
from calibration.stats.rules import CLEARLY_BETTER_CHI2, FAMILY_ALPHA, FIT_P_MIN


def detection_limits(plan: Plan, ranked: Ranking, built: dict[str | None, ModelEmulators]) -> list[dict]:
    """For each candidate: the smallest strength these conditions and replicates would have detected (80 % of
    the time at the verdict's p threshold), and with 2 and 4 times the replicates
    (fit.detectable_strength, on the models' emulators ``built``: build_models's)."""
    base_theta = {k: float(ranked.base.params[k]) for k in plan.base_keys}
    out = []
    for r in ranked.ranking:
        cls = REGISTRY.get(r.effect)
        par = cls.parameters[cls.strength]
        entry = {"effect": r.effect, "strength": f"effects.{r.effect}.{cls.strength}", "unit": par.unit,
                 "range": [par.low, par.high]}
        if not r.acts:        # screened out: cannot act on these conditions at all
            entry.update({"detectable": None, "note": r.note})
        else:
            limits = detectable_strength(plan, ModelSpec.candidate(r.effect), built[r.effect].emulators, base_theta,
                                         alpha=ranked.settings["p_threshold"])
            entry["detectable"] = {f"{f}x replicates": v for f, v in limits.items()}
            now, most = limits[1], limits[4]
            entry["emulator_limited"] = bool(now is not None and most is not None and most > 0.8 * now)
        out.append(entry)
    return out


def _clearly_better(first: CandidateRank, second: CandidateRank) -> bool:
    """Whether the best explaining candidate beats the runner-up clearly enough to be named alone: a chi-square
    lower by at least CLEARLY_BETTER_CHI2 (held-out misfits are too noisy to separate two candidates that both
    fit: 0.000 against 0.006 is no evidence), each candidate's as its improvement on its own nested null
    (``chi2_nested``), since two candidates' emulators interpolate the base model differently."""
    return second.chi2_nested - first.chi2_nested >= CLEARLY_BETTER_CHI2


def verdict_of(ranking: list[CandidateRank], tested: int, base_p: float) -> tuple[str, str | None, list[str]]:
    """(verdict, the named effect or None, the candidates an ambiguous verdict is between) from the ranking (sorted
    by chi-square) of ``tested`` candidates and the base model's fit p.

    The runner-up a named effect must beat clearly is the next candidate, in chi-square order, whose likelihood
    ratio against the base model is significant, whether or not it passes the other two conditions: a rival that
    improves on the base model about as much but misses the fit threshold by a little is a look-alike, not ruled
    out. Measured (docs/diagnosis-rates.md, 2026-12-21): a hidden restitution law at 7 x 15 drops, lab 6, the reading offset
    chi2 11.3 and the true law 15.5 on 5 dof (own fit p 0.008), so the offset alone "explained" and was named
    with confidence."""
    explaining = [r for r in ranking if explains(r, tested)]
    if not explaining:
        return ("none" if base_p > FIT_P_MIN else "unexplained"), None, []
    first = explaining[0]
    after = ranking[ranking.index(first) + 1:]
    rival = next((r for r in after if significant(r, tested)), None)
    if rival is None or _clearly_better(first, rival):
        return "effect", first.effect, []
    between = [first.effect, rival.effect]
    return "ambiguous", None, between + [r.effect for r in explaining if r.effect not in between]


def p_threshold(tested: int) -> float:
    """The likelihood-ratio p below which one of ``tested`` candidates improves significantly on the base model
    (FAMILY_ALPHA shared among them: Bonferroni)."""
    return FAMILY_ALPHA / max(tested, 1)


def significant(candidate: CandidateRank, tested: int) -> bool:
    """Whether ``candidate``'s likelihood ratio against the base model passes ``p_threshold`` (condition 1)."""
    return candidate.acts and candidate.p_value < p_threshold(tested)


def explains(candidate: CandidateRank, tested: int) -> bool:
    """The module docstring's three conditions, with ``tested`` candidates sharing FAMILY_ALPHA."""
    return (significant(candidate, tested) and candidate.fit_p_value > FIT_P_MIN
            and candidate.heldout_misfit <= candidate.heldout_misfit_base)


def nested_lr(score: Score) -> float:
    """A candidate's likelihood-ratio statistic: its own null's chi-square (strength 0, on its own emulators: the
    fits nest) less its fit's; exactly 0 where its best strength is the null (it is then the base model, and no
    explanation)."""
    if score.at_null or score.null_chi2 is None:
        return 0.0
    return max(score.null_chi2 - score.chi2, 0.0)


def consistent_misfit(misfit: float, error: float, base_misfit: float, base_error: float) -> float:
    """A candidate's held-out misfit, never below the base model's where its raw held-out error is above the
    base's: the misfit subtracts the noise a bigger model's less sharp predictions are allowed, and a candidate at
    its null got a misfit of 0 (a 'reduction' of 1.0) with its held-out error up from 4.4 to 5.2 % (issue 49)."""
    return max(misfit, base_misfit) if error > base_error else misfit


def _screened_out(name: str, base: Score, base_fit: BaseFit, note: str) -> CandidateRank:
    """The row of a candidate the screen kept off every rig: the base model's numbers, no likelihood ratio, one
    parameter more (BIC's ln n), and why."""
    return CandidateRank(effect=name, params=base.params, heldout_error_base=base.heldout_error,
                         heldout_error=base.heldout_error, heldout_misfit=base.heldout_misfit,
                         heldout_error_by_rig=base.heldout_error_by_rig, heldout_misfit_base=base.heldout_misfit,
                         fit_p_value=base_fit.p_value, delta_bic=math.log(base.n), p_value=1.0, chi2=base.chi2,
                         null_chi2=base.chi2, lr=0.0, at_null=True, chi2_nested=base.chi2, heldout=base.heldout,
                         reduction=0.0, note=note)


def _scored(s: Score, base: Score) -> CandidateRank:
    """A candidate's row from its score and the base model's: its likelihood ratio against its own nested null,
    the boundary p, delta BIC (one parameter more than its null: ln n against the LR), its held-out misfit made
    consistent with its raw error, and the misfit's reduction."""
    lr = nested_lr(s)
    misfit = base.heldout_misfit
    own_misfit = consistent_misfit(s.heldout_misfit, s.heldout_error, misfit, base.heldout_error)
    return CandidateRank(effect=s.effect, params=s.params, heldout_error_base=base.heldout_error,
                         heldout_error=s.heldout_error, heldout_misfit=own_misfit,
                         heldout_error_by_rig=s.heldout_error_by_rig, heldout_misfit_base=misfit,
                         fit_p_value=s.fit_p_value, delta_bic=math.log(s.n) - lr,
                         p_value=0.5 * float(stats.chi2.sf(lr, 1)) if lr > 0 else 1.0, chi2=s.chi2,
                         null_chi2=s.null_chi2, lr=lr, at_null=s.at_null, chi2_nested=base.chi2 - lr,
                         heldout=s.heldout, reduction=1 - own_misfit / misfit if misfit > 0 else 0.0)


def rank_candidates(plan: Plan, base_score: Score, scores: dict[str, Score | None], screens: dict,
                    built: dict[str | None, ModelEmulators]) -> Ranking:
    """The ranking, the verdict and the base model's fit, from the base model's score and each candidate's
    (``scores``: None for a candidate its screen kept off every rig), the screens and what the emulators cost."""
    base = BaseFit.of(base_score)
    ranking = []
    for name, s in scores.items():
        if s is None:
            # Even at full strength it moves no measured condition by a measured se (screen.py): it cannot
            # explain anything, and the extra parameter costs ln n in BIC. No emulator is built.
            screen = screens[name].values()
            ranking.append(_screened_out(name, base_score, base, (
                f"cannot act on these tests: at its strongest it moves them by at most "
                f"{max(r.shift for r in screen):.2g} measured se (screened with {sum(r.runs for r in screen)} runs)")))
        else:
            ranking.append(_scored(s, base_score))
    # Ranked by each candidate's improvement on its own null (the BIC order: all have one parameter more).
    ranking.sort(key=lambda r: r.chi2_nested)
    tested = sum(1 for r in ranking if r.acts)
    verdict, best, between = verdict_of(ranking, tested, base.p_value)

    def per_model(field: str) -> dict:
        return {f"{effect or 'base'} / {rig}": n for effect, e in built.items() for rig, n in getattr(e, field).items()}
    return Ranking(
        verdict=verdict, best=best, ranking=tuple(ranking), base=base, ambiguous_between=tuple(between),
        settings={"candidates_tested": tested, "p_threshold": p_threshold(tested), "repeats": plan.repeats,
                  "max_repeats": plan.max_repeats, "per_axis": plan.per_axis, "seed": plan.seed,
                  "repeats_used": per_model("repeats"), "design_points": per_model("design_points"),
                  "emulator_runs": per_model("runs"),
                  "screen": {name: {rig: r.to_dict() for rig, r in screen.items()} for name, screen in screens.items()},
                  "heldout_rigs": plan.heldout_rigs, "calibrated": plan.base_keys,
                  "recalibrated": plan.recalibrated()})
