"""compare and diagnose as library functions and as commands, on small worlds, and the CLI's error boundary.

A one-sphere bean (6 mm) rebounds to e^2 H from a height H (tests/test_drop.py shows it within 0.5 %): that
analytic answer is the model's value here, so the measured values can be made to agree with it or not by
construction. The statistical behaviour of diagnose (rates over seeds, the 12-sphere bean) is in
tests/test_diagnose.py and bench/bench_diagnose.py.
"""
import json

import numpy as np
import pytest

from beans import ContactPair, ContactParams
from calibration import Condition, MeasurementSet, Runner, compare, diagnose, fake_lab
from calibration.cli import main
from calibration.errors import CalibrationFailure
from tests.helpers import trend_records, unpaired

SPHERE = {"bean.length_mm": 6.0, "bean.width_mm": 6.0, "bean.thickness_mm": 6.0, "bean.n_spheres": 1,
          "time_step_s": 2.5e-4}
SPHERE_ARGS = [a for k, v in SPHERE.items() for a in ("--set", f"{k}={v}")]
E = 0.6
PARAMS = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(E, 0.0, 0.0))
HEIGHTS = (100.0, 300.0, 500.0)


def _drops(scale: float, spread: float = 0.01) -> MeasurementSet:
    """Three replicates per height around scale * e^2 H, +-spread (relative)."""
    groups = {(Condition("drop", (("drop_height_mm", h),)), "rebound_mm"):
              scale * E ** 2 * h * np.array([1 - spread, 1.0, 1 + spread]) for h in HEIGHTS}
    return MeasurementSet(groups, "constructed")


@pytest.fixture
def runner(tmp_path):
    return Runner(tmp_path / "cache", jobs=1, progress=False)


def test_compare_agrees_where_the_data_are_the_model(runner):
    check = compare(_drops(1.0), PARAMS, runner, repeats=2, setup_overrides=SPHERE)
    summary = check.base.summary
    # The sphere's rebound is e^2 H within the engine's 0.5 % (test_drop.py), the data's means are e^2 H exactly.
    assert summary["rms_relative_error"] < 0.01
    assert not any(r["implausible"] for r in check.base.records) and check.with_effect is None
    # The sphere hardly scatters (phase jitter only) where the data scatter 1 %: the means agree, the scatters
    # do not, and compare says which way.
    assert "your beans vary more than the model's one bean" in summary["where_it_fails"][0]["text"]
    assert check.to_dict()["params"] == PARAMS.as_dict()


def test_compare_finds_a_constant_shortfall(runner):
    check = compare(_drops(0.7), PARAMS, runner, repeats=2, setup_overrides=SPHERE)
    records = check.base.records
    assert all(r["implausible"] for r in records)
    # measured / simulated = 0.7 at every height (0.5 % engine error on the model side): no trend, a ratio.
    assert all(r["measured_mean"] / r["simulated_mean"] == pytest.approx(0.7, rel=0.01) for r in records)
    text = check.base.summary["where_it_fails"][0]["text"]
    assert "0.70x the model's" in text and "3 of 3 conditions implausible" in text


def test_compare_with_the_hidden_effect_cuts_the_error(runner):
    """Data made with velocity-dependent restitution (k = 0.25): the base model misses the falling ratio; the
    same effect at the true strength, given to compare, brings the error down (the lab's noise is off)."""
    truth = PARAMS.with_values({"effects.velocity_dependent_restitution.k": 0.25})
    conditions = [Condition("drop", (("drop_height_mm", h),)) for h in HEIGHTS]
    meas = fake_lab(truth, conditions, runner, repeats=2, noise={"rebound_mm": 0.0}, seed=1, setup_overrides=SPHERE)
    assert meas.failed_runs == 0 and len(meas.groups) == len(HEIGHTS)
    check = compare(meas, PARAMS, runner, repeats=2, setup_overrides=SPHERE,
                    effect=("velocity_dependent_restitution", {"k": 0.25}))
    table = check.error_before_after()
    assert check.how == "as given" and table["overall_before"] > 0.05
    assert table["overall_after"] < 0.1 * table["overall_before"]  # the truth itself: engine residue only
    assert set(check.comparisons()) == {"base", "with velocity_dependent_restitution"}


