"""The waves (history-matched bean-bean calibration) end to end on tiny heaps (30 beans, fast lift): the pipeline's structure,
its report, and its errors. The physics of the repose rig is tested in test_repose.py; the statistics in
test_rsm.py. Full-scale numbers live in docs/waves.md."""
import json
from pathlib import Path

import numpy as np
import pytest

from calibration.bean_bean.problem import FACTORS
from calibration.cli import main
from calibration.data.experiment import Experiment
from calibration.data.limits import MAX_RUNS_PER_POINT
from calibration.reproduce.reproduce import reproduce
from calibration.run.runner import Runner
from tests.helpers import STEEL, STEEL_KEYS_ALL, TINY, TINY_REPOSE  # noqa: F401


@pytest.mark.slow  # a whole pipeline on tiny heaps
def test_waves_cli_on_tiny_heaps_writes_the_set_the_point_and_its_verification(tmp_path, capsys):
    """`calibrate bean --method waves` end to end on 30-bean heaps (a structural test: such heaps stand ~14 deg,
    so the bench angle is set to 14 deg in an experiment file; they pin nothing, and the report must say so)."""
    import calibration.waves.calibrate as waves
    exp = tmp_path / "exp.toml"
    import tomllib
    from importlib import resources
    text = resources.files("beancal_assets").joinpath("paper.toml").read_text()
    exp.write_text(text.replace("repose_deg = 31.28", "repose_deg = 14.0"))
    assert tomllib.loads(exp.read_text())["bench"]["repose"]["repose_deg"] == 14.0
    out = tmp_path / "W"
    code = main(["calibrate", "bean", str(exp), "--method", "waves", "--preset", "smoke", "--out", str(out),
                 "--jobs", "1", "--cache", str(tmp_path / "cache"), "--no-progress", "--json"])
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
    # 10 distinct points (6 + 4), fewer by any whose heap failed (a 30-bean heap may have no flank to fit: which
    # heap a seed draws differs between machines); a quadratic in 3 parameters needs 12 and says so.
    failed = sum(1 for f in saved["failures"] if f["stage"].startswith("wave"))
    assert sum(sizes) - 3 - failed <= check["gp"]["points"] <= sum(sizes) - 3
    assert check["gp"]["rmse"] > 0 and check["quadratic"]["rmse"] is None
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
    # 30-bean heaps pin nothing: every parameter is reported free, each with a measured way to pin it (another
    # test, or more runs of the angle where the angle itself resolves it at full scale).
    assert j["identifiability"]["free"] and all("measure it another way" in t or "more runs of it would narrow it" in t
                                                for t in j["identifiability"]["text"][1:])


def test_waves_rejects_bad_input_with_exit_2(tmp_path):
    assert main(["calibrate", "bean", "--method", "waves", "--bench-sd", "-1", "--out", str(tmp_path / "o")]) == 2
    assert main(["calibrate", "bean", "--method", "waves", "--seed", "-3", "--out", str(tmp_path / "o")]) == 2


@pytest.mark.slow  # a whole pipeline on tiny heaps
def test_reproduce_with_waves_reports_the_set_beside_the_paper(tmp_path):
    """`reproduce --method waves` on tiny heaps and a 3-level steel: the side-by-side table has the waves' rows
    (the point, whether the paper's values lie in the set's ranges, the verification, the heaps run)."""
    small = {"levels": 3, "repeats": 1}
    data = json.loads(json.dumps(Experiment.paper().data))
    data["bench"]["repose"]["repose_deg"] = 14.0
    # Three verification heaps, of which two must be measurable: a 30-bean heap is chaotic in the steel values it
    # is given, and when a 1e-11 change of the roll's readings (459f3c8) moved the steel fit, verification seed 9000
    # spread too flat to read (bit for bit the same heap on the old code at those values).
    result = reproduce(Experiment(data, "tiny"), Runner(tmp_path / "cache", jobs=1, progress=False), out=tmp_path,
                       preset="smoke", steel_overrides={k: small for k in STEEL}, method="waves",
                       bean_overrides={"repose": TINY_REPOSE, "wave_sizes": (6, 4), "verify_repeats": 3}).to_dict()
    assert result["method"] == "waves" and result["bean"]["method"] == "waves"
    quantities = [r["quantity"] for r in result["side_by_side"]]
    assert sum("(waves: point in the set)" in q for q in quantities) == 3
    assert any(q.startswith("verification angle (n ") for q in quantities)
    assert result["verification"]["repose"]["relative_error"] == pytest.approx(
        result["bean"]["verification"]["relative_error"])
    report = (tmp_path / "report.md").read_text()
    assert "## Bean-bean set (history matching in waves)" in report and "waves-pairs.png" in report
    from calibration.errors import InputError
    with pytest.raises(InputError, match="method = .simplex.: must be one of check, paper, waves"):
        reproduce(Experiment.paper(), Runner(tmp_path / "cache", jobs=1, progress=False), out=tmp_path,
                  preset="smoke", steel_overrides={k: small for k in STEEL}, method="simplex",
                  bean_overrides={"repose": TINY_REPOSE})


