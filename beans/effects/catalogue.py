"""The built-in catalogue: the physical effects the base contact model lacks, and two of reading (an offset and a scale),
each with its physics, its signature in the bench tests and a reference."""
from __future__ import annotations

import math

from beans.effects.base import (Effect, EffectParameter, _bean_contacts, _closest_steel_points, _steel_contact_forces,
                                _steel_within)


class VelocityDependentRestitution(Effect):
    name = "velocity_dependent_restitution"
    summary = "restitution falls with impact speed above v_ref: e(v) = e0 min(1, (v / v_ref)^-k)"
    explanation = (
        "Real seeds are not perfectly elastic: the harder they hit, the more of the impact goes into plastic "
        "deformation of the seed coat and cotyledons, so the coefficient of restitution falls as the impact "
        "speed rises (for elastic-plastic spheres e ~ v^-1/4). A constant-restitution model then overestimates "
        "rebounds from large heights and underestimates them from small ones. Signature in the bench tests: in the "
        "drop test the rebound ratio H2/H1 falls with drop height while the base model's stays flat; slide and "
        "roll tests barely change. Here the bean's restitution is scaled before each step by min(1, (v / v_ref)^-k) "
        "with v its current speed, which is the impact speed at the step of impact: below v_ref (the yield speed "
        "of the elastic-plastic picture) the base restitution applies unchanged.")
    reference = ("C. Thornton, Z. Ning (1998) A theoretical model for the stick/bounce behaviour of adhesive, "
                 "elastic-plastic spheres. Powder Technology 99, 154-162; Y. Kuwabara, K. Kono (1987) Jpn. J. Appl. "
                 "Phys. 26, 1230.")
    look_alikes = (
        "a constant offset in reading the rebound height (from the bean's top instead of its bottom adds about one "
        "bean thickness) also makes the rebound ratio fall with height relative to the model, and diagnose takes "
        "one for the other (docs/diagnosis-rates.md: without the offset candidate +8 mm was named this effect in 2 of 10 "
        "labs at 5 heights x 10 replicates, in most at 7 x 15); check how the rebound is read, or drop from 20 mm "
        "as well: with the candidate rebound_reading_offset (in the default set) and a 20 mm drop added after an "
        "`ambiguous` verdict, diagnose named this effect in 9 of 10 labs and the offset in 5 of 10, and took one "
        "for the other in 1 of 10 (7 heights x 15, 2026-12-22)")
    parameters = {
        "k": EffectParameter("dimensionless", 0.0, 0.6, 0.25, "exponent of the speed law (0: off; 1/4 elastic-plastic)"),
        "v_ref_m_s": EffectParameter("m/s", 0.1, 10.0, 1.0, "speed at which e equals the base restitution"),
    }
    strength = "k"

    def before_step(self, world):
        c = world.client
        k, v_ref = self.values["k"], self.values["v_ref_m_s"]
        applied = world.effect_state.setdefault(self.name, {})   # body -> the restitution last set on it
        for bean in world.beans:
            lin = c.getBaseVelocity(bean.body)[0]
            v = max(math.sqrt(lin[0] ** 2 + lin[1] ** 2 + lin[2] ** 2), 1e-3)
            scale = min(1.0, (v / v_ref) ** (-k))
            e = bean.restitution * scale
            if applied.get(bean.body) != e:   # a bean below v_ref keeps its e: no call (most of a heap at rest)
                c.changeDynamics(bean.body, -1, restitution=e)
                applied[bean.body] = e


def _resist_rolling(c, bean, beta: float) -> None:
    """The viscous rolling torque -beta m R^2 omega on one bean (both viscous rolling effects)."""
    wx, wy, wz = c.getBaseVelocity(bean.body)[1]
    k = -beta * bean.mass_kg * bean.radius_m ** 2  # floats, not 3-arrays: numpy's per-call cost is the step's
    c.applyExternalTorque(bean.body, -1, [k * wx, k * wy, k * wz], c.WORLD_FRAME)


