"""Repeats and grids of one rig: what `beancal run` and `beancal sweep` do, as library functions.

``repeat`` runs one setup with consecutive seeds and summarises every observable; ``sweep`` runs a full grid of
dotted keys (parameters or setup) x seeds and summarises each point. Both go through the Runner, so they are
cached, parallel and resumable like every other batch.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

from beans.atomic import write_atomically
from calibration.data.keyvalue import parse_pairs
from calibration.data.setups import build
from calibration.data.tables import rows_to_csv
from calibration.errors import InputError
from calibration.run.runner import Runner, Runs, RunSpec
from calibration.stats.rules import summarize
from rigs import RIGS, Rig
from rigs.contract import package_version


def parse_vary(text: str) -> tuple[str, list[float]]:
    """``KEY=LO:HI:N`` -> (key, N values from LO to HI inclusive). Errors name the spec and what is allowed."""
    form, example = "KEY=LO:HI:N", "bean_steel.restitution=0.3:0.6:7"

    def levels(raw: str) -> list[float]:
        parts = raw.split(":")
        if len(parts) != 3:
            raise InputError(f"--vary {text!r}: {raw!r} is not LO:HI:N; expected {form}, e.g. {example}")
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            raise InputError(f"--vary {text!r}: LO and HI must be numbers; expected {form}, e.g. {example}") from None
        if not parts[2].strip().isdigit() or int(parts[2]) < 1:
            raise InputError(f"--vary {text!r}: N must be an integer >= 1, got {parts[2]!r}; expected {form}, "
                             f"e.g. {example}")
        n = int(parts[2])
        if hi < lo:
            raise InputError(f"--vary {text!r}: HI ({hi:g}) must not be below LO ({lo:g})")
        if n == 1 and hi != lo:
            raise InputError(f"--vary {text!r}: one level needs LO == HI")
        return [lo] if n == 1 else [lo + (hi - lo) * k / (n - 1) for k in range(n)]

    (key, values), = parse_pairs([text], what="--vary", form=form, example=example, value=levels).items()
    return key, values


def _observable_stats(values: list) -> dict:
    s = summarize([v for v in values if v is not None])
    return {"mean": s.mean, "std": s.sd}


@dataclass(frozen=True)
class Repeats:
    """One rig run once per seed: the summary ``beancal run --json`` prints, and the observations themselves."""

    summary: dict
    observations: list = field(repr=False)

    def to_dict(self) -> dict:
        return self.summary

    def _first_with(self, key: str):
        return next((o for o in self.observations if o.ok and o.metadata.get(key)), None)

    def save_heap_image(self, path) -> bool:
        """The first successful repose run's side view, annotated by the image pipeline, at ``path``; False when
        no run has one."""
        from rigs.image import decode_png, measure_repose_angle
        first = self._first_with("side_image_png_b64")
        if first is None:
            return False
        measure_repose_angle(decode_png(first.metadata["side_image_png_b64"]), annotate=path)
        return True

    def save_heap(self, path) -> bool:
        """The first successful repose run's settled heap as CSV (bean centres in mm, orientations as quaternions
        x, y, z, w) at ``path``, written whole; False when no run has one."""
        first = self._first_with("heap")
        if first is None:
            return False
        heap = first.metadata["heap"]
        rows = [{"bean": i, "x_mm": p[0], "y_mm": p[1], "z_mm": p[2], "qx": q[0], "qy": q[1], "qz": q[2], "qw": q[3]}
                for i, (p, q) in enumerate(zip(heap["positions_mm"], heap["orientations_xyzw"]))]
        write_atomically(path, rows_to_csv(rows))
        return True


@dataclass(frozen=True)
class Sweep:
    """A grid of runs: the per-point summary ``beancal sweep`` prints, and the runs."""

    summary: dict
    runs: Runs = field(repr=False)

    def to_dict(self) -> dict:
        return self.summary


def repeat(rig: Rig, params, seeds: list[int], runner: Runner | None = None) -> Repeats:
    """Run ``rig`` once per seed (in this process without a runner) and summarise: the JSON form of
    ``beancal run`` (rig, setup, params, seeds, observables with values, mean and sd, failures, version) and the
    observations themselves (for images and heaps)."""
    if runner is None:
        observations = [rig.run(params, seed=s) for s in seeds]
    else:
        observations = runner.run([RunSpec.of(rig, params, s) for s in seeds]).observations
    observables = {}
    for name in rig.observables:
        values = [o.values[name] if o.ok else None for o in observations]  # None marks a failed run
        observables[name] = {"values": values, **_observable_stats(values)}
    summary = {
        "rig": rig.name, "setup": rig.setup(), "params": params.as_dict(), "seeds": list(seeds),
        "observables": observables,
        "failures": [{"seed": o.seed, "reason": o.reason} for o in observations if not o.ok],
        "wall_s": [o.metadata.get("wall_s") for o in observations],
        **({"phases": [o.metadata.get("phases") for o in observations]}
           if any("phases" in o.metadata for o in observations) else {}),
        "version": package_version(),
    }
    return Repeats(summary, observations)


def sweep(rig_name: str, varies: list[tuple[str, list[float]]], fixed: dict[str, str], runner: Runner, *,
          repeats: int, first_seed: int = 0, out_csv: str | Path | None = None) -> Sweep:
    """A full grid of ``varies`` ((key, levels) pairs) x ``repeats`` seeds, the other keys as ``fixed`` (raw text
    values, as --set gives them). Returns the per-point summary (mean and sd of every observable) with the run
    counts; every run is in ``out_csv``."""
    keys = [k for k, _ in varies]
    if len(set(keys)) != len(keys):
        raise InputError(f"vary: a key is varied twice: {keys}")
    clash = set(keys) & set(fixed)
    if clash:
        raise InputError(f"vary and set both give {sorted(clash)[0]!r}")
    if repeats < 1:
        raise InputError(f"repeats = {repeats}: must be >= 1")
    specs, points = [], []
    for p_index, combo in enumerate(itertools.product(*[vals for _, vals in varies])):
        point = dict(zip(keys, combo))
        try:
            rig, params = build(rig_name, {**fixed, **{k: f"{v:.12g}" for k, v in point.items()}})
        except ValueError as exc:
            raise InputError(str(exc)) from None
        points.append(point)
        specs += [RunSpec.of(rig, params, first_seed + r, point=p_index) for r in range(repeats)]
    runs = runner.run(specs, out_csv=out_csv, label=f"{rig_name} sweep")
    summary = {"rig": rig_name, "points": _point_summaries(rig_name, points, runs)}
    summary.update(out=None if out_csv is None else str(out_csv), runs=len(specs), computed=runs.computed,
                   cached=runs.cached, failed=runs.failed, failure_reasons=runs.failure_reasons(),
                   version=package_version())
    return Sweep(summary, runs)


def _point_summaries(rig_name: str, points: list[dict], runs: Runs) -> list[dict]:
    per_point = []
    for p_index, point in enumerate(points):
        obs = runs.at(p_index)
        ok = [o for o in obs if o.ok]
        entry = {"point": p_index, "values": point, "ok": len(ok), "failed": len(obs) - len(ok)}
        for name in RIGS[rig_name].observables:
            entry[name] = _observable_stats([o.values[name] for o in ok])
        per_point.append(entry)
    return per_point
