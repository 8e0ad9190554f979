"""Bean-bean calibration by history matching on the repose rig (``calibrate bean --method waves``).

Where the paper's method (calibration/bean_bean.py) spends most of its heaps on replicates of a few design points
and reports one optimum, this uses every heap it runs for one emulator of the mean angle over (restitution,
static friction, rolling friction) and reports what the angle can tell: the set of parameter combinations it
does not rule out (calibration/history_matching.py), the combinations the angle pins and the ones it leaves
free, and a point inside the set, verified with fresh seeds.

Each wave is one batch through the Runner (parallel, cached, resumable; on a dask cluster with --scheduler).
Seeds: wave w (0-based), run i uses seed 5000 + 1000 w + i; the verification 9000, 9001, ...; every run has its
own seed (no common random numbers: at a design step apart, heaps with the same fill seed are not yet known to
correlate, and the emulator takes the runs as independent).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from beans import ContactPair, ContactParams
from beans.atomic import write_atomically
from calibration.bean_bean import FACTORS, OBSERVABLE
from calibration.errors import CalibrationFailure, InputError
from calibration.experiment import Experiment
from calibration.history_matching import CUTOFF, history_match, point_answer, principal_axes
from calibration.paper import paper_data
from calibration.runner import Runner, RunSpec
from calibration.setups import build_rig
from rigs.contract import package_version

WAVE_SEED0 = 5000
VERIFY_SEED0 = 9000
SHORT = {"bean_bean.restitution": "restitution", "bean_bean.static_friction": "static friction",
         "bean_bean.rolling_friction": "rolling friction"}
# What a bench can measure to pin a parameter the angle leaves free (the bean-bed rigs of this package).
OTHER_TEST = {"bean_bean.restitution": "a drop on a bean bed (rig bed_drop)",
              "bean_bean.static_friction": "a sled on a bean bed (rig bed_slide)",
              "bean_bean.rolling_friction": "a second heap test (another tube or lift speed)"}
FREE_SHARE = 0.8  # a parameter whose plausible range spans this much of its box is left free by the angle

WAVE_PRESETS = {
    # Full scale: 8 + 3 replicates, then 6 and 6 points, and 10 verification heaps: ~33 heaps, ~2 h on 2 cores.
    "paper": {"repose": {}, "wave_sizes": (8, 6, 6), "verify_repeats": 10},
    # 250-bean heaps: a demonstration of the method (these heaps stand ~5 deg flatter than full scale).
    "fast": {"repose": {"n_seeds": 250, "solver_iterations": 20}, "wave_sizes": (8, 6, 6), "verify_repeats": 4},
}


@dataclass(frozen=True)
class WavesCalibration:
    preset: str
    measured_deg: float
    setup: dict
    steel: dict
    params: dict
    point_rule: str
    set: dict
    identifiability: dict
    verification: dict
    waves: list
    runs: int
    wall_s: float
    stop_reason: str
    failures: list
    notes: list
    settings: dict
    version: str = field(default_factory=package_version)
    plausible: np.ndarray = field(default=None, repr=False, compare=False)
    design: list = field(default_factory=list, repr=False, compare=False)

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("preset", "measured_deg", "setup", "steel", "params", "point_rule", "set",
                                              "identifiability", "verification", "waves", "runs", "wall_s",
                                              "stop_reason", "failures", "notes", "settings", "version")}
        return {"method": "waves", **out}


def ascent_box() -> np.ndarray:
    """The default bounds: the box spanned by the paper's steepest-ascent path (Table 2)."""
    sa = paper_data()["reference"]["steepest_ascent"]
    lo, hi = np.minimum(sa["start"], sa["end"]), np.maximum(sa["start"], sa["end"])
    return np.column_stack([lo, hi]).astype(float)


def identifiability_text(axes: list[dict], ranges: dict, bounds: np.ndarray) -> tuple[list[str], list[str]]:
    """(sentences, free parameters): the pinned combination in natural units, and what the angle leaves free."""
    sentences, free = [], []
    if axes:
        narrow = axes[0]
        # Box-scaled weights to natural units: sum v_i (x_i - lo_i) / w_i.
        coef = {k: v / (bounds[i, 1] - bounds[i, 0]) for i, (k, v) in enumerate(narrow["direction"].items())}
        lead = max(coef, key=lambda k: abs(coef[k]))
        terms = [f"{coef[k] / coef[lead]:+.2f} x {SHORT[k]}" for k in coef if k != lead]
        sentences.append(f"the angle pins roughly {SHORT[lead]} {' '.join(terms)} (the set is {narrow['spread']:.2f} "
                         f"of the box wide across that direction, against {axes[-1]['spread']:.2f} along its widest)")
    for i, (k, (lo, hi)) in enumerate(ranges.items()):
        share = (hi - lo) / (bounds[i, 1] - bounds[i, 0])
        if share >= FREE_SHARE:
            free.append(k)
            sentences.append(f"{SHORT[k]} is free over {lo:.3g}-{hi:.3g} ({share:.0%} of its range): measure it "
                             f"another way, e.g. {OTHER_TEST[k]}")
    return sentences, free


