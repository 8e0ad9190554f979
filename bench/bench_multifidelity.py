"""A cheap heap against the full-scale heap at the same design points and seeds: can it learn the surface's shape?

Two cheap fidelities (``--low``): ``small-heaps`` (250 beans, 20 solver iterations: the small-heaps preset's heap)
or ``spheres:N`` (the bench's 1000 beans, each an N-sphere clump instead of 12: issue 28, item 6).

The first wave of `calibrate bean --method waves` (seed 0: 8 Latin-hypercube points over the paper's ascent box,
the first 3 run twice; seeds 5000 + i), run with the small-heaps preset's heaps (250 beans, 20 solver iterations) and at
full scale (1000 beans, the paper preset): exactly the runs the two presets' first waves make, so they are shared
with those calibrations through the cache. Reported: both angles per run, the correlation of the point means, a
line full = a + b small with its residual sd (what a multi-fidelity emulator would have to carry), the offset, and
the cost ratio (median wall seconds of a run, from each run's metadata, so cached runs count what they cost).

Usage: python -m bench.bench_multifidelity [--low small-heaps|spheres:N] [--jobs 2] [--cache DIR] [--out FILE.json]
"""
import argparse
import dataclasses
import time

import numpy as np

from beans import ContactPair, ContactParams
from beans.atomic import write_atomically
from calibration.data.experiment import Experiment
from calibration.data.jsonio import dumps
from calibration.data.params import load_steel
from calibration.data.seeds import wave_seed
from calibration.run.runner import Runner, RunSpec
from calibration.stats.history_matching import space_filling
from calibration.waves.calibrate import WAVE_PRESETS, ascent_box, matched_tests

FACTORS = ("bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction")
parser = argparse.ArgumentParser()
parser.add_argument("--low", default="small-heaps",
                    help="the cheap fidelity: small-heaps (250 beans) or spheres:N (1000 beans of an N-sphere bean)")
parser.add_argument("--replicated", type=int, default=3, choices=range(0, 9),
                    help="how many of the 8 points run a second seed (the waves' first wave: 3)")
parser.add_argument("--jobs", type=int, default=2)
parser.add_argument("--cache", default="/tmp/bench-waves-vlab-cache")
parser.add_argument("--out", default=None)
args = parser.parse_args()

experiment = Experiment.paper()
steel = load_steel(None)
base = ContactParams(ContactPair(0.5, 0.5, 0.05), ContactPair(*(steel[f"bean_steel.{k}"] for k in
                                                                  ("restitution", "static_friction", "rolling_friction"))))
points = space_filling(WAVE_PRESETS["paper"]["wave_sizes"][0], ascent_box(), 0)
REPLICATED = args.replicated  # the first points run twice (a heap's sd at each fidelity)
points = np.concatenate([points, points[:REPLICATED]])
runner = Runner(args.cache, jobs=args.jobs)
out = {"points": points.tolist(), "seeds": [wave_seed(0, 0, i) for i in range(len(points))], "angles": {}, "wall_s": {}}
full_rig = matched_tests(experiment, WAVE_PRESETS["paper"]["repose"])[0].rig
if args.low == "small-heaps":
    low_rig = matched_tests(experiment, WAVE_PRESETS["small-heaps"]["repose"])[0].rig
elif args.low.startswith("spheres:") and args.low[8:].isdigit():
    low_rig = dataclasses.replace(full_rig, bean=dataclasses.replace(full_rig.bean, n_spheres=int(args.low[8:])))
else:
    parser.error(f"--low {args.low!r}: allowed small-heaps or spheres:N (N an integer 1-16)")
out["low"] = args.low
out["median_run_wall_s"] = {}
for preset, rig in (("low", low_rig), ("paper", full_rig)):
    specs = [RunSpec.of(rig, base.with_values(dict(zip(FACTORS, map(float, p)))), wave_seed(0, 0, i), point=i)
             for i, p in enumerate(points)]
    t = time.perf_counter()
    runs = runner.run(specs, label=f"{preset} heaps ({rig.n_seeds} beans of {rig.bean.n_spheres} spheres)")
    out["wall_s"][preset] = time.perf_counter() - t
    out["angles"][preset] = [float(o.values["repose_deg"]) if o.ok else None for o in runs.observations]
    out["median_run_wall_s"][preset] = float(np.median([o.metadata.get("wall_s", np.nan) for o in runs.observations]))
    if args.out:
        write_atomically(args.out, dumps(out))
small, full = (np.array([np.nan if v is None else v for v in out["angles"][k]]) for k in ("low", "paper"))
ok = np.isfinite(small) & np.isfinite(full)
n = len(points) - REPLICATED
# Point means (the replicated points have two runs at each fidelity).
ms = np.array([np.nanmean([small[i], small[i + n]]) if i < REPLICATED else small[i] for i in range(n)])
mf = np.array([np.nanmean([full[i], full[i + n]]) if i < REPLICATED else full[i] for i in range(n)])
good = np.isfinite(ms) & np.isfinite(mf)
r = float(np.corrcoef(ms[good], mf[good])[0, 1])
b, a = np.polyfit(ms[good], mf[good], 1)
resid = mf[good] - (a + b * ms[good])
out.update({"correlation_of_point_means": r, "line": {"a": float(a), "b": float(b),
            "residual_sd": float(np.sqrt((resid ** 2).sum() / max(1, good.sum() - 2)))},
            "offset_mean": float(np.mean(mf[good] - ms[good])), "offset_sd": float(np.std(mf[good] - ms[good], ddof=1)),
            # One heap's sd from the three replicated points: sqrt(mean(d^2) / 2) over their differences d.
            "heap_sd": {k: float(np.sqrt(np.nanmean([(v[i] - v[i + n]) ** 2 for i in range(REPLICATED)]) / 2))
                        if REPLICATED else None
                        for k, v in (("low", small), ("paper", full))}})
if args.out:
    write_atomically(args.out, dumps(out))
for i, p in enumerate(points):
    print(f"{i:>2} {np.round(p, 3)} small {small[i]:6.2f} full {full[i]:6.2f}")
print(f"point means: correlation {r:+.2f}; full = {a:.2f} + {b:.2f} x small, residual sd {out['line']['residual_sd']:.2f} "
      f"deg; full - small {out['offset_mean']:+.2f} +- {out['offset_sd']:.2f} deg; ok runs {int(ok.sum())}/{len(ok)}")
print(f"'small' is {args.low}; median wall of a run: {out['median_run_wall_s']['low']:.0f} s against "
      f"{out['median_run_wall_s']['paper']:.0f} s at full scale (ratio "
      f"{out['median_run_wall_s']['paper'] / out['median_run_wall_s']['low']:.1f})")
