"""A warm diagnosis's wall time with one BLAS thread (the package's default, calibration/stats/blas.py) against
OpenBLAS's own threads, quiet and beside a busy core (what a test worker or a run worker does to it).

The set: tests/test_diagnose.py's six one-sphere rolls with hidden viscous rolling resistance (5 replicates, lab
seed 4), the suite's five candidates. The first diagnosis fills the cache; every timed one reads its runs back,
so what is timed is the screen, the emulators' fits and the model fits. Medians of --repeats runs a setting,
alternating the settings.

Usage: python -m bench.bench_fit_speed [--repeats 5] [--cache DIR]
"""
import argparse
import multiprocessing
import statistics
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

from calibration import diagnose
from calibration.run.runner import Runner
from tests.helpers import BASE, CANDIDATES, ROLLS, SPHERE, one_sphere_lab


def _spin(stop):
    while not stop.is_set():
        pass


def _diagnose(meas, cache, blas_threads):
    """One diagnosis with ``blas_threads`` BLAS threads (None: OpenBLAS's default), bypassing the package's own
    limit (diagnose's ``__wrapped__``)."""
    run = diagnose.__wrapped__
    with threadpool_limits(limits=blas_threads, user_api="blas"):
        t = time.perf_counter()
        report = run(meas, BASE, Runner(cache, jobs=2, progress=False), candidates=CANDIDATES, repeats=1,
                     per_axis=4, seed=0, setup_overrides=SPHERE)
        return time.perf_counter() - t, report.verdict, report.best


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cache", default="/tmp/bench-fit-speed-cache")
    args = parser.parse_args()
    cache = Path(args.cache)
    truth = BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0})
    meas = one_sphere_lab(truth, ROLLS, 5, 4, cache)
    print("warm-up (fills the cache):", _diagnose(meas, cache, 1))
    for load in ("quiet", "one busy core"):
        stop = multiprocessing.Event()
        spinner = multiprocessing.Process(target=_spin, args=(stop,)) if load != "quiet" else None
        if spinner:
            spinner.start()
        times = {1: [], None: []}
        verdicts = set()
        for _ in range(args.repeats):
            for threads in times:
                seconds, verdict, best = _diagnose(meas, cache, threads)
                times[threads].append(seconds)
                verdicts.add((verdict, best))
        if spinner:
            stop.set()
            spinner.join()
        one, default = statistics.median(times[1]), statistics.median(times[None])
        print(f"{load}: one BLAS thread median {one:.2f} s {sorted(round(t, 2) for t in times[1])}; "
              f"OpenBLAS default median {default:.2f} s {sorted(round(t, 2) for t in times[None])}; "
              f"ratio {default / one:.2f}; verdicts {sorted(verdicts, key=str)}")


if __name__ == "__main__":
    main()
