"""The roll down an incline of glued beans (``bed_roll``): the bean-bean rolling friction's bench test.

Labs measure seed-seed rolling friction this way: seeds rolled down an incline covered with glued seeds, filmed,
the energy they lose against cot(beta) giving the coefficient (maize, 0.078). The paper has none, so its heap alone
had to tell rolling from sliding, and cannot (docs/bean-bean-information.md).

Bench: the bed rigs' bed (rigs/bed.py: beans glued flat, long axis along the slope, rows staggered) as a strip
``bed_width_mm`` wide on a plate tilted at ``incline_deg``; a bean laid at rest on it, its long axis across the
slope (spun about it by a seeded angle), is let go and filmed. The reading is ``roll_time_s``, the time from the
release until its centre has gone ``run_mm`` down the slope (two marks on the video). Why a time on a steep bed and
not the distance rolled before it stops: on this bed a bean released on 20-30 deg is trapped within a few bed beans,
where it stops set mostly by its bounce over the bed beans' ends (restitution) and scattering several-fold; on 35
deg it rolls through. Why a short run (30 mm, three bean lengths): over the first few bed beans the roll is set by
the rolling resistance and hardly by the bounces that come later. Measured across the ascent box (bench
bench_bean_bean_tests, 20 runs a point, 2026-12-25; docs/bean-bean-information.md): over 30 mm log time moves
+0.098 with rolling friction at a run sd of 0.013 (7.5 sd; static friction -2.4 sd, the start's slip; restitution
0.1 sd; ~0.38 s CPU a run). Over 40 mm (the default for a day) +0.133 at 0.020 (6.7 sd; restitution -2.1 sd), but
between the box's centre and ends that time is not smooth in restitution: a hop over the third or fourth bed bean
lands at the mark (lab 3, bench/bench_roll_smoothness.py), and the waves' emulator of it widened 6x, leaving rolling
friction unpinned; over 30 mm the same points are smooth within 0.02 (docs/waves.md, "The bed roll over its first
40 mm"). Over 150 mm (the default until 2026-12-25) +0.21 at 0.055 (3.7 sd; -2.3 with restitution, 1.1 s a run),
with one run in 140 lost and, at high rolling friction, beans that stop short of the mark: a censored reading the
waves could not use (lab 2 lost two design points so, both at rolling friction ~0.125).

Derived, ``rolling_friction_incline``: the energy balance of a roll at constant deceleration torque,
m g d sin(beta) = mu m g d cos(beta) + (1 + k) m v^2 / 2 with v = 2 d / t (uniform acceleration from rest) and
k = I / (m R^2) the bean's own about its long axis and rolling radius: mu = tan(beta) - (1 + k) 2 d / (g t^2 cos
beta). Exact for a sphere rolling on a flat surface (``bed = flat``, the rig's check); on the bed it is an effective
coefficient that also holds the energy lost over the bed beans' ends.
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
from rigs.bed import bed_layout, bed_top_m, create_bean_bed
from rigs.contract import Bounds, Rig, SimulationFailure
from rigs.parts import create_static_part
from rigs.world import STATE_CHECK_STEPS, World, WorldSettings

BEDS = ("beans", "flat")
ORIENTATIONS = ("across", "random")
RELEASE_MARGIN_MM = 30.0  # bed above the release point (the bean is laid this far below the bed's top end)
RUNOUT_MM = 40.0          # bed below the timing mark, so the bean passes the mark on beans
STUCK_S = 0.3             # a bean that has not gone 0.1 mm further in this long has stopped


@dataclass(frozen=True)
class BedRollRig(Rig):
    name: ClassVar[str] = "bed_roll"
    observables: ClassVar[tuple[str, ...]] = ("roll_time_s", "rolling_friction_incline")
    log_scale_observables: ClassVar[frozenset[str]] = frozenset({"roll_time_s"})
    # 1-3 of 10 rolls catch on a bed bean and arrive 4-7 % late (virtual lab 1's waves, docs/waves.md "Catching runs").
    trimmed_observables: ClassVar[frozenset[str]] = frozenset({"roll_time_s"})
    bean_bean_contacts: ClassVar[bool] = True
    observable_help: ClassVar[dict[str, str]] = {
        "roll_time_s": "time from the release until the bean's centre is run_mm down the bed (a video), s",
        "rolling_friction_incline": "the energy balance's rolling coefficient from it, tan(beta) - (1 + k) 2 d / "
                                    "(g t^2 cos beta); derived"}

    incline_deg: float = field(default=35.0, metadata={"help": "incline of the bed, deg, 20-60"})
    run_mm: float = field(default=30.0, metadata={
        "help": "distance down the slope from the release to the timing mark, mm, 30-400"})
    # 100 mm: on 60 mm, 6 of 70 runs across the box rolled off its side (a bean drifts riding over the bed's bumps).
    bed_width_mm: float = field(default=100.0, metadata={
        "help": "width of the strip of glued beans, mm (at least two bean lengths), up to 300"})
    bed: str = field(default="beans", metadata={
        "help": "what the bean rolls on: beans (glued beans, the bench) or flat (a flat plate with the beans' "
                "coefficients, where the energy balance is exact for a sphere; for checks)"})
    orientation: str = field(default="across", metadata={
        "help": "release orientation: across (long axis across the slope, seeded spin about it) or random"})
    max_time_s: float = field(default=5.0, metadata={"help": "simulated time after which a bean short of the mark "
                                                             "fails, s"})
    time_step_s: float = field(default=1e-4, metadata={"help": "engine time step, s"})
    bean: BeanSpec = field(default_factory=BeanSpec)

    def __post_init__(self):
        in_range("bed_roll", "incline_deg", self.incline_deg, 20.0, 60.0)
        in_range("bed_roll", "run_mm", self.run_mm, 30.0, 400.0)
        in_range("bed_roll", "bed_width_mm", self.bed_width_mm, 2 * self.bean.length_mm, 300.0)
        if self.bed not in BEDS:
            raise ValueError(f"bed_roll.bed = {self.bed!r}: must be one of {', '.join(BEDS)}")
        if self.orientation not in ORIENTATIONS:
            raise ValueError(f"bed_roll.orientation = {self.orientation!r}: must be one of {', '.join(ORIENTATIONS)}")
        in_range("bed_roll", "max_time_s", self.max_time_s, 0.1, 60.0)
        WorldSettings(time_step_s=self.time_step_s)

    def measurement_bounds(self) -> dict[str, Bounds]:
        # Faster than free sliding without friction (g sin beta) no roll can be: t >= sqrt(2 d / (g sin beta)).
        g = WorldSettings(time_step_s=self.time_step_s).gravity_m_s2
        fastest = math.sqrt(2 * self.run_mm * 1e-3 / (g * math.sin(math.radians(self.incline_deg))))
        return {"roll_time_s": Bounds(fastest, self.max_time_s, f"no roll down {self.run_mm:g} mm at "
                                      f"{self.incline_deg:g} deg is faster than a frictionless slide; slower than "
                                      "max_time_s is a failed run"),
                "rolling_friction_incline": Bounds(-math.inf, math.tan(math.radians(self.incline_deg)),
                                                   "the energy balance at this incline lies below tan beta")}

    def _simulate(self, params: ContactParams, seed: int):
        model, coeffs, effects = self._prepare(params, bean_bean_contacts=True)
        settings = WorldSettings(time_step_s=self.time_step_s)
        rng = np.random.default_rng(seed)
        beta = math.radians(self.incline_deg)
        length_m = (RELEASE_MARGIN_MM + self.run_mm + RUNOUT_MM) * 1e-3
        with World(settings, effects=effects) as world:
            c = world.client
            tilt = c.getQuaternionFromEuler([0, beta, 0])  # rises towards -x
            rot = np.array(c.getMatrixFromQuaternion(tilt)).reshape(3, 3)
            surface = self._build_bed(world, model, coeffs, rng, tilt, rot, length_m)
            if self.orientation == "across":
                q = c.getQuaternionFromEuler([rng.uniform(0, 2 * math.pi), 0, math.pi / 2])
            else:
                q = random_orientation(rng)
            bean_rot = np.array(c.getMatrixFromQuaternion(q)).reshape(3, 3)
            normal, down = rot @ np.array([0.0, 0.0, 1.0]), rot @ np.array([1.0, 0.0, 0.0])
            support = float(np.max(-(model.centres_m @ bean_rot.T) @ normal + model.radii_m))
            # The bed runs from x = -length (top end) to 0 along the slope, in the plate's frame.
            start = rot @ np.array([-length_m + RELEASE_MARGIN_MM * 1e-3, 0.0, 0.0]) + normal * (surface + support + 1e-6)
            bean = create_bean_body(c, model, coeffs, position_m=start.tolist(), orientation_xyzw=q)
            world.register_bean(bean, model, coeffs)
            t, gone = self._time_to_mark(world, start, down)
        k = float(model.inertia_kg_m2[0]) / (float(model.mass_kg) * float(model.rolling_radius_m) ** 2)
        d = self.run_mm * 1e-3
        mu = math.tan(beta) - (1 + k) * 2 * d / (settings.gravity_m_s2 * t * t * math.cos(beta))
        return ({"roll_time_s": t, "rolling_friction_incline": mu}, {"simulated_s": gone, "inertia_factor_k": k})

    def _build_bed(self, world, model, coeffs, rng, tilt, rot, length_m: float) -> float:
        """The tilted plate and the strip of glued beans on it; returns the height of the surface the bean rolls on
        above the plate (0 for ``bed = flat``)."""
        c = world.client
        width = self.bed_width_mm * 1e-3
        plate = trimesh.creation.box([length_m + 0.04, width + 0.04, 0.01])
        plate.apply_translation([-length_m / 2, 0.0, -0.005])
        if self.bed == "flat":  # the plate itself with the beans' coefficients: a bean-bean contact without bumps
            create_static_part(c, plate, orientation_xyzw=tilt, name="bean-coated plate", friction=coeffs.bean_friction,
                               restitution=coeffs.bean_restitution, rolling_friction_m=coeffs.bean_rolling_friction_m)
            return 0.0
        world.register_steel(create_static_part(c, plate, orientation_xyzw=tilt, name="Q235 plate",
                                                friction=coeffs.steel_friction, restitution=coeffs.steel_restitution,
                                                rolling_friction_m=coeffs.steel_rolling_friction_m), coeffs)
        # The bed's beans are bean surfaces, not the world's beans: effects act on the rolling bean (as on bed_drop's).
        layout = bed_layout(model, rng, length_m * 1e3, width_mm=self.bed_width_mm)
        for body in create_bean_bed(c, model, coeffs, layout, placed=(rot, rot @ np.array([-length_m / 2, 0.0, 0.0]))):
            world.register_bean_surface(body)
        return bed_top_m(model)

    def _time_to_mark(self, world, start: np.ndarray, down: np.ndarray) -> tuple[float, float]:
        """Step until the bean's centre is ``run_mm`` down the slope from ``start``: (the time it crossed the mark,
        interpolated between state checks, s; the simulated time, s). A bean that stops, leaves the strip or is still
        short of the mark at ``max_time_s`` is a failed run."""
        dt = world.settings.time_step_s
        mark = self.run_mm * 1e-3
        lo, hi = start - 0.5, start + 0.5
        across = np.cross(down, np.array([0.0, 0.0, 1.0]))
        across /= np.linalg.norm(across)
        check_dt = STATE_CHECK_STEPS * dt
        stuck_checks = int(round(STUCK_S / check_dt))
        history = [0.0]
        for step in range(1, int(self.max_time_s / dt) + 1):
            world.step()
            if step % STATE_CHECK_STEPS:
                continue
            positions, _ = world.bean_states(lo, hi)  # NaN, flown off, a blow-up: a failed run
            offset = positions[0] - start
            gone = float(offset @ down)
            if abs(float(offset @ across)) > self.bed_width_mm * 5e-4:
                raise SimulationFailure(f"the bean rolled off the side of the {self.bed_width_mm:g} mm bed "
                                        f"{gone * 1e3:.0f} mm down it; a wider bed (bed_width_mm)")
            if gone >= mark:
                before = history[-1]
                t = step * dt - check_dt * (gone - mark) / max(gone - before, 1e-12)
                return t, step * dt
            history.append(gone)
            if len(history) > stuck_checks and gone - history[-1 - stuck_checks] < 1e-4:
                raise SimulationFailure(f"the bean stopped {gone * 1e3:.0f} mm down the bed, short of the "
                                        f"{self.run_mm:g} mm mark; a steeper incline (incline_deg)")
        raise SimulationFailure(f"the bean was {history[-1] * 1e3:.0f} mm down the bed after {self.max_time_s} s, "
                                f"short of the {self.run_mm:g} mm mark")
