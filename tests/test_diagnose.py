"""Diagnose on data with a hidden effect: the workflow the user asked for, end to end.

Each case: the virtual lab simulates bench data with a hidden effect (seeded), then diagnose starts from the
base model's parameters. A one-sphere bean keeps the worlds small (the lab's scatter then comes from the noise
model alone: log-normal 10 % for rebounds, 5 % for roll distances, 10 and 5 replicates). The statistical
version over many trials is bench/bench_diagnose.py.
"""
import dataclasses
import math

import numpy as np
import pytest

from beans import ContactPair, ContactParams
from calibration import Condition, MeasurementSet, diagnose, fake_lab
from calibration.diagnosis.results import HeldOut
from calibration.run.runner import Runner
from tests.helpers import (
    BASE,
    CANDIDATES,
    DROPS,
    ROLLS,
    SILO_PARAMS,
    SPHERE,
    TWELVE_BASE,
    base_fit,
    diagnose_one_sphere,
    one_sphere_lab,
    rank_row,
    ranking_of,
    report_of,
)

pytestmark = pytest.mark.slow  # diagnoses with emulators over many runs: see tests/helpers.py

def _assert_found(result, name):
    assert result.verdict == "effect" and result.best == name
    top = result.ranking[0]
    assert top.effect == name
    assert top.heldout_error <= 0.5 * top.heldout_error_base  # falls by at least 50 %
    for wrong in result.ranking[1:]:
        assert wrong.heldout_error >= 0.8 * wrong.heldout_error_base, wrong.effect  # cuts <= 20 %


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("diagnose-cache")


def test_hidden_velocity_dependent_restitution_is_found(cache):
    truth = BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    _assert_found(diagnose_one_sphere(one_sphere_lab(truth, DROPS, 10, 3, cache), cache), "velocity_dependent_restitution")


def test_hidden_viscous_rolling_resistance_is_found(cache):
    truth = BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0})
    _assert_found(diagnose_one_sphere(one_sphere_lab(truth, ROLLS, 5, 4, cache), cache), "viscous_rolling_resistance")


def test_no_hidden_effect_gives_none_and_says_what_it_could_have_seen(cache):
    """A verdict `none` says, per candidate, the smallest strength these data would have detected. With a
    one-sphere bean the emulators are nearly exact, so the measured means' variance alone sets the test: for a
    small effect the noncentrality grows as strength^2 x replicates, so 4x the replicates halves the detectable
    strength (0.5, within 20 % for the curvature of the response and the strength grid's interpolation). The
    velocity-dependent restitution's k = 0.25 (what test_hidden_velocity_dependent_restitution_is_found finds at
    these conditions) must lie above the limit; a candidate without influence on drops has no limit."""
    result = diagnose_one_sphere(one_sphere_lab(BASE, DROPS, 10, 5, cache), cache)
    assert result.verdict == "none"
    power = {entry["effect"]: entry for entry in result.power}
    assert set(power) == set(CANDIDATES)
    vdr = power["velocity_dependent_restitution"]["detectable"]
    assert vdr["1x replicates"] < 0.25
    assert vdr["4x replicates"] < vdr["2x replicates"] < vdr["1x replicates"]
    assert vdr["4x replicates"] / vdr["1x replicates"] == pytest.approx(0.5, rel=0.2)
    assert power["load_dependent_friction"]["detectable"] is None      # no influence on a drop
    from calibration.diagnosis.render import diagnose_text
    assert "what these data would have detected" in diagnose_text(result)


def test_physical_air_drag_is_below_what_the_bench_sees(cache):
    truth = BASE.with_values({"effects.air_drag.cd": 0.47})  # a 6 mm seed in still air
    assert diagnose_one_sphere(one_sphere_lab(truth, DROPS, 10, 6, cache), cache).verdict == "none"


def _twelve_sphere_lab(truth, conditions, repeats, seed, runner):
    return fake_lab(truth, conditions, runner, repeats=repeats, seed=seed)




def _assert_named_beyond_noise(result, name):
    """Named with verdict `effect`, first in the ranking, and the held-out misfit (the held-out error beyond what
    the measured means' and emulators' uncertainty give) at least halved."""
    assert result.verdict == "effect" and result.best == name, (result.verdict, result.best)
    top = result.ranking[0]
    assert top.effect == name and top.reduction >= 0.5


