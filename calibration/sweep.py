"""The sweep runner: any rig over parameter points x repeats, in parallel, cached, resumable.

Every run is pure (rig setup, parameters, seed -> the same numbers), so a finished run is stored under a
content address: the SHA-256 of (rig, setup, params, seed, package version). A sweep first looks up every run
in the cache and computes only the missing ones, in worker processes (joblib, ``jobs``) or on a
dask.distributed cluster (``scheduler``). Each finished run is written to the cache atomically (temporary file,
then rename) and appended to the results CSV as it arrives; when the sweep ends the CSV is rewritten whole, in
the order of the runs, through a temporary file. An interrupted sweep, restarted, redoes nothing that finished.
A failed run is recorded with its reason like any other; it never disappears or becomes a number.
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

from beans import BeanSpec, ContactParams
from beans.atomic import write_atomically  # noqa: F401  (re-exported: the CLI and reports write through it)
from rigs import RIGS
from rigs.contract import package_version


@dataclass(frozen=True)
class RunSpec:
    """One run: a rig's setup, the parameters (dotted keys), a seed, and its point in the sweep."""

    rig: str
    setup: dict
    params: dict
    seed: int
    point: int = 0
    effect_modules: tuple = ()  # user effect files the worker must load first (--effect-module)

    def key(self, version: str | None = None) -> str:
        payload = json.dumps({"rig": self.rig, "setup": self.setup, "params": self.params, "seed": self.seed,
                              "version": version or package_version(), "effect_modules": list(self.effect_modules)},
                             sort_keys=True, default=str)
        return hashlib.sha256(payload.encode()).hexdigest()


def rig_from_setup(rig_name: str, setup: dict):
    """Rebuild a rig from its plain setup (as ``rig.setup()`` gives it)."""
    if rig_name not in RIGS:
        raise ValueError(f"unknown rig {rig_name!r}; allowed: {', '.join(sorted(RIGS))}")
    kwargs = dict(setup)
    bean = BeanSpec(**kwargs.pop("bean")) if "bean" in kwargs else BeanSpec()
    return RIGS[rig_name](bean=bean, **kwargs)


def execute(spec: RunSpec) -> dict:
    """Run one spec (in whatever process or worker) and return the observation as a plain dict."""
    from beans.effects import REGISTRY
    for module in spec.effect_modules:
        if module not in REGISTRY.modules:
            REGISTRY.load_module(module)
    rig = rig_from_setup(spec.rig, spec.setup)
    return rig.run(ContactParams.from_dict(spec.params), seed=spec.seed).as_dict()


class RunCache:
    """Finished runs as JSON files named by their content address."""

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)

    def _path(self, key: str) -> Path:
        return self.directory / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict | None:
        path = self._path(key)
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text())
        except (OSError, json.JSONDecodeError):
            return None  # unreadable entry: recompute rather than trust it

    def put(self, key: str, observation: dict) -> None:
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, json.dumps(observation))


