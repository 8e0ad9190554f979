"""The bean-steel answer with its own uncertainty (issue 42): the calibrated value's bootstrap CI, close rounds sized
for it, disjoint seeds, a verification that says when it fails, and the whole set checked and solved again."""
import math

import numpy as np
import pytest

from beans import ContactPair, ContactParams
from calibration.data.experiment import Experiment
from calibration.errors import InputError
from calibration.paper.render_steel import format_steel
from calibration.paper.steel import calibrate_steel
from calibration.paper.steel_plan import StepDefinition
from calibration.paper.steel_step import MAX_ROUNDS, SOLUTION_SHARE, check_seed_stream, run_step, steel_seed
from calibration.run.runner import Runner
from calibration.stats.curve_root import bootstrap_root
from calibration.stats.verification import Verification
from rigs import DropRig

SPHERE = {"size": {"length_mm": 6.0, "width_mm": 6.0, "thickness_mm": 6.0}, "n_spheres": 1}


@pytest.mark.parametrize("curve", ["linear", "quadratic"])
def test_the_bootstrap_ci_of_a_root_covers_the_truth_95_percent_of_the_time(curve):
    """A response with a known root, runs scattering 20 % (a drop's), 7 levels x 10 runs: over 400 seeded trials the
    95 % CI holds the true root in 91-99 % of them (the binomial sd of a 95 % rate over 400 trials is 1.1 %, so
    +-3.5 sd, less at the top: a percentile bootstrap of few runs a level tends to run a little narrow, never wide)."""
    x = np.linspace(0.3, 0.6, 7)
    truth = 0.48
    f = (lambda v: 71.0 + 250.0 * (v - truth)) if curve == "linear" else (lambda v: 300.0 * v ** 2 - 10.0 * v + 6.68)
    target = f(truth)
    rng = np.random.default_rng(42)
    held = 0
    trials = 400
    for t in range(trials):
        runs = [f(v) + 0.2 * target * rng.standard_normal(10) for v in x]
        coeffs = np.polyfit(x, [r.mean() for r in runs], 2)
        roots = [r.real for r in np.roots(coeffs - [0, 0, target]) if abs(r.imag) < 1e-12 and 0.3 <= r.real <= 0.6]
        iv = bootstrap_root(x, runs, target, 0.3, 0.6, roots[0], seed=t, resamples=500)
        held += iv.ci95[0] <= truth <= iv.ci95[1]
    assert 0.91 <= held / trials <= 0.99


def test_a_deterministic_response_has_a_point_interval_and_its_slope():
    x = np.linspace(0.3, 0.6, 5)
    runs = [[10 + 100 * v] * 3 for v in x]
    iv = bootstrap_root(x, runs, 55.0, 0.3, 0.6, 0.45, seed=0)
    assert iv.ci95[0] == pytest.approx(0.45) and iv.ci95[1] == pytest.approx(0.45)
    assert iv.slope == pytest.approx(100.0) and iv.response_half_width == pytest.approx(0.0, abs=1e-9)


def test_a_target_beyond_the_range_in_many_resamples_leaves_the_interval_open():
    """A root at the range's end: over half the resampled curves miss it, so that side of the CI is open (None)."""
    x = np.linspace(0.3, 0.6, 4)
    rng = np.random.default_rng(1)
    runs = [10 + 100 * v + 5 * rng.standard_normal(4) for v in x]
    iv = bootstrap_root(x, runs, 70.0, 0.3, 0.6, 0.6, seed=0)
    assert iv.ci95[1] is None and iv.unresolved > 0.2 and math.isinf(iv.response_half_width)


def test_every_use_of_a_seed_in_the_steel_calibration_is_its_own():
    """Sweeps (pass, round, level, repeat), verifications and streams never share a seed."""
    seen = set()
    for stream in (0, 1, 199):
        for p in range(3):
            for r in list(range(MAX_ROUNDS)) + [9]:
                for level in (0, 1, 49, 99):
                    for j in (0, 1, 399, 999):
                        seen.add(steel_seed(stream, p, r, level, j))
    assert len(seen) == 3 * 3 * (MAX_ROUNDS + 1) * 4 * 4
    with pytest.raises(ValueError, match="repeat 0-999"):
        steel_seed(0, 0, 0, 0, 1000)
    with pytest.raises(InputError, match="seed_stream = 200: must be an integer in 0-199"):
        check_seed_stream(200)


