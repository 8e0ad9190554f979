"""The cylinder-lift angle-of-repose test (the paper's stacking test, Fig. 6).

Bench: a bottomless Q235 cylinder (inner diameter 36 mm, height 350 mm) stands on a horizontal steel floor;
1000 beans are poured in; the cylinder is lifted at 20 mm/s and the beans flow out into a heap, photographed
from the side; the image gives the angle.

Protocol here:
1. Fill: the beans are put inside the cylinder (its wall extended upwards as far as the column needs, as a
   filling funnel would), poured one by one (``fill_method="deposit"``: each a seeded random orientation and
   position lowered to its first contact, the lowest-topped of 64 tries) or placed at random in the air
   (``"random"``); then they settle until the column has stopped falling (``fill_until="calm"``, at most
   ``fill_s``) or for ``fill_s``.
2. Lift: every wall segment is driven upwards at ``lift_speed_mm_s`` (a heavy body whose velocity is set each
   step and whose weight is cancelled, so wall friction acts on the beans as on the bench) until its lower rim
   clears the heap (``lift_until="clear"``, the default: the rim 1 mm above the bounding sphere of every bean
   whose centre lies inside the tube's footprint, checked every 20 ms; the tube is gone from the heap then, and
   more lifting changes nothing) or, with ``lift_until="fixed"``, until the rim is ``lift_clearance`` tube
   diameters up. A charge that rides up with the tube (a jammed plug) never clears: after 4 diameters of
   lift the run fails and says so.
3. Settle: until the beans' kinetic energy stays below ``settle_speed_mm_s`` (mean speed) for 0.1 s, at most
   ``max_settle_s`` (a heap still flowing then is a failed run).

Observables: ``repose_deg`` from side images of the heap through the paper's image pipeline (rigs/image.py):
PyBullet's TinyRenderer camera level with the floor, 3 m away (nearly orthographic), white beans on a dark
backdrop (``renderer="silhouette"`` draws the exact orthographic outline of the spheres instead), taken from
``image_views`` azimuths spread over 180 deg (each view sees two flanks) and averaged: a heap poured from a tube is
uneven around its axis, and one photo, the paper's method, samples only two of its flanks;
``repose_particles_deg`` from bean positions: the side-view upper envelope of the beans' tops in 1.5 mm bins over the
connected heap (beans lying apart are left out, as the image's largest contour leaves them out),
each flank fitted between 15 % and 85 % of the heap height (the same trims as the image), averaged over the same
views; heap height and base radius (mm, mean over the views), beans that left the floor area, and simulated and wall time per phase.

More of what the run computes anyway, each as a lab would measure it (no extra simulation):
``bulk_density_kg_m3``, the poured bulk density in the tube before the lift (the beans' mass over the filled
volume, pi R^2 times the height of the charge's top surface as a ruler laid on it reads it: the field's standard
bulk-density test); ``repose_lower_deg`` and ``repose_upper_deg``, the heap's profile (the particle envelope's
flanks fitted below and above half the heap's height: a steep cap over a spread toe shows as upper > lower);
``lift_half_out_mm`` and ``lift_90_out_mm``, a time signal of the lift (the lift at which half and 90 % of the
beans are out of the tube: below its rim or outside its wall; as on a video of the bench, read every 20 ms of the
lift; the whole curve is in the run's metadata as ``lift_trace``).
"""
from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from beans import BeanSpec, create_bean_body
from beans._validate import in_range
from beans.materials import ContactParams
from rigs.contract import Bounds, Rig, SimulationFailure
from rigs.camera import camera_side_view, side_silhouette, view_coordinates
from rigs.heap import column_surface_mm, lift_at_share, settle_heap, sphere_positions
from rigs.image import encode_png, measure_repose_angle, particle_angle
from rigs.packing import deposit_cylinder, fill_cylinder
from rigs.tube import GROUP_BEAN, GROUP_FLOOR, GROUP_WALL, Tube, create_tube_walls, lift_tube, settle_charge
from rigs.world import World, WorldSettings

FLOOR_HALF_M = 0.25


