"""The plan of a diagnosis, before any run: which parameters each rig informs, the windows they may move in,
which conditions can be held out, the emulator grids and what their runs cost.

For the base model and for each candidate effect, the parameters the data can inform (each rig's
``diagnosed_parameter`` in its bench-test entry: bean-steel restitution from drop tests, static friction from slide
tests, rolling friction from roll tests; bean-bean restitution from aimed bed drops, static friction from sleds on a
bed, rolling friction from bed rolls and silo discharges) and the effect's strength are recalibrated on the
measurements; each measured condition gets an emulator of its mean response over a grid of those parameters (1-D
for the base model, 2-D with an effect: ``design_grid``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from beans import ContactParams
from beans.coefficients import UnrepresentableContact, solve_body_coefficients
from beans.effects import REGISTRY
from calibration.bench_tests import bench_test, diagnosable_rigs
from calibration.data.measurements import MeasurementSet
from calibration.errors import InputError
from calibration.stats.mean_emulator import mean_and_se
from rigs import log_scale, trimmed

MIN_HELDOUT_CONDITIONS = 3
MAX_REPEATS = 8  # the run budget: seeds a design point may get while the emulated mean is less sure than the data


def parameter_bounds(key: str, value: float) -> tuple[float, float]:
    """The window a recalibration may move a base parameter in."""
    if key.endswith("restitution"):
        return max(0.05, 0.5 * value), min(1.0, 1.5 * value)
    if key.endswith("static_friction"):
        return 0.6 * value, 1.6 * value
    return 0.4 * value, 2.5 * value


def representable_bounds(key: str, bounds: tuple[float, float], base: ContactParams) -> tuple[float, float]:
    """``bounds`` of ``key`` narrowed to the values PyBullet can represent, the base's other parameters held, in a
    world where beans touch beans (the engine has one coefficient set a body; beans.coefficients'
    solve_body_coefficients is the judge). A silo's window of bean-bean rolling friction 0.4x-2.5x the paper's
    0.092 reached 0.23 where, with bean-steel rolling friction 0.0715, nothing above 0.169 is representable: 2 of
    its 5 design points would be failed runs (measured, 60 of 265 runs). Every rolling term of the engine's rules
    scales with the rolling radius, so the edge is the same for every radius but for the solver's absolute
    tolerance (1e-15 m); judged at a 1 m radius, that tolerance is negligible and the edge holds for a bean's
    few millimetres. A base that is itself unrepresentable keeps its bounds: its runs fail and say why."""
    def representable(v: float) -> bool:
        try:
            solve_body_coefficients(base.with_values({key: v}), 1.0, bean_bean_contacts=True)
        except UnrepresentableContact:
            return False
        return True

    def edge(inside: float, outside: float) -> float:
        for _ in range(50):  # bisection to ~1e-15 of the window
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if representable(mid) else (inside, mid)
        return inside

    value, (lo, hi) = base.get(key), bounds
    if not representable(value):
        return lo, hi
    return (lo if representable(lo) else edge(value, lo)), (hi if representable(hi) else edge(value, hi))


@dataclass
class ModelSpec:
    """The base model (effect None) or the base model plus one effect, with the parameters to calibrate."""

    effect: str | None
    effect_values: dict  # the effect's fixed parameters (its strength is calibrated)

    @classmethod
    def candidate(cls, effect: str, values: dict | None = None) -> "ModelSpec":
        """A catalogue effect as a candidate: its strength calibrated, its other parameters at their defaults
        (or ``values``)."""
        effect_cls = REGISTRY.get(effect)
        fixed = {k: p.default for k, p in effect_cls.parameters.items() if k != effect_cls.strength}
        return cls(effect, {**fixed, **(values or {})})

    @property
    def strength_key(self) -> str | None:
        return None if self.effect is None else f"effects.{self.effect}.{REGISTRY.get(self.effect).strength}"

    def strength_bounds(self) -> tuple[float, float]:
        """(0, the top of the catalogue's range) of the effect's strength."""
        cls = REGISTRY.get(self.effect)
        return 0.0, cls.parameters[cls.strength].high

    def fixed_values(self) -> dict:
        """The effect's fixed parameters as dotted keys (empty for the base model)."""
        return {} if self.effect is None else {f"effects.{self.effect}.{k}": v for k, v in self.effect_values.items()}


def design_grid(bounds, per_axis, strength_axis=None) -> np.ndarray:
    """A full grid (points x parameters); the effect-strength axis (if any) spaced quadratically from 0, where a
    nested effect's interesting values are (a weak effect is the common case, and the response is most curved
    there)."""
    axes = [np.linspace(lo, hi, per_axis) for lo, hi in bounds]
    if strength_axis is not None:
        lo, hi = bounds[strength_axis]
        axes[strength_axis] = lo + (hi - lo) * np.linspace(0, 1, per_axis) ** 2
    return np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(bounds), -1).T


