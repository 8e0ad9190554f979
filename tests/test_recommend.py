"""Where diagnose tells a user to measure next when two effects explain the data alike (diagnosis/recommend.py)."""
import dataclasses
import math

import numpy as np
import pytest

from calibration import Condition, MeasurementSet
from calibration.diagnosis.recommend import candidate_conditions, recommend_conditions
from calibration.run.runner import Runner
from tests.helpers import BASE, DROPS, SPHERE, base_fit, rank_row, ranking_of, report_of
from tests.helpers import TWELVE_ROLLS as ROLLS
from tests.helpers import TWELVE_SLIDES as SLIDES
from tests.helpers import one_sphere_lab as _lab


def _replicated(conditions, observable, rel_sd=0.1, n=10, seed=0):
    """Measured values whose only use here is their scatter: n replicates of rel_sd around 100."""
    rng = np.random.default_rng(seed)
    return MeasurementSet({(c, observable): 100.0 * np.exp(rng.normal(0, rel_sd, n)) for c in conditions}, "lab")


def test_recommended_setups_are_new_and_keep_the_labs_own_settings():
    """Nothing already measured is recommended (the same setup however its values are spelled: the rolls at 15 and
    45 deg from 50 mm are the spans' ends at the default release), and a slide lab's fixed start angle and tilt
    rate stay where only the load is varied."""
    for conds, obs in ((ROLLS, "roll_distance_mm"), (SLIDES, "slide_angle_deg"), (DROPS, "rebound_mm")):
        meas = _replicated(conds, obs)
        recommended = candidate_conditions(meas)
        measured = {c.make_rig() for c in conds}
        assert recommended and not {c.make_rig() for c in recommended} & measured
        assert len({c.make_rig() for c in recommended}) == len(recommended)     # no setup twice
    rolls = {c.label() for c in candidate_conditions(_replicated(ROLLS, "roll_distance_mm"))}
    assert "roll incline_deg=45, release_mm=200" in rolls and "roll incline_deg=45" not in rolls
    slides = candidate_conditions(_replicated(SLIDES, "slide_angle_deg"))
    assert all(c.as_dict()["start_angle_deg"] == 5.0 for c in slides)
    assert {c.as_dict().get("tilt_rate_deg_s") for c in slides} == {0.5, 5.0}    # 2 deg/s with loads is measured
    assert {c.as_dict().get("added_load_g", 0.0) for c in slides} == {0.0, 300.0}


def test_conditions_that_separate_by_fit_come_first_then_by_heldout_prediction():
    """A chi-square gap of 4.6 names an effect, so a condition that leaves one (separation after refitting >= 2.14
    se) beats any that does not, however far apart the latter are before refitting; among those that do not, the
    separation before refitting (the held-out test's) ranks them."""
    from calibration.diagnosis.recommend import _rank
    rows = [{"condition": "far before, absorbed by refitting", "separation_se": 22.0, "separation_after_refit_se": 0.8,
             "relative_difference": 0.5},
            {"condition": "separates by fit", "separation_se": 3.0, "separation_after_refit_se": 2.5,
             "relative_difference": 0.1},
            {"condition": "near either way", "separation_se": 0.9, "separation_after_refit_se": 0.9,
             "relative_difference": 0.2}]
    assert [r["condition"] for r in sorted(rows, key=_rank)] == [
        "separates by fit", "far before, absorbed by refitting", "near either way"]


def _ranked(pa, pb):
    return ranking_of("ambiguous", [rank_row("offset", params=pa.as_dict()), rank_row("plain", params=pb.as_dict())],
                      between=("offset", "plain"))


def _pooled_se(meas):
    """The standard error of a measured mean, computed here the plain way: pooled relative sd over sqrt(n)."""
    dev = np.concatenate([v / v.mean() - 1 for v in meas.groups.values()])
    dof = sum(len(v) - 1 for v in meas.groups.values())
    return math.sqrt(float((dev ** 2).sum()) / dof) / math.sqrt(10)


