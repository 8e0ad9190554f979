"""Statistical check of `diagnose` on virtual-lab data: rates over many seeded trials.

Cases (one-sphere bean, as in tests/test_diagnose.py, so a trial takes ~30-60 s): hidden
velocity_dependent_restitution (k = 0.25, drops 100-700 mm), hidden viscous_rolling_resistance (beta = 1/s,
releases 25-100 mm and inclines 15-45 deg), no effect, and air drag at its physical size (cd = 0.47). For each
case and trial (lab seed = trial): the verdict, whether the right effect ranks first, and the held-out error
reduction of the best candidate. Usage: python -m bench.bench_diagnose TRIALS [CASE ...]
"""
import json
import statistics
import sys
import tempfile
import time

from tests.helpers import BASE, DROPS, ROLLS  # noqa: E402  (same set-up as the tests)
from tests.helpers import diagnose_one_sphere as _diagnose, one_sphere_lab as _lab  # noqa: E402


CASES = {
    "velocity_dependent_restitution": (BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25}), DROPS, 10),
    "viscous_rolling_resistance": (BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0}), ROLLS, 5),
    "none": (BASE, DROPS, 10),
    "air_drag_physical": (BASE.with_values({"effects.air_drag.cd": 0.47}), DROPS, 10),
}

trials = int(sys.argv[1]) if len(sys.argv) > 1 else 5
cases = sys.argv[2:] or list(CASES)
cache = tempfile.mkdtemp(prefix="bench-diagnose-")
summary = {}
for case in cases:
    truth, conditions, repeats = CASES[case]
    rows = []
    for trial in range(trials):
        start = time.perf_counter()
        result = _diagnose(_lab(truth, conditions, repeats, 1000 + trial, cache), cache)
        top = result.ranking[0]
        rows.append({"trial": trial, "verdict": result.verdict, "best": result.best, "first": top.effect,
                     "reduction": top.reduction, "wall_s": time.perf_counter() - start,
                     "max_wrong_reduction": max((r.reduction for r in result.ranking if r.effect != case),
                                                default=0.0)})
        print(case, rows[-1], flush=True)
    expected = "none" if case in ("none", "air_drag_physical") else "effect"
    summary[case] = {
        "trials": trials,
        "verdict_rate": sum(r["verdict"] == expected for r in rows) / trials,
        "right_first_rate": (sum(r["first"] == case for r in rows) / trials) if expected == "effect" else None,
        "median_reduction": statistics.median(r["reduction"] for r in rows),
        "median_max_wrong_reduction": statistics.median(r["max_wrong_reduction"] for r in rows),
        "median_wall_s": statistics.median(r["wall_s"] for r in rows),
    }
print(json.dumps(summary, indent=2))
