"""The paper's bean-bean calibration and `reproduce` end to end on tiny heaps (30 beans, fast lift): the pipeline's structure,
its report, and its errors. The physics of the repose rig is tested in test_repose.py; the statistics in
test_rsm.py. Full-scale numbers live in docs/runs-and-speed.md."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from calibration.bean_bean.problem import FACTORS
from calibration.cli import main
from calibration.data.experiment import Experiment
from calibration.data.seeds import ccd_seed
from calibration.paper.bean import calibrate_bean
from calibration.reproduce.reproduce import reproduce
from calibration.run.runner import Runner
from tests.helpers import STEEL, STEEL_KEYS_ALL, TINY, TINY_REPOSE  # noqa: F401


@pytest.fixture(scope="module")
def tiny_reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    small = {"levels": 3, "repeats": 1}
    result = reproduce(Experiment.paper(), Runner(out / "cache", jobs=1, progress=False), out=out, method="paper",
                       preset="smoke", steel_overrides={k: small for k in STEEL}, bean_bean_check=2,
                       check_repose=TINY["repose"])
    return out, result.to_dict()


@pytest.mark.slow  # the tiny reproduction (~35 s)
def test_design_structure(tiny_reproduction):
    _, result = tiny_reproduction
    bean = result["bean"]
    assert len(bean["ascent"]) == 4
    # The path from Table 2's start to its end, in 4 steps.
    first, last = bean["ascent"][0]["params"], bean["ascent"][-1]["params"]
    assert [first[k] for k in FACTORS] == pytest.approx([0.34, 0.30, 0.065])
    assert [last[k] for k in FACTORS] == pytest.approx([0.52, 0.60, 0.125])
    runs = bean["ccd"]["runs"]
    assert len(runs) == 8 + 6 + 3
    assert len({r["seed"] for r in runs}) == len(runs) and runs[0]["seed"] == ccd_seed(0)  # own seed each: pure error
    centre, step = np.array(bean["ccd"]["center"]), np.array(bean["ccd"]["step"])
    best = bean["ascent"][bean["best_step"] - 1]
    assert centre.tolist() == pytest.approx([best["params"][k] for k in FACTORS])
    for r in runs:  # natural = centre + coded * step, with +-1 = the neighbouring steps
        assert [r["params"][k] for k in FACTORS] == pytest.approx((centre + np.array(r["coded"]) * step).tolist())
    assert bean["ccd"]["alpha"] == pytest.approx(1.682, abs=1e-3)
    # The optimum of each surface lies inside the design box.
    lo, hi = np.array(bean["ccd"]["bounds"]).T
    for v in bean["verification"].values():
        x = np.array([v["params"][k] for k in FACTORS])
        assert np.all(x >= lo - 1e-9) and np.all(x <= hi + 1e-9)
    # Failures (a 30-bean heap is sometimes too flat to measure) are listed with a reason, never numbers.
    for f in bean["failures"]:
        assert f["reason"]
    # delta is |angle - measured| / measured * 100 wherever an angle exists.
    for r in runs:
        if r["angle_deg"] is not None:
            assert r["delta_pct"] == pytest.approx(abs(r["angle_deg"] - 31.28) / 31.28 * 100)


@pytest.mark.slow  # the tiny reproduction (~35 s)
def test_report_and_json(tiny_reproduction):
    out, result = tiny_reproduction
    assert set(result["params"]) == set(STEEL) | set(FACTORS)
    assert set(result["verification"]) == {"drop", "slide", "roll", "repose"}
    for v in result["verification"].values():
        assert set(v) >= {"measured", "simulated", "relative_error"}
    report = (out / "report.md").read_text()
    assert "## Side by side" in report and "## Paper check" in report
    assert "eq. (7)" in report and "**no**" in report      # the paper check flags eq. (7)
    saved = json.loads((out / "reproduce.json").read_text())
    assert saved["params"] == result["params"] and saved["version"]
    # Every verification has the shared keys; the bean-bean check (2 tiny heaps here) its own section and JSON.
    for v in result["verification"].values():
        assert set(v) >= {"bench", "mean", "sd", "n", "ci95", "relative_error"}
    check = saved["bean_bean_check"]
    assert set(check) >= {"params", "n_seeds", "mean", "sd", "n", "ci95", "relative_error"}
    assert check["n_seeds"] == TINY["repose"]["n_seeds"] and check["params"]["bean_bean.restitution"] == 0.39
    assert check["n"] == len(check["angles_deg"]) <= 2
    assert "## The paper's bean-bean values on heaps of 30 beans" in report and "one test cannot pin three" in report
    # The smoke preset is not a calibration, and says so first.
    assert result["bean"]["notes"][0].startswith("the 'smoke' preset (30-bean heaps) is not a calibration")
    assert "## Calibrating the bean-bean parameters" in report
    for fig in result["figures"]:
        assert Path(fig).is_file()
    # Every figure link in the report resolves; a space in a link target breaks Markdown's image syntax.
    links = re.findall(r"!\[[^\]]*\]\(([^)]*)\)", report)
    assert len(links) == len(result["figures"])
    for link in links:
        assert not re.search(r"\s", link) and (out / link).is_file(), link
    # Table 5's sums of squares sit beside ours, and ours are the delta fit's ANOVA.
    rows = {r["quantity"]: r for r in result["side_by_side"]}
    anova_rows = result["bean"]["fits"]["delta_pct"]["anova"]["anova"]
    assert rows["CCD delta model SS (9 df)"]["paper"] == pytest.approx(204.90)
    assert rows["CCD delta model SS (9 df)"]["ours"] == pytest.approx(anova_rows["model"]["ss"])
    pe_rows = [r for q, r in rows.items() if q.startswith("CCD delta pure-error SS")]
    if "pure_error" in anova_rows:
        assert len(pe_rows) == 1 and pe_rows[0]["paper"] == pytest.approx(1.89)
        assert pe_rows[0]["ours"] == pytest.approx(anova_rows["pure_error"]["ss"])
    else:      # the tiny heaps' centre points leave no pure error: no row, not a made-up one
        assert pe_rows == []
    # With the paper's own Table 4 as the CCD, the rows must give back Table 5's sums of squares (printed to two
    # decimals, hence ±0.005).
    from calibration.data.paper import paper_table
    from calibration.reproduce.reproduce import side_by_side
    from rsm import anova
    t4 = np.array(paper_table("table4_ccd.csv", ["run", "A", "B", "C", "delta_pct"]))
    bean = {**result["bean"], "fits": {"delta_pct": {"anova": anova(t4[:, 1:4], t4[:, 4]).to_dict()}}}
    paper_rows = {r["quantity"]: r for r in side_by_side(result["steel"], bean)}
    assert paper_rows["CCD delta model SS (9 df)"]["ours"] == pytest.approx(204.90, abs=0.005)
    assert paper_rows["CCD delta pure-error SS (centre points)"]["ours"] == pytest.approx(1.89, abs=0.005)
    # Every run is in a CSV.
    assert (out / "runs-ccd.csv").is_file() and (out / "runs-ascent.csv").is_file()


@pytest.mark.slow  # the tiny reproduction (~35 s)
def test_indistinguishable_ascent_steps_are_named(tiny_reproduction):
    """The report names the ascent steps whose error is within the scatter of a two-run difference of the best
    step's (1.96 * sqrt(2) * the CCD centre points' sd), recomputed here from the runs it lists."""
    _, result = tiny_reproduction
    bean = result["bean"]
    centre = [r["angle_deg"] for r in bean["ccd"]["runs"] if not any(r["coded"]) and r["angle_deg"] is not None]
    margin = 1.96 * np.sqrt(2.0) * np.std(centre, ddof=1)
    best = bean["ascent"][bean["best_step"] - 1]
    err = abs(best["angle_deg"] - 31.28)
    rivals = [a["step"] for a in bean["ascent"] if a["step"] != best["step"] and np.isfinite(a["angle_deg"])
              and abs(a["angle_deg"] - 31.28) - err < margin]
    note = [n for n in bean["notes"] if n.startswith("the best ascent step")]
    if rivals:
        assert len(note) == 1 and f"step(s) {', '.join(map(str, rivals))}:" in note[0]
    else:
        assert not note


@pytest.mark.slow  # the tiny reproduction (~35 s)
def test_rerun_is_cached_and_identical(tiny_reproduction):
    out, result = tiny_reproduction
    again = calibrate_bean(Experiment.paper(), result["steel"]["params"], Runner(out / "cache", jobs=1, progress=False),
                           preset="smoke")
    assert again.to_dict()["verification"] == result["bean"]["verification"]


def test_cli_errors(tmp_path, capsys):
    assert main(["calibrate", "bean", "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err
    bad = tmp_path / "steel.json"
    bad.write_text(json.dumps({"params": {"bean_steel.restitution": 0.5}}))
    assert main(["calibrate", "bean", "--steel", str(bad)]) == 2
    assert "bean_steel.static_friction" in capsys.readouterr().err
    assert main(["calibrate", "bean", "--beans", "3"]) == 2
    assert "--beans" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--preset", "huge"])
    assert exc.value.code == 2


def test_target_set_sentence_matches_its_count():
    """The report must not call an unreached target 'not unique' (it did, for the 2026-12-15 250-bean run)."""
    from calibration.paper.render import target_set_sentence
    none = target_set_sentence({"target_set_size": 0, "tolerance_deg": 0.25, "value": 28.45}, 31.28)
    assert "does not reach" in none and "28.45" in none and "not unique" not in none
    one = target_set_sentence({"target_set_size": 1, "tolerance_deg": 0.25, "value": 31.3}, 31.28)
    assert "single combination" in one and "not unique" not in one
    many = target_set_sentence({"target_set_size": 135, "tolerance_deg": 0.25, "value": 31.3}, 31.28)
    assert "135 of 25³" in many and "not unique" in many


def test_repeats_for_significance_scales_f_as_averaging_does():
    """The advice 'about r repeats per point' rests on F_r = 1 + r (F - 1): in expectation the model mean square
    is sigma^2 + signal and the residual's sigma^2, and averaging r runs divides sigma^2 by r. Checked by
    Monte Carlo on the paper's 23-run CCD with a weak quadratic signal (1500 draws each at r = 1 and r = 4:
    the mean squares' means carry ~2-4 % sampling error, hence the 10 % tolerance), then the advice itself:
    the smallest r whose F_r reaches the 5 % critical value of F(9, 13)."""
    from scipy.stats import f as f_dist

    from rsm import anova, central_composite, repeats_for_significance
    X = central_composite(3, center_points=9)
    signal = 0.6 * X[:, 0] - 0.4 * X[:, 1] ** 2 + 0.3 * X[:, 0] * X[:, 2]
    rng = np.random.default_rng(7)

    def mean_squares(sigma):
        ms = np.array([[t.rows["model"]["ms"], t.rows["residual"]["ms"]]
                       for t in (anova(X, signal + rng.normal(0, sigma, len(X))) for _ in range(1500))])
        return ms.mean(axis=0)

    m1, e1 = mean_squares(1.0)
    m4, e4 = mean_squares(1.0 / np.sqrt(4))
    assert m4 / e4 == pytest.approx(1 + 4 * (m1 / e1 - 1), rel=0.10)
    f_crit = f_dist.ppf(0.95, 9, 13)
    for f in (1.2, 1.64, 2.0, 2.5):
        r = repeats_for_significance(f, 9, 13)
        assert 1 + r * (f - 1) >= f_crit and (r == 2 or 1 + (r - 1) * (f - 1) < f_crit)
    assert repeats_for_significance(0.8, 9, 13) is None and repeats_for_significance(1.0, 9, 13) is None


def test_extrapolation_notes_flag_box_corners_not_axial_points():
    """The paper-preset run's delta optimum sat at a corner of eq. 14's box, coded (+1.68, -1.68, +1.68):
    2.91 steps out, where no run lies. An axial point (1.682, 0, 0) is a run and must not be flagged."""
    from calibration.paper.bean import extrapolation_notes
    centre, step, alpha = np.array([0.52, 0.60, 0.125]), np.array([0.03, 0.05, 0.01]), 1.682
    corner = centre + alpha * step * np.array([1, -1, 1])
    axial = centre + alpha * step * np.array([1, 0, 0])
    notes = extrapolation_notes({"delta surface": corner, "angle surface": axial}, centre, step, alpha)
    assert len(notes) == 1 and notes[0].startswith("the delta surface optimum") and "2.91 steps" in notes[0]
