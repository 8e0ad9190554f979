"""Bean-bean calibration by history matching on the repose rig (``calibrate bean --method waves``).

Where the paper's method (calibration/bean_bean.py) spends most of its heaps on replicates of a few design points
and reports one optimum, this uses every heap it runs for one emulator of the mean angle over (restitution,
static friction, rolling friction) and reports what the angle can tell: the set of parameter combinations it
does not rule out (calibration/history_matching.py), the combinations the angle pins and the ones it leaves
free, and a point inside the set, verified with fresh seeds.

With bench measurements of other bean-bean tests (``measurements``: a drop on a bean bed, a sled on a bean bed,
another heap), each is a target of its own, matched jointly with the heap's angle: a point stays in the set only
if it reproduces every one of them. A bed test pins what the heap leaves free (restitution, mostly).

Each wave is one batch through the Runner, heaps and bed tests together (parallel, cached, resumable; on a dask
cluster with --scheduler). Seeds: wave w (0-based), point i, replicate r of a target uses seed
5000 + 1000 w + 100 r + i (a heap target has one replicate: 5000 + 1000 w + i); verification run r 9000 + r.
Every run of a target has its own seed (no common random numbers: at a design step apart two heaps with the same
fill seed correlate only +0.49, BENCHMARKS.md, and the emulator takes the runs as independent).
"""
from __future__ import annotations

import csv
import io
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
from calibration.history_matching import CUTOFF, Target, history_match, point_answer, principal_axes
from calibration.paper import paper_data
from calibration.runner import Runner, RunSpec
from calibration.setups import build_rig
from rigs import RIGS, Rig
from rigs.contract import package_version

WAVE_SEED0 = 5000
VERIFY_SEED0 = 9000
SHORT = {"bean_bean.restitution": "restitution", "bean_bean.static_friction": "static friction",
         "bean_bean.rolling_friction": "rolling friction"}
# What a bench can measure to pin a parameter the angle leaves free (the bean-bed rigs of this package).
OTHER_TEST = {"bean_bean.restitution": ("bed_drop", "a drop on a bean bed (rig bed_drop)"),
              "bean_bean.static_friction": ("bed_slide", "a sled on a bean bed (rig bed_slide)"),
              "bean_bean.rolling_friction": (None, "a second heap test (another tube or lift speed)")}
FREE_SHARE = 0.8  # a parameter whose plausible range spans this much of its box is left free by the angle
# Runs a design point gets for a target of each rig: a heap is the costly run (one); a bed drop (~1 s) scatters
# ~60 % from one run to the next (where on a bed bean the impact falls), a bed slide (~5 s at 10 deg/s) by
# ~10 deg: several runs a point make their emulators' means as sure as the heap's at little cost.
RUNS_PER_POINT = {"repose": 1, "bed_drop": 8, "bed_slide": 4}
ISOTROPIC_SPREAD_RATIO = 0.8  # narrowest / widest spread of the set above which no combination is pinned
MAX_RUNS_PER_POINT = 10    # seeds 100 apart per replicate (module docstring)
MAX_POINTS_PER_WAVE = 100
# Heights and distances are emulated on the log scale (their scatter grows with their size).
LOG_OBSERVABLES = {"rebound_mm", "roll_distance_mm", "heap_height_mm"}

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
    targets: list = field(default_factory=list)
    emulator_check: dict = field(default_factory=dict)
    plausible: np.ndarray = field(default=None, repr=False, compare=False)
    design: list = field(default_factory=list, repr=False, compare=False)
    match: object = field(default=None, repr=False, compare=False)  # the MatchResult (its emulators, contains())

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("preset", "measured_deg", "setup", "steel", "params", "point_rule", "set",
                                              "identifiability", "verification", "waves", "runs", "wall_s",
                                              "stop_reason", "failures", "notes", "settings", "targets", "emulator_check",
                                              "version")}
        return {"method": "waves", **out}


@dataclass(frozen=True)
class MatchedTest:
    """One bench measurement the waves match: the rig and observable that simulate it, and how it is emulated."""

    target: Target
    rig: Rig
    observable: str
    runs_per_point: int

    def as_dict(self) -> dict:
        t = self.target
        return {"name": t.name, "rig": self.rig.name, "observable": self.observable, "measured": t.value,
                "se": t.sd, "repeats": t.repeats, "log_scale": t.log, "runs_per_point": self.runs_per_point}


