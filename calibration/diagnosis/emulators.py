"""The runs and emulators of a diagnosis: each measured condition's mean response over the model's own parameters.

Each condition gets an emulator of its mean (calibration/stats/mean_emulator.py: a Gaussian process over the
replicate means at a grid of design points; its variance is that of the mean). One batch of runs per rig: every
design point x condition x seed, the same seeds everywhere (common random numbers). Seeds are added, condition by
condition, while the emulated means are less sure than the measurements; deterministic runs get a finer grid
instead.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from beans.effects import REGISTRY
from calibration.bench_tests import bench_test
from calibration.diagnosis.plan import ModelSpec, Plan, design_grid
from calibration.diagnosis.simulate import model_rig, simulate_conditions
from calibration.errors import CalibrationFailure
from calibration.run.runner import Runner, RunSpec
from calibration.stats.mean_emulator import (
    TINY,
    ConditionEmulator,
    ReadingEmulator,
    pooled_run_scatter,
    replicates_agree_exactly,
)
from rigs import log_scale, trimmed


@dataclass
class RigEmulators:
    """One rig's emulators of one model and how they were made."""

    emulators: dict              # (condition, observable) -> ConditionEmulator (with .correlation_)
    repeats: int                 # the most seeds a design point got (at the condition that needed most)
    design_points: int           # points of the grid (more when refined)
    runs: int = 0                # run specs its emulators asked for (cached or simulated)


def runs_exact(runs: dict, key, n_points: int) -> bool:
    """Whether the successful runs of one (condition, observable) agree exactly across seeds at every design
    point that has two (mean_emulator.replicates_agree_exactly, on the emulator's scale)."""
    cond, obs = key
    return replicates_agree_exactly([[o.values[obs] for o in runs[(j, cond)] if o.ok] for j in range(n_points)],
                                    log_scale(obs), trimmed(cond.rig, obs))


