"""Inputs refused clearly and early, outputs valid always: JSON with null where a number is missing, bad experiment
files and unwritable outputs refused before any run, spreadsheet CSVs read, rig-specific --set on mixed
measurements, impossible beans. Small worlds: a one-sphere bean."""
import json

import numpy as np
import pytest

from beans import BeanSpec, ContactPair, ContactParams
from calibration.cli import main
from calibration.data.jsonio import dumps

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
PARAMS = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.0, 0.0))


def test_json_has_null_where_a_number_is_missing():
    text = dumps({"ci": [float("nan"), float("inf")], "x": np.float64(1.5), "n": np.int64(2)})
    assert json.loads(text) == {"ci": [None, None], "x": 1.5, "n": 2}
    with pytest.raises(TypeError):
        dumps({"what": object()})

def test_compare_json_with_one_replicate_is_valid_and_says_why(tmp_path, capsys):
    meas = tmp_path / "m.csv"
    meas.write_text("rig,observable,value,replicate,drop_height_mm\ndrop,rebound_mm,12.5,1,50\n")
    params = tmp_path / "p.json"
    params.write_text(json.dumps({"bean_steel.restitution": 0.5, "bean_steel.static_friction": 0.0,
                                  "bean_steel.rolling_friction": 0.0}))
    sphere = [a for k in ("length_mm", "width_mm", "thickness_mm") for a in ("--set", f"bean.{k}=6")]
    assert main(["compare", str(meas), "--params", str(params), "--repeats", "2", "--json", "--no-progress",
                 "--set", "bean.n_spheres=1", *sphere]) == 0
    out = json.loads(capsys.readouterr().out)  # strict JSON: NaN would not parse in most readers
    assert out["conditions"][0]["measured_ci95"] == [None, None]
    assert any("one measured replicate" in n for n in out["notes"])

