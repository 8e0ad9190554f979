"""One wave through a dask.distributed LocalCluster against local worker processes, and the projected wall time
of a full waves calibration on 8, 32 and 128 workers (issue 14).

The batch: N heaps (the small-heaps preset's 250 beans unless --beans) at a Latin hypercube of bean-bean values, as a
wave of `calibrate bean --method waves` sends them; once with joblib workers (`--jobs W`), once through a
LocalCluster of W single-threaded worker processes (`--scheduler`), each from an empty cache of its own, the
same seeds: the angles must agree to the last digit. The projection: waves run one after another and each waits
for its slowest heap, so a calibration of wave sizes n_1..n_k (+ verification v) on W workers takes about
sum_w ceil(n_w / W) x t_heap, with t_heap the measured full-scale heap cost (docs/waves.md: 328 s on a quiet core).

Usage: python -m bench.bench_cluster [--heaps 8] [--workers 2] [--beans 250] [--heap-s 328]
"""
import argparse
import math
import shutil
import tempfile
import time

from beans import ContactPair, ContactParams
from calibration.stats.history_matching import space_filling
from calibration.run.runner import Runner, RunSpec
from calibration.data.setups import build_rig
from calibration.waves.calibrate import WAVE_PRESETS, ascent_box


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--heaps", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--beans", type=int, default=250)
    parser.add_argument("--heap-s", type=float, default=328.0, help="one full-scale heap on a quiet core, s")
    args = parser.parse_args()

    rig = build_rig("repose", {**WAVE_PRESETS["small-heaps"]["repose"], "n_seeds": args.beans})
    base = ContactParams(ContactPair(0.5, 0.5, 0.05), ContactPair(0.445, 0.452, 0.091))
    points = space_filling(args.heaps, ascent_box(), 0)
    keys = ("bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction")
    specs = [RunSpec.of(rig, base.with_values(dict(zip(keys, map(float, p)))), 5000 + i, point=i)
             for i, p in enumerate(points)]

    def timed(**runner_kw):
        cache = tempfile.mkdtemp(prefix="bench-cluster-")
        try:
            t = time.perf_counter()
            runs = Runner(cache, progress=False, **runner_kw).run(specs)
            return time.perf_counter() - t, [o.values.get("repose_deg") for o in runs.observations]
        finally:
            shutil.rmtree(cache, ignore_errors=True)

    local_s, local = timed(jobs=args.workers)
    from distributed import LocalCluster  # noqa: E402  (only this part needs it)
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        dask_s, dask = timed(scheduler=cluster.scheduler_address)
    print(f"{args.heaps} heaps of {args.beans} beans on {args.workers} workers: joblib {local_s:.1f} s, "
          f"LocalCluster {dask_s:.1f} s (ratio {dask_s / local_s:.3f}); same angles: {local == dask}")
    print("angles:", [None if a is None else round(a, 3) for a in local])

    sizes = {"paper waves, heap alone": [8 + 3, 6, 6, 10]}
    for label, stages in sizes.items():
        print(f"projection, {label} (stages {stages} heaps, {sum(stages)} in all, t_heap {args.heap_s:.0f} s):")
        for w in (2, 8, 32, 128):
            rounds = sum(math.ceil(n / w) for n in stages)
            print(f"  {w:>4} workers: {rounds} heap-times, {rounds * args.heap_s / 60:.0f} min")


if __name__ == "__main__":  # dask's worker processes re-import this file: nothing may run on import
    main()
