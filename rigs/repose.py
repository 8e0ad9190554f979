"""The cylinder-lift angle-of-repose test (the paper's stacking test, Fig. 6).

Bench: a bottomless Q235 cylinder (inner diameter 36 mm, height 350 mm) stands on a horizontal steel floor;
1000 beans are poured in; the cylinder is lifted at 20 mm/s and the beans flow out into a heap, photographed
from the side; the image gives the angle.

Protocol here:
1. Fill: the beans are generated inside the cylinder (its wall extended upwards as far as the column needs, as a
   filling funnel would) by random sequential addition: seeded random positions and orientations, each accepted
   only if none of its spheres overlaps another bean's or the wall; then they settle for ``fill_s``.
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
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from scipy.spatial import cKDTree

from beans import BeanSpec, build_bean_model, create_bean_body, random_orientation, solve_body_coefficients
from beans._validate import in_range, non_negative
from beans.effects import build_effects
from beans.materials import ContactParams
from rigs.contract import Rig, SimulationFailure
from rigs.image import encode_png, measure_repose_angle
from rigs.world import World, WorldSettings

N_SEGMENTS = 24
FLOOR_HALF_M = 0.25
GROUP_BEAN, GROUP_WALL, GROUP_FLOOR = 1, 2, 4


@dataclass(frozen=True)
class ReposeRig(Rig):
    name: ClassVar[str] = "repose"
    observables: ClassVar[tuple[str, ...]] = ("repose_deg", "repose_particles_deg", "heap_height_mm",
                                              "heap_radius_mm", "beans_off_floor")

    n_seeds: int = field(default=1000, metadata={"help": "beans poured into the cylinder, integer 10-5000"})
    cylinder_diameter_mm: float = field(default=36.0, metadata={"help": "inner diameter of the cylinder, mm"})
    cylinder_height_mm: float = field(default=350.0, metadata={"help": "height of the cylinder, mm"})
    lift_speed_mm_s: float = field(default=20.0, metadata={"help": "lifting speed of the cylinder, mm/s"})
    lift_clearance: float = field(default=1.5, metadata={
        "help": "lift until the rim is this many cylinder diameters above the floor"})
    lift_until: str = field(default="clear", metadata={
        "help": "end of the lift: 'clear' (rim above the heap) or 'fixed' (lift_clearance diameters)"})
    fill_s: float = field(default=0.6, metadata={"help": "settling time after filling, s"})
    settle_speed_mm_s: float = field(default=2.0, metadata={"help": "mean bean speed below which the heap is settled, mm/s"})
    max_settle_s: float = field(default=3.0, metadata={"help": "longest settling after the lift, s"})
    time_step_s: float = field(default=1e-3, metadata={"help": "engine time step, s"})
    contact_erp: float = field(default=0.2, metadata={
        "help": "contact error reduction; a pile needs > 0 or beans sink into each other"})
    solver_iterations: int = field(default=50, metadata={
        "help": "constraint-solver iterations per step (a 1000-bean heap at 20 stood 3.7 deg lower, at the "
                "same wall time: the solver needs iterations to carry the heap's weight down; BENCHMARKS.md)"})
    contact_breaking_mm: float = field(default=0.3, metadata={
        "help": "gap up to which contact points are kept, mm (smaller: fewer points to solve)"})
    split_impulse: bool = field(default=False, metadata={
        "help": "push penetrating beans apart in a position-only pass instead of through their velocity "
                "(exact restitution, but 2.8x slower at 1000 beans and no steeper heap: off; BENCHMARKS.md)"})
    solver_residual_threshold: float = field(default=1e-7, metadata={
        "help": "the solver stops early once an iteration's squared velocity corrections sum below this, (m/s)^2"})
    image_px_per_mm: float = field(default=4.0, metadata={"help": "resolution of the side image, px/mm"})
    image_views: int = field(default=4, metadata={
        "help": "side views of the settled heap, equally spaced in azimuth over 180 deg (each sees two flanks); "
                "the angles are their mean. 1 = the paper's single photo; on full-scale heaps single views of one "
                "heap scatter by 1.3 deg and 4 views cut the run-to-run sd from 2.5 to 1.9 deg (BENCHMARKS.md)"})
    renderer: str = field(default="tinyrenderer", metadata={
        "help": "side image: 'tinyrenderer' (PyBullet's camera, white beans on a dark backdrop) or 'silhouette' "
                "(exact orthographic outline of the spheres, no shading)"})
    bean: BeanSpec = field(default_factory=BeanSpec)

    def __post_init__(self):
        if not isinstance(self.n_seeds, int) or not 10 <= self.n_seeds <= 5000:
            raise ValueError(f"repose.n_seeds = {self.n_seeds!r}: must be an integer in [10, 5000]")
        in_range("repose", "cylinder_diameter_mm", self.cylinder_diameter_mm, 15.0, 300.0)
        in_range("repose", "cylinder_height_mm", self.cylinder_height_mm, 20.0, 2000.0)
        in_range("repose", "lift_speed_mm_s", self.lift_speed_mm_s, 0.5, 500.0)
        in_range("repose", "lift_clearance", self.lift_clearance, 0.2, 20.0)
        if self.lift_until not in ("clear", "fixed"):
            raise ValueError(f"repose.lift_until = {self.lift_until!r}: must be 'clear' or 'fixed'")
        in_range("repose", "fill_s", self.fill_s, 0.0, 10.0)
        in_range("repose", "settle_speed_mm_s", self.settle_speed_mm_s, 0.01, 100.0)
        in_range("repose", "max_settle_s", self.max_settle_s, 0.1, 60.0)
        in_range("repose", "contact_erp", self.contact_erp, 0.0, 1.0)
        in_range("repose", "contact_breaking_mm", self.contact_breaking_mm, 0.01, 10.0)
        non_negative("repose", "solver_residual_threshold", self.solver_residual_threshold)
        if not isinstance(self.solver_iterations, int) or not 1 <= self.solver_iterations <= 1000:
            raise ValueError(f"repose.solver_iterations = {self.solver_iterations!r}: must be an integer in [1, 1000]")
        in_range("repose", "image_px_per_mm", self.image_px_per_mm, 0.5, 20.0)
        if not isinstance(self.image_views, int) or not 1 <= self.image_views <= 36:
            raise ValueError(f"repose.image_views = {self.image_views!r}: must be an integer in [1, 36]")
        WorldSettings(time_step_s=self.time_step_s)
        if self.renderer not in ("tinyrenderer", "silhouette"):
            raise ValueError(f"repose.renderer = {self.renderer!r}: must be 'tinyrenderer' or 'silhouette'")

    # -- filling ---------------------------------------------------------------------------------------
    def fill_positions(self, model, rng):
        """Non-overlapping (position, quaternion) pairs inside the cylinder, bottom up (random sequential
        addition with a sphere-level overlap test)."""
        radius = self.cylinder_diameter_mm * 5e-4
        bound = float(np.max(np.linalg.norm(model.centres_m, axis=1) + model.radii_m))
        placed_spheres = np.zeros((0, 3))
        placed_radii = np.zeros(0)
        out = []
        tree = None
        z_floor = bound
        layer_attempts = 0
        while len(out) < self.n_seeds:
            q = random_orientation(rng)
            rot = _rotation(q)
            r = math.sqrt(rng.random()) * (radius - 0.0002)
            a = rng.random() * 2 * math.pi
            z = z_floor + rng.random() * 2 * bound
            centre = np.array([r * math.cos(a), r * math.sin(a), z])
            spheres = centre + model.centres_m @ rot.T
            # Inside the wall: every sphere's outer edge within the radius, and above the floor.
            if np.any(np.hypot(spheres[:, 0], spheres[:, 1]) + model.radii_m > radius - 1e-4) or \
                    np.any(spheres[:, 2] - model.radii_m < 1e-4):
                layer_attempts += 1
            else:
                ok = True
                if tree is not None:
                    kd, near_idx = tree
                    tree_d, idx = kd.query(spheres, k=min(24, len(near_idx)), distance_upper_bound=2 * bound)
                    idx = np.atleast_2d(idx)
                    tree_d = np.atleast_2d(tree_d)
                    for i in range(len(spheres)):
                        valid = idx[i] < len(near_idx)
                        if np.any(tree_d[i][valid] < model.radii_m[i] + placed_radii[near_idx[idx[i][valid]]] + 1e-4):
                            ok = False
                            break
                if ok:
                    out.append((centre, q))
                    placed_spheres = np.vstack([placed_spheres, spheres])
                    placed_radii = np.concatenate([placed_radii, model.radii_m])
                    # Only the spheres near the sampling window can be hit: index those (fast for tall columns).
                    near = placed_spheres[:, 2] > z_floor - 2 * bound
                    near_idx = np.flatnonzero(near)
                    tree = (cKDTree(placed_spheres[near_idx]), near_idx)
                    layer_attempts = 0
                else:
                    layer_attempts += 1
            if layer_attempts > 200:  # this height is full: move the sampling window up
                z_floor += 0.5 * bound
                layer_attempts = 0
                if len(placed_radii):
                    near_idx = np.flatnonzero(placed_spheres[:, 2] > z_floor - 2 * bound)
                    tree = (cKDTree(placed_spheres[near_idx]), near_idx) if len(near_idx) else None
        return out

    # -- simulation ------------------------------------------------------------------------------------
    def _simulate(self, params: ContactParams, seed: int):
        wall_start = time.perf_counter()
        model = build_bean_model(self.bean)
        bound = float(np.max(np.linalg.norm(model.centres_m, axis=1) + model.radii_m))  # bounding-sphere radius, m
        coeffs = solve_body_coefficients(params, model.rolling_radius_m, bean_bean_contacts=True)
        settings = WorldSettings(time_step_s=self.time_step_s, contact_erp=self.contact_erp,
                                 contact_breaking_threshold_m=self.contact_breaking_mm * 1e-3,
                                 solver_iterations=self.solver_iterations, split_impulse=self.split_impulse,
                                 solver_residual_threshold=self.solver_residual_threshold)
        fills = self.fill_positions(model, np.random.default_rng(seed))
        top = max(float(p[2]) for p, _ in fills) + 0.01
        wall_height = max(self.cylinder_height_mm * 1e-3, top)
        phases = {"generate": {"wall_s": time.perf_counter() - wall_start, "simulated_s": 0.0}}
        with World(settings, effects=build_effects(params.effect_values())) as world:
            floor, tube, beans = self._build(world, model, coeffs, fills, wall_height)
            world_box = ([-2.0, -2.0, -0.02], [2.0, 2.0, wall_height + 0.5])
            phases["fill"] = self._fill(world, tube, world_box)
            phases["lift"] = self._lift(world, tube, beans, bound, world_box)
            tube.park()
            phases["settle"] = self._settle(world, tube, world_box)
            pos, _ = world.bean_states(*world_box)
            t0 = time.perf_counter()
            orns = [world.client.getBasePositionAndOrientation(b)[1] for b in beans]
            spheres = np.concatenate([p + model.centres_m @ _rotation(q).T for p, q in zip(pos, orns)])
            radii = np.tile(model.radii_m, len(beans))
            azimuths = [180.0 * k / self.image_views for k in range(self.image_views)]
            if self.renderer == "tinyrenderer":
                tube.remove_from_view()
                images = [camera_side_view(world.client, beans, floor, spheres, radii, self.image_px_per_mm,
                                           azimuth_deg=a) for a in azimuths]
            else:
                images = [side_silhouette(view_coordinates(spheres, a), radii, self.image_px_per_mm) for a in azimuths]
        values, views = self._measure(images, spheres, radii, azimuths, pos)
        phases["measure"] = {"wall_s": time.perf_counter() - t0, "simulated_s": 0.0}
        meta = {"phases": phases, "side_image_png_b64": encode_png(images[0]),
                "view_azimuths_deg": azimuths, **views,
                # The settled heap itself, to look at or measure another way (`beancal run repose --heap`).
                "heap": {"positions_mm": np.round(pos * 1e3, 4).tolist(),
                         "orientations_xyzw": np.round(np.asarray(orns), 7).tolist()},
                "simulated_s": sum(p["simulated_s"] for p in phases.values()), "fill_column_mm": top * 1e3}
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
        walls = self._create_walls(c, coeffs, wall_height)
        for w in walls:
            world.register_steel(w, coeffs)
        beans = []
        for pos, q in fills:
            b = create_bean_body(c, model, coeffs, position_m=pos, orientation_xyzw=q)
            c.setCollisionFilterGroupMask(b, -1, GROUP_BEAN, GROUP_BEAN | GROUP_WALL | GROUP_FLOOR)
            world.register_bean(b, model, coeffs)
            beans.append(b)
        return floor, _Tube(c, walls, world.settings.gravity_m_s2), beans

    def _fill(self, world, tube, world_box):
        """Phase 1: the charge settles for ``fill_s`` inside the standing tube."""
        t0 = time.perf_counter()
        steps = int(self.fill_s / world.settings.time_step_s)
        for i in range(steps):
            tube.drive(0.0)
            world.step()
            if i % 200 == 199:
                world.bean_states(*world_box)  # fails the run on NaN or a bean outside the world
        return {"wall_s": time.perf_counter() - t0, "simulated_s": steps * world.settings.time_step_s}

    def _lift(self, world, tube, beans, bound, world_box):
        """Phase 2: the tube rises at ``lift_speed_mm_s`` until its rim clears the heap (or a fixed height)."""
        c, dt = world.client, world.settings.time_step_s
        t0 = time.perf_counter()
        lift = self.lift_speed_mm_s * 1e-3
        diameter = self.cylinder_diameter_mm * 1e-3
        rise_needed = (self.lift_clearance if self.lift_until == "fixed" else 4.0) * diameter
        footprint = diameter / 2 + bound
        steps = 0
        while steps * dt * lift < rise_needed:
            tube.drive(lift)
            world.step()
            steps += 1
            if steps % 200 == 0:
                world.bean_states(*world_box)
            if self.lift_until == "clear" and steps % 20 == 0:
                pos_now = np.array([c.getBasePositionAndOrientation(b)[0] for b in beans])
                inside = np.hypot(pos_now[:, 0], pos_now[:, 1]) < footprint
                rim = steps * dt * lift + 0.0002
                if not inside.any() or rim > float(pos_now[inside, 2].max()) + bound + 0.001:
                    break
        else:
            if self.lift_until == "clear":
                raise SimulationFailure(f"the rim never cleared the heap after {rise_needed * 1e3:.0f} mm of lift:"
                                        " the charge rode up with the tube (jammed)")
        return {"wall_s": time.perf_counter() - t0, "simulated_s": steps * dt}

    def _settle(self, world, tube, world_box):
        """Phase 3: until the mean bean speed stays below ``settle_speed_mm_s`` for 0.1 s; a heap still
        flowing after ``max_settle_s``, or one whose energy rises again without input, is a failed run."""
        dt = world.settings.time_step_s
        t0 = time.perf_counter()
        threshold = self.settle_speed_mm_s * 1e-3
        steps, calm, settled, min_speed = 0, 0, False, math.inf
        hold = max(1, int(0.1 / dt))
        while steps * dt < self.max_settle_s:
            tube.hold()
            world.step()
            steps += 1
            if steps % 10:
                continue
            _, vel = world.bean_states(*world_box)
            speed = float(np.sqrt((vel ** 2).sum(axis=1)).mean())
            if speed > 10 * min_speed + 0.05 and min_speed < threshold:
                raise SimulationFailure(f"kinetic energy rose without input (mean speed {speed:.3f} m/s after "
                                        f"{min_speed:.4f} m/s)")
            min_speed = min(min_speed, speed)
            calm = calm + 10 if speed < threshold else 0
            if calm >= hold:
                settled = True
                break
        if not settled:
            raise SimulationFailure(f"the heap was still moving after {self.max_settle_s} s of settling "
                                    f"(mean bean speed {speed * 1e3:.1f} mm/s)")
        return {"wall_s": time.perf_counter() - t0, "simulated_s": steps * dt}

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
                  "beans_off_floor": float((~on_floor).sum())}
        return values, {"image_flanks_deg": [v["flanks_deg"] for v in views],
                        "particle_flanks_deg": [v["flanks_deg"] for v in particle_views]}

    def _create_walls(self, c, coeffs, height):
        """The cylinder as N_SEGMENTS box segments, each its own heavy body (compounds lose children past 16)."""
        inner = self.cylinder_diameter_mm * 5e-4
        thick = 0.002
        seg_len = 2 * (inner + thick) * math.tan(math.pi / N_SEGMENTS) + 0.0005
        walls = []
        for k in range(N_SEGMENTS):
            a = 2 * math.pi * k / N_SEGMENTS
            shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=[thick / 2, seg_len / 2, height / 2])
            pos = [(inner + thick / 2) * math.cos(a), (inner + thick / 2) * math.sin(a), height / 2 + 0.0002]
            w = c.createMultiBody(baseMass=100.0, baseCollisionShapeIndex=shape, basePosition=pos,
                                  baseOrientation=c.getQuaternionFromEuler([0, 0, a]), useMaximalCoordinates=True)
            c.changeDynamics(w, -1, lateralFriction=coeffs.steel_friction, restitution=coeffs.steel_restitution,
                             rollingFriction=coeffs.steel_rolling_friction_m, spinningFriction=0.0,
                             linearDamping=0.0, angularDamping=0.0, activationState=c.ACTIVATION_STATE_DISABLE_SLEEPING)
            c.setCollisionFilterGroupMask(w, -1, GROUP_WALL, GROUP_BEAN)
            walls.append(w)
        return walls


class _Tube:
    """The cylinder's wall segments as one driven body: each a heavy rigid body whose velocity is set every
    step and whose weight is cancelled, so the beans feel wall friction as on the bench but cannot push it."""

    def __init__(self, client, walls, gravity_m_s2):
        self.c, self.walls, self.gravity = client, walls, gravity_m_s2
        self.mass = client.getDynamicsInfo(walls[0], -1)[0]

    def hold(self):
        for w in self.walls:
            self.c.applyExternalForce(w, -1, [0, 0, self.mass * self.gravity],
                                      self.c.getBasePositionAndOrientation(w)[0], self.c.WORLD_FRAME)

    def drive(self, vz):
        for w in self.walls:
            self.c.resetBaseVelocity(w, [0, 0, vz], [0, 0, 0])
        self.hold()

    def park(self):
        """Stop, and touch nothing more: the lifted tube is gone from the heap."""
        for w in self.walls:
            self.c.resetBaseVelocity(w, [0, 0, 0], [0, 0, 0])
            self.c.setCollisionFilterGroupMask(w, -1, GROUP_WALL, 0)

    def remove_from_view(self):
        for w in self.walls:
            self.c.resetBasePositionAndOrientation(w, [0, 0, 10.0], [0, 0, 0, 1])


def _rotation(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _frame(spheres, radii):
    """The photographer's framing of a heap (mm): half-span in x and height; runaway beans more than six heap
    heights (at least 60 mm) from the axis are left out of the frame."""
    xz = spheres[:, [0, 2]] * 1e3
    r = radii * 1e3
    height = float((xz[:, 1] + r).max())
    span = min(float(np.abs(xz[:, 0]).max() + r.max()), max(60.0, 6 * height))
    return span, height


def view_coordinates(spheres: np.ndarray, azimuth_deg: float) -> np.ndarray:
    """Sphere centres in the frame of a side view taken from azimuth ``azimuth_deg`` (0 = the camera on the -y
    axis): x becomes the image's horizontal axis, y its depth, z stays up."""
    a = math.radians(azimuth_deg)
    ca, sa = math.cos(a), math.sin(a)
    x, y = spheres[:, 0], spheres[:, 1]
    return np.column_stack([x * ca + y * sa, -x * sa + y * ca, spheres[:, 2]])