# -- item 8: the experiment file is checked whole before any run -------------------------------------------------
@pytest.mark.parametrize("edit,needle", [
    ('rebound_mm = nan', "'bench.drop.rebound_mm' = nan: must be a finite number"),
    ('rebound_mm = 0', "'bench.drop.rebound_mm' = 0: must be > 0"),
    ('rebound_mm = [71.0]', "'bench.drop.rebound_mm' = [71.0]: must be a finite number"),
    ('[calibration.bean_steel.restitution]\nlevels = 2', "levels = 2: must be an integer in 3-50"),
    ('[calibration.bean_steel.restitution]\nlevels = 1000000000', "levels = 1000000000: must be an integer in 3-50"),
    ('[calibration.bean_steel.rolling_friction]\nrepeats = 5000', "repeats = 5000: must be an integer in 1-100"),
    # What no bench could measure, and setups outside the rigs' own ranges (issue 26): before any run.
    ('rebound_mm = 500', "[bench.drop]: rebound_mm = 500 is not a measurement that bench could make: it must be >= 0 "
                         "and <= 360"),
    ('slide_angle_deg = 95', "[bench.slide]: slide_angle_deg = 95 is not a measurement that bench could make: it "
                             "must be > 0 and < 90"),
    ("incline_deg = 89", "[bench.roll]: roll.incline_deg = 89.0: must lie in [5.0, 60.0]"),
    ("drop_height_mm = 6000", "[bench.drop]: drop.drop_height_mm = 6000.0: must lie in [5.0, 5000.0]"),
    ('[calibration.bean_steel.restitution]\nlevls = 5', "unknown key levls"),
    ('[calibration.bean_steel.restitutoin]\nlevels = 5', "restitutoin] is not a parameter"),
    ('[calibration.bean_steel.restitution]\nrange = 5', "range = 5: must be [low, high]"),
    ('[calibration.bean_steel.restitution]\nrange = [0.6, 1.2]', "must satisfy 0 < low < high <= 1"),
])
def test_calibrate_steel_rejects_a_bad_experiment_before_any_run(tmp_path, capsys, edit, needle, monkeypatch):
    import calibration.paper.steel as sf
    base = ("[bench.drop]\ndrop_height_mm = 360\nrebound_mm = 71.0\n[bench.slide]\nslide_angle_deg = 24.15\n"
            "[bench.roll]\nincline_deg = 30\nrelease_mm = 50\nroll_distance_mm = 237.2\n")
    key = edit.split(" = ")[0]
    text = (base.replace(next(line for line in base.splitlines() if line.startswith(key + " =")), edit)
            if edit.split(" = ")[0] in base else base + edit + "\n")
    exp = tmp_path / "exp.toml"
    exp.write_text(text)
    monkeypatch.setattr(sf, "calibrate_steel", lambda *a, **k: pytest.fail("runs started on a bad experiment"))
    assert main(["calibrate", "steel", str(exp), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert needle in capsys.readouterr().err

# -- item 9: outputs that cannot be written are bad input, said before computing -----------------------------------
def test_unwritable_outputs_exit_2_before_computing(tmp_path, capsys):
    a_file = tmp_path / "plain.txt"
    a_file.write_text("x")
    cases = [
        (["calibrate", "steel", "--out", str(a_file)], "--out"),
        (["run", "drop", "--cache", str(a_file)], "--cache"),
        (["repose-image", str(a_file), "--annotate", str(tmp_path / "out.txt")], "must end in .png"),
        (["sweep", "drop", "--out", str(a_file / "x.csv")], "--out"),
    ]
    for args, needle in cases:
        assert main([*args, "--no-progress"] if args[0] in ("calibrate", "run", "sweep") else args) == 2, args
        err = capsys.readouterr().err
        assert needle in err and "Traceback" not in err, (args, err)

# -- item 10: a rig-specific --set on mixed measurements applies where the rig has the key -------------------------
def test_rig_specific_set_on_mixed_measurements(tmp_path):
    from calibration.data.measurements import Condition
    from calibration.data.setups import parse_setup_overrides
    overrides = parse_setup_overrides(["drop_height_mm=200", "time_step_s=2.5e-4"])
    drop = Condition("drop", ()).make_rig(overrides)
    roll = Condition("roll", (("release_mm", 25.0),)).make_rig(overrides)  # a TypeError from RollRig before
    assert drop.drop_height_mm == 200.0 and roll.release_mm == 25.0 and roll.time_step_s == 2.5e-4
    with pytest.raises(ValueError, match="time_step_s"):
        Condition("drop", ()).make_rig(parse_setup_overrides(["time_step_s=1"]))

# -- item 14: CSVs as spreadsheets write them ----------------------------------------------------------------------
@pytest.mark.parametrize("text", [
    "\ufeffrig,observable,value,replicate,drop_height_mm\ndrop,rebound_mm,70.5,1,360\n",          # BOM (Excel)
    "rig;observable;value;replicate;drop_height_mm\ndrop;rebound_mm;70,5;1;360\n",                 # ; and 70,5
    "rig\tobservable\tvalue\treplicate\tdrop_height_mm\ndrop\trebound_mm\t70.5\t1\t360\n",          # tabs
])
def test_measurements_from_a_spreadsheet(tmp_path, text):
    from calibration.data.measurements import load_measurements
    path = tmp_path / "m.csv"
    path.write_text(text, encoding="utf-8")
    (cond, obs), values = next(iter(load_measurements(path).groups.items()))
    assert cond.as_dict() == {"drop_height_mm": 360.0} and obs == "rebound_mm" and list(values) == [70.5]

# -- item 7: beans are seed-sized, and the clump check costs the same at any size ---------------------------------
@pytest.mark.parametrize("sets,needle", [
    (["bean.length_mm=1e5"], "bean.length_mm = 100000.0: must lie in [0.5, 60.0] mm"),
    (["bean.length_mm=50", "bean.width_mm=1", "bean.thickness_mm=1"], "at least 1/20 of bean.length_mm"),
    (["bean.thickness_mm=1e-6"], "bean.thickness_mm = 1e-06: must lie in [0.5, 60.0] mm"),
])
def test_impossible_beans_are_bad_input(capsys, sets, needle):
    assert main(["bean", *[a for s in sets for a in ("--set", s)]]) == 2
    assert needle in capsys.readouterr().err
