"""A virtual lab's final set judged again from its own runs with each widening rule: no new simulation.

The lab and its waves must have been run (bench/waves_labs.py; the run cache holds every run). Each target's
emulator is refitted on every run of the waves, as the last wave fitted it (history_matching.fit_target), widened
by its held-out errors under each ``--rules`` rule (calibration.stats.mean_emulator.WIDENING_RULES), and the
waves' own cloud judged with the joint implausibility. Printed: each target's widening, then the set's share of
the box, each parameter's range as a share of its box (and the 2-98 % quantiles: a range set by a few stray
points shows there), and the implausibility at the truth. The designs of waves 2-3 stay those the lab ran under
its rule; what a rule would have designed is only a rerun's (``waves_labs --widening-rule``).

Usage: python -m bench.waves_rejudge [--lab-seed 1] [--truth 0.45,0.50,0.10] [--cache /work/runs/lab-cache]
       [--rules mean,median] [--lab-rule mean] [--where]
"""
import argparse

import numpy as np

from bench.waves_lab import JOINT_READINGS, STEEL, lab_measurements, lab_truth
from calibration import Runner
from calibration.data.experiment import Experiment
from calibration.stats.designs import space_filling
from calibration.stats.history_matching import CLOUD, Wave, fit_target, joint_implausibility
from calibration.stats.mean_emulator import DEFAULT_WIDENING_RULE, WIDENING_RULES
from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF
from calibration.waves.calibrate import match_bean_waves

SEED = 0   # the labs' waves seed (bench/waves_labs.py); their cloud is space_filling(CLOUD, bounds, SEED + 1)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lab-seed", type=int, default=1)
    parser.add_argument("--truth", default="0.45,0.50,0.10")
    parser.add_argument("--cache", default="/work/runs/lab-cache")
    parser.add_argument("--rules", default=",".join(WIDENING_RULES))
    parser.add_argument("--lab-rule", default=DEFAULT_WIDENING_RULE, choices=WIDENING_RULES,
                        help="the widening rule the lab's waves ran under (waves_labs --widening-rule): their designs")
    parser.add_argument("--where", action="store_true", help="also say where each parameter's outer tenths of "
                        "the set lie (the other parameters' ranges there)")
    args = parser.parse_args(argv)
    truth = np.array([float(v) for v in args.truth.split(",")])
    runner = Runner(args.cache, jobs=1, progress=False)
    meas, _ = lab_measurements(lab_truth(tuple(truth)), runner, lab_seed=args.lab_seed, preset="paper",
                               tests=("bed_drop", "bed_roll", "bed_slide"), readings=JOINT_READINGS)
    m = match_bean_waves(Experiment.paper(), STEEL, runner, preset="paper", measurements=meas, seed=SEED,
                         overrides={"widening_rule": args.lab_rule}).match
    bounds = np.asarray(m.bounds)
    lo, hi = bounds.T
    points, values = m.all_runs()
    cloud = np.vstack([space_filling(CLOUD, bounds, SEED + 1), truth[None, :]])   # the truth judged last
    for rule in args.rules.split(","):
        emulators, scale = {}, {}
        for t in m.targets:
            emulators[t.name], scale[t.name] = fit_target(t, m.names, bounds, points, [v[t.name] for v in values],
                                                          SEED, True, rule)
        run_sd = {k: e.run_sd_ for k, e in emulators.items()}
        wave = Wave(points, values, 0.0, emulators, {t.name: t.v_obs(run_sd[t.name]) for t in m.targets}, run_sd,
                    {}, scale)
        I = joint_implausibility(wave, m.targets, cloud)[0]
        keep = I[:-1] <= IMPLAUSIBILITY_CUTOFF
        coded = (cloud[:-1][keep] - lo) / (hi - lo)
        print(f"rule {rule}: widened " + ", ".join(f"{k} {s:.2f}x" for k, s in scale.items()))
        verdict = "kept" if I[-1] <= IMPLAUSIBILITY_CUTOFF else "out"
        print(f"   box left {keep.mean():.2%}, truth I {I[-1]:.2f} ({verdict})"
              + "".join(f"; {n.split('.')[1]} {np.ptp(coded[:, i]):.0%} of its box (2-98 %: "
                        f"{np.quantile(coded[:, i], 0.02):.2f}-{np.quantile(coded[:, i], 0.98):.2f})"
                        for i, n in enumerate(m.names)))
        for i, n in enumerate(m.names if args.where else []):
            for side, sel in (("low", coded[:, i] < 0.1), ("high", coded[:, i] > 0.9)):
                if sel.any():
                    print(f"   {n.split('.')[1]} {side} tenth: {sel.sum()} points, there "
                          + ", ".join(f"{o.split('.')[1]} {coded[sel, j].min():.2f}-{coded[sel, j].max():.2f}"
                                      for j, o in enumerate(m.names) if j != i))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
