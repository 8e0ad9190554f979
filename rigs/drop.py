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
from rigs.contract import Rig, SimulationFailure
from rigs.parts import create_static_part
from rigs.world import STATE_CHECK_STEPS, World, WorldSettings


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
    plate_size_mm : side of the square Q235 plate, mm (a bean bouncing off it is a failed run).
    time_step_s : engine step, s.
    phase_jitter : spread the impact phase within a step (see module docstring).
    bean : the simulated bean.
    """

    name: ClassVar[str] = "drop"
    observables: ClassVar[tuple[str, ...]] = ("rebound_mm", "restitution_eq7")

    drop_height_mm: float = field(default=360.0, metadata={
        "help": "release height of the bean's lowest point above the plate, mm, 5-5000"})
    plate_size_mm: float = field(default=1000.0, metadata={
        "help": "side of the square Q235 plate, mm (a bean bouncing off it is a failed run)"})
    time_step_s: float = field(default=1e-4, metadata={
        "help": "engine time step, s; the mean rebound converges below about 1e-4 s (BENCHMARKS.md)"})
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

    def _simulate(self, params: ContactParams, seed: int):
        model, coeffs, effects = self._prepare(params)
        settings = WorldSettings(time_step_s=self.time_step_s, contact_breaking_threshold_m=self._breaking_threshold_m())
        g, dt = settings.gravity_m_s2, settings.time_step_s
        rng = np.random.default_rng(seed)
        h1 = self.drop_height_mm * 1e-3
        impact_speed = math.sqrt(2 * g * h1)
        jitter = rng.random() * impact_speed * dt if self.phase_jitter else 0.0
        q = random_orientation(rng)

        with World(settings, effects=effects) as world:
            c = world.client
            side = self.plate_size_mm * 1e-3
            plate_mesh = trimesh.creation.box([side, side, 0.01])
            plate_mesh.apply_translation([0, 0, -0.005])  # top face at z = 0
            plate = create_static_part(c, plate_mesh, friction=coeffs.steel_friction,
                                       restitution=coeffs.steel_restitution,
                                       rolling_friction_m=coeffs.steel_rolling_friction_m, name="Q235 plate")
            world.register_steel(plate, coeffs)
            rot0 = np.array(c.getMatrixFromQuaternion(q)).reshape(3, 3)
            z0 = h1 + jitter - model.lowest_point_offset(rot0)
            bean = create_bean_body(c, model, coeffs, position_m=(0.0, 0.0, z0), orientation_xyzw=q)
            world.register_bean(bean, model, coeffs)
            inertia = model.inertia_kg_m2
            mass = model.mass_kg

            def lowest_and_energy():
                pos, orn = c.getBasePositionAndOrientation(bean)
                lin, ang = c.getBaseVelocity(bean)
                rot = np.array(c.getMatrixFromQuaternion(orn)).reshape(3, 3)
                low = pos[2] + model.lowest_point_offset(rot)
                w_body = rot.T @ np.asarray(ang)
                energy = mass * g * pos[2] + 0.5 * mass * float(np.dot(lin, lin)) + 0.5 * float(w_body @ (inertia * w_body))
                return pos, low, energy

            _, _, energy0 = lowest_and_energy()
            plate_box_min, plate_box_max = [-side / 2, -side / 2, -0.01], [side / 2, side / 2, z0 + 1.0]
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
            for step in range(1, max_steps + 1):
                world.step()
                if step % STATE_CHECK_STEPS == 0:  # NaN, off the plate or a blow-up: a failed run
                    world.bean_states(plate_box_min, plate_box_max)
                pos, low, energy = lowest_and_energy()
                if check_energy and energy > energy0 * 1.02 + 1e-9:
                    raise SimulationFailure(
                        f"energy rose to {energy / energy0:.3f} x its initial value at t = {step * dt:.4f} s")
                if first_contact_step is None:
                    if any(cp[9] > 0 for cp in c.getContactPoints(bean, plate)):
                        first_contact_step = step
                        # After the first impact the bean can rise at most back to H1: that flight time
                        # bounds the window in which its highest point is looked for.
                        end_step = min(max_steps, step + int((2 * math.sqrt(2 * h1 / g) + 0.05) / dt))
                    continue
                best = max(best, low)
                if step >= end_step:
                    break
                if check_energy and energy / (mass * g) - r_min < best:
                    break
            world.bean_states(plate_box_min, plate_box_max)  # the state the rebound was read from
            if first_contact_step is None:
                raise SimulationFailure("the bean never touched the plate")
        rebound_mm = max(best, 0.0) * 1e3
        values = {"rebound_mm": rebound_mm, "restitution_eq7": math.sqrt(rebound_mm / self.drop_height_mm)}
        meta = {"first_impact_s": first_contact_step * dt, "simulated_s": step * dt,
                "impact_speed_m_s": impact_speed, "release_jitter_mm": jitter * 1e3}
        return values, meta
