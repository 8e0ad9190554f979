"""The runner: any set of rig runs, in parallel, cached, resumable, returned as typed observations.

Every run is pure (rig setup, parameters, seed -> the same numbers), so a finished run is stored under a
content address: the SHA-256 of (rig, setup, params, seed, package version, the source of the code that
computes a run -- beans/ and rigs/ -- and PyBullet's version, and the content of any user effect module). A cache
made by other code, or before an effect file was edited, is never served. Each entry carries the SHA-256 of its
own payload and the run it answers: an edited or truncated entry, or one of another run, is recomputed. The runner
first looks up every run in the cache and computes only the missing ones, in worker processes (joblib, ``jobs``)
or on a dask.distributed cluster (``scheduler``). Each finished run is written to the cache atomically
(temporary file, then rename) and appended to the results CSV as it arrives; when the batch ends the CSV is
rewritten whole, in the order of the runs, through a temporary file. An interrupted batch, restarted, redoes
nothing that finished. A failed run is recorded with its reason like any other; it never disappears or becomes
a number.

``RunSpec.of(rig, params, seed)`` is the one place a run is described; ``Runner.run(specs)`` the one place
runs happen.
"""
from __future__ import annotations

import os
import re
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator

from beans.atomic import write_atomically
from calibration.data.tables import rows_to_csv
from calibration.errors import InputError
from calibration.log import logger
from calibration.run.cache import RunCache
from calibration.run.spec import RunSpec, execute, grid_specs, read_as_bench  # noqa: F401  (grid_specs: re-exported)
from rigs import RIGS, Observation
from rigs.contract import package_version

CACHE_ENV = "BEANCAL_CACHE"
_SCHEDULER = re.compile(r"^(?:(?:tcp|tls|ws|wss|ucx)://)?[A-Za-z0-9.\-]+:\d{1,5}$|^(?:(?:tcp|tls|ws|wss|ucx)://)?\[[0-9a-fA-F:]+\]:\d{1,5}$")
CACHE_HELP = (f"run cache directory (default: ${CACHE_ENV} if set, else .beancal-cache in the working directory; "
              "finished runs are kept by content, so a rerun or an interrupted command restarted redoes nothing, "
              "and commands share the runs they have in common)")


def default_cache_dir() -> Path:
    """Where runs are cached unless told otherwise: $BEANCAL_CACHE, else .beancal-cache in the working directory."""
    return Path(os.environ.get(CACHE_ENV) or ".beancal-cache")


