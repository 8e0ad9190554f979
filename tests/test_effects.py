"""Effects: zero strength is the base model, bounds are enforced, users can add their own."""
import json
import textwrap

import pytest

from beans import BeanSpec, ContactPair, ContactParams
from beans.effects import REGISTRY
from calibration.cli import main
from rigs import DropRig, RollRig, SlideRig

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
BASE = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.6, 0.45, 0.05))


@pytest.mark.parametrize("name", REGISTRY.names())
def test_zero_strength_is_identical_to_the_base_model(name):
    cls = REGISTRY.get(name)
    off = BASE.with_values({f"effects.{name}.{cls.strength}": 0.0})
    on = BASE.with_values({f"effects.{name}.{cls.strength}": cls.parameters[cls.strength].high})
    for rig in (DropRig(bean=SPHERE, drop_height_mm=100.0), RollRig(bean=SPHERE, release_mm=20.0)):
        assert rig.run(off, seed=1).values == rig.run(BASE, seed=1).values
        assert rig.run(on, seed=1).ok


def test_the_effects_fast_contact_queries_find_what_a_query_per_part_finds(monkeypatch):
    """Effects ask the engine for the steel parts' contacts once a step (one query a part, shared by every bean) and
    skip the closest-point query for a part whose bounding box is out of reach: at every step of a 12-sphere roll
    (two parts, the incline and the plane, the bean on both at the foot) each bean's steel contacts (part, normal
    force), in the same order, and every part with a point within the largest cohesion range (2 mm) are those the
    per-part queries give, and the skip happened; on a slide too, whose plate's collision shape is a hinged link,
    not the part's base (its base box is empty)."""
    import rigs.world as world_module
    from beans.effects.base import _steel_contact_forces, _steel_within
    reach = REGISTRY.get("cohesion").parameters["range_mm"].high * 1e-3
    seen = {"steps": 0, "skipped": 0, "both": 0}
    step = world_module.World.step

    def checked_step(world):
        c = world.client
        for bean in world.beans:
            per_part = [p for s in world.steel_bodies for p in c.getContactPoints(bean.body, s)]
            assert _steel_contact_forces(world, bean) == [(p[2], p[9]) for p in per_part]
            near = _steel_within(world, bean, reach)
            within = [s for s in world.steel_bodies if c.getClosestPoints(bean.body, s, reach)]
            assert set(within) <= set(near)
            seen["skipped"] += len(world.steel_bodies) - len(near)
            seen["both"] += len({p[2] for p in per_part}) == 2
        seen["steps"] += 1
        step(world)

    monkeypatch.setattr(world_module.World, "step", checked_step)
    sticky = BASE.with_values({"effects.cohesion.strength": 0.5})
    assert RollRig(release_mm=25.0).run(sticky, seed=2).ok
    assert seen["steps"] > 1000 and seen["skipped"] > seen["steps"] / 2 and seen["both"] > 0
    seen.update(steps=0, skipped=0)
    assert SlideRig(start_angle_deg=20.0).run(sticky, seed=2).ok
    assert seen["steps"] > 100 and seen["skipped"] == 0


def test_effects_change_what_their_signature_says():
    vdr = BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    low, high = (DropRig(bean=SPHERE, drop_height_mm=h) for h in (100.0, 700.0))
    # Base: the rebound ratio is flat (e^2); with e ~ v^-k it falls by (7)^-k = 0.61 between 100 and 700 mm.
    ratio = lambda rig, p: rig.run(p, seed=0).values["rebound_mm"] / rig.drop_height_mm
    assert ratio(high, BASE) / ratio(low, BASE) == pytest.approx(1.0, abs=0.01)
    assert ratio(high, vdr) / ratio(low, vdr) == pytest.approx(7 ** -0.25, rel=0.05)
    visc = BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0})
    roll = RollRig(bean=SPHERE, time_step_s=2.5e-4)
    assert roll.run(visc, seed=0).values["roll_distance_mm"] < 0.8 * roll.run(BASE, seed=0).values["roll_distance_mm"]
    sticky = BASE.with_values({"effects.cohesion.strength": 1.0})
    slide = SlideRig(bean=SPHERE, start_angle_deg=20.0)
    assert slide.run(sticky, seed=0).values["slide_angle_deg"] > slide.run(BASE, seed=0).values["slide_angle_deg"] + 2


