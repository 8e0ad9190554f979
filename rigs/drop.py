"""The free-fall test: a bean dropped onto a Q235 plate, its rebound measured.

Bench (paper, eq. 7): released at rest from H1 = 360 mm, the largest height H2 reached after the impact is
read off video; x1 = sqrt(H2 / H1).

Measurement here: ``rebound_mm`` is the largest height of the bean's lowest point above the plate at any time
after the first impact (all later bounces included, as a video would show them), and ``restitution_eq7`` is
sqrt(rebound_mm / drop_height_mm).

The impact-phase artefact (docs/paper-notes.md, drop probe): with the release height fixed, the rebound of a clump depended on
where the impact fell within a time step, so a rig could measure the engine rather than the bean. The release
height is therefore raised by a seeded random fraction of one step's fall at impact speed (under 1 mm at
0.1 ms), which spreads the impact phase uniformly across repeats; ``phase_jitter=False`` switches it off to
see the artefact.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import trimesh

from beans import BeanSpec, create_bean_body, random_orientation
from beans.materials import ContactParams
from rigs.contract import Bounds, Rig, SimulationFailure
from rigs.parts import create_static_part
from rigs.world import STATE_CHECK_STEPS, World, WorldSettings


FLIGHT_MM = 2.0  # a rebound counts as a flight once the lowest point has risen this far (chatter stays below)


def _min_support_m(model) -> float:
    """Smallest distance from the centre of mass to the clump's lowest point over 4000 directions, m."""
    n = 4000
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5 ** 0.5) * i
    dirs = np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
    support = (dirs @ model.centres_m.T + model.radii_m[None, :]).max(axis=1)
    # A sampled minimum can only overestimate the true one: subtract the sampling's worst case (about 1 %).
    return float(support.min()) * 0.99