def matched_tests(experiment: Experiment, repose_overrides: dict, measurements=None,
                  runs_per_point: dict | None = None, bench_sd_deg: float | None = None,
                  bench_repeats: int = 10) -> list[MatchedTest]:
    """The targets of a calibration: the experiment's heap angle, or the heap rows of ``measurements`` in its
    place, then every other group of ``measurements`` (a rig whose beans touch beans: the others do not depend
    on the bean-bean parameters). The first is the primary target (the point is verified on it).

    measurements : a MeasurementSet (calibration.diagnosis.measurements) or None.
    """
    per_point = {**RUNS_PER_POINT, **(runs_per_point or {})}
    unknown = sorted(set(per_point) - set(RUNS_PER_POINT))
    if unknown:
        raise InputError(f"runs per point: rig {unknown[0]!r} is not a bean-bean test the waves match; "
                         f"allowed: {', '.join(sorted(RUNS_PER_POINT))}")
    for rig_name, n in per_point.items():
        if not (isinstance(n, int) and 1 <= n <= MAX_RUNS_PER_POINT):
            raise InputError(f"runs per point for {rig_name} = {n!r}: must be an integer in 1-{MAX_RUNS_PER_POINT}")
    base_repose = {**experiment.repose_setup(), **repose_overrides}
    tests: list[MatchedTest] = []
    groups = dict(measurements.groups) if measurements is not None else {}
    for (cond, obs), values in groups.items():
        cls = RIGS[cond.rig]
        if not cls.bean_bean_contacts:
            allowed = ", ".join(sorted(k for k, c in RIGS.items() if c.bean_bean_contacts))
            raise InputError(f"measurements: {cond.label()} ({obs}): rig {cond.rig!r} has no bean-bean contacts, so it "
                             f"cannot inform the bean-bean parameters; rigs that do: {allowed}")
        if obs not in cls.measured_observables():
            raise InputError(f"measurements: {cond.label()}: observable {obs!r} is not what the bench reads on rig "
                             f"{cond.rig!r} ({', '.join(cls.measured_observables())})")
        values = np.asarray(values, float)
        log = obs in LOG_OBSERVABLES
        if log and not values.mean() > 0:
            raise InputError(f"measurements: {cond.label()} ({obs}): mean {values.mean():g}: must be > 0")
        try:
            rig = build_rig(cond.rig, {**(base_repose if cond.rig == "repose" else {}), **cond.as_dict()},
                            bean=experiment.bean)
        except ValueError as exc:
            raise InputError(f"measurements: {cond.label()}: {exc}") from None
        se = float(values.std(ddof=1) / math.sqrt(len(values))) if len(values) > 1 else None
        tests.append(MatchedTest(Target(f"{cond.label()}: {obs}", float(values.mean()), se, len(values), log),
                                 rig, obs, per_point.get(cond.rig, 1)))
    if not any(t.rig.name == "repose" for t in tests):
        measured = experiment.number("bench.repose.repose_deg")
        rig = build_rig("repose", base_repose, bean=experiment.bean)
        tests.insert(0, MatchedTest(Target(f"repose: {OBSERVABLE} (bench)", measured, bench_sd_deg, bench_repeats),
                                    rig, OBSERVABLE, per_point["repose"]))
    else:
        tests.sort(key=lambda t: t.rig.name != "repose")  # a heap first: the primary target
    return tests


def ascent_box() -> np.ndarray:
    """The default bounds: the box spanned by the paper's steepest-ascent path (Table 2)."""
    sa = paper_data()["reference"]["steepest_ascent"]
    lo, hi = np.minimum(sa["start"], sa["end"]), np.maximum(sa["start"], sa["end"])
    return np.column_stack([lo, hi]).astype(float)


def identifiability_text(axes: list[dict], ranges: dict, bounds: np.ndarray,
                         used: set = frozenset()) -> tuple[list[str], list[str]]:
    """(sentences, free parameters): the pinned combination in natural units, and what the measurements leave
    free (with a test that would pin it, unless its rig is among ``used``)."""
    sentences, free = [], []
    what = "the angle" if len(used) <= 1 else "the measurements"
    if axes and axes[0]["spread"] >= ISOTROPIC_SPREAD_RATIO * axes[-1]["spread"]:
        # As wide across its narrowest axis as along its widest (a box-filling set is 0.29 every way): the
        # narrowest axis is then noise in the sample's principal axes, not a combination that was pinned.
        sentences.append(f"{what} pins no combination of the parameters: the set is about as wide every way "
                         f"({axes[0]['spread']:.2f} of the box across its narrowest axis, {axes[-1]['spread']:.2f} "
                         "along its widest; sd of the plausible points)")
    elif axes:
        narrow = axes[0]
        # Box-scaled weights to natural units: sum v_i (x_i - lo_i) / w_i.
        coef = {k: v / (bounds[i, 1] - bounds[i, 0]) for i, (k, v) in enumerate(narrow["direction"].items())}
        lead = max(coef, key=lambda k: abs(coef[k]))
        terms = [f"{coef[k] / coef[lead]:+.2f} x {SHORT[k]}" for k in coef if k != lead]
        sentences.append(f"{what} {'pins' if len(used) <= 1 else 'pin'} roughly {SHORT[lead]} {' '.join(terms)} (the set is {narrow['spread']:.2f} "
                         f"of the box wide across that direction, against {axes[-1]['spread']:.2f} along its widest)")
    for i, (k, (lo, hi)) in enumerate(ranges.items()):
        share = (hi - lo) / (bounds[i, 1] - bounds[i, 0])
        if share >= FREE_SHARE:
            free.append(k)
            rig, test = OTHER_TEST[k]
            if rig in used:
                sentences.append(f"{SHORT[k]} is free over {lo:.3g}-{hi:.3g} ({share:.0%} of its range) even with "
                                 f"{test}: more replicates of it, or of the heap, would narrow it")
            else:
                sentences.append(f"{SHORT[k]} is free over {lo:.3g}-{hi:.3g} ({share:.0%} of its range): measure it "
                                 f"another way, e.g. {test}")
    return sentences, free