def seed_correlation(keys, n_points: int, runs: dict) -> np.ndarray:
    """Correlation across conditions of the runs' deviations from their design point's mean, pooled over the
    design points, pairing runs by seed (every condition and point has the same seeds): how much an emulator's
    error at one condition goes with its error at another. Complete seeds only, so the matrix is a correlation
    matrix (positive semi-definite); the identity when fewer than three seeds pair up. Conditions whose seeds
    agree exactly (or ran one seed a point) keep identity rows: their deviations are the engine's rounding
    (1e-10 of a 12-sphere roll distance), which normalised became correlations of 0.4-0.9 between exact rolls
    and made a base model's chi-square 16.5 where its emulators' own errors gave 3.3 (docs/diagnosis-rates.md "Runs where
    they can matter")."""
    seeded = [i for i, key in enumerate(keys)
              if any(len(runs[(j, key[0])]) > 1 for j in range(n_points)) and not runs_exact(runs, key, n_points)]
    if len(seeded) < len(keys):
        out = np.eye(len(keys))
        if len(seeded) > 1:
            out[np.ix_(seeded, seeded)] = seed_correlation([keys[i] for i in seeded], n_points, runs)
        return out
    deviations = []
    for j in range(n_points):
        by_seed = [{o.seed: o.values[obs] for o in runs[(j, cond)] if o.ok} for cond, obs in keys]
        seeds = sorted(set.intersection(*(set(d) for d in by_seed)))
        if len(seeds) < 2:
            continue
        block = np.array([[math.log(max(d[s], TINY)) if log_scale(obs) else d[s] for s in seeds]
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


def rig_emulators(plan: Plan, runner: Runner, model: ModelSpec, rig: str) -> RigEmulators:
    """The emulators of every condition of ``rig`` for ``model``. Seeds are added condition by condition, up to
    ``plan.max_repeats`` a point, until the emulated mean is three times as sure as the measurement (run sd /
    sqrt(repeats) <= measured se / 3) there; a condition whose runs are exact at the grid's corners keeps one
    seed at its other points (``_start``)."""
    key = bench_test(rig).diagnosed_parameter
    names, bounds = [key], [plan.base_bounds[key]]
    if model.effect is not None:
        names.append(model.strength_key)
        bounds.append(model.strength_bounds())
    design = design_grid(bounds, plan.per_axis if len(names) > 1 else 2 * plan.per_axis - 1,
                         strength_axis=1 if model.effect is not None else None)
    keys = plan.rig_keys(rig)
    conds = list(dict.fromkeys(c for c, _ in keys))
    fixed = model.fixed_values()
    params = [plan.base.with_values({**dict(zip(names, theta)), **fixed}) for theta in design]
    # Seeds condition by condition (a point's conditions are separate runs): on a 7-roll set one incline scatters
    # 14 % where the other six are exact, and seeding every condition alike gave load-dependent friction 8 copies
    # of each exact run (576 of its 1127 runs were copies beyond the first two, docs/diagnosis-rates.md "Seeds where they
    # are needed").
    runs, made, exact = _start(plan, runner, keys, conds, design, params)
    seeds = dict.fromkeys(conds, plan.repeats)
    target = dict.fromkeys(conds, plan.repeats)
    for c in conds:
        if c in exact:
            continue  # deterministic: more seeds teach nothing (more points may: points_limited)
        needed = repeats_needed(plan, [k for k in keys if k[0] == c], design, runs, seeds[c])
        target[c] = min(plan.max_repeats, max(target[c], needed))
    while any(seeds[c] < target[c] for c in conds):
        grow = {c: range(seeds[c], target[c]) for c in conds if seeds[c] < target[c]}
        for key, observations in _batch(plan, runner, grow, params).items():
            runs[key] = runs.get(key, []) + observations
        seeds.update({c: target[c] for c in grow})
        made += len(params) * sum(len(r) for r in grow.values())
        for c in conds:
            if c in exact:
                continue
            needed = repeats_needed(plan, [k for k in keys if k[0] == c], design, runs, seeds[c])
            target[c] = min(plan.max_repeats, max(target[c], needed))
    repeats = max(seeds.values())
    emulators = fit_emulators(plan, keys, names, bounds, design, runs)
    if points_limited(plan, keys, design, runs, emulators):
        coarse_points = len(design)
        design, runs = _refined(plan, runner, bounds, names, fixed, conds, design, runs)
        made += (len(design) - coarse_points) * len(conds)
        emulators = fit_emulators(plan, keys, names, bounds, design, runs)
    for key, row in zip(keys, seed_correlation(keys, len(design), runs)):
        emulators[key].correlation_ = dict(zip(keys, row))
    return RigEmulators(emulators, repeats, len(design), made)


def probe_points(design) -> list[int]:
    """The design points whose first seeds tell whether a condition's runs are deterministic: the grid's corners
    (the ends of a base model's line), where its parameters are furthest apart."""
    design = np.asarray(design, float)
    at_edge = np.isclose(design, design.min(axis=0)) | np.isclose(design, design.max(axis=0))
    return [int(j) for j in np.flatnonzero(at_edge.all(axis=1))]


def _start(plan: Plan, runner: Runner, keys, conds, design, params) -> tuple[dict, int, set]:
    """(runs, run specs asked for, the conditions kept at one seed): every condition with ``plan.repeats`` seeds
    at every design point, except where its seeds at the probe points (the grid's corners) agree exactly: a deterministic condition (most
    12-sphere rolls, every glued slider) keeps one seed at the other points, since a copy of an exact run teaches
    nothing (on a 7-roll set, 16 of a candidate's 65 runs at each exact incline were such copies). The copies
    left at the corners are what tells the emulator the runs are exact. A condition that scatters gets the same
    seeds as ever, in a second batch. Not caught: a condition exact at every corner but scattering between them
    (it keeps one seed there); how often that happens was not measured."""
    probes = probe_points(design)
    cells = [(j, cond, range(plan.repeats if j in probes else 1)) for j in range(len(design)) for cond in conds]
    runs = _batch_cells(plan, runner, cells, params)
    made = sum(len(r) for _, _, r in cells)
    # With one seed a point no pair can agree: every condition counts as scattering and nothing is topped up.
    scattering = [c for c in conds if not all(runs_exact(runs, key, len(design)) for key in keys if key[0] == c)]
    top_up = [(j, c, range(1, plan.repeats)) for j in range(len(design)) if j not in probes for c in scattering]
    if plan.repeats > 1 and top_up:
        for key, observations in _batch_cells(plan, runner, top_up, params).items():
            runs[key] = runs[key] + observations
        made += sum(len(r) for _, _, r in top_up)
    return runs, made, set(conds) - set(scattering)


def read_emulators(model: ModelSpec, true_means: dict) -> dict:
    """A measurement effect's emulators of one rig: each observable it reads, the base model's emulator
    (``true_means``: {key: emulator}) composed with its reading (mean_emulator.ReadingEmulator); the others, the
    base model's as they are (its strength does not enter)."""
    effect = REGISTRY.get(model.effect)
    out = {}
    for key, emu in true_means.items():
        if effect.affine_reading(key[1], 0.0) is None:
            out[key] = emu
        else:
            out[key] = ReadingEmulator(emu, model.strength_key, model.strength_bounds(),
                                       lambda strength, obs=key[1]: effect.affine_reading(obs, strength))
    return out


def _batch(plan: Plan, runner: Runner, seeds: dict, params) -> dict:
    """{(design index, condition): [observation, ...]}: every design point x condition x its seeds (``seeds``:
    {condition: range of seeds}) as one batch."""
    return _batch_cells(plan, runner, [(j, cond, seeds[cond]) for j in range(len(params)) for cond in seeds], params)


def _batch_cells(plan: Plan, runner: Runner, cells, params) -> dict:
    """{(design index, condition): [observation, ...]} for ``cells`` [(design index, condition, range of seeds)]
    as one batch (one rig's conditions)."""
    specs = [RunSpec.of(model_rig(cond, params[j], plan.setup_overrides), params[j], seed, point=i)
             for i, (j, cond, seeds) in enumerate(cells)
             for seed in seeds]
    done = runner.run(specs, label=f"diagnose {specs[0].rig} emulator runs")
    return {(j, cond): done.at(i) for i, (j, cond, _) in enumerate(cells)}


def fit_emulators(plan: Plan, keys, names, bounds, design, runs) -> dict:
    """{key: ConditionEmulator} of one rig's conditions from the runs at ``design``."""
    out = {}
    for key in keys:
        cond, obs = key
        groups = [np.array([o.values[obs] for o in runs[(j, cond)] if o.ok]) for j in range(len(design))]
        if sum(len(g) for g in groups) < 3:
            raise CalibrationFailure(f"diagnose: too few successful runs to emulate {cond.label()}")
        out[key] = ConditionEmulator(names, bounds, log_scale(obs), plan.seed, common_seeds=True,
                                     trimmed=trimmed(cond.rig, obs)).fit(design, groups)
    return out


def points_limited(plan: Plan, keys, design, runs, emulators) -> bool:
    """Whether more design points, not more seeds, would make these emulators surer: the seeds agree exactly
    at every condition (a glued slider, a one-sphere bean), or at some condition they agree exactly and the
    emulator misses its own design points by more than a third of the measured se there (the accuracy the
    seeds are chosen for). A 12-sphere bean's roll is deterministic at most conditions, and on a 4 x 4 grid
    the viscous-rolling-resistance emulators missed their points by 8-13 % against a measured 1-2 %: the
    roll case came out `ambiguous` in 8 of 10 labs."""
    exact = [runs_exact(runs, key, len(design)) for key in keys]
    if all(exact):
        return True
    return any(is_exact and emulators[key].misfit_var_ > (plan.measured[key][1] / 3) ** 2
               for key, is_exact in zip(keys, exact))


def _refined(plan: Plan, runner: Runner, bounds, names, fixed, conds, design, runs):
    """For deterministic runs: the grid refined to 2 per_axis - 1 points a side (the coarse points are among
    them and keep their seeds, which tell the emulator the runs are exact), one seed at each new point. On a
    4 x 4 grid the strength axis has 4 levels, too few for a sharply curved effect (load-dependent friction
    failed its own fit in 2 of 10 virtual labs); 7 x 7 costs 33 more runs a condition. The base model's line
    gets a point between each two of its own: on its line the 12-sphere roll emulators missed their exact
    points by 10 % against measured means known to 1-2 %."""
    fine = (design_grid(bounds, 2 * plan.per_axis - 1, strength_axis=1) if len(names) > 1
            else design_grid(bounds, 2 * len(design) - 1))
    params = [plan.base.with_values({**dict(zip(names, theta)), **fixed}) for theta in fine]
    fresh = _batch(plan, runner, dict.fromkeys(conds, range(1)), params)
    merged = {}
    for j, theta in enumerate(fine):
        coarse = [i for i, c in enumerate(design) if np.allclose(c, theta, rtol=1e-9, atol=1e-12)]
        for cond in conds:
            merged[(j, cond)] = runs[(coarse[0], cond)] if coarse else fresh[(j, cond)]
    return fine, merged


def repeats_needed(plan: Plan, keys, design, runs, repeats) -> int:
    """Seeds a point needs so that run sd / sqrt(seeds) <= measured se / 3 at every condition (on the
    emulator's scale); the measured se of a single replicate is unknown, so such a condition asks nothing."""
    needed = repeats
    for cond, obs in keys:
        groups = [[o.values[obs] for o in runs[(j, cond)] if o.ok] for j in range(len(design))]
        sd, _ = pooled_run_scatter(groups, log_scale(obs), trimmed(cond.rig, obs))
        _, se = plan.measured[(cond, obs)]
        if sd and se > 0:
            needed = max(needed, math.ceil((3 * sd / se) ** 2))
    return needed


def planned_seconds(plan: Plan, runner: Runner, candidates: list, workers: int | None = None,
                    acting: dict | None = None) -> tuple[float, float]:
    """(wall seconds at the first seeds, at most) for the runs ``Plan.planned_runs`` counts, on ``workers``
    processes (default the Runner's local workers), from one run of each measured condition at the base
    parameters (made now, or its time as recorded in the cache when it was made) -- an estimate before any
    emulator run; cached runs cost nothing, so a rerun takes less. ``acting``: as in Plan.planned_by_rig."""
    pilot = simulate_conditions(plan.meas.conditions(), plan.base, runner.quiet(), repeats=1,
                                setup_overrides=plan.setup_overrides)
    per_run = {}
    for rig in plan.rigs:
        times = [o.metadata.get("wall_s", 0.0) for c, obs in pilot.items() if c.rig == rig for o in obs]
        per_run[rig] = float(np.median(times)) if times else 0.0
    workers = workers or runner.jobs or os.cpu_count() or 1
    first, most = plan.planned_by_rig(candidates, acting)
    return (sum(first[r] * per_run[r] for r in plan.rigs) / workers,
            sum(most[r] * per_run[r] for r in plan.rigs) / workers)
