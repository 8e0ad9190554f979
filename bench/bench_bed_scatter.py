"""Why a bed drop scatters, and what a bench can do about it (issue 28, item 3).

At the paper's bean-bean values (0.39, 0.53, 0.092) and the calibrated bean-steel ones, ``--drops`` bed drops
(seeds 20000..) in each of these designs, each from an empty cache (the runs' own wall times are reported):
- ``random``: the rig's default, the release point uniform over the middle bed bean's footprint (a hand release);
- ``centre``: released over the middle bed bean's centre (only the dropped bean's seeded orientation varies);

Then each design's response to the bean-bean restitution, the parameter a bed drop is there for: the same
drops (same seeds) at restitution 0.30 and 0.60 (the box's ends; the other values the paper's), the change of the
mean log rebound and the information per drop, (change / log sd)^2.

Per design: mean rebound, its sd on the log scale every statistic uses (rigs.log_scale) and as a share of the
mean, the share of drops that land off the first bean (rebound < 20 % of the mean), and what averaging n drops
a run would leave (the sd / sqrt(n) of a run's mean). If ``centre`` scatters as much as ``random``, the landing
point is not the cause and the dropped bean's orientation is.

Usage: python -m bench.bench_bed_scatter [--drops 20] [--jobs 1] [--cache DIR] [--out FILE.json]
"""
import argparse

import numpy as np

from beans import ContactPair, ContactParams
from beans.atomic import write_atomically
from calibration.data.jsonio import dumps
from calibration.data.setups import build_rig
from calibration.run.runner import Runner, RunSpec
from calibration.stats.rules import summarize

PARAMS = ContactParams(ContactPair(0.39, 0.53, 0.092), ContactPair(0.4826, 0.449, 0.0715))

parser = argparse.ArgumentParser()
parser.add_argument("--drops", type=int, default=20)
parser.add_argument("--jobs", type=int, default=1)
parser.add_argument("--cache", default="/work/runs/bed-scatter-cache")
parser.add_argument("--out", default=None)
args = parser.parse_args()

runner = Runner(args.cache, jobs=args.jobs)
designs = {"random": {}, "centre": {"aim": "centre"}}
out = {"params": PARAMS.as_dict(), "designs": {}}
for name, setup in designs.items():
    rig = build_rig("bed_drop", setup)
    specs = [RunSpec.of(rig, PARAMS, 20000 + i) for i in range(args.drops)]
    runs = runner.run(specs, label=f"bed drops, {name}")
    values = np.array(runs.values(0, "rebound_mm"))
    wall = [o.metadata.get("wall_s") for o in runs.observations if o.ok]
    logs = summarize(np.log(values))
    mean = float(values.mean())
    row = {"setup": rig.setup(), "n": int(len(values)), "failed": int(sum(not o.ok for o in runs.observations)),
           "rebounds_mm": values.tolist(), "mean_mm": mean, "sd_mm": float(values.std(ddof=1)),
           "sd_share": float(values.std(ddof=1) / mean), "log_sd": logs.sd,
           "share_below_a_fifth": float(np.mean(values < 0.2 * mean)), "median_wall_s": float(np.median(wall)),
           "run_mean_share_sd": {n: float(values.std(ddof=1) / mean / np.sqrt(n)) for n in (1, 5, 10, 20)}}
    out["designs"][name] = row
    if args.out:
        write_atomically(args.out, dumps(out))
    print(f"{name:8s} n {row['n']:3d} (failed {row['failed']}): mean {mean:6.2f} mm, sd {row['sd_mm']:5.2f} mm "
          f"({100 * row['sd_share']:.0f} % of the mean; log sd {logs.sd:.2f}); below a fifth of the mean "
          f"{100 * row['share_below_a_fifth']:.0f} %; {row['median_wall_s']:.1f} s a drop; a run of 10 drops "
          f"averaged: sd {100 * row['run_mean_share_sd'][10]:.0f} %")

print("response to the bean-bean restitution, 0.30 -> 0.60 (the same seeds):")
for name, setup in designs.items():
    rig = build_rig("bed_drop", setup)
    means = {}
    for e in (0.30, 0.60):
        params = PARAMS.with_values({"bean_bean.restitution": e})
        runs = runner.run([RunSpec.of(rig, params, 20000 + i) for i in range(args.drops)],
                          label=f"bed drops, {name}, restitution {e}")
        means[e] = np.array(runs.values(0, "rebound_mm"))
    change = float(np.mean(np.log(means[0.60])) - np.mean(np.log(means[0.30])))
    sd = out["designs"][name]["log_sd"]
    out["designs"][name]["response"] = {"mean_mm": {str(k): float(v.mean()) for k, v in means.items()},
                                        "log_change": change, "information_per_drop": (change / sd) ** 2}
    if args.out:
        write_atomically(args.out, dumps(out))
    print(f"  {name:8s} mean {means[0.30].mean():6.2f} -> {means[0.60].mean():6.2f} mm, log change {change:+.2f} "
          f"= {change / sd:.1f} log sd; information a drop {(change / sd) ** 2:.2f}")