def camera_side_view(c, beans, floor, spheres, radii, px_per_mm: float, azimuth_deg: float = 0.0) -> np.ndarray:
    """The heap as a camera level with the floor sees it, rendered by PyBullet's TinyRenderer (works in DIRECT
    mode): white beans, lit from the front, on a plain dark backdrop; 8-bit BGR.

    The camera stands 3 m away at ``azimuth_deg`` about the heap's axis (0: on the -y axis, looking along +y; the
    image's horizontal axis is then ``view_coordinates``' x) with a narrow field of view, so the projection is nearly orthographic (the
    heap's depth of +-0.1 m changes the scale by +-3 %, which leaves a straight flank straight). The floor and
    everything else is painted in the backdrop colour, as a photographer's backdrop and a level camera give.
    """
    backdrop = 0.12
    span, height = _frame(view_coordinates(spheres, azimuth_deg), radii)
    margin = 10.0
    w_mm, h_mm = 2 * (span + margin), height + 2 * margin
    width, heightpx = int(w_mm * px_per_mm), int(h_mm * px_per_mm)
    distance = 3.0
    centre_z = (height / 2) * 1e-3
    a = math.radians(azimuth_deg)
    view = c.computeViewMatrix([distance * math.sin(a), -distance * math.cos(a), centre_z], [0, 0, centre_z], [0, 0, 1])
    fov = 2 * math.degrees(math.atan(h_mm * 5e-4 / (distance - 0.0)))
    proj = c.computeProjectionMatrixFOV(fov=fov, aspect=w_mm / h_mm, nearVal=distance - 0.5, farVal=distance + 0.5)
    for b in beans:
        c.changeVisualShape(b, -1, rgbaColor=[0.93, 0.91, 0.86, 1.0])   # white kidney beans
    c.changeVisualShape(floor, -1, rgbaColor=[backdrop, backdrop, backdrop, 1.0])
    _, _, rgba, _, seg = c.getCameraImage(width, heightpx, view, proj, renderer=c.ER_TINY_RENDERER, shadow=0,
                                          lightDirection=[0.3, -1.0, 0.6])
    rgb = np.asarray(rgba, np.uint8).reshape(heightpx, width, 4)[:, :, :3]
    seg = np.asarray(seg).reshape(heightpx, width)
    bean_ids = np.array(beans)
    # The backdrop: every pixel that is not a bean (sky, floor, far floor edge) takes the backdrop colour.
    img = np.where(np.isin(seg, bean_ids)[:, :, None], rgb, np.uint8(backdrop * 255))
    return np.ascontiguousarray(img[:, :, ::-1])


