"""Diagnose on data with a hidden effect: the workflow the user asked for, end to end.

Each case: the virtual lab simulates bench data with a hidden effect (seeded), then diagnose starts from the
base model's parameters. A one-sphere bean keeps the worlds small (the lab's scatter then comes from the noise
model alone: log-normal 10 % for rebounds, 5 % for roll distances, 10 and 5 replicates). The statistical
version over many trials is bench/bench_diagnose.py.
"""
import pytest

from beans import ContactPair, ContactParams
from calibration.diagnosis import DEFAULT_NOISE, Condition, MeasurementSet, diagnose, fake_lab
from calibration.runner import Runner

SPHERE = {"bean.length_mm": 6.0, "bean.width_mm": 6.0, "bean.thickness_mm": 6.0, "bean.n_spheres": 1,
          "time_step_s": 2.5e-4}
BASE = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.6, 0.45, 0.05))
CANDIDATES = ["velocity_dependent_restitution", "viscous_rolling_resistance", "air_drag", "cohesion",
              "load_dependent_friction"]
DROPS = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (100, 250, 400, 550, 700)]
ROLLS = [Condition("roll", (("incline_deg", float(b)), ("release_mm", float(s))))
         for s, b in ((25, 30), (50, 30), (75, 30), (100, 30), (50, 15), (50, 45))]


def _lab(truth, conditions, repeats, seed, cache):
    rows, failed = fake_lab(truth, conditions, Runner(cache, jobs=2, progress=False), repeats=repeats,
                            noise=DEFAULT_NOISE, seed=seed, setup_overrides=SPHERE)
    assert failed == 0
    groups = {}
    for r in rows:
        cond = Condition(r["rig"], tuple(sorted((k, v) for k, v in r.items()
                                                if k not in ("rig", "observable", "value", "replicate"))))
        groups.setdefault((cond, r["observable"]), []).append(r["value"])
    import numpy as np
    return MeasurementSet({k: np.array(v) for k, v in groups.items()}, "virtual lab")


def _diagnose(meas, cache):
    return diagnose(meas, BASE, Runner(cache, jobs=2, progress=False), candidates=CANDIDATES, repeats=1, per_axis=4,
                    seed=0, setup_overrides=SPHERE)


def _assert_found(result, name):
    assert result.verdict == "effect" and result.best == name
    top = result.ranking[0]
    assert top["effect"] == name
    assert top["heldout_error"] <= 0.5 * top["heldout_error_base"]  # falls by at least 50 %
    for wrong in result.ranking[1:]:
        assert wrong["heldout_error"] >= 0.8 * wrong["heldout_error_base"], wrong["effect"]  # cuts <= 20 %


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("diagnose-cache")


def test_hidden_velocity_dependent_restitution_is_found(cache):
    truth = BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    _assert_found(_diagnose(_lab(truth, DROPS, 10, 3, cache), cache), "velocity_dependent_restitution")


def test_hidden_viscous_rolling_resistance_is_found(cache):
    truth = BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0})
    _assert_found(_diagnose(_lab(truth, ROLLS, 5, 4, cache), cache), "viscous_rolling_resistance")


def test_no_hidden_effect_gives_none(cache):
    assert _diagnose(_lab(BASE, DROPS, 10, 5, cache), cache).verdict == "none"


def test_physical_air_drag_is_below_what_the_bench_sees(cache):
    truth = BASE.with_values({"effects.air_drag.cd": 0.47})  # a 6 mm seed in still air
    assert _diagnose(_lab(truth, DROPS, 10, 6, cache), cache).verdict == "none"


def test_hidden_restitution_is_found_with_the_default_twelve_sphere_bean(tmp_path):
    """The bean everyone uses: one drop scatters 20-35 % across seeds. Five heights, ten lab replicates each
    (lab noise at its defaults), hidden velocity-dependent restitution k = 0.25 (the rebound ratio falls ~30 %
    from 120 to 700 mm). With emulators of the mean (their variance that of the mean, not of one run) the effect
    is named and cuts the held-out error by more than half; with one run's scatter in the emulator variance the
    chi-square denominators are ~2.5x wider, the likelihood-ratio test cannot reach p < 0.01 and the verdict was
    `none` (issue 13). A regression test, not a rate: lab seed 6 is one where bench/bench_diagnose_bean.py finds
    the effect (5 of 10 lab seeds at ten replicates; the rate and why it is that low are in BENCHMARKS.md)."""
    base = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.47, 0.45, 0.09))
    truth = base.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    runner = Runner(tmp_path / "cache", jobs=2, progress=False)
    conditions = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (120, 250, 400, 550, 700)]
    rows, failed = fake_lab(truth, conditions, runner, repeats=10, seed=6)
    groups = {}
    for r in rows:
        groups.setdefault((Condition("drop", (("drop_height_mm", r["drop_height_mm"]),)), r["observable"]),
                          []).append(r["value"])
    import numpy as np
    meas = MeasurementSet({k: np.array(v) for k, v in groups.items()}, "virtual lab, 12-sphere bean")
    result = diagnose(meas, base, runner, candidates=["velocity_dependent_restitution", "air_drag"], repeats=2,
                      per_axis=4)
    _assert_found(result, "velocity_dependent_restitution")
    assert result.settings["repeats_used"]["base / drop"] > 2  # the scatter asked for more seeds than it started with
