"""The bench-test registry (calibration/bench_tests): every rig has an entry, a rig without one is refused with a
message naming the file, an entry that contradicts its rig fails at import, and the consumers read it (changing an
entry changes what the virtual lab, diagnose's plan, recommend and the waves do, with no other file touched)."""
import dataclasses
from types import MappingProxyType

import numpy as np
import pytest

import calibration.bench_tests as bench_tests
from calibration import InputError
from calibration.bench_tests import BENCH_TESTS, BenchTest, Information, bench_test, default_lab_noise, waves_rigs
from calibration.data.measurements import Condition, MeasurementSet
from calibration.diagnosis.plan import make_plan
from calibration.diagnosis.recommend import candidate_conditions
from rigs import RIGS
from tests.helpers import BASE, SILO_PARAMS


def _with_entry(monkeypatch, rig: str, **changes):
    entries = dict(BENCH_TESTS)
    entries[rig] = dataclasses.replace(entries[rig], **changes)
    monkeypatch.setattr(bench_tests, "BENCH_TESTS", MappingProxyType(entries))


def test_every_rig_has_an_entry_and_every_entry_a_rig():
    assert set(BENCH_TESTS) == set(RIGS)


def test_a_rig_without_an_entry_is_refused_naming_the_file(monkeypatch):
    monkeypatch.setitem(RIGS, "bed_squash", RIGS["drop"])
    with pytest.raises(InputError, match=r"'bed_squash' has no bench-test entry.*calibration/bench_tests/entries.py"):
        bench_test("bed_squash")
    with pytest.raises(InputError, match="unknown rig 'nope'"):
        bench_test("nope")


@pytest.mark.parametrize("changes, needle", [
    ({"lab_noise": {}}, "lab_noise must cover exactly"),
    ({"diagnosed_parameter": None}, "diagnosed_parameter or a not_diagnosed reason"),
    ({"waves_runs_per_point": 4}, "waves runs per point on a rig without bean-bean contacts"),
    ({"information": {"rebound_mm": Information({}, "x")}}, "information without a CPU cost"),
])
def test_an_entry_that_contradicts_its_rig_is_an_error(changes, needle):
    with pytest.raises(ValueError, match=needle):
        dataclasses.replace(BENCH_TESTS["drop"], **changes).check()


def test_a_reading_shared_by_two_rigs_has_one_noise(monkeypatch):
    import calibration.bench_tests.entries as entries
    changed = dataclasses.replace(entries.BED_DROP, lab_noise={"rebound_mm": 0.3})
    with pytest.raises(ValueError, match="rebound_mm has lab noise 0.1 on one rig and 0.3 on bed_drop"):
        bench_tests._registry((entries.DROP, changed))


def test_whether_a_test_is_bean_bean_is_the_rigs_own_flag():
    assert {r for r, e in BENCH_TESTS.items() if e.bean_bean} == {r for r, c in RIGS.items() if c.bean_bean_contacts}
    assert set(waves_rigs()) <= {r for r, e in BENCH_TESTS.items() if e.bean_bean}


def _drops(heights=(100, 250, 400)):
    groups = {(Condition("drop", (("drop_height_mm", float(h)),)), "rebound_mm"): np.array([10.0, 11.0, 12.0])
              for h in heights}
    return MeasurementSet(groups, "constructed")


def test_diagnose_and_recommend_read_the_entry(monkeypatch):
    before = {dict(c.values)["drop_height_mm"] for c in candidate_conditions(_drops())}
    assert before == {20.0, 1000.0}
    _with_entry(monkeypatch, "drop", condition_spans={"drop_height_mm": (60.0, 900.0)})
    assert {dict(c.values)["drop_height_mm"] for c in candidate_conditions(_drops())} == {60.0, 900.0}
    assert make_plan(_drops(), BASE).base_keys == ["bean_steel.restitution"]
    _with_entry(monkeypatch, "drop", diagnosed_parameter=None, not_diagnosed="a reason given in the entry")
    with pytest.raises(InputError, match=r"drop: a reason given in the entry"):
        make_plan(_drops(), BASE)


