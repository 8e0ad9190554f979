"""Where to measure next when two effects explain the data about equally well.

Both leading candidates, each with its own recalibrated parameters, are simulated at the ends of the range of
each condition variable a bench can set (its bench-test entry's ``condition_spans``: what a lab can plausibly run), one variable at a
time and, where a rig has several, at every corner of their spans. The other setup values are the ones every
measured condition of that rig shares (a lab changes one knob of the setup it has), else the rig's defaults.
Conditions already measured are left out: measuring them again cannot tell the two apart any better than the
data already did.

Separations are in standard errors of a measured mean, with the replicates and the scatter of the measurements on
that rig (and the simulations' own error of the difference counted too): a 20 % difference between two drop
predictions is nothing when one drop scatters 30 % and ten replicates leave its mean 10 % uncertain, and a 2 %
difference between two rolls known to 1 % is a clear test. Two of them: before refitting (the models as fitted
now: what a held-out check of the new condition sees) and after both are refitted to it (what the fit sees);
``_rank`` orders the conditions by them. Without replicate scatter to go by (one value a condition) the
conditions are ranked by relative difference.
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from beans import ContactParams
from calibration.bench_tests import bench_test
from calibration.data.measurements import MEASURED_OBSERVABLES, Condition, MeasurementSet
from calibration.diagnosis.emulate import build_models
from calibration.diagnosis.fit import fit
from calibration.diagnosis.plan import ModelSpec, Plan, make_plan
from calibration.diagnosis.results import Ranking
from calibration.diagnosis.simulate import simulate_conditions
from calibration.run.runner import Runner
from calibration.stats.mean_emulator import TINY, pooled_run_scatter
from calibration.stats.rules import CLEARLY_BETTER_CHI2, CONFIRMED_MISFIT_SHARE, standard_error
from rigs import log_scale, trimmed

REPEATS = 4          # seeds per candidate condition and model (the same seeds for both: their difference is sharp)
SHOW = 3             # conditions recommended
BASE_MODEL = "base model"  # the name the base model goes by in a pair told apart (a named effect, to confirm it)


def _spec(name: str) -> ModelSpec:
    return ModelSpec(None, {}) if name == BASE_MODEL else ModelSpec.candidate(name)


def _fitted_params(ranked: Ranking, name: str) -> dict:
    """A model's recalibrated parameters in ``ranked`` (rank_candidates's result)."""
    if name == BASE_MODEL:
        return ranked.base.params
    return ranked.candidate(name).params


def models_to_tell_apart(ranked: Ranking) -> tuple[str, ...] | None:
    """The models one more condition should tell apart (the first against each of the others), or None: under
    `ambiguous` the two leading candidates; under `effect`, when the named effect's held-out misfit beyond noise
    is still above CONFIRMED_MISFIT_SHARE of the base model's (its ``reduction`` below 1 - that), the named effect
    and the base model (the condition that would confirm it); under `none`, the candidate nearest to being named
    (the lowest likelihood-ratio p of those that act) against the base model (the condition that would show it if
    it is there: at 6 heights x 10 drops a hidden restitution law k 0.25 came out `none` in 8 of 10 labs,
    docs/diagnosis-rates.md) and against the next nearest, its likeliest look-alike: with the base model alone the
    condition chosen was often the 20 mm drop, where a reading offset differs from the base model as much as the
    law does, and one lab then named the offset. `unexplained` has no candidate worth confirming."""
    if ranked.verdict == "ambiguous":
        return tuple(ranked.ambiguous_between[:2])
    if ranked.verdict == "effect":
        if ranked.candidate(ranked.best).reduction < 1.0 - CONFIRMED_MISFIT_SHARE:
            return ranked.best, BASE_MODEL
    if ranked.verdict == "none":
        acting = sorted((r for r in ranked.ranking if r.acts), key=lambda r: r.p_value)
        if acting:
            return (acting[0].effect, BASE_MODEL, *[r.effect for r in acting[1:2]])
    return None


def candidate_conditions(measurements: MeasurementSet, setup_overrides: dict | None = None) -> list[Condition]:
    """The conditions worth simulating (module docstring): per measured rig, each spanned variable at either end
    and every corner of the spans, on the setup values all its measured conditions share; none already measured."""
    seen = {c.make_rig(setup_overrides) for c in measurements.conditions()}   # measured, then recommended
    out: list[Condition] = []
    for rig in sorted({c.rig for c in measurements.conditions()}):
        spans = bench_test(rig).condition_spans
        names = sorted(spans)
        shared = set.intersection(*(set(c.values) for c in measurements.conditions() if c.rig == rig))
        base = dict(shared)
        settings = [{var: v} for var in names for v in spans[var]]
        if len(names) > 1:
            settings += [dict(zip(names, corner)) for corner in itertools.product(*(spans[v] for v in names))]
        for setting in settings:
            cond = Condition(rig, tuple(sorted({**base, **setting}.items())))
            built = cond.make_rig(setup_overrides)   # the same setup however its values were spelled
            if built not in seen:
                seen.add(built)
                out.append(cond)
    return out


def _measured_se(measurements: MeasurementSet, rig: str, obs: str) -> float | None:
    """The standard error of one measured mean on ``rig`` (relative for heights and distances), from the pooled
    replicate scatter of its conditions and their median number of replicates; None without replicates."""
    groups = [v for (c, o), v in measurements.groups.items() if c.rig == rig and o == obs]
    sd, _ = pooled_run_scatter(groups, log_scale(obs), trimmed(rig, obs))
    if sd is None:
        return None
    return sd / math.sqrt(float(np.median([len(v) for v in groups])))


def _paired_difference(va: list, vb: list, log: bool) -> tuple[float, float | None]:
    """The mean difference of paired runs (same seeds; of logs for heights and distances) and its standard error
    (None from a single pair: one pair says nothing of the scatter, e.g. when the other seeds' runs failed)."""
    n = min(len(va), len(vb))
    a, b = np.asarray(va[:n], float), np.asarray(vb[:n], float)
    d = (np.log(np.maximum(a, TINY)) - np.log(np.maximum(b, TINY))) if log else a - b
    return float(d.mean()), standard_error(d)


def _separation(difference: float, difference_se: float | None, se_measured: float | None) -> float | None:
    """How many standard errors apart two predictions of a measured mean are: the paired difference over the
    measured mean's se and the runs' own se of the difference together (None when either is unknown)."""
    if se_measured is None or difference_se is None:
        return None
    se = math.hypot(se_measured, difference_se)
    return abs(difference) / se if se > 0 else None


def _placeholder(mean: float, se: float | None, n: int, log: bool) -> np.ndarray:
    """n values with the given mean and standard error of the mean (relative on the log scale): a measurement
    not yet taken, standing in for it where only its size and uncertainty matter."""
    z = np.resize([-1.0, 1.0], n)
    sd = (se or 0.0) * math.sqrt(n) / (z.std(ddof=1) if n > 1 else 1.0)
    return mean * (1 + sd * z) if log else mean + sd * z


def _refit_rises(measurements: MeasurementSet, models: tuple[str, str], candidates: list[Condition], guesses: dict,
                 plan: Plan, runner: Runner, setup_overrides: dict | None) -> dict:
    """{rival: {condition: the rise of the rival's best chi-square when the other model's emulated mean at that
    condition is measured (with the rig's measured se)}}, every model refitted. A plan like ``plan`` over the
    measured and the candidate conditions builds both models' emulators there (the measured conditions' runs come
    from the cache); ``guesses`` ({condition: a predicted mean}) only size the stand-in measurements."""
    keys = {c: (c, MEASURED_OBSERVABLES[c.rig][0]) for c in candidates}
    se = {c: _measured_se(measurements, c.rig, key[1]) for c, key in keys.items()}
    n = int(np.median([len(v) for v in measurements.groups.values()]))
    groups = dict(measurements.groups)
    groups.update({key: _placeholder(guesses[c], se[c], n, log_scale(key[1])) for c, key in keys.items()})
    wider = make_plan(MeasurementSet(groups, measurements.source + " and the candidate conditions"), plan.base,
                      repeats=plan.repeats, per_axis=plan.per_axis, seed=plan.seed, max_repeats=plan.max_repeats,
                      setup_overrides=setup_overrides)
    measured = list(measurements.groups)
    a, b = models
    built = build_models(wider, runner, [_spec(a), _spec(b)])
    emus = {name: built[_spec(name).effect].emulators for name in models}

    def best_fit(name, keys_used, values=None):
        return fit(wider, _spec(name), emus[name], set(keys_used), {**wider.measured, **(values or {})})

    rises = {}
    for rival, truth in ((b, a), (a, b)):
        theta_t, _ = best_fit(truth, measured)
        _, chi_before = best_fit(rival, measured)
        rises[rival] = {}
        for c, key in keys.items():
            emu = emus[truth][key]
            mean_t, _ = emu.predict(np.array([theta_t[n] for n in emu.names]))
            _, chi_after = best_fit(rival, measured + [key], {key: (mean_t, se[c] or 0.0)})
            rises[rival][c] = max(chi_after - chi_before, 0.0)
    return rises


def recommend_conditions(measurements: MeasurementSet, ranked: Ranking, runner: Runner, *,
                         setup_overrides: dict | None = None, refit_plan: Plan | None = None,
                         between: tuple[str, ...] | None = None) -> list[dict]:
    """The ``SHOW`` conditions that tell models apart best: the first of ``between`` (names of candidates in
    ``ranked``, or BASE_MODEL) from each of the others (its rivals), by default the two leading candidates of
    ``ranked`` (``rank_candidates``'s result with ``ambiguous_between``), with every model's prediction, the
    relative difference and (with replicated measurements) the separation in standard errors of a measured mean,
    each the smallest over the rivals (a condition must tell the first from every rival).

    With ``refit_plan`` (the plan of the diagnosis that ranked them) the separation is also given *after refitting*,
    and it ranks the conditions (``_rank``): a new measurement is fitted by both models, and a model that can move its
    prediction there by retuning its parameters, at little cost on the conditions already measured, is not told
    apart by it. Each model in turn is taken as the truth (its emulated mean at the condition, measured with the
    rig's se) and the other refitted to everything; the rise of the rival's best chi-square is the evidence that
    one more measurement there would add, and ``separation_after_refit_se`` is the square root of the smaller
    rise (the condition must work whichever model is true). Lab 8 of the roll benchmark: the 200 mm release
    was 12.9 se apart before refitting, and measured, it left a chi-square gap of 3.2. A linearised version
    (the parameters' covariance from the fit, and the prediction's gradient) was tried: it predicted a rise of 34
    where refitting gave 0.7 (docs/diagnosis-rates.md).
    """
    a, *rivals = between if between is not None else ranked.ambiguous_between[:2]
    candidates = candidate_conditions(measurements, setup_overrides)
    if not candidates:
        return []
    quiet = runner.quiet()
    runs = {name: simulate_conditions(candidates, ContactParams.from_dict(_fitted_params(ranked, name)), quiet,
                                      repeats=REPEATS, setup_overrides=setup_overrides) for name in (a, *rivals)}
    out, kept = [], []
    for c in candidates:
        obs = MEASURED_OBSERVABLES[c.rig][0]
        se = _measured_se(measurements, c.rig, obs)
        row = {"condition": c.label(), "rig": c.rig, "setup": c.as_dict(), "observable": obs}
        by_rival = []
        for rival in rivals:
            pairs = [(x.values[obs], y.values[obs]) for x, y in zip(runs[a][c], runs[rival][c])
                     if x.ok and y.ok]   # same seed
            if not pairs:
                break
            va, vb = [p[0] for p in pairs], [p[1] for p in pairs]
            ma, mb = float(np.mean(va)), float(np.mean(vb))
            diff, diff_se = _paired_difference(va, vb, log_scale(obs))
            row.update({a: ma, rival: mb})
            by_rival.append({"rival": rival, "relative_difference": abs(ma - mb) / max(abs(ma), abs(mb), 1e-12),
                             "paired_difference": diff, "paired_difference_se": diff_se,  # log scale if log_scale
                             "separation_se": _separation(diff, diff_se, se), "runs": len(pairs)})
        if len(by_rival) < len(rivals):
            continue
        known = [r for r in by_rival if r["separation_se"] is not None]
        nearest = (min(known, key=lambda r: r["separation_se"]) if len(known) == len(by_rival)
                   else min(by_rival, key=lambda r: r["relative_difference"]))
        row.update({k: v for k, v in nearest.items() if k != "rival"})
        if len(rivals) > 1:
            row["separation_by_rival"] = {r["rival"]: r["separation_se"] for r in by_rival}
        out.append(row)
        kept.append(c)
    refit = refit_plan is not None and any(r["separation_se"] is not None for r in out)
    if refit:
        after = [{} for _ in kept]
        for rival in rivals:
            rises = _refit_rises(measurements, (a, rival), kept, {c: r[a] for c, r in zip(kept, out)}, refit_plan,
                                 runner, setup_overrides)
            for i, c in enumerate(kept):
                for name in (a, rival):  # the first model's rise: the least over its rivals taken as the truth
                    after[i][name] = min(after[i].get(name, math.inf), math.sqrt(rises[name][c]))
        for r, by_model in zip(out, after):
            # each model refitted with the other's emulated mean there as a new measurement: how far apart it stays
            r["separation_after_refit_by_model"] = by_model
            r["separation_after_refit_se"] = min(by_model.values())
    out.sort(key=_rank)
    return out[:SHOW]


def _rank(row: dict) -> tuple:
    """Sort key: first the conditions that separate the two by fit once both are refitted (a chi-square gap of
    CLEARLY_BETTER_CHI2, the one that names an effect), by that separation; then the rest by their separation
    before refitting, which is the held-out test's: a model that must bend to fit the new condition mispredicts
    it when it is left out, and diagnose's held-out guard rules it out (drops from 20 mm: a reading offset refits to
    a restitution law's 20 mm rebound, chi-square rise 0.7, yet predicts it 100 % off held out; docs/diagnosis-rates.md);
    without replicate scatter, by relative difference."""
    refit, before = row.get("separation_after_refit_se"), row["separation_se"]
    by_fit = refit is not None and refit ** 2 >= CLEARLY_BETTER_CHI2
    return (not by_fit, -(refit if by_fit else before if before is not None else -1.0), -row["relative_difference"])