def calibrate_bean_waves(experiment: Experiment, steel: dict, runner: Runner, *, preset: str = "fast", out_dir=None,
                         overrides: dict | None = None, seed: int = 0, bench_sd_deg: float | None = None,
                         bench_repeats: int = 10, measurements=None) -> WavesCalibration:
    """History-match the bean-bean parameters to the bench angle (and any other bean-bean measurements), then
    verify a point of the set.

    bench_sd_deg : standard error of the bench's mean angle; None: the model's run scatter / sqrt(bench_repeats)
        (the paper states no spread for its 31.28 deg).
    measurements : a MeasurementSet of bean-bean tests to match jointly (bed_drop, bed_slide, repose rows; heap
        rows replace the experiment's angle); each group's standard error is its replicates' (one value: as the
        model's scatter).
    overrides : {"repose": {...}, "wave_sizes": (...), "verify_repeats": n, "bounds": [[lo, hi]] * 3,
        "runs_per_point": {rig: n}}.
    """
    if preset not in WAVE_PRESETS:
        raise InputError(f"preset = {preset!r}: must be one of {', '.join(WAVE_PRESETS)}")
    started = time.perf_counter()
    cfg = {**WAVE_PRESETS[preset], **(overrides or {})}
    cfg["repose"] = {**WAVE_PRESETS[preset]["repose"], **(overrides or {}).get("repose", {})}
    bounds = np.asarray(cfg.get("bounds", ascent_box()), float)
    if any(n >= MAX_POINTS_PER_WAVE for n in cfg["wave_sizes"]):
        raise InputError(f"wave_sizes = {tuple(cfg['wave_sizes'])}: each must be below {MAX_POINTS_PER_WAVE}")
    tests = matched_tests(experiment, cfg["repose"], measurements, cfg.get("runs_per_point"), bench_sd_deg,
                          bench_repeats)
    primary = tests[0]
    measured = primary.target.value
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
    n_runs = [0]  # every run made, failed ones included

    def run_batch(points, seed0, stage, csv_name, runs_for=lambda t: t.runs_per_point, stride=100):
        """Every target's runs at every point as one batch; {(target index, point index): [values]}. Run r at
        point i has seed seed0 + stride r + i."""
        specs, where = [], []
        for k, t in enumerate(tests):
            for i, p in enumerate(points):
                values = base.with_values(dict(zip(FACTORS, map(float, p))))
                for r in range(runs_for(t)):
                    specs.append(RunSpec.of(t.rig, values, seed0 + stride * r + i, point=i))
                    where.append((k, i))
        n_runs[0] += len(specs)
        runs = runner.run(specs, out_csv=None if out_dir is None else out_dir / csv_name, label=f"repose {stage}"
                          if len(tests) == 1 else f"{stage} ({len(tests)} tests)")
        out: dict = {}
        for (k, i), spec, obs in zip(where, runs.specs, runs.observations):
            out.setdefault((k, i), [])
            if obs.ok:
                out[(k, i)].append(float(obs.values[tests[k].observable]))
            else:
                failures.append({"stage": stage, "test": tests[k].target.name, "point": i, "seed": spec.seed,
                                 "reason": obs.reason})
        return out

    def simulate(points, wave):
        seed0 = WAVE_SEED0 + 1000 * wave
        got = run_batch(points, seed0, f"wave {wave + 1}", f"runs-wave{wave + 1}.csv")
        results = []
        for i, p in enumerate(points):
            results.append({t.target.name: got[(k, i)] for k, t in enumerate(tests)})
            heap = got[(0, i)]
            design.append({"wave": wave + 1, "params": dict(zip(FACTORS, map(float, p))), "seed": seed0 + i,
                           "angle_deg": heap[0] if heap else None,
                           **({"tests": {t.target.name: got[(k, i)] for k, t in enumerate(tests)}}
                              if len(tests) > 1 else {})})
        return results

    try:
        match = history_match(simulate, FACTORS, bounds, [t.target for t in tests],
                              wave_sizes=tuple(cfg["wave_sizes"]), seed=seed, check_emulators=True)
    except ValueError as exc:
        raise CalibrationFailure(f"waves: {exc}") from None
    notes: list[str] = []
    if not len(match.plausible):
        raise CalibrationFailure(f"waves: {match.stop_reason}; the measurements (the bench angle {measured} deg"
                                 f"{' and the other tests' if len(tests) > 1 else ''}) are out of the model's reach "
                                 "inside the bounds (widen them, or the model lacks an effect)")
    point, rule = point_answer(match)
    params = {**{k: float(v) for k, v in steel.items()}, **dict(zip(FACTORS, map(float, point)))}
    n_verify = int(cfg["verify_repeats"])
    # The heap is verified with n_verify fresh heaps; each other test with n_verify x its runs a point.
    got = run_batch([point], VERIFY_SEED0, "verification", "runs-verification.csv",
                    runs_for=lambda t: n_verify * (1 if t is primary else t.runs_per_point), stride=1)
    angles = got[(0, 0)]
    if len(angles) < 2:
        raise CalibrationFailure(f"waves: only {len(angles)} of {n_verify} verification heaps succeeded")
    verification = _summary(angles, measured)
    verification["angles_deg"] = verification.pop("values")
    verification["seeds"] = list(range(VERIFY_SEED0, VERIFY_SEED0 + n_verify))
    if not verification["ci95"][0] <= measured <= verification["ci95"][1]:
        notes.append(f"the verification's 95 % interval {verification['ci95'][0]:.2f}-{verification['ci95'][1]:.2f} "
                     f"deg misses the bench's {measured} deg: the emulator was wrong at the point (more waves, or a "
                     "discrepancy term)")
    if len(tests) > 1:
        verification["tests"] = {t.target.name: _summary(got[(k, 0)], t.target.value) if len(got[(k, 0)]) > 1 else
                                 {"n": len(got[(k, 0)])} for k, t in enumerate(tests) if k}
    ranges = match.ranges()
    axes = principal_axes(match)
    sentences, free = identifiability_text(axes, ranges, bounds, used={t.rig.name for t in tests})
    points_csv = None
    if out_dir is not None:
        extra = [f"I {t.target.name}" for t in tests] if len(tests) > 1 else []
        rows = []
        for j, (p, i) in enumerate(zip(match.plausible, match.implausibility)):
            by = [match.by_target[t.target.name][j] for t in tests] if extra else []
            rows.append([f"{v:.6g}" for v in (*p, i, *by)])
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerows([[*FACTORS, "implausibility", *extra], *rows])
        points_csv = str(out_dir / "plausible-points.csv")
        write_atomically(points_csv, buf.getvalue())
    return WavesCalibration(
        preset=preset, measured_deg=measured, setup=primary.rig.setup(), steel=dict(steel), params=params,
        point_rule=rule,
        set={"fraction": match.fraction, "ranges": ranges, "points_csv": points_csv, "cutoff": CUTOFF,
             "bench_sd_deg": match.obs_sd, "bounds": bounds.tolist()},
        identifiability={"axes": axes, "text": sentences, "free": free},
        verification=verification, waves=[w.as_dict() for w in match.waves],
        runs=n_runs[0], wall_s=time.perf_counter() - started,
        stop_reason=match.stop_reason, failures=failures, notes=notes,
        settings={"wave_sizes": list(cfg["wave_sizes"]), "verify_repeats": n_verify, "seed": seed,
                  "bench_repeats": bench_repeats, "wave_seed0": WAVE_SEED0, "verify_seed0": VERIFY_SEED0},
        targets=[t.as_dict() for t in tests], emulator_check=match.emulator_check, plausible=match.plausible, design=design, match=match)


def _summary(values: list, measured: float) -> dict:
    """Mean, sd, n, 95 % t-interval of the mean and the relative error against the measured value."""
    mean, sd = float(np.mean(values)), float(np.std(values, ddof=1))
    half = float(stats.t.ppf(0.975, len(values) - 1) * sd / math.sqrt(len(values)))
    return {"mean": mean, "sd": sd, "n": len(values), "ci95": [mean - half, mean + half],
            "relative_error": abs(mean - measured) / abs(measured), "values": list(values)}
