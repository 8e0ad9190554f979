"""The base of every effect: its parameters (units, bounds, defaults) and the hooks a World calls."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np



@dataclass(frozen=True)
class EffectParameter:
    unit: str
    low: float
    high: float
    default: float
    help: str

    def __post_init__(self):
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (self.low, self.high, self.default)):
            raise ValueError(f"effect parameter ({self.help!r}): low, high and default must be finite numbers")
        if not self.low <= self.default <= self.high:
            raise ValueError(f"effect parameter ({self.help!r}): needs low <= default <= high, got "
                             f"{self.low} <= {self.default} <= {self.high}")


class Effect:
    """Base class. Subclasses set the ClassVars and implement ``before_step(world)``."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    explanation: ClassVar[str] = ""
    reference: ClassVar[str] = ""
    look_alikes: ClassVar[str] = ""  # what else makes the same signature in the bench data, to rule out first
    parameters: ClassVar[dict[str, EffectParameter]] = {}
    strength: ClassVar[str] = ""  # the parameter whose value 0 switches the effect off
    adds_energy: ClassVar[bool] = False  # True if it can do positive work (rigs then skip the energy-rise check)
    # "physics" acts on the beans in the world; "measurement" changes how a bench reads a result (a reading
    # offset): the same runs, other numbers. Measurement effects are look-alikes to rule out, not physics to add.
    kind: ClassVar[str] = "physics"
    # Tested by `diagnose` unless --effects names others. A candidate joins the default set once its rates are
    # measured (docs/diagnosis-rates.md): each candidate shares the family's significance level and changes every rate.
    default_candidate: ClassVar[bool] = True

    def __init__(self, **values):
        unknown = set(values) - set(self.parameters)
        if unknown:
            raise ValueError(f"effects.{self.name}: unknown parameter {sorted(unknown)[0]!r}; "
                             f"allowed: {', '.join(self.parameters)}")
        self.values = {}
        for key, spec in self.parameters.items():
            v = float(values.get(key, spec.default))
            if not (math.isfinite(v) and spec.low <= v <= spec.high):
                raise ValueError(f"effects.{self.name}.{key} = {v!r}: must lie in [{spec.low}, {spec.high}] {spec.unit}")
            self.values[key] = v

    @property
    def active(self) -> bool:
        return self.values[self.strength] != 0.0

    def before_step(self, world) -> None:  # pragma: no cover - every physics effect overrides it
        raise NotImplementedError

    def reads(self, rig: str, values: dict) -> dict:
        """The observables as the bench would read them (measurement effects change them; physics ones do not)."""
        return values

    @classmethod
    def affine_reading(cls, observable: str, strength):
        """(slope, intercept) of how this effect reads ``observable`` at ``strength`` (a number or an array):
        every run's reading is slope * true + intercept, so the mean of the readings is the reading of the mean
        and a diagnosis composes the base model's emulator with it instead of emulating the reading (no runs,
        no second axis to learn). None for an observable the effect leaves alone (every physics effect's)."""
        return None

    @classmethod
    def describe(cls) -> dict:
        return {"name": cls.name, "kind": cls.kind, "default_candidate": cls.default_candidate,
                "summary": cls.summary, "explanation": cls.explanation,
                "reference": cls.reference, "strength_parameter": cls.strength,
                "parameters": {k: {"unit": p.unit, "low": p.low, "high": p.high, "default": p.default,
                                   "help": p.help, "key": f"effects.{cls.name}.{k}"}
                               for k, p in cls.parameters.items()}}