class ViscousRollingResistance(Effect):
    name = "viscous_rolling_resistance"
    summary = "a resisting torque growing with angular speed: tau = -beta m R^2 omega (on top of Bullet's constant torque)"
    explanation = (
        "Bullet's rolling friction, like EDEM's type-A model, resists rolling with a constant torque mu_r R F_n. "
        "Real seeds also lose energy in proportion to how fast they roll: the soft seed coat deforms ahead of the "
        "contact and recovers behind it (hysteresis), and that loss grows with the rolling speed. Signature: in the "
        "roll test, the distance rolled grows less than in proportion to the release distance and the incline "
        "angle (fast rolls lose more), while a constant torque alone makes L grow linearly with S; the drop and "
        "slide tests are unaffected. Applied as an external torque while the bean touches steel.")
    reference = ("J. Ai, J.-F. Chen, J. M. Rotter, J. Y. Ooi (2011) Assessment of rolling resistance models in "
                 "discrete element simulations. Powder Technology 206, 269-282 (model C, viscous).")
    parameters = {
        "beta_1_s": EffectParameter("1/s", 0.0, 10.0, 1.0, "viscous rolling damping rate (0: off; 1/s shortens a 50 mm-release roll by about 40 %)"),
    }
    strength = "beta_1_s"

    def before_step(self, world):
        c = world.client
        beta = self.values["beta_1_s"]
        for bean in world.beans:
            if _steel_contact_forces(world, bean):
                _resist_rolling(c, bean, beta)


class AirDrag(Effect):
    name = "air_drag"
    summary = "quadratic air drag F = -1/2 rho_air Cd A |v| v"
    explanation = (
        "A seed falling or rolling through still air feels a drag force growing with the square of its speed. For "
        "a 7 mm bean (terminal speed about 15 m/s) it changes a 360 mm fall by about 1 % in speed: real, but "
        "usually below what a bench test resolves. Signature: the drop test's rebound ratio falls slightly with "
        "height (more time at speed), the roll distance shortens slightly; a large fitted Cd is a sign that some "
        "other loss is being absorbed. A is the frontal area of the bean's equivalent sphere.")
    reference = "R. Clift, J. R. Grace, M. E. Weber (1978) Bubbles, Drops, and Particles. Academic Press (sphere drag)."
    parameters = {
        "cd": EffectParameter("dimensionless", 0.0, 1.2, 0.47,
                              "drag coefficient (0: off; 0.47 a sphere, 1.2 about a flat plate broadside: the physical limit)"),
        "air_density_kg_m3": EffectParameter("kg/m^3", 0.5, 1.5, 1.2, "air density"),
    }
    strength = "cd"

    def before_step(self, world):
        c = world.client
        k = 0.5 * self.values["air_density_kg_m3"] * self.values["cd"]
        for bean in world.beans:
            vx, vy, vz = c.getBaseVelocity(bean.body)[0]
            f = -k * math.pi * bean.equivalent_radius_m ** 2 * math.sqrt(vx * vx + vy * vy + vz * vz)
            pos = c.getBasePositionAndOrientation(bean.body)[0]
            c.applyExternalForce(bean.body, -1, [f * vx, f * vy, f * vz], pos, c.WORLD_FRAME)


