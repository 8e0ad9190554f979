"""The bean-steel steps an experiment defines: for each parameter, its rig, bench value, range, levels, repeats and
allowed verification error, all checked before any run (every bench value the steps need, each rig's setup against
the rig's own ranges, each measured value against what that bench could measure, the work asked for)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from calibration.data.experiment import Experiment
from calibration.data.limits import MAX_LEVELS, MAX_STEP_REPEATS
from calibration.data.paper import paper_data
from calibration.data.setups import build_rig
from calibration.errors import InputError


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
    allowed_error: float = 0.0   # the verification error allowed (a share of the bench value; default the paper's)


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
        allowed_keys = {"range", "levels", "repeats", "allowed_error"}
        if not isinstance(given, dict) or set(given) - allowed_keys:
            bad = sorted(set(given) - allowed_keys) if isinstance(given, dict) else [repr(given)]
            raise InputError(f"{where}: unknown key {bad[0]}; allowed: range, levels, repeats, allowed_error")
        r = {**{k: ref[name][k] for k in ("range", "levels", "repeats")},
             "allowed_error": ref[name]["relative_error"], **given, **(steps_override or {}).get(key, {})}
        low, high, levels, repeats = _step_settings(r, where, key)
        allowed = r["allowed_error"]
        if not (isinstance(allowed, (int, float)) and not isinstance(allowed, bool) and 0 < allowed < 1):
            raise InputError(f"{where}: allowed_error = {allowed!r}: must be a share of the bench value in (0, 1) "
                             f"(the paper's for this test: {ref[name]['relative_error']:g})")
        step = StepDefinition(
            param=key, rig=rig, observable=observable, measured=measured, low=low, high=high,
            levels=levels, repeats=repeats, setup={**setup, **(rig_overrides or {}).get(rig, {})},
            paper={k: ref[name].get(k) for k in ("value", "relative_error", "curve", "r2")},
            allowed_error=float(allowed))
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


def allowed_error(d: StepDefinition) -> float:
    """The verification error this test may have (a share of the bench value): the experiment's
    ``allowed_error``, by default the paper's own for this test; a bare definition falls back on its paper entry."""
    return float(d.allowed_error or d.paper.get("relative_error") or 0.0)