def _write_meas(tmp_path, meas: MeasurementSet):
    from calibration.data.measurements import write_measurements
    path = tmp_path / "meas.csv"
    write_measurements(meas.rows(), path)
    params = tmp_path / "params.json"
    params.write_text(json.dumps({k: v for k, v in PARAMS.as_dict().items()}))
    return path, params


def test_compare_command_json_and_report(tmp_path, capsys):
    meas, params = _write_meas(tmp_path, _drops(0.7))
    report = tmp_path / "report"
    assert main(["compare", str(meas), "--params", str(params), "--repeats", "2", "--json", "--report", str(report),
                 "--no-progress", "--jobs", "1", *SPHERE_ARGS]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["conditions"]) == 3 and out["repeats"] == 2 and out["version"]
    assert all(c["implausible"] for c in out["conditions"])
    assert json.loads((report / "compare.json").read_text())["conditions"] == out["conditions"]
    assert (report / "compare.md").read_text().startswith("# Model vs measurements")
    assert all((report / p.split("/")[-1]).is_file() for p in out["figures"])


@pytest.mark.slow  # a diagnosis / 12-sphere drops
def test_diagnose_library_and_command_agree(tmp_path, capsys):
    """A strong hidden effect on a sphere, one candidate: found by the library and by the command alike."""
    runner = Runner(tmp_path / "cache", jobs=2, progress=False)
    truth = PARAMS.with_values({"effects.velocity_dependent_restitution.k": 0.3})
    conditions = [Condition("drop", (("drop_height_mm", h),)) for h in (100.0, 250.0, 400.0, 550.0, 700.0)]
    meas = fake_lab(truth, conditions, runner, repeats=4, seed=2, setup_overrides=SPHERE)
    report = diagnose(meas, PARAMS, runner, candidates=["velocity_dependent_restitution"], repeats=1, per_axis=4,
                      setup_overrides=SPHERE)
    assert report.verdict == "effect" and report.best == "velocity_dependent_restitution"
    assert report.where_it_fails  # the base model's failure, in words
    path, params = _write_meas(tmp_path, meas)
    assert main(["diagnose", str(path), "--params", str(params), "--effects", "velocity_dependent_restitution",
                 "--repeats", "1", "--grid", "4", "--json", "--no-progress", "--cache", str(tmp_path / "cache"),
                 *SPHERE_ARGS]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] == report.verdict and out["best"] == report.best
    assert out["ranking"][0]["heldout_error"] == pytest.approx(report.ranking[0].heldout_error)


@pytest.mark.parametrize("args,needle", [
    (["--params", "missing.json"], "params file 'missing.json': no such file"),
    (["--params", "P", "--repeats", "1"], "--repeats = 1: must be an integer in 2-1000"),
    (["--params", "P", "--with-effect", "magic"], "unknown effect 'magic'"),
    (["--params", "P", "--set", "colour=red"], "not a setup key of any rig"),
    (["--params", "P", "--jobs", "0"], "--jobs = 0"),
])
def test_compare_command_bad_input_exits_2(tmp_path, capsys, args, needle):
    meas, params = _write_meas(tmp_path, _drops(1.0))
    args = [str(params) if a == "P" else a for a in args]
    assert main(["compare", str(meas), *args, "--no-progress"]) == 2
    assert needle in capsys.readouterr().err


def test_the_same_value_means_the_same_everywhere():
    """--set split_impulse=yes is True for run (build) and for compare/diagnose (overrides): one parser."""
    from calibration.data.setups import build, parse_setup_overrides
    rig, _ = build("repose", {"split_impulse": "yes", "n_seeds": "50"})
    assert rig.split_impulse is True
    assert parse_setup_overrides(["split_impulse=yes"]) == {"split_impulse": True}
    with pytest.raises(ValueError, match="split_impulse = 'maybe': must be true or false"):
        parse_setup_overrides(["split_impulse=maybe"])