class Cohesion(Effect):
    name = "cohesion"
    summary = "an attractive force F = s m g towards the steel while within a small range of it"
    explanation = (
        "Moist or waxy seed coats stick: a liquid bridge or surface energy pulls the seed towards a surface it "
        "touches. Modelled as a constant attraction, a multiple s of the bean's weight, along the contact normal "
        "whenever the bean is within range_mm of steel, shared by its points within range. Signature: low drops rebound proportionally less (the "
        "attraction is a larger share of a small impact), the slide angle rises (extra normal load without extra "
        "weight along the slope), and rolls are shorter; the effect does not grow with speed.")
    reference = "K. L. Johnson, K. Kendall, A. D. Roberts (1971) Surface energy and the contact of elastic solids. Proc. R. Soc. A 324, 301-313."
    parameters = {
        "strength": EffectParameter("bean weights", 0.0, 5.0, 0.5, "attraction as a multiple of the bean's weight (0: off)"),
        "range_mm": EffectParameter("mm", 0.01, 2.0, 0.2, "distance within which the attraction acts"),
    }
    strength = "strength"
    adds_energy = True

    def before_step(self, world):
        c = world.client
        force = self.values["strength"] * world.gravity_m_s2
        reach = self.values["range_mm"] * 1e-3
        for bean in world.beans:
            for steel in _steel_within(world, bean, reach):
                points = _closest_steel_points(world, bean, steel, reach)
                if not points:
                    continue
                # Shared by every point within range (a compound's spheres each give one): adhesion acts over
                # the whole contact, and one point load on a many-contact slider pivots it before it slides.
                share = -force * bean.beans_mass_kg / len(points)  # a multiple of the beans' weight, not a carrier's
                for p in points:
                    nx, ny, nz = p[7]  # the normal from steel (B) to bean (A)
                    c.applyExternalForce(bean.body, -1, [share * nx, share * ny, share * nz], p[5], c.WORLD_FRAME)


class LoadDependentFriction(Effect):
    name = "load_dependent_friction"
    summary = "friction falls with contact load: mu(N) = mu0 (N / N_ref)^-n"
    explanation = (
        "For elastic asperity contacts the real contact area grows as N^(2/3), so the friction coefficient of a "
        "soft seed on steel falls with the normal load per contact (mu ~ N^(-1/3) for Hertzian contacts). A "
        "constant-mu model then misses how a heavier sliding plate slips earlier. Signature: the slide angle "
        "depends on the load per bean (a weight laid on the slide test's carrier: `added_load_g`); the drop and "
        "roll tests, at a fixed bean weight, barely change. The bean's friction coefficient is rescaled before "
        "each step from the normal force of its contacts in the previous step.")
    reference = "J. F. Archard (1957) Elastic deformation and the laws of friction. Proc. R. Soc. A 243, 190-205."
    parameters = {
        "n": EffectParameter("dimensionless", 0.0, 0.5, 0.1, "exponent of the load law (0: off; 1/3 Hertzian)"),
        "n_ref_mN": EffectParameter("mN", 0.01, 100.0, 2.0, "load per contact at which mu equals the base value"),
    }
    strength = "n"

    def before_step(self, world):
        c = world.client
        n, n_ref = self.values["n"], self.values["n_ref_mN"] * 1e-3
        for bean in world.beans:
            loads = [f for _, f in _steel_contact_forces(world, bean) if f > 0]
            if not loads:
                continue
            load = sum(loads) / len(loads)
            c.changeDynamics(bean.body, -1, lateralFriction=bean.friction * (load / n_ref) ** (-n))


