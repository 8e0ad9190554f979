"""Is the bed roll's time smooth in the bean-bean parameters? A scan across restitution's box at four (static,
rolling friction) corners, the roll timed over 30 and 40 mm (issue 44; docs/waves.md, "The bed roll over its first
40 mm"). Lab 3's waves (truth 0.49, 0.56, 0.115) left rolling friction free because the 40 mm roll's emulator was
widened 6x by held-out errors of up to 6 sds at points 0.05 apart in restitution; this says whether that is the
roll or the emulator. 10 seeded runs a point (seeds 2000-2009), the labs' bean-steel values, the 12-sphere bean;
prints (mark mm, e, mu_s, mu_r), the mean and sd of the reading on the scale every statistic uses (rigs.log_scale:
log time), the failed runs. ~4 min on 2 cores. The output of 2026-12-25: bench/data/roll_smoothness_2026-12-25.txt.

Usage: python -m bench.bench_roll_smoothness
"""
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from bench.waves_lab import STEEL
from calibration.data.params import bean_bean_base, steel_values
from calibration.waves.calibrate import FACTORS
from rigs import log_scale
from rigs.bed_roll import BedRollRig

MARKS_MM = (30.0, 40.0)
RESTITUTIONS = (0.34, 0.385, 0.43, 0.475, 0.52)   # the ascent box's, in quarters
CORNERS = [(mu_s, mu_r) for mu_s in (0.4, 0.55) for mu_r in (0.075, 0.115)]
RUNS, SEED0 = 10, 2000
READING = "roll_time_s"


def scan_point(point: tuple) -> tuple:
    """(point, mean, sd, failed runs) of the reading at (mark mm, e, mu_s, mu_r)."""
    run_mm, e, mu_s, mu_r = point
    params = bean_bean_base(steel_values(STEEL)).with_values(dict(zip(FACTORS, (e, mu_s, mu_r))))
    runs = [BedRollRig(run_mm=run_mm).run(params, seed=SEED0 + s) for s in range(RUNS)]
    values = np.array([o.values[READING] for o in runs if o.ok], float)
    if log_scale(READING):
        values = np.log(values)
    if len(values) < 2:
        return point, float("nan"), float("nan"), RUNS - len(values)
    return point, float(values.mean()), float(values.std(ddof=1)), RUNS - len(values)


def main() -> None:
    points = [(m, e, s, r) for m in MARKS_MM for (s, r) in CORNERS for e in RESTITUTIONS]
    with ProcessPoolExecutor(2) as pool:
        for point, mean, sd, failed in pool.map(scan_point, points):
            print(point, round(mean, 3), round(sd, 3), "failed", failed, flush=True)


if __name__ == "__main__":
    main()
