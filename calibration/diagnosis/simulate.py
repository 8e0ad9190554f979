"""Simulate measured conditions with given parameters, through the runner."""
from __future__ import annotations

from beans import ContactParams
from calibration.data.measurements import Condition
from calibration.run.runner import Runner, RunSpec
from rigs import Observation


def simulate_conditions(conditions: list[Condition], params: ContactParams, runner: Runner, *, repeats: int,
                        first_seed: int = 0, setup_overrides: dict | None = None,
                        seed_stride: int = 0) -> dict[Condition, list[Observation]]:
    """{condition: [observation, ...]} with ``repeats`` seeds per condition (one batch per rig).

    The seeds are first_seed, first_seed + 1, ... at every condition (common random numbers: differences between
    conditions are sharper) unless ``seed_stride`` > 0: then condition i (in the order given) takes
    first_seed + i + r * seed_stride for replicate r, every run its own seed, as independent bench replicates are.
    """
    out: dict = {}
    by_rig: dict[str, list[Condition]] = {}
    for cond in conditions:
        by_rig.setdefault(cond.rig, []).append(cond)
    for rig_name, conds in by_rig.items():
        index = {cond: conditions.index(cond) for cond in conds}
        specs = [RunSpec.of(cond.make_rig(setup_overrides), params,
                            first_seed + (index[cond] + r * seed_stride if seed_stride else r), point=i)
                 for i, cond in enumerate(conds) for r in range(repeats)]
        runs = runner.run(specs, label=f"{rig_name} conditions")
        for i, cond in enumerate(conds):
            out[cond] = runs.at(i)
    return out