def side_silhouette(spheres: np.ndarray, radii: np.ndarray, px_per_mm: float) -> np.ndarray:
    """Orthographic side view (x-z plane) of the spheres: dark heap on a white background, uint8 (H, W).

    Beans more than 3 heap-heights away from the heap's axis (runaways) are left out of the frame, as a
    photographer frames the heap."""
    import cv2
    xz = spheres[:, [0, 2]] * 1e3
    r = radii * 1e3
    span, height = _frame(spheres, radii)
    keep = np.abs(xz[:, 0]) < span
    margin = 10.0
    w = int(2 * (span + margin) * px_per_mm)
    h = int((height + 2 * margin) * px_per_mm)
    img = np.full((h, w), 255, np.uint8)
    for (x, z), rr in zip(xz[keep], r[keep]):
        cx = int(round((x + span + margin) * px_per_mm))
        cz = int(round((height + margin - z) * px_per_mm))
        cv2.circle(img, (cx, cz), max(1, int(round(rr * px_per_mm))), 40, -1)
    # The floor line: beans stand on z = 0.
    return img


def particle_angle(spheres: np.ndarray, radii: np.ndarray, bin_mm: float = 1.5, trim: float = 0.15,
                   max_gap_mm: float = 1.5) -> dict:
    """Angle from bean positions: side-view upper envelope of sphere tops in x bins, one line per flank, over
    the connected heap only (a gap in the side view wider than ``max_gap_mm`` ends it)."""
    x = spheres[:, 0] * 1e3
    top = (spheres[:, 2] + radii) * 1e3
    bins = np.floor(x / bin_mm).astype(int)
    env = {}
    for b, t in zip(bins, top):
        env[b] = max(env.get(b, -1.0), t)
    keys = np.array(sorted(env))
    zs_all = np.array([env[k] for k in keys])
    # The heap is the run of occupied bins around the apex without a gap wider than max_gap_mm: beans that
    # rolled away and lie apart are left out, as the image's largest contour leaves them out.
    top_i = int(np.argmax(zs_all))
    gap = max(1, int(math.ceil(max_gap_mm / bin_mm)))
    lo = top_i
    while lo > 0 and keys[lo] - keys[lo - 1] <= gap:
        lo -= 1
    hi = top_i
    while hi < len(keys) - 1 and keys[hi + 1] - keys[hi] <= gap:
        hi += 1
    keys, zs = keys[lo:hi + 1], zs_all[lo:hi + 1]
    xs = (keys + 0.5) * bin_mm
    peak = float(zs.max())
    apex = xs[int(np.argmax(zs))]
    flanks = []
    for sel in (xs < apex, xs > apex):
        keep = sel & (zs >= trim * peak) & (zs <= (1 - trim) * peak)
        if keep.sum() < 4:
            raise ValueError("too few surface bins on a flank to fit a line")
        slope = np.polyfit(xs[keep], zs[keep], 1)[0]
        flanks.append(math.degrees(math.atan(abs(slope))))
    base = xs[zs >= trim * peak]
    return {"repose_deg": float(np.mean(flanks)), "flanks_deg": flanks, "height_mm": peak,
            "radius_mm": float((base.max() - base.min()) / 2)}