def test_hidden_restitution_is_found_with_the_default_twelve_sphere_bean(tmp_path):
    """The bean everyone uses: one drop scatters 20-35 % across seeds. Five heights, fifteen lab replicates each
    (lab noise at its defaults), hidden velocity-dependent restitution k = 0.25 (the rebound ratio falls ~30 %
    from 120 to 700 mm). With emulators of the mean (their variance that of the mean, not of one run) and their
    errors correlated across heights as the common seeds make them, the effect is named (LR p 7e-4 against the
    threshold 0.01 of one candidate; the held-out misfit beyond noise removed). With one run's scatter in the
    emulator variance the chi-square denominators are ~2.5x wider and the likelihood-ratio test cannot pass its
    threshold: the verdict was `none` (issue 13). A regression test, not a rate: lab seed 6 is one where
    bench/bench_diagnose_bean.py finds the effect; the rates over seeds, with every default candidate and up to 8
    seeds a point, are in docs/diagnosis-rates.md. Here one candidate and at most 4 seeds a point keep it to ~2 min (with air
    drag beside it and 8 seeds, 9.5 min of the suite's 22, 2026-12-22; at 4 seeds and ten replicates the p was
    0.004)."""
    runner = Runner(tmp_path / "cache", jobs=2, progress=False)
    truth = TWELVE_BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    conditions = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (120, 250, 400, 550, 700)]
    meas = _twelve_sphere_lab(truth, conditions, 15, 6, runner)
    result = diagnose(meas, TWELVE_BASE, runner, candidates=["velocity_dependent_restitution"], repeats=2, per_axis=4,
                      max_repeats=4)
    _assert_named_beyond_noise(result, "velocity_dependent_restitution")
    assert result.settings["repeats_used"]["base / drop"] > 2  # the scatter asked for more seeds than it started with


def test_hidden_rolling_resistance_is_found_in_a_whole_bench_with_the_default_twelve_sphere_bean(tmp_path):
    """Rolls and drops of the 12-sphere bean in one set: three roll conditions (releases 25 and 100 mm at 30 deg,
    50 mm at 45 deg) and three drops (120, 400, 700 mm), ten lab replicates, hidden viscous rolling resistance
    beta = 1 /s (the distance rolled grows less than in proportion to the release). A roll is deterministic at most
    conditions (two seeds agree exactly), so the scatter asks for no more seeds and the candidate's 3 x 3 grid is
    refined to 5 x 5 where its emulators miss their own points; a drop scatters, so its seeds grow instead. The
    drops pin the restitution (within 6 %: a 12-sphere drop's mean of ten is ~5 % uncertain and rebound ~ e^2) and,
    the effect screened out of them, keep the base model's held-out error. Lab seed 1;
    bench/bench_diagnose_bean.py cases vrr (six rolls) and bench_vrr (a whole bench) have the rates."""
    runner = Runner(tmp_path / "cache", jobs=2, progress=False)
    truth = TWELVE_BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0})
    conditions = [Condition("roll", (("incline_deg", float(b)), ("release_mm", float(r))))
                  for r, b in ((25, 30), (100, 30), (50, 45))]
    conditions += [Condition("drop", (("drop_height_mm", float(h)),)) for h in (120, 400, 700)]
    meas = _twelve_sphere_lab(truth, conditions, 10, 1, runner)
    result = diagnose(meas, TWELVE_BASE, runner, candidates=["viscous_rolling_resistance"], repeats=2, per_axis=3)
    assert result.verdict == "effect" and result.best == "viscous_rolling_resistance", (result.verdict, result.best)
    # Rig by rig: pooled, the drops' noise (a mean of ten drops ~5 % uncertain, a roll's ~1 %) can leave no held-out
    # misfit beyond noise to cut (measured: the pooled reduction 0 where the rolls' error fell by most of it).
    before, after = _heldout_by_rig(result)["roll"]
    assert after <= 0.5 * before
    assert result.settings["design_points"]["viscous_rolling_resistance / roll"] == 25
    assert result.settings["repeats_used"]["base / drop"] > 2
    assert _named(result).params["bean_steel.restitution"] == pytest.approx(truth.bean_steel.restitution, rel=0.06)
    _assert_untouched_where_it_cannot_act(result, "drop")


