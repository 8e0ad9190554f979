"""Materials and contact pairs: what the paper's EDEM model takes as input."""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

from beans._validate import in_range, positive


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


# Beyond any contact a bench could measure (issue 47: 1e300 had built a rig): seeds give static friction 0.2-1.0
# and rolling friction 0.01-0.2 (EDEM calibrations); 10 and 1 (a rolling torque arm of the whole radius) leave
# every sweep room and refuse only typing errors.
MAX_STATIC_FRICTION = 10.0
MAX_ROLLING_FRICTION = 1.0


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
        in_range("ContactPair", "static_friction", self.static_friction, 0.0, MAX_STATIC_FRICTION)
        in_range("ContactPair", "rolling_friction", self.rolling_friction, 0.0, MAX_ROLLING_FRICTION)


PAIR_NAMES = ("bean_bean", "bean_steel")
PAIR_FIELDS = tuple(f.name for f in fields(ContactPair))


@dataclass(frozen=True)
class ContactParams:
    """The unknowns of a calibration: one ContactPair per pair of materials, addressed by dotted keys
    such as ``bean_steel.restitution``."""

    bean_bean: ContactPair
    bean_steel: ContactPair
    # Optional physics effects: ((name, ((key, value), ...)), ...), sorted, so params stay hashable and
    # their dotted form (effects.NAME.KEY) is canonical. See beans/effects/.
    effects: tuple = ()

    @staticmethod
    def keys() -> tuple[str, ...]:
        """The six base keys (effect keys come on top: ``effects.NAME.KEY``)."""
        return tuple(f"{p}.{f}" for p in PAIR_NAMES for f in PAIR_FIELDS)

    def get(self, key: str) -> float:
        if key.startswith("effects."):
            _, name, param = key.split(".", 2)
            return self.effect_values()[name][param]
        pair, name = _split(key)
        return getattr(getattr(self, pair), name)

    def effect_values(self) -> dict[str, dict[str, float]]:
        return {name: dict(items) for name, items in self.effects}

    def with_values(self, values: dict[str, float]) -> "ContactParams":
        """A copy with some dotted keys changed; unknown keys and out-of-range values raise ValueError.

        ``effects.NAME.KEY`` adds the effect NAME (its other parameters at their defaults) or changes it.
        """
        from beans.effects import REGISTRY
        pairs = {p: getattr(self, p) for p in PAIR_NAMES}
        effects = self.effect_values()
        changes: dict[str, dict[str, float]] = {}
        for key, value in values.items():
            if key.startswith("effects."):
                parts = key.split(".")
                if len(parts) != 3:
                    raise ValueError(f"parameter {key!r}: effect keys look like effects.NAME.KEY")
                cls = REGISTRY.get(parts[1])
                current = effects.setdefault(parts[1], {k: p.default for k, p in cls.parameters.items()})
                if parts[2] not in cls.parameters:
                    raise ValueError(f"parameter {key!r}: effect {parts[1]} has no parameter {parts[2]!r}; "
                                     f"allowed: {', '.join(cls.parameters)}")
                current[parts[2]] = float(value)
                continue
            pair, name = _split(key)
            changes.setdefault(pair, {})[name] = float(value)
        for name, vals in effects.items():
            REGISTRY.get(name)(**vals)  # validates bounds, naming the key
        for pair, ch in changes.items():
            try:
                pairs[pair] = replace(pairs[pair], **ch)
            except ValueError as exc:
                raise ValueError(str(exc).replace("ContactPair.", f"{pair}.")) from None
        packed = tuple(sorted((name, tuple(sorted(vals.items()))) for name, vals in effects.items()))
        return ContactParams(**pairs, effects=packed)

    def without_effects(self) -> "ContactParams":
        return ContactParams(self.bean_bean, self.bean_steel)

    def as_dict(self) -> dict[str, float]:
        out = {k: self.get(k) for k in self.keys()}
        for name, items in self.effects:
            for key, value in items:
                out[f"effects.{name}.{key}"] = value
        return out

    @classmethod
    def from_dict(cls, values: dict[str, float]) -> "ContactParams":
        """Build from a complete set of dotted keys; a missing or unknown key raises ValueError."""
        missing = set(cls.keys()) - set(values)
        if missing:
            raise ValueError(f"missing parameters: {', '.join(sorted(missing))}")
        unknown = {k for k in values if k not in cls.keys() and not k.startswith("effects.")}
        if unknown:
            raise ValueError(f"unknown parameters: {', '.join(sorted(unknown))}; allowed: {', '.join(cls.keys())} "
                             "and effects.NAME.KEY")
        pairs = {}
        for pair in PAIR_NAMES:
            try:
                pairs[pair] = ContactPair(**{f: float(values[f"{pair}.{f}"]) for f in PAIR_FIELDS})
            except ValueError as exc:
                raise ValueError(str(exc).replace("ContactPair.", f"{pair}.")) from None
        return cls(**pairs).with_values({k: v for k, v in values.items() if k.startswith("effects.")})


def _split(key: str) -> tuple[str, str]:
    pair, _, name = key.partition(".")
    if pair not in PAIR_NAMES or name not in PAIR_FIELDS:
        raise ValueError(f"unknown parameter {key!r}; allowed: {', '.join(ContactParams.keys())}")
    return pair, name
