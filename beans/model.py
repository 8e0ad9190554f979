"""A bean ready to simulate: geometry + fitted clump + mass properties, in SI units for the engine."""
from __future__ import annotations

import functools
from dataclasses import asdict, dataclass, field

import numpy as np

from beans._validate import in_range
from beans.clump import ClumpFit, SphereClump, fit_clump, union_mass_properties
from beans.geometry import BeanDimensions, ellipsoid_mesh

MASS_SOURCES = ("density", "thousand_seed_weight")
DENSEST_SOLID_KG_M3 = 22590.0   # osmium: no bean, grain or seed is denser
HEAVIEST_SEEDS_G = 3e7          # a thousand of the heaviest seed there is (the coco de mer's, up to ~25 kg)
MAX_SPHERES = 16  # PyBullet's createCollisionShapeArray silently drops children beyond 16


@dataclass(frozen=True)
class BeanSpec:
    """Everything that defines the simulated bean. Defaults are the paper's (assets/paper.toml).

    mass_source : "density" (density x clump volume, the paper's EDEM input) or "thousand_seed_weight"
        (the weighed 0.2492 g a seed). For the mean-size ellipsoid they differ by 8.5 % (docs/paper-notes.md, erratum 8).
    """

    length_mm: float = field(default=9.76, metadata={"help": "bean length L, mm, 0.5-60"})
    width_mm: float = field(default=6.07, metadata={"help": "bean width W, mm, 0.5-60, <= L"})
    thickness_mm: float = field(default=5.39, metadata={"help": "bean thickness T, mm, 0.5-60, <= W, >= L/20"})
    n_spheres: int = field(default=12, metadata={"help": "spheres in the clump, integer 1-16"})
    density_kg_m3: float = field(default=1363.6, metadata={"help": "bean density, kg/m^3"})
    thousand_seed_weight_g: float = field(default=249.2, metadata={"help": "mass of 1000 seeds, g"})
    mass_source: str = field(default="density", metadata={
        "help": "which mass the model uses: density (density x clump volume) or thousand_seed_weight"})

    def __post_init__(self):
        BeanDimensions(self.length_mm, self.width_mm, self.thickness_mm)
        if not isinstance(self.n_spheres, int) or not 1 <= self.n_spheres <= MAX_SPHERES:
            raise ValueError(f"bean.n_spheres = {self.n_spheres!r}: must be an integer in [1, {MAX_SPHERES}] "
                             "(PyBullet's compound shapes keep at most 16 children)")
        in_range("bean", "density_kg_m3", self.density_kg_m3, 0.0, DENSEST_SOLID_KG_M3, lo_open=True)
        in_range("bean", "thousand_seed_weight_g", self.thousand_seed_weight_g, 0.0, HEAVIEST_SEEDS_G, lo_open=True)
        # The seed weight the model uses is a density too: one seed's mass over its ellipsoid's volume (issue 47:
        # 1e300 g had built). Unused (mass from density), only its absolute bound applies.
        ellipsoid_mm3 = self.dimensions.ellipsoid_volume_mm3
        if (self.mass_source == "thousand_seed_weight"
                and self.thousand_seed_weight_g / 1000 / ellipsoid_mm3 * 1e6 > DENSEST_SOLID_KG_M3):
            raise ValueError(f"bean.thousand_seed_weight_g = {self.thousand_seed_weight_g!r}: one seed of "
                             f"{self.length_mm:g} x {self.width_mm:g} x {self.thickness_mm:g} mm would be denser than "
                             f"any solid ({DENSEST_SOLID_KG_M3:g} kg/m^3, osmium); at most "
                             f"{DENSEST_SOLID_KG_M3 * ellipsoid_mm3 * 1e-3:.4g} g")
        if self.mass_source not in MASS_SOURCES:
            raise ValueError(f"bean.mass_source = {self.mass_source!r}: must be one of {', '.join(MASS_SOURCES)}")

    @property
    def dimensions(self) -> BeanDimensions:
        return BeanDimensions(self.length_mm, self.width_mm, self.thickness_mm)

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class BeanModel:
    """The simulated bean in SI units, body frame = principal frame (origin at the centre of mass).

    Attributes
    ----------
    centres_m : (N, 3) sphere centres, m.  radii_m : (N,) radii, m.
    mass_kg : the mass used.  inertia_kg_m2 : (3,) principal moments used, kg m^2.
    rolling_radius_m : R of the rolling-friction conversion (beans/coefficients.py).
    """

    spec: BeanSpec
    fit: ClumpFit
    centres_m: np.ndarray
    radii_m: np.ndarray
    mass_kg: float
    inertia_kg_m2: np.ndarray
    mass_from_density_kg: float
    mass_from_thousand_seed_weight_kg: float
    rolling_radius_m: float

    def mass_report(self) -> dict:
        return {
            "mass_from_density_g": round(self.mass_from_density_kg * 1e3, 5),
            "mass_from_thousand_seed_weight_g": round(self.mass_from_thousand_seed_weight_kg * 1e3, 5),
            # As docs/paper-notes.md erratum 8 puts it: the density mass relative to the weighed one.
            "density_vs_weighed_pct": round(100 * (self.mass_from_density_kg / self.mass_from_thousand_seed_weight_kg - 1), 2),
            "mass_used": self.spec.mass_source,
            "mass_used_g": round(self.mass_kg * 1e3, 5),
        }

    def lowest_point_offset(self, rotation: np.ndarray) -> float:
        """min over spheres of (rotated centre z - radius), m, for a (3, 3) body-to-world rotation."""
        z = self.centres_m @ rotation.T
        return float((z[:, 2] - self.radii_m).min())


# The clump fit is deterministic in the spec and takes about a second, so it is memoised per spec
# (a pure cache, not state: every process computes the same value).
@functools.lru_cache(maxsize=16)
def build_bean_model(spec: BeanSpec = BeanSpec()) -> BeanModel:
    """Fit the clump for ``spec`` and compute its mass properties (overlaps counted once)."""
    fit = fit_clump(ellipsoid_mesh(spec.dimensions), spec.n_spheres)
    return model_from_clump(spec, fit)


def model_from_clump(spec: BeanSpec, fit: ClumpFit) -> BeanModel:
    clump: SphereClump = fit.clump
    volume_mm3, _, inertia_mm5 = union_mass_properties(clump.centres, clump.radii)
    m_density = spec.density_kg_m3 * volume_mm3 * 1e-9
    m_tsw = spec.thousand_seed_weight_g * 1e-3 / 1000.0
    mass = m_density if spec.mass_source == "density" else m_tsw
    # Inertia per unit density (mm^5) scaled to the mass used; the clump is built in its principal frame,
    # so the diagonal is the principal moments.
    inertia = np.diag(inertia_mm5) * 1e-15 * (mass / (volume_mm3 * 1e-9))
    return BeanModel(
        spec=spec, fit=fit,
        centres_m=clump.centres * 1e-3, radii_m=clump.radii * 1e-3,
        mass_kg=mass, inertia_kg_m2=inertia,
        mass_from_density_kg=m_density, mass_from_thousand_seed_weight_kg=m_tsw,
        rolling_radius_m=fit.rolling_radius_mm * 1e-3,
    )