@pytest.mark.slow  # a diagnosis's emulators
def test_a_reading_offset_is_told_apart_lowest_where_it_is_most_of_the_rebound(tmp_path):
    """Two models that differ only by an 8 mm reading offset on the same bounce (one-sphere bean, deterministic):
    the prediction differs by exactly 8 mm at every height, which is ln(1 + 8/H2) on the log scale, largest at the
    lowest drop. Recommended first: the 20 mm drop; its separation is that log ratio over the measured mean's se
    (no simulation error: the runs are exact), to 1e-9."""
    meas = _replicated(DROPS, "rebound_mm")
    offset = BASE.with_values({"effects.rebound_reading_offset.offset_mm": 8.0})
    rec = recommend_conditions(meas, _ranked(offset, BASE), Runner(tmp_path, jobs=2, progress=False),
                               setup_overrides=SPHERE)
    assert [r["condition"] for r in rec] == ["drop drop_height_mm=20", "drop drop_height_mm=1000"]
    se = _pooled_se(meas)
    for r in rec:
        assert r["offset"] - r["plain"] == pytest.approx(8.0, abs=1e-6)
        assert r["paired_difference_se"] < 0.1 * se           # a sphere's seeds differ only by its release spin
        assert r["separation_se"] == pytest.approx(math.log(r["offset"] / r["plain"]) / se, rel=0.01)
    assert rec[0]["separation_se"] > 5 * rec[1]["separation_se"]


@pytest.mark.slow  # a diagnosis's emulators
def test_with_the_twelve_sphere_bean_the_runs_own_error_is_counted(tmp_path):
    """The same two models with the default 12-sphere bean, whose drops scatter 20-35 % from seed to seed: the
    offset is still a constant 8 mm on each seed's reading, but its log ratio varies with each seed's rebound; that
    error of the difference is counted beside the measured mean's, and the 20 mm drop still comes first."""
    meas = _replicated(DROPS, "rebound_mm")
    offset = BASE.with_values({"effects.rebound_reading_offset.offset_mm": 8.0})
    rec = recommend_conditions(meas, _ranked(offset, BASE), Runner(tmp_path, jobs=2, progress=False))
    assert rec[0]["condition"] == "drop drop_height_mm=20"
    se = _pooled_se(meas)
    low = rec[0]
    assert low["offset"] - low["plain"] == pytest.approx(8.0, abs=1e-6) and low["runs"] == 4
    assert low["paired_difference_se"] > 0.1 * se     # the 1-sphere bean's was below 0.1 se
    assert low["separation_se"] == pytest.approx(low["paired_difference"] / math.hypot(se, low["paired_difference_se"]),
                                                 rel=1e-9)
    # From 1000 mm some 12-sphere beans bounce off the 1 m plate (failed runs, 2 of 10 seeds at the defaults); a
    # single surviving pair gives no error of the difference, and no separation is claimed from it.
    from calibration.diagnosis.recommend import _paired_difference, _separation
    diff, diff_se = _paired_difference([12.0], [4.0], log=True)
    assert diff == pytest.approx(math.log(3.0)) and diff_se is None and _separation(diff, diff_se, se) is None