def _steel_contact_forces(world, bean) -> list[tuple[int, float]]:
    """(steel part, normal force N) of each contact point of a bean with steel this step, part by part in the order
    the rig registered them and, within a part, in the engine's own order. One query a steel part a step, shared by
    every effect and bean (World.step_cache), not one a bean: a bean's own query returns its contacts with other
    beans too, and on a 1500-bean silo that cost each contact effect several times the step it acts in
    (bench/bench_effect_cost.py). The points, and their order, are those the per-part queries give
    (tests/test_effects.py)."""
    by_bean = world.step_cache.get("steel_contact_forces")
    if by_bean is None:
        c, order = world.client, world.steel_order
        by_bean = {}
        for steel in sorted(order, key=order.get):
            glued = world.bean_surfaces.get(steel, frozenset())   # beans glued to the part are not steel
            for p in c.getContactPoints(steel):
                if glued is None or p[3] in glued:
                    continue
                other = p[2] if p[1] == steel else p[1]   # the part is A in its own query; the bean is B
                by_bean.setdefault(other, []).append((steel, p[9]))
        world.step_cache["steel_contact_forces"] = by_bean
    return by_bean.get(bean.body, [])


def _steel_within(world, bean, reach_m: float) -> list:
    """The steel parts with a link whose bounding box lies within reach_m of the bean's: the only ones a
    closest-point query with that reach can find a point on (PyBullet's getAABB is computed from the current
    pose, not the last step's; a part's collision shape may sit on a link, as the slide's hinged plate does).
    A rolling bean is far from the incline once it is on the plane; asking there cost a query a step. The parts'
    boxes are read once a step (World.step_cache: nothing moves while the effects act), not once a bean: on a silo
    of 50 wall and floor parts that was 50 queries a bean a step."""
    boxes = world.step_cache.get("steel_boxes")
    if boxes is None:
        c = world.client
        owners, lows, highs = [], [], []
        for i, steel in enumerate(world.steel_bodies):
            glued = world.bean_surfaces.get(steel, frozenset())
            for link in world.steel_links[steel]:
                if glued is None or link in glued:
                    continue   # a bed's bean glued to the part: no steel there
                slo, shi = c.getAABB(steel, link)  # parts move (the slide's tilting plate): read each step
                owners.append(i)
                lows.append(slo)
                highs.append(shi)
        boxes = (np.array(owners, int), np.array(lows, float).reshape(-1, 3), np.array(highs, float).reshape(-1, 3))
        world.step_cache["steel_boxes"] = boxes
    owners, lows, highs = boxes
    lo, hi = world.client.getAABB(bean.body)
    near = np.all(lows - np.asarray(hi) <= reach_m, axis=1) & np.all(np.asarray(lo) - highs <= reach_m, axis=1)
    hit = set(owners[near].tolist())
    return [steel for i, steel in enumerate(world.steel_bodies) if i in hit]


def _closest_steel_points(world, bean, steel: int, reach_m: float) -> list:
    """The bean's closest points within reach_m on a steel part: on its steel links only, where beans are glued to
    it (a bed on a plate: those are beans, not steel); one query for a part without glued beans."""
    c = world.client
    glued = world.bean_surfaces.get(steel, frozenset())
    if glued is None:
        return []
    if not glued:
        return c.getClosestPoints(bean.body, steel, reach_m)
    return [p for link in world.steel_links[steel] if link not in glued
            for p in c.getClosestPoints(bean.body, steel, reach_m, linkIndexB=link)]


def _bean_contacts(world) -> dict[int, list[tuple]]:
    """{bean body: [(point on it, unit normal from it towards the other bean, gap m)]} of every contact point
    between two beans this step (the world's beans, a sled's glued ones, a bed's: World.is_bean), one query for the
    whole world a step (World.step_cache). A bean touching a bean has a point in each's list."""
    found = world.step_cache.get("bean_contacts")
    if found is None:
        found = {}
        is_bean, moving = world.is_bean, world.bean_bodies
        for p in world.client.getContactPoints():
            a, b = p[1], p[2]
            if a == b or not (is_bean(a, p[3]) and is_bean(b, p[4])):
                continue
            nx, ny, nz = p[7]   # on B, towards A
            if a in moving:
                found.setdefault(a, []).append((p[5], (-nx, -ny, -nz), p[8]))
            if b in moving:
                found.setdefault(b, []).append((p[6], (nx, ny, nz), p[8]))
        world.step_cache["bean_contacts"] = found
    return found
