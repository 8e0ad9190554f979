"""Bean-bean calibration by history matching on the repose rig (``calibrate bean --method waves``).

Where the paper's method (calibration/paper/bean.py) spends most of its heaps on replicates of a few design points
and reports one optimum, this uses every heap it runs for one emulator of the mean angle over (restitution,
static friction, rolling friction) and reports what the angle can tell: the set of parameter combinations it
does not rule out (calibration/stats/history_matching.py), the combinations the angle pins and the ones it leaves
free, and a point inside the set, verified with fresh seeds.

With bench measurements of other bean-bean tests (``measurements``: a drop on a bean bed, a sled on a bean bed,
another heap), each is a target of its own, matched jointly with the heap's angle: a point stays in the set only
if it reproduces every one of them. A bed test pins what the heap leaves free (restitution, mostly).

Each wave is one batch through the Runner, heaps and bed tests together (parallel, cached, resumable; on a dask
cluster with --scheduler). Seeds (calibration/data/seeds.py): wave w (0-based), point i, replicate r of a target
uses ``wave_seed(w, r, i)`` = 5000 + 1000 w + 100 r + i (r < 10; beyond, an extension block); verification run r ``waves_verification_seed(r)`` = 9000 + r.
Every run of a target has its own seed (no common random numbers: at a design step apart two heaps with the same
fill seed correlate only +0.49, docs/heap-model.md, and the emulator takes the runs as independent).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from beans import ContactParams
from beans.atomic import write_atomically
from calibration.bean_bean.presets import SMOKE_REPOSE, not_a_calibration_note
from calibration.bean_bean.problem import FACTORS
from calibration.data.experiment import Experiment
from calibration.data.limits import MAX_POINTS_PER_WAVE, MAX_VERIFICATION_RUNS, MAX_WAVES
from calibration.data.paper import paper_data
from calibration.data.params import bean_bean_base, steel_values
from calibration.data.seeds import wave_seed, waves_verification_seed
from calibration.data.tables import rows_to_csv
from calibration.errors import CalibrationFailure, InputError
from calibration.run.runner import Runner, RunSpec
from calibration.stats.history_matching import history_match
from calibration.stats.match_set import point_answer, principal_axes
from calibration.stats.mean_emulator import DEFAULT_WIDENING_RULE
from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF
from calibration.stats.verification import Verification
from calibration.waves.identifiability import identifiability_text
from calibration.waves.targets import MatchedTest, matched_tests  # noqa: F401  (MatchedTest: re-exported)
from rigs.contract import package_version

WAVE_PRESETS = {
    # Full scale: 8 + 3 replicates, then 6 and 6 points, and 10 verification heaps: ~33 heaps, ~2 h on 2 cores.
    "paper": {"repose": {}, "wave_sizes": (8, 6, 6), "verify_repeats": 10},
    # 250-bean heaps: the method's cost at a smaller scale, never an answer (these heaps stand ~5 deg flatter than
    # full scale and cannot reach the bench's angle in the box: presets.NOT_A_CALIBRATION).
    "small-heaps": {"repose": {"n_seeds": 250, "solver_iterations": 20}, "wave_sizes": (8, 6, 6), "verify_repeats": 4},
}
# A check of the pipeline's structure, never a calibration (paper.bean.SMOKE_REPOSE says why 30 beans).
WAVE_PRESETS["smoke"] = {"repose": SMOKE_REPOSE, "wave_sizes": (6, 4), "verify_repeats": 3}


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
    verification: Verification          # the heap's, at the point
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
    other_verifications: dict = field(default_factory=dict)  # target name -> Verification (the other tests)

    @property
    def chosen(self) -> Verification:
        """The verification of the answer reported (the heap's at the point), as BeanCalibration.chosen."""
        return self.verification

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("preset", "measured_deg", "setup", "steel", "params", "point_rule", "set",
                                              "identifiability", "verification", "waves", "runs", "wall_s",
                                              "stop_reason", "failures", "notes", "settings", "targets", "emulator_check",
                                              "version")}
        # The heap's verification, with the name this method has always used for its values (angles_deg); each
        # other test's summary (its n alone when fewer than two runs succeeded).
        out["verification"] = {**self.verification.to_dict(), "angles_deg": list(self.verification.values)}
        if self.other_verifications:
            out["verification"]["tests"] = {
                name: ({k: v.to_dict()[k] for k in ("mean", "sd", "n", "ci95", "relative_error", "values")}
                       if v.n > 1 else {"n": v.n}) for name, v in self.other_verifications.items()}
        return {"method": "waves", **out}

    def save(self, folder, experiment: str = "") -> dict:
        """bean-calibration.json and waves-pairs.png in ``folder`` (the run CSVs and plausible-points.csv are
        written as the calibration runs); returns what the JSON holds."""
        from calibration.data.jsonio import write_json
        from calibration.waves.figures import waves_pairs_figure
        figure = waves_pairs_figure(self, Path(folder) / "waves-pairs.png")
        public = {**self.to_dict(), "figures": [str(figure)], "experiment": experiment}
        write_json(Path(folder) / "bean-calibration.json", public)
        return public