def calibrate_bean_waves(experiment: Experiment, steel: dict, runner: Runner, *, preset: str = "fast", out_dir=None,
                         overrides: dict | None = None, seed: int = 0, bench_sd_deg: float | None = None,
                         bench_repeats: int = 10) -> WavesCalibration:
    """History-match the bean-bean parameters to the bench angle, then verify a point of the set.

    bench_sd_deg : standard error of the bench's mean angle; None: the model's run scatter / sqrt(bench_repeats)
        (the paper states no spread for its 31.28 deg).
    overrides : {"repose": {...}, "wave_sizes": (...), "verify_repeats": n, "bounds": [[lo, hi]] * 3}.
    """
    if preset not in WAVE_PRESETS:
        raise InputError(f"preset = {preset!r}: must be one of {', '.join(WAVE_PRESETS)}")
    started = time.perf_counter()
    cfg = {**WAVE_PRESETS[preset], **(overrides or {})}
    cfg["repose"] = {**WAVE_PRESETS[preset]["repose"], **(overrides or {}).get("repose", {})}
    bounds = np.asarray(cfg.get("bounds", ascent_box()), float)
    measured = experiment.number("bench.repose.repose_deg")
    rig = build_rig("repose", {**experiment.repose_setup(), **cfg["repose"]}, bean=experiment.bean)
    missing = [k for k in ("bean_steel.restitution", "bean_steel.static_friction", "bean_steel.rolling_friction")
               if k not in steel]
    if missing:
        raise InputError(f"steel values: missing {', '.join(missing)}")
    base = ContactParams(bean_bean=ContactPair(0.5, 0.5, 0.05), bean_steel=ContactPair(
        float(steel["bean_steel.restitution"]), float(steel["bean_steel.static_friction"]),
        float(steel["bean_steel.rolling_friction"]))).with_values(
        {k: v for k, v in steel.items() if k.startswith("effects.")})
    failures: list[dict] = []
    design: list[dict] = []

    def specs_at(points, seed0):
        return [RunSpec.of(rig, base.with_values(dict(zip(FACTORS, map(float, p)))), seed0 + i, point=i)
                for i, p in enumerate(points)]

    def simulate(points, wave):
        runs = runner.run(specs_at(points, WAVE_SEED0 + 1000 * wave),
                          out_csv=None if out_dir is None else out_dir / f"runs-wave{wave + 1}.csv",
                          label=f"repose wave {wave + 1}")
        values = []
        for i, p in enumerate(points):
            v = runs.values(i, OBSERVABLE)
            values.append(v[0] if v else None)
            design.append({"wave": wave + 1, "params": dict(zip(FACTORS, map(float, p))),
                           "seed": WAVE_SEED0 + 1000 * wave + i, "angle_deg": v[0] if v else None})
        failures.extend({"stage": f"wave {wave + 1}", **f} for f in runs.failures())
        return values

    try:
        match = history_match(simulate, FACTORS, bounds, measured, obs_sd=bench_sd_deg, obs_repeats=bench_repeats,
                              wave_sizes=tuple(cfg["wave_sizes"]), seed=seed)
    except ValueError as exc:
        raise CalibrationFailure(f"waves: {exc}") from None
    notes: list[str] = []
    if not len(match.plausible):
        raise CalibrationFailure(f"waves: {match.stop_reason}; the bench angle {measured} deg is out of the model's "
                                 "reach inside the bounds (widen them, or the model lacks an effect)")
    point, rule = point_answer(match)
    params = {**{k: float(v) for k, v in steel.items()}, **dict(zip(FACTORS, map(float, point)))}
    n_verify = int(cfg["verify_repeats"])
    vruns = runner.run(specs_at([point] * n_verify, VERIFY_SEED0),
                       out_csv=None if out_dir is None else out_dir / "runs-verification.csv",
                       label="repose verification")
    angles = [v for i in range(n_verify) for v in vruns.values(i, OBSERVABLE)]
    failures.extend({"stage": "verification", **f} for f in vruns.failures())
    if len(angles) < 2:
        raise CalibrationFailure(f"waves: only {len(angles)} of {n_verify} verification heaps succeeded")
    mean, sd = float(np.mean(angles)), float(np.std(angles, ddof=1))
    half = float(stats.t.ppf(0.975, len(angles) - 1) * sd / math.sqrt(len(angles)))
    verification = {"mean": mean, "sd": sd, "n": len(angles), "ci95": [mean - half, mean + half],
                    "relative_error": abs(mean - measured) / measured, "angles_deg": angles,
                    "seeds": list(range(VERIFY_SEED0, VERIFY_SEED0 + n_verify))}
    if not verification["ci95"][0] <= measured <= verification["ci95"][1]:
        notes.append(f"the verification's 95 % interval {verification['ci95'][0]:.2f}-{verification['ci95'][1]:.2f} "
                     f"deg misses the bench's {measured} deg: the emulator was wrong at the point (more waves, or a "
                     "discrepancy term)")
    ranges = match.ranges()
    axes = principal_axes(match)
    sentences, free = identifiability_text(axes, ranges, bounds)
    points_csv = None
    if out_dir is not None:
        lines = [",".join([*FACTORS, "implausibility"])]
        lines += [",".join(f"{v:.6g}" for v in (*p, i)) for p, i in zip(match.plausible, match.implausibility)]
        points_csv = str(out_dir / "plausible-points.csv")
        write_atomically(points_csv, "\n".join(lines) + "\n")
    return WavesCalibration(
        preset=preset, measured_deg=measured, setup=rig.setup(), steel=dict(steel), params=params, point_rule=rule,
        set={"fraction": match.fraction, "ranges": ranges, "points_csv": points_csv, "cutoff": CUTOFF,
             "bench_sd_deg": match.obs_sd, "bounds": bounds.tolist()},
        identifiability={"axes": axes, "text": sentences, "free": free},
        verification=verification, waves=[w.as_dict() for w in match.waves],
        runs=len(match.all_runs()[1]) + n_verify, wall_s=time.perf_counter() - started,
        stop_reason=match.stop_reason, failures=failures, notes=notes,
        settings={"wave_sizes": list(cfg["wave_sizes"]), "verify_repeats": n_verify, "seed": seed,
                  "bench_repeats": bench_repeats, "wave_seed0": WAVE_SEED0, "verify_seed0": VERIFY_SEED0},
        plausible=match.plausible, design=design)
