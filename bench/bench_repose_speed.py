"""Benchmark: repose-rig speed-ups and their effect on the angle, seed by seed.

Each configuration (a set of setup overrides) runs the same seeds; the table gives the mean image angle and
particle angle with their standard errors, the median wall time per run and its ratio to the first
configuration (the baseline), all measured in this run. Runs go to `--jobs` worker processes (each run is
single-threaded), so wall times include whatever the other worker costs the machine: compare ratios.

Usage: python -m bench.bench_repose_speed [--n 300] [--seeds 4] [--jobs 2] [--configs NAME ...]
"""
import argparse
import statistics

import numpy as np
from joblib import Parallel, delayed

CONFIGS = {
    # The defaults before this benchmark (dt 1 ms, contact breaking 1 mm, 50 solver iterations, fixed 1.5 D lift).
    "old defaults": {"contact_breaking_mm": "1.0", "solver_iterations": "50", "lift_until": "fixed"},
    "old, lift until clear": {"contact_breaking_mm": "1.0", "solver_iterations": "50"},
    "old, dt 0.5 ms": {"contact_breaking_mm": "1.0", "solver_iterations": "50", "lift_until": "fixed",
                       "time_step_s": "0.0005"},
    "old, dt 2 ms": {"contact_breaking_mm": "1.0", "solver_iterations": "50", "lift_until": "fixed",
                     "time_step_s": "0.002"},
    # The defaults of 2026-12-13: contact breaking 0.3 mm, 20 iterations, lift until the rim clears the heap
    # (the floor became a rigid body on 2026-12-14, so these rows now run on it).
    "new defaults": {"solver_iterations": "20"},
    "new, dt 0.5 ms": {"solver_iterations": "20", "time_step_s": "0.0005"},
    "new, dt 2 ms": {"solver_iterations": "20", "time_step_s": "0.002"},
    "new, dt 0.25 ms": {"solver_iterations": "20", "time_step_s": "0.00025"},
    "split impulse": {"solver_iterations": "20", "split_impulse": "true"},
    "split impulse, dt 0.5 ms": {"solver_iterations": "20", "split_impulse": "true", "time_step_s": "0.0005"},
    "split impulse, dt 0.25 ms": {"solver_iterations": "20", "split_impulse": "true", "time_step_s": "0.00025"},
    # The defaults since 2026-12-14: 50 iterations.
    "defaults": {},
    "defaults, dt 0.5 ms": {"time_step_s": "0.0005"},
    "defaults, dt 2 ms": {"time_step_s": "0.002"},
    # Fewer bean-steps (issue 15): end the fill once the column has stopped falling; pour the beans in by
    # deposition (a denser column); end the settle once the heap's shape holds. Measured 2026-12-16 against
    # "defaults" as they were then (random fill for 0.6 s): the row now called "fill before 2026-12-16". Since
    # then the defaults are a deposited fill until calm, and every row above without fill keys runs with them.
    "fill before 2026-12-16": {"fill_method": "random", "fill_until": "time"},
    "calm fill": {"fill_method": "random", "fill_until": "calm"},
    "deposit, calm fill, shape settle": {"fill_method": "deposit", "fill_until": "calm", "settle_until": "shape"},
    "calm fill, shape settle": {"fill_method": "random", "fill_until": "calm", "settle_until": "shape"},
    "100 iterations": {"solver_iterations": "100"},
    "residual 0": {"solver_iterations": "20", "solver_residual_threshold": "0"},
    "residual 0, 100 iterations": {"solver_residual_threshold": "0", "solver_iterations": "100"},
    "residual 0, dt 0.5 ms": {"solver_iterations": "20", "solver_residual_threshold": "0", "time_step_s": "0.0005"},
}
STEEL = {"bean_steel.restitution": "0.4826", "bean_steel.static_friction": "0.4490",
         "bean_steel.rolling_friction": "0.0715"}


def one(name, overrides, n, seed):
    from calibration.data.setups import build
    rig, params = build("repose", {**STEEL, "n_seeds": str(n), **overrides})
    obs = rig.run(params, seed=seed)
    phases = {k: v for k, v in obs.metadata.get("phases", {}).items()}
    extra = {k: obs.metadata[k] for k in ("fill_column_mm", "settle_trace") if k in obs.metadata}
    return (name, seed, obs.ok, obs.values, obs.metadata.get("wall_s"), obs.reason, obs.metadata.get("simulated_s"),
            phases, extra)


ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=300)
ap.add_argument("--seeds", type=int, default=4)
ap.add_argument("--first-seed", type=int, default=0)
ap.add_argument("--jobs", type=int, default=2)
ap.add_argument("--configs", nargs="*", default=list(CONFIGS))
ap.add_argument("--out", help="write every run (values, phases, wall and simulated s) to this JSON file")
args = ap.parse_args()
# Seed by seed, every configuration in turn: a run cut short still has the configurations paired.
tasks = [(c, CONFIGS[c], args.n, s) for s in range(args.first_seed, args.first_seed + args.seeds) for c in args.configs]
out = []
for r in Parallel(n_jobs=args.jobs, return_as="generator")(delayed(one)(*t) for t in tasks):
    out.append(r)
    if args.out:  # after every run: a benchmark cut short keeps what it measured
        import json
        with open(args.out, "w") as fh:
            json.dump([dict(zip(("config", "seed", "ok", "values", "wall_s", "reason", "simulated_s", "phases",
                                 "extra"), row)) for row in out], fh, indent=1)
base_wall = None
print(f"{args.n} beans, seeds {args.first_seed}..{args.first_seed + args.seeds - 1}, {args.jobs} jobs")
print(f"{'configuration':34} {'image deg':>14} {'particles deg':>14} {'sim s':>6} {'wall s':>7} {'ratio':>6} failed")
for c in args.configs:
    rows = [r for r in out if r[0] == c]
    ok = [r for r in rows if r[2]]
    img = np.array([r[3]["repose_deg"] for r in ok])
    par = np.array([r[3]["repose_particles_deg"] for r in ok])
    wall = statistics.median(r[4] for r in rows)
    sim = statistics.median(r[6] for r in ok) if ok else float("nan")
    base_wall = base_wall or wall
    se = lambda a: a.std(ddof=1) / np.sqrt(len(a)) if len(a) > 1 else float("nan")
    print(f"{c:34} {img.mean():6.2f} ± {se(img):4.2f}  {par.mean():6.2f} ± {se(par):4.2f} {sim:6.2f} {wall:7.1f} "
          f"{wall / base_wall:6.2f} {len(rows) - len(ok)}")
    for r in rows:
        if not r[2]:
            print(f"    seed {r[1]} failed: {r[5]}")
print("per seed (image deg):")
for c in args.configs:
    print(f"  {c:34} " + " ".join(f"{r[3].get('repose_deg', float('nan')):6.2f}" for r in out if r[0] == c))