def test_a_hidden_restitution_law_between_beans_is_found_on_aimed_bed_drops_of_the_default_bean(tmp_path):
    """Issue 45 item 1: aimed drops of the default 12-sphere bean onto a bed of glued beans recalibrate the
    bean-bean restitution (the bench registry's mapping) and name a hidden speed-dependent restitution, which
    acts on every contact of the falling bean. Three heights, 15 lab replicates, k = 0.25 (the rebound ratio falls
    from 100 to 700 mm where the base model's rises): measured (2026-12-25, four heights, lab seed 1) the base
    model's held-out error 34.6 % -> 10.5 % with the law, its misfit beyond noise removed, p 1e-10. A regression
    test, not a rate (lab seed 1); the rates over seeded labs belong to bench/ (issue 45 item 4)."""
    runner = Runner(tmp_path / "cache", jobs=2, progress=False)
    base = SILO_PARAMS        # the paper's bean-bean values, a calibrated bean-steel set
    truth = base.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    conditions = [Condition("bed_drop", (("bed_size_mm", 30.0), ("drop_height_mm", float(h)))) for h in (100, 400, 700)]
    meas = _twelve_sphere_lab(truth, conditions, 15, 1, runner)
    result = diagnose(meas, base, runner, candidates=["velocity_dependent_restitution"], repeats=2, per_axis=3,
                      max_repeats=3)
    assert result.settings["calibrated"] == ["bean_bean.restitution"]
    from calibration.diagnosis.render import diagnose_text
    assert "bed_drop recalibrates bean_bean.restitution: an aimed drop onto glued beans" in diagnose_text(result)
    _assert_named_beyond_noise(result, "velocity_dependent_restitution")


def test_a_named_effect_comes_with_what_looks_like_it():
    """The report under a named speed-dependent restitution says what else makes its signature (a reading offset
    on the rebound: docs/diagnosis-rates.md measures how often diagnose takes one for the other)."""
    from calibration.diagnosis.render import diagnose_text
    row = rank_row("velocity_dependent_restitution", params={"bean_steel.restitution": 0.5,
                   "effects.velocity_dependent_restitution.k": 0.25}, heldout_error=0.06, heldout_misfit=0.0,
                   reduction=1.0, delta_bic=-13.0, p_value=6e-5)
    base = base_fit(chi2=15.6, dof=4, p_value=0.004, heldout_error=0.2, heldout_misfit=0.15)
    result = report_of(ranking_of("effect", [row], best="velocity_dependent_restitution", base=base,
                                  settings={"calibrated": ["bean_steel.restitution"]}))
    text = diagnose_text(result)
    assert "rule out first: a constant offset in reading the rebound height" in text


def test_the_heldout_error_is_also_given_rig_by_rig():
    """Cohesion shows on slides (measured means ~1 % uncertain) and hardly on drops (~10 %): pooled, the drops'
    noise hides the slides' fall (docs/diagnosis-rates.md, 10 labs: pooled -4..53 %, median 17 %; the slides alone 65-92 %),
    so a named effect's report gives each rig's RMS held-out error before and after."""
    from calibration.diagnosis.fit import heldout_error_by_rig
    from calibration.diagnosis.render import diagnose_text
    def held(rig, e):
        return HeldOut(rig=rig, condition="c", observable="o", measured=1.0, predicted_heldout=1.0 + e,
                       relative_error=e, noise_relative_sd=0.0)
    before = [held("slide", e) for e in (0.06, -0.08)] + [held("drop", e) for e in (0.1, -0.1, 0.1)]
    after = [held("slide", e) for e in (0.006, -0.008)] + [held("drop", e) for e in (0.1, -0.11, 0.1)]
    by_rig = heldout_error_by_rig(before)
    assert by_rig == pytest.approx({"slide": math.sqrt((0.06 ** 2 + 0.08 ** 2) / 2), "drop": 0.1})
    row = rank_row("cohesion", params={"effects.cohesion.strength": 0.5}, heldout_error=0.082,
                   heldout_error_by_rig=heldout_error_by_rig(after), heldout_misfit=0.0, reduction=1.0,
                   delta_bic=-40.0, p_value=1e-14)
    # ranked first by chi2 but failed the held-out guard: the report must still speak of the named effect
    guard_failed = dataclasses.replace(row, effect="rebound_reading_offset",
                                       params={"effects.rebound_reading_offset.offset_mm": 8.0},
                                       heldout_error_by_rig={"slide": 0.07, "drop": 1.6})
    base = base_fit(chi2=59.9, dof=6, p_value=1e-10, heldout_error=0.09, heldout_misfit=0.0, heldout_error_by_rig=by_rig)
    result = report_of(ranking_of("effect", [guard_failed, row], best="cohesion", base=base,
                                  settings={"calibrated": []}))
    text = diagnose_text(result)
    assert "held-out error by rig, base model -> with it: slide 7.1 % -> 0.7 %, drop 10.0 % -> 10.3 %" in text
    assert "calibrated: effects.cohesion.strength = 0.5" in text and "offset_mm = 8" not in text


