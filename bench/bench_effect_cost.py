"""What a physics effect costs on the many-bean rigs (issue 45 item 3): one silo discharge and one heap of the
default 12-sphere bean, plain and with each physics candidate, this checkout against a baseline checkout in the
same run (alternating subprocesses, medians over ``--repeats``), and whether every reading is the same to the
last bit (a speed-up of an effect's queries must not change a number).

Rigs, sized as a diagnosis and the waves' small preset run them: the silo of bench_diagnose_bean (100 beans, a
50 mm silo, a 35 mm orifice, tests.helpers.SILO_PARAMS) and a 100-bean heap (solver 20 iterations, as the waves'
small-heaps preset). Each effect at its strength parameter's default, as bench_rig_speed --effects, and the two
that act between beans (issue 45 item 2; measured in this checkout only where the baseline has no such effect).

    git worktree add /tmp/baseline <commit>
    python -m bench.bench_effect_cost --baseline /tmp/baseline [--repeats 3] [--record]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from bench.bench_rig_speed import EFFECTS as STEEL_EFFECTS

EFFECTS = {**STEEL_EFFECTS, "cohesion_between_beans": {"effects.cohesion_between_beans.strength": 0.5},
           "viscous_rolling_between_beans": {"effects.viscous_rolling_between_beans.beta_1_s": 1.0}}

HERE = Path(__file__).resolve().parents[1]

_CHILD = r"""
import json, sys, time
from beans.effects import REGISTRY
from rigs.hopper import HopperRig
from rigs.repose import ReposeRig
from tests.helpers import SILO_PARAMS as params
effects = {k: v for k, v in json.loads(sys.argv[1]).items() if k in REGISTRY.names()}   # a baseline's own
rigs = {"silo": HopperRig(n_seeds=100, silo_diameter_mm=50.0, orifice_diameter_mm=35.0),
        "heap": ReposeRig(n_seeds=100, solver_iterations=20)}
out = {}
for name, rig in rigs.items():
    for effect, values in [("", {})] + list(effects.items()):
        start = time.process_time()
        obs = rig.run(params.with_values(values), seed=1)
        out[f"{name} {effect}".strip()] = {"cpu_s": time.process_time() - start, "ok": obs.ok,
                                           "values": {k: repr(v) for k, v in obs.values.items()}}
print(json.dumps(out))
"""


def _measure(checkout: Path, effects: dict) -> dict:
    env = {**os.environ, "PYTHONPATH": str(checkout), "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(effects)], cwd=checkout, env=env,
                          check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, required=True, help="a checkout of the baseline commit")
    ap.add_argument("--repeats", type=int, default=3, help="alternating subprocess pairs")
    ap.add_argument("--record", action="store_true", help="append to bench/results/effect_cost.jsonl")
    args = ap.parse_args(argv)
    cpu = {"baseline": {}, "this": {}}
    readings = {}
    for _ in range(args.repeats):
        for name, checkout in (("baseline", args.baseline), ("this", HERE)):
            for run, r in _measure(checkout, EFFECTS).items():
                cpu[name].setdefault(run, []).append(r["cpu_s"])
                readings[(name, run)] = (r["ok"], r["values"])
    rows = {}
    print(f"{'run':<40} {'baseline s':>10} {'this s':>8} {'x plain (baseline)':>19} {'x plain (this)':>15}  same readings")
    for run in cpu["this"]:
        rig = run.split()[0]
        med = {k: statistics.median(cpu[k][run]) if run in cpu[k] else None for k in cpu}
        plain = {k: statistics.median(cpu[k][rig]) for k in cpu}
        same = readings[("baseline", run)] == readings[("this", run)] if ("baseline", run) in readings else None
        rows[run] = {"baseline_cpu_s": med["baseline"], "this_cpu_s": med["this"],
                     "x_plain_baseline": None if med["baseline"] is None else med["baseline"] / plain["baseline"],
                     "x_plain_this": med["this"] / plain["this"],
                     "readings_identical": same, "ok": readings[("this", run)][0]}
        o = rows[run]
        before = "-" if o["baseline_cpu_s"] is None else f"{o['baseline_cpu_s']:.1f}"
        before_x = "-" if o["x_plain_baseline"] is None else f"{o['x_plain_baseline']:.2f}x"
        print(f"{run:<40} {before:>10} {o['this_cpu_s']:>8.1f} {before_x:>19} {o['x_plain_this']:>14.2f}x  "
              f"{'-' if same is None else 'yes' if same else 'NO'}", flush=True)
    if args.record:
        from bench.results_log import append_result
        for run, o in rows.items():
            append_result("effect_cost", run, {"repeats": args.repeats, "baseline": str(args.baseline)}, o)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