def flatten_setup(setup: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in setup.items():
        if isinstance(v, dict):
            out.update(flatten_setup(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def observation_row(spec: RunSpec, obs: dict, observables: Iterable[str]) -> dict:
    row = {"rig": spec.rig, "point": spec.point, "seed": spec.seed, "status": obs["status"],
           "reason": obs["reason"], "wall_s": round(obs.get("metadata", {}).get("wall_s", float("nan")), 4),
           "version": obs["version"]}
    row.update(spec.params)
    row.update(flatten_setup(spec.setup))
    for name in observables:
        row[name] = obs["values"].get(name, "")
    return row


def rows_to_csv(rows: list[dict]) -> str:
    if not rows:
        return ""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


@dataclass
class SweepResult:
    specs: list[RunSpec]
    observations: list[dict]
    computed: int
    cached: int
    rows: list[dict] = field(default_factory=list)

    @property
    def failed(self) -> int:
        return sum(o["status"] != "ok" for o in self.observations)

    def failure_reasons(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for o in self.observations:
            if o["status"] != "ok":
                out[o["reason"]] = out.get(o["reason"], 0) + 1
        return out


def _local_results(pending: list[tuple[int, RunSpec]], jobs: int):
    if jobs == 1:
        for i, spec in pending:
            yield i, execute(spec)
        return
    from joblib import Parallel, delayed
    # Unordered: each run is reported (and cached) as soon as it finishes.
    yield from Parallel(n_jobs=jobs, return_as="generator_unordered")(
        delayed(_indexed_execute)(i, spec) for i, spec in pending)


def _indexed_execute(i: int, spec: RunSpec):
    return i, execute(spec)


def _dask_results(pending: list[tuple[int, RunSpec]], scheduler: str):
    from distributed import Client, as_completed
    with Client(scheduler, timeout="30s") as client:
        futures = client.map(_indexed_execute, [i for i, _ in pending], [s for _, s in pending], pure=False)
        for future in as_completed(futures):
            yield future.result()


def run_sweep(specs: list[RunSpec], *, cache: RunCache, out_csv: str | Path | None = None, jobs: int | None = None,
              scheduler: str | None = None, progress: bool = True,
              on_result: Callable[[int, dict], None] | None = None) -> SweepResult:
    """Run every spec (from the cache where possible) and return the observations in spec order.

    Parameters
    ----------
    specs : the runs, all of one rig.
    cache : where finished runs are kept.
    out_csv : the tidy results file (one row a run); None for none.
    jobs : worker processes for local runs (default: all cores); ignored with ``scheduler``.
    scheduler : a dask.distributed scheduler address (tcp://HOST:PORT) to send the runs to instead.
    on_result : called with (index, observation) after each computed run is stored (tests use it).
    """
    if not specs:
        raise ValueError("the sweep has no runs")
    rigs = {s.rig for s in specs}
    if len(rigs) != 1:
        raise ValueError(f"a sweep runs one rig, got {sorted(rigs)}")
    observables = RIGS[specs[0].rig].observables
    version = package_version()
    keys = [s.key(version) for s in specs]
    observations: list[dict | None] = [cache.get(k) for k in keys]
    pending = [(i, s) for i, s in enumerate(specs) if observations[i] is None]
    cached = len(specs) - len(pending)
    jobs = jobs or os.cpu_count() or 1

    append = None
    if out_csv is not None and pending:
        out_csv = Path(out_csv)
        out_csv.parent.mkdir(parents=True, exist_ok=True)
        done_rows = [observation_row(specs[i], o, observables) for i, o in enumerate(observations) if o is not None]
        write_atomically(out_csv, rows_to_csv(done_rows) if done_rows else "")
        header_needed = not done_rows
        append = open(out_csv, "a", newline="")
    computed = 0
    try:
        from tqdm import tqdm
        bar = tqdm(total=len(specs), initial=cached, disable=not progress, unit="run",
                   desc=f"{specs[0].rig} sweep", dynamic_ncols=True)
        results = _dask_results(pending, scheduler) if scheduler else _local_results(pending, jobs)
        for i, obs in results:
            cache.put(keys[i], obs)
            observations[i] = obs
            computed += 1
            if append is not None:
                row = observation_row(specs[i], obs, observables)
                text = rows_to_csv([row])
                append.write(text if header_needed else text.split("\n", 1)[1])
                append.flush()
                header_needed = False
            bar.update(1)
            if on_result is not None:
                on_result(i, obs)
        bar.close()
    finally:
        if append is not None:
            append.close()
    rows = [observation_row(s, o, observables) for s, o in zip(specs, observations)]
    if out_csv is not None:
        write_atomically(out_csv, rows_to_csv(rows))
    return SweepResult(specs=specs, observations=observations, computed=computed, cached=cached, rows=rows)


def grid_specs(rig, params: ContactParams, points: list[dict[str, float]], repeats: int,
               first_seed: int = 0) -> list[RunSpec]:
    """Specs for ``points`` (each a dict of dotted parameter values) x ``repeats`` seeds on one rig."""
    specs = []
    for p_index, point in enumerate(points):
        p = params.with_values(point)
        for r in range(repeats):
            specs.append(RunSpec(rig=rig.name, setup=rig.setup(), params=p.as_dict(), seed=first_seed + r,
                                 point=p_index, effect_modules=tuple(_loaded_modules())))
    return specs


def _loaded_modules() -> list[str]:
    from beans.effects import REGISTRY
    return list(REGISTRY.modules)


def parse_vary(text: str) -> tuple[str, list[float]]:
    """``KEY=LO:HI:N`` -> (key, N values from LO to HI inclusive). Errors name the spec and what is allowed."""
    key, sep, rng = text.partition("=")
    parts = rng.split(":")
    if not sep or not key.strip() or len(parts) != 3:
        raise ValueError(f"--vary {text!r}: expected KEY=LO:HI:N, e.g. bean_steel.restitution=0.3:0.6:7")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"--vary {text!r}: LO and HI must be numbers") from None
    try:
        n = int(parts[2])
    except ValueError:
        raise ValueError(f"--vary {text!r}: N must be an integer >= 1, got {parts[2]!r}") from None
    if n < 1:
        raise ValueError(f"--vary {text!r}: N must be an integer >= 1, got {n}")
    if hi < lo:
        raise ValueError(f"--vary {text!r}: HI ({hi:g}) must not be below LO ({lo:g})")
    if n == 1 and hi != lo:
        raise ValueError(f"--vary {text!r}: one level needs LO == HI")
    values = [lo] if n == 1 else [lo + (hi - lo) * k / (n - 1) for k in range(n)]
    return key.strip(), values
