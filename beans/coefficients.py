"""Map per-pair contact coefficients onto PyBullet's per-body coefficients.

Bullet stores one coefficient set per body and combines two per contact (btManifoldResult.cpp):

    friction         f = f0 * f1                     clamped at 10
    restitution      e = e0 * e1
    rolling friction r = r0 * f1 + r1 * f0           clamped at 10

Each rule is checked by experiment in tests/test_coefficients.py. Bullet's rolling friction bounds the angular
impulse by r times the normal impulse, so r is a length (m); EDEM's dimensionless mu_r (torque = mu_r * R * F_n)
becomes r = mu_r * R with R the bean's rolling radius: the radius of the clump's cross-section at its centre of
mass, the lever arm of a bean rolling about its long axis as in the roll test (2.86 mm for the paper's bean,
whose W x T section is 6.07 x 5.39 mm). The same R is used for bean-bean contacts. Spinning friction stays 0:
EDEM's constant-torque model has no separate spinning term.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from beans.materials import ContactParams

BULLET_COMBINED_LIMIT = 10.0


def combined_friction(f0: float, f1: float) -> float:
    return min(f0 * f1, BULLET_COMBINED_LIMIT)


def combined_restitution(e0: float, e1: float) -> float:
    return e0 * e1


def combined_rolling_friction(r0: float, f0: float, r1: float, f1: float) -> float:
    return min(r0 * f1 + r1 * f0, BULLET_COMBINED_LIMIT)


@dataclass(frozen=True)
class BodyCoefficients:
    """Per-body PyBullet coefficients for the bean bodies and the steel parts.

    friction and restitution are dimensionless; rolling_friction_m is a length in metres.
    """

    bean_friction: float
    bean_restitution: float
    bean_rolling_friction_m: float
    steel_friction: float
    steel_restitution: float
    steel_rolling_friction_m: float

    def pair_values(self) -> dict[str, dict[str, float]]:
        """What Bullet will use for each contact pair (to check a solve)."""
        b = (self.bean_friction, self.bean_restitution, self.bean_rolling_friction_m)
        s = (self.steel_friction, self.steel_restitution, self.steel_rolling_friction_m)
        return {
            "bean_bean": {"friction": combined_friction(b[0], b[0]), "restitution": combined_restitution(b[1], b[1]),
                          "rolling_friction_m": combined_rolling_friction(b[2], b[0], b[2], b[0])},
            "bean_steel": {"friction": combined_friction(b[0], s[0]), "restitution": combined_restitution(b[1], s[1]),
                           "rolling_friction_m": combined_rolling_friction(b[2], b[0], s[2], s[0])},
        }


class UnrepresentableContact(ValueError):
    """The requested pair coefficients are valid, but no per-body values make Bullet's combination rules
    produce them all at once (a limit of the engine, not of the input). Rigs turn it into a failed run with
    this message, so a design point outside what PyBullet can represent is listed as such, not crashed on."""


def solve_body_coefficients(params: ContactParams, rolling_radius_m: float, *,
                            bean_bean_contacts: bool = True) -> BodyCoefficients:
    """Per-body coefficients that make Bullet's combined values equal the requested pair values exactly.

    Parameters
    ----------
    params : the requested pair coefficients (rolling friction dimensionless).
    rolling_radius_m : R in r = mu_r * R, metres.
    bean_bean_contacts : False for a world with a single bean (drop, slide, roll): then only the bean-steel
        pair has to be reproduced and the bean's own coefficients are free, which makes every request solvable.

    Raises
    ------
    UnrepresentableContact (a ValueError)
        When no per-body values reproduce every requested pair (for example bean-steel friction > 0 with
        bean-bean friction 0: f_b**2 = 0 forces f_b = 0 and then f_b * f_s = 0), naming the pair and why.
    """
    if not (math.isfinite(rolling_radius_m) and rolling_radius_m > 0):
        raise ValueError(f"rolling_radius_m = {rolling_radius_m!r}: must be a finite number > 0")
    bb, bs = params.bean_bean, params.bean_steel
    rho_bb = bb.rolling_friction * rolling_radius_m
    rho_bs = bs.rolling_friction * rolling_radius_m
    for name, pair in (("bean_bean", bb), ("bean_steel", bs)):
        if pair.static_friction > BULLET_COMBINED_LIMIT:
            raise UnrepresentableContact(f"{name}.static_friction = {pair.static_friction}: Bullet clamps friction at "
                             f"{BULLET_COMBINED_LIMIT}")

    if not bean_bean_contacts:
        # Free choice f_b = 1, e_b = 1, r_b = 0: the steel carries the pair's values.
        return BodyCoefficients(1.0, 1.0, 0.0, bs.static_friction, bs.restitution, rho_bs)

    f_b = math.sqrt(bb.static_friction)
    e_b = math.sqrt(bb.restitution)
    e_s = bs.restitution / e_b
    if f_b == 0.0:
        if bs.static_friction > 0:
            raise UnrepresentableContact(
                f"bean_steel.static_friction = {bs.static_friction} cannot be reproduced with "
                "bean_bean.static_friction = 0 (Bullet multiplies per-body frictions: f_b^2 = 0 forces "
                "f_b * f_s = 0); give bean_bean.static_friction > 0")
        if rho_bb > 0 or rho_bs > 0:
            raise UnrepresentableContact(
                "rolling friction > 0 cannot be reproduced with bean_bean.static_friction = 0 and "
                "bean_steel.static_friction = 0 (Bullet's combined rolling friction is r0*f1 + r1*f0)")
        return BodyCoefficients(0.0, e_b, 0.0, 0.0, e_s, 0.0)
    f_s = bs.static_friction / f_b
    r_b = rho_bb / (2.0 * f_b)
    r_s = (rho_bs - r_b * f_s) / f_b
    if r_s < -1e-15:
        raise UnrepresentableContact(
            f"bean_steel.rolling_friction = {bs.rolling_friction} is too small for bean_bean.rolling_friction = "
            f"{bb.rolling_friction} with these frictions: Bullet's r_b*f_s + r_s*f_b would need a negative steel "
            f"rolling friction; the smallest reproducible bean_steel.rolling_friction is "
            f"{r_b * f_s / rolling_radius_m:.4g}")
    return BodyCoefficients(f_b, e_b, r_b, f_s, e_s, max(r_s, 0.0))
