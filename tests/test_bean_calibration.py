"""Bean-bean calibration and `reproduce` end to end on tiny heaps (30 beans, fast lift): the pipeline's structure,
its report, and its errors. The physics of the repose rig is tested in test_repose.py; the statistics in
test_rsm.py. Full-scale numbers live in BENCHMARKS.md."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from calibration.paper.bean import CCD_SEED0, FACTORS, calibrate_bean
from calibration.cli import main
from calibration.paper.reproduce import reproduce
from calibration.data.experiment import Experiment
from calibration.run.runner import Runner

# 30 beans make a monolayer, not a heap: one photo usually finds two flanks to fit, four photos from around it
# usually do not (seeds 0-5: 3 of 6 runs fail with four views), so these structural tests take one. Such a
# layer (~11 mm, two bean thicknesses) is below the rig's default lowest heap (2 thicknesses, a failed run): these
# tests of the pipeline's structure accept one bean thickness so that most of their runs give a number.
TINY_REPOSE = {"n_seeds": 30, "fill_s": 0.1, "lift_speed_mm_s": 60.0, "renderer": "silhouette", "image_views": 1,
               "min_heap_height_beans": 1.0}
TINY = {"repose": TINY_REPOSE, "ascent_repeats": 1, "center_points": 3, "verify_repeats": 2, "steps": 4}
STEEL = {"bean_steel.restitution": 0.4826, "bean_steel.static_friction": 0.449, "bean_steel.rolling_friction": 0.0715}
STEEL_KEYS_ALL = tuple(STEEL)


@pytest.fixture(scope="module")
def tiny_reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    small = {"levels": 3, "repeats": 1}
    result = reproduce(Experiment.paper(), Runner(out / "cache", jobs=1, progress=False), out=out, preset="fast",
                       steel_overrides={k: small for k in STEEL}, bean_overrides=TINY)
    return out, result.to_dict()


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
    assert len({r["seed"] for r in runs}) == len(runs) and runs[0]["seed"] == CCD_SEED0  # own seed each: pure error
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
    from calibration.paper.reproduce import side_by_side
    from rsm import anova
    t4 = np.array(paper_table("table4_ccd.csv", ["run", "A", "B", "C", "delta_pct"]))
    bean = {**result["bean"], "fits": {"delta_pct": {"anova": anova(t4[:, 1:4], t4[:, 4]).to_dict()}}}
    paper_rows = {r["quantity"]: r for r in side_by_side(result["steel"], bean)}
    assert paper_rows["CCD delta model SS (9 df)"]["ours"] == pytest.approx(204.90, abs=0.005)
    assert paper_rows["CCD delta pure-error SS (centre points)"]["ours"] == pytest.approx(1.89, abs=0.005)
    # Every run is in a CSV.
    assert (out / "runs-ccd.csv").is_file() and (out / "runs-ascent.csv").is_file()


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


def test_rerun_is_cached_and_identical(tiny_reproduction):
    out, result = tiny_reproduction
    again = calibrate_bean(Experiment.paper(), result["steel"]["params"], Runner(out / "cache", jobs=1, progress=False),
                           preset="fast", overrides=TINY)
    assert again.verification == result["bean"]["verification"]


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
    """The report must not call an unreached target 'not unique' (it did, for the 2026-12-15 fast run)."""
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

    from rsm import repeats_for_significance
    from rsm import anova, central_composite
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


def test_waves_cli_on_tiny_heaps_writes_the_set_the_point_and_its_verification(tmp_path, monkeypatch, capsys):
    """`calibrate bean --method waves` end to end on 30-bean heaps (a structural test: such heaps stand ~14 deg,
    so the bench angle is set to 14 deg in an experiment file; they pin nothing, and the report must say so)."""
    import calibration.waves.calibrate as waves
    monkeypatch.setitem(waves.WAVE_PRESETS, "fast", {"repose": TINY_REPOSE, "wave_sizes": (6, 4), "verify_repeats": 3})
    exp = tmp_path / "exp.toml"
    import tomllib
    from importlib import resources
    text = resources.files("beancal_assets").joinpath("paper.toml").read_text()
    exp.write_text(text.replace("repose_deg = 31.28", "repose_deg = 14.0"))
    assert tomllib.loads(exp.read_text())["bench"]["repose"]["repose_deg"] == 14.0
    out = tmp_path / "W"
    code = main(["calibrate", "bean", str(exp), "--method", "waves", "--out", str(out), "--jobs", "1",
                 "--cache", str(tmp_path / "cache"), "--no-progress", "--json"])
    assert code == 0
    j = json.loads(capsys.readouterr().out)
    assert j["method"] == "waves"
    assert set(j["params"]) == {*FACTORS, *STEEL_KEYS_ALL}
    sizes = [w["runs"] for w in j["waves"]]
    assert sizes[0] == 6 + 3 and sizes[1:] in ([], [4])            # wave 1 reruns 3 of its points
    assert j["runs"] == sum(sizes) + 3
    saved = json.loads((out / "bean-calibration.json").read_text())
    assert saved["stop_reason"]                                    # why the waves ended is always said
    check = saved["emulator_check"]["repose: repose_deg (bench)"]
    # 10 distinct points (6 + 4): each left-out fit has 9; a quadratic in 3 parameters needs 12 and says so.
    assert check["gp"]["points"] == sum(sizes) - 3 and check["gp"]["rmse"] > 0 and check["quadratic"]["rmse"] is None
    v = j["verification"]
    assert v["n"] <= 3 and v["ci95"][0] <= v["mean"] <= v["ci95"][1]
    assert v["relative_error"] == pytest.approx(abs(v["mean"] - 14.0) / 14.0)
    box = waves.ascent_box()
    for i, k in enumerate(FACTORS):
        lo, hi = j["set"]["ranges"][k]
        assert box[i, 0] <= lo <= hi <= box[i, 1]
        assert box[i, 0] <= j["params"][k] <= box[i, 1]
    rows = Path(j["set"]["points_csv"]).read_text().splitlines()
    assert rows[0] == ",".join([*FACTORS, "implausibility"])
    assert len(rows) - 1 == round(j["set"]["fraction"] * 20000)
    assert all(float(r.split(",")[-1]) <= 3.0 for r in rows[1:])
    assert (out / "waves-pairs.png").stat().st_size > 10_000
    assert saved["settings"]["wave_seed0"] == 5000 and saved["version"]
    # 30-bean heaps pin nothing: every parameter is reported free, each with another test to measure it by.
    assert j["identifiability"]["free"] and all("measure it another way" in t for t in j["identifiability"]["text"][1:])


def test_waves_rejects_bad_input_with_exit_2(tmp_path):
    assert main(["calibrate", "bean", "--method", "waves", "--bench-sd", "-1", "--out", str(tmp_path / "o")]) == 2
    assert main(["calibrate", "bean", "--method", "waves", "--seed", "-3", "--out", str(tmp_path / "o")]) == 2


def test_reproduce_with_waves_reports_the_set_beside_the_paper(tmp_path):
    """`reproduce --method waves` on tiny heaps and a 3-level steel: the side-by-side table has the waves' rows
    (the point, whether the paper's values lie in the set's ranges, the verification, the heaps run)."""
    small = {"levels": 3, "repeats": 1}
    data = json.loads(json.dumps(Experiment.paper().data))
    data["bench"]["repose"]["repose_deg"] = 14.0
    result = reproduce(Experiment(data, "tiny"), Runner(tmp_path / "cache", jobs=1, progress=False), out=tmp_path,
                       preset="fast", steel_overrides={k: small for k in STEEL}, method="waves",
                       bean_overrides={"repose": TINY_REPOSE, "wave_sizes": (6, 4), "verify_repeats": 2}).to_dict()
    assert result["method"] == "waves" and result["bean"]["method"] == "waves"
    quantities = [r["quantity"] for r in result["side_by_side"]]
    assert sum("(waves: point in the set)" in q for q in quantities) == 3
    assert any(q.startswith("verification angle (n ") for q in quantities)
    assert result["verification"]["repose"]["relative_error"] == pytest.approx(
        result["bean"]["verification"]["relative_error"])
    report = (tmp_path / "report.md").read_text()
    assert "## Bean-bean set (history matching in waves)" in report and "waves-pairs.png" in report
    from calibration.errors import InputError
    with pytest.raises(InputError, match="method = .simplex.: must be .paper. or .waves."):
        reproduce(Experiment.paper(), Runner(tmp_path / "cache", jobs=1, progress=False), out=tmp_path,
                  preset="fast", steel_overrides={k: small for k in STEEL}, method="simplex",
                  bean_overrides={"repose": TINY_REPOSE})


def test_waves_with_a_bed_drop_narrow_the_restitution_the_tiny_heap_leaves_free(tmp_path, monkeypatch, capsys):
    """Joint matching end to end: 30-bean heaps pin nothing (every parameter free, test above); a virtual-lab
    bed drop (a bean from 360 mm on a 30 mm bed of glued 12-sphere beans, 20 replicates, made at bean-bean
    restitution 0.45) added with --measurements must narrow restitution to at most 70 % of the box (the bed
    drop's mean rises ~3x over the box's 0.3-0.6 while its se is ~10 %), keep 0.45 in its range, and be
    verified at the point. A measurement of a rig without bean-bean contacts is refused with exit 2."""
    import calibration.waves.calibrate as waves
    from calibration import Condition, Runner, fake_lab
    from calibration.data.measurements import write_measurements
    from beans import ContactPair, ContactParams
    monkeypatch.setitem(waves.WAVE_PRESETS, "fast", {"repose": TINY_REPOSE, "wave_sizes": (6, 4), "verify_repeats": 3})
    runner = Runner(tmp_path / "cache", jobs=2, progress=False)
    truth = ContactParams(ContactPair(0.45, 0.50, 0.10), ContactPair(*(STEEL[k] for k in STEEL)))
    cond = Condition("bed_drop", (("bed_size_mm", 30.0), ("drop_height_mm", 360.0)))
    lab = fake_lab(truth, [cond], runner, repeats=20, seed=3)
    assert lab.failed_runs == 0 and len(lab.rows()) == 20
    csv = tmp_path / "bed.csv"
    write_measurements(lab.rows(), csv)
    exp = tmp_path / "exp.toml"
    from importlib import resources
    exp.write_text(resources.files("beancal_assets").joinpath("paper.toml").read_text()
                   .replace("repose_deg = 31.28", "repose_deg = 14.0"))
    out = tmp_path / "J"
    code = main(["calibrate", "bean", str(exp), "--method", "waves", "--measurements", str(csv), "--out", str(out),
                 "--runs-per-point", "bed_drop=4", "--jobs", "2", "--cache", str(tmp_path / "cache"), "--no-progress",
                 "--json"])
    assert code == 0
    j = json.loads(capsys.readouterr().out)
    saved = json.loads((out / "bean-calibration.json").read_text())
    names = [t["rig"] for t in saved["targets"]]
    assert names == ["repose", "bed_drop"] and saved["targets"][1]["runs_per_point"] == 4
    lo, hi = j["set"]["ranges"]["bean_bean.restitution"]
    assert lo <= 0.45 <= hi and hi - lo <= 0.7 * 0.3
    bed = j["verification"]["tests"][saved["targets"][1]["name"]]
    assert bed["n"] == 3 * 4                                        # verify_repeats x runs a point
    sizes = [w["runs"] for w in j["waves"]]
    assert j["runs"] == sum(sizes) * (1 + 4) + 3 + 12               # heaps + bed drops, waves and verification
    import csv as csvmod
    header = next(csvmod.reader(open(j["set"]["points_csv"])))
    assert header[-2:] == [f"I {t['name']}" for t in saved["targets"]]
    # A steel rig's measurement cannot inform bean-bean values: refused before any run.
    bad = tmp_path / "bad.csv"
    bad.write_text("rig,observable,value,replicate,drop_height_mm\ndrop,rebound_mm,20.0,1,360\n")
    assert main(["calibrate", "bean", str(exp), "--method", "waves", "--measurements", str(bad), "--out",
                 str(tmp_path / "B"), "--cache", str(tmp_path / "cache"), "--no-progress"]) == 2
    assert "rig 'drop' has no bean-bean contacts" in capsys.readouterr().err
    # Runs per point: a rig the waves do not match, a count out of range, not a number: exit 2, naming them.
    for flag, words in (("drop=3", "rig 'drop' is not a bean-bean test"), ("bed_drop=11", "must be an integer in 1-10"),
                        ("bed_drop=many", "must be RIG=N")):
        assert main(["calibrate", "bean", str(exp), "--method", "waves", "--measurements", str(csv), "--out",
                     str(tmp_path / "B"), "--runs-per-point", flag, "--cache", str(tmp_path / "cache"),
                     "--no-progress"]) == 2
        assert words in capsys.readouterr().err, flag


def test_a_set_as_wide_every_way_pins_no_combination():
    """The full-scale waves run over the paper's ascent box left the whole box (spreads 0.288, 0.289, 0.289:
    the sd of a uniform box, 0.289): its 'narrowest axis' is sampling noise and must not be reported as what the
    angle pins. A set three times narrower across one axis is."""
    from calibration.waves.calibrate import identifiability_text
    bounds = np.array([[0.34, 0.52], [0.3, 0.6], [0.065, 0.125]])
    keys = ("bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction")
    ranges = {k: list(b) for k, b in zip(keys, bounds)}
    axes = [{"direction": dict(zip(keys, d)), "spread": s} for d, s in
            (((0.64, 0.52, 0.57), 0.288), ((-0.10, 0.79, -0.60), 0.289), ((0.76, -0.33, -0.56), 0.289))]
    sentences, free = identifiability_text(axes, ranges, bounds, used={"repose"})
    assert sentences[0].startswith("the angle pins no combination") and free == list(keys)
    axes[0]["spread"] = 0.1
    sentences, _ = identifiability_text(axes, ranges, bounds, used={"repose"})
    assert sentences[0].startswith("the angle pins roughly rolling friction +0.37 x restitution")
