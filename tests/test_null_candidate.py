"""A candidate at its null strength is the base model and must never beat it (issue 49): its likelihood ratio is
taken against its own fit at strength 0 on its own emulators, is exactly 0 at the null, and its held-out misfit
never undercuts the base model's where its held-out error rose."""
import math

import pytest

from calibration import diagnose, fake_lab
from calibration.diagnosis.emulate import build_models
from calibration.diagnosis.fit import at_null, fit
from calibration.diagnosis.plan import ModelSpec, make_plan
from calibration.diagnosis.ranking import consistent_misfit, nested_lr
from calibration.diagnosis.results import Score
from calibration.run.runner import Runner
from tests.helpers import BASE, ROLLS, SPHERE, TWELVE_BASE, TWELVE_ROLLS, one_sphere_lab


def _lr(chi2, null_chi2, at_null):
    """nested_lr of a score with these numbers (the rest is not read)."""
    return nested_lr(Score(effect="x", theta={}, params={}, chi2=chi2, n=5, k=1, null_chi2=null_chi2, at_null=at_null,
                           heldout_error=0.0, heldout_misfit=0.0, heldout=(), heldout_error_by_rig={}))


def test_the_likelihood_ratio_is_against_the_nested_null_and_zero_at_it():
    assert _lr(3.0, 11.0, False) == 8.0
    assert _lr(3.0, 11.0, True) == 0.0     # at its null: the base model
    assert _lr(12.0, 11.0, False) == 0.0   # never below its own null
    assert _lr(3.0, None, False) == 0.0    # the base model itself
    assert at_null(0.0, (0.0, 2.0)) and at_null(1e-7, (0.0, 2.0)) and not at_null(1e-3, (0.0, 2.0))


def test_a_held_out_error_that_rose_is_no_reduction():
    """The issue's case: held-out error 4.4 -> 5.2 %, misfit 0 beyond noise: reported as a reduction of 1.0."""
    assert consistent_misfit(0.0, 0.052, 0.021, 0.044) == 0.021    # no better than the base's
    assert consistent_misfit(0.0, 0.040, 0.021, 0.044) == 0.0      # its error fell: its own misfit stands


@pytest.mark.slow
def test_every_candidate_nests_its_null_on_its_own_emulators(tmp_path):
    """One-sphere rolls with nothing hidden: for each candidate the report's LR is its null fit's chi-square (the
    strength held at 0 on its own emulators, refitted here) less its own fit's, never negative; a candidate whose
    best strength is 0 has LR 0, p 1 and delta BIC ln n, and explains nothing."""
    cache = tmp_path / "cache"
    meas = one_sphere_lab(BASE, ROLLS, 5, 3, cache)
    runner = Runner(cache, jobs=2, progress=False)
    candidates = ["viscous_rolling_resistance", "cohesion"]
    report = diagnose(meas, BASE, runner, candidates=candidates, repeats=1, per_axis=4, setup_overrides=SPHERE)
    plan = make_plan(meas, BASE, repeats=1, per_axis=4, setup_overrides=SPHERE)
    built = build_models(plan, runner, [ModelSpec.candidate(c) for c in candidates])
    keys = {k for k, _ in plan.groups}
    n = len(keys)
    for r in report.ranking:
        if not r.acts:
            continue
        spec = ModelSpec.candidate(r.effect)
        _, null_chi2 = fit(plan, spec, built[r.effect].emulators, keys, null=True)
        assert r.null_chi2 == pytest.approx(null_chi2, rel=1e-9, abs=1e-9)
        assert r.chi2 <= r.null_chi2 + 1e-12 and r.lr >= 0.0
        if r.at_null:
            assert r.lr == 0.0 and r.p_value == 1.0 and r.delta_bic == pytest.approx(math.log(n))
        else:
            assert r.lr == pytest.approx(r.null_chi2 - r.chi2)
        if r.heldout_error > r.heldout_error_base:
            assert r.reduction <= 0.0
    assert report.verdict == "none"


@pytest.mark.slow
def test_on_twelve_sphere_rolls_with_nothing_hidden_a_null_candidate_is_the_base_model(tmp_path):
    """The issue's pattern on the default 12-sphere bean (rolls at 30 deg from 25-100 mm and at 15 and 45 deg, ten
    lab replicates, nothing hidden; lab seed 1 of bench/bench_null_candidates.py's roll_none, where load-dependent
    friction fits best at strength 0): before issue 49 its likelihood ratio (4-point grid) against the base model's emulators was
    0.89 (p 0.17) though it was the base model; now it is 0 against its own null, p 1, delta BIC ln n, no held-out
    reduction where the held-out error rose, and the verdict is none. One candidate on a 3-point grid (108 s on a
    quiet machine; with cohesion too on the 4-point grid it took 3-5 min of the suite): the one-sphere test above
    checks two candidates' nulls, bench_null_candidates the rates."""
    runner = Runner(tmp_path / "cache", jobs=2, progress=False)
    conditions = TWELVE_ROLLS
    meas = fake_lab(TWELVE_BASE, conditions, runner, repeats=10, seed=1)
    report = diagnose(meas, TWELVE_BASE, runner, candidates=["load_dependent_friction"], repeats=2, per_axis=3)
    n = len(conditions)
    rows = [r for r in report.ranking if r.acts]
    assert rows and any(r.at_null for r in rows)
    for r in rows:
        assert r.lr >= 0.0 and r.chi2 <= r.null_chi2 + 1e-12
        if r.at_null:
            assert r.lr == 0.0 and r.p_value == 1.0 and r.delta_bic == pytest.approx(math.log(n))
        if r.heldout_error > r.heldout_error_base:
            assert r.reduction <= 0.0
    assert report.verdict == "none"