LOOK_ALIKES = ["velocity_dependent_restitution", "rebound_reading_offset"]


def test_a_reading_offset_is_named_when_it_is_what_the_lab_did(cache):
    """Every rebound read 8 mm high (a measurement model, not physics), with the 20 mm drop that diagnose
    recommends for this look-alike pair among the heights: with the offset among the candidates it is named, and
    the look-alike it is confused with, speed-dependent restitution, is not. On 100-700 mm alone an 8 mm offset on
    a one-sphere bean is at the detection limit (this lab: `none`, LR p 0.02 once the offset's emulators are the
    base model's read exactly; before, their 2-D GP's slack named it), which is why the 20 mm drop is asked for."""
    truth = BASE.with_values({"effects.rebound_reading_offset.offset_mm": 8.0})
    with_low = [Condition("drop", (("drop_height_mm", 20.0),)), *DROPS]
    result = diagnose(one_sphere_lab(truth, with_low, 10, 3, cache), BASE, Runner(cache, jobs=2, progress=False),
                      candidates=LOOK_ALIKES, repeats=1, per_axis=4, seed=0, setup_overrides=SPHERE)
    assert result.verdict == "effect" and result.best == "rebound_reading_offset"
    assert result.ranking[0].heldout_error < result.ranking[0].heldout_error_base


def test_speed_dependent_restitution_is_not_confidently_taken_for_a_reading_offset(cache):
    """The other way round (hidden k 0.25, drops 100-700 mm): the two fit these heights about equally (measured:
    chi2 0.8 for the offset, 3.7 for the true effect), so the honest verdict is `ambiguous`, or the true effect;
    never the offset with confidence."""
    truth = BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    result = diagnose(one_sphere_lab(truth, DROPS, 10, 3, cache), BASE, Runner(cache, jobs=2, progress=False),
                      candidates=LOOK_ALIKES, repeats=1, per_axis=4, seed=0, setup_overrides=SPHERE)
    assert not (result.verdict == "effect" and result.best == "rebound_reading_offset")
    assert result.verdict in ("ambiguous", "effect")


def test_a_rebound_scale_error_is_the_restitution_by_another_name(cache):
    """Every rebound read 10 % high (the video's scale off): on one-sphere drops (rebound ~ e^2 H) the base
    model's recalibrated restitution absorbs it, e up by sqrt(1.1) = 4.9 % (within 1 %: the lab's noise on ten
    replicates a height and Bullet's restitution law being close to, not exactly, e^2), so the scale candidate
    fits no better than the base model and nothing is named: why it is not in the default set (its docstring)."""
    truth = BASE.with_values({"effects.rebound_reading_scale.scale_pct": 10.0})
    result = diagnose(one_sphere_lab(truth, DROPS, 10, 3, cache), BASE, Runner(cache, jobs=2, progress=False),
                      candidates=["rebound_reading_scale"], repeats=1, per_axis=4, seed=0, setup_overrides=SPHERE)
    assert result.verdict == "none", result.verdict
    e_truth = BASE.bean_steel.restitution
    assert result.base.params["bean_steel.restitution"] == pytest.approx(e_truth * 1.1 ** 0.5, rel=0.01)
    from calibration.diagnosis.ranking import p_threshold
    row = result.ranking[0]
    assert row.p_value > p_threshold(1)   # the likelihood ratio against the base model (one candidate): no evidence
    from beans.effects import REGISTRY
    assert "rebound_reading_scale" not in REGISTRY.default_candidates()


def test_measurement_effects_change_the_reading_not_the_run():
    """The same seed with and without the offset: the same bounce, the reading 8 mm higher, eq. (7) from it."""
    from calibration.data.setups import build
    rig, params = build("drop", {"drop_height_mm": "200"})
    plain = rig.run(params, seed=4)
    read = rig.run(params.with_values({"effects.rebound_reading_offset.offset_mm": 8.0}), seed=4)
    assert read.values["rebound_mm"] == pytest.approx(plain.values["rebound_mm"] + 8.0, abs=1e-9)
    assert read.values["restitution_eq7"] == pytest.approx((read.values["rebound_mm"] / 200.0) ** 0.5)
    from beans.effects import REGISTRY
    assert "rebound_reading_offset" in REGISTRY.names()
    assert "rebound_reading_offset" in REGISTRY.default_candidates()  # its rates measured (docs/diagnosis-rates.md)