def test_a_weight_on_the_slide_carrier_moves_the_angle_as_each_law_says():
    """The slide rig's added_load_g (a weight laid on the carrier, the bench's way to vary the load per bean),
    six glued 12-sphere beans, mu 0.452, from 5 deg at 2 deg/s. Coulomb: the angle does not move with the load
    (within 0.1 deg: measured 0.002). Cohesion s (a multiple of the glued beans' weight m_b g, pulling the beans
    to the plate): the normal load is M g cos(a) + s m_b g, so tan(a) = mu (1 + s m_b / (M cos a)), M the slider
    with its load; within 0.3 deg (measured 0.05; before the attraction was shared over the contact points, one
    point load pivoted the slider 3 deg early). Load-dependent friction mu0 (N / N_ref)^-n: between two loads
    tan(a1) / tan(a0) = (M1 cos a1 / (M0 cos a0))^-n, whatever the number of contacts that carry the load;
    within 2 % (measured 0.5-0.9 %)."""
    import math
    from scipy.optimize import brentq
    from beans import build_bean_model
    steel = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.445, 0.452, 0.0))
    rigs = {load: SlideRig(start_angle_deg=5.0, tilt_rate_deg_s=2.0, added_load_g=load) for load in (0.0, 20.0, 100.0)}
    rig0 = rigs[0.0]
    model = build_bean_model(rig0.bean)
    m_b = rig0.n_beans * model.mass_kg
    cols = math.ceil(math.sqrt(rig0.n_beans))
    rows = math.ceil(rig0.n_beans / cols)
    half = [rows * (model.spec.width_mm * 1e-3 + 0.003) / 2, cols * (model.spec.length_mm * 1e-3 + 0.003) / 2, 0.001]
    mass = {load: m_b + rig._carrier_mass_kg(half) for load, rig in rigs.items()}

    def angle(load, p):
        obs = rigs[load].run(p, seed=0)
        assert obs.ok, obs.reason
        return math.radians(obs.values["slide_angle_deg"])
    coulomb = [angle(load, steel) for load in rigs]
    assert max(coulomb) - min(coulomb) < math.radians(0.1)
    sticky = steel.with_values({"effects.cohesion.strength": 1.0})
    for load in (0.0, 20.0):
        predicted = brentq(lambda a: math.tan(a) - 0.452 * (1 + m_b / (mass[load] * math.cos(a))), 0.01, 1.5)
        assert math.degrees(angle(load, sticky)) == pytest.approx(math.degrees(predicted), abs=0.3)
    n = 0.2
    ldf = steel.with_values({"effects.load_dependent_friction.n": n})
    a = {load: angle(load, ldf) for load in rigs}
    for load in (20.0, 100.0):
        expected = (mass[load] * math.cos(a[load]) / (mass[0.0] * math.cos(a[0.0]))) ** -n
        assert math.tan(a[load]) / math.tan(a[0.0]) == pytest.approx(expected, rel=0.02)


def test_bounds_and_names_are_checked():
    with pytest.raises(ValueError, match=r"effects.air_drag.cd = 9.0: must lie in \[0.0, 1.2\]"):
        BASE.with_values({"effects.air_drag.cd": 9.0})
    with pytest.raises(ValueError, match="unknown effect 'magic'"):
        BASE.with_values({"effects.magic.k": 1.0})
    with pytest.raises(ValueError, match="no parameter 'q'"):
        BASE.with_values({"effects.air_drag.q": 1.0})


def test_catalogue_lists_parameters_with_units_and_bounds(capsys):
    assert main(["effects", "--json"]) == 0
    cat = {e["name"]: e for e in json.loads(capsys.readouterr().out)["effects"]}
    assert {"velocity_dependent_restitution", "viscous_rolling_resistance", "air_drag", "cohesion",
            "load_dependent_friction"} <= set(cat)
    for e in cat.values():
        assert e["explanation"] and e["reference"] and e["strength_parameter"] in e["parameters"]
        for p in e["parameters"].values():
            assert p["unit"] and p["low"] <= p["default"] <= p["high"] and p["key"].startswith("effects.")


def test_user_effect_module_works_everywhere(tmp_path, capsys):
    module = tmp_path / "my_effect.py"
    module.write_text(textwrap.dedent('''
        from beans.effects import Effect, EffectParameter

        class UpwardPush(Effect):
            """A constant upward force, as a multiple of the bean's weight."""
            name = "upward_push"
            summary = "a constant upward force"
            explanation = "For testing: it makes beans lighter."
            reference = "none"
            parameters = {"fraction": EffectParameter("bean weights", 0.0, 0.9, 0.5, "upward force")}
            strength = "fraction"
            adds_energy = True

            def before_step(self, world):
                c = world.client
                for bean in world.beans:
                    pos = c.getBasePositionAndOrientation(bean.body)[0]
                    f = self.values["fraction"] * bean.mass_kg * world.gravity_m_s2
                    c.applyExternalForce(bean.body, -1, [0, 0, f], pos, c.WORLD_FRAME)
    '''))
    conditions = tmp_path / "cond.csv"
    conditions.write_text("rig,drop_height_mm\ndrop,100\n")
    params = tmp_path / "params.json"
    params.write_text(json.dumps({"bean_steel.restitution": 0.6, "bean_steel.static_friction": 0.0,
                                  "bean_steel.rolling_friction": 0.0}))
    sphere = ["--set", "bean.length_mm=6", "--set", "bean.width_mm=6", "--set", "bean.thickness_mm=6",
              "--set", "bean.n_spheres=1", "--cache", str(tmp_path / "cache"), "--no-progress", "--jobs", "2"]
    out = tmp_path / "meas.csv"
    assert main(["fake-lab", "--params", str(params), "--effect", "upward_push:fraction=0.5", "--conditions",
                 str(conditions), "--repeats", "2", "--noise", "rebound_mm=0", "--out", str(out),
                 "--effect-module", str(module), *sphere]) == 0
    capsys.readouterr()
    rows = out.read_text().splitlines()
    assert "upward_push" not in out.read_text()
    # The lab ran the user's effect in worker processes; the same effect run in this process (the lab's first
    # seed is 100000) must give the same number (the CSV keeps 4 decimals; zero noise was asked for).
    value = float(rows[1].split(",")[2])
    REGISTRY.load_module(module)
    direct = DropRig(bean=SPHERE, drop_height_mm=100.0).run(
        ContactParams(ContactPair(0.39, 0.53, 0.092), ContactPair(0.6, 0.0, 0.0)).with_values(
            {"effects.upward_push.fraction": 0.5}), seed=100_000).values["rebound_mm"]
    assert value == pytest.approx(direct, abs=1e-4)
    assert main(["effects", "--effect-module", str(tmp_path / "missing.py")]) == 2