@dataclass(frozen=True)
class DropRig(Rig):
    """Free-fall rebound test.

    drop_height_mm : lowest point of the bean above the plate at release, mm.
    plate_size_mm : side of the square Q235 plate, mm (a bean that bounces off its edge has its rebound read until
        it falls past the plate's surface).
    time_step_s : engine step, s.
    phase_jitter : spread the impact phase within a step (see module docstring).
    bean : the simulated bean.
    """

    name: ClassVar[str] = "drop"
    observables: ClassVar[tuple[str, ...]] = ("rebound_mm", "restitution_eq7")
    log_scale_observables: ClassVar[frozenset[str]] = frozenset({"rebound_mm"})
    observable_help: ClassVar[dict[str, str]] = {
        "rebound_mm": "height of the first rebound: the bean's lowest point above the plate at its highest, mm",
        "restitution_eq7": "the paper's eq. (7) from it, sqrt(rebound / drop height); derived, not a reading"}

    def measurement_bounds(self) -> dict[str, Bounds]:
        # A rebound above the release would have gained energy; eq. (7) is then above 1.
        return {"rebound_mm": Bounds(0.0, self.drop_height_mm, f"a rebound from a {self.drop_height_mm:g} mm drop "
                                     "lies between 0 and the drop height"),
                "restitution_eq7": Bounds(0.0, 1.0, "eq. (7), sqrt(H2 / H1), lies in [0, 1]")}

    drop_height_mm: float = field(default=360.0, metadata={
        "help": "release height of the bean's lowest point above the plate, mm, 5-5000"})
    plate_size_mm: float = field(default=1000.0, metadata={
        "help": "side of the square Q235 plate, mm (a bean bouncing off its edge is read until it falls past it)"})
    time_step_s: float = field(default=1e-4, metadata={
        "help": "engine time step, s; the mean rebound converges below about 1e-4 s (docs/bean-steel-uncertainty.md)"})
    phase_jitter: bool = field(default=True, metadata={
        "help": "raise the release by a seeded fraction of one step's fall, true/false (spreads the impact phase)"})
    bean: BeanSpec = field(default_factory=BeanSpec)

    def __post_init__(self):
        from beans._validate import in_range
        in_range("drop", "drop_height_mm", self.drop_height_mm, 5.0, 5000.0)
        in_range("drop", "plate_size_mm", self.plate_size_mm, 20.0, 5000.0)
        WorldSettings(time_step_s=self.time_step_s)

    def _breaking_threshold_m(self) -> float:
        # Contacts must be found before the bean passes the surface: at least two steps' fall at impact speed.
        return max(0.002, 2.0 * math.sqrt(2 * 9.81 * self.drop_height_mm * 1e-3) * self.time_step_s)

    bean_bean_contacts: ClassVar[bool] = False  # a single bean on steel: only the bean-steel pair is solved
    first_rebound_only: ClassVar[bool] = False  # the bench's video: the highest point of every later bounce too

    def _build_target(self, world, model, coeffs, rng) -> tuple[float, tuple[float, float]]:
        """The surface the bean is dropped on: (its top's height m, the release point's x, y m). Here the
        Q235 plate, top face at z = 0, released over its centre."""
        side = self.plate_size_mm * 1e-3
        plate_mesh = trimesh.creation.box([side, side, 0.01])
        plate_mesh.apply_translation([0, 0, -0.005])  # top face at z = 0
        plate = create_static_part(world.client, plate_mesh, friction=coeffs.steel_friction,
                                   restitution=coeffs.steel_restitution,
                                   rolling_friction_m=coeffs.steel_rolling_friction_m, name="Q235 plate")
        world.register_steel(plate, coeffs)
        return 0.0, (0.0, 0.0)

    def _simulate(self, params: ContactParams, seed: int):
        model, coeffs, effects = self._prepare(params, bean_bean_contacts=self.bean_bean_contacts)
        settings = WorldSettings(time_step_s=self.time_step_s, contact_breaking_threshold_m=self._breaking_threshold_m())
        g, dt = settings.gravity_m_s2, settings.time_step_s
        rng = np.random.default_rng(seed)
        h1 = self.drop_height_mm * 1e-3
        impact_speed = math.sqrt(2 * g * h1)
        jitter = rng.random() * impact_speed * dt if self.phase_jitter else 0.0
        q = random_orientation(rng)

        with World(settings, effects=effects) as world:
            c = world.client
            surface, (x0, y0) = self._build_target(world, model, coeffs, rng)
            rot0 = np.array(c.getMatrixFromQuaternion(q)).reshape(3, 3)
            z0 = surface + h1 + jitter - model.lowest_point_offset(rot0)
            bean = create_bean_body(c, model, coeffs, position_m=(x0, y0, z0), orientation_xyzw=q)
            world.register_bean(bean, model, coeffs)
            best, first_contact_step, step = self._rebound(world, bean, model, surface, h1, jitter, z0)
        rebound_mm = max(best, 0.0) * 1e3
        values = {"rebound_mm": rebound_mm, "restitution_eq7": math.sqrt(rebound_mm / self.drop_height_mm)}
        meta = {"first_impact_s": first_contact_step * dt, "simulated_s": step * dt,
                "impact_speed_m_s": impact_speed, "release_jitter_mm": jitter * 1e3}
        return values, meta

    def _rebound(self, world, bean, model, surface: float, h1: float, jitter: float, z0: float):
        """Step the released bean through its first impact and read the rebound: (the highest rise of its lowest
        point above the surface after the impact in m, the step of first contact, the last step)."""
        c, g, dt = world.client, world.settings.gravity_m_s2, world.settings.time_step_s
        side = self.plate_size_mm * 1e-3
        state = _StateReader(c, bean, model, surface, g)
        _, _, energy0 = state.read()
        # A bean may bounce off the plate's edge (a tumbling clump leaves a 1 m plate in ~2 of 10 drops from
        # 1 m): that is still a rebound, in flight beside the plate until it falls past the plate's surface,
        # not a failure. Sideways it cannot get further than its impact speed times the rebound window, ~4 H1.
        reach = 4 * h1 + 0.1
        half = side / 2 + reach
        plate_box_min, plate_box_max = [-half, -half, -0.01], [half, half, z0 + 1.0]
        check_energy = not any(e.adds_energy for e in world.effects)
        # Early end: with energy not rising, the lowest point can never again rise above
        # E / (m g) - r_min (all energy as height of the centre of mass, minus the smallest distance from the
        # centre of mass to the lowest point over all orientations); once that is below the best rise so far,
        # nothing later can beat it.
        r_min = _min_support_m(model) - 1e-6
        fall_time = math.sqrt(2 * (h1 + jitter) / g)
        max_steps = int((fall_time + 2 * math.sqrt(2 * h1 / g) + 0.1) / dt)
        first_contact_step = None
        end_step = max_steps
        best = -math.inf
        risen = False
        for step in range(1, max_steps + 1):
            world.step()
            if step % STATE_CHECK_STEPS == 0:  # NaN, off the plate or a blow-up: a failed run
                world.bean_states(plate_box_min, plate_box_max)
            # In free fall nothing is read but the energy, and that only as the blow-up check (every
            # STATE_CHECK_STEPS steps, like the state): reading it at every step was a quarter of a drop's cost.
            falling = first_contact_step is None
            if not falling or step % STATE_CHECK_STEPS == 0:
                pos, low, energy = state.read()
                if check_energy and energy > energy0 * 1.02 + 1e-9:
                    raise SimulationFailure(
                        f"energy rose to {energy / energy0:.3f} x its initial value at t = {step * dt:.4f} s")
            if falling:
                if any(cp[9] > 0 for cp in c.getContactPoints(bean)):  # the bean touches only the target
                    first_contact_step = step
                    # After the first impact the bean can rise at most back to H1: that flight time
                    # bounds the window in which its highest point is looked for.
                    end_step = min(max_steps, step + int((2 * math.sqrt(2 * h1 / g) + 0.05) / dt))
                continue
            best = max(best, low)
            if step >= end_step:
                break
            if low < 0 and max(abs(pos[0]), abs(pos[1])) > side / 2:
                break  # off the plate's edge and fallen past its surface: the rebound is over
            if self.first_rebound_only:
                risen = risen or low > FLIGHT_MM * 1e-3
                touching = [cp[2] for cp in c.getContactPoints(bean) if cp[9] > 0]
                if (risen and touching) or any(b in world.steel_bodies for b in touching):
                    break  # landed again, or reached the steel beyond the target: the first rebound is over
            if check_energy and energy / (state.mass * g) - r_min - surface < best:
                break
        world.bean_states(plate_box_min, plate_box_max)  # the state the rebound was read from
        if first_contact_step is None:
            raise SimulationFailure("the bean never touched the plate")
        return best, first_contact_step, step


