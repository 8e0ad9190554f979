"""Simulate measured conditions with given parameters, through the runner."""
from __future__ import annotations

from beans import ContactParams
from calibration.data.measurements import Condition
from calibration.run.runner import Runner, RunSpec
from rigs import Observation


def simulate_conditions(conditions: list[Condition], params: ContactParams, runner: Runner, *, repeats: int,
                        first_seed: int = 0, setup_overrides: dict | None = None,
                        seed_stride: int = 0, bench_setup: bool = False) -> dict[Condition, list[Observation]]:
    """{condition: [observation, ...]} with ``repeats`` seeds per condition (one batch per rig).

    A model's runs take each rig sped up for ``params`` where that reads the same (Rig.sped_up_for: a slide
    starts near its predicted onset); ``bench_setup`` keeps the bench's setup as given (a virtual lab).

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
        specs = [RunSpec.of(model_rig(cond, params, setup_overrides) if not bench_setup
                            else cond.make_rig(setup_overrides), params,
                            first_seed + (index[cond] + r * seed_stride if seed_stride else r), point=i)
                 for i, cond in enumerate(conds) for r in range(repeats)]
        runs = runner.run(specs, label=f"{rig_name} conditions")
        for i, cond in enumerate(conds):
            out[cond] = runs.at(i)
    return out


def model_rig(cond: Condition, params: ContactParams, setup_overrides: dict | None = None):
    """The rig a model's run of ``cond`` at ``params`` uses: the condition's, sped up where that reads the same."""
    return cond.make_rig(setup_overrides).sped_up_for(params)
