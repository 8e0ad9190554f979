"""An example user effect: load it with `--effect-module docs/my_effect.py`, then use `upward_air_flow` wherever
an effect name is accepted (compare --with-effect, diagnose --effects, fake-lab --effect, calibrate --with-effect).

An effect is a subclass of beans.effects.Effect with a name, parameters (unit, bounds, default, help), the one
parameter whose value 0 switches it off (``strength``), an explanation, a reference, and ``before_step(world)``,
which runs before every engine step. ``world.beans`` holds the bean bodies (body id, mass_kg, radius_m, ...),
``world.steel_bodies`` the steel parts, ``world.client`` the PyBullet client.
"""
from beans.effects import Effect, EffectParameter


class UpwardAirFlow(Effect):
    name = "upward_air_flow"
    summary = "a steady upward air flow (a cleaner's air stream) lifting the bean with a drag-like force"
    explanation = ("A seed in a cleaner's rising air stream feels an upward drag that grows with the relative "
                   "speed. Signature: lower apparent gravity in every test; drops rebound higher.")
    reference = "R. Clift, J. R. Grace, M. E. Weber (1978) Bubbles, Drops, and Particles."
    parameters = {
        "air_speed_m_s": EffectParameter("m/s", 0.0, 20.0, 5.0, "upward air speed (0: off)"),
        "cd": EffectParameter("dimensionless", 0.1, 1.2, 0.47, "drag coefficient"),
    }
    strength = "air_speed_m_s"
    adds_energy = True

    def before_step(self, world):
        import math
        c = world.client
        for bean in world.beans:
            vz = c.getBaseVelocity(bean.body)[0][2]
            relative = self.values["air_speed_m_s"] - vz
            area = math.pi * bean.equivalent_radius_m ** 2
            fz = 0.5 * 1.2 * self.values["cd"] * area * abs(relative) * relative
            pos = c.getBasePositionAndOrientation(bean.body)[0]
            c.applyExternalForce(bean.body, -1, [0.0, 0.0, fz], pos, c.WORLD_FRAME)