class CohesionBetweenBeans(Cohesion):
    name = "cohesion_between_beans"
    # Opt-in until its rates are measured (docs/diagnosis-rates.md; Effect.default_candidate).
    default_candidate = False
    summary = "an attractive force F = s m g between beans within a small range of each other (liquid bridges)"
    explanation = (
        "Moist seeds stick to each other as well as to steel: a liquid bridge or a waxy film between two seed coats "
        "pulls them together. Modelled as ``cohesion`` is on steel, a multiple s of the bean's weight along the "
        "contact normal whenever it is within range_mm of another bean (a poured one, a sled's glued one or a bed's), "
        "shared by its points within range; each bean of a pair is pulled by its own share. It acts only where beans "
        "touch beans: drops, slides and rolls on steel are unchanged to the last bit. Signature: the heap stands "
        "steeper and the silo flows slower (it can arch), the bed drop rebounds less, the sled starts later on the "
        "bed; the bean-steel tests do not move. Points within range are the engine's contact points, kept up to its "
        "contact-breaking gap (the silo's 0.3 mm): a range beyond that acts only as far.")
    reference = ("C. D. Willett, M. J. Adams, S. A. Johnson, J. P. K. Seville (2000) Capillary bridges between two "
                 "spherical bodies. Langmuir 16, 9396-9405.")
    look_alikes = ("cohesion (to steel) on a rig where beans touch steel too (a silo's walls); a higher bean-bean "
                   "static or rolling friction on a heap (it stands steeper either way); tell them apart on the bed "
                   "tests, where only this acts")
    # Strength up to 2 bean weights, not cohesion's 5: a water bridge between two bean coats pulls ~2 pi R gamma ~
    # 1.4 mN (R ~ 3 mm, gamma 0.072 N/m), about 0.6 of the 0.23 g bean's weight, so 2 is ~3 full bridges at once
    # (wetter beans clump: no longer a free-flowing seed's calibration). On the bed set
    # (bench/bench_diagnose_bean.py) a 0-5 grid put its emulator points at 2.2 and 5, where the sled never slid and
    # the roll stopped (137 of 396 runs failed), and its detection limit (1.3) was the grid's, not the data's.
    parameters = {**Cohesion.parameters, "strength": EffectParameter(
        "bean weights", 0.0, 2.0, 0.5, "attraction as a multiple of the bean's weight (0: off)")}
    # strength and adds_energy: cohesion's (the same attraction, between beans)

    def before_step(self, world):
        c = world.client
        force = self.values["strength"] * world.gravity_m_s2
        reach = self.values["range_mm"] * 1e-3
        contacts = _bean_contacts(world)
        for bean in world.beans:
            points = [q for q in contacts.get(bean.body, ()) if q[2] <= reach]
            if not points:
                continue
            share = force * bean.beans_mass_kg / len(points)
            for position, (nx, ny, nz), _ in points:   # the normal points from the bean to the other
                c.applyExternalForce(bean.body, -1, [share * nx, share * ny, share * nz], position, c.WORLD_FRAME)


class ViscousRollingBetweenBeans(ViscousRollingResistance):
    name = "viscous_rolling_between_beans"
    default_candidate = False   # opt-in until its rates are measured
    summary = ("a resisting torque tau = -beta m R^2 omega while a bean touches another bean (seed-coat hysteresis "
               "between beans)")
    explanation = (
        "viscous_rolling_resistance where the bean rolls on beans instead of steel: the two seed coats deform and "
        "recover at their contact, and the loss grows with the rolling speed. Applied as an external torque while "
        "the bean touches a poured, glued or bed bean; drops, slides and rolls on steel are unchanged to the last "
        "bit. Signature: the bed roll is slower and its energy-balance coefficient grows with the incline; heaps "
        "stand steeper; the bean-steel roll does not move.")
    look_alikes = "a higher bean-bean rolling friction (a constant torque), except in how the bed roll's time grows"

    def before_step(self, world):
        c = world.client
        beta = self.values["beta_1_s"]
        contacts = _bean_contacts(world)
        for bean in world.beans:
            if bean.body in contacts:
                _resist_rolling(c, bean, beta)


class _ReboundReading(Effect):
    """A way of reading the drop test's rebound (a measurement effect): nothing happens to the bean; the read
    rebound is ``read(true rebound)`` and eq. (7)'s restitution is recomputed from it."""

    kind = "measurement"

    def before_step(self, world):
        pass  # nothing happens to the bean

    @classmethod
    def rebound_line(cls, strength):  # pragma: no cover - every reading effect overrides it
        """(slope, intercept) of the read rebound against the true one at ``strength``."""
        raise NotImplementedError

    @classmethod
    def affine_reading(cls, observable, strength):
        # restitution_eq7 is derived from the rebound (reads() recomputes it), never measured: only the rebound
        # is read, and it is read along a line.
        return cls.rebound_line(strength) if observable == "rebound_mm" else None

    def read(self, rebound_mm: float) -> float:
        slope, intercept = self.rebound_line(self.values[self.strength])
        return slope * rebound_mm + intercept

    def reads(self, rig, values):
        if "rebound_mm" not in values:
            return values
        out = dict(values)
        out["rebound_mm"] = self.read(values["rebound_mm"])
        if "restitution_eq7" in values and values["restitution_eq7"] > 0:
            height = values["rebound_mm"] / values["restitution_eq7"] ** 2  # H1 back from eq. (7): e = sqrt(H2/H1)
            out["restitution_eq7"] = math.sqrt(out["rebound_mm"] / height)
        return out