class _Run:
    def __init__(self, value):
        self.values, self.ok = {"roll_distance_mm": value}, True


class _Missing:
    def __init__(self, misfit_sd):
        self.misfit_var_ = misfit_sd ** 2


def test_more_points_not_seeds_when_exact_runs_are_poorly_interpolated(tmp_path):
    """A 12-sphere roll is deterministic at most conditions (two seeds agree exactly) but not at all; on a coarse
    grid its emulators missed their own points by 8-13 % against measured means known to 1-2 %. More seeds teach
    nothing there, more design points do: the grid is refined when a condition with exact runs is interpolated
    worse than a third of its measured se (or when every condition is exact, as before)."""
    from calibration.diagnosis.emulators import points_limited
    from calibration.diagnosis.plan import make_plan
    conds = [Condition("roll", (("incline_deg", 30.0), ("release_mm", float(r)))) for r in (25, 50, 100)]
    keys = [(c, "roll_distance_mm") for c in conds]
    meas = MeasurementSet({k: 100.0 * (1 + 0.05 * np.array([-1.0, 1.0] * 5)) for k in keys}, "rolls")  # se ~1.7 %
    plan = make_plan(meas, ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.45, 0.05)))
    design = np.zeros((4, 2))
    exact = {(j, c): [_Run(100.0 + j), _Run(100.0 + j)] for j in range(4) for c in conds}
    mixed = {**exact, **{(j, conds[2]): [_Run(100.0 + j), _Run(100.3 + j)] for j in range(4)}}
    se = plan.measured[keys[0]][1]
    poor = {k: _Missing(0.1) for k in keys}          # 10 % missed at its own points
    good = {k: _Missing(se / 10) for k in keys}
    assert points_limited(plan, keys, design, exact, good)          # every condition exact: as before
    assert points_limited(plan, keys, design, mixed, poor)          # exact and poorly interpolated somewhere
    assert not points_limited(plan, keys, design, mixed, good)      # exact where it is, and well interpolated


def _named(result):
    """The named effect's row of the ranking (it may rank below a candidate that failed the held-out guard)."""
    return result.candidate(result.best)


def _heldout_by_rig(result):
    """{rig: (held-out error of the base model, of the named effect)}."""
    after = _named(result).heldout_error_by_rig
    return {rig: (e, after[rig]) for rig, e in result.base.heldout_error_by_rig.items()}


def _assert_untouched_where_it_cannot_act(result, rig):
    """An effect screened out of ``rig`` builds no emulators there, so that rig's recalibration and held-out
    predictions are the base model's: its chi-square separates (no emulator error is shared across rigs), and its
    base parameter is fitted on its own conditions alone. Within 1e-3 relative, not exactly: the optimiser stops
    at its tolerance in a space with one or two more parameters."""
    assert not result.settings["screen"][result.best][rig]["acts"]
    assert result.settings["design_points"][f"{result.best} / {rig}"] == 0
    before, after = _heldout_by_rig(result)[rig]
    assert after == pytest.approx(before, rel=1e-3)


def test_a_whole_bench_at_once_names_the_effect_where_it_acts(cache):
    """One set with drops and rolls (issue 29 item 4), viscous rolling resistance hidden (it acts on rolls only),
    the candidates of both rigs: the effect is named; with it in the model the drops pin the restitution (within
    3 %: ten replicates of 10 % noise at five heights) and keep their held-out error, while the rolls' falls by
    half or more. The rate over seeded labs with the 12-sphere bean (drops, slides and rolls): docs/diagnosis-rates.md,
    bench/bench_diagnose_bean.py case bench_vrr."""
    truth = BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0})
    meas = one_sphere_lab(truth, DROPS + ROLLS, 10, 7, cache)
    result = diagnose(meas, BASE, Runner(cache, jobs=2, progress=False), repeats=1, per_axis=4, seed=0,
                      candidates=["viscous_rolling_resistance", "velocity_dependent_restitution", "cohesion"],
                      setup_overrides=SPHERE)
    assert result.verdict == "effect" and result.best == "viscous_rolling_resistance", (result.verdict, result.best)
    assert _named(result).params["bean_steel.restitution"] == pytest.approx(truth.bean_steel.restitution, rel=0.03)
    before, after = _heldout_by_rig(result)["roll"]
    assert after <= 0.5 * before
    _assert_untouched_where_it_cannot_act(result, "drop")
