"""Benchmark: how often history matching keeps the true point, and how far it shrinks the box, on a heap-like
simulator whose answer is known (a linear mean angle over the three bean-bean parameters, 20-50 deg across the
paper's ascent box, one run scattering like a full-scale heap). Rates over many seeded trials.

With --joint, a second measurement is matched beside the angle, as a bed drop beside a heap: a rebound that
depends on the first parameter alone (10 -> 74 mm over its range, one run scattering 40 % log-normally, 4 runs a
point, its measured mean known to 5 %); reported as well: how much narrower the first parameter's range is than
with the angle alone, trial by trial (the same seeds).

Usage: python -m bench.bench_history_matching [--trials 40] [--noise-sd 1.8] [--obs-sd 0.5] [--joint]
"""
import argparse

import numpy as np

from tests.helpers import BOUNDS, NAMES, noisy_angle  # noqa: E402

from calibration.stats.history_matching import Target, history_match  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--trials", type=int, default=40)
ap.add_argument("--noise-sd", type=float, default=1.8)
ap.add_argument("--obs-sd", type=float, default=0.5)
ap.add_argument("--waves", default="8,6,6")
ap.add_argument("--joint", action="store_true", help="also match a rebound-like second measurement")
args = ap.parse_args()


def rebound(points):
    return 10.0 * np.exp(2.0 * (np.asarray(points)[:, 0] - BOUNDS[0, 0]) / (BOUNDS[0, 1] - BOUNDS[0, 0]))


def width(res, i=0):
    lo, hi = res.ranges()[NAMES[i]] if len(res.plausible) else (0.0, 0.0)
    return hi - lo

sizes = tuple(int(s) for s in args.waves.split(","))
truth = np.array([0.45, 0.47, 0.09])
kept, fractions, runs = 0, [], []
joint_kept, joint_fractions, shrink = 0, [], []
for seed in range(args.trials):
    mean, simulate = noisy_angle(args.noise_sd, seed)
    target = float(mean(truth[None, :])[0])
    res = history_match(simulate, NAMES, BOUNDS, target, obs_sd=args.obs_sd, wave_sizes=sizes, seed=seed)
    kept += bool(res.contains(truth)[0])
    fractions.append(res.fraction)
    runs.append(len(res.all_runs()[1]))
    if args.joint:
        mean, simulate_angle = noisy_angle(args.noise_sd, seed)   # the same noise stream as above
        rng = np.random.default_rng(100 + seed)

        def simulate_both(points, wave):
            return [{"angle": a, "rebound": list(r * np.exp(rng.normal(0, 0.4, 4)))}
                    for a, r in zip(simulate_angle(points, wave), rebound(points))]
        measured = float(rebound(truth[None, :])[0]) * np.exp(0.4 ** 2 / 2)   # the mean of log-normal runs
        both = history_match(simulate_both, NAMES, BOUNDS, [Target("angle", target, args.obs_sd),
                                                          Target("rebound", measured, 0.05 * measured, log=True)],
                             wave_sizes=sizes, seed=seed)
        joint_kept += bool(both.contains(truth)[0])
        joint_fractions.append(both.fraction)
        shrink.append(width(both) / width(res) if width(res) else float("nan"))
print(f"{args.trials} trials, run sd {args.noise_sd}, measurement se {args.obs_sd}, waves {sizes}")
print(f"true point kept: {kept}/{args.trials}; fraction of the box left: median {np.median(fractions):.3f} "
      f"(10-90 %: {np.percentile(fractions, 10):.3f}-{np.percentile(fractions, 90):.3f}); runs median {np.median(runs):.0f}")
if args.joint:
    print(f"joint (angle + rebound): true point kept {joint_kept}/{args.trials}; fraction of the box left: median "
          f"{np.median(joint_fractions):.3f}; first parameter's range, joint / angle alone: median "
          f"{np.nanmedian(shrink):.2f} (worst {np.nanmax(shrink):.2f}; <= 0.5 in {int(np.sum(np.array(shrink) <= 0.5))})")
