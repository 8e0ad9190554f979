"""Simulate measured conditions with given parameters, through the sweep runner."""
from __future__ import annotations

from beans import ContactParams
from calibration.measurements import Condition, build_rig
from calibration.sweep import RunCache, RunSpec, _loaded_modules, run_sweep


def simulate_conditions(conditions: list[Condition], params: ContactParams, *, repeats: int, cache: RunCache,
                        jobs=None, scheduler=None, first_seed: int = 0, setup_overrides: dict | None = None,
                        progress: bool = False) -> dict:
    """{condition: [observation dict, ...]} with ``repeats`` seeds per condition (one sweep per rig)."""
    out: dict = {}
    by_rig: dict[str, list[Condition]] = {}
    for cond in conditions:
        by_rig.setdefault(cond.rig, []).append(cond)
    for rig_name, conds in by_rig.items():
        specs = []
        for i, cond in enumerate(conds):
            rig = build_rig(cond, setup_overrides)
            for r in range(repeats):
                specs.append(RunSpec(rig=rig_name, setup=rig.setup(), params=params.as_dict(), seed=first_seed + r,
                                     point=i, effect_modules=tuple(_loaded_modules())))
        result = run_sweep(specs, cache=cache, jobs=jobs, scheduler=scheduler, progress=progress)
        for i, cond in enumerate(conds):
            out[cond] = [o for s, o in zip(specs, result.observations) if s.point == i]
    return out
