"""The virtual lab: synthetic bench measurements simulated with a hidden effect (or none) and bench-like noise.

Noise model (per replicate): the observables a rig declares log-scale (rigs.log_scale: rebound_mm,
roll_distance_mm, the heap's lengths, bulk density and lift heights) are multiplied by a log-normal factor
exp(N(0, s)) with s the log standard deviation, because their scatter grows with their size; angles
(slide_angle_deg, repose_deg, the heap's profile) get additive Gaussian noise of s degrees. Each replicate is a separate
simulated run (its own seed, hence its own release orientation) plus that noise: replicate r of condition i has
seed ``lab_seed(seed, i + r x (number of conditions))`` = 100000 + 1000 x seed + i + r x (number of conditions)
(calibration/data/seeds.py), so no two runs of a lab share a seed (until
2026-12-16 every condition reused the same seeds: the same ten orientations at every height made the lab's errors
common to all conditions, a fitted parameter absorbed them, and diagnose saw a chi-square far below its degrees
of freedom). The lab's seeds are disjoint from the seeds that compare and diagnose simulate with.
"""
from __future__ import annotations

import numpy as np

from beans import ContactParams
from calibration.bench_tests import default_lab_noise
from calibration.data.keyvalue import parse_pairs
from calibration.data.limits import MAX_LAB_RUNS, MAX_LAB_SEED
from calibration.data.measurements import MEASURED_OBSERVABLES, Condition, MeasurementSet
from calibration.data.seeds import lab_seed
from calibration.diagnosis.simulate import simulate_conditions
from calibration.errors import CalibrationFailure, InputError
from calibration.run.runner import Runner
from rigs import log_scale

DEFAULT_NOISE = default_lab_noise()   # each rig's in its bench-test entry (calibration/bench_tests)


def parse_noise(text: str | None) -> dict[str, float]:
    """``OBS=S,OBS=S`` over the defaults; errors name the entry."""
    def sd(raw: str) -> float:
        s = float(raw)
        if not 0 <= s <= 2:
            raise ValueError
        return s

    return {**DEFAULT_NOISE, **parse_pairs(text or None, what="--noise", keys=DEFAULT_NOISE, value=sd,
                                           value_text="a number in [0, 2]", form="OBS=S,...",
                                           example="rebound_mm=0.1,slide_angle_deg=0.5")}


def fake_lab(params: ContactParams, conditions: list[Condition], runner: Runner, *, repeats: int,
             noise: dict | None = None, seed: int = 0, setup_overrides=None) -> MeasurementSet:
    """The lab's measurements (no mention of the effect), as ``compare`` and ``diagnose`` take them; its
    ``failed_runs`` counts the runs that failed and were left out, ``rows()`` gives the tidy CSV rows.

    params : the truth, with the hidden effect in it (``effects.NAME.KEY``) or none.
    noise : per observable, as ``parse_noise`` gives it (default DEFAULT_NOISE).
    """
    if repeats < 1:
        raise InputError(f"repeats = {repeats}: must be >= 1")
    noise = DEFAULT_NOISE if noise is None else noise
    if repeats * len(conditions) > MAX_LAB_RUNS:
        raise InputError(f"repeats x conditions = {repeats * len(conditions)}: must be <= {MAX_LAB_RUNS} (each lab "
                         f"seed owns {MAX_LAB_RUNS} run seeds)")
    if not isinstance(seed, int) or not 0 <= seed <= MAX_LAB_SEED:
        raise InputError(f"seed = {seed!r}: a virtual lab's seed must be an integer in 0-{MAX_LAB_SEED}")
    n = len(conditions)
    simulated = simulate_conditions(conditions, params, runner, repeats=repeats, setup_overrides=setup_overrides,
                                    seed_of=lambda i, r: lab_seed(seed, i + r * n), bench_setup=True)
    rng = np.random.default_rng(seed)
    groups, failed = {}, 0
    for cond in conditions:
        failed += sum(not run.ok for run in simulated[cond])
        for obs_name in MEASURED_OBSERVABLES[cond.rig]:
            values = []
            for run in simulated[cond]:
                if not run.ok:
                    continue
                value = run.values[obs_name]
                s = noise[obs_name]
                value = value * float(np.exp(rng.normal(0, s))) if log_scale(obs_name) else value + float(rng.normal(0, s))
                values.append(round(value, 4))
            if values:
                groups[(cond, obs_name)] = np.asarray(values, float)
    if not groups:  # nothing to measure is a failed lab, not an empty file that looks like one
        reasons = sorted({run.reason for runs in simulated.values() for run in runs if not run.ok})
        raise CalibrationFailure(f"virtual lab: every one of its {failed} runs failed, so it measured nothing "
                                 f"({'; '.join(reasons)[:300]})")
    return MeasurementSet(groups, source=f"virtual lab (seed {seed})", failed_runs=failed)
