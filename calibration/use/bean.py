"""A calibrated bean for a user's own PyBullet world: the clump, its mass properties and every material's
per-body coefficients, solved from the calibration's per-pair values with the rigs' own rule.

Bullet keeps one coefficient set per body and combines two per contact (beans/coefficients.py): friction
mu_a mu_b, restitution e_a e_b, rolling friction r_a mu_b + r_b mu_a. A calibration gives per-pair values
(bean-bean, bean-steel); a machine has other materials too (a plastic seed plate, a rubber belt), each with its
own bean-material values. The bean's own coefficients follow from the bean-bean pair alone (mu_b = sqrt(mu_bb),
e_b = sqrt(e_bb), r_b = mu_r,bb R / (2 mu_b)), so every other material is solved against them exactly as the rigs
solve the steel: one call of ``solve_body_coefficients`` a material. A pair Bullet cannot represent is refused
with the reason (UnrepresentableContact), never approximated.

What the calibration does not give, Bullet makes up: two non-bean materials touching (steel on plastic) get the
products of their per-body values (``pair_values`` lists them); they matter only when machine parts touch.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

from beans import (BodyCoefficients, ContactPair, ContactParams, UnrepresentableContact, create_bean_body,
                   solve_body_coefficients)
from beans.coefficients import combined_friction, combined_restitution, combined_rolling_friction
from beans.model import BeanModel
from rigs.world import World, WorldSettings

MATERIAL_NAME = re.compile(r"[a-z][a-z0-9_]{0,31}$")


@dataclass(frozen=True)
class BodyValues:
    """One material's per-body PyBullet coefficients: friction and restitution dimensionless, rolling friction a
    length in metres (Bullet's r: torque bound = r x normal force)."""

    friction: float
    restitution: float
    rolling_friction_m: float

    def to_dict(self) -> dict:
        return {"lateralFriction": self.friction, "restitution": self.restitution,
                "rollingFriction_m": self.rolling_friction_m, "spinningFriction": 0.0}


def solve_materials(bean_bean: ContactPair, pairs: dict[str, ContactPair],
                    rolling_radius_m: float) -> tuple[BodyValues, dict[str, BodyValues]]:
    """(the bean's per-body values, {material: its per-body values}) reproducing every pair exactly.

    Raises UnrepresentableContact naming the material's pair (bean_plastic.rolling_friction ...) and why."""
    if not pairs:
        raise ValueError("materials: give at least one material besides the bean (the calibration's steel)")
    bean, out = None, {}
    for name, pair in pairs.items():
        try:
            # The rigs' solve with bean-bean contacts on, the material in the steel's place.
            c = solve_body_coefficients(ContactParams(bean_bean=bean_bean, bean_steel=pair), rolling_radius_m)
        except UnrepresentableContact as exc:
            raise UnrepresentableContact(str(exc).replace("bean_steel", f"bean_{name}")
                                        .replace("steel rolling", f"{name} rolling")) from None
        bean = BodyValues(c.bean_friction, c.bean_restitution, c.bean_rolling_friction_m)
        out[name] = BodyValues(c.steel_friction, c.steel_restitution, c.steel_rolling_friction_m)
    return bean, out


def bulk_world_settings() -> WorldSettings:
    """The engine settings the bean-bean values were calibrated at: the heap rig's defaults (rigs/repose.py). Many
    beans in a machine are a bulk like the heap; its time step, contact ERP and solver iterations go with the
    values (a coefficient calibrated at one time step is a different material at another)."""
    from rigs import RIGS
    r = RIGS["repose"]()
    return WorldSettings(time_step_s=r.time_step_s, contact_erp=r.contact_erp,
                         contact_breaking_threshold_m=r.contact_breaking_mm * 1e-3,
                         solver_iterations=r.solver_iterations, split_impulse=r.split_impulse,
                         solver_residual_threshold=r.solver_residual_threshold)


@dataclass(frozen=True)
class CalibratedBean:
    """The calibrated bean, ready for a user's world.

    model : the clump (beans.build_bean_model), SI units.
    bean_bean : the bean-bean pair.  pairs : {material: the bean-material pair}, the calibration's "steel" first.
    provenance : where the values come from (calibration.use.load: the file, its version and seeds, which values
        were calibrated and which assumed or declared).
    settings : the engine settings the values go with (``bulk_world_settings``).
    """

    model: BeanModel
    bean_bean: ContactPair
    pairs: dict
    provenance: dict = field(default_factory=dict)
    settings: WorldSettings = field(default_factory=bulk_world_settings)

    def __post_init__(self):
        for name in self.pairs:
            if not isinstance(name, str) or not MATERIAL_NAME.match(name) or name == "bean":
                raise ValueError(f"material name {name!r}: lower-case letters, digits and _ (start with a letter, at "
                                 "most 32), not 'bean'")
        bean, materials = solve_materials(self.bean_bean, dict(self.pairs), self.model.rolling_radius_m)
        object.__setattr__(self, "bean_values", bean)
        object.__setattr__(self, "material_values", materials)

    @property
    def materials(self) -> tuple[str, ...]:
        return tuple(self.pairs)

    def body_values(self, material: str) -> BodyValues:
        """The per-body values of ``material`` ("bean" for the bean)."""
        if material == "bean":
            return self.bean_values
        if material not in self.material_values:
            raise ValueError(f"material {material!r}: not declared; declared: bean, {', '.join(self.materials)}")
        return self.material_values[material]

    def world(self) -> World:
        """A headless PyBullet world (rigs.world.World, DIRECT mode) at ``settings``: ``with bean.world() as w:``."""
        return World(self.settings)

    def create(self, client, position_m, orientation_xyzw=(0.0, 0.0, 0.0, 1.0)) -> int:
        """One bean body (the rigs' body factory: the clump's own mass and principal inertia, no damping, no
        sleeping) at ``position_m`` (its centre of mass, m); returns its body id."""
        b, s = self.bean_values, next(iter(self.material_values.values()))
        coeffs = BodyCoefficients(b.friction, b.restitution, b.rolling_friction_m,
                                  s.friction, s.restitution, s.rolling_friction_m)
        return create_bean_body(client, self.model, coeffs, position_m=position_m, orientation_xyzw=orientation_xyzw)

    def apply_material(self, client, body: int, material: str, links=None) -> None:
        """Give a part of the user's machine the per-body values of ``material``, on its base and every link
        (or the link indices ``links``)."""
        v = self.body_values(material)
        for link in (links if links is not None else range(-1, client.getNumJoints(body))):
            client.changeDynamics(body, link, lateralFriction=v.friction, restitution=v.restitution,
                                  rollingFriction=v.rolling_friction_m, spinningFriction=0.0)

    def pair_values(self) -> dict[str, dict[str, float]]:
        """What Bullet will use for every pair of declared materials (bean first): friction, restitution and
        rolling friction both as Bullet's length (m) and as the dimensionless mu_r = r / R."""
        names = ["bean", *self.materials]
        out = {}
        for i, a in enumerate(names):
            for bname in names[i:]:
                va, vb = self.body_values(a), self.body_values(bname)
                r = combined_rolling_friction(va.rolling_friction_m, va.friction, vb.rolling_friction_m, vb.friction)
                out[f"{a}-{bname}"] = {"friction": combined_friction(va.friction, vb.friction),
                                       "restitution": combined_restitution(va.restitution, vb.restitution),
                                       "rolling_friction_m": r, "rolling_friction": r / self.model.rolling_radius_m}
        return out

    def to_dict(self) -> dict:
        """Everything a user keeps, SI units: the clump, mass properties, pairs, per-body values, settings,
        provenance."""
        m = self.model
        return {
            "bean": {"spec": m.spec.as_dict(), "mass_kg": m.mass_kg, "inertia_kg_m2": [float(v) for v in m.inertia_kg_m2],
                     "rolling_radius_m": m.rolling_radius_m,
                     "spheres_m": [{"x": float(c[0]), "y": float(c[1]), "z": float(c[2]), "r": float(r)}
                                   for c, r in zip(m.centres_m, m.radii_m)]},
            "pairs": {"bean_bean": vars(self.bean_bean).copy(),
                      **{f"bean_{k}": vars(v).copy() for k, v in self.pairs.items()}},
            "pybullet_per_body": {"bean": self.bean_values.to_dict(),
                                  **{k: v.to_dict() for k, v in self.material_values.items()}},
            "engine_settings": vars(self.settings).copy(),
            "provenance": self.provenance,
        }


def bean_volume_m3(model: BeanModel) -> float:
    """The clump's volume (overlaps counted once), m^3: what an exported template must reproduce. The model's
    density mass is density x that union volume (beans/model.py), so it is read back from there."""
    return model.mass_from_density_kg / model.spec.density_kg_m3


__all__ = ["BodyValues", "CalibratedBean", "bulk_world_settings", "bean_volume_m3", "solve_materials"]
