"""Single-factor calibration (the paper's bean-steel section): one parameter at a time, in the paper's order.

For each parameter: a sweep of ``levels`` values x ``repeats`` seeds on the rig that is sensitive to it, the
parameters found before fixed and those that cannot matter set to zero; a quadratic response curve through the
level means (as the paper's eqs. 8, 9, 11); its inverse at the measured value; a verification run at the
solution with fresh seeds and its relative error. When the measurement lies outside the simulated response, or
the curve is not monotonic there, the step says so and suggests a range; it never extrapolates silently.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from beans import ContactPair, ContactParams
from calibration.data.experiment import Experiment
from calibration.data.paper import paper_data
from calibration.data.limits import MAX_LEVELS, MAX_STEP_REPEATS
from calibration.data.setups import build_rig
from calibration.errors import CalibrationFailure, InputError
from calibration.run.runner import Runner, grid_specs
from calibration.stats.verification import MAX_VERIFICATION_RUNS, Verification, runs_for_half_width
from rigs.contract import package_version

VERIFY_SEED0 = 1000  # verification seeds are disjoint from the sweep's 0..repeats-1

# Bean-bean contacts never happen in a single-bean rig; restitution cannot be 0 (its range is (0, 1]).
UNUSED_BEAN_BEAN = ContactPair(restitution=0.5, static_friction=0.0, rolling_friction=0.0)


def fit_quadratic(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares y = a x^2 + b x + c; returns ([a, b, c], R^2) (R^2 of the points given)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    coeffs = np.polyfit(x, y, 2)
    resid = y - np.polyval(coeffs, x)
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float((resid ** 2).sum()) / ss_tot if ss_tot > 0 else float("nan")
    return coeffs, r2


def invert_quadratic(coeffs, target: float, low: float, high: float) -> tuple[float | None, str, str]:
    """Solve curve(x) = target on [low, high].

    Returns (value, status, message) with status "ok", "outside" (the target is outside the curve's values on
    the range; message suggests a range) or "not_monotonic" (the curve turns inside the range, so the answer
    is not unique there).
    """
    a, b, c = (float(v) for v in coeffs)
    grid = np.linspace(low, high, 2001)
    values = np.polyval(coeffs, grid)
    slope = 2 * a * grid + b
    if values.min() <= target <= values.max():
        if np.any(slope > 0) and np.any(slope < 0):
            turn = -b / (2 * a)
            return None, "not_monotonic", (
                f"the fitted curve turns at {turn:.4g} inside [{low:g}, {high:g}]; the measured value is reached "
                f"more than once or near the turning point: narrow the range to one side of {turn:.4g}")
        roots = [r.real for r in np.roots([a, b, c - target]) if abs(r.imag) < 1e-12 and low - 1e-12 <= r.real <= high + 1e-12]
        if not roots:  # linear curve or numerical edge: fall back on the monotonic grid
            return float(np.interp(target, values if slope.mean() > 0 else values[::-1],
                                   grid if slope.mean() > 0 else grid[::-1])), "ok", ""
        return float(min(roots, key=lambda r: abs(r - (low + high) / 2))), "ok", ""
    # Outside: estimate where the response would reach the target from the end nearest to it.
    end = low if abs(values[0] - target) < abs(values[-1] - target) else high
    f_end, s_end = float(np.polyval(coeffs, end)), float(2 * a * end + b)
    estimate = end + (target - f_end) / s_end if s_end != 0 else float("nan")
    span = high - low
    if math.isfinite(estimate):
        suggest = (min(low, estimate - 0.25 * span), max(high, estimate + 0.25 * span))
        hint = f"try the range {suggest[0]:.4g}-{suggest[1]:.4g} (a linear extrapolation puts it near {estimate:.4g})"
    else:
        hint = "the response is flat at the range's end: this parameter may not control this observable here"
    return None, "outside", (f"the measured value {target:g} lies outside the simulated response "
                             f"{values.min():.4g}-{values.max():.4g} on [{low:g}, {high:g}]; {hint}")


@dataclass(frozen=True)
class StepDefinition:
    """What one step calibrates, on which rig, against which bench value, over which range."""

    param: str            # dotted key
    rig: str              # rig name
    observable: str
    measured: float
    low: float
    high: float
    levels: int
    repeats: int
    setup: dict           # bench setup of the rig for this experiment
    paper: dict           # the paper's value, error, curve and R² for this step


@dataclass(frozen=True)
class SteelStep:
    """The outcome of one single-factor step: the sweep, its curve, the solution and its verification."""

    param: str
    rig: str
    observable: str
    range: list
    levels: int
    repeats: int
    level_values: list
    level_means: list
    points: dict              # every successful run: {"x": [...], "y": [...]}
    failed_runs: int
    curve: list               # [a, b, c] of a x^2 + b x + c
    r2: float
    status: str               # "ok", "outside" or "not_monotonic"
    message: str
    value: float | None       # the solution (None when not calibrated)
    value_used: float         # the solution, or the closest level when not calibrated (flagged)
    measured: float
    verification_mean: float
    verification_std: float
    relative_error: float
    verification_seeds: list
    sweep_seeds: list
    fixed_params: dict
    setup: dict
    paper: dict
    verification: Verification | None = None   # the same runs as verification_mean/_std, with their CI

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def to_dict(self) -> dict:
        out = asdict(self)
        out["verification"] = None if self.verification is None else self.verification.to_dict()
        return out


@dataclass(frozen=True)
class SteelCalibration:
    """The bean-steel calibration: the calibrated values (dotted keys) and every step."""

    params: dict
    steps: list[SteelStep]
    experiment: str = ""
    version: str = field(default_factory=package_version)

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.steps)

    def to_dict(self) -> dict:
        return {"params": dict(self.params), "steps": [s.to_dict() for s in self.steps],
                "experiment": self.experiment, "version": self.version}

    def save(self, folder) -> dict:
        """steel-calibration.json and a calibration curve per step in ``folder``; returns what the JSON holds."""
        from calibration.data.jsonio import write_json
        from calibration.paper.figures import steel_figures
        public = {**self.to_dict(), "figures": steel_figures(self, folder)}
        write_json(Path(folder) / "steel-calibration.json", public)
        return public


def paper_steps(experiment: Experiment, steps_override: dict | None = None,
                rig_overrides: dict | None = None) -> list[StepDefinition]:
    """The three steps' definitions from an experiment (bench values) and the paper's references, in the paper's
    order. Checks the whole file before any run starts: every bench value the steps need, each rig's setup against
    the rig's own ranges, each measured value against what that bench could measure (a rebound below its drop
    height, an angle below 90 deg, ...), and the work the levels and repeats ask for."""
    ref = paper_data()["reference"]["bean_steel"]
    cal = experiment.calibration_settings("bean_steel")
    unknown = sorted(set(cal) - set(ref))
    if unknown:
        raise InputError(f"{experiment.source}: [calibration.bean_steel.{unknown[0]}] is not a parameter; allowed: "
                         f"{', '.join(ref)}")

    def number(key):
        return experiment.number(key, positive=True)
    specs = [
        ("bean_steel.restitution", "drop", "rebound_mm", number("bench.drop.rebound_mm"),
         {"drop_height_mm": number("bench.drop.drop_height_mm")}),
        ("bean_steel.static_friction", "slide", "slide_angle_deg", number("bench.slide.slide_angle_deg"), {}),
        ("bean_steel.rolling_friction", "roll", "roll_distance_mm", number("bench.roll.roll_distance_mm"),
         {"incline_deg": number("bench.roll.incline_deg"), "release_mm": number("bench.roll.release_mm")}),
    ]
    out = []
    for key, rig, observable, measured, setup in specs:
        name = key.split(".")[1]
        where = f"{experiment.source}: [calibration.bean_steel.{name}]"
        given = cal.get(name, {})
        if not isinstance(given, dict) or set(given) - {"range", "levels", "repeats"}:
            bad = sorted(set(given) - {"range", "levels", "repeats"}) if isinstance(given, dict) else [repr(given)]
            raise InputError(f"{where}: unknown key {bad[0]}; allowed: range, levels, repeats")
        r = {**{k: ref[name][k] for k in ("range", "levels", "repeats")}, **given,
             **(steps_override or {}).get(key, {})}
        low, high, levels, repeats = _step_settings(r, where, key)
        step = StepDefinition(
            param=key, rig=rig, observable=observable, measured=measured, low=low, high=high,
            levels=levels, repeats=repeats, setup={**setup, **(rig_overrides or {}).get(rig, {})},
            paper={k: ref[name].get(k) for k in ("value", "relative_error", "curve", "r2")})
        _check_bench(experiment, step)
        out.append(step)
    return out


def _check_bench(experiment: Experiment, step: StepDefinition) -> None:
    """The step's rig built from the experiment's setup (its ranges checked) and the measured value against what
    that bench could measure (``Experiment.bench_value``); InputError naming the file and the [bench.RIG] table."""
    try:
        rig = build_rig(step.rig, step.setup, bean=experiment.bean)
    except ValueError as exc:
        raise InputError(f"{experiment.source}: [bench.{step.rig}]: {exc}") from None
    experiment.bench_value(rig, step.observable)


def _step_settings(r: dict, where: str, key: str) -> tuple[float, float, int, int]:
    """(low, high, levels, repeats) of a step, checked: a quadratic needs 3 levels; the range lies where the
    parameter is physical (restitution in (0, 1], frictions >= 0)."""
    rng = r["range"]
    if not (isinstance(rng, list) and len(rng) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                            and math.isfinite(v) for v in rng)):
        raise InputError(f"{where}: range = {rng!r}: must be [low, high], two numbers")
    low, high = float(r.get("low", rng[0])), float(r.get("high", rng[1]))
    for name, value, minimum, maximum in (("levels", r["levels"], 3, MAX_LEVELS),
                                          ("repeats", r["repeats"], 1, MAX_STEP_REPEATS)):
        if not isinstance(value, int) or isinstance(value, bool) or not minimum <= value <= maximum:
            raise InputError(f"{where}: {name} = {value!r}: must be an integer in {minimum}-{maximum}"
                             + (" (a quadratic curve needs three levels)" if name == "levels" else ""))
    lowest = 0.0
    if not (low < high and low >= lowest and (not key.endswith("restitution") or (low > 0 and high <= 1))):
        allowed = "0 < low < high <= 1" if key.endswith("restitution") else "0 <= low < high"
        raise InputError(f"{where}: range = [{low:g}, {high:g}]: must satisfy {allowed}")
    return low, high, int(r["levels"]), int(r["repeats"])


def calibrate_steel(experiment: Experiment, runner: Runner, *, out_dir=None, rig_overrides: dict | None = None,
                    steps_override: dict | None = None, only: tuple[str, ...] | None = None,
                    effect_values: dict | None = None) -> SteelCalibration:
    """Run the three steps in order.

    rig_overrides : {"drop": {...setup...}, ...} extra setup per rig (tests use smaller settings).
    steps_override : {"bean_steel.restitution": {"levels": 4, "repeats": 3, "low": .., "high": ..}, ...}.
    only : run just these parameters' steps (the others keep their zero / default values).
    effect_values : dotted effect keys (effects.NAME.KEY) active in every run, for calibrating the base
        parameters with an effect added.
    """
    definitions = paper_steps(experiment, steps_override, rig_overrides)
    bean = experiment.bean
    found: dict[str, float] = {}
    steps = []
    for definition in definitions:
        if only is not None and definition.param not in only:
            continue
        step = _run_step(definition, build_rig(definition.rig, definition.setup, bean=bean),
                         _step_base(found, effect_values), runner, out_dir)
        found[definition.param] = step.value_used
        steps.append(step)
    return SteelCalibration(params={**found, **(effect_values or {})}, steps=steps, experiment=experiment.source)


def _step_base(found: dict, effect_values: dict | None) -> ContactParams:
    """What is not yet calibrated and cannot matter is zero (the paper's practice); found values are fixed."""
    values = {"bean_steel.static_friction": 0.0, "bean_steel.rolling_friction": 0.0,
              "bean_steel.restitution": 0.5, **found}
    return ContactParams(bean_bean=UNUSED_BEAN_BEAN, bean_steel=ContactPair(0.5, 0.0, 0.0)).with_values(
        {**values, **(effect_values or {})})


def _verify(d: StepDefinition, rig, params: ContactParams, runner: Runner, out_dir):
    """The step's verification runs at its solution: ``d.repeats`` seeds, then as many more as the scatter they
    show asks for a 95 % CI half-width no wider than the paper's own verification error for this test (3.5 / 4.8
    / 4.6 %, of the bench value), at most MAX_VERIFICATION_RUNS (``runs_for_half_width``), at most doubling a
    round. (specs, runs, values)."""
    target = (d.paper.get("relative_error") or 0.0) * abs(d.measured)
    n = d.repeats
    while True:
        vspecs = grid_specs(rig, params, [{}], n, first_seed=VERIFY_SEED0)
        vsweep = runner.run(vspecs, out_csv=None if out_dir is None else out_dir / f"verify-{d.param}.csv",
                            label=f"{d.param} verification")
        vvals = np.array(vsweep.values(0, d.observable), float)
        wanted = runs_for_half_width(vvals, target) + (n - len(vvals))   # failed runs are made up for
        if wanted <= n or n >= MAX_VERIFICATION_RUNS:
            return vspecs, vsweep, vvals
        # At most doubling (from at least 10): a scatter guessed from a few runs is itself unsure, and a first
        # guess from 2 drops asked the whole cap where ~200 were enough.
        n = min(MAX_VERIFICATION_RUNS, wanted, max(2 * n, 10))


def _run_step(d: StepDefinition, rig, base: ContactParams, runner: Runner, out_dir) -> SteelStep:
    key = d.param
    levels_x = np.linspace(d.low, d.high, d.levels)
    specs = grid_specs(rig, base, [{key: float(x)} for x in levels_x], d.repeats)
    sweep = runner.run(specs, out_csv=None if out_dir is None else out_dir / f"runs-{key}.csv",
                       label=f"{key} sweep")
    xs, ys, means = [], [], []
    for p_index, x in enumerate(levels_x):
        vals = sweep.values(p_index, d.observable)
        xs += [float(x)] * len(vals)
        ys += vals
        means.append(float(np.mean(vals)) if vals else float("nan"))
    ok_levels = [i for i, m in enumerate(means) if math.isfinite(m)]
    if len(ok_levels) < 3:
        reasons = "; ".join(sorted(sweep.failure_reasons()))[:300]
        raise CalibrationFailure(f"{key}: only {len(ok_levels)} of {d.levels} levels gave a result; cannot fit a "
                                 f"curve (failures: {reasons})")
    coeffs, r2 = fit_quadratic(levels_x[ok_levels], np.array(means)[ok_levels])
    value, status, message = invert_quadratic(coeffs, d.measured, d.low, d.high)
    if value is None:
        # Not calibrated: carry on with the level whose mean is closest to the measurement, flagged.
        used = float(levels_x[min(ok_levels, key=lambda i: abs(means[i] - d.measured))])
    else:
        used = value
    vspecs, vsweep, vvals = _verify(d, rig, base.with_values({key: used}), runner, out_dir)
    verification = Verification(d.measured, tuple(map(float, vvals)), tuple(s.seed for s in vspecs),
                                {**base.as_dict(), key: used}, d.observable)
    vmean = float(vvals.mean()) if len(vvals) else float("nan")
    return SteelStep(
        param=key, rig=rig.name, observable=d.observable, range=[d.low, d.high], levels=d.levels,
        repeats=d.repeats, level_values=levels_x.tolist(), level_means=means, points={"x": xs, "y": ys},
        failed_runs=sweep.failed + vsweep.failed, curve=[float(c) for c in coeffs], r2=r2, status=status,
        message=message, value=used if value is not None else None, value_used=used, measured=d.measured,
        verification_mean=vmean, verification_std=verification.sd or 0.0,
        relative_error=abs(vmean - d.measured) / abs(d.measured),
        verification_seeds=[s.seed for s in vspecs], sweep_seeds=list(range(d.repeats)),
        fixed_params={k: v for k, v in base.as_dict().items() if k != key}, setup=rig.setup(), paper=d.paper,
        verification=verification)
