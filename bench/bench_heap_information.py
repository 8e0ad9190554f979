"""How much each bean-bean observable says about each bean-bean parameter, per CPU-minute (issue 28, items 1 and 4).

Design: a 2^3 factorial over the paper's ascent box (restitution 0.34-0.52, static friction 0.30-0.60, rolling
friction 0.065-0.125) plus ``--centre`` replicates at its centre; one full-scale heap (the bench's 1000 beans and
protocol, the paper preset) at each, seeds 8000 + i; ``--hopper-runs`` silo discharges (rigs/hopper.py), ``--bed-drops``
bed drops and ``--bed-slides`` sled runs (the bean-bean bench tests of rigs/bed.py) at each point, default setups.

Per observable, on the scale every statistic uses (rigs.log_scale: log for lengths, density and lift heights):
- run sd: pooled from the residuals of a main-effects model over all runs (the centre replicates carry it where
  the factorial alone would leave 4 dof);
- the response across the box for each parameter: its main effect (mean at the box's high side minus its low
  side, the linear part of an emulated mean), with its standard error;
- CPU seconds per run (the median of the runs' own wall times, each on one core);
- information per CPU-minute: (|effect| / sd)^2 / (CPU minutes a run), and the runs that would tell the box's
  low and high side of that parameter apart at 95 % (z 1.96 on a difference of two means: 2 (1.96 sd / effect)^2
  a side) and pin it to a tenth of the box (10x that effect's resolution: 2 (19.6 sd / effect)^2).

An effect whose |effect| / se is below 2 is reported as "not resolved" (the runs cannot tell it from zero).

Usage: python -m bench.bench_heap_information [--jobs 2] [--centre 4] [--hopper-runs 1] [--bed-drops 6] [--bed-slides 2]
                                              [--cache DIR] [--out FILE.json] [--tests hopper,repose]
"""
import argparse
import itertools
import time

import numpy as np

from beans import ContactPair, ContactParams
from beans.atomic import write_atomically
from calibration.bean_bean.problem import FACTORS
from calibration.data.jsonio import dumps
from calibration.data.setups import build_rig
from calibration.run.runner import Runner, RunSpec
from calibration.stats.rules import Z_95
from calibration.waves.calibrate import ascent_box
from rigs import RIGS, log_scale

STEEL = ContactPair(0.4826, 0.449, 0.0715)    # the bean-steel calibration (docs/bean-bean-information.md)
SEED0 = 8000

parser = argparse.ArgumentParser()
parser.add_argument("--jobs", type=int, default=2)
parser.add_argument("--centre", type=int, default=4, help="centre replicates (heaps)")
parser.add_argument("--bed-drops", type=int, default=6, help="bed drops a point")
parser.add_argument("--bed-slides", type=int, default=2, help="sled runs a point")
parser.add_argument("--beans", type=int, default=1000, help="beans a heap (1000: the bench's)")
parser.add_argument("--hopper-runs", type=int, default=1, help="silo discharges a point (rigs/hopper.py defaults)")
parser.add_argument("--cache", default="/work/runs/heap-information-cache")
parser.add_argument("--out", default=None, help="JSON of every run's values and the table")
parser.add_argument("--tests", default="hopper,bed_drop,repose,bed_slide",
                    help="which tests, in this order (comma-separated: repose, hopper, bed_drop, bed_slide)")
args = parser.parse_args()

box = ascent_box()
coded = np.array(list(itertools.product((-1.0, 1.0), repeat=3)) + [[0.0, 0.0, 0.0]] * args.centre)
points = box.mean(axis=1) + coded * (box[:, 1] - box[:, 0]) / 2
base = ContactParams(ContactPair(0.5, 0.5, 0.05), STEEL)
runner = Runner(args.cache, jobs=args.jobs)
out = {"box": box.tolist(), "coded": coded.tolist(), "points": points.tolist(), "steel": [STEEL.restitution, STEEL.static_friction, STEEL.rolling_friction],
       "tests": {}}