def test_the_lab_and_the_waves_read_the_entry(monkeypatch):
    assert default_lab_noise()["rebound_mm"] == BENCH_TESTS["drop"].lab_noise["rebound_mm"]
    _with_entry(monkeypatch, "bed_slide", waves_runs_per_point=7)
    assert waves_rigs()["bed_slide"] == 7
    _with_entry(monkeypatch, "bed_slide", waves_runs_per_point=None)
    assert "bed_slide" not in waves_rigs()


def test_diagnose_maps_each_bed_test_to_the_bean_bean_parameter_it_moves():
    """Issue 45 item 1: the bed tests recalibrate a bean-bean parameter each (the registry's entry, with why), in
    windows PyBullet can represent with the base's steel; a heap is still refused with the entry's reason."""
    def bed_set(rig, obs, key, values):
        return MeasurementSet({(Condition(rig, ((key, float(v)),)), obs): np.array([5.0, 6.0]) for v in values}, rig)

    cases = {"bed_drop": ("rebound_mm", "drop_height_mm", (100, 200, 300), "bean_bean.restitution"),
             "bed_slide": ("slide_angle_deg", "tilt_rate_deg_s", (2, 5, 10), "bean_bean.static_friction"),
             "bed_roll": ("roll_time_s", "incline_deg", (30, 40, 50), "bean_bean.rolling_friction")}
    for rig, (obs, key, values, parameter) in cases.items():
        plan = make_plan(bed_set(rig, obs, key, values), SILO_PARAMS)
        assert plan.base_keys == [parameter] and plan.heldout_rigs == [rig]
        assert plan.recalibrated()[rig] == {"parameter": parameter, "because": BENCH_TESTS[rig].diagnosed_because}
        lo, hi = plan.base_bounds[parameter]
        assert lo < SILO_PARAMS.get(parameter) < hi
    # Bean-bean rolling friction above 2 mu_s,bb mu_r,bs / mu_s,bs is not representable with a given steel (the
    # engine combines r_a mu_b + r_b mu_a): the window stops there, not at 2.5x the base's.
    roll = make_plan(bed_set("bed_roll", "roll_time_s", "incline_deg", (30, 40, 50)), SILO_PARAMS)
    bb, bs = SILO_PARAMS.bean_bean, SILO_PARAMS.bean_steel
    edge = 2 * bb.static_friction * bs.rolling_friction / bs.static_friction          # 0.169 < 2.5 x 0.092
    assert roll.base_bounds["bean_bean.rolling_friction"][1] == pytest.approx(edge, rel=1e-6)
    heaps = bed_set("repose", "repose_deg", "lift_speed_mm_s", (10, 20, 30))
    with pytest.raises(InputError, match=r"got repose \(repose: a heap gives one angle"):
        make_plan(heaps, SILO_PARAMS)


def test_a_diagnosed_parameter_comes_with_its_reason():
    with pytest.raises(ValueError, match="bed_drop: a diagnosed_parameter needs its diagnosed_because"):
        dataclasses.replace(BENCH_TESTS["bed_drop"], diagnosed_because=None).check()
    with pytest.raises(ValueError, match="drop: bean_bean.restitution on a rig whose beans touch no beans"):
        dataclasses.replace(BENCH_TESTS["drop"], diagnosed_parameter="bean_bean.restitution").check()


def test_entries_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        BENCH_TESTS["drop"].diagnosed_parameter = "x"   # type: ignore[misc]
    assert isinstance(BENCH_TESTS["drop"], BenchTest)


def test_rigs_are_discovered_from_their_files():
    """rigs/__init__.py finds each bench test by its own ``name`` in its module: the eight of the kit, no more. The
    bed roll (issue 44) was the first rig added as its file, its entry and its tests: nothing in rigs/__init__.py
    names it."""
    from rigs import BedDropRig, BedSlideRig, DropRig, HopperRig, ReposeRig, RollRig, SlideRig
    from rigs.bed_roll import BedRollRig
    assert set(RIGS.values()) == {DropRig, SlideRig, RollRig, ReposeRig, BedDropRig, BedSlideRig, HopperRig,
                                  BedRollRig}
    assert all(name == cls.name for name, cls in RIGS.items())