@pytest.mark.slow  # a diagnosis's emulators
def test_the_refit_rise_recommend_predicts_is_the_one_a_diagnosis_finds(tmp_path):
    """One-sphere drops 100-700 mm with a hidden speed-dependent restitution (the suite's look-alike set): the
    restitution law and a reading offset fit them alike. Before refitting, the 20 mm drop has them >10 se apart
    (15 mm against 7 mm); refitted, the offset model still cannot reach the law's 20 mm drop. The published-number
    check here is a brute-force fit on the simulator itself (restitution 0.30-0.80 by 0.005, offset 0-40 mm by
    0.1, no emulators; 2026-12-22): the offset model's best chi-square 7.7 without that drop and 54.7 with it, a
    rise of 47.0 = (6.86 se)^2. The offset's emulators are the base model's read exactly
    (mean_emulator.ReadingEmulator), so recommend's after-refit separation must be that to 0.5 se (the emulators'
    own error at 4 points a side); with a 2-D GP of the reading it was 0.8 se, the GP's slack. And the rise
    recommend predicts is the one a diagnosis of the data with that measurement added finds, within 5 % (measured
    2.7 %: recommend's stand-in is the law's emulated mean at its fit, the test's the simulated mean of ten runs at
    the ranked parameters, and recommend's emulators span all its candidate conditions)."""
    from calibration.diagnosis.diagnose import rank_on
    from calibration.diagnosis.emulate import build_models
    from calibration.diagnosis.fit import score
    from calibration.diagnosis.plan import ModelSpec, make_plan
    runner = Runner(tmp_path, jobs=2, progress=False)
    truth = BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    meas = _lab(truth, DROPS, 10, 3, tmp_path)
    law, offset = "velocity_dependent_restitution", "rebound_reading_offset"
    plan = make_plan(meas, BASE, repeats=1, per_axis=4, seed=0, setup_overrides=SPHERE)
    ranked, built = rank_on(plan, runner, [law, offset])
    ranked = dataclasses.replace(ranked, ambiguous_between=(law, offset))
    rec = recommend_conditions(meas, ranked, runner, setup_overrides=SPHERE, refit_plan=plan)
    low = next(r for r in rec if r["condition"] == "drop drop_height_mm=20")
    assert low["separation_se"] > 10
    assert low["separation_after_refit_se"] <= low["separation_se"]  # refitted they are closer
    assert low["separation_after_refit_se"] == pytest.approx(6.86, abs=0.5)
    # the same measurement given to a diagnosis: the offset model's chi-square with and without it
    c, se = Condition("drop", (("drop_height_mm", 20.0),)), _pooled_se(meas)
    z = np.resize([-1.0, 1.0], 10)
    values = low[law] * (1 + se * math.sqrt(10) * z / z.std(ddof=1))
    with_it = make_plan(MeasurementSet({**meas.groups, (c, "rebound_mm"): values}, "lab + 20 mm"), BASE,
                        repeats=1, per_axis=4, seed=0, setup_overrides=SPHERE)
    model = ModelSpec.candidate(offset)
    after = score(with_it, model, build_models(with_it, runner, [model])[offset].emulators)
    rise = after.chi2 - score(plan, model, built[offset].emulators).chi2
    assert rise == pytest.approx(low["separation_after_refit_by_model"][offset] ** 2, rel=0.05)


def test_a_look_alike_that_just_misses_its_own_fit_still_makes_the_verdict_ambiguous():
    """Lab 6 of the 7 x 15 restitution-law labs (docs/diagnosis-rates.md, 2026-12-21): the reading offset chi2 11.3, the true
    law 15.5 on 5 dof (its own fit p 0.008 < FIT_P_MIN), both far better than the base model. The offset alone
    passed every test, and was named with confidence; a rival whose likelihood ratio is as significant and whose
    chi-square is within CLEARLY_BETTER_CHI2 is a look-alike, so the verdict is `ambiguous` between the two. A rival
    more than CLEARLY_BETTER_CHI2 worse, or one whose likelihood ratio is not significant, leaves the effect named."""
    from scipy import stats

    from calibration.diagnosis.ranking import verdict_of
    from calibration.stats.rules import CLEARLY_BETTER_CHI2

    def row(effect, chi2, p_value, dof=5):
        return rank_row(effect, chi2=chi2, chi2_nested=chi2, p_value=p_value,
                        fit_p_value=float(stats.chi2.sf(chi2, dof)), heldout_misfit=0.0, heldout_misfit_base=0.2)

    offset, law = row("rebound_reading_offset", 11.3, 2.9e-7), row("velocity_dependent_restitution", 15.5, 2.6e-6)
    assert law.fit_p_value < 0.01 < offset.fit_p_value
    assert verdict_of([offset, law], 2, base_p=1e-6) == (
        "ambiguous", None, ["rebound_reading_offset", "velocity_dependent_restitution"])
    far = row("velocity_dependent_restitution", 11.3 + CLEARLY_BETTER_CHI2 + 0.1, 2.6e-6)
    assert verdict_of([offset, far], 2, base_p=1e-6) == ("effect", "rebound_reading_offset", [])
    weak = row("air_drag", 12.0, 0.02)          # improves on the base model, not significantly (0.02 > 0.01 / 2)
    assert verdict_of([offset, weak], 2, base_p=1e-6) == ("effect", "rebound_reading_offset", [])
    assert verdict_of([weak], 1, base_p=0.5) == ("none", None, [])
    assert verdict_of([weak], 1, base_p=0.001) == ("unexplained", None, [])


