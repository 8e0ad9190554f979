"""What one run of each bean-bean bench test says about each bean-bean parameter: measured, not assumed.

From bench/bench_heap_information.py and bench/bench_bed_scatter.py (2026-12-17/18; BENCHMARKS.md, "What each
bean-bean observable says"): the default 12-sphere bean at full scale (1000-bean heaps, the bench's protocol),
the calibrated bean-steel values, a 2^3 factorial over the paper's ascent box (two corners, low static and high
rolling friction, are not representable in PyBullet with that steel) and two centre runs. For each (rig,
observable): the runs that tell a tenth of a parameter's box apart at 95 %, 2 (10 x 1.96 x run sd / effect)^2,
where the effect across the box was resolved (more than 2 se); a parameter a measurement did not resolve is
absent. With 4 degrees of freedom behind each run sd these are good to a factor of ~2, enough to rank; the
silo's, from 6 discharges (2 degrees of freedom: two points unrepresentable, two jammed), to a factor of ~3.
Measurements are ranked by the CPU time that takes (runs x CPU_S_A_RUN), not by runs.

The waves' identifiability sentences read this to say which measurement would pin a parameter the others leave
free, and how many runs of it that takes.
"""
from __future__ import annotations

RUNS_FOR_A_TENTH = {
    # The heap's readings (the 2026-12-18 run). An earlier run of the same design and seeds (2026-12-17, on the
    # machine this one replaced) drew other heaps and needed 2-4x fewer; why the same seeds drew other heaps was
    # not checked (BENCHMARKS.md). These, the larger, are the ones kept.
    ("repose", "bulk_density_kg_m3"): {"bean_bean.restitution": 40, "bean_bean.static_friction": 31,
                                       "bean_bean.rolling_friction": 123},
    ("repose", "lift_90_out_mm"): {"bean_bean.static_friction": 23, "bean_bean.rolling_friction": 68},
    ("repose", "lift_half_out_mm"): {"bean_bean.static_friction": 39, "bean_bean.rolling_friction": 170},
    ("repose", "heap_height_mm"): {"bean_bean.static_friction": 70, "bean_bean.rolling_friction": 77},
    ("repose", "heap_radius_mm"): {"bean_bean.static_friction": 60},
    ("repose", "repose_upper_deg"): {"bean_bean.rolling_friction": 76},
    # The angle itself: rolling friction barely resolved in this run (2.3 se), none in the earlier one.
    ("repose", "repose_deg"): {"bean_bean.rolling_friction": 158},
    # The silo (rigs/hopper.py defaults: 1500 beans, a 36 mm orifice in a 90 mm flat-bottomed silo).
    ("hopper", "flow_rate_g_s"): {"bean_bean.static_friction": 177, "bean_bean.rolling_friction": 55},
    ("hopper", "discharge_time_s"): {"bean_bean.restitution": 26, "bean_bean.static_friction": 72},
    ("hopper", "beans_retained"): {"bean_bean.rolling_friction": 91},
    ("hopper", "bulk_density_kg_m3"): {"bean_bean.restitution": 85, "bean_bean.static_friction": 31},
    # The aimed bed drop (the factorial: 4 drops a point, 28 dof; bench_bed_scatter's 11 agrees).
    ("bed_drop", "rebound_mm"): {"bean_bean.restitution": 9},
}
# CPU seconds of one run on one core (medians of the same benchmarks): a heap, a silo discharge, a bed drop.
# The heap's is a quiet core's (BENCHMARKS.md); on the shared machine of the 2026-12-18 run a heap took 813 s and a
# discharge 660 s, so a discharge is taken to cost about 0.8 heaps.
CPU_S_A_RUN = {"repose": 360, "hopper": 290, "bed_drop": 2}

DESCRIBED = {
    ("repose", "bulk_density_kg_m3"): "the poured bulk density in the tube before the lift (the same heap runs)",
    ("repose", "lift_90_out_mm"): "the lift at which 90 % of the beans are out of the tube (a video of the same runs)",
    ("repose", "lift_half_out_mm"): "the lift at which half of the beans are out of the tube",
    ("repose", "heap_height_mm"): "the heap's height (a ruler on the same heaps)",
    ("repose", "heap_radius_mm"): "the heap's base radius (a ruler on the same heaps)",
    ("repose", "repose_upper_deg"): "the angle of the heap's upper half (the same photos)",
    ("repose", "repose_deg"): "the angle of repose itself (more heaps)",
    ("hopper", "flow_rate_g_s"): "the silo's mass flow rate (rig hopper)",
    ("hopper", "discharge_time_s"): "the silo's discharge time (rig hopper)",
    ("hopper", "beans_retained"): "the beans left on the silo's flat bottom (rig hopper)",
    ("hopper", "bulk_density_kg_m3"): "the bulk density poured into the silo (rig hopper)",
    ("bed_drop", "rebound_mm"): "an aimed drop on a bean bed (rig bed_drop)",
}


def best_measurements(parameter: str, used: set = frozenset(), k: int = 2) -> list[tuple[str, str, int]]:
    """The ``k`` measurements that pin ``parameter`` to a tenth of its box in the least CPU time, as (rig,
    observable, runs), leaving out the (rig, observable) pairs in ``used``."""
    found = [(rig, obs, runs[parameter]) for (rig, obs), runs in RUNS_FOR_A_TENTH.items()
             if parameter in runs and (rig, obs) not in used]
    return sorted(found, key=lambda f: f[2] * CPU_S_A_RUN[f[0]])[:k]


def measurement_advice(parameter: str, used: set = frozenset()) -> str:
    """'e.g. X (N runs pin a tenth of its box), or Y (M runs)' for a free parameter, measured (this module)."""
    best = best_measurements(parameter, used)
    if not best:
        return "no measured test of this package pins it (BENCHMARKS.md)"
    def cpu(rig, runs):
        minutes = runs * CPU_S_A_RUN[rig] / 60
        return f"~{minutes:.0f} CPU-min" if minutes >= 1 else "under a CPU-min"
    parts = [f"{DESCRIBED[(rig, obs)]}: ~{runs} runs ({cpu(rig, runs)}) pin a tenth of its box were the others known"
             for rig, obs, runs in best]
    return "e.g. " + "; or ".join(parts)
