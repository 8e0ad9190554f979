"""What several readings together would pin: a linear projection from bench_heap_information's factorial.

Reads the JSON of ``python -m bench.bench_heap_information --out FILE.json`` and, for sets of readings, adds up
their Fisher information per run, F = sum over readings of g g^T / sd^2 (g: the reading's change across the box
for each parameter, its main effects; sd: its run sd, both on the scale the statistics use), and reports the
95 % width each parameter would be known to after N runs of the set, 2 x 1.96 sqrt((F^-1)_ii / N), as a share of
its box. A set whose F is singular (one reading: one combination) pins no single parameter: "not identifiable".
Assumes the readings' run-to-run errors independent; their residual correlations are printed beside (from the
factorial's few degrees of freedom) because correlated readings carry less than this says.

Usage: python -m bench.information_projection FILE.json [--runs 4 10 27]
"""
import argparse
import json

import numpy as np

from calibration.bean_bean.problem import FACTORS
from calibration.stats.rules import Z_95

SETS = {
    "the angle alone": [("repose", "repose_deg")],
    "the angle + the bulk density": [("repose", "repose_deg"), ("repose", "bulk_density_kg_m3")],
    "every heap reading (angle, bulk density, lift 90 %, height)": [
        ("repose", "repose_deg"), ("repose", "bulk_density_kg_m3"), ("repose", "lift_90_out_mm"),
        ("repose", "heap_height_mm")],
    "the silo alone (flow rate, retained, bulk density)": [
        ("hopper", "flow_rate_g_s"), ("hopper", "beans_retained"), ("hopper", "bulk_density_kg_m3")],
    "every heap reading + the silo's": [
        ("repose", "repose_deg"), ("repose", "bulk_density_kg_m3"), ("repose", "lift_90_out_mm"),
        ("repose", "heap_height_mm"), ("hopper", "flow_rate_g_s"), ("hopper", "beans_retained")],
}


def projection(tests: dict, readings, runs: int):
    have = [(r, o) for r, o in readings if r in tests and o in tests[r]["table"]]
    if len(have) < len(readings):
        return None
    F = np.zeros((3, 3))
    for rig, obs in have:
        e = tests[rig]["table"][obs]
        g = np.array([e["effects"][k]["effect"] for k in FACTORS])
        if e["sd"] > 0:
            F += np.outer(g, g) / e["sd"] ** 2
    if np.linalg.matrix_rank(F, tol=1e-9 * max(np.abs(F).max(), 1e-300)) < 3:
        return "not identifiable"
    return 2 * Z_95 * np.sqrt(np.diag(np.linalg.inv(F)) / runs)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("file")
    parser.add_argument("--runs", type=int, nargs="+", default=[4, 10, 27])
    args = parser.parse_args()
    tests = json.load(open(args.file))["tests"]
    print("| readings | runs | " + " | ".join(k.split(".")[1].replace("_", " ") for k in FACTORS) + " |")
    print("| --- | ---: | " + " | ".join("---:" for _ in FACTORS) + " |")
    for name, readings in SETS.items():
        for n in args.runs:
            w = projection(tests, readings, n)
            if w is None:
                break
            cells = ["not identifiable"] * 3 if isinstance(w, str) else [f"{100 * x:.0f} %" for x in w]
            print(f"| {name} | {n} | " + " | ".join(cells) + " |")
    heap = tests.get("repose")
    if heap:
        names = ["repose_deg", "bulk_density_kg_m3", "lift_90_out_mm", "heap_height_mm"]
        coded = np.array(json.load(open(args.file))["coded"])
        ok = [r for r in heap["runs"] if r["ok"]]
        X = np.column_stack([np.ones(len(ok)), coded[[r["point"] for r in ok]]])
        res = []
        for o in names:
            y = np.array([r["values"][o] for r in ok])
            y = y if not heap["table"][o]["log_scale"] else np.log(y)
            b, *_ = np.linalg.lstsq(X, y, rcond=None)
            res.append(y - X @ b)
        print("\nresidual correlations of the heap's readings (" + ", ".join(names) + "; "
              f"{len(ok) - X.shape[1]} dof):")
        print(np.round(np.corrcoef(res), 2))


if __name__ == "__main__":
    main()