@dataclass(frozen=True)
class BedDropRig(DropRig):
    """The free-fall test onto a bed of beans glued flat to a Q235 plate (rigs/bed.py): the bean-bean
    restitution's bench test. ``drop_height_mm`` and ``rebound_mm`` are counted from the bed's top (the highest
    point of its flat-lying beans), ``rebound_mm`` is the first rebound's apex. The release point is over the
    middle bed bean's centre (``aim``): where on a bean, or between beans, a hand-released bean lands made
    rebounds scatter 63 % (15 % aimed), so the bench drops through a tube standing over a bean."""

    name: ClassVar[str] = "bed_drop"
    bean_bean_contacts: ClassVar[bool] = True
    # Off a rounded bed bean the bean flies sideways and may land beyond the bed, on steel: only the first
    # rebound (until it lands again, having risen FLIGHT_MM, or touches the steel) is the bean-bean one.
    first_rebound_only: ClassVar[bool] = True
    # An impact on a rounded bean throws the bean sideways (up to ~0.9 m/s seen from 360 mm): within the
    # ~0.6 s the rebound is watched it can travel up to the impact speed x that time, 1.6 m from the centre.
    plate_size_mm: float = field(default=3400.0, metadata={
        "help": "side of the square Q235 plate under the bed, mm (a bean bouncing off it is a failed run)"})
    bed_size_mm: float = field(default=120.0, metadata={
        "help": "side of the square bed of glued beans, mm (the plate around it is steel), 30-1000"})
    aim: str = field(default="centre", metadata={
        "help": "release point: 'centre' (over the middle bed bean's centre, as through a drop tube standing over "
                "it: only the dropped bean's orientation varies; rebounds scatter 15 %) or 'random' (seeded, "
                "uniform over the middle bed bean's footprint, as a hand release; 63 %, for 35x less information a "
                "drop on the restitution; docs/bean-bean-information.md). The default was 'random' before 2026-12-17"})

    def __post_init__(self):
        super().__post_init__()
        from beans._validate import in_range
        in_range("bed_drop", "bed_size_mm", self.bed_size_mm, 30.0, min(1000.0, self.plate_size_mm))
        # The bed as a whole: it spans at least three bean lengths, so a bean landing on the middle bed bean and
        # tumbling off it still lands on beans (a 40 mm bean on a 30 mm bed had given a rebound off the plate).
        if self.bed_size_mm < 3 * self.bean.length_mm:
            raise ValueError(f"bed_drop.bed_size_mm = {self.bed_size_mm:g}: must be at least three bean lengths "
                             f"({3 * self.bean.length_mm:g} mm for a {self.bean.length_mm:g} mm bean) so the dropped "
                             "bean lands on the bed")
        if self.aim not in ("random", "centre"):
            raise ValueError(f"bed_drop.aim = {self.aim!r}: must be 'random' or 'centre'")

    def _build_target(self, world, model, coeffs, rng):
        from rigs.bed import bed_layout, bed_top_m, create_bean_bed
        super()._build_target(world, model, coeffs, rng)  # the steel plate under the bed
        # The bed's beans are not the world's beans (effects act on the moving bean) but bean surfaces: an effect
        # between beans acts at the bean's contacts with them, an effect on steel does not (World.is_bean).
        for body in create_bean_bed(world.client, model, coeffs, bed_layout(model, rng, self.bed_size_mm)):
            world.register_bean_surface(body)
        spec = model.spec
        u, v = rng.random(2)  # drawn for either aim, so a seed gives the same bed under both
        if self.aim == "centre":
            return bed_top_m(model), (0.0, 0.0)
        return bed_top_m(model), ((u - 0.5) * (spec.length_mm + 1.0) * 1e-3, (v - 0.5) * (spec.width_mm + 1.0) * 1e-3)


class _StateReader:
    """The bean's lowest point above the surface and its mechanical energy, read from the engine each step."""

    def __init__(self, client, bean, model, surface: float, g: float):
        self.client, self.bean, self.model, self.surface, self.g = client, bean, model, surface, g
        self.inertia, self.mass = model.inertia_kg_m2, model.mass_kg

    def read(self):
        """(position, lowest point above the surface in m, energy in J)."""
        c = self.client
        pos, orn = c.getBasePositionAndOrientation(self.bean)
        lin, ang = c.getBaseVelocity(self.bean)
        rot = np.array(c.getMatrixFromQuaternion(orn)).reshape(3, 3)
        low = pos[2] + self.model.lowest_point_offset(rot) - self.surface  # above the surface
        w_body = rot.T @ np.asarray(ang)
        energy = (self.mass * self.g * pos[2] + 0.5 * self.mass * float(np.dot(lin, lin))
                  + 0.5 * float(w_body @ (self.inertia * w_body)))
        return pos, low, energy
