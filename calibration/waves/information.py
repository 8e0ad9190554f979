"""Which measurement would pin a bean-bean parameter, and at what cost: read from each bench test's entry
(calibration/bench_tests: ``information``, what one run of each reading says about each bean-bean parameter,
measured, not assumed; ``cpu_s_a_run``). Measurements are ranked by the CPU time that takes (runs x CPU seconds
a run), not by runs.

The waves' identifiability sentences read this to say which measurement would pin a parameter the others leave
free, and how many runs of it that takes.
"""
from __future__ import annotations

from calibration.bench_tests import bench_test, informative_readings


def _cost_s(rig: str, runs: int) -> float:
    return runs * bench_test(rig).cpu_s_a_run


def best_measurements(parameter: str, used: set = frozenset(), k: int = 2) -> list[tuple[str, str, int]]:
    """The ``k`` measurements that pin ``parameter`` to a tenth of its box in the least CPU time, as (rig,
    observable, runs), leaving out the (rig, observable) pairs in ``used``."""
    found = [(rig, obs, info.runs_for_a_tenth[parameter]) for (rig, obs), info in informative_readings().items()
             if parameter in info.runs_for_a_tenth and (rig, obs) not in used]
    return sorted(found, key=lambda f: _cost_s(f[0], f[2]))[:k]


def measurement_advice(parameter: str, used: set = frozenset()) -> str:
    """'e.g. X (N runs pin a tenth of its box), or Y (M runs)' for a free parameter, measured (this module)."""
    best = best_measurements(parameter, used)
    if not best:
        return "no measured test of this package pins it (docs/bean-bean-information.md)"

    def cpu(rig, runs):
        minutes = _cost_s(rig, runs) / 60
        return f"~{minutes:.0f} CPU-min" if minutes >= 1 else "under a CPU-min"
    parts = [f"{bench_test(rig).information[obs].described}: ~{runs} runs ({cpu(rig, runs)}) pin a tenth of its box were the others known"
             for rig, obs, runs in best]
    return "e.g. " + "; or ".join(parts)
