"""Materials and contact pairs: what the paper's EDEM model takes as input."""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

from beans._validate import in_range, non_negative, positive


@dataclass(frozen=True)
class Material:
    """An intrinsic material (Table 1 of the paper). Recorded for reports: PyBullet's rigid contacts do not
    use the moduli, which is one reason its coefficients must be calibrated rather than copied from EDEM."""

    name: str
    density_kg_m3: float
    poisson_ratio: float
    shear_modulus_mpa: float

    def __post_init__(self):
        positive(f"Material({self.name})", "density_kg_m3", self.density_kg_m3)
        in_range(f"Material({self.name})", "poisson_ratio", self.poisson_ratio, -1.0, 0.5, lo_open=True, hi_open=True)
        positive(f"Material({self.name})", "shear_modulus_mpa", self.shear_modulus_mpa)

    @property
    def elastic_modulus_mpa(self) -> float:
        return 2.0 * self.shear_modulus_mpa * (1.0 + self.poisson_ratio)


@dataclass(frozen=True)
class ContactPair:
    """Contact coefficients of one pair of materials.

    restitution : (0, 1], ratio of normal separation to approach speed.
    static_friction : >= 0, Coulomb coefficient.
    rolling_friction : >= 0, dimensionless as in EDEM's constant-torque model: torque = mu_r * R * F_n.
    """

    restitution: float
    static_friction: float
    rolling_friction: float

    def __post_init__(self):
        in_range("ContactPair", "restitution", self.restitution, 0.0, 1.0, lo_open=True)
        non_negative("ContactPair", "static_friction", self.static_friction)
        non_negative("ContactPair", "rolling_friction", self.rolling_friction)


PAIR_NAMES = ("bean_bean", "bean_steel")
PAIR_FIELDS = tuple(f.name for f in fields(ContactPair))


@dataclass(frozen=True)
class ContactParams:
    """The unknowns of a calibration: one ContactPair per pair of materials, addressed by dotted keys
    such as ``bean_steel.restitution``."""

    bean_bean: ContactPair
    bean_steel: ContactPair

    @staticmethod
    def keys() -> tuple[str, ...]:
        return tuple(f"{p}.{f}" for p in PAIR_NAMES for f in PAIR_FIELDS)

    def get(self, key: str) -> float:
        pair, name = _split(key)
        return getattr(getattr(self, pair), name)

    def with_values(self, values: dict[str, float]) -> "ContactParams":
        """A copy with some dotted keys changed; unknown keys and out-of-range values raise ValueError."""
        pairs = {p: getattr(self, p) for p in PAIR_NAMES}
        changes: dict[str, dict[str, float]] = {}
        for key, value in values.items():
            pair, name = _split(key)
            changes.setdefault(pair, {})[name] = float(value)
        for pair, ch in changes.items():
            try:
                pairs[pair] = replace(pairs[pair], **ch)
            except ValueError as exc:
                raise ValueError(str(exc).replace("ContactPair.", f"{pair}.")) from None
        return ContactParams(**pairs)

    def as_dict(self) -> dict[str, float]:
        return {k: self.get(k) for k in self.keys()}


def _split(key: str) -> tuple[str, str]:
    pair, _, name = key.partition(".")
    if pair not in PAIR_NAMES or name not in PAIR_FIELDS:
        raise ValueError(f"unknown parameter {key!r}; allowed: {', '.join(ContactParams.keys())}")
    return pair, name
