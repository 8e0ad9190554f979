"""Effects that act between beans (issue 45 item 2): cohesion and viscous rolling resistance at bean-bean contacts,
on the default 12-sphere bean. Where no bean touches a bean (the drop, slide and roll on steel) they change nothing to
the last bit; where beans touch beans (a bed, a sled, a silo) they move what their physics says; the effects on
steel no longer take a bed's beans glued to a plate for steel; the screen finds each where it can act."""
import numpy as np
import pytest

from beans.effects import REGISTRY
from calibration import Condition, MeasurementSet
from calibration.diagnosis.plan import ModelSpec, make_plan
from calibration.diagnosis.screen import screen_model
from calibration.run.runner import Runner
from rigs import BedSlideRig, DropRig, RollRig, SlideRig
from rigs.bed_roll import BedRollRig
from tests.helpers import SILO_PARAMS

BETWEEN = ("cohesion_between_beans", "viscous_rolling_between_beans")


def _at(name, strength=None):
    cls = REGISTRY.get(name)
    value = cls.parameters[cls.strength].high if strength is None else strength
    return SILO_PARAMS.with_values({f"effects.{name}.{cls.strength}": value})


@pytest.mark.parametrize("name", BETWEEN)
def test_on_steel_alone_nothing_changes_to_the_last_bit(name):
    for rig in (DropRig(drop_height_mm=300.0), SlideRig(start_angle_deg=20.0), RollRig(release_mm=25.0)):
        assert rig.run(_at(name), seed=1).values == rig.run(SILO_PARAMS, seed=1).values, rig.name


def test_between_beans_the_bed_tests_move_as_the_physics_says():
    """At the default strengths, seeds 1, 2 and 6: cohesion between beans (half a bean's weight within 0.2 mm) holds
    the sled on the bed longer (measured +2.8 to +4.7 deg) and slows the roll over the bed's bumps (+1.7 to +7.5 %);
    viscous rolling between beans (beta 1 /s) slows the roll (+0.3 to +3.4 %). The bounds are a third of the least
    measured change: the runs are deterministic at a seed, but which bumps a roll meets moves with the effect."""
    roll, sled = BedRollRig(), BedSlideRig()
    for seed in (1, 2, 6):
        base_roll, base_sled = roll.run(SILO_PARAMS, seed=seed), sled.run(SILO_PARAMS, seed=seed)
        sticky = _at("cohesion_between_beans", 0.5)
        assert sled.run(sticky, seed=seed).values["slide_angle_deg"] > base_sled.values["slide_angle_deg"] + 0.9
        assert roll.run(sticky, seed=seed).values["roll_time_s"] > base_roll.values["roll_time_s"] * 1.005
        viscous = _at("viscous_rolling_between_beans", 1.0)
        assert roll.run(viscous, seed=seed).values["roll_time_s"] > base_roll.values["roll_time_s"] * 1.001


def test_cohesion_to_steel_does_not_take_a_plates_glued_bed_for_steel():
    """The sled touches only the bed's beans, glued to the plate as its links: cohesion to steel (at its strongest)
    leaves its onset exactly as it is; cohesion between beans moves it."""
    sled = BedSlideRig()
    base = sled.run(SILO_PARAMS, seed=6).values
    assert sled.run(_at("cohesion"), seed=6).values == base
    assert sled.run(_at("cohesion_between_beans", 0.5), seed=6).values != base


def test_every_bean_bean_contact_is_in_both_beans_lists_with_opposite_normals():
    import rigs.world as world_module
    from beans.effects.base import _bean_contacts
    from rigs.repose import ReposeRig
    seen = {"pairs": 0}
    step = world_module.World.step

    def checked(world):
        c = world.client
        contacts = _bean_contacts(world)
        for p in c.getContactPoints():
            if p[1] in world.bean_bodies and p[2] in world.bean_bodies:
                a = [q for q in contacts[p[1]] if q[0] == p[5]]
                b = [q for q in contacts[p[2]] if q[0] == p[6]]
                assert a and b and np.allclose(a[0][1], -np.asarray(b[0][1]))
                seen["pairs"] += 1
        step(world)

    world_module.World.step = checked
    try:
        assert ReposeRig(n_seeds=20, solver_iterations=10).run(_at("cohesion_between_beans", 0.5), seed=1).ok
    finally:
        world_module.World.step = step
    assert seen["pairs"] > 1000


def test_the_screen_finds_cohesion_between_beans_on_a_bed_drop_and_not_on_a_steel_drop(tmp_path):
    """diagnose's screen (three seeds at the base and at the strongest setting, paired): on 300-700 mm drops onto
    steel the effect's shift is exactly 0 (no bean touches a bean), on the same drops onto a 30 mm bed it is not."""
    heights = (300.0, 500.0, 700.0)
    spread = np.array([-1.0, 1.0] * 5)
    groups = {}
    for rig, extra in (("drop", ()), ("bed_drop", (("bed_size_mm", 30.0),))):
        for h in heights:
            groups[(Condition(rig, (("drop_height_mm", h),) + extra), "rebound_mm")] = 50.0 + 2.0 * spread
    plan = make_plan(MeasurementSet(groups, "drops"), SILO_PARAMS)
    screened = screen_model(plan, Runner(tmp_path, jobs=1, progress=False), ModelSpec.candidate("cohesion_between_beans"))
    assert screened["drop"].shift == 0.0 and not screened["drop"].acts
    assert screened["bed_drop"].shift > 0.0
