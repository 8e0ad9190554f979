"""Is the bed roll's time smooth in the bean-bean parameters? A scan across restitution's box at four (static,
rolling friction) corners, the roll timed over 30 and 40 mm (issue 44; docs/waves.md, "The bed roll over its first
40 mm"). Lab 3's waves (truth 0.49, 0.56, 0.115) left rolling friction free because the 40 mm roll's emulator was
widened 6x by held-out errors of up to 6 sds at points 0.05 apart in restitution; this says whether that is the
roll or the emulator. 10 seeded runs a point (seeds 2000-2009), the labs' bean-steel values, the 12-sphere bean;
prints (mark mm, e, mu_s, mu_r), the mean and sd of log time, the failed runs. ~4 min on 2 cores.

Usage: python -m bench.bench_roll_smoothness
"""
import numpy as np
from rigs.bed_roll import BedRollRig
from calibration.data.params import bean_bean_base, steel_values
from calibration.waves.calibrate import FACTORS
from bench.waves_lab import STEEL
from concurrent.futures import ProcessPoolExecutor
base = bean_bean_base(steel_values(STEEL))
ES = (0.34, 0.385, 0.43, 0.475, 0.52)
CASES = [(mu_s, mu_r) for mu_s in (0.4, 0.55) for mu_r in (0.075, 0.115)]
def one(args):
    run_mm, e, mu_s, mu_r = args
    v = base.with_values(dict(zip(FACTORS, (e, mu_s, mu_r))))
    t = [BedRollRig(run_mm=run_mm).run(v, seed=2000 + s) for s in range(10)]
    lt = np.array([np.log(o.values["roll_time_s"]) for o in t if o.ok])
    return args, float(lt.mean()), float(lt.std(ddof=1)), 10 - len(lt)


def main() -> None:
    jobs = [(m, e, s, r) for m in (30.0, 40.0) for (s, r) in CASES for e in ES]
    with ProcessPoolExecutor(2) as ex:
        for args, m, sd, f in ex.map(one, jobs):
            print(args, round(m, 3), round(sd, 3), "failed", f, flush=True)


if __name__ == "__main__":
    main()
