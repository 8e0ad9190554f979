"""The example seed meter at full size (issue 46 item 2): cell fill against plate speed, the paper's values against
the main job's calibrated bean-steel values (bench/data/main_job_params_2026-12-24.json).

examples/seed_meter.py's meter, 80 beans, 24 cells counted after a first turn, at each speed and seed; the shares
(empty, one bean, two or more) averaged over the seeds; the figure docs/seed-meter.png.

Usage: python -m bench.bench_seed_meter [--speeds 1,2,4,6] [--seeds 0,1] [--beans 80] [--cells 24] [--record]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
CALIBRATED = ROOT / "bench" / "data" / "main_job_params_2026-12-24.json"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="1,2,4,6", help="plate speeds, rad/s")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--beans", type=int, default=80)
    ap.add_argument("--cells", type=int, default=24)
    ap.add_argument("--figure", default=str(ROOT / "docs" / "seed-meter.png"))
    ap.add_argument("--record", action="store_true", help="append to bench/results/seed_meter.jsonl")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "examples"))
    import seed_meter as sm
    from calibration.plotting import plt, save_atomically
    from calibration.use import calibrated_bean
    speeds = [float(s) for s in args.speeds.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    sets = {"the paper's values": None, "main job's bean-steel values": CALIBRATED}
    result, walls = {}, []
    for label, source in sets.items():
        bean = calibrated_bean(source, materials={"plastic": sm.PLASTIC})
        for v in speeds:
            runs = []
            for seed in seeds:
                t0 = time.perf_counter()
                runs.append(sm.fill(bean, v, args.beans, args.cells, seed))
                walls.append(time.perf_counter() - t0)
            shares = np.array([[r[k] for k in (0, 1, 2)] for r in runs])
            result[(label, v)] = shares
            print(f"{label}, {v:g} rad/s: empty {shares[:, 0].mean():.0%}, one {shares[:, 1].mean():.0%}, two or more "
                  f"{shares[:, 2].mean():.0%} (seeds {seeds}; {walls[-1]:.0f} s the last run)", flush=True)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for label, style in zip(sets, ("--", "-")):
        for k, (name, colour) in enumerate((("empty", "tab:red"), ("one bean", "tab:green"), ("two or more", "tab:blue"))):
            ax.plot(speeds, [result[(label, v)][:, k].mean() for v in speeds], style, marker="o", color=colour,
                    label=f"{name}: {label}")
    ax.set(xlabel="plate speed, rad/s (x 0.06 m = rim speed, m/s)", ylabel="share of cells", ylim=(0, 1),
           title=f"Example seed meter: 12 cells, {args.beans} beans, {args.cells} cells x {len(seeds)} seeds a point")
    ax.legend(fontsize=7, loc="center right")
    save_atomically(fig, args.figure)
    print(f"figure: {args.figure}; median run {np.median(walls):.0f} s")
    if args.record:
        from bench.results_log import append_result
        for (label, v), shares in result.items():
            append_result("seed_meter", f"{label}, {v:g} rad/s", {"beans": args.beans, "cells": args.cells,
                                                                  "seeds": seeds},
                          {"empty": float(shares[:, 0].mean()), "one": float(shares[:, 1].mean()),
                           "two_or_more": float(shares[:, 2].mean()), "median_run_s": float(np.median(walls))})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