@dataclass
class Plan:
    """What a diagnosis of ``measurements`` from ``base`` will fit and run (``make_plan`` checks it)."""

    meas: MeasurementSet
    base: ContactParams          # without effects
    groups: list                 # [((condition, observable), measured values)]
    measured: dict               # (condition, observable) -> (mean, se) on the emulators' scale
    rigs: list
    base_keys: list              # the base parameter each measured rig informs
    base_bounds: dict
    heldout_rigs: list           # rigs with enough conditions to hold one out
    repeats: int                 # seeds a design point starts with
    max_repeats: int
    per_axis: int
    seed: int
    setup_overrides: dict | None

    def recalibrated(self) -> dict:
        """{rig: {parameter, because}}: the base parameter each measured rig's data recalibrate and why (its bench
        test entry's), for the report."""
        return {r: {"parameter": k, "because": bench_test(r).diagnosed_because}
                for r, k in zip(self.rigs, self.base_keys)}

    def rig_keys(self, rig: str) -> list:
        """The (condition, observable) keys of one rig, in measurement order."""
        return [k for k, _ in self.groups if k[0].rig == rig]

    def names_bounds(self, model: ModelSpec) -> tuple[list, np.ndarray]:
        """Every parameter a fit of ``model`` moves (the base keys, then the strength) and their bounds."""
        names = list(self.base_keys)
        bounds = [self.base_bounds[k] for k in names]
        if model.effect is not None:
            names.append(model.strength_key)
            bounds.append(model.strength_bounds())
        return names, np.asarray(bounds, float)

    def points_per_model(self, effect: str | None) -> int:
        """Design points of a rig's emulators before any refinement: 2 per_axis - 1 on the base model's line,
        per_axis^2 with an effect."""
        return (2 * self.per_axis - 1) if effect is None else self.per_axis ** 2

    def planned_by_rig(self, candidates: list, acting: dict | None = None) -> tuple[dict, dict]:
        """{rig: runs at the first seeds}, {rig: runs at most} for the base model and ``candidates``; with
        ``acting`` ({effect: the rigs its screen says it acts on}) only those rigs count for an effect."""
        first, most = {}, {}
        for effect in [None, *candidates]:
            if effect is not None and REGISTRY.get(effect).kind == "measurement":
                continue  # a reading is the base model's emulator read (emulators.read_emulators): no runs
            for rig in self.rigs:
                if effect is not None and acting is not None and rig not in acting.get(effect, ()):
                    continue
                n = self.points_per_model(effect) * len(self.rig_keys(rig))
                first[rig] = first.get(rig, 0) + n * self.repeats
                most[rig] = most.get(rig, 0) + n * self.max_repeats
        return first, most

    def planned_runs(self, candidates: list, acting: dict | None = None) -> tuple[int, int]:
        """(runs at the first seeds, runs at most) that the emulators of the base model and of ``candidates``
        need (only on the rigs in ``acting``, when given), before any is simulated (the cache may already hold
        some)."""
        first, most = self.planned_by_rig(candidates, acting)
        return sum(first.values()), sum(most.values())


def make_plan(measurements: MeasurementSet, base: ContactParams, *, repeats=2, per_axis=5, seed=0,
              setup_overrides=None, max_repeats: int | None = None) -> Plan:
    """The plan, checked: only the rigs diagnose can recalibrate, and one of them with enough conditions to hold
    some out (InputError otherwise)."""
    base = base.without_effects()
    groups = list(measurements.groups.items())
    rigs = sorted({c.rig for (c, _), _ in groups})
    tests = {r: bench_test(r) for r in rigs}   # the one base parameter each rig's data recalibrate, or why none
    unsupported = [r for r in rigs if tests[r].diagnosed_parameter is None]
    if unsupported:
        why = "; ".join(f"{r}: {tests[r].not_diagnosed}" for r in unsupported)
        raise InputError(f"diagnose supports the rigs {', '.join(diagnosable_rigs())}; got {', '.join(unsupported)}"
                         f" ({why})")
    base_keys = [tests[r].diagnosed_parameter for r in rigs]
    counts = {r: sum(1 for (c, _), _ in groups if c.rig == r) for r in rigs}
    heldout_rigs = [r for r, n in counts.items() if n >= MIN_HELDOUT_CONDITIONS]
    if not heldout_rigs:
        raise InputError(f"diagnose needs at least {MIN_HELDOUT_CONDITIONS} conditions of one rig to hold some "
                         f"out; got {counts}")
    bounds = {k: parameter_bounds(k, base.get(k)) for k in base_keys}
    for rig in rigs:  # a rig whose beans touch beans needs every pair representable at once
        if tests[rig].bean_bean:
            key = tests[rig].diagnosed_parameter
            bounds[key] = representable_bounds(key, bounds[key], base)
    return Plan(meas=measurements, base=base, groups=groups,
                measured={key: mean_and_se(values, log_scale(key[1]), trimmed(key[0].rig, key[1])) for key, values in groups},
                rigs=rigs, base_keys=base_keys, base_bounds=bounds,
                heldout_rigs=heldout_rigs, repeats=repeats,
                max_repeats=max(repeats, MAX_REPEATS if max_repeats is None else max_repeats),
                per_axis=per_axis, seed=seed, setup_overrides=setup_overrides)
