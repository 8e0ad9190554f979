"""Benchmark: do heaps with the same fill seed correlate across a real design step? (common random numbers)

Two parameter points one steepest-ascent step apart (the paper's steps 4 and 5: +0.03 restitution, +0.05 static,
+0.01 rolling friction), the same seeds at both. If the same seed's heaps correlate, differences between design
points are sharper with common seeds than with independent ones by a factor sqrt(1 - r) in sd. Prints the
paired differences, their sd, the heap sd at each point and the correlation; writes every run to --out as it lands.

Usage: python -m bench.bench_repose_crn [--n 1000] [--seeds 6] [--jobs 2] [--out FILE.json]
"""
import argparse
import json

import numpy as np
from joblib import Parallel, delayed

STEEL = {"bean_steel.restitution": "0.4826", "bean_steel.static_friction": "0.4490",
         "bean_steel.rolling_friction": "0.0715"}
POINTS = {"step 4": (0.43, 0.45, 0.095), "step 5": (0.46, 0.50, 0.105)}
KEYS = ("bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction")


def one(name, point, n, seed):
    from calibration.data.setups import build
    rig, params = build("repose", {**STEEL, "n_seeds": str(n), **{k: str(v) for k, v in zip(KEYS, point)}})
    obs = rig.run(params, seed=seed)
    return {"point": name, "seed": seed, "ok": obs.ok, "reason": obs.reason, "angle": obs.values.get("repose_deg"),
            "wall_s": obs.metadata.get("wall_s")}


ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=1000)
ap.add_argument("--seeds", type=int, default=6)
ap.add_argument("--jobs", type=int, default=2)
ap.add_argument("--out")
args = ap.parse_args()
tasks = [(name, p, args.n, s) for s in range(args.seeds) for name, p in POINTS.items()]
rows = []
for r in Parallel(n_jobs=args.jobs, return_as="generator")(delayed(one)(*t) for t in tasks):
    rows.append(r)
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(rows, fh, indent=1)
by = {(r["point"], r["seed"]): r["angle"] for r in rows if r["ok"]}
seeds = [s for s in range(args.seeds) if ("step 4", s) in by and ("step 5", s) in by]
a = np.array([by[("step 4", s)] for s in seeds])
b = np.array([by[("step 5", s)] for s in seeds])
d = b - a
print(f"{args.n} beans, seeds {seeds}")
print("step 4:", np.round(a, 2).tolist(), "\nstep 5:", np.round(b, 2).tolist())
print(f"paired difference {d.mean():+.2f} +- {d.std(ddof=1) / np.sqrt(len(d)):.2f} deg (sd {d.std(ddof=1):.2f}); heap sd "
      f"{a.std(ddof=1):.2f} / {b.std(ddof=1):.2f}; correlation {np.corrcoef(a, b)[0, 1]:+.2f}; "
      f"sd of a difference with independent seeds would be {np.sqrt(a.var(ddof=1) + b.var(ddof=1)):.2f}")