def run_test(rig, repeats_a_point, label):
    specs = [RunSpec.of(rig, base.with_values(dict(zip(FACTORS, map(float, p)))), SEED0 + 100 * i + r, point=i)
             for i, p in enumerate(points) for r in range(repeats_a_point)]
    t = time.perf_counter()
    runs = runner.run(specs, label=label)
    wall = time.perf_counter() - t
    rows = []
    for spec, obs in zip(specs, runs.observations):
        cpu = obs.metadata.get("wall_s")   # the run's own wall time in its worker (one core)
        rows.append({"point": spec.point, "seed": spec.seed, "ok": obs.ok, "reason": obs.reason,
                     "values": obs.values if obs.ok else None, "cpu_s": cpu})
    return {"rig": rig.name, "setup": rig.setup(), "repeats_a_point": repeats_a_point, "wall_s": wall, "runs": rows}


def analyse(test):
    ok = [r for r in test["runs"] if r["ok"]]
    X = np.column_stack([np.ones(len(ok)), coded[[r["point"] for r in ok]]])
    cpu = float(np.median([r["cpu_s"] for r in ok if r["cpu_s"]] or [float("nan")]))
    table = {}
    for obs in RIGS[test["rig"]].observables:
        y = np.array([r["values"][obs] for r in ok], float)
        if log_scale(obs):
            if np.any(y <= 0):
                continue
            y = np.log(y)
        beta, *_ = np.linalg.lstsq(X, y, rcond=None)
        dof = len(y) - X.shape[1]
        sd = float(np.sqrt(np.sum((y - X @ beta) ** 2) / dof)) if dof > 0 else float("nan")
        cov = sd ** 2 * np.linalg.inv(X.T @ X)
        entry = {"sd": sd, "dof": dof, "log_scale": log_scale(obs), "cpu_s_a_run": cpu, "effects": {}}
        for j, k in enumerate(FACTORS, start=1):
            effect, se = 2 * float(beta[j]), 2 * float(np.sqrt(cov[j, j]))   # low side to high side of the box
            ratio = abs(effect) / sd if sd > 0 else float("inf")
            entry["effects"][k] = {
                "effect": effect, "se": se, "resolved": bool(abs(effect) > 2 * se),
                "information_per_cpu_min": ratio ** 2 / (cpu / 60),
                "runs_to_tell_sides_apart": float(2 * (Z_95 / ratio) ** 2) if ratio > 0 else None,
                "runs_to_pin_a_tenth_of_the_box": float(2 * (10 * Z_95 / ratio) ** 2) if ratio > 0 else None}
        table[obs] = entry
    return table


plan = {"repose": ({"n_seeds": args.beans}, 1, f"heaps ({args.beans} beans)"),
        "hopper": ({}, args.hopper_runs, "silo discharges"),
        "bed_drop": ({}, args.bed_drops, "bed drops"), "bed_slide": ({}, args.bed_slides, "sled runs")}
for rig_name in args.tests.split(","):
    if rig_name not in plan:
        parser.error(f"--tests: {rig_name!r} is not one of {', '.join(plan)}")
    setup, repeats, label = plan[rig_name]
    if repeats < 1:
        continue
    test = run_test(build_rig(rig_name, setup), repeats, label)
    test["table"] = analyse(test)
    out["tests"][rig_name] = test
    if args.out:
        write_atomically(args.out, dumps(out))

short = {k: k.split(".")[1].replace("_", " ") for k in FACTORS}
print("| test | observable | run sd | CPU s a run | " + " | ".join(
    f"{short[k]}: effect (se) | info/CPU-min | runs, a tenth of the box" for k in FACTORS) + " |")
print("| --- | --- | ---: | ---: | " + " | ".join("---: | ---: | ---:" for _ in FACTORS) + " |")
for rig_name, test in out["tests"].items():
    for obs, e in test["table"].items():
        unit = " (log)" if e["log_scale"] else ""
        cells = []
        for k in FACTORS:
            f = e["effects"][k]
            mark = "" if f["resolved"] else " (not resolved)"
            runs = f["runs_to_pin_a_tenth_of_the_box"]
            cells.append(f"{f['effect']:+.3g} ({f['se']:.2g}){mark} | {f['information_per_cpu_min']:.3g} | "
                         f"{'-' if runs is None else f'{runs:.0f}'}")
        print(f"| {rig_name} | {obs}{unit} | {e['sd']:.3g} | {e['cpu_s_a_run']:.0f} | " + " | ".join(cells) + " |")
    failed = sum(not r["ok"] for r in test["runs"])
    print(f"  {rig_name}: {len(test['runs'])} runs, {failed} failed, wall {test['wall_s'] / 60:.1f} min")
