"""How well the waves' bed-roll emulator fits a lab's roll design points, at the mark the lab used and at another.

Leave-one-point-out over every bed-roll design point of a virtual lab's waves (from the run cache: the lab and
its waves must have been run, bench/waves_labs.py): the run sd, the held-out variance scale the waves widen the
emulator by (calibration.stats.mean_emulator.heldout_variance_scale) and the worst held-out z, then the same with
the rolls rerun over ``--mark-mm`` at the same points and run counts (seeds 3000 on). Issue 44: lab 3's 40 mm roll
was widened 6x (docs/waves.md, "The bed roll over its first 40 mm"). The emulator is the waves' own, with their
settings; ``_grouped`` and ``SD_UPPER`` are history matching's.

Usage: python -m bench.roll_emulator_at_lab [--lab-seed 3] [--truth 0.49,0.56,0.115] [--cache /work/runs/lab-cache]
       [--mark-mm 30]
"""
import argparse

import numpy as np

from bench.waves_lab import JOINT_READINGS, STEEL, lab_measurements, lab_truth
from calibration import Runner
from calibration.data.experiment import Experiment
from calibration.data.params import bean_bean_base, steel_values
from calibration.stats.history_matching import SD_UPPER, _grouped
from calibration.stats.mean_emulator import ConditionEmulator, heldout_errors, heldout_variance_scale
from calibration.waves.calibrate import FACTORS, match_bean_waves
from rigs.bed_roll import BedRollRig


def fit_report(label, fit, thetas, groups, log):
    em = fit(thetas, groups)
    errs, _ = heldout_errors(fit, thetas, groups, log, em.run_sd_)
    z = [e / np.sqrt(v + own) for e, v, own in errs]
    print(f"{label}: run sd {em.run_sd_:.4f}, held-out scale {heldout_variance_scale(errs):.2f}, "
          f"worst |z| {max(map(abs, z)):.2f}")
    for k in np.argsort(-np.abs(z))[:4]:
        logs = np.log(groups[k])
        print(f"   {np.round(thetas[k], 3)}  z {z[k]:+.2f}  mean log t {logs.mean():.3f}  sd {logs.std(ddof=1):.3f}"
              f"  n {len(logs)}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lab-seed", type=int, default=3)
    parser.add_argument("--truth", default="0.49,0.56,0.115")
    parser.add_argument("--cache", default="/work/runs/lab-cache")
    parser.add_argument("--mark-mm", type=float, default=30.0, help="the other mark, mm down the bed")
    args = parser.parse_args(argv)
    runner = Runner(args.cache, jobs=1, progress=False)
    truth = tuple(float(v) for v in args.truth.split(","))
    meas, _ = lab_measurements(lab_truth(truth), runner, lab_seed=args.lab_seed, preset="paper",
                               tests=("bed_drop", "bed_roll", "bed_slide"), readings=JOINT_READINGS)
    m = match_bean_waves(Experiment.paper(), STEEL, runner, preset="paper", measurements=meas, seed=0).match
    target = next(t for t in m.targets if t.name.startswith("bed_roll"))
    points, values = m.all_runs()
    runs = [v[target.name] for v in values]
    ok = [i for i, r in enumerate(runs) if r]
    thetas, groups = _grouped(points[ok], [runs[i] for i in ok])

    def fit(a, b):
        return ConditionEmulator(m.names, m.bounds, transform_log=target.log, seed=0).fit(a, b, sd_upper=SD_UPPER)

    fit_report(f"the lab's mark, {len(thetas)} design points", fit, thetas, groups, target.log)
    base = bean_bean_base(steel_values(STEEL))
    rig = BedRollRig(run_mm=args.mark_mm)
    other = []
    for p, g in zip(thetas, groups):
        params = base.with_values(dict(zip(FACTORS, map(float, p))))
        obs = [rig.run(params, seed=3000 + r) for r in range(len(g))]
        failed = [o.reason for o in obs if not o.ok]
        if failed:
            print(f"   {np.round(p, 3)}: {len(failed)} of {len(g)} rolls over {args.mark_mm:g} mm failed ({failed[0]})")
        other.append([o.values["roll_time_s"] for o in obs if o.ok])
    fit_report(f"{args.mark_mm:g} mm at the same points and run counts", fit, thetas, other, target.log)


if __name__ == "__main__":
    main()