def flatten_setup(setup: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in setup.items():
        if isinstance(v, dict):
            out.update(flatten_setup(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def observation_row(spec: RunSpec, obs: Observation, observables: Iterable[str]) -> dict:
    """One CSV row: the run's identity, status, parameters, setup and observables."""
    row = {"rig": spec.rig, "point": spec.point, "seed": spec.seed, "status": obs.status,
           "reason": obs.reason, "wall_s": round(obs.metadata.get("wall_s", float("nan")), 4),
           "version": obs.version}
    row.update(spec.params)
    row.update(flatten_setup(spec.setup))
    for name in observables:
        row[name] = obs.values.get(name, "")
    return row


def batch_columns(specs: list[RunSpec]) -> list[str]:
    """The results CSV's columns for a batch, known before any run: identity, every spec's parameters and
    setup keys, then the rigs' observables (so rows appended as runs finish line up with the header)."""
    cols = dict.fromkeys(("rig", "point", "seed", "status", "reason", "wall_s", "version"))
    for s in specs:
        cols.update(dict.fromkeys(s.params))
    for s in specs:
        cols.update(dict.fromkeys(flatten_setup(s.setup)))
    cols.update(dict.fromkeys(batch_observables(specs)))
    return list(cols)


def batch_observables(specs: list[RunSpec]) -> tuple[str, ...]:
    """Every observable of the rigs in a batch, in the order the rigs first appear."""
    out: dict[str, None] = {}
    for rig in dict.fromkeys(s.rig for s in specs):
        out.update(dict.fromkeys(RIGS[rig].observables))
    return tuple(out)


@dataclass
class Runs:
    """The observations of a batch, in the order of its specs, and how they were obtained."""

    specs: list[RunSpec]
    observations: list[Observation]
    computed: int
    cached: int

    @property
    def failed(self) -> int:
        return sum(not o.ok for o in self.observations)

    def failure_reasons(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for o in self.observations:
            if not o.ok:
                out[o.reason] = out.get(o.reason, 0) + 1
        return out

    def at(self, point: int) -> list[Observation]:
        """Every observation (ok or failed) of one point, in seed order."""
        return [o for s, o in zip(self.specs, self.observations) if s.point == point]

    def values(self, point: int, observable: str) -> list[float]:
        """The successful runs' values of one observable at one point."""
        return [float(o.values[observable]) for o in self.at(point) if o.ok]

    def failures(self) -> list[dict]:
        """{point, seed, reason} of every failed run."""
        return [{"point": s.point, "seed": s.seed, "reason": o.reason}
                for s, o in zip(self.specs, self.observations) if not o.ok]

    def rows(self) -> list[dict]:
        observables = batch_observables(self.specs)
        return [observation_row(s, o, observables) for s, o in zip(self.specs, self.observations)]

    def csv_text(self) -> str:
        return rows_to_csv(self.rows(), batch_columns(self.specs))


@dataclass(frozen=True)
class Runner:
    """Where and how runs happen: the cache, local worker processes or a Dask cluster, progress bars.

    cache : finished runs are kept here (a RunCache or a directory).
    jobs : worker processes for local runs (default: all cores); ignored with ``scheduler``.
    scheduler : a dask.distributed scheduler address (tcp://HOST:PORT) to send the runs to instead.
    progress : show a progress bar per batch.
    """

    cache: RunCache
    jobs: int | None = None
    scheduler: str | None = None
    progress: bool = True

    def __post_init__(self):
        if not isinstance(self.cache, RunCache):
            object.__setattr__(self, "cache", RunCache(self.cache))
        if self.jobs is not None and (not isinstance(self.jobs, int) or self.jobs < 1):
            raise ValueError(f"jobs = {self.jobs!r}: must be an integer >= 1 (or None for all cores)")
        # Checked here, not when a run first needs the cluster: a batch found whole in the cache reaches no
        # cluster, and a mistyped address must not pass for a working one.
        if self.scheduler is not None and not _SCHEDULER.match(self.scheduler):
            raise ValueError(f"scheduler = {self.scheduler!r}: must be a dask.distributed address, "
                             "[tcp|tls|ws|wss|ucx]://HOST:PORT (e.g. tcp://10.0.0.5:8786)")

    def quiet(self) -> "Runner":
        """The same runner without progress bars (for the many small batches of an emulator design)."""
        return Runner(self.cache, self.jobs, self.scheduler, progress=False)

    def run(self, specs: list[RunSpec], *, out_csv: str | Path | None = None, label: str | None = None,
            on_result: Callable[[int, Observation], None] | None = None) -> Runs:
        """Run every spec (from the cache where possible) and return the observations in spec order.

        specs : the runs (of one rig or several: a wave of a joint calibration runs heaps and bed tests together,
            so the workers never wait between rigs); the CSV has every rig's observables, empty where not its own.
        out_csv : the tidy results file (one row a run); None for none.
        label : the progress bar's text (default "RIG runs").
        on_result : called with (index, observation) after each computed run is stored (tests use it).
        """
        if not specs:
            raise ValueError("the batch has no runs")
        observables = batch_observables(specs)
        columns = batch_columns(specs)
        label = label or " + ".join(dict.fromkeys(s.rig for s in specs)) + " runs"
        version = package_version()
        # What the engine runs and caches is each spec's physical run; what the caller gets back (and the CSV
        # shows) is that run as the spec's bench reads it (a reading offset), so readings share their runs.
        bench_specs, specs = specs, [s.physical() for s in specs]
        keys = [s.key(version) for s in specs]
        observations: list[Observation | None] = [self.cache.get(k, s) for k, s in zip(keys, specs)]
        pending, copies = _runs_to_compute(specs, keys, observations)
        cached = len(specs) - len(pending) - sum(len(c) for c in copies.values())

        append = partial = None
        if out_csv is not None and pending:
            # Runs are appended as they finish to OUT.partial, never to OUT itself: an interrupted batch leaves a
            # file whose name says it is unfinished, and OUT appears (whole, through a rename) only at the end.
            out_csv = Path(out_csv)
            partial = out_csv.with_name(out_csv.name + ".partial")
            done_rows = [observation_row(bench_specs[i], read_as_bench(bench_specs[i], o), observables)
                         for i, o in enumerate(observations) if o is not None]
            write_atomically(partial, rows_to_csv(done_rows, columns))
            header_needed = not done_rows
            append = open(partial, "a", newline="")
        computed = 0
        try:
            from tqdm import tqdm
            # A batch found whole in the cache gets one line, not a bar drawn twice.
            bar = tqdm(total=len(specs), initial=cached, disable=not self.progress or not pending, unit="run",
                       desc=label, dynamic_ncols=True)
            if self.progress and not pending:
                logger.info(f"{label}: {len(specs)} runs, all from the cache")
            if not pending:
                results = iter(())  # everything cached: no workers, no cluster to reach
            elif self.scheduler:
                results = _dask_results(pending, self.scheduler)
            else:
                results = _local_results(pending, self.jobs or os.cpu_count() or 1)
            for i, obs in results:
                self.cache.put(keys[i], obs)
                computed += 1
                for j in (i, *copies.get(i, ())):
                    observations[j] = obs
                    read = read_as_bench(bench_specs[j], obs)
                    if append is not None:
                        text = rows_to_csv([observation_row(bench_specs[j], read, observables)], columns)
                        append.write(text if header_needed else text.split("\n", 1)[1])
                        append.flush()
                        header_needed = False
                    bar.update(1)
                    if on_result is not None:
                        on_result(j, read)
            bar.close()
        finally:
            if append is not None:
                append.close()
        runs = Runs(specs=bench_specs, observations=[read_as_bench(b, o) for b, o in zip(bench_specs, observations)],
                    computed=computed, cached=cached)
        if out_csv is not None:
            write_atomically(out_csv, runs.csv_text())
            if partial is not None:
                partial.unlink(missing_ok=True)
        return runs


def _runs_to_compute(specs: list[RunSpec], keys: list[str], observations: list) -> tuple[list, dict[int, list[int]]]:
    """The runs a batch must compute, as (index, spec), and {index: the later indices that ask for the same run}.
    The same run asked twice in one batch (two observables of one heap matched as two tests) is computed once:
    the first of each content address runs, the others take its observation; a run in the cache runs not at all."""
    first: dict[str, int] = {}
    copies: dict[int, list[int]] = {}
    pending = []
    for i, s in enumerate(specs):
        if observations[i] is not None:
            continue
        if keys[i] in first:
            copies.setdefault(first[keys[i]], []).append(i)
        else:
            first[keys[i]] = i
            pending.append((i, s))
    return pending, copies


def _indexed_execute(i: int, spec: RunSpec) -> tuple[int, Observation]:
    return i, execute(spec)


def _exit_with_parent(parent_pid: int) -> None:
    """Worker initializer: end this worker within a second of its parent's death. A killed parent (kill -9, a
    closed terminal) cannot tell joblib's loky workers to stop, and they would go on with the queued runs and
    then idle for loky's 300 s timeout, two processes holding cores and memory for nothing."""
    import threading

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name="beancal-parent-watch").start()


# loky restarts a worker whose memory grew by more than 300 MB since it started (its memory-leak guard), once the
# worker's run is done and returned; a 1000-bean heap grows a worker by more than that (the process peaks at ~620
# MB), so every full-scale heap restarts one and loky warns that "a worker stopped while some jobs were given to
# the executor". Nothing is lost (checked: every heap's result arrives, and the queued runs go to the new worker),
# so the warning, which a user can do nothing about, is not shown.
warnings.filterwarnings("ignore", message="A worker stopped while some jobs were given to the executor",
                        category=UserWarning)


def _local_results(pending: list[tuple[int, RunSpec]], jobs: int) -> Iterator[tuple[int, Observation]]:
    if jobs == 1 or len(pending) == 1:  # one run: no worker process to start
        for i, spec in pending:
            yield i, execute(spec)
        return
    from joblib import Parallel, delayed, parallel_config
    # Unordered: each run is reported (and cached) as soon as it finishes.
    with parallel_config(backend="loky", initializer=_exit_with_parent, initargs=(os.getpid(),)):
        yield from Parallel(n_jobs=jobs, return_as="generator_unordered")(
            delayed(_indexed_execute)(i, spec) for i, spec in pending)


def _dask_results(pending: list[tuple[int, RunSpec]], scheduler: str) -> Iterator[tuple[int, Observation]]:
    from distributed import Client, as_completed
    try:
        client = Client(scheduler, timeout="30s")
    except (OSError, ValueError, TypeError) as exc:
        raise InputError(f"scheduler {scheduler!r}: cannot reach a dask.distributed scheduler there "
                         f"({type(exc).__name__}: {exc}); start one with `dask scheduler` and give its "
                         "tcp://HOST:PORT") from None
    with client:
        futures = client.map(_indexed_execute, [i for i, _ in pending], [s for _, s in pending], pure=False)
        for future in as_completed(futures):
            yield future.result()
