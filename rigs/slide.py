"""The inclined-plate (tilting) test for bean-steel static friction (paper Fig. 3).

Bench: a plate with beans glued to it rests, beans down, on a Q235 measuring plate; one end of the measuring
plate is pulled up slowly until the bean plate starts to slide; f = tan(alpha).

Here the measuring plate is a link of a multibody hinged at its lower edge and driven by a velocity motor, so
it has a real angular velocity (a body moved by resetBasePositionAndOrientation has none, and friction against
it would be wrong). The glued beans and their carrier are one rigid compound body.

Onset (``slide_angle_deg``): the tilt at which the slider's speed along the slope, relative to the measuring
plate and averaged over 10 ms, first exceeds ``onset_speed_mm_s`` (1 mm/s), counted only if it then slides
``confirm_mm`` (1 mm, what an observer sees) without stopping. Why a speed and not a distance: a multi-contact
slider in Bullet creeps slowly before it breaks away (about 0.03 mm per degree of tilt, measured), so a small
distance threshold fires degrees early, while the angle at 1 mm lags the onset by about 0.34 deg at 1 deg/s
(past the onset the slider accelerates in proportion to the excess tilt). The speed threshold lags by about
0.1 deg and ignores creep: a flat block and glued beans both start within 0.05 deg of atan(mu).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from beans import BeanSpec
from beans._validate import in_range
from beans.materials import ContactParams
from rigs.contract import Bounds, Rig, SimulationFailure
from rigs.world import STATE_CHECK_STEPS, World, WorldSettings

SLIDERS = ("beans", "block")
MAX_COMPOUND_CHILDREN = 16   # PyBullet's createCollisionShapeArray silently drops children beyond this
CONTACT_BAND_M = 5e-5        # spheres whose lowest point is this close to the contact plane may touch
# A start at or above the onset makes the slider slide while it settles or as soon as the tilt starts; the rig
# then starts again this much lower (a bench operator tilts back and starts lower), down to 0, so a start angle
# only ever saves time and never sets the reading.
RESTART_LOWER_DEG = 5.0
# Where a run near the onset Coulomb friction predicts starts: atan(mu_s) less this. The glued-bean slider breaks
# away at atan(mu) within 0.05 deg from any start below it (tests/test_slide.py); effects that lower the onset
# (load-dependent friction) below the margin cost one settle (0.2 s simulated) and a restart.
COULOMB_START_MARGIN_DEG = 3.0


class _SlidAtStart(Exception):
    """The slider was already sliding when the tilt began: the start was at or above the onset."""


@dataclass(frozen=True)
class SlideRig(Rig):
    name: ClassVar[str] = "slide"
    observables: ClassVar[tuple[str, ...]] = ("slide_angle_deg", "static_friction_tan")
    observable_help: ClassVar[dict[str, str]] = {
        "slide_angle_deg": "the plate's tilt when the bean (or sled) starts to slide and goes on 1 mm, deg",
        "static_friction_tan": "tan of that angle; derived, not a reading"}

    def measurement_bounds(self) -> dict[str, Bounds]:
        return {"slide_angle_deg": Bounds(0.0, 90.0, "a tilting plate's angle", low_open=True, high_open=True),
                "static_friction_tan": Bounds(0.0, math.inf, "tan of a slide angle", high_open=True)}

    n_beans: int = field(default=6, metadata={"help": "beans glued to the sliding plate, integer 1-25"})
    tilt_rate_deg_s: float = field(default=1.0, metadata={"help": "tilting speed of the Q235 plate, deg/s"})
    start_angle_deg: float = field(default=0.0, metadata={
        "help": "tilt at which the slider is placed and the tilting starts, deg (below the onset; a speed-up "
                "for bean sliders, which break away at the same angle from any start; a box-box block does not)"})
    max_angle_deg: float = field(default=60.0, metadata={
        "help": "tilt at which a slider that has not slid is a failed run, deg"})
    onset_speed_mm_s: float = field(default=1.0, metadata={
        "help": "sliding speed along the slope (over 10 ms) that marks the onset, mm/s"})
    confirm_mm: float = field(default=1.0, metadata={"help": "displacement that confirms sliding, mm"})
    added_load_g: float = field(default=0.0, metadata={
        "help": "weight laid on the carrier, g (0-2000; the bench's way to vary the load per bean: with Coulomb "
                "friction the angle does not move with it, with load-dependent friction or cohesion it does)"})
    slider: str = field(default="beans", metadata={
        "help": "what slides: beans (glued beans, the bench) or block (a flat steel-faced block, for checks)"})
    time_step_s: float = field(default=1e-3, metadata={"help": "engine time step, s (quasi-static test)"})
    bean: BeanSpec = field(default_factory=BeanSpec)

    def __post_init__(self):
        if not isinstance(self.n_beans, int) or not 1 <= self.n_beans <= 25:
            raise ValueError(f"slide.n_beans = {self.n_beans!r}: must be an integer in [1, 25]")
        in_range("slide", "tilt_rate_deg_s", self.tilt_rate_deg_s, 0.01, 20.0)
        in_range("slide", "start_angle_deg", self.start_angle_deg, 0.0, 80.0)
        in_range("slide", "max_angle_deg", self.max_angle_deg, self.start_angle_deg + 0.1, 85.0)
        in_range("slide", "onset_speed_mm_s", self.onset_speed_mm_s, 0.01, 100.0)
        in_range("slide", "confirm_mm", self.confirm_mm, 0.01, 50.0)
        in_range("slide", "added_load_g", self.added_load_g, 0.0, 2000.0)
        if self.slider not in SLIDERS:
            raise ValueError(f"slide.slider = {self.slider!r}: must be one of {', '.join(SLIDERS)}")
        WorldSettings(time_step_s=self.time_step_s)

    def _create_slider(self, c, model, coeffs, position, orientation):
        """The slider: beans glued under a carrier plate, one rigid maximal-coordinates body; returns (body,
        its mass kg).

        PyBullet's createCollisionShapeArray keeps at most 16 children and silently drops the rest
        (tests/test_world.py), so the beans' full clumps cannot all be children. On a flat plate only each
        bean's lowest spheres can ever touch: the collision shape keeps the spheres whose lowest point lies
        within ``CONTACT_BAND_M`` of the contact plane (2 a bean for the paper's clump), while the mass is that
        of the whole beans and the carrier. The body origin is on the contact plane, under the beans' centre.
        """
        dyn = dict(lateralFriction=coeffs.bean_friction, restitution=coeffs.bean_restitution,
                   rollingFriction=coeffs.bean_rolling_friction_m, spinningFriction=0.0,
                   linearDamping=0.0, angularDamping=0.0, activationState=c.ACTIVATION_STATE_DISABLE_SLEEPING)
        if self.slider == "block":
            half = [0.02, 0.02, 0.003]
            body = c.createMultiBody(baseMass=0.01, baseCollisionShapeIndex=c.createCollisionShape(
                c.GEOM_BOX, halfExtents=half), basePosition=position, baseOrientation=orientation,
                useMaximalCoordinates=True)
            c.changeDynamics(body, -1, **dyn)
            return body, 0.01
        contact_spheres = self.contact_spheres(model)
        n = self.n_beans
        cols = math.ceil(math.sqrt(n))
        rows = math.ceil(n / cols)
        length = model.spec.length_mm * 1e-3
        width = model.spec.width_mm * 1e-3
        # Beans lie flat with the long axis across the slope (world y): body x -> world y.
        across = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        lowest = float((model.centres_m[:, 2] - model.radii_m).min())
        highest = float((model.centres_m[:, 2] + model.radii_m).max())
        types, radii, frames, halves = [], [], [], []
        for k in range(n):
            i, j = divmod(k, cols)
            offset = np.array([(i - (rows - 1) / 2) * (width + 0.003), (j - (cols - 1) / 2) * (length + 0.003), -lowest])
            for s in contact_spheres:
                types.append(c.GEOM_SPHERE)
                radii.append(float(model.radii_m[s]))
                frames.append((across @ model.centres_m[s] + offset).tolist())
                halves.append([0.0, 0.0, 0.0])
        carrier_half = [rows * (width + 0.003) / 2, cols * (length + 0.003) / 2, 0.001]
        types.append(c.GEOM_BOX)
        radii.append(0.0)
        frames.append([0.0, 0.0, highest - lowest + carrier_half[2]])
        halves.append(carrier_half)
        shape = c.createCollisionShapeArray(shapeTypes=types, radii=radii, halfExtents=halves,
                                            collisionFramePositions=frames)
        carrier_mass = self._carrier_mass_kg(carrier_half)
        body = c.createMultiBody(baseMass=n * model.mass_kg + carrier_mass, baseCollisionShapeIndex=shape,
                                 basePosition=position, baseOrientation=orientation, useMaximalCoordinates=True)
        c.changeDynamics(body, -1, **dyn)
        return body, n * model.mass_kg + carrier_mass

    def _carrier_mass_kg(self, carrier_half) -> float:
        """The carrier (2 mm aluminium over the beans' footprint, so its share of the load per bean is the same
        for any number of beans) and the weight laid on it."""
        return 2700.0 * 8 * carrier_half[0] * carrier_half[1] * carrier_half[2] + self.added_load_g * 1e-3

    def contact_spheres(self, model) -> list[int]:
        """Indices of the clump spheres that can touch a flat plate when the bean lies flat."""
        lows = model.centres_m[:, 2] - model.radii_m
        chosen = [int(i) for i in np.flatnonzero(lows <= lows.min() + CONTACT_BAND_M)]
        if self.n_beans * len(chosen) + 1 > MAX_COMPOUND_CHILDREN:
            raise ValueError(
                f"slide.n_beans = {self.n_beans}: with {len(chosen)} contact spheres a bean, at most "
                f"{(MAX_COMPOUND_CHILDREN - 1) // len(chosen)} beans fit PyBullet's {MAX_COMPOUND_CHILDREN}-child "
                "compound limit")
        return chosen

    bean_bean_contacts: ClassVar[bool] = False  # glued beans on steel: only the bean-steel pair is solved
    settle_s: ClassVar[float] = 0.2  # the slider comes to rest on the plate before the tilt starts, s
    # A slider that rose or sank this much off where it settled has tipped or jumped: a failed run. On a flat plate
    # a sliding slider stays on it.
    max_lift_m: ClassVar[float] = 0.002

    def _surface_links(self, c, model, coeffs, rng) -> tuple[list[tuple[int, list, tuple]], float]:
        """Bodies glued to the measuring plate, as (collision shape, position in the plate's frame, orientation)
        links, and the height of the surface the slider stands on above the plate's top. Steel: none, 0."""
        return [], 0.0

    def sped_up_for(self, params: ContactParams) -> "SlideRig":
        return self.near_onset(params)

    def near_onset(self, params: ContactParams) -> "SlideRig":
        """This rig started COULOMB_START_MARGIN_DEG below the onset Coulomb friction predicts for ``params``
        (never below its own start): the same reading in less simulated tilt (the restart guards it). Glued
        beans on steel only: a block's box-box contact and a sled on a bed break away later from a higher start."""
        if self.slider != "beans" or self.bean_bean_contacts:
            return self
        predicted = math.degrees(math.atan(params.bean_steel.static_friction)) - COULOMB_START_MARGIN_DEG
        start = round(min(max(self.start_angle_deg, predicted), self.max_angle_deg - 1.0), 1)
        return self if start <= self.start_angle_deg else dataclasses.replace(self, start_angle_deg=start)

    def _simulate(self, params: ContactParams, seed: int):
        start_deg, restarts = self.start_angle_deg, []
        while True:
            try:
                values, metadata = self._simulate_from(params, seed, start_deg)
            except _SlidAtStart:
                if start_deg <= 0.0:
                    raise SimulationFailure("the slider slides on the level plate (no tilt holds it)") from None
                restarts.append(start_deg)
                start_deg = max(0.0, start_deg - RESTART_LOWER_DEG)
                continue
            if restarts:
                metadata["restarted_from_deg"] = restarts
            return values, metadata

    def _simulate_from(self, params: ContactParams, seed: int, start_deg: float):
        model, coeffs, effects = self._prepare(params, bean_bean_contacts=self.bean_bean_contacts)
        settings = WorldSettings(time_step_s=self.time_step_s)
        dt = settings.time_step_s
        rate = math.radians(self.tilt_rate_deg_s)
        start = math.radians(start_deg)
        with World(settings, effects=effects) as world:
            c = world.client
            plate, surface = self._build_plate(c, model, coeffs, seed)
            c.resetJointState(plate, 0, start, 0.0)
            # Slider placed 2/3 up the plate, its contact plane on the surface.
            tilt = c.getQuaternionFromEuler([0, -start, 0])
            tilt_rot = np.array(c.getMatrixFromQuaternion(tilt)).reshape(3, 3)
            lift = surface + (0.003 if self.slider == "block" else 0.0)  # the block's origin is its centre
            slider, slider_mass = self._create_slider(c, model, coeffs, (tilt_rot @ np.array([0.2, 0.0, lift])).tolist(),
                                                      tilt)
            world.register_steel(plate, coeffs)
            glued = range(1, c.getNumJoints(plate))   # the links after the plate's own: a bed's glued beans
            if len(glued):
                world.register_bean_surface(plate, glued)
            # A per-bean force (cohesion) scales with the glued beans' weight, not the carrier's or the load's.
            beans_mass = slider_mass if self.slider == "block" else self.n_beans * float(model.mass_kg)
            world.register_bean(slider, model, coeffs, mass_kg=slider_mass, beans_mass_kg=beans_mass)
            onset_angle, angle, steps = self._tilt_until_slide(world, plate, slider, start, rate)
        alpha = math.degrees(onset_angle)
        return ({"slide_angle_deg": alpha, "static_friction_tan": math.tan(onset_angle)},
                {"simulated_s": self.settle_s + steps * dt, "confirm_angle_deg": math.degrees(angle)})

    def _build_plate(self, c, model, coeffs, seed: int):
        """The measuring plate hinged at its lower edge, with whatever is glued to it: (body, height of the
        surface the slider stands on above the plate's top in m)."""
        plate_len, plate_half_w, plate_t = 0.30, 0.10, 0.01
        plate_shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=[plate_len / 2, plate_half_w, plate_t / 2],
                                             collisionFramePosition=[plate_len / 2, 0, -plate_t / 2])
        glued, surface = self._surface_links(c, model, coeffs, np.random.default_rng(seed))
        # Hinge at the plate's lower edge (x = 0, top surface z = 0); axis -y so a positive angle raises
        # the far end. Whatever is glued to the plate (a bean bed) is links fixed to it: exactly rigid.
        k = len(glued)
        plate = c.createMultiBody(
            baseMass=0.0, baseCollisionShapeIndex=-1, basePosition=[0, 0, 0],
            linkMasses=[50.0] + [float(model.mass_kg)] * k,
            linkCollisionShapeIndices=[plate_shape] + [g[0] for g in glued], linkVisualShapeIndices=[-1] * (k + 1),
            linkPositions=[[0, 0, 0]] + [g[1] for g in glued],
            linkOrientations=[[0, 0, 0, 1]] + [list(g[2]) for g in glued],
            linkInertialFramePositions=[[plate_len / 2, 0, -plate_t / 2]] + [[0, 0, 0]] * k,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * (k + 1), linkParentIndices=[0] + [1] * k,
            linkJointTypes=[c.JOINT_REVOLUTE] + [c.JOINT_FIXED] * k, linkJointAxis=[[0, -1, 0]] * (k + 1))
        c.changeDynamics(plate, 0, lateralFriction=coeffs.steel_friction, restitution=coeffs.steel_restitution,
                         rollingFriction=coeffs.steel_rolling_friction_m, spinningFriction=0.0,
                         jointDamping=0.0, linearDamping=0.0, angularDamping=0.0)
        for link in range(1, k + 1):
            c.changeDynamics(plate, link, lateralFriction=coeffs.bean_friction,
                             restitution=coeffs.bean_restitution, rollingFriction=coeffs.bean_rolling_friction_m,
                             spinningFriction=0.0)
        return plate, surface

    def _tilt_until_slide(self, world, plate, slider, start: float, rate: float):
        """Settle with the plate held still, then tilt at ``rate`` (rad/s) until the slider slides: (onset angle,
        the angle when the slide was confirmed, both in rad, tilt steps)."""
        c, dt = world.client, world.settings.time_step_s
        motor_force = 1e5  # N m: the slider (grams) cannot disturb the commanded tilt rate

        def relative_along_slope():
            p = np.asarray(c.getBasePositionAndOrientation(slider)[0])
            _, _, _, _, link_pos, link_orn = c.getLinkState(plate, 0, computeForwardKinematics=True)
            r = np.array(c.getMatrixFromQuaternion(link_orn)).reshape(3, 3)
            return r.T @ (p - np.asarray(link_pos))

        # Settle with the plate held still, then tilt. A slider that creeps more than the onset speed over the
        # settle's last 10 ms, or has gone a tenth of the confirming distance, is sliding already: start lower.
        c.setJointMotorControl2(plate, 0, c.VELOCITY_CONTROL, targetVelocity=0.0, force=motor_force)
        placed = before_end = relative_along_slope()
        settle_steps = int(self.settle_s / dt)
        window = max(1, int(round(0.01 / dt)))
        for i in range(settle_steps):
            world.step()
            if i == settle_steps - 1 - window:
                before_end = relative_along_slope()
        rel0 = relative_along_slope()
        if start > 0 and (placed[0] - rel0[0] > 0.1 * self.confirm_mm * 1e-3
                          or (before_end[0] - rel0[0]) / (window * dt) > self.onset_speed_mm_s * 1e-3):
            raise _SlidAtStart
        c.setJointMotorControl2(plate, 0, c.VELOCITY_CONTROL, targetVelocity=rate, force=motor_force)
        onset_angle = None
        history = [0.0] * window  # displacement over the last 10 ms, for the sliding speed
        steps = 0
        max_steps = int((math.radians(self.max_angle_deg) - start) / rate / dt) + 1
        while steps < max_steps:
            world.step()
            steps += 1
            if steps % STATE_CHECK_STEPS == 0:  # NaN or a blow-up: a failed run
                world.bean_states([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0])
            rel = relative_along_slope()
            moved = rel0[0] - rel[0]  # positive down the slope, towards the hinge
            if abs(rel[2] - rel0[2]) > self.max_lift_m:
                raise SimulationFailure(f"the slider left the plate surface (tipped or jumped) at tilt "
                                        f"{math.degrees(c.getJointState(plate, 0)[0]):.2f} deg")
            angle = c.getJointState(plate, 0)[0]
            speed = (moved - history[steps % window]) / (window * dt)
            history[steps % window] = moved
            if onset_angle is None and speed > self.onset_speed_mm_s * 1e-3 and steps > window:
                onset_angle = angle
            elif onset_angle is not None and speed < 0.5 * self.onset_speed_mm_s * 1e-3:
                onset_angle = None  # a burst of creep that stopped: not the slide yet
            if onset_angle is not None and moved > self.confirm_mm * 1e-3:
                break
        else:
            raise SimulationFailure(f"no slide up to the maximum tilt of {self.max_angle_deg} deg")
        world.bean_states([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0])  # the state the onset was read from
        return onset_angle, angle, steps