def ascent_box() -> np.ndarray:
    """The default bounds: the box spanned by the paper's steepest-ascent path (Table 2)."""
    sa = paper_data()["reference"]["steepest_ascent"]
    lo, hi = np.minimum(sa["start"], sa["end"]), np.maximum(sa["start"], sa["end"])
    return np.column_stack([lo, hi]).astype(float)


class _Batches:
    """The runs of one waves calibration: every target's runs at a set of points as one batch through the Runner,
    with the failures, the design table and the run count kept as they come."""

    def __init__(self, tests: list, base: ContactParams, runner: Runner, out_dir):
        self.tests, self.base, self.runner, self.out_dir = tests, base, runner, out_dir
        self.failures: list[dict] = []
        self.design: list[dict] = []
        self.runs = 0  # every run made, failed ones included

    def run(self, points, seed_of, stage, csv_name, runs_for=lambda t: t.runs_per_point) -> dict:
        """{(target index, point index): [values]}. Run r at point i has seed ``seed_of(r, i)``."""
        specs, where = [], []
        for k, t in enumerate(self.tests):
            for i, p in enumerate(points):
                values = self.base.with_values(dict(zip(FACTORS, map(float, p))))
                for r in range(runs_for(t)):
                    specs.append(RunSpec.of(t.rig, values, seed_of(r, i), point=i))
                    where.append((k, i))
        self.runs += len(specs)
        label = f"repose {stage}" if len(self.tests) == 1 else f"{stage} ({len(self.tests)} tests)"
        runs = self.runner.run(specs, out_csv=None if self.out_dir is None else self.out_dir / csv_name, label=label)
        out: dict = {}
        for (k, i), spec, obs in zip(where, runs.specs, runs.observations):
            out.setdefault((k, i), [])
            if obs.ok:
                out[(k, i)].append(float(obs.values[self.tests[k].observable]))
            else:
                self.failures.append({"stage": stage, "test": self.tests[k].target.name, "point": i,
                                      "seed": spec.seed, "reason": obs.reason})
        return out

    def simulate(self, points, wave) -> list[dict]:
        """One wave (history_match's simulator): {target name: [values]} a point, the design table extended."""
        got = self.run(points, lambda r, i: wave_seed(wave, r, i), f"wave {wave + 1}", f"runs-wave{wave + 1}.csv")
        results = []
        for i, p in enumerate(points):
            by_test = {t.target.name: got[(k, i)] for k, t in enumerate(self.tests)}
            results.append(by_test)
            heap = got[(0, i)]
            self.design.append({"wave": wave + 1, "params": dict(zip(FACTORS, map(float, p))), "seed": wave_seed(wave, 0, i),
                                "angle_deg": heap[0] if heap else None,
                                **({"tests": dict(by_test)} if len(self.tests) > 1 else {})})
        return results


