"""The targets a waves calibration matches: the bench angle and any other bean-bean measurements, each with the
rig that simulates it and the runs a design point gets."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calibration.bean_bean.problem import OBSERVABLE
from calibration.bench_tests import bench_test, waves_rigs
from calibration.data.experiment import Experiment
from calibration.data.limits import MAX_RUNS_PER_POINT
from calibration.data.setups import build_rig
from calibration.errors import InputError
from calibration.stats.history_matching import Target
from calibration.stats.rules import summarize, trimmed_mean_and_se
from rigs import RIGS, Rig, log_scale, trimmed

# Runs a design point gets by default: each matched rig's ``waves_runs_per_point`` (calibration/bench_tests).


@dataclass(frozen=True)
class MatchedTest:
    """One bench measurement the waves match: the rig and observable that simulate it, and how it is emulated."""

    target: Target
    rig: Rig
    observable: str
    runs_per_point: int

    def to_dict(self) -> dict:
        t = self.target
        return {"name": t.name, "rig": self.rig.name, "observable": self.observable, "measured": t.value,
                "se": t.sd, "repeats": t.repeats, "log_scale": t.log, "trimmed_mean": t.trimmed,
                "runs_per_point": self.runs_per_point}


def matched_tests(experiment: Experiment, repose_overrides: dict, measurements=None,
                  runs_per_point: dict | None = None, bench_sd_deg: float | None = None,
                  bench_repeats: int = 10) -> list[MatchedTest]:
    """The targets of a calibration: the experiment's heap angle, or the heap rows of ``measurements`` in its
    place, then every other group of ``measurements`` (a rig whose beans touch beans: the others do not depend
    on the bean-bean parameters). The first is the primary target (the point is verified on it).

    measurements : a MeasurementSet (calibration.data.measurements) or None.
    """
    defaults = waves_rigs()
    per_point = {**defaults, **(runs_per_point or {})}
    unknown = sorted(set(per_point) - set(defaults))
    if unknown:
        raise InputError(f"runs per point: rig {unknown[0]!r} is not a bean-bean test the waves match; "
                         f"allowed: {', '.join(sorted(defaults))}")
    for rig_name, n in per_point.items():
        if not (isinstance(n, int) and 1 <= n <= MAX_RUNS_PER_POINT):
            raise InputError(f"runs per point for {rig_name} = {n!r}: must be an integer in 1-{MAX_RUNS_PER_POINT}")
    base_repose = {**experiment.repose_setup(), **repose_overrides}
    tests: list[MatchedTest] = []
    groups = dict(measurements.groups) if measurements is not None else {}
    for (cond, obs), values in groups.items():
        cls = RIGS[cond.rig]
        if cond.rig not in defaults:
            allowed = ", ".join(sorted(defaults))
            why = ("has no bean-bean contacts, so it cannot inform the bean-bean parameters" if not bench_test(cond.rig).bean_bean
                   else "is a bean-bean test the waves do not match (no waves_runs_per_point in its bench-test entry)")
            raise InputError(f"measurements: {cond.label()} ({obs}): rig {cond.rig!r} {why}; rigs the waves match: {allowed}")
        if obs not in cls.measured_observables():
            raise InputError(f"measurements: {cond.label()}: observable {obs!r} is not what the bench reads on rig "
                             f"{cond.rig!r} ({', '.join(cls.measured_observables())})")
        values = np.asarray(values, float)
        log = log_scale(obs)
        if log and not values.mean() > 0:
            raise InputError(f"measurements: {cond.label()} ({obs}): mean {values.mean():g}: must be > 0")
        try:
            rig = build_rig(cond.rig, {**(base_repose if cond.rig == "repose" else {}), **cond.as_dict()},
                            bean=experiment.bean)
        except ValueError as exc:
            raise InputError(f"measurements: {cond.label()}: {exc}") from None
        trim = trimmed(cond.rig, obs)   # runs that catch: the trimmed mean on both sides (the model's too)
        measured, se = trimmed_mean_and_se(values) if trim else (float(values.mean()), summarize(values).se)
        tests.append(MatchedTest(Target(f"{cond.label()}: {obs}", float(measured), se, len(values), log,
                                        trimmed=trim), rig, obs, per_point.get(cond.rig, 1)))
    if not any(t.rig.name == "repose" for t in tests):
        try:
            rig = build_rig("repose", base_repose, bean=experiment.bean)
        except ValueError as exc:
            raise InputError(f"{experiment.source}: [bench.repose]: {exc}") from None
        measured = experiment.bench_value(rig, OBSERVABLE)
        tests.insert(0, MatchedTest(Target(f"repose: {OBSERVABLE} (bench)", measured, bench_sd_deg, bench_repeats),
                                    rig, OBSERVABLE, per_point["repose"]))
    else:
        tests.sort(key=lambda t: t.rig.name != "repose")  # a heap first: the primary target
    return tests
