"""Simulate measured conditions with given parameters, through the runner."""
from __future__ import annotations

from beans import ContactParams
from calibration.diagnosis.measurements import Condition, build_rig
from calibration.runner import Runner, RunSpec
from rigs import Observation


def simulate_conditions(conditions: list[Condition], params: ContactParams, runner: Runner, *, repeats: int,
                        first_seed: int = 0, setup_overrides: dict | None = None) -> dict[Condition, list[Observation]]:
    """{condition: [observation, ...]} with ``repeats`` seeds per condition (one batch per rig)."""
    out: dict = {}
    by_rig: dict[str, list[Condition]] = {}
    for cond in conditions:
        by_rig.setdefault(cond.rig, []).append(cond)
    for rig_name, conds in by_rig.items():
        specs = [RunSpec.of(build_rig(cond, setup_overrides), params, first_seed + r, point=i)
                 for i, cond in enumerate(conds) for r in range(repeats)]
        runs = runner.run(specs, label=f"{rig_name} conditions")
        for i, cond in enumerate(conds):
            out[cond] = runs.at(i)
    return out