def _named(heldout_error, heldout_error_base, verdict="effect", reduction=0.29, params=None, base_params=None):
    row = rank_row("velocity_dependent_restitution", heldout_error=heldout_error, heldout_error_base=heldout_error_base,
                   reduction=reduction, params=params or {})
    return ranking_of(verdict, [row], best="velocity_dependent_restitution" if verdict == "effect" else None,
                      base=base_fit(params=base_params or {}))


def test_which_two_models_the_next_condition_should_tell_apart():
    """Issue 29 item 5: at 6 heights x 10 drops a named law cut the held-out error only 30.0 -> 23.9 %, its part
    beyond noise by 29 %. A named effect whose misfit beyond noise is still above half the base model's gets the
    condition where it and the base model disagree most; one at or below half is confirmed and gets none (the
    noise's part of the held-out error no model removes: on a whole bench the drops' noise kept the pooled error
    at 6.8 -> 4.6 % where the misfit fell 95 %). Under `none` the candidate nearest to being named (lowest LR p of
    those that act) is set against the base model and the next nearest (its likeliest look-alike); `unexplained`
    gets nothing."""
    from calibration.diagnosis.recommend import BASE_MODEL, models_to_tell_apart
    from calibration.stats.rules import CONFIRMED_MISFIT_SHARE
    assert CONFIRMED_MISFIT_SHARE == 0.5
    assert models_to_tell_apart(_named(0.239, 0.300)) == ("velocity_dependent_restitution", BASE_MODEL)
    assert models_to_tell_apart(_named(0.046, 0.068, reduction=0.95)) is None     # halved beyond noise: confirmed
    assert models_to_tell_apart(_named(0.150, 0.300, reduction=0.49)) is not None
    rows = (rank_row("air_drag", p_value=0.2), rank_row("cohesion", p_value=0.04),
            rank_row("load_dependent_friction", p_value=1.0, note="cannot act on these tests"))
    nothing = ranking_of("none", rows)
    # the nearest to being named, of those that act, against the base model and the next nearest
    assert models_to_tell_apart(nothing) == ("cohesion", BASE_MODEL, "air_drag")
    nothing = dataclasses.replace(nothing, ranking=rows[1:])
    assert models_to_tell_apart(nothing) == ("cohesion", BASE_MODEL)   # no other acting candidate
    nothing = dataclasses.replace(nothing, ranking=rows[2:])
    assert models_to_tell_apart(nothing) is None
    assert models_to_tell_apart(dataclasses.replace(_named(0.239, 0.300), verdict="unexplained")) is None
    ambiguous = dataclasses.replace(_named(0.1, 0.3, verdict="ambiguous"), ambiguous_between=("a", "b", "c"))
    assert models_to_tell_apart(ambiguous) == ("a", "b")