@dataclass(frozen=True)
class ReposeRig(Rig):
    name: ClassVar[str] = "repose"
    bean_bean_contacts: ClassVar[bool] = True
    observables: ClassVar[tuple[str, ...]] = ("repose_deg", "repose_particles_deg", "heap_height_mm",
                                              "heap_radius_mm", "beans_off_floor", "bulk_density_kg_m3",
                                              "repose_lower_deg", "repose_upper_deg", "lift_half_out_mm",
                                              "lift_90_out_mm")
    # Lengths, a density and lift heights scatter in proportion to their size; angles and counts are additive.
    log_scale_observables: ClassVar[frozenset[str]] = frozenset({"heap_height_mm", "heap_radius_mm", "bulk_density_kg_m3",
                                                                 "lift_half_out_mm", "lift_90_out_mm"})
    observable_help: ClassVar[dict[str, str]] = {
        "repose_deg": "angle of repose from side photos of the heap (the paper's image method, mean of the views), deg",
        "repose_particles_deg": "the same from the bean positions (the side view's upper envelope), deg; not a bench "
                                "reading",
        "heap_height_mm": "height of the heap's apex above the floor, mm",
        "heap_radius_mm": "half the heap's base width in the side view (where the flanks reach 15 % of the height), mm",
        "beans_off_floor": "beans that left the floor plate, count",
        "bulk_density_kg_m3": "poured bulk density in the tube before the lift: the beans' mass over the tube's "
                              "volume up to the charge's top surface (a ruler laid on it), kg/m^3",
        "repose_lower_deg": "the heap's profile: the flanks' angle below half the heap's height, deg",
        "repose_upper_deg": "the heap's profile: the flanks' angle above half the heap's height, deg",
        "lift_half_out_mm": "the lift at which half of the beans were out of the tube (below its rim or outside its "
                            "wall; a video of the lift reads it), mm",
        "lift_90_out_mm": "the lift at which 90 % of the beans were out of the tube, mm",
    }

    @classmethod
    def measured_observables(cls) -> tuple[str, ...]:
        """Everything a bench with a camera, a ruler and a scale reads of this test (not the particle angle,
        which needs the beans' positions)."""
        return tuple(o for o in cls.observables if o != "repose_particles_deg")

    def measurement_bounds(self) -> dict[str, Bounds]:
        angle = Bounds(0.0, 90.0, "an angle of repose", low_open=True, high_open=True)
        return {"repose_deg": angle, "repose_particles_deg": angle,
                "heap_height_mm": Bounds(0.0, self.cylinder_height_mm, "a heap stands below the lifted tube's top"),
                "heap_radius_mm": Bounds(0.0, math.inf, "a radius", high_open=True),
                "beans_off_floor": Bounds(0.0, float(self.n_seeds), f"of the {self.n_seeds} beans poured", count=True),
                "bulk_density_kg_m3": Bounds(0.0, self.bean.density_kg_m3, "a packing below 1: a bulk density "
                                             "below the beans' own density", low_open=True, high_open=True),
                "repose_lower_deg": angle, "repose_upper_deg": angle,
                **{k: Bounds(0.0, 4.0 * self.cylinder_diameter_mm, "a lift up to 4 tube diameters (the run fails "
                             "beyond)") for k in ("lift_half_out_mm", "lift_90_out_mm")}}

    n_seeds: int = field(default=1000, metadata={"help": "beans poured into the cylinder, integer 10-5000"})
    cylinder_diameter_mm: float = field(default=36.0, metadata={"help": "inner diameter of the cylinder, mm"})
    cylinder_height_mm: float = field(default=350.0, metadata={"help": "height of the cylinder, mm"})
    lift_speed_mm_s: float = field(default=20.0, metadata={"help": "lifting speed of the cylinder, mm/s"})
    lift_clearance: float = field(default=1.5, metadata={
        "help": "lift until the rim is this many cylinder diameters above the floor"})
    lift_until: str = field(default="clear", metadata={
        "help": "end of the lift: 'clear' (rim above the heap) or 'fixed' (lift_clearance diameters)"})
    fill_s: float = field(default=0.6, metadata={
        "help": "settling time after filling, s (with fill_until='calm': the longest)"})
    fill_method: str = field(default="deposit", metadata={
        "help": "how the beans are put in the tube: 'deposit' (each bean lowered to its first contact, the "
                "lowest-topped of 64 tries; packs ~0.35, as poured beans) or 'random' (random sequential addition "
                "in the air, packs ~0.3, the column falls ~270 mm into place; the default before 2026-12-16)"})
    fill_until: str = field(default="calm", metadata={
        "help": "end of the fill: 'calm' (once the column has stopped falling: the mean bean speed below "
                "fill_calm_mm_s for 0.05 s, at most fill_s; 0.23-0.30 s at full scale) or 'time' (fill_s; the "
                "default before 2026-12-16). Same angle within 0.5 deg (6 paired full-scale seeds, docs/heap-model.md)"})
    fill_calm_mm_s: float = field(default=10.0, metadata={
        "help": "mean bean speed below which the column has stopped falling (fill_until='calm'), mm/s; a packed "
                "column jitters at 2-5 mm/s and falls at ~500"})
    settle_speed_mm_s: float = field(default=2.0, metadata={"help": "mean bean speed below which the heap is settled, mm/s"})
    max_settle_s: float = field(default=3.0, metadata={"help": "longest settling after the lift, s"})
    settle_until: str = field(default="speed", metadata={
        "help": "end of the settle: 'speed' (mean bean speed below settle_speed_mm_s for 0.1 s) or 'shape' (that, "
                "or earlier once the heap's shape holds: its particle angle within 0.1 deg and height within 0.2 mm "
                "over 0.1 s; measured at full scale it ends 1 heap in 6 only 0.04 s early: the flanks' beans jostle "
                "the angle by 0.1-0.5 deg a check until the speed rule ends the settle anyway)"})
    time_step_s: float = field(default=1e-3, metadata={"help": "engine time step, s"})
    contact_erp: float = field(default=0.2, metadata={
        "help": "contact error reduction; a pile needs > 0 or beans sink into each other"})
    solver_iterations: int = field(default=50, metadata={
        "help": "constraint-solver iterations per step (a 1000-bean heap at 20 stood 3.7 deg lower, at the "
                "same wall time: the solver needs iterations to carry the heap's weight down; docs/heap-model.md)"})
    contact_breaking_mm: float = field(default=0.3, metadata={
        "help": "gap up to which contact points are kept, mm (smaller: fewer points to solve)"})
    split_impulse: bool = field(default=False, metadata={
        "help": "push penetrating beans apart in a position-only pass instead of through their velocity "
                "(exact restitution, but 2.8x slower at 1000 beans and no steeper heap: off; docs/heap-model.md)"})
    solver_residual_threshold: float = field(default=1e-7, metadata={
        "help": "the solver stops early once an iteration's squared velocity corrections sum below this, (m/s)^2"})
    image_px_per_mm: float = field(default=4.0, metadata={"help": "resolution of the side image, px/mm"})
    image_views: int = field(default=4, metadata={
        "help": "side views of the settled heap, equally spaced in azimuth over 180 deg (each sees two flanks); "
                "the angles are their mean. 1 = the paper's single photo; on full-scale heaps single views of one "
                "heap scatter by 1.3 deg and 4 views cut the run-to-run sd from 2.5 to 1.9 deg (docs/heap-model.md)"})
    renderer: str = field(default="tinyrenderer", metadata={
        "help": "side image: 'tinyrenderer' (PyBullet's camera, white beans on a dark backdrop) or 'silhouette' "
                "(exact orthographic outline of the spheres, no shading)"})
    min_heap_height_beans: float = field(default=2.0, metadata={
        "help": "a heap lower than this many bean thicknesses is a failed run: a layer a bean or two high has no "
                "flanks, and a line fitted to it measures the outline of single beans (0-10)"})
    bean: BeanSpec = field(default_factory=BeanSpec)

    def __post_init__(self):
        if not isinstance(self.n_seeds, int) or not 10 <= self.n_seeds <= 5000:
            raise ValueError(f"repose.n_seeds = {self.n_seeds!r}: must be an integer in [10, 5000]")
        in_range("repose", "cylinder_diameter_mm", self.cylinder_diameter_mm, 15.0, 300.0)
        in_range("repose", "cylinder_height_mm", self.cylinder_height_mm, 20.0, 2000.0)
        in_range("repose", "lift_speed_mm_s", self.lift_speed_mm_s, 0.5, 500.0)
        in_range("repose", "lift_clearance", self.lift_clearance, 0.2, 20.0)
        in_range("repose", "fill_s", self.fill_s, 0.0, 10.0)
        for key, allowed in (("lift_until", ("clear", "fixed")), ("fill_method", ("random", "deposit")),
                             ("fill_until", ("time", "calm")), ("settle_until", ("speed", "shape")),
                             ("renderer", ("tinyrenderer", "silhouette"))):
            if getattr(self, key) not in allowed:
                raise ValueError(f"repose.{key} = {getattr(self, key)!r}: must be "
                                 + " or ".join(repr(a) for a in allowed))
        in_range("repose", "fill_calm_mm_s", self.fill_calm_mm_s, 0.01, 1000.0)
        in_range("repose", "settle_speed_mm_s", self.settle_speed_mm_s, 0.01, 100.0)
        in_range("repose", "max_settle_s", self.max_settle_s, 0.1, 60.0)
        in_range("repose", "contact_erp", self.contact_erp, 0.0, 1.0)
        in_range("repose", "contact_breaking_mm", self.contact_breaking_mm, 0.01, 10.0)
        # (m/s)^2 summed over an iteration's corrections: 1 is a metre a second in one correction, no early stop
        # a heap could want (issue 47: 1e300 had built).
        in_range("repose", "solver_residual_threshold", self.solver_residual_threshold, 0.0, 1.0)
        if not isinstance(self.solver_iterations, int) or not 1 <= self.solver_iterations <= 1000:
            raise ValueError(f"repose.solver_iterations = {self.solver_iterations!r}: must be an integer in [1, 1000]")
        in_range("repose", "image_px_per_mm", self.image_px_per_mm, 0.5, 20.0)
        in_range("repose", "min_heap_height_beans", self.min_heap_height_beans, 0.0, 10.0)
        if not isinstance(self.image_views, int) or not 1 <= self.image_views <= 36:
            raise ValueError(f"repose.image_views = {self.image_views!r}: must be an integer in [1, 36]")
        WorldSettings(time_step_s=self.time_step_s)

    # -- filling ---------------------------------------------------------------------------------------
    def fill_positions(self, model, rng):
        """Non-overlapping (position, quaternion) pairs inside the cylinder, bottom up (rigs/packing.py)."""
        fill = deposit_cylinder if self.fill_method == "deposit" else fill_cylinder
        return fill(model, rng, self.n_seeds, self.cylinder_diameter_mm)

    # -- simulation ------------------------------------------------------------------------------------
    def _simulate(self, params: ContactParams, seed: int):
        wall_start = time.perf_counter()
        model, coeffs, effects = self._prepare(params, bean_bean_contacts=self.bean_bean_contacts)
        bound = float(np.max(np.linalg.norm(model.centres_m, axis=1) + model.radii_m))  # bounding-sphere radius, m
        settings = WorldSettings(time_step_s=self.time_step_s, contact_erp=self.contact_erp,
                                 contact_breaking_threshold_m=self.contact_breaking_mm * 1e-3,
                                 solver_iterations=self.solver_iterations, split_impulse=self.split_impulse,
                                 solver_residual_threshold=self.solver_residual_threshold)
        fills = self.fill_positions(model, np.random.default_rng(seed))
        top = max(float(p[2]) for p, _ in fills) + 0.01
        wall_height = max(self.cylinder_height_mm * 1e-3, top)
        phases = {"generate": {"wall_s": time.perf_counter() - wall_start, "simulated_s": 0.0}}
        with World(settings, effects=effects) as world:
            floor, tube, beans = self._build(world, model, coeffs, fills, wall_height)
            world_box = ([-2.0, -2.0, -0.02], [2.0, 2.0, wall_height + 0.5])
            with _failing_phase("fill"):
                phases["fill"] = self._fill(world, tube, world_box)
                column_mm = self._column_surface(world, beans, model)
            with _failing_phase("lift"):
                phases["lift"], lift_trace = self._lift(world, tube, beans, bound, world_box)
            tube.park()
            azimuths = [180.0 * k / self.image_views for k in range(self.image_views)]
            with _failing_phase("settle"):
                phases["settle"], settle_trace = self._settle(world, tube, world_box, beans, model, azimuths)
            pos, _ = world.bean_states(*world_box)
            t0 = time.perf_counter()
            spheres, radii, orns = sphere_positions(world.client, beans, model)
            if self.renderer == "tinyrenderer":
                tube.remove_from_view()
                images = [camera_side_view(world.client, beans, floor, spheres, radii, self.image_px_per_mm,
                                           azimuth_deg=a) for a in azimuths]
            else:
                images = [side_silhouette(view_coordinates(spheres, a), radii, self.image_px_per_mm) for a in azimuths]
        values, views = self._measure(images, spheres, radii, azimuths, pos)
        values.update(self._bulk_and_lift(model, column_mm, lift_trace))
        phases["measure"] = {"wall_s": time.perf_counter() - t0, "simulated_s": 0.0}
        meta = {"phases": phases, "side_image_png_b64": encode_png(images[0]),
                "view_azimuths_deg": azimuths, **views,
                # The settled heap itself, to look at or measure another way (`beancal run repose --heap`).
                "heap": {"positions_mm": np.round(pos * 1e3, 4).tolist(),
                         "orientations_xyzw": np.round(np.asarray(orns), 7).tolist()},
                "simulated_s": sum(p["simulated_s"] for p in phases.values()), "fill_column_mm": top * 1e3,
                # The charge's top surface after the fill (bulk density), and every 20 ms of the lift: [lift mm,
                # share of beans out of the tube].
                "column_surface_mm": column_mm, "lift_trace": lift_trace,
                # Every 0.05 s of the settle: [t s, particle angle deg (None: no heap yet), height mm, mean speed
                # mm/s], to see when the heap stopped changing.
                "settle_trace": settle_trace}
        return values, meta

    def _build(self, world, model, coeffs, fills, wall_height):
        """Floor, tube and beans in the world, each with its steel or bean coefficients and collision groups."""
        c = world.client
        # A rigid body (maximal coordinates), like the beans and the walls: PyBullet solves a multibody floor
        # in its multibody solver, which ignores split impulse, and at this rig's contact ERP 0.2 lets a box
        # creep at 26 deg on mu 0.5 (6 mm/s, below atan 0.5 = 26.6 deg); the rigid floor holds it.
        floor = c.createMultiBody(0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[FLOOR_HALF_M, FLOOR_HALF_M, 0.005]),
                                  basePosition=[0, 0, -0.005], useMaximalCoordinates=True)
        c.changeDynamics(floor, -1, lateralFriction=coeffs.steel_friction, restitution=coeffs.steel_restitution,
                         rollingFriction=coeffs.steel_rolling_friction_m, spinningFriction=0.0)
        c.setCollisionFilterGroupMask(floor, -1, GROUP_FLOOR, GROUP_BEAN)
        world.register_steel(floor, coeffs)
        walls = create_tube_walls(c, coeffs, self.cylinder_diameter_mm, wall_height)
        for w in walls:
            world.register_steel(w, coeffs)
        beans = []
        for pos, q in fills:
            b = create_bean_body(c, model, coeffs, position_m=pos, orientation_xyzw=q)
            c.setCollisionFilterGroupMask(b, -1, GROUP_BEAN, GROUP_BEAN | GROUP_WALL | GROUP_FLOOR)
            world.register_bean(b, model, coeffs)
            beans.append(b)
        return floor, Tube(c, walls, world.settings.gravity_m_s2), beans

    def _fill(self, world, tube, world_box):
        """Phase 1: the charge settles inside the standing tube (rigs.tube.settle_charge)."""
        return settle_charge(world, tube, world_box, max_s=self.fill_s, until=self.fill_until,
                             calm_mm_s=self.fill_calm_mm_s)

    def _lift(self, world, tube, beans, bound, world_box):
        """Phase 2: the tube rises at ``lift_speed_mm_s`` until its rim clears the heap (or a fixed height)."""
        return lift_tube(world, tube, beans, bound_m=bound, world_box=world_box, speed_mm_s=self.lift_speed_mm_s,
                         diameter_mm=self.cylinder_diameter_mm, until=self.lift_until, clearance=self.lift_clearance)

    def _column_surface(self, world, beans, model) -> float:
        """The charge's top surface in the standing tube after the fill, mm (rigs.heap.column_surface_mm)."""
        spheres, radii, _ = sphere_positions(world.client, beans, model)
        try:
            return column_surface_mm(spheres, radii, self.cylinder_diameter_mm)
        except ValueError as exc:
            raise SimulationFailure(f"no charge to measure after the fill: {exc}") from None

    def _bulk_and_lift(self, model, column_mm: float, lift_trace: list) -> dict:
        """The poured bulk density (the beans' mass over the tube's volume up to the charge's surface) and the
        lift at which half and 90 % of the beans were out of the tube."""
        volume_m3 = math.pi * (self.cylinder_diameter_mm * 1e-3 / 2) ** 2 * column_mm * 1e-3
        try:
            half, ninety = lift_at_share(lift_trace, 0.5), lift_at_share(lift_trace, 0.9)
        except ValueError as exc:   # a fixed lift that ended before the beans were out
            raise SimulationFailure(f"lift signal: {exc}; lift further (lift_clearance)") from None
        return {"bulk_density_kg_m3": self.n_seeds * float(model.mass_kg) / volume_m3,
                "lift_half_out_mm": half, "lift_90_out_mm": ninety}

    def _settle(self, world, tube, world_box, beans, model, azimuths):
        """Phase 3: until the heap is still (rigs.heap.settle_heap)."""
        return settle_heap(world, tube, world_box, beans, model, azimuths, speed_mm_s=self.settle_speed_mm_s,
                           max_s=self.max_settle_s, until=self.settle_until)

    def _measure(self, images, spheres, radii, azimuths, pos):
        """The observables from the side images and the bean positions, averaged over the views."""
        on_floor = (np.abs(pos[:, 0]) < FLOOR_HALF_M) & (np.abs(pos[:, 1]) < FLOOR_HALF_M)
        try:
            views = [measure_repose_angle(img) for img in images]
            particle_views = [particle_angle(view_coordinates(spheres, a), radii) for a in azimuths]
        except ValueError as exc:
            raise SimulationFailure(f"no measurable heap: {exc}") from None
        values = {"repose_deg": float(np.mean([v["repose_deg"] for v in views])),
                  "repose_particles_deg": float(np.mean([v["repose_deg"] for v in particle_views])),
                  "heap_height_mm": float(np.mean([v["height_mm"] for v in particle_views])),
                  "heap_radius_mm": float(np.mean([v["radius_mm"] for v in particle_views])),
                  "repose_lower_deg": float(np.mean([v["lower_deg"] for v in particle_views])),
                  "repose_upper_deg": float(np.mean([v["upper_deg"] for v in particle_views])),
                  "beans_off_floor": float((~on_floor).sum())}
        lowest = self.min_heap_height_beans * self.bean.thickness_mm
        if values["heap_height_mm"] < lowest:
            raise SimulationFailure(
                f"the heap is {values['heap_height_mm']:.1f} mm high, less than {self.min_heap_height_beans:g} bean "
                f"thicknesses ({lowest:.1f} mm): too low to have flanks (it measured {values['repose_deg']:.1f} deg); "
                f"pour more beans (n_seeds = {self.n_seeds})")
        return values, {"image_flanks_deg": [v["flanks_deg"] for v in views],
                        "particle_flanks_deg": [v["flanks_deg"] for v in particle_views]}


@contextlib.contextmanager
def _failing_phase(name: str):
    """A run that fails inside a phase says which ("during the lift: 3 beans left the world ...")."""
    try:
        yield
    except SimulationFailure as exc:
        raise SimulationFailure(f"during the {name}: {exc}") from exc