def _config(preset: str, overrides: dict | None) -> dict:
    if preset not in WAVE_PRESETS:
        raise InputError(f"preset = {preset!r}: must be one of {', '.join(WAVE_PRESETS)}")
    cfg = {**WAVE_PRESETS[preset], **(overrides or {})}
    cfg["repose"] = {**WAVE_PRESETS[preset]["repose"], **(overrides or {}).get("repose", {})}
    sizes = tuple(cfg["wave_sizes"])   # wave 1 also reruns 3 of its points (history_match's replicated_points)
    if not 1 <= len(sizes) <= MAX_WAVES or any(not 1 <= n <= MAX_POINTS_PER_WAVE - 3 for n in sizes):
        raise InputError(f"wave_sizes = {sizes}: 1-{MAX_WAVES} waves of 1-{MAX_POINTS_PER_WAVE - 3} points each "
                         "(the seed layout: calibration/data/seeds.py)")
    if not 1 <= int(cfg["verify_repeats"]) <= MAX_VERIFICATION_RUNS:
        raise InputError(f"verify_repeats = {cfg['verify_repeats']}: must be 1-{MAX_VERIFICATION_RUNS}")
    return cfg


def range_shares(ranges: dict, bounds) -> dict:
    """{parameter: the width of its range in the set over the width of its bounds} (the share of the box each
    parameter keeps: what issue 28's halving is judged on)."""
    bounds = np.asarray(bounds, float)
    return {k: (ranges[k][1] - ranges[k][0]) / (bounds[i, 1] - bounds[i, 0]) for i, k in enumerate(FACTORS)}


@dataclass
class WavesMatch:
    """The waves of a bean-bean calibration before any verification: the history match, the targets it matched,
    the bounds, the configuration, and the runs it made (``_Batches``: failures, design table, run count)."""

    match: object               # stats.history_matching's result
    tests: list                 # the MatchedTests, the heap's angle first
    bounds: np.ndarray
    config: dict
    batches: _Batches

    def summary(self) -> dict:
        """The set, its ranges and principal axes and the identifiability sentences (what a lab keeps when it
        stops before the verification heaps)."""
        ranges = self.match.ranges()
        axes = principal_axes(self.match)
        text, free = identifiability_text(axes, ranges, self.bounds,
                                          used={(t.rig.name, t.observable) for t in self.tests})
        return {"fraction": self.match.fraction, "ranges": ranges, "range_share": range_shares(ranges, self.bounds),
                "stop_reason": self.match.stop_reason, "runs": self.batches.runs, "failures": self.batches.failures,
                "waves": [w.to_dict() for w in self.match.waves], "identifiability": text, "free": free, "axes": axes}


def match_bean_waves(experiment: Experiment, steel: dict | ContactParams, runner: Runner, *, preset: str = "paper",
                     out_dir=None, overrides: dict | None = None, seed: int = 0, bench_sd_deg: float | None = None,
                     bench_repeats: int = 10, measurements=None) -> WavesMatch:
    """The waves of ``calibrate_bean_waves`` (same arguments, same runs and seeds) without the verification of a
    point: the set of bean-bean parameters the measurements do not rule out."""
    cfg = _config(preset, overrides)
    bounds = np.asarray(cfg.get("bounds", ascent_box()), float)
    tests = matched_tests(experiment, cfg["repose"], measurements, cfg.get("runs_per_point"), bench_sd_deg,
                          bench_repeats)
    batches = _Batches(tests, bean_bean_base(steel_values(steel)), runner, out_dir)
    try:
        match = history_match(batches.simulate, FACTORS, bounds, [t.target for t in tests],
                              wave_sizes=tuple(cfg["wave_sizes"]), seed=seed, check_emulators=True,
                              widening_rule=cfg.get("widening_rule", DEFAULT_WIDENING_RULE))
    except ValueError as exc:
        raise CalibrationFailure(f"waves: {exc}") from None
    return WavesMatch(match, tests, bounds, cfg, batches)