class ReboundReadingOffset(_ReboundReading):
    name = "rebound_reading_offset"
    # In the default set since its rates were measured with the default bean (docs/diagnosis-rates.md, 10 labs a case): on
    # 120-700 mm drops it turns a confident wrong naming of an offset (2/10 at 5 x 10, 7/10 at 7 x 15) into
    # `ambiguous` with the 20 mm drop recommended, after which each is named (restitution 10/10, offset 7/10).
    # Its emulators are the base model's read along its line (affine_reading; mean_emulator.ReadingEmulator): no
    # runs of its own (a 2-D GP of the reading cost 174 runs of 3373 on a 7 x 15 drop set and was unsure by up to
    # 0.8 in log rebound where the rebound is small, which pulled its fits there).
    summary = "every rebound read offset_mm too high: H2 + offset (e.g. the bean's top read instead of its bottom)"
    explanation = (
        "Not physics: a way of reading the drop test's video. Reading the rebound at the bean's top (or its centre) "
        "instead of its lowest point adds about a bean thickness (or half of one) to every rebound, the same at "
        "every height; so the rebound ratio H2/H1 falls with the drop height where the model's stays flat, the "
        "signature of speed-dependent restitution. Ranked beside the physical effects, it lets diagnose say when "
        "the two cannot be told apart. Signature: a constant excess in mm at every height (largest relative to "
        "low drops); slide, roll and heap tests unchanged.")
    reference = "A measurement model, not a publication: check how the bench's rebound is read."
    look_alikes = ("velocity_dependent_restitution (a falling rebound ratio with height); a 20 mm drop separates them "
                   "(50 mm did not, docs/diagnosis-rates.md)")
    parameters = {
        "offset_mm": EffectParameter("mm", 0.0, 30.0, 5.4, "added to every rebound read (0: off; one thickness 5.4)"),
    }
    strength = "offset_mm"

    @classmethod
    def rebound_line(cls, strength):
        return 1.0, strength  # strength: offset_mm


class ReboundReadingScale(_ReboundReading):
    name = "rebound_reading_scale"
    # Opt-in, by measurement: on drops alone it is the restitution by another name (tests/test_diagnose.py: a
    # hidden 10 % scale on one-sphere drops is recalibrated into the restitution and named nothing), so it can
    # never explain a drop set; in the default set it would only widen every other candidate's threshold.
    default_candidate = False
    summary = "every rebound read scale_pct per cent too high: H2 (1 + scale/100) (a video's mm per pixel off)"
    explanation = (
        "Not physics: a way of reading the drop test's video. A rebound read against a scale that is off (the "
        "ruler in a different plane from the bean, a lens's distortion) is off by the same factor at every height. "
        "For a bean whose rebound is close to e^2 H, that is exactly a change of restitution: recalibrating the "
        "restitution absorbs it, and no set of drops can tell the two apart. It shows only where the restitution "
        "is pinned by something the scale does not touch (a rebound measured another way). Check the scale with a "
        "ruler in the bean's own plane; the calibrated bean-steel restitution carries the error otherwise.")
    reference = "A measurement model, not a publication: check the drop video's scale in the bean's plane."
    look_alikes = "a different bean-steel restitution (the same on every drop set)"
    parameters = {
        "scale_pct": EffectParameter("%", 0.0, 20.0, 5.0, "how much every rebound is read too high (0: off)"),
    }
    strength = "scale_pct"

    @classmethod
    def rebound_line(cls, strength):
        return 1.0 + strength / 100.0, 0.0  # strength: scale_pct


BUILTIN_EFFECTS = (VelocityDependentRestitution, ViscousRollingResistance, AirDrag, Cohesion, LoadDependentFriction,
                   CohesionBetweenBeans, ViscousRollingBetweenBeans,
                   ReboundReadingOffset, ReboundReadingScale)
