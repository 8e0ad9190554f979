"""A flat-bottomed silo discharging through a round orifice: the field's mass-flow-rate test (issue 28).

Bench: a steel cylinder (inner diameter ``silo_diameter_mm``) stands on a steel plate with a central orifice
(``orifice_diameter_mm``) closed by a shutter; ``n_seeds`` beans are poured in, the shutter is pulled, and the
beans run out onto a scale that is read against time. A flow averaged over hundreds of bean passages should
scatter far less than a heap, and Beverloo's law gives the rig an analytic check:
W = C rho_b sqrt(g) (D - k d)^2.5, with rho_b the poured bulk density, d the bean's equivalent diameter, C ~ 0.58
and k ~ 1.5-3 for coarse grains (Beverloo, Leniger and van de Velde 1961; Nedderman 1992).

Protocol here:
1. Fill: the beans are poured one by one into the closed silo (rigs.packing.deposit_cylinder) and settle until
   the charge has stopped falling (rigs.tube.settle_charge); the bulk density is read as the repose rig reads it
   (the mass over the volume up to the charge's surface, rigs.heap.column_surface_mm).
2. Discharge: the shutter is pulled (it stops touching the beans). Each bean's passage is the moment its centre
   falls ``passage_depth_mm`` below the plate's underside; it is then taken off the world (moved far below with
   its collisions off and its mass 0, as the scale takes it out of play). The flow ends when no bean has passed
   for ``stop_s`` (the beans left lie at their angle around the orifice on the flat bottom) or at
   ``max_discharge_s``.
3. A flow that stops with beans still over the orifice's middle arched over it (a jam): a failed run, with the
   reason; so is one still running at ``max_discharge_s``. The flow rate is a line through the passages from
   ``steady_from`` to ``steady_to`` of the beans that ran out (the start and the end of a discharge are not
   steady).

The orifice is a regular 24-gon (the inner faces of 24 plate segments) of inradius D/2: its area is 0.6 % above
the circle's, so Beverloo's D is taken as the equal-area diameter (``orifice_equivalent_diameter_mm``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from beans import BeanSpec, create_bean_body
from beans._validate import in_range
from beans.materials import ContactParams
from rigs.contract import Bounds, Rig, SimulationFailure
from rigs.heap import column_surface_mm, sphere_positions
from rigs.packing import deposit_cylinder
from rigs.tube import GROUP_BEAN, GROUP_FLOOR, GROUP_WALL, Tube, create_tube_walls, settle_charge
from rigs.world import World, WorldSettings

PLATE_SEGMENTS = 24
PLATE_THICK_M = 0.003
PARK_Z_M = -1.0     # where passed beans are kept, out of play


@dataclass(frozen=True)
class HopperRig(Rig):
    name: ClassVar[str] = "hopper"
    bean_bean_contacts: ClassVar[bool] = True
    observables: ClassVar[tuple[str, ...]] = ("flow_rate_g_s", "discharge_time_s", "beans_retained",
                                              "bulk_density_kg_m3")
    log_scale_observables: ClassVar[frozenset[str]] = frozenset({"flow_rate_g_s", "discharge_time_s",
                                                                 "bulk_density_kg_m3"})
    observable_help: ClassVar[dict[str, str]] = {
        "flow_rate_g_s": "mass flow rate over the steady part of the discharge (a line through the scale's "
                         "readings from 20 % to 80 % of the charge), g/s",
        "discharge_time_s": "from the shutter's opening to the last bean's passage, s",
        "beans_retained": "beans left in the silo when the flow stopped (they lie at their angle on the flat bottom), "
                          "count",
        "bulk_density_kg_m3": "poured bulk density in the closed silo (as the repose rig reads it), kg/m^3",
    }

    @classmethod
    def measured_observables(cls) -> tuple[str, ...]:
        return cls.observables

    def measurement_bounds(self) -> dict[str, Bounds]:
        # No silo runs faster than a column of solid bean through the whole orifice at Beverloo's scale:
        # rho sqrt(g) D^2.5 (packing 1 where a pour packs ~0.5, C = 1 where grains give 0.55-0.65, k = 0 where
        # they give 1.5-3): at the default 36 mm orifice 1050 g/s, ~8x the ~140 g/s Beverloo gives this bean.
        most = beverloo_flow_g_s(self.bean.density_kg_m3, self.orifice_diameter_mm, 0.0, c=1.0, k=0.0,
                                 gravity_m_s2=WorldSettings().gravity_m_s2)
        return {"flow_rate_g_s": Bounds(0.0, most, f"a flow rate below a solid column's through a "
                                        f"{self.orifice_diameter_mm:g} mm orifice, rho sqrt(g) D^2.5 = {most:.0f} g/s",
                                        low_open=True, high_open=True),
                "discharge_time_s": Bounds(0.0, self.max_discharge_s, "a discharge within the run's limit",
                                           low_open=True),
                "beans_retained": Bounds(0.0, float(self.n_seeds), f"of the {self.n_seeds} beans poured", count=True),
                "bulk_density_kg_m3": Bounds(0.0, self.bean.density_kg_m3, "a packing below 1: a bulk density "
                                             "below the beans' own density", low_open=True, high_open=True)}

    n_seeds: int = field(default=1500, metadata={"help": "beans poured into the silo, integer 50-5000"})
    silo_diameter_mm: float = field(default=90.0, metadata={"help": "inner diameter of the silo, mm"})
    orifice_diameter_mm: float = field(default=36.0, metadata={
        "help": "diameter of the round orifice in the flat bottom, mm (Beverloo's law needs it above ~5 bean "
                "diameters: 36 mm is 5.3; smaller orifices arch)"})
    fill_candidates: int = field(default=16, metadata={
        "help": "pouring: each bean is the lowest-topped of this many seeded tries (rigs.packing.deposit_cylinder; "
                "64, the repose rig's, took 2 min for 1000 beans in this wide silo), integer 1-256"})
    fill_s: float = field(default=0.6, metadata={"help": "longest settling of the charge before the shutter opens, s"})
    fill_calm_mm_s: float = field(default=10.0, metadata={
        "help": "mean bean speed below which the charge has stopped falling, mm/s"})
    passage_depth_mm: float = field(default=20.0, metadata={
        "help": "a bean has passed once its centre is this far below the plate's underside, mm"})
    stop_s: float = field(default=0.3, metadata={"help": "the flow has stopped after this long without a passage, s"})
    max_discharge_s: float = field(default=8.0, metadata={"help": "longest discharge, s"})
    steady_from: float = field(default=0.2, metadata={
        "help": "start of the steady part, share of the beans that ran out"})
    steady_to: float = field(default=0.8, metadata={"help": "end of the steady part, share of the beans that ran out"})
    time_step_s: float = field(default=1e-3, metadata={"help": "engine time step, s"})
    contact_erp: float = field(default=0.2, metadata={"help": "contact error reduction (as the repose rig)"})
    solver_iterations: int = field(default=50, metadata={"help": "constraint-solver iterations per step"})
    contact_breaking_mm: float = field(default=0.3, metadata={"help": "gap up to which contact points are kept, mm"})
    bean: BeanSpec = field(default_factory=BeanSpec)

    def __post_init__(self):
        if not isinstance(self.n_seeds, int) or not 50 <= self.n_seeds <= 5000:
            raise ValueError(f"hopper.n_seeds = {self.n_seeds!r}: must be an integer in [50, 5000]")
        in_range("hopper", "silo_diameter_mm", self.silo_diameter_mm, 30.0, 500.0)
        in_range("hopper", "orifice_diameter_mm", self.orifice_diameter_mm, 5.0, 0.8 * self.silo_diameter_mm)
        # The geometry as a whole (issue 47): a bean must pass the orifice end-on and lie across the silo.
        if self.orifice_diameter_mm <= self.bean.width_mm:
            raise ValueError(f"hopper.orifice_diameter_mm = {self.orifice_diameter_mm:g}: must exceed the bean's width "
                             f"({self.bean.width_mm:g} mm), or no bean can pass it (Beverloo's law needs ~5 bean "
                             "diameters)")
        if self.silo_diameter_mm < 2 * self.bean.length_mm:
            raise ValueError(f"hopper.silo_diameter_mm = {self.silo_diameter_mm:g}: must be at least two bean lengths "
                             f"({2 * self.bean.length_mm:g} mm) for the beans to be poured in and lie on its bottom")
        if not isinstance(self.fill_candidates, int) or not 1 <= self.fill_candidates <= 256:
            raise ValueError(f"hopper.fill_candidates = {self.fill_candidates!r}: must be an integer in [1, 256]")
        in_range("hopper", "fill_s", self.fill_s, 0.0, 10.0)
        in_range("hopper", "fill_calm_mm_s", self.fill_calm_mm_s, 0.01, 1000.0)
        in_range("hopper", "passage_depth_mm", self.passage_depth_mm, 1.0, 200.0)
        in_range("hopper", "stop_s", self.stop_s, 0.05, 5.0)
        in_range("hopper", "max_discharge_s", self.max_discharge_s, 0.5, 60.0)
        in_range("hopper", "steady_from", self.steady_from, 0.0, 0.9)
        in_range("hopper", "steady_to", self.steady_to, self.steady_from + 0.05, 1.0)
        in_range("hopper", "contact_erp", self.contact_erp, 0.0, 1.0)
        in_range("hopper", "contact_breaking_mm", self.contact_breaking_mm, 0.01, 10.0)
        if not isinstance(self.solver_iterations, int) or not 1 <= self.solver_iterations <= 1000:
            raise ValueError(f"hopper.solver_iterations = {self.solver_iterations!r}: must be an integer in [1, 1000]")
        WorldSettings(time_step_s=self.time_step_s)

    @property
    def orifice_equivalent_diameter_mm(self) -> float:
        """The diameter of the circle with the 24-gon orifice's area."""
        area = PLATE_SEGMENTS * (self.orifice_diameter_mm / 2) ** 2 * math.tan(math.pi / PLATE_SEGMENTS)
        return 2 * math.sqrt(area / math.pi)

    def _simulate(self, params: ContactParams, seed: int):
        wall_start = time.perf_counter()
        model, coeffs, effects = self._prepare(params, bean_bean_contacts=self.bean_bean_contacts)
        settings = WorldSettings(time_step_s=self.time_step_s, contact_erp=self.contact_erp,
                                 contact_breaking_threshold_m=self.contact_breaking_mm * 1e-3,
                                 solver_iterations=self.solver_iterations)
        fills = deposit_cylinder(model, np.random.default_rng(seed), self.n_seeds, self.silo_diameter_mm,
                                 candidates=self.fill_candidates)
        top = max(float(p[2]) for p, _ in fills) + 0.01
        phases = {"generate": {"wall_s": time.perf_counter() - wall_start, "simulated_s": 0.0}}
        world_box = ([-1.0, -1.0, PARK_Z_M - 0.5], [1.0, 1.0, top + 0.5])
        with World(settings, effects=effects) as world:
            shutter, tube, beans = self._build(world, model, coeffs, fills, top)
            try:
                phases["fill"] = settle_charge(world, tube, world_box, max_s=self.fill_s, until="calm",
                                               calm_mm_s=self.fill_calm_mm_s)
                spheres, radii, _ = sphere_positions(world.client, beans, model)
                column_mm = column_surface_mm(spheres, radii, self.silo_diameter_mm)
            except SimulationFailure as exc:
                raise SimulationFailure(f"during the fill: {exc}") from exc
            # The shutter is pulled: moved away and touching nothing (a mask change alone leaves a static body's
            # contacts in place in Bullet; moving it removes them).
            world.client.setCollisionFilterGroupMask(shutter, -1, GROUP_FLOOR, 0)
            world.client.resetBasePositionAndOrientation(shutter, [0.0, 0.0, PARK_Z_M + 0.2], [0, 0, 0, 1])
            try:
                phases["discharge"], passages = self._discharge(world, tube, beans, world_box)
            except SimulationFailure as exc:
                raise SimulationFailure(f"during the discharge: {exc}") from exc
        values, curve = self._measure(model, passages, column_mm)
        meta = {"phases": phases, "column_surface_mm": column_mm, "fill_column_mm": top * 1e3,
                "orifice_equivalent_diameter_mm": self.orifice_equivalent_diameter_mm,
                # The scale's reading: [s after the opening, beans passed], one row a passage.
                "discharge_curve": curve, "simulated_s": sum(p["simulated_s"] for p in phases.values())}
        return values, meta

    def _build(self, world, model, coeffs, fills, top):
        """The plate with its orifice (24 static segments whose inner faces make the 24-gon), the shutter under
        it, the silo's wall and the beans."""
        c = world.client
        inner, outer = self.orifice_diameter_mm * 5e-4, self.silo_diameter_mm * 5e-4 + 0.01
        half_tangent = outer * math.tan(math.pi / PLATE_SEGMENTS) + 0.001
        for k in range(PLATE_SEGMENTS):
            a = 2 * math.pi * k / PLATE_SEGMENTS
            shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=[(outer - inner) / 2, half_tangent,
                                                                    PLATE_THICK_M / 2])
            r = (inner + outer) / 2
            seg = c.createMultiBody(0, shape, basePosition=[r * math.cos(a), r * math.sin(a), -PLATE_THICK_M / 2],
                                    baseOrientation=c.getQuaternionFromEuler([0, 0, a]), useMaximalCoordinates=True)
            self._steel(world, seg, coeffs)
        shutter_shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=[inner + 0.002, inner + 0.002,
                                                                        PLATE_THICK_M / 2])
        shutter = c.createMultiBody(0, shutter_shape, basePosition=[0, 0, -PLATE_THICK_M / 2],
                                    useMaximalCoordinates=True)
        self._steel(world, shutter, coeffs)
        walls = create_tube_walls(c, coeffs, self.silo_diameter_mm, top)
        for w in walls:
            world.register_steel(w, coeffs)
        beans = []
        for pos, q in fills:
            b = create_bean_body(c, model, coeffs, position_m=pos, orientation_xyzw=q)
            c.setCollisionFilterGroupMask(b, -1, GROUP_BEAN, GROUP_BEAN | GROUP_WALL | GROUP_FLOOR)
            world.register_bean(b, model, coeffs)
            beans.append(b)
        return shutter, Tube(c, walls, world.settings.gravity_m_s2), beans

    @staticmethod
    def _steel(world, body, coeffs):
        c = world.client
        c.changeDynamics(body, -1, lateralFriction=coeffs.steel_friction, restitution=coeffs.steel_restitution,
                         rollingFriction=coeffs.steel_rolling_friction_m, spinningFriction=0.0)
        c.setCollisionFilterGroupMask(body, -1, GROUP_FLOOR, GROUP_BEAN)
        world.register_steel(body, coeffs)

    def _discharge(self, world, tube, beans, world_box):
        """Phase 2: the flow out of the orifice, each passage timed; passed beans are taken out of play."""
        c, dt = world.client, world.settings.time_step_s
        t0 = time.perf_counter()
        depth = -PLATE_THICK_M - self.passage_depth_mm * 1e-3
        waiting = list(range(len(beans)))
        passages: list[float] = []
        steps, last = 0, 0.0
        check = 5   # 5 ms between passage checks: a bean falls ~1 mm in that time at the passage depth
        while steps * dt < self.max_discharge_s:
            tube.drive(0.0)
            world.step()
            steps += 1
            if steps % check:
                continue
            t = steps * dt
            still = []
            for i in waiting:
                z = c.getBasePositionAndOrientation(beans[i])[0][2]
                if z < depth:
                    passages.append(t)
                    c.setCollisionFilterGroupMask(beans[i], -1, GROUP_BEAN, 0)
                    c.resetBasePositionAndOrientation(beans[i], [0.0, 0.0, PARK_Z_M], [0, 0, 0, 1])
                    c.resetBaseVelocity(beans[i], [0, 0, 0], [0, 0, 0])
                    c.changeDynamics(beans[i], -1, mass=0.0)
                else:
                    still.append(i)
            if len(still) < len(waiting):
                last = t
            waiting = still
            if steps % 200 == 0:
                world.bean_states(*world_box)
            if not waiting or t - last >= self.stop_s:
                break
        else:
            raise SimulationFailure(f"the silo was still discharging after {self.max_discharge_s} s "
                                    f"({len(passages)} of {len(beans)} beans out)")
        # A flow that ends with beans still over the orifice's middle has arched (a jam); one that ends with the
        # middle clear has drained down to the beans lying at their angle around the orifice.
        left = np.array([c.getBasePositionAndOrientation(beans[i])[0] for i in waiting]).reshape(-1, 3)
        over = np.hypot(left[:, 0], left[:, 1]) < self.orifice_diameter_mm * 2.5e-4
        if over.any():
            raise SimulationFailure(f"the flow stopped after {len(passages)} of {len(beans)} beans with "
                                    f"{int(over.sum())} still over the orifice: they arched over it (a jam; a wider "
                                    "orifice flows)")
        if len(passages) < 10:
            raise SimulationFailure(f"only {len(passages)} beans ran out: no flow to measure")
        return {"wall_s": time.perf_counter() - t0, "simulated_s": steps * dt}, passages

    def _measure(self, model, passages, column_mm):
        n = self.n_seeds
        t = np.asarray(passages)
        counts = np.arange(1, len(t) + 1)
        steady = (counts >= self.steady_from * len(t)) & (counts <= self.steady_to * len(t))
        if steady.sum() < 5 or np.ptp(t[steady]) <= 0:
            raise SimulationFailure("too few passages in the steady part to fit a flow rate")
        beans_per_s = np.polyfit(t[steady], counts[steady], 1)[0]
        volume_m3 = math.pi * (self.silo_diameter_mm * 5e-4) ** 2 * column_mm * 1e-3
        values = {"flow_rate_g_s": float(beans_per_s * model.mass_kg * 1e3), "discharge_time_s": float(t[-1]),
                  "beans_retained": float(n - len(t)),
                  "bulk_density_kg_m3": float(n * model.mass_kg / volume_m3)}
        curve = [[round(float(x), 4), int(k)] for x, k in zip(t, counts)]
        return values, curve


def beverloo_flow_g_s(bulk_density_kg_m3: float, orifice_mm: float, particle_mm: float, *, c: float = 0.58,
                      k: float = 1.5, gravity_m_s2: float = 9.81) -> float:
    """Beverloo's law W = C rho_b sqrt(g) (D - k d)^2.5, g/s (D and d in mm)."""
    free = max(orifice_mm - k * particle_mm, 0.0) * 1e-3
    return c * bulk_density_kg_m3 * math.sqrt(gravity_m_s2) * free ** 2.5 * 1e3
