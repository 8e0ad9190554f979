"""The tilting test on a bed of beans (``bed_slide``): the bean-bean static friction's bench test, the paper's
inclined-plate rig (rigs/slide.py) with a bed of glued beans for the measuring plate and a sled of glued beans for
the slider."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from beans._validate import in_range
from rigs.bed import BED_PATTERNS, bed_layout, bed_top_m
from rigs.slide import SlideRig

SLED_LAYOUTS = ("grid", "line", "abreast")
SLED_AXES = ("across", "along")


@dataclass(frozen=True)
class BedSlideRig(SlideRig):
    """The tilting test on a bed of beans: a sled of ``n_beans`` beans glued under a carrier, on a bed of beans
    glued flat to the measuring plate (rigs/bed.py), both the paper's 12-sphere clumps; the plate tilts at
    ``tilt_rate_deg_s`` until the sled slides. The bean-bean static friction's bench test (the paper has none).

    Both the bed and the sled are links fixed to their multibody (the plate's, the sled's carrier), so each
    glued bean keeps its whole clump (a compound body keeps at most 16 spheres). The seed sets the bed (each
    bean's end and turn) and where on it the sled stands (an offset of up to one bed bean), as two bench runs
    differ. The onset reads as on steel; on a bed it includes the sled riding over the bed's bumps."""

    name: ClassVar[str] = "bed_slide"
    bean_bean_contacts: ClassVar[bool] = True
    # 1-3 of 30 sleds catch in a deep seat and start 10-20 deg late (virtual lab 1's waves, docs/waves.md "Catching
    # runs"); the steel slide (SlideRig) has no seats and keeps the plain mean.
    trimmed_observables: ClassVar[frozenset[str]] = frozenset({"slide_angle_deg"})
    settle_s: ClassVar[float] = 0.5  # placed on the bumps' tops, the sled rocks into its seat first
    # Sliding on, a sled rides over the bed beans' ends (up to ~2.5 mm, seen with a 5 mm confirmation): on a bed
    # it has tipped or jumped only once it has risen most of a bean's thickness (5.4 mm).
    max_lift_m: ClassVar[float] = 0.004
    # The defaults are the sled that scatters least for its response among the designs measured on 2026-12-24
    # (bench/bench_bean_bean_tests.py, docs/bean-bean-information.md): three beans glued end to end along the slope,
    # the slide confirmed over 5 mm, tilted at 10 deg/s: onset sd 2.9 deg and +14 deg across static friction's box
    # (the 12-bean grid: 5.4 deg and +10 deg, at ~10x the CPU a run). Before 2026-12-24: 4 beans in a grid, across,
    # confirmed over 1 mm, 1 deg/s.
    n_beans: int = field(default=3, metadata={"help": "beans glued under the sled, integer 1-25"})
    tilt_rate_deg_s: float = field(default=10.0, metadata={
        "help": "tilting speed of the plate, deg/s (on a bed the onset's scatter is the same at 2 and 10)"})
    confirm_mm: float = field(default=5.0, metadata={
        "help": "displacement that confirms sliding, mm (on a bed a sled hops 1-2 mm from seat to seat and stops: "
                "5 mm is a slide; the onset then scatters 2.9 deg, against 4.2 over 1 mm)"})
    max_angle_deg: float = field(default=75.0, metadata={
        "help": "tilt at which a sled that has not slid is a failed run, deg"})
    bed_size_mm: float = field(default=60.0, metadata={
        "help": "side of the square bed of glued beans under the sled, mm, 30-200"})
    sled_layout: str = field(default="line", metadata={
        "help": "how the sled's beans are glued: grid (rows and columns, as square as n_beans allows), line (one "
                "behind another down the slope) or abreast (side by side across the slope; with sled_axis = along, "
                "the three-kernel units of Kaliniewicz et al. 2018)"})
    bed_pattern: str = field(default="hand", metadata={
        "help": "how the bed's beans are glued: hand (each end-for-end at random, turned up to 5 deg) or aligned "
                "(all one way and straight, as in a jig)"})
    sled_axis: str = field(default="along", metadata={
        "help": "the sled beans' long axis: across the slope, or along it (parallel to the bed beans')"})

    def __post_init__(self):
        super().__post_init__()
        in_range("bed_slide", "bed_size_mm", self.bed_size_mm, 30.0, 200.0)
        if self.sled_layout not in SLED_LAYOUTS:
            raise ValueError(f"bed_slide.sled_layout = {self.sled_layout!r}: must be one of {', '.join(SLED_LAYOUTS)}")
        if self.bed_pattern not in BED_PATTERNS:
            raise ValueError(f"bed_slide.bed_pattern = {self.bed_pattern!r}: must be one of {', '.join(BED_PATTERNS)}")
        if self.sled_axis not in SLED_AXES:
            raise ValueError(f"bed_slide.sled_axis = {self.sled_axis!r}: must be one of {', '.join(SLED_AXES)}")
        if self.slider != "beans":
            raise ValueError(f"bed_slide.slider = {self.slider!r}: must be 'beans' (a sled of glued beans)")
        needed = self.sled_span_mm()
        if needed > self.bed_size_mm:
            raise ValueError(f"bed_slide: a sled of {self.n_beans} beans needs a bed of at least {needed:.0f} mm (its "
                             f"footprint and the seeded offset of up to one bed bean), got bed_size_mm = "
                             f"{self.bed_size_mm:g}: fewer beans or a larger bed")

    def sled_span_mm(self) -> float:
        """The bed side the sled needs: its footprint (the grid ``_create_slider`` glues, 3 mm between beans) plus
        the seeded offset of up to one bed bean either way (``_surface_links``), in both directions, mm."""
        rows, cols = self._sled_grid()
        length, width = self.bean.length_mm, self.bean.width_mm
        along, across = (width, length) if self.sled_axis == "across" else (length, width)
        return max(rows * (along + 3.0) + length + 1.0, cols * (across + 3.0) + width + 1.0)

    def _sled_grid(self) -> tuple[int, int]:
        """(rows along the slope, columns across it) of the sled's beans."""
        if self.sled_layout == "line":
            return self.n_beans, 1
        if self.sled_layout == "abreast":
            return 1, self.n_beans
        cols = math.ceil(math.sqrt(self.n_beans))
        return math.ceil(self.n_beans / cols), cols

    def _bean_shape(self, c, model):
        n = len(model.radii_m)
        return c.createCollisionShapeArray(shapeTypes=[c.GEOM_SPHERE] * n, radii=[float(r) for r in model.radii_m],
                                           collisionFramePositions=[list(map(float, x)) for x in model.centres_m])

    def _surface_links(self, c, model, coeffs, rng):
        shape = self._bean_shape(c, model)
        spec = model.spec
        # Where on the bed the sled stands: up to one bed bean either way, seeded.
        shift = np.array([(rng.random() - 0.5) * (spec.length_mm + 1.0), (rng.random() - 0.5) * (spec.width_mm + 1.0),
                          0.0]) * 1e-3
        links = [(shape, (pos + shift + np.array([0.2, 0.0, 0.0])).tolist(), q)
                 for pos, q in bed_layout(model, rng, self.bed_size_mm, pattern=self.bed_pattern)]
        return links, bed_top_m(model)

    def contact_spheres(self, model) -> list[int]:
        return list(range(len(model.radii_m)))  # every sphere of a glued bean may touch a bumpy bed

    def _create_slider(self, c, model, coeffs, position, orientation):
        """The sled: a carrier (the multibody's base, 2 mm aluminium, never in contact) with the beans glued
        under it as fixed links, lying flat with their long axis across or along the slope (``sled_axis``), in
        ``_sled_grid``'s rows and columns; returns (body, mass kg)."""
        n = self.n_beans
        rows, cols = self._sled_grid()
        length, width = model.spec.length_mm * 1e-3, model.spec.width_mm * 1e-3
        lowest = float((model.centres_m[:, 2] - model.radii_m).min())
        highest = float((model.centres_m[:, 2] + model.radii_m).max())
        if self.sled_axis == "across":
            across = c.getQuaternionFromEuler([0, 0, math.pi / 2])  # body x -> world y
            pitch_along, pitch_across = width + 0.003, length + 0.003
        else:
            across = (0.0, 0.0, 0.0, 1.0)
            pitch_along, pitch_across = length + 0.003, width + 0.003
        offsets = []
        for k in range(n):
            i, j = divmod(k, cols)
            offsets.append([(i - (rows - 1) / 2) * pitch_along, (j - (cols - 1) / 2) * pitch_across, -lowest])
        carrier_half = [rows * pitch_along / 2, cols * pitch_across / 2, 0.001]
        carrier_mass = self._carrier_mass_kg(carrier_half)
        shape = self._bean_shape(c, model)
        body = c.createMultiBody(
            baseMass=carrier_mass, baseCollisionShapeIndex=-1, basePosition=position, baseOrientation=orientation,
            baseInertialFramePosition=[0, 0, highest - lowest + carrier_half[2]],
            linkMasses=[float(model.mass_kg)] * n, linkCollisionShapeIndices=[shape] * n,
            linkVisualShapeIndices=[-1] * n, linkPositions=offsets, linkOrientations=[across] * n,
            linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=[0] * n, linkJointTypes=[c.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n)
        box_inertia = [carrier_mass / 3 * (carrier_half[1] ** 2 + carrier_half[2] ** 2),
                       carrier_mass / 3 * (carrier_half[0] ** 2 + carrier_half[2] ** 2),
                       carrier_mass / 3 * (carrier_half[0] ** 2 + carrier_half[1] ** 2)]
        c.changeDynamics(body, -1, localInertiaDiagonal=box_inertia, linearDamping=0.0, angularDamping=0.0,
                         activationState=c.ACTIVATION_STATE_DISABLE_SLEEPING)
        for link in range(n):
            c.changeDynamics(body, link, lateralFriction=coeffs.bean_friction, restitution=coeffs.bean_restitution,
                             rollingFriction=coeffs.bean_rolling_friction_m, spinningFriction=0.0,
                             localInertiaDiagonal=[float(v) for v in model.inertia_kg_m2])
        return body, n * model.mass_kg + carrier_mass