def test_the_condition_that_confirms_a_restitution_law_is_the_fastest_drop(tmp_path):
    """The law against the base model, both at restitution 0.5 (one-sphere bean, deterministic): below v_ref =
    1 m/s (a 20 mm drop hits at 0.63 m/s) the two are the same bounce, so 20 mm tells them nothing (difference 0
    to rounding); from 1000 mm (4.4 m/s) the law's restitution is (4.4)^-0.25 of the base's and the rebound,
    ~e^2, (4.4)^-0.5 = 0.48 of it (within 10 %: Bullet scales the restitution at the step of impact, at a speed a
    little below sqrt(2 g H), and a one-sphere rebound is e^2 H only approximately). So 1000 mm is recommended
    first, and the report says why it is asked for."""
    from calibration.diagnosis.recommend import BASE_MODEL
    from calibration.diagnosis.render import diagnose_text
    meas = _replicated(DROPS, "rebound_mm")
    law = BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    ranked = _named(0.239, 0.300, params=law.as_dict(), base_params=BASE.as_dict())
    rec = recommend_conditions(meas, ranked, Runner(tmp_path, jobs=2, progress=False), setup_overrides=SPHERE,
                               between=("velocity_dependent_restitution", BASE_MODEL))
    by = {r["condition"]: r for r in rec}
    assert rec[0]["condition"] == "drop drop_height_mm=1000"
    high, low = by["drop drop_height_mm=1000"], by["drop drop_height_mm=20"]
    assert high["velocity_dependent_restitution"] / high[BASE_MODEL] == pytest.approx(4.43 ** -0.5, rel=0.1)
    assert low["velocity_dependent_restitution"] == pytest.approx(low[BASE_MODEL], rel=1e-9)
    named = dataclasses.replace(
        ranked, base=dataclasses.replace(ranked.base, chi2=20.0, dof=4, p_value=0.001, heldout_error=0.3,
                                         heldout_misfit=0.2),
        ranking=(dataclasses.replace(ranked.ranking[0], heldout_misfit=0.14, delta_bic=-5.0, p_value=1e-4),),
        settings={"calibrated": ["bean_steel.restitution"]})
    text = diagnose_text(report_of(named, recommendation=rec,
                                   recommended_between=("velocity_dependent_restitution", BASE_MODEL)))
    assert ("velocity_dependent_restitution is named but not yet confirmed: its held-out error fell only 30.0 % -> "
            "23.9 %, the part beyond noise by 29 % (confirmed from 50 %)") in text
    assert "drop drop_height_mm=1000: rebound_mm" in text and f"with {BASE_MODEL}" in text
    none = dataclasses.replace(
        ranked, verdict="none", best=None,
        base=dataclasses.replace(ranked.base, chi2=5.0, dof=4, p_value=0.3, heldout_error=0.1, heldout_misfit=0.0),
        ranking=(dataclasses.replace(ranked.ranking[0], heldout_misfit=0.0, delta_bic=1.0, p_value=0.041),),
        settings={"calibrated": ["bean_steel.restitution"], "p_threshold": 0.0025})
    nothing = diagnose_text(report_of(none, recommendation=rec,
                                      recommended_between=("velocity_dependent_restitution", BASE_MODEL)))
    assert ("nearest to being named: velocity_dependent_restitution (p = 0.041, named below 0.0025); if it is "
            f"there, it shows most where it and the {BASE_MODEL} disagree:") in nothing
    assert "drop drop_height_mm=1000: rebound_mm" in nothing