def test_a_seed_stream_outside_the_layout_is_bad_input_naming_the_flag(tmp_path, capsys):
    from calibration.cli import main
    assert main(["calibrate", "steel", "--seed-stream", "500", "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "--seed-stream = 500: must be an integer in 0-199" in capsys.readouterr().err
    assert main(["reproduce", "--seed-stream", "-1", "--out", str(tmp_path / "r"), "--no-progress"]) == 2
    assert "--seed-stream = -1" in capsys.readouterr().err


def test_a_verification_fails_only_when_its_ci_excludes_the_bench_and_its_error_is_too_large():
    wide = Verification(100.0, (90.0, 110.0, 95.0, 105.0))          # mean 100, CI holds it
    low_exact = Verification(100.0, (98.0, 98.0, 98.0))              # deterministic: CI a point at 98
    low_scatter = Verification(100.0, (90.0, 91.0, 89.0, 90.0))      # 10 % low, CI 88.7-91.3
    assert not wide.fails(0.035)
    assert not low_exact.fails(0.035)                                # 2 % off: within the allowed error
    assert low_exact.fails(0.01) and low_scatter.fails(0.035) and not low_scatter.fails(0.15)
    assert Verification(100.0, ()).fails(0.5)                        # nothing succeeded


def test_a_bench_out_of_reach_is_a_failed_verification_said_first(tmp_path, capsys):
    """A one-sphere bean whose bench rebound needs restitution ~0.95 on a 0.3-0.6 range: not calibrated, and the
    verification at the closest level is flagged as failed with the reason, at the top of the text."""
    data = {"bean": SPHERE, "bench": {"drop": {"drop_height_mm": 100.0, "rebound_mm": 90.0},
                                      "slide": {"slide_angle_deg": 24.0},
                                      "roll": {"incline_deg": 30, "release_mm": 50, "roll_distance_mm": 200}}}
    result = calibrate_steel(Experiment(data), Runner(tmp_path, jobs=1, progress=False),
                             only=("bean_steel.restitution",),
                             steps_override={"bean_steel.restitution": {"levels": 3, "repeats": 2}})
    step = result.steps[0]
    assert step.status == "outside" and step.verdict == "failed" and "not reached on the range" in step.reason
    assert result.warnings()[0].startswith("VERIFICATION FAILED: bean_steel.restitution")
    public = result.to_dict()
    assert public["warnings"] == result.warnings()
    text = format_steel({**public, "figures": []}, tmp_path)
    assert text.splitlines()[2].startswith("! VERIFICATION FAILED")


def test_allowed_error_is_a_share_and_bad_values_are_named(tmp_path):
    data = {"bean": SPHERE, "bench": {"drop": {"drop_height_mm": 100.0, "rebound_mm": 20.0},
                                      "slide": {"slide_angle_deg": 24.0},
                                      "roll": {"incline_deg": 30, "release_mm": 50, "roll_distance_mm": 200}},
            "calibration": {"bean_steel": {"restitution": {"allowed_error": 3.5}}}}
    with pytest.raises(InputError, match=r"allowed_error = 3.5: must be a share of the bench value in \(0, 1\)"):
        calibrate_steel(Experiment(data), Runner(tmp_path, jobs=1, progress=False))


@pytest.mark.slow
def test_the_12_sphere_drop_step_adds_close_levels_until_its_ci_is_narrow_enough(tmp_path):
    """The default 12-sphere bean (drops scatter ~29 %): 4 levels x 5 drops leave the solution unsure, so close
    rounds are added around it until the CI, mapped onto the rebound by the curve's slope, is within the target
    (SOLUTION_SHARE of a loose 10 % error, to keep the test to ~20 s), or the rounds run out. Every run has its own
    seed and the verification's are none of the sweep's."""
    d = StepDefinition(param="bean_steel.restitution", rig="drop", observable="rebound_mm", measured=71.0, low=0.3,
                       high=0.6, levels=4, repeats=5, setup={"drop_height_mm": 360.0}, paper={"value": 0.445},
                       allowed_error=0.10)
    base = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.0, 0.0))
    step = run_step(d, DropRig(drop_height_mm=360.0), base, Runner(tmp_path, jobs=2, progress=False), None)
    target = SOLUTION_SHARE * 0.10 * 71.0
    assert step.ok and len(step.rounds) >= 2 and step.rounds[1]["levels"] == 3
    lo, hi = step.ci95
    assert lo < step.value < hi and 0.40 < step.value < 0.56          # the paper's 0.445; this model ~0.48-0.51
    assert step.interval["response_half_width"] <= target or len(step.rounds) == MAX_ROUNDS
    assert len(set(step.sweep_seeds)) == len(step.sweep_seeds) == sum(step.level_runs)
    assert not set(step.sweep_seeds) & set(step.verification_seeds)


@pytest.mark.slow
def test_the_paper_assumption_fails_on_the_12_sphere_bean_and_the_set_is_solved_again(tmp_path):
    """The default bean at the paper's bench values (the drop's error loosened to 5 % to keep it to ~1 min): the
    calibrated friction lowers the rebound on the same seeds (the paper assumed no effect), the first pass's set
    misses the drop, and the second pass raises the restitution until the set reproduces all three tests."""
    exp = Experiment.load(None)
    result = calibrate_steel(exp, Runner(tmp_path, jobs=2, progress=False), steps_override={
        "bean_steel.restitution": {"levels": 4, "repeats": 5, "allowed_error": 0.05},
        "bean_steel.static_friction": {"levels": 3, "repeats": 1},
        "bean_steel.rolling_friction": {"levels": 3, "repeats": 1}})
    first = result.passes[0]
    drop = first.checks[0]
    assert drop.rig == "drop" and drop.paired["mean"] < 0 and drop.assumption_holds is False
    assert drop.failed and len(result.passes) >= 2 and result.consistent
    assert result.params["bean_steel.restitution"] > result.sequential["bean_steel.restitution"]
    assert any("does not hold" in w for w in result.warnings())


def test_one_run_a_level_gives_an_unknown_interval_not_a_point():
    x = np.linspace(0.3, 0.6, 4)
    iv = bootstrap_root(x, [[10 + 100 * v] for v in x], 55.0, 0.3, 0.6, 0.45, seed=0)
    assert iv.ci95 == (None, None) and math.isinf(iv.response_half_width) and iv.slope == pytest.approx(100.0)
