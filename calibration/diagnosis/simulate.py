"""Simulate measured conditions with given parameters, through the runner."""
from __future__ import annotations

from beans import ContactParams
from calibration.data.measurements import Condition
from calibration.data.seeds import model_seed
from calibration.run.runner import Runner, RunSpec
from rigs import Observation


def simulate_conditions(conditions: list[Condition], params: ContactParams, runner: Runner, *, repeats: int,
                        setup_overrides: dict | None = None, seed_of=None,
                        bench_setup: bool = False) -> dict[Condition, list[Observation]]:
    """{condition: [observation, ...]} with ``repeats`` seeds per condition (one batch per rig).

    A model's runs take each rig sped up for ``params`` where that reads the same (Rig.sped_up_for: a slide
    starts near its predicted onset); ``bench_setup`` keeps the bench's setup as given (a virtual lab).

    The seeds are a model's, ``model_seed(r)`` for replicate r at every condition (common random numbers:
    differences between conditions are sharper), unless ``seed_of(i, r)`` gives the seed of replicate r of
    condition i (in the order given): a virtual lab's, every run its own, as independent bench replicates are
    (calibration/data/seeds.py).
    """
    out: dict = {}
    by_rig: dict[str, list[Condition]] = {}
    for cond in conditions:
        by_rig.setdefault(cond.rig, []).append(cond)
    for rig_name, conds in by_rig.items():
        index = {cond: conditions.index(cond) for cond in conds}
        specs = [RunSpec.of(model_rig(cond, params, setup_overrides) if not bench_setup
                            else cond.make_rig(setup_overrides), params,
                            model_seed(r) if seed_of is None else seed_of(index[cond], r), point=i)
                 for i, cond in enumerate(conds) for r in range(repeats)]
        runs = runner.run(specs, label=f"{rig_name} conditions")
        for i, cond in enumerate(conds):
            out[cond] = runs.at(i)
    return out


def model_rig(cond: Condition, params: ContactParams, setup_overrides: dict | None = None):
    """The rig a model's run of ``cond`` at ``params`` uses: the condition's, sped up where that reads the same."""
    return cond.make_rig(setup_overrides).sped_up_for(params)
