"""Benchmark: how often joint history matching keeps the truth with and without the held-out widening of its
emulators (calibration/stats/mean_emulator.heldout_variance_scale) and with nested or re-judged waves
(history_match's ``nested``), on a lab-like simulator whose answer is known.

The simulator mimics the virtual labs' readings over the three bean-bean parameters (coded x in [0, 1]^3): a heap
angle (one run a point, sd 1.4 deg), a heap's lift on the log scale (one run, sd 5 %), a bed drop (8 runs, 17 %),
a bed roll (10 runs, 6 %) and a sled (30 runs, 5.5 deg), each a curved function of the parameters (quadratic
terms and an interaction, as a GP from 11 points cannot know), each lab mean measured with the labs' standard
errors. The truth is drawn anywhere in the inner 80 % of the box, a new one each trial; every arm of a trial uses
the same seeds. Arms: nested and not widened (the waves before 2026-12-24), nested and widened, re-judged and
widened (the default since 2026-12-25). Reported: truth kept, the box left, each parameter's range.

With ``--rough`` the simulator has the two pathologies the full-scale labs showed (issue 44, 2026-12-25): a sled
whose onsets have a long right tail (one run in six catches on the bed and stands an exponential 10 deg higher, as
lab 1's sled points scattered 2-7 deg with means pulled up) and a roll whose mean ripples with restitution (+-0.03
in log time over a third of its box, as the 40 mm roll's hop landing at the mark). ``--arms`` picks the arms to run
(separated by semicolons; default all), among them the median widening rule (mean_emulator.WIDENING_RULES) and
the trimmed mean of the roll's and the sled's runs (rules.trimmed_mean_and_se, as the waves take the bed roll and
sled since 2026-12-25: the lab's 40 rolls and 75 slides drawn from the simulator at the truth and trimmed too).

Usage: python -m bench.bench_heldout_widening [--trials 40] [--waves 8,6,6] [--rough] [--arms 'A;B'] [--record]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from calibration.stats.history_matching import Target, history_match
from calibration.stats.rules import trimmed_mean_and_se

NAMES = ["e", "mu_s", "mu_r"]
BOUNDS = np.array([[0.34, 0.52], [0.30, 0.60], [0.065, 0.125]])
# name: (log, runs a point, run sd (log sd for a log reading), lab se, mean(coded x) )
READINGS = {
    "angle": (False, 1, 1.4, 0.38, lambda x: 24 + 4 * x[:, 1] + 5 * x[:, 2] + 3 * x[:, 1] * x[:, 2] - 2 * x[:, 1] ** 2),
    "lift": (True, 1, 0.05, 0.009, lambda x: np.exp(3.7 + 0.08 * x[:, 1] + 0.12 * x[:, 2] - 0.06 * x[:, 2] ** 2
                                                     + 0.03 * x[:, 0])),
    "rebound": (True, 8, 0.17, 0.022, lambda x: np.exp(3.4 + 0.9 * x[:, 0] - 0.3 * x[:, 0] ** 2 + 0.05 * x[:, 1])),
    "roll": (True, 10, 0.06, 0.012, lambda x: np.exp(-0.8 + 0.24 * x[:, 2] - 0.13 * x[:, 0] + 0.08 * x[:, 2] ** 2)),
    "sled": (False, 30, 5.5, 0.6, lambda x: 33 + 14 * x[:, 1] - 4 * x[:, 1] ** 2 + 1.5 * x[:, 2]),
}


def coded(points):
    return (np.asarray(points, float) - BOUNDS[:, 0]) / (BOUNDS[:, 1] - BOUNDS[:, 0])


TRIMMED, LAB_RUNS = ("roll", "sled"), {"roll": 40, "sled": 75}   # the trimmed arm's readings, the labs' runs of them
TAIL_SHARE, TAIL_DEG = 1 / 6, 10.0    # --rough: the sled's runs that catch on the bed, and how much higher they stand
RIPPLE = 0.03                          # --rough: the roll's ripple in log time, over a third of restitution's box


def rough_mean(name: str, x: np.ndarray, mean) -> np.ndarray:
    """A reading's mean with --rough: the sled's includes its tail's share, the roll's its ripple."""
    m = mean(x)
    if name == "sled":
        return m + TAIL_SHARE * TAIL_DEG
    if name == "roll":
        return m * np.exp(RIPPLE * np.sin(2 * np.pi * 3 * x[:, 0]))
    return m


def simulator(seed: int, rough: bool = False):
    rng = np.random.default_rng(seed)

    def simulate(points, wave):
        x = coded(points)
        out = [dict() for _ in range(len(x))]
        for name, (log, runs, sd, _, mean) in READINGS.items():
            # The roll's ripple is in its mean; the sled's tail is in its noise below (rough_mean's sled shift is
            # that tail's mean, for the lab's truth value only).
            m = rough_mean(name, x, mean) if rough and name == "roll" else mean(x)
            for i in range(len(x)):
                noise = rng.normal(0, sd, runs)
                if rough and name == "sled":   # a narrower core and a right tail: sd ~6.5 deg (the smooth arm's 5.5)
                    noise = rng.normal(0, 3.5, runs) + (rng.random(runs) < TAIL_SHARE) * rng.exponential(TAIL_DEG, runs)
                out[i][name] = list(m[i] * np.exp(noise - sd ** 2 / 2) if log else m[i] + noise)
        return out
    return simulate


# arm: (nested, widened, widening rule, trimmed roll and sled)
ARMS = {"nested, not widened": (True, False, "mean", False), "nested, widened": (True, True, "mean", False),
        "re-judged, widened": (False, True, "mean", False), "re-judged, median-widened": (False, True, "median", False),
        "re-judged, widened, trimmed": (False, True, "mean", True)}


def trial(seed: int, sizes, nested: bool, widen: bool, rule: str = "mean", rough: bool = False,
          trim: bool = False) -> dict:
    rng = np.random.default_rng(10_000 + seed)
    truth_x = rng.uniform(0.1, 0.9, 3)
    truth = BOUNDS[:, 0] + truth_x * (BOUNDS[:, 1] - BOUNDS[:, 0])
    targets = []
    lab = simulator(20_000 + seed, rough)
    for name, (log, _, _, se, mean) in READINGS.items():
        if trim and name in TRIMMED:   # the lab's own runs, summarised as the model's are
            runs = [v for _ in range(-(-LAB_RUNS[name] // READINGS[name][1])) for v in lab(truth[None, :], 0)[0][name]]
            measured, sd = trimmed_mean_and_se(runs[:LAB_RUNS[name]])
            targets.append(Target(name, float(measured), float(sd), LAB_RUNS[name], log=log, trimmed=True))
            continue
        value = float((rough_mean(name, truth_x[None, :], mean) if rough else mean(truth_x[None, :]))[0])
        measured = value * np.exp(rng.normal(0, se)) if log else value + rng.normal(0, se)
        targets.append(Target(name, float(measured), se * measured if log else se, log=log))
    res = history_match(simulator(seed, rough), NAMES, BOUNDS, targets, wave_sizes=sizes, seed=seed,
                        heldout_widening=widen, nested=nested, widening_rule=rule)
    ranges = res.ranges()
    share = [(ranges[n][1] - ranges[n][0]) / (BOUNDS[i, 1] - BOUNDS[i, 0]) if ranges else 0.0
             for i, n in enumerate(NAMES)]
    return {"kept": bool(res.contains(truth)[0]), "fraction": res.fraction, "share": share}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--waves", default="8,6,6")
    ap.add_argument("--rough", action="store_true", help="the sled's right tail and the roll's ripple (docstring)")
    ap.add_argument("--arms", default=";".join(ARMS), help="arms to run, separated by semicolons")
    ap.add_argument("--record", action="store_true", help="append to bench/results/heldout_widening.jsonl")
    args = ap.parse_args(argv)
    sizes = tuple(int(s) for s in args.waves.split(","))
    arms = [a.strip() for a in args.arms.split(";") if a.strip()]
    unknown = [a for a in arms if a not in ARMS]
    if unknown:
        ap.error(f"--arms: {unknown[0]!r} is not an arm; arms: {'; '.join(ARMS)}")
    out = {}
    for arm in arms:
        nested, widen, rule, trim = ARMS[arm]
        t0 = time.perf_counter()
        rows = [trial(seed, sizes, nested, widen, rule, args.rough, trim) for seed in range(args.trials)]
        share = np.array([r["share"] for r in rows])
        out[arm] = {"kept": sum(r["kept"] for r in rows), "trials": args.trials,
                    "fraction_median": float(np.median([r["fraction"] for r in rows])),
                    **{f"share_{n}_median": float(np.median(share[:, i])) for i, n in enumerate(NAMES)},
                    "wall_s": time.perf_counter() - t0}
        o = out[arm]
        print(f"{arm}: truth kept {o['kept']}/{args.trials}; box left median "
              f"{o['fraction_median']:.4f}; range shares median " + ", ".join(
                  f"{n} {o[f'share_{n}_median']:.0%}" for n in NAMES) + f"; {o['wall_s']:.0f} s", flush=True)
    if args.record:
        from bench.results_log import append_result
        for arm, o in out.items():
            append_result("heldout_widening", f"{arm}{', rough' if args.rough else ''}",
                          {"trials": args.trials, "waves": list(sizes), "rough": args.rough}, o)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