def test_under_none_the_condition_also_tells_the_candidate_from_its_look_alike(tmp_path):
    """The law (e0 0.85, k 0.25) against the base model (restitution 0.6) and a reading offset made to read the
    law's 20 mm rebound exactly (one-sphere bean, deterministic, rebound ~e^2 H): at 20 mm (0.63 m/s, below the
    law's 1 m/s) the law's rebound is (0.85 / 0.6)^2 = 2.0 of the base's (log 0.70) and the offset's is the same
    number; at 1000 mm (4.43 m/s) the law's e is 0.85 x 4.43^-0.25 = 0.585 and its rebound 0.95 of the base's (log
    -0.05; within 0.03: the one-sphere rebound is e^2 H to ~2 % at both heights, measured 14.6 and 343 mm against
    14.5 and 343). Against the base model alone 20 mm separates most; against both rivals it separates nothing
    from the offset, so 1000 mm comes first, and each row gives its smallest separation over the two rivals."""
    from calibration.diagnosis.recommend import BASE_MODEL
    from calibration.diagnosis.simulate import simulate_conditions
    meas = _replicated(DROPS, "rebound_mm")
    runner = Runner(tmp_path, jobs=2, progress=False)
    law = BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25, "bean_steel.restitution": 0.85})
    low = Condition("drop", (("drop_height_mm", 20.0),))
    at_20 = {name: simulate_conditions([low], params, runner.quiet(), repeats=1, setup_overrides=SPHERE)[low][0]
             for name, params in (("law", law), ("base", BASE))}
    offset_mm = at_20["law"].values["rebound_mm"] - at_20["base"].values["rebound_mm"]
    look_alike = BASE.with_values({"effects.rebound_reading_offset.offset_mm": offset_mm})
    ranked = ranking_of("none", [rank_row("velocity_dependent_restitution", params=law.as_dict()),
                                 rank_row("rebound_reading_offset", params=look_alike.as_dict())],
                        base=base_fit(params=BASE.as_dict()))
    pair = recommend_conditions(meas, ranked, runner, setup_overrides=SPHERE,
                                between=("velocity_dependent_restitution", BASE_MODEL))
    three = recommend_conditions(meas, ranked, runner, setup_overrides=SPHERE,
                                 between=("velocity_dependent_restitution", BASE_MODEL, "rebound_reading_offset"))
    assert pair[0]["condition"] == "drop drop_height_mm=20" and three[0]["condition"] == "drop drop_height_mm=1000"
    by = {r["condition"]: r for r in pair}
    assert math.log(by["drop drop_height_mm=20"]["velocity_dependent_restitution"]
                    / by["drop drop_height_mm=20"][BASE_MODEL]) == pytest.approx(0.70, abs=0.03)
    by = {r["condition"]: r for r in three}
    high, low_row = by["drop drop_height_mm=1000"], by["drop drop_height_mm=20"]
    assert low_row["rebound_reading_offset"] == pytest.approx(low_row["velocity_dependent_restitution"], rel=1e-9)
    assert low_row["separation_se"] == pytest.approx(0.0, abs=1e-6)
    assert math.log(high["velocity_dependent_restitution"] / high[BASE_MODEL]) == pytest.approx(-0.05, abs=0.03)
    assert high["separation_se"] == min(high["separation_by_rival"].values()) > 0
    from calibration.diagnosis.render import diagnose_text
    shown = dataclasses.replace(
        ranked, base=dataclasses.replace(ranked.base, chi2=5.0, dof=4, p_value=0.3, heldout_error=0.1, heldout_misfit=0.0),
        ranking=tuple(dataclasses.replace(r, p_value=p, heldout_error=0.1, heldout_misfit=0.0, delta_bic=1.0,
                                          reduction=0.0) for r, p in zip(ranked.ranking, (0.04, 0.2))),
        settings={"calibrated": ["bean_steel.restitution"], "p_threshold": 0.0025})
    text = diagnose_text(report_of(shown, recommendation=three, recommended_between=(
        "velocity_dependent_restitution", BASE_MODEL, "rebound_reading_offset")))
    assert (f"where it and the {BASE_MODEL} disagree and rebound_reading_offset (the next nearest) cannot mimic "
            "it:") in text
    assert "with rebound_reading_offset (" in text


def test_an_ambiguous_verdict_with_nothing_to_add_says_so():
    """A silo set (the hopper's bench-test entry declares no condition spans) gives recommend nothing to vary:
    the report says so and where the spans live, never an empty list under 'measure next'."""
    from calibration.diagnosis.render import diagnose_text
    ranked = ranking_of("ambiguous", [rank_row("cohesion"), rank_row("viscous_rolling_resistance")],
                        between=("cohesion", "viscous_rolling_resistance"), settings={"calibrated": []})
    text = diagnose_text(report_of(ranked, recommendation=[]))
    assert "measure next where they disagree most:\n  none to offer" in text
    assert "calibration/bench_tests/entries.py" in text
