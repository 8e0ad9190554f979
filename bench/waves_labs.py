"""Joint waves on virtual labs at full scale (issue 44 item 4): each lab's set, one JSON a lab in bench/ledgers/.

A lab (bench/waves_lab.py) at ``--truth`` with lab seed ``--lab-seed`` measures 10 bench heaps (the four heap
readings of JOINT_READINGS) and each bed test of ``--tests`` (its condition and replicates: BED_TESTS); the waves
(calibration.waves.match_bean_waves, the runs and seeds of calibrate_bean_waves, without the verification heaps)
match them jointly. The JSON: ``lab_seed``, ``truth``, ``tests`` (each rig and reading matched), ``range_share``
(each parameter's range over its box), ``truth_in_set`` (no wave ruled it out), ``heaps`` (the heap runs the lab
and the waves made), ``wall_s``, and the set, its axes and the identifiability sentences.

Every run goes through the run cache; pack it into the ledger after a session so the next resumes where this one
stopped (the first wave's heaps are shared by every lab: its design and seeds depend on no data):
    python -m bench.run_ledger unpack bench/ledgers/waves-virtual-lab.json.gz CACHE
    python -m bench.waves_labs --lab-seed 1 --cache CACHE
    python -m bench.run_ledger pack CACHE bench/ledgers/waves-virtual-lab.json.gz

Usage: python -m bench.waves_labs [--lab-seed 1] [--truth 0.45,0.50,0.10] [--tests bed_drop,bed_roll,bed_slide]
       [--jobs 2] [--cache DIR] [--out bench/ledgers/waves-lab-N.json] [--widening-rule mean]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from beans.atomic import write_atomically
from bench.waves_lab import JOINT_READINGS, STEEL, TRUTH_BB, lab_measurements, lab_truth
from calibration import Runner
from calibration.data.experiment import Experiment
from calibration.data.jsonio import dumps
from calibration.stats.mean_emulator import DEFAULT_WIDENING_RULE, WIDENING_RULES
from calibration.waves.calibrate import match_bean_waves


def heap_runs(cache: Path) -> int:
    """Heap runs in the cache (each run one file, its observation's rig in its JSON)."""
    import json
    n = 0
    for path in Path(cache).rglob("*.json"):
        try:
            n += json.loads(path.read_text())["observation"]["rig"] == "repose"
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return n


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lab-seed", type=int, default=1)
    parser.add_argument("--truth", default=",".join(map(str, TRUTH_BB)), help="the lab's bean-bean e, mu_s, mu_r")
    parser.add_argument("--tests", default="bed_drop,bed_roll,bed_slide", help="bed tests (comma-separated)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--cache", default="/work/runs/lab-cache")
    parser.add_argument("--out", default=None, help="default bench/ledgers/waves-lab-SEED.json")
    parser.add_argument("--widening-rule", default=DEFAULT_WIDENING_RULE, choices=WIDENING_RULES,
                        help="how held-out errors widen the emulators (calibration.stats.mean_emulator)")
    args = parser.parse_args(argv)
    truth = tuple(float(v) for v in args.truth.split(","))
    tests = tuple(t for t in args.tests.split(",") if t)
    out = Path(args.out or Path(__file__).parent / "ledgers" / f"waves-lab-{args.lab_seed}.json")
    runner = Runner(args.cache, jobs=args.jobs, progress=True)
    before = heap_runs(Path(args.cache))
    t0 = time.perf_counter()
    meas, lab = lab_measurements(lab_truth(truth), runner, lab_seed=args.lab_seed, preset="paper", tests=tests,
                                 readings=JOINT_READINGS, log=lambda line: print(line, flush=True))
    lab_s = time.perf_counter() - t0
    waves = match_bean_waves(Experiment.paper(), STEEL, runner, preset="paper", measurements=meas, seed=0,
                             overrides={"widening_rule": args.widening_rule})
    summary = waves.summary()
    inside = bool(waves.match.contains(np.array(truth))[0])
    result = {"lab_seed": args.lab_seed, "truth": dict(zip(("bean_bean.restitution", "bean_bean.static_friction",
                                                             "bean_bean.rolling_friction"), truth)),
              "steel": STEEL, "widening_rule": args.widening_rule,
              "tests": sorted({f"{c.rig} {obs}" for c, obs in meas.groups}),
              "range_share": summary["range_share"], "truth_in_set": inside, "fraction": summary["fraction"],
              "ranges": summary["ranges"], "heaps": {"lab": 10, "waves_runs": summary["runs"],
                                                     "new_heap_runs_this_session": heap_runs(Path(args.cache)) - before},
              "wall_s": {"lab": lab_s, "total": time.perf_counter() - t0}, "lab": lab,
              "stop_reason": summary["stop_reason"], "waves": summary["waves"], "axes": summary["axes"],
              "identifiability": summary["identifiability"], "failures": summary["failures"]}
    write_atomically(out, dumps(result))
    print(f"lab {args.lab_seed}: box left {summary['fraction']:.1%}, truth in set {inside}; "
          + ", ".join(f"{k.split('.')[1]} {v:.0%}" for k, v in summary["range_share"].items())
          + f"; {time.perf_counter() - t0:.0f} s; {out}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