@pytest.mark.slow  # a whole pipeline on tiny heaps
def test_waves_with_a_bed_drop_narrow_the_restitution_the_tiny_heap_leaves_free(tmp_path, capsys):
    """Joint matching end to end: 30-bean heaps pin nothing (every parameter free, test above); a virtual-lab
    bed drop (a bean from 360 mm on a 30 mm bed of glued 12-sphere beans, 20 replicates, made at bean-bean
    restitution 0.45) added with --measurements must narrow restitution to at most 70 % of the box (the bed
    drop's mean rises ~3x over the box's 0.3-0.6 while its se is ~10 %), keep 0.45 in its range, and be
    verified at the point. A measurement of a rig without bean-bean contacts is refused with exit 2."""
    from beans import ContactPair, ContactParams
    from calibration import Condition, Runner, fake_lab
    from calibration.data.measurements import write_measurements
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
    code = main(["calibrate", "bean", str(exp), "--method", "waves", "--preset", "smoke", "--measurements", str(csv),
                 "--out", str(out), "--runs-per-point", "bed_drop=4", "--jobs", "2", "--cache", str(tmp_path / "cache"), "--no-progress",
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
    # The waves alone (match_bean_waves, what a lab stopping before its verification keeps) are the same runs and
    # give the same set, from the cache without a run of their own.
    from calibration.data.measurements import load_measurements
    from calibration.data.params import load_steel
    from calibration.waves import match_bean_waves
    cached = sorted((tmp_path / "cache").rglob("*"))
    alone = match_bean_waves(Experiment.load(exp), load_steel(None), runner, preset="smoke", measurements=load_measurements(csv),
                             overrides={"runs_per_point": {"bed_drop": 4}})
    assert alone.summary()["ranges"] == j["set"]["ranges"] and alone.batches.runs == sum(sizes) * (1 + 4)
    assert alone.summary()["fraction"] == j["set"]["fraction"] and sorted((tmp_path / "cache").rglob("*")) == cached
    # A steel rig's measurement cannot inform bean-bean values: refused before any run.
    bad = tmp_path / "bad.csv"
    bad.write_text("rig,observable,value,replicate,drop_height_mm\ndrop,rebound_mm,20.0,1,360\n")
    assert main(["calibrate", "bean", str(exp), "--method", "waves", "--measurements", str(bad), "--out",
                 str(tmp_path / "B"), "--cache", str(tmp_path / "cache"), "--no-progress"]) == 2
    assert "rig 'drop' has no bean-bean contacts" in capsys.readouterr().err
    # Runs per point: a rig the waves do not match, a count out of range, not a number: exit 2, naming them.
    for flag, words in (("drop=3", "rig 'drop' is not a bean-bean test"), (f"bed_drop={MAX_RUNS_PER_POINT + 1}", f"must be an integer in 1-{MAX_RUNS_PER_POINT}"),
                        ("bed_drop=many", "expected RIG=N")):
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
    sentences, free = identifiability_text(axes, ranges, bounds, used={("repose", "repose_deg")})
    assert sentences[0].startswith("the angle pins no combination") and free == list(keys)
    axes[0]["spread"] = 0.1
    sentences, _ = identifiability_text(axes, ranges, bounds, used={("repose", "repose_deg")})
    assert sentences[0].startswith("the angle pins roughly rolling friction +0.37 x restitution")


def test_the_paper_values_are_checked_on_heaps_and_said_for_what_they_are(tmp_path):
    """check_bean_bean on three 30-bean heaps (the smoke preset's; such heaps stand ~14 deg): a Verification of the
    heaps against the bench with its CI, at the paper's bean-bean values, with seeds of its own."""
    from calibration.data.seeds import check_seed
    from calibration.paper.bean_check import check_bean_bean
    data = json.loads(json.dumps(Experiment.paper().data))
    data["bench"]["repose"]["repose_deg"] = 14.0
    check = check_bean_bean(Experiment(data, "tiny"), STEEL, Runner(tmp_path / "c", jobs=2, progress=False), heaps=3,
                            repose=TINY_REPOSE)
    d = check.to_dict()
    assert d["params"] == {"bean_bean.restitution": 0.39, "bean_bean.static_friction": 0.53,
                           "bean_bean.rolling_friction": 0.092}
    assert d["bench"] == 14.0 and d["n_seeds"] == 30 and d["n"] >= 1
    assert set(d["seeds"]) <= {check_seed(i) for i in range(3)} and len(d["seeds"]) == d["n"]
    if d["n"] >= 2:   # a 30-bean heap sometimes fails (too flat): then one angle and no CI
        assert d["ci95"][0] <= d["mean"] <= d["ci95"][1]
        assert d["relative_error"] == pytest.approx(abs(d["mean"] - 14.0) / 14.0)
    assert "not that they are the answer" in d["sentence"]


def test_a_free_parameter_gets_the_measured_tests_that_pin_it_in_the_fewest_runs():
    """The advice comes from the measured table (calibration.waves.information), ranked by the CPU time it takes
    (runs x a run's CPU), and never suggests what is already matched; a parameter the matched measurement already
    moves is 'free even with' it."""
    from calibration.bench_tests import bench_test, informative_readings
    from calibration.waves.identifiability import identifiability_text
    from calibration.waves.information import best_measurements, measurement_advice
    readings = informative_readings()
    RUNS_FOR_A_TENTH = {m: info.runs_for_a_tenth for m, info in readings.items()}
    CPU_S_A_RUN = {rig: bench_test(rig).cpu_s_a_run for rig, _ in readings}
    best = best_measurements("bean_bean.rolling_friction")
    cost = [b[2] * CPU_S_A_RUN[b[0]] for b in best]
    assert cost == sorted(cost)
    assert best[0][:2] == min((m for m, r in RUNS_FOR_A_TENTH.items() if "bean_bean.rolling_friction" in r),
                              key=lambda m: RUNS_FOR_A_TENTH[m]["bean_bean.rolling_friction"] * CPU_S_A_RUN[m[0]])
    skipped = best_measurements("bean_bean.rolling_friction", used={best[0][:2]})
    assert best[0][:2] not in [b[:2] for b in skipped]
    assert "CPU-min) pin a tenth of its box" in measurement_advice("bean_bean.static_friction")
    bounds = np.array([[0.34, 0.52], [0.3, 0.6], [0.065, 0.125]])
    keys = ("bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction")
    ranges = {k: list(b) for k, b in zip(keys, bounds)}
    sentences, _ = identifiability_text([], ranges, bounds, used={("repose", "repose_deg"),
                                                                  ("repose", "bulk_density_kg_m3")})
    assert all("even with the poured bulk density" in s for s in sentences)


def test_the_waves_match_a_heaps_other_readings_and_a_silo_beside_its_angle():
    """Measurement rows of a heap's bulk density and lift signal and of a silo's flow rate become matched tests of
    their own (a heap row first: the primary target, replacing the experiment's bench angle), each with its rig
    and runs a point; an observable the bench cannot read is refused, naming it."""
    from calibration import Condition, MeasurementSet
    from calibration.bench_tests import waves_rigs
    from calibration.errors import InputError
    from calibration.waves.targets import matched_tests
    RUNS_PER_POINT = waves_rigs()
    heap, silo = Condition("repose", ()), Condition("hopper", ())
    meas = MeasurementSet({(silo, "flow_rate_g_s"): np.array([150.0, 156.0, 147.0]),
                           (heap, "repose_deg"): np.array([31.0, 31.5, 30.9]),
                           (heap, "bulk_density_kg_m3"): np.array([780.0, 784.0, 779.0]),
                           (heap, "lift_90_out_mm"): np.array([61.0, 63.0, 60.0])}, "bench")
    tests = matched_tests(Experiment.paper(), TINY_REPOSE, meas)
    assert [(t.rig.name, t.observable) for t in tests][0][0] == "repose"
    assert {(t.rig.name, t.observable) for t in tests} == {("repose", "repose_deg"), ("repose", "bulk_density_kg_m3"),
                                                           ("repose", "lift_90_out_mm"), ("hopper", "flow_rate_g_s")}
    assert all(t.runs_per_point == RUNS_PER_POINT[t.rig.name] for t in tests)
    density = next(t for t in tests if t.observable == "bulk_density_kg_m3")
    assert density.target.log and density.target.value == pytest.approx(781.0)
    with pytest.raises(InputError, match="repose_particles_deg"):
        matched_tests(Experiment.paper(), TINY_REPOSE,
                      MeasurementSet({(heap, "repose_particles_deg"): np.array([30.0, 31.0])}, "bench"))


@pytest.mark.slow  # a whole pipeline on tiny heaps
def test_waves_with_a_bed_roll_narrow_the_rolling_friction_the_heap_leaves_free(tmp_path, capsys):
    """The bean-bean rolling test in the joint match (issue 44): a virtual lab's bed drops and bed rolls (a bean timed
    over its first 30 mm down a 35 deg bed of glued 12-sphere beans), 20 replicates each, made at (0.45, 0.50,
    0.10), with 30-bean heaps that pin nothing. The roll moves with rolling friction, a third as much with static
    friction and not with restitution (bench/bench_bean_bean_tests.py), so the set must keep the truth, make rolling
    friction the direction it pins best (weight >= 0.8 of a unit direction; the bed drop alone pins restitution
    alone: 1.00 e - 0.007 mu_r) with static friction a minor part of it (< 0.35), narrow rolling friction's own
    range (under 90 % of its box), leave static friction free and leave less of the box than the bed drop alone
    (0.537). Measured with the 30 mm mark (2026-12-25): 30.4 % of the box, rolling friction 0.068-0.113 (75 %),
    pinned best 0.97 mu_r - 0.23 mu_s - 0.10 e. Over 40 mm (a day) it was 52.1 % with restitution first
    (0.97 e - 0.22 mu_r) and rolling friction not narrowed, over 150 mm 49 % (0.95 e - 0.30 mu_r)."""
    from beans import ContactPair, ContactParams
    from calibration import Condition, Runner, fake_lab
    from calibration.data.measurements import write_measurements
    runner = Runner(tmp_path / "cache", jobs=2, progress=False)
    truth = ContactParams(ContactPair(0.45, 0.50, 0.10), ContactPair(*(STEEL[k] for k in STEEL)))
    conds = [Condition("bed_drop", (("bed_size_mm", 30.0), ("drop_height_mm", 360.0))), Condition("bed_roll", ())]
    lab = fake_lab(truth, conds, runner, repeats=20, seed=3)
    assert lab.failed_runs == 0
    csv = tmp_path / "bed.csv"
    write_measurements(lab.rows(), csv)
    exp = tmp_path / "exp.toml"
    from importlib import resources
    exp.write_text(resources.files("beancal_assets").joinpath("paper.toml").read_text()
                   .replace("repose_deg = 31.28", "repose_deg = 14.0"))
    code = main(["calibrate", "bean", str(exp), "--method", "waves", "--preset", "smoke", "--measurements", str(csv),
                 "--out", str(tmp_path / "J"), "--runs-per-point", "bed_drop=4", "--runs-per-point", "bed_roll=8", "--jobs", "2",
                 "--cache", str(tmp_path / "cache"), "--no-progress", "--json"])
    assert code == 0
    j = json.loads(capsys.readouterr().out)
    ranges = j["set"]["ranges"]
    for key, value in zip(("bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction"),
                          (0.45, 0.50, 0.10)):
        assert ranges[key][0] <= value <= ranges[key][1], key
    assert j["set"]["fraction"] < 0.537         # the bed drop alone (the test above, same lab seed)
    saved = json.loads((tmp_path / "J" / "bean-calibration.json").read_text())
    narrowest = saved["identifiability"]["axes"][0]["direction"]
    assert abs(narrowest["bean_bean.rolling_friction"]) >= 0.8 and abs(narrowest["bean_bean.static_friction"]) < 0.35
    lo, hi = ranges["bean_bean.rolling_friction"]
    assert hi - lo < 0.9 * (0.125 - 0.065)
    lo, hi = ranges["bean_bean.static_friction"]
    assert hi - lo > 0.9 * (0.6 - 0.3)
