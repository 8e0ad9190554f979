"""Wall time of one warm run of each single-bean rig (drop, slide, roll), this checkout against a baseline
checkout, in the same run: alternating subprocesses, each making every rig's runs after one warm-up run (the
bean model is built once a process, as in a Runner's workers), medians over ``--repeats``. The readings of
both are compared too: a speed-up that changes a number must say by how much.

    git worktree add /tmp/baseline <commit>
    python -m bench.bench_rig_speed --baseline /tmp/baseline --repeats 5 [--effects]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

# The rigs as diagnose runs them on the default 12-sphere bean: a roll at the bench's 50 mm / 30 deg, a 400 mm
# drop, a slide started near its onset (SlideRig.sped_up_for).
_CHILD = r"""
import json, sys, time
from beans import ContactPair, ContactParams
from rigs.drop import DropRig
from rigs.roll import RollRig
from rigs.slide import SlideRig
params = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.47, 0.45, 0.09))
seeds = range(1, 1 + int(sys.argv[1]))
# With --effects, each rig also with every physics candidate at a setting a diagnosis's grid visits (its strength
# parameter's default): what a candidate's emulator run costs.
effects = json.loads(sys.argv[2])
out = {}
for rig in (RollRig(), DropRig(drop_height_mm=400.0), SlideRig().sped_up_for(params)):
    rig.run(params, seed=0)  # the bean model is built once a process
    for effect, values in [("", {})] + list(effects.items()):
        p = params.with_values(values)
        walls, readings = [], []
        for seed in seeds:
            start = time.perf_counter()
            obs = rig.run(p, seed=seed)
            walls.append(time.perf_counter() - start)
            readings.append(obs.values)
        out[f"{rig.name} {effect}".strip()] = {"wall_s": walls, "values": readings}
print(json.dumps(out))
"""

# The physics candidates at their strength parameter's default (beans/effects/catalogue.py), for --effects.
EFFECTS = {"viscous_rolling_resistance": {"effects.viscous_rolling_resistance.beta_1_s": 1.0},
           "cohesion": {"effects.cohesion.strength": 0.5},
           "load_dependent_friction": {"effects.load_dependent_friction.n": 0.1},
           "air_drag": {"effects.air_drag.cd": 0.47},
           "velocity_dependent_restitution": {"effects.velocity_dependent_restitution.k": 0.25}}


def _measure(checkout: Path, runs: int, effects: dict) -> dict:
    env = {**os.environ, "PYTHONPATH": str(checkout), "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", _CHILD, str(runs), json.dumps(effects)], cwd=checkout, env=env,
                          check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", type=Path, required=True, help="a checkout of the baseline commit")
    ap.add_argument("--repeats", type=int, default=5, help="alternating subprocess pairs")
    ap.add_argument("--runs", type=int, default=5, help="runs (seeds 1..N) of each rig a subprocess")
    ap.add_argument("--effects", action="store_true",
                    help="each rig also with every physics candidate (at its strength's default)")
    args = ap.parse_args(argv)
    effects = EFFECTS if args.effects else {}
    walls = {"baseline": {}, "this": {}}
    readings = {}
    for _ in range(args.repeats):
        for name, checkout in (("baseline", args.baseline), ("this", HERE)):
            result = _measure(checkout, args.runs, effects)
            for rig, r in result.items():
                walls[name].setdefault(rig, []).append(statistics.median(r["wall_s"]))
                readings[(name, rig)] = r["values"]
    print(f"{'rig':<40} {'baseline s/run':>15} {'this s/run':>11} {'speed-up':>9}  largest relative change of a reading")
    for rig in walls["this"]:
        base, this = statistics.median(walls["baseline"][rig]), statistics.median(walls["this"][rig])
        change = max(abs(t[k] - b[k]) / max(abs(b[k]), 1e-12)
                     for b, t in zip(readings[("baseline", rig)], readings[("this", rig)]) for k in b)
        print(f"{rig:<40} {base:>15.3f} {this:>11.3f} {base / this:>8.2f}x  {change:.2e}")


if __name__ == "__main__":
    main()
