"""One BLAS thread for the package's own linear algebra.

Every matrix the statistics handle is small: a fit's covariance over a set's conditions (tens), a condition's
Gaussian process over its design points (tens to a few hundred). OpenBLAS threads such calls anyway, and while
the run workers (or another process) hold the cores its threads wait on each other: on the 2-core machine a warm
diagnosis of six one-sphere rolls took 6.94 s with OpenBLAS's own threads beside a busy core and 2.51 s with one
(quiet: 2.70 and 2.65 s; bench/bench_fit_speed.py, docs/runs-and-speed.md). Simulations run in their own worker processes
and are not affected.
"""
from __future__ import annotations

import functools

from threadpoolctl import threadpool_limits


def one_blas_thread():
    """A context manager holding BLAS to one thread inside it; the previous limits come back after."""
    return threadpool_limits(limits=1, user_api="blas")


def on_one_blas_thread(func):
    """``func`` run inside ``one_blas_thread()`` (the entry points that fit: diagnose, history_match, the CLI)."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with one_blas_thread():
            return func(*args, **kwargs)
    return wrapper
