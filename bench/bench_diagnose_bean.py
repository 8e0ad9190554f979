"""Rates of `diagnose` with the default 12-sphere bean over seeded virtual-lab trials (issue 13).

Each trial: the virtual lab (seed = trial) simulates bench data with a hidden effect (or none, or one outside the
catalogue) and its default noise, 10 replicates a condition; diagnose starts from the base parameters with every
catalogue effect as a candidate. The emulator runs are the same in every trial of a case (same base parameters,
design and seeds), so after the first trial a trial costs its lab runs and the fits.

Cases: vdr (velocity-dependent restitution k 0.25, drops 120-700 mm), none (drops), air_drag (cd 0.47, its
physical size, drops), offset (outside the catalogue: every measured rebound +8 mm, a reading offset), vrr
(viscous rolling resistance beta 1 /s, rolls at releases 25-100 mm and inclines 15-45 deg).

Usage: python bench/bench_diagnose_bean.py TRIALS CASE [CASE ...] [--cache DIR]; one JSON line a trial on stdout,
then a summary line per case.
"""
import argparse
import json
import time

import numpy as np

from beans import ContactPair, ContactParams
from calibration import Condition, MeasurementSet, Runner, diagnose, fake_lab

BASE = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.47, 0.45, 0.09))
DROPS = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (120, 250, 400, 550, 700)]
ROLLS = [Condition("roll", (("incline_deg", float(b)), ("release_mm", float(s))))
         for s, b in ((25, 30), (50, 30), (75, 30), (100, 30), (50, 15), (50, 45))]
CASES = {  # truth, conditions, offset added to measured rebounds (mm), the effect that should be named
    "vdr": (BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25}), DROPS, 0.0,
            "velocity_dependent_restitution"),
    "none": (BASE, DROPS, 0.0, None),
    "air_drag": (BASE.with_values({"effects.air_drag.cd": 0.47}), DROPS, 0.0, None),
    "offset": (BASE, DROPS, 8.0, None),
    "vrr": (BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0}), ROLLS, 0.0,
            "viscous_rolling_resistance"),
}


def trial(case: str, seed: int, runner: Runner) -> dict:
    truth, conditions, offset, _ = CASES[case]
    start = time.perf_counter()
    rows, failed = fake_lab(truth, conditions, runner, repeats=10, seed=seed)
    groups: dict = {}
    for r in rows:
        cond = Condition(r["rig"], tuple(sorted((k, v) for k, v in r.items()
                                                if k not in ("rig", "observable", "value", "replicate"))))
        value = r["value"] + (offset if r["observable"] == "rebound_mm" else 0.0)
        groups.setdefault((cond, r["observable"]), []).append(value)
    meas = MeasurementSet({k: np.array(v) for k, v in groups.items()}, f"virtual lab {case} {seed}")
    report = diagnose(meas, BASE, runner, repeats=2, per_axis=4)
    top = report.ranking[0]
    return {"case": case, "seed": seed, "verdict": report.verdict, "best": report.best, "top": top["effect"],
            "reduction": top["reduction"], "p_value": top["p_value"], "base_p": report.base["p_value"],
            "base_heldout": report.base["heldout_error"], "repeats_used": report.settings["repeats_used"],
            "lab_failed": failed, "wall_s": round(time.perf_counter() - start, 1)}


def summary(case: str, rows: list[dict]) -> dict:
    expected = CASES[case][3]
    n = len(rows)
    if expected:
        right = [r for r in rows if r["verdict"] == "effect" and r["best"] == expected]
        return {"case": case, "trials": n, "named_with_verdict_effect": len(right) / n,
                "median_reduction_when_named": float(np.median([r["reduction"] for r in right])) if right else None,
                "median_wall_s": float(np.median([r["wall_s"] for r in rows]))}
    return {"case": case, "trials": n, "none": sum(r["verdict"] == "none" for r in rows) / n,
            "confident_wrong_effect": sum(r["verdict"] == "effect" for r in rows) / n,
            "median_wall_s": float(np.median([r["wall_s"] for r in rows]))}


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("trials", type=int)
    parser.add_argument("cases", nargs="+", choices=sorted(CASES))
    parser.add_argument("--cache", default="/tmp/bench-diagnose-bean-cache")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    runner = Runner(args.cache, jobs=args.jobs, progress=False)
    for case in args.cases:
        rows = []
        for seed in range(1, args.trials + 1):
            rows.append(trial(case, seed, runner))
            print(json.dumps(rows[-1]), flush=True)
        print(json.dumps(summary(case, rows)), flush=True)
