"""The incline roll test for bean-steel rolling friction (paper Fig. 4, eq. 10).

Bench: a bean released from rest S = 50 mm up a 30 deg Q235 incline rolls down and on along the horizontal
Q235 plane; L is the horizontal distance from the foot of the incline to where it stops, and eq. (10),
m g S sin(beta) = m g (S cos(beta) + L) X, gives X = S sin(beta) / (S cos(beta) + L).

Here S is measured along the slope from the foot to the bean's contact point, and L from the foot to the
bean's centre of mass when it stops. "Stopped" means its speed stayed below 0.5 mm/s (and its spin below
0.05 rad/s) for 0.1 s, read every STATE_CHECK_STEPS steps (1 ms at the default step); a bean still moving at
``max_time_s``, one that stops on the incline, or one that leaves the plane is a failed run, not a number.

Release orientation: long axis horizontal and across the slope (the bench's), spun about that axis by a seeded
random angle; ``orientation=random`` draws the whole orientation from the seed instead.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import trimesh

from beans import BeanSpec, create_bean_body, random_orientation
from beans._validate import in_range
from beans.materials import ContactParams
from rigs.contract import Bounds, Rig, SimulationFailure
from rigs.parts import create_static_part
from rigs.world import STATE_CHECK_STEPS, World, WorldSettings

ORIENTATIONS = ("across", "random")
STOP_SPEED_M_S = 5e-4
STOP_SPIN_RAD_S = 0.05
STOP_HOLD_S = 0.1


@dataclass(frozen=True)
class RollRig(Rig):
    name: ClassVar[str] = "roll"
    observables: ClassVar[tuple[str, ...]] = ("roll_distance_mm", "rolling_friction_eq10")
    log_scale_observables: ClassVar[frozenset[str]] = frozenset({"roll_distance_mm"})
    observable_help: ClassVar[dict[str, str]] = {
        "roll_distance_mm": "L: from the foot of the incline to where the bean stops, mm",
        "rolling_friction_eq10": "the paper's eq. (10) from it, S sin(beta) / (S cos(beta) + L); derived"}

    def measurement_bounds(self) -> dict[str, Bounds]:
        # Eq. (10): mu_r = S sin(beta) / (S cos(beta) + L), so L >= 0 bounds it by tan(beta).
        return {"roll_distance_mm": Bounds(0.0, self.plane_length_mm, f"the bean rolls on the {self.plane_length_mm:g} "
                                           "mm horizontal plane (plane_length_mm)"),
                "rolling_friction_eq10": Bounds(0.0, math.tan(math.radians(self.incline_deg)),
                                                f"eq. (10) at a {self.incline_deg:g} deg incline lies in [0, tan beta]")}

    incline_deg: float = field(default=30.0, metadata={"help": "incline angle beta, deg, 5-60"})
    release_mm: float = field(default=50.0, metadata={
        "help": "release distance S along the slope from the foot to the bean's contact point, mm"})
    orientation: str = field(default="across", metadata={
        "help": "release orientation: across (long axis across the slope, seeded spin) or random"})
    plane_length_mm: float = field(default=1500.0, metadata={"help": "length of the horizontal plane, mm"})
    max_time_s: float = field(default=15.0, metadata={"help": "simulated time after which a moving bean fails, s"})
    time_step_s: float = field(default=1e-4, metadata={"help": "engine time step, s"})
    bean: BeanSpec = field(default_factory=BeanSpec)

    def __post_init__(self):
        in_range("roll", "incline_deg", self.incline_deg, 5.0, 60.0)
        in_range("roll", "release_mm", self.release_mm, 5.0, 500.0)
        if self.orientation not in ORIENTATIONS:
            raise ValueError(f"roll.orientation = {self.orientation!r}: must be one of {', '.join(ORIENTATIONS)}")
        in_range("roll", "plane_length_mm", self.plane_length_mm, 100.0, 20000.0)
        in_range("roll", "max_time_s", self.max_time_s, 0.1, 600.0)
        WorldSettings(time_step_s=self.time_step_s)

    def _simulate(self, params: ContactParams, seed: int):
        model, coeffs, effects = self._prepare(params)
        settings = WorldSettings(time_step_s=self.time_step_s)
        dt = settings.time_step_s
        rng = np.random.default_rng(seed)
        beta = math.radians(self.incline_deg)
        s_release = self.release_mm * 1e-3
        steel = dict(friction=coeffs.steel_friction, restitution=coeffs.steel_restitution,
                     rolling_friction_m=coeffs.steel_rolling_friction_m)
        with World(settings, effects=effects) as world:
            c = world.client
            plane_len = self.plane_length_mm * 1e-3
            floor = trimesh.creation.box([plane_len + 0.2, 0.3, 0.01])
            floor.apply_translation([(plane_len + 0.2) / 2 - 0.2, 0, -0.005])  # top at z = 0, foot at x = 0
            world.register_steel(create_static_part(c, floor, name="Q235 plane", **steel), coeffs)
            slope_len = max(0.15, 2 * s_release)
            incline = trimesh.creation.box([slope_len, 0.3, 0.01])
            incline.apply_translation([-slope_len / 2, 0, -0.005])  # top face from x = -slope_len to the hinge
            incline_q = c.getQuaternionFromEuler([0, beta, 0])      # rotate about y: rises towards -x
            world.register_steel(create_static_part(c, incline, orientation_xyzw=incline_q, name="Q235 incline",
                                                    **steel), coeffs)

            if self.orientation == "across":
                q = c.getQuaternionFromEuler([rng.uniform(0, 2 * math.pi), 0, math.pi / 2])
            else:
                q = random_orientation(rng)
            rot = np.array(c.getMatrixFromQuaternion(q)).reshape(3, 3)
            normal = np.array([math.sin(beta), 0.0, math.cos(beta)])
            up_slope = np.array([-math.cos(beta), 0.0, math.sin(beta)])
            support = float(np.max(-(model.centres_m @ rot.T) @ normal + model.radii_m))
            com = up_slope * s_release + normal * (support + 1e-6)
            bean = create_bean_body(c, model, coeffs, position_m=com, orientation_xyzw=q)
            world.register_bean(bean, model, coeffs)

            steps_max = int(self.max_time_s / dt)
            hold_steps = int(STOP_HOLD_S / dt)
            still = 0
            box = ([-slope_len - 0.05, -0.15, -0.01], [plane_len, 0.15, 1.0])  # incline and plane, generously
            pos = com
            # The stop is checked where the state is (every STATE_CHECK_STEPS steps): checked at every step,
            # the reads cost as much as the engine's step (bench/bench_rig_speed.py), and a bean slower than
            # 0.5 mm/s moves under 1 um in the steps between two checks.
            for step in range(1, steps_max + 1):
                world.step()
                if step % STATE_CHECK_STEPS:
                    continue
                positions, velocities = world.bean_states(*box)  # NaN, off the plane, a blow-up: a failed run
                pos = positions[0]
                _, ang = c.getBaseVelocity(bean)
                if math.hypot(*velocities[0]) < STOP_SPEED_M_S and math.hypot(*ang) < STOP_SPIN_RAD_S:
                    still += STATE_CHECK_STEPS
                    if still >= hold_steps:
                        break
                else:
                    still = 0
            else:
                world.bean_states(*box)
                raise SimulationFailure(f"the bean was still moving after {self.max_time_s} s "
                                        f"(at x = {pos[0] * 1e3:.1f} mm); raise max_time_s or rolling friction")
            world.bean_states(*box)  # the state the distance is read from
        if pos[0] <= 0:
            raise SimulationFailure(f"the bean stopped on the incline, {-pos[0] * 1e3:.1f} mm short of the foot")
        distance_mm = pos[0] * 1e3
        x_eq10 = self.release_mm * math.sin(beta) / (self.release_mm * math.cos(beta) + distance_mm)
        return ({"roll_distance_mm": distance_mm, "rolling_friction_eq10": x_eq10},
                {"simulated_s": step * dt, "lateral_drift_mm": pos[1] * 1e3})