def test_failures_after_the_input_are_not_bad_input(monkeypatch, tmp_path, capsys):
    """A method that cannot go on exits 1 with its message; an unexpected error exits 1 in one line, not as a
    traceback and not as exit 2."""
    import calibration.paper.steel as sf

    def give_up(*a, **k):
        raise CalibrationFailure("bean_steel.restitution: only 2 of 7 levels gave a result")
    monkeypatch.setattr(sf, "calibrate_steel", give_up)
    assert main(["calibrate", "steel", "--out", str(tmp_path / "o"), "--no-progress"]) == 1
    assert "failed: bean_steel.restitution: only 2 of 7 levels" in capsys.readouterr().err

    def crash(*a, **k):
        raise ValueError("an internal value went wrong deep in a run")
    monkeypatch.setattr(sf, "calibrate_steel", crash)
    assert main(["calibrate", "steel", "--out", str(tmp_path / "o"), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "failed unexpectedly: ValueError" in err and "Traceback" not in err and "error:" not in err


@pytest.mark.slow  # a diagnosis / 12-sphere drops
def test_scatter_is_evidence_too(runner):
    """The default 12-sphere bean's drops scatter ~30 % (its orientation at impact); bench data that scatter 2 %
    around the same mean are told apart by the F test on the two scatters, and compare says which is wider."""
    params = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.47, 0.45, 0.09))
    heights = (200.0, 400.0)
    groups = {(Condition("drop", (("drop_height_mm", h),)), "rebound_mm"):
              0.2 * h * (1 + 0.02 * np.linspace(-1.5, 1.5, 10)) for h in heights}
    check = compare(MeasurementSet(groups, "tight bench"), params, runner, repeats=6)
    scatter = check.base.summary["per_rig"][0]["scatter"]
    assert scatter["measured_cv"] == pytest.approx(0.02 * np.std(np.linspace(-1.5, 1.5, 10), ddof=1), rel=1e-6)
    assert scatter["simulated_cv"] > 0.1 and scatter["p_value"] < 0.01  # the clump's drop: 20-35 % (GUIDE)
    text = check.base.summary["where_it_fails"][0]["text"]
    assert "the model's bean varies more from run to run than yours do" in text


def test_the_trend_test_pairs_the_models_common_seeds():
    """Compare runs every condition with the same seeds; a seed's luck (how the clump lands) moves the model at
    every height together. The trend test must take that covariance: a 12 % fall of measured/model over five
    heights, with a 30 % seed luck on the model and tight bench data, is found (p < 0.05, compare's threshold) in
    >= 70 % of 100 draws (measured 83 % over 200), while the same records with the seeds unpaired (the runs taken
    as independent, as before) find it in <= 10 % (measured 0 %). With no real trend the test keeps about its
    size: p < 0.05 in at most 10 % of 400 draws at 5 and at 7 heights (measured 1 % and 7 %: the covariance is
    estimated from ten runs, so slightly over-sized; 10 % is ~4 binomial sd above 5 %)."""
    from calibration.diagnosis.residuals import _trend
    rng = np.random.default_rng(0)
    falling = lambda h: 1.06 - 0.12 * (h - 120) / 580            # noqa: E731
    draws = [trend_records(rng, falling) for _ in range(100)]
    found = np.mean([_trend(recs, "drop_height_mm")["p_value"] < 0.05 for recs in draws])
    found_unpaired = np.mean([_trend(unpaired(recs), "drop_height_mm")["p_value"] < 0.05 for recs in draws])
    assert found >= 0.7 and found_unpaired <= 0.1, (found, found_unpaired)
    for heights in ((120.0, 250.0, 400.0, 550.0, 700.0), (120.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0)):
        null = np.mean([_trend(trend_records(rng, lambda h: 1.0, heights=heights), "drop_height_mm")["p_value"]
                        < 0.05 for _ in range(400)])
        assert null <= 0.1, (len(heights), null)
