"""Single-factor calibration (the paper's bean-steel section): one parameter at a time, in the paper's order.

For each parameter: a sweep of ``levels`` values x ``repeats`` seeds on the rig that is sensitive to it, the
parameters found before fixed and those that cannot matter set to zero; a quadratic response curve through the
level means (as the paper's eqs. 8, 9, 11); its inverse at the measured value; a verification run at the
solution with fresh seeds and its relative error. When the measurement lies outside the simulated response, or
the curve is not monotonic there, the step says so and suggests a range; it never extrapolates silently.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from beans import ContactPair, ContactParams
from calibration.experiment import experiment_bean, require
from calibration.paper import paper_data
from calibration.sweep import RunCache, grid_specs, run_sweep
from rigs import DropRig, RollRig, SlideRig

VERIFY_SEED0 = 1000  # verification seeds are disjoint from the sweep's 0..repeats-1

# Bean-bean contacts never happen in a single-bean rig; restitution cannot be 0 (its range is (0, 1]).
UNUSED_BEAN_BEAN = ContactPair(restitution=0.5, static_friction=0.0, rolling_friction=0.0)


@dataclass(frozen=True)
class Step:
    """One single-factor calibration step."""

    param: str            # dotted key
    rig: object           # the rig instance
    observable: str
    measured: float
    low: float
    high: float
    levels: int
    repeats: int
    paper: dict = field(default_factory=dict)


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


def paper_steps(data: dict) -> list[dict]:
    """The three steps' definitions from an experiment (bench values) and the paper's references."""
    ref = paper_data()["reference"]["bean_steel"]
    cal = data.get("calibration", {}).get("bean_steel", {})

    def settings(name):
        r = {**{k: ref[name][k] for k in ("range", "levels", "repeats")}, **cal.get(name, {})}
        return float(r["range"][0]), float(r["range"][1]), int(r["levels"]), int(r["repeats"])

    paper = {name: {k: ref[name].get(k) for k in ("value", "relative_error", "curve", "r2")} for name in ref}
    return [
        dict(param="bean_steel.restitution", kind="drop", observable="rebound_mm",
             measured=float(require(data, "bench.drop.rebound_mm")), range=settings("restitution"),
             paper=paper["restitution"], setup={"drop_height_mm": float(require(data, "bench.drop.drop_height_mm"))}),
        dict(param="bean_steel.static_friction", kind="slide", observable="slide_angle_deg",
             measured=float(require(data, "bench.slide.slide_angle_deg")), range=settings("static_friction"),
             paper=paper["static_friction"], setup={}),
        dict(param="bean_steel.rolling_friction", kind="roll", observable="roll_distance_mm",
             measured=float(require(data, "bench.roll.roll_distance_mm")), range=settings("rolling_friction"),
             paper=paper["rolling_friction"],
             setup={"incline_deg": float(require(data, "bench.roll.incline_deg")),
                    "release_mm": float(require(data, "bench.roll.release_mm"))}),
    ]


RIG_CLASSES = {"drop": DropRig, "slide": SlideRig, "roll": RollRig}


def calibrate_steel(data: dict, *, cache: RunCache, out_dir=None, jobs=None, scheduler=None, progress=True,
                    rig_overrides: dict | None = None, steps_override: dict | None = None,
                    only: tuple[str, ...] | None = None, effect_values: dict | None = None) -> dict:
    """Run the three steps in order and return the result (JSON-ready).

    rig_overrides : {"drop": {...setup...}, ...} extra setup per rig (tests use smaller settings).
    steps_override : {"bean_steel.restitution": {"levels": 4, "repeats": 3, "low": .., "high": ..}, ...}.
    only : run just these parameters' steps (the others keep their zero / default values).
    effect_values : dotted effect keys (effects.NAME.KEY) active in every run, for calibrating the base
        parameters with an effect added.
    """
    bean = experiment_bean(data)
    found: dict[str, float] = {}
    zero = {"bean_steel.static_friction": 0.0, "bean_steel.rolling_friction": 0.0}
    steps_out = []
    for definition in paper_steps(data):
        key = definition["param"]
        if only is not None and key not in only:
            continue
        low, high, levels, repeats = definition["range"]
        o = (steps_override or {}).get(key, {})
        levels, repeats = int(o.get("levels", levels)), int(o.get("repeats", repeats))
        low, high = float(o.get("low", low)), float(o.get("high", high))
        setup = {**definition["setup"], **(rig_overrides or {}).get(definition["kind"], {})}
        rig = RIG_CLASSES[definition["kind"]](bean=bean, **setup)
        # What is not yet calibrated and cannot matter is zero (the paper's practice); found values are fixed.
        base_values = {**zero, "bean_steel.restitution": 0.5, **found}
        base = ContactParams(bean_bean=UNUSED_BEAN_BEAN, bean_steel=ContactPair(0.5, 0.0, 0.0)).with_values(
            {**base_values, **(effect_values or {})})
        levels_x = np.linspace(low, high, levels)
        specs = grid_specs(rig, base, [{key: float(x)} for x in levels_x], repeats)
        sweep = run_sweep(specs, cache=cache, jobs=jobs, scheduler=scheduler, progress=progress,
                          out_csv=None if out_dir is None else out_dir / f"runs-{key}.csv")
        obs_name = definition["observable"]
        xs, ys, failed = [], [], 0
        means = []
        for p_index, x in enumerate(levels_x):
            vals = [o["values"][obs_name] for s, o in zip(specs, sweep.observations)
                    if s.point == p_index and o["status"] == "ok"]
            failed += sum(1 for s, o in zip(specs, sweep.observations) if s.point == p_index and o["status"] != "ok")
            xs += [x] * len(vals)
            ys += vals
            means.append(float(np.mean(vals)) if vals else float("nan"))
        ok_levels = [i for i, m in enumerate(means) if math.isfinite(m)]
        if len(ok_levels) < 3:
            raise RuntimeError(f"{key}: only {len(ok_levels)} levels gave a result; cannot fit a curve")
        coeffs, r2 = fit_quadratic(levels_x[ok_levels], np.array(means)[ok_levels])
        value, status, message = invert_quadratic(coeffs, definition["measured"], low, high)
        if value is None:
            # Not calibrated: carry on with the level whose mean is closest to the measurement, flagged.
            closest = ok_levels[int(np.argmin([abs(means[i] - definition["measured"]) for i in ok_levels]))]
            used = float(levels_x[closest])
        else:
            used = value
        found[key] = used
        verify_params = base.with_values({key: used})
        vspecs = grid_specs(rig, verify_params, [{}], repeats, first_seed=VERIFY_SEED0)
        vsweep = run_sweep(vspecs, cache=cache, jobs=jobs, scheduler=scheduler, progress=progress,
                           out_csv=None if out_dir is None else out_dir / f"verify-{key}.csv")
        vvals = np.array([o["values"][obs_name] for o in vsweep.observations if o["status"] == "ok"], float)
        vmean = float(vvals.mean()) if len(vvals) else float("nan")
        vstd = float(vvals.std(ddof=1)) if len(vvals) > 1 else 0.0
        steps_out.append({
            "param": key, "rig": rig.name, "observable": obs_name, "range": [low, high], "levels": levels,
            "repeats": repeats, "level_values": levels_x.tolist(), "level_means": means,
            "points": {"x": xs, "y": ys}, "failed_runs": failed + vsweep.failed,
            "curve": [float(c) for c in coeffs], "r2": r2, "status": status, "message": message,
            "value": used if value is not None else None, "value_used": used, "measured": definition["measured"],
            "verification_mean": vmean, "verification_std": vstd,
            "relative_error": abs(vmean - definition["measured"]) / abs(definition["measured"]),
            "verification_seeds": [s.seed for s in vspecs], "sweep_seeds": list(range(repeats)),
            "fixed_params": {k: v for k, v in base.as_dict().items() if k != key},
            "setup": rig.setup(), "paper": definition["paper"],
        })
    return {"params": {**found, **(effect_values or {})}, "steps": steps_out}
