"""Benchmark: how often history matching keeps the true point, and how far it shrinks the box, on a heap-like
simulator whose answer is known (a linear mean angle over the three bean-bean parameters, 20-50 deg across the
paper's ascent box, one run scattering like a full-scale heap). Rates over many seeded trials.

Usage: python bench/bench_history_matching.py [--trials 40] [--noise-sd 1.8] [--obs-sd 0.5]
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_history_matching import BOUNDS, NAMES, noisy_angle  # noqa: E402

from calibration.history_matching import history_match  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--trials", type=int, default=40)
ap.add_argument("--noise-sd", type=float, default=1.8)
ap.add_argument("--obs-sd", type=float, default=0.5)
ap.add_argument("--waves", default="8,6,6")
args = ap.parse_args()
sizes = tuple(int(s) for s in args.waves.split(","))
truth = np.array([0.45, 0.47, 0.09])
kept, fractions, runs = 0, [], []
for seed in range(args.trials):
    mean, simulate = noisy_angle(args.noise_sd, seed)
    target = float(mean(truth[None, :])[0])
    res = history_match(simulate, NAMES, BOUNDS, target, obs_sd=args.obs_sd, wave_sizes=sizes, seed=seed)
    kept += bool(res.contains(truth)[0])
    fractions.append(res.fraction)
    runs.append(len(res.all_runs()[1]))
print(f"{args.trials} trials, run sd {args.noise_sd}, measurement se {args.obs_sd}, waves {sizes}")
print(f"true point kept: {kept}/{args.trials}; fraction of the box left: median {np.median(fractions):.3f} "
      f"(10-90 %: {np.percentile(fractions, 10):.3f}-{np.percentile(fractions, 90):.3f}); runs median {np.median(runs):.0f}")
