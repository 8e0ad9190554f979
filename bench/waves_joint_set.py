"""A virtual lab's joint waves set from cached runs, without the verification heaps: what bench_waves_virtual_lab
reports before its verification heaps run (the lab of bench/waves_lab.py and the waves of
calibration.waves.match_bean_waves, the same runs and seeds as calibrate_bean_waves), for a session that must
stop before the verification heaps. Simulates whatever runs the cache lacks.

Usage: python -m bench.waves_joint_set CACHE [--lab-seed 1] [--truth 0.45,0.50,0.10] [--alone]  (JSON to stdout)
"""
import argparse
import json

import numpy as np

from bench.waves_lab import JOINT_READINGS, STEEL, TRUTH_BB, keep_only, lab_measurements, lab_truth
from calibration import Runner
from calibration.data.experiment import Experiment
from calibration.waves.calibrate import match_bean_waves

parser = argparse.ArgumentParser()
parser.add_argument("cache")
parser.add_argument("--lab-seed", type=int, default=1)
parser.add_argument("--truth", default=",".join(map(str, TRUTH_BB)))
parser.add_argument("--alone", action="store_true", help="the angle alone instead of the four readings + bed drop")
args = parser.parse_args()
truth_bb = tuple(float(v) for v in args.truth.split(","))
runner = Runner(args.cache, jobs=2, progress=False)
meas, _ = lab_measurements(lab_truth(truth_bb), runner, lab_seed=args.lab_seed, preset="paper", tests=("bed_drop",),
                           readings=JOINT_READINGS)
if args.alone:
    meas = keep_only(meas, {("repose", "repose_deg")})
waves = match_bean_waves(Experiment.paper(), STEEL, runner, preset="paper", measurements=meas, seed=0)
out = waves.summary()
out["truth_in_set"] = bool(waves.match.contains(np.array(truth_bb))[0])
print(json.dumps(out, indent=1, default=float))