def calibrate_bean_waves(experiment: Experiment, steel: dict | ContactParams, runner: Runner, *, preset: str = "paper", out_dir=None,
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
    started = time.perf_counter()
    waves = match_bean_waves(experiment, steel, runner, preset=preset, out_dir=out_dir, overrides=overrides,
                             seed=seed, bench_sd_deg=bench_sd_deg, bench_repeats=bench_repeats,
                             measurements=measurements)
    match, tests, bounds, cfg, batches = waves.match, waves.tests, waves.bounds, waves.config, waves.batches
    primary = tests[0]
    measured = primary.target.value
    steel = steel_values(steel)
    if not len(match.plausible):
        raise CalibrationFailure(f"waves: {match.stop_reason}; the measurements (the bench angle {measured} deg"
                                 f"{' and the other tests' if len(tests) > 1 else ''}) are out of the model's reach "
                                 "inside the bounds (widen them, or the model lacks an effect)")
    point, rule = point_answer(match)
    params = {**{k: float(v) for k, v in steel.items()}, **dict(zip(FACTORS, map(float, point)))}
    n_verify = int(cfg["verify_repeats"])
    notes: list[str] = not_a_calibration_note(preset, primary.rig.n_seeds)
    verification, other_tests = _verify_point(batches, point, n_verify, measured, notes)
    summary = waves.summary()
    ranges, axes, sentences, free = summary["ranges"], summary["axes"], summary["identifiability"], summary["free"]
    points_csv = None if out_dir is None else _write_plausible_points(match, tests, out_dir)
    return WavesCalibration(
        preset=preset, measured_deg=measured, setup=primary.rig.setup(), steel=dict(steel), params=params,
        point_rule=rule,
        set={"fraction": match.fraction, "ranges": ranges, "points_csv": points_csv, "cutoff": IMPLAUSIBILITY_CUTOFF,
             "bench_sd_deg": match.obs_sd, "bounds": bounds.tolist()},
        identifiability={"axes": axes, "text": sentences, "free": free},
        verification=verification, other_verifications=other_tests, waves=summary["waves"],
        runs=batches.runs, wall_s=time.perf_counter() - started,
        stop_reason=match.stop_reason, failures=batches.failures, notes=notes,
        settings={"wave_sizes": list(cfg["wave_sizes"]), "verify_repeats": n_verify, "seed": seed,
                  "bench_repeats": bench_repeats, "wave_seed0": wave_seed(0, 0, 0), "verify_seed0": waves_verification_seed(0)},
        targets=[t.to_dict() for t in tests], emulator_check=match.emulator_check, plausible=match.plausible,
        design=batches.design, match=match)


def _verify_point(batches: _Batches, point, n_verify: int, measured: float, notes: list) -> dict:
    """The heap verified with ``n_verify`` fresh heaps at the point; each other test with n_verify x its runs a
    point. A 95 % interval that misses the bench is a note."""
    tests, primary = batches.tests, batches.tests[0]
    got = batches.run([point], lambda r, i: waves_verification_seed(r), "verification", "runs-verification.csv",
                      runs_for=lambda t: n_verify * (1 if t is primary else t.runs_per_point))
    angles = got[(0, 0)]
    if len(angles) < 2:
        raise CalibrationFailure(f"waves: only {len(angles)} of {n_verify} verification heaps succeeded")
    params = dict(zip(FACTORS, map(float, point)))
    verification = Verification(measured, tuple(angles), tuple(map(waves_verification_seed, range(n_verify))), params,
                                primary.observable)
    lo, hi = verification.ci95
    if not lo <= measured <= hi:
        notes.append(f"the verification's 95 % interval {lo:.2f}-{hi:.2f} deg misses the bench's {measured} deg: the "
                     "emulator was wrong at the point (more waves, or a discrepancy term)")
    others = {t.target.name: Verification(t.target.value, tuple(got[(k, 0)]), (), params, t.observable)
              for k, t in enumerate(tests) if k}
    return verification, others


def _write_plausible_points(match, tests: list, out_dir) -> str:
    """plausible-points.csv: every not-ruled-out point of the cloud with its implausibility (and each target's,
    when several are matched)."""
    extra = [f"I {t.target.name}" for t in tests] if len(tests) > 1 else []
    header = [*FACTORS, "implausibility", *extra]
    rows = []
    for j, (p, i) in enumerate(zip(match.plausible, match.implausibility)):
        by = [match.by_target[t.target.name][j] for t in tests] if extra else []
        rows.append(dict(zip(header, (f"{v:.6g}" for v in (*p, i, *by)))))
    path = Path(out_dir) / "plausible-points.csv"
    write_atomically(path, rows_to_csv(rows, header) or ",".join(header) + "\n")
    return str(path)
