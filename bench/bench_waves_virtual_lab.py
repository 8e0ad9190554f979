"""Waves on virtual-lab data with known bean-bean values: is the truth kept, and do bean-bed tests shrink the set?

The virtual lab (fake-lab) measures, at bean-bean (0.45, 0.50, 0.10) and the paper's steel values, a heap (the
small-heaps preset's 250 beans, so the model can reach its own data), a drop on a bean bed and a sled on a bean bed, with
its default noise. Then `calibrate bean --method waves` twice on the same heap seeds: the angle alone, and every chosen
heap reading with the bed tests matched jointly. Reported per run: the set's share of the box, each parameter's range, whether
the truth is in the set (not ruled out by any wave), the point and its verification, runs and wall time.

With ``--preset paper`` the heaps are the bench's 1000 beans (issue 28, item 5); ``--heap-readings`` chooses which
of a heap's readings the lab reports and the waves match (default the angle alone; e.g.
repose_deg,bulk_density_kg_m3,lift_90_out_mm: the same heaps, no extra runs); ``--truth`` the lab's bean-bean values.

At full scale a lab is hours of heaps (~4-8 CPU min each), more than a session: the runs made so far are kept in git
as a ledger (bench/ledgers/waves-virtual-lab.json.gz, bench/run_ledger.py) and a later session resumes with
    python -m bench.run_ledger unpack bench/ledgers/waves-virtual-lab.json.gz CACHE
    python -m bench.bench_waves_virtual_lab ... --cache CACHE       # simulates only the runs not in the ledger
    python -m bench.run_ledger pack CACHE bench/ledgers/waves-virtual-lab.json.gz
The first wave's heaps are the same runs in every lab (its design and seeds depend on no data).

Usage: python -m bench.bench_waves_virtual_lab [--lab-seed N] [--tests bed_drop,bed_slide] [--jobs 2]
       [--preset small-heaps|paper] [--heap-readings OBS,OBS] [--truth E,MUS,MUR] [--lab-heaps N]
       [--verify-repeats N] [--cache DIR] [--out FILE.json]
"""
import argparse
import time

import numpy as np

from beans.atomic import write_atomically
from bench.waves_lab import STEEL, TRUTH_BB, keep_only, lab_measurements, lab_truth
from calibration import Runner
from calibration.bean_bean.problem import FACTORS
from calibration.data.experiment import Experiment
from calibration.data.jsonio import dumps
from calibration.waves.calibrate import WAVE_PRESETS, ascent_box, calibrate_bean_waves, range_shares

parser = argparse.ArgumentParser()
parser.add_argument("--lab-seed", type=int, default=1)
parser.add_argument("--tests", default="bed_drop,bed_slide", help="bed tests to add to the heap")
parser.add_argument("--jobs", type=int, default=2)
parser.add_argument("--preset", default="small-heaps", choices=sorted(WAVE_PRESETS), help="heap size of lab and waves")
parser.add_argument("--heap-readings", default="repose_deg", help="the heap's readings the lab reports (comma-separated)")
parser.add_argument("--truth", default=",".join(map(str, TRUTH_BB)), help="the lab's bean-bean e, mu_s, mu_r")
parser.add_argument("--lab-heaps", type=int, default=10, help="heaps the lab measures at the truth")
parser.add_argument("--verify-repeats", type=int, default=None,
                    help="verification heaps at each calibration's point (default: the preset's)")
parser.add_argument("--cache", default="/tmp/bench-waves-vlab-cache")
parser.add_argument("--out", default=None, help="write the results here as JSON")
args = parser.parse_args()

runner = Runner(args.cache, jobs=args.jobs, progress=True)
TRUTH_BB = tuple(float(v) for v in args.truth.split(","))
overrides = {} if args.verify_repeats is None else {"verify_repeats": args.verify_repeats}
readings = [r for r in args.heap_readings.split(",") if r]
extra = [t for t in args.tests.split(",") if t]
t0 = time.perf_counter()
all_measured, lab = lab_measurements(lab_truth(TRUTH_BB), runner, lab_seed=args.lab_seed, preset=args.preset,
                                     tests=extra, readings=readings, lab_heaps=args.lab_heaps,
                                     log=lambda line: print(line, flush=True))
lab_s = time.perf_counter() - t0
box = ascent_box()
results = {"truth": dict(zip(FACTORS, TRUTH_BB)), "steel": STEEL, "lab_seed": args.lab_seed, "lab": lab,
           "preset": args.preset, "heap_readings": readings,
           "lab_wall_s": lab_s, "box": box.tolist(), "runs": {}}
# Every chosen reading and test jointly first (the answer item 5 asks for, kept if the run is cut short), then the
# angle alone (the paper's one bean-bean test, the heap-only range the joint one is measured against). The first
# wave's design and seeds depend on neither the data nor the lab, so its heaps are one set of runs for both and
# for every lab sharing the cache.
joint = " + ".join([", ".join(readings), *extra])
for label, keep in ((joint, {(k[0].rig, k[1]) for k in all_measured.groups}),
                    ("the angle alone", {("repose", "repose_deg")})):
    if label != "the angle alone" and keep == {("repose", "repose_deg")}:
        continue
    meas = keep_only(all_measured, keep)
    res = calibrate_bean_waves(Experiment.paper(), STEEL, runner, preset=args.preset, measurements=meas, seed=0,
                               overrides=overrides)
    inside = bool(res.match.contains(np.array(TRUTH_BB))[0])
    ranges = res.set["ranges"]
    results["runs"][label] = {
        "fraction": res.set["fraction"], "ranges": ranges, "truth_in_set": inside,
        "range_share": range_shares(ranges, res.set["bounds"]),
        "point": {k: res.params[k] for k in FACTORS}, "verification": res.to_dict()["verification"], "waves": res.waves,
        "runs": res.runs, "wall_s": res.wall_s, "stop_reason": res.stop_reason, "failures": len(res.failures),
        "identifiability": res.identifiability["text"]}
    r = results["runs"][label]
    print(f"{label}: box left {r['fraction']:.1%}, truth in set: {inside}; ranges " + ", ".join(
        f"{k.split('.')[1]} {lo:.3g}-{hi:.3g} ({r['range_share'][k]:.0%})" for k, (lo, hi) in ranges.items())
        + f"; point {tuple(round(v, 3) for v in r['point'].values())}; {res.runs} runs in {res.wall_s / 60:.1f} min",
        flush=True)
    if args.out:
        write_atomically(args.out, dumps(results))
runs = list(results["runs"].values())
if len(runs) == 2:
    print("range shrink (joint / alone): " + ", ".join(
        f"{k.split('.')[1]} {runs[0]['range_share'][k] / runs[1]['range_share'][k]:.2f}" for k in FACTORS))
