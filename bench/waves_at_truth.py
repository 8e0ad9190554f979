"""Why a virtual lab's set lost (or kept) its truth: every wave's emulators judged at the truth, per reading.

Reruns a lab's measurements and its waves from the run cache (bench/waves_labs.py's runs and seeds: nothing new is
run when that lab ran with the same code) and prints, per wave and per matched reading, the implausibility at the
truth, the emulator's mean and sd there, the measured mean and its sd, and the held-out widening (var scale). A
reading whose I exceeds the cutoff in a wave is the one that ruled the truth out in that wave.

Usage: python -m bench.waves_at_truth --lab-seed 3 --truth 0.49,0.56,0.115 [--cache /work/runs/lab-cache]
"""
from __future__ import annotations

import argparse

import numpy as np

from bench.waves_lab import JOINT_READINGS, STEEL, lab_measurements, lab_truth
from calibration import Runner
from calibration.data.experiment import Experiment
from calibration.stats.history_matching import joint_implausibility
from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF
from calibration.waves.calibrate import match_bean_waves


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lab-seed", type=int, required=True)
    parser.add_argument("--truth", required=True, help="the lab's bean-bean e, mu_s, mu_r")
    parser.add_argument("--tests", default="bed_drop,bed_roll,bed_slide")
    parser.add_argument("--cache", default="/work/runs/lab-cache")
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args(argv)
    truth = tuple(float(v) for v in args.truth.split(","))
    runner = Runner(args.cache, jobs=args.jobs, progress=False)
    meas, _ = lab_measurements(lab_truth(truth), runner, lab_seed=args.lab_seed, preset="paper",
                               tests=tuple(t for t in args.tests.split(",") if t), readings=JOINT_READINGS)
    match = match_bean_waves(Experiment.paper(), STEEL, runner, preset="paper", measurements=meas, seed=0).match
    at = np.array([truth])
    for w, wave in enumerate(match.waves):
        joint, by, sds = joint_implausibility(wave, match.targets, at)
        print(f"wave {w + 1}: joint I {joint[0]:.2f} (cutoff {IMPLAUSIBILITY_CUTOFF:g}); box left {wave.fraction:.2%}")
        for t in match.targets:
            mean = wave.emulators[t.name].predict_many(at)[0][0]
            flag = "  <- rules it out" if by[t.name][0] > IMPLAUSIBILITY_CUTOFF else ""
            print(f"   {t.name:40s} I {by[t.name][0]:5.2f}  measured {t.z:.4g} +- {np.sqrt(wave.v_obs[t.name]):.3g}  "
                  f"emulator {mean:.4g} +- {sds[t.name][0]:.3g}  scale {wave.var_scale.get(t.name, 1.0):.2f}{flag}")
    print(f"truth in the set: {bool(match.contains(at)[0])} ({'nested' if match.nested else 're-judged'} waves)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
