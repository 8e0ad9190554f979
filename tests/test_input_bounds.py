"""Nothing accepted that a bench could not have measured, and every input fault exit 2 naming the place (issue 26):
measurement CSVs (duplicate columns, physically impossible values, replicate numbers, oversized cells), params
JSON (duplicate keys, number size, nesting, encoding), beans the clump cannot represent, --set numbers, --repeats,
--scheduler, design tables, photos, effect modules; a cache entry that cannot be written keeps the run; a virtual
lab that measured nothing fails. Small worlds: a one-sphere bean, no simulation where none is needed."""
import json
import struct
import zlib

import numpy as np
import pytest

from beans import BeanSpec
from calibration.cli import main

HEADER = "rig,observable,value,replicate,drop_height_mm\n"
SPHERE_SETS = [a for k in ("length_mm", "width_mm", "thickness_mm") for a in ("--set", f"bean.{k}=6")] + \
    ["--set", "bean.n_spheres=1"]
PARAMS = {"bean_steel.restitution": 0.5, "bean_steel.static_friction": 0.0, "bean_steel.rolling_friction": 0.0}


def _compare(tmp_path, csv_text, *extra):
    meas = tmp_path / "m.csv"
    meas.write_text(csv_text)
    params = tmp_path / "p.json"
    params.write_text(json.dumps(PARAMS))
    return main(["compare", str(meas), "--params", str(params), "--repeats", "2", "--no-progress", *SPHERE_SETS,
                 *extra])


@pytest.mark.parametrize("rows,needle", [
    ("drop,rebound_mm,-5,1,360\n", "row 2, column 'value': rebound_mm = -5 is not a measurement a bench could make: "
                                   "it must be >= 0 and <= 360"),
    ("drop,rebound_mm,500,1,360\n", "rebound_mm = 500 is not a measurement a bench could make"),
    ("drop,restitution_eq7,0.4,1,360\n", "'restitution_eq7' is what the model derives or reads from the beans' "
                                         "positions, not a bench reading of rig 'drop'; give what the bench reads: "
                                         "rebound_mm"),
    ("hopper,beans_retained,3.5,1,\n", "beans_retained = 3.5 is not a measurement a bench could make: it must be a "
                                      "whole number"),
    (f"hopper,bulk_density_kg_m3,{BeanSpec().density_kg_m3},1,\n", "is not a measurement a bench could make: it must "
                                                                    "be > 0 and < "),
    ("drop,rebound_mm,1e300,1,360\n", "rebound_mm = 1e+300 is not a measurement"),
    # A silo's flow above a solid column's through its orifice (rho sqrt(g) D^2.5, 1050 g/s at 36 mm): had been data.
    ("hopper,flow_rate_g_s,1e300,1,\n", "flow_rate_g_s = 1e+300 is not a measurement a bench could make: it must be > "
                                       "0 and < 1050.21 (a flow rate below a solid column's through a 36 mm orifice"),
    ("drop,rebound_mm,70,abc,360\n", "row 2, column 'replicate': 'abc' must be a whole number >= 0"),
    ("drop,rebound_mm,70,\u00b2,360\n", "row 2, column 'replicate': '\u00b2' must be a whole number >= 0"),
    ("drop,rebound_mm,70,-1,360\n", "row 2, column 'replicate': '-1' must be a whole number >= 0"),
])
def test_impossible_measurements_are_refused_naming_row_column_value_and_bound(tmp_path, capsys, rows, needle):
    assert _compare(tmp_path, HEADER + rows) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_a_column_given_twice_is_refused_not_shifted(tmp_path, capsys):
    """A spreadsheet with two columns of one name used to shift the values: the replicate read as the rebound."""
    assert _compare(tmp_path, "rig,observable,value,value,replicate,drop_height_mm\ndrop,rebound_mm,70,70,1,360\n") == 2
    assert "column 'value' appears twice in the header (columns 3 and 4)" in capsys.readouterr().err
    assert _compare(tmp_path, "rig,observable,value,drop_height_mm,drop_height_mm\ndrop,rebound_mm,70,360,200\n") == 2
    assert "column 'drop_height_mm' appears twice" in capsys.readouterr().err


def test_oversized_cells_and_extra_cells_are_refused(tmp_path, capsys):
    assert _compare(tmp_path, HEADER + "drop,rebound_mm,70,1," + "3" * 200_000 + "\n") == 2
    assert "row 2" in capsys.readouterr().err
    assert _compare(tmp_path, HEADER + "drop,rebound_mm,70,1,360,9\n") == 2
    assert "row 2: 6 cells where the header has 5 columns" in capsys.readouterr().err


def test_a_bean_that_did_not_bounce_is_data_and_no_summary_is_nan(tmp_path, capsys):
    """Zero rebounds are legal (a bean that did not bounce); a relative error against a mean of 0 is undefined, so it
    is null and left out of the RMS, never NaN."""
    assert _compare(tmp_path, HEADER + "drop,rebound_mm,0,1,50\ndrop,rebound_mm,0,2,50\n", "--json") == 0
    out = json.loads(capsys.readouterr().out)
    assert out["conditions"][0]["relative_error"] is None and out["rms_relative_error"] is None
    assert "nan" not in json.dumps(out).lower()


def test_one_replicate_is_printed_with_its_n_not_a_nan_interval(tmp_path, capsys):
    assert _compare(tmp_path, HEADER + "drop,rebound_mm,12.5,1,50\n") == 0
    out = capsys.readouterr().out
    assert "12.5 (n 1)" in out and "nan" not in out


@pytest.mark.parametrize("text,needle", [
    ('{"bean_steel.restitution": 0.4, "bean_steel.restitution": 0.5}', "key 'bean_steel.restitution' appears twice"),
    ('{"bean_steel.restitution": ' + "9" * 400 + "}", "has more than 30 digits"),
    ("[" * 100_000 + "]" * 100_000, "nested 100000 deep (at most 20)"),
    ('{"bean_steel.restitution": NaN}', "NaN is not a number JSON allows"),
    ('{"bean_steel.restitution": 1e400}', "the number 1e400 is beyond a double's range"),
])
def test_params_json_is_checked_before_it_is_used(tmp_path, capsys, text, needle):
    params = tmp_path / "p.json"
    params.write_text(text)
    meas = tmp_path / "m.csv"
    meas.write_text(HEADER + "drop,rebound_mm,12.5,1,50\n")
    assert main(["compare", str(meas), "--params", str(params), "--no-progress", *SPHERE_SETS]) == 2
    err = capsys.readouterr().err
    assert needle in err and str(params) in err and "Traceback" not in err


def test_a_params_file_that_is_not_utf8_is_named(tmp_path, capsys):
    params = tmp_path / "latin.json"
    params.write_bytes('{"bean_steel.restitution": 0.4, "note": "caf\u00e9"}'.encode("latin-1"))
    assert main(["fake-lab", "--params", str(params), "--effect", "none", "--conditions", "x.csv", "--out",
                 str(tmp_path / "o.csv"), "--no-progress"]) == 2
    assert f"params file {str(params)!r}: not UTF-8 text" in capsys.readouterr().err


@pytest.mark.parametrize("args,needle", [
    (["bean", "--set", "bean.length_mm=60", "--set", "bean.width_mm=3", "--set", "bean.thickness_mm=3"],
     "bean 60 x 3 x 3 mm with 12 spheres cannot be built: fit_clump: the clump of 12 spheres has no cross-section"),
    (["run", "drop", "--set", "bean.length_mm=0.5", "--set", "bean.width_mm=0.5", "--set", "bean.thickness_mm=0.5"],
     "bean 0.5 x 0.5 x 0.5 mm with 12 spheres cannot be built"),
    (["run", "drop", "--set", "bean_steel.restitution=0.4_5"], "bean_steel.restitution = '0.4_5': must be a number"),
    (["run", "drop", "--repeats", "99999999999"], "--repeats = 99999999999: must be an integer in 1-1000"),
    (["run", "drop", "--scheduler", "garbage"], "--scheduler = 'garbage': must be a dask.distributed address"),
])
def test_input_faults_are_exit_2_before_any_run(capsys, args, needle):
    assert main([*args, "--no-progress"] if args[0] == "run" else args) == 2
    err = capsys.readouterr().err
    assert needle in err and "failed unexpectedly" not in err


def test_a_bad_scheduler_is_refused_even_when_every_run_is_cached(tmp_path, capsys):
    cache = ["--cache", str(tmp_path / "c"), "--no-progress", *SPHERE_SETS, "--set", "drop_height_mm=50"]
    assert main(["run", "drop", "--repeats", "1", *cache]) == 0
    capsys.readouterr()
    assert main(["run", "drop", "--repeats", "1", "--scheduler", "not-an-address", *cache]) == 2


@pytest.mark.parametrize("table,needle", [
    ("A,B,y\n1,1,5\n2,1,5\n1,2,5\n2,2,5\n3,3,5\n0,0,5\n", "response 'y' is 5 in every row"),
    ("A,B,y\n1,1,5\n2,1,nan\n1,2,5\n2,2,5\n3,3,5\n0,0,5\n", "row 3, column 'y': 'nan' is not a finite number"),
])
def test_rsm_fit_refuses_a_table_it_cannot_fit_naming_it(tmp_path, capsys, table, needle):
    path = tmp_path / "t.csv"
    path.write_text(table)
    assert main(["rsm", "fit", str(path), "--factors", "A,B", "--response", "y"]) == 2
    assert needle in capsys.readouterr().err


def _png(width: int, height: int) -> bytes:
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\x00" * 10)) + chunk(b"IEND", b""))


def test_a_photo_claiming_gigapixels_is_refused_before_decoding(tmp_path, capsys):
    photo = tmp_path / "huge.png"
    photo.write_bytes(_png(100_000, 100_000))
    assert main(["repose-image", str(photo)]) == 2
    assert "its header claims 100000 x 100000 pixels" in capsys.readouterr().err


@pytest.mark.parametrize("row", ["0", "9", "-1", "201"])
def test_a_base_row_outside_the_photo_is_refused_before_either_reading(tmp_path, capsys, row):
    """--base-row 0 had ended in an OpenCV assertion (exit 1): the texture reading cropped the photo at it before
    the brightness reading checked it. One check now comes first (rigs.image.check_base_row)."""
    import cv2
    img = np.zeros((200, 300, 3), np.uint8)
    cv2.circle(img, (150, 190), 80, (255, 255, 255), -1)
    photo = tmp_path / "heap.png"
    cv2.imwrite(str(photo), img)
    assert main(["repose-image", str(photo), "--base-row", row]) == 2
    assert f"base row {row}: must be a whole number of pixels in 10-200" in capsys.readouterr().err


@pytest.mark.parametrize("body,needle", [
    ("import sys\nsys.exit(0)\n", "failed to load: SystemExit: 0"),
    ("raise KeyboardInterrupt\n", "failed to load: KeyboardInterrupt"),
    ("1/0\n", "failed to load: ZeroDivisionError: division by zero"),
])
def test_an_effect_module_that_raises_anything_while_loading_is_bad_input(tmp_path, capsys, body, needle):
    module = tmp_path / "mine.py"
    module.write_text(body)
    assert main(["effects", "--effect-module", str(module)]) == 2
    err = capsys.readouterr().err
    assert needle in err and str(module) in err and "interrupted" not in err


def test_an_effect_module_must_be_python_and_help_says_it_is_code(tmp_path, capsys):
    module = tmp_path / "mine.txt"
    module.write_text("pass\n")
    assert main(["effects", "--effect-module", str(module)]) == 2
    assert "must be a Python file ending in .py" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["effects", "--help"])
    assert "runs it with your rights" in " ".join(capsys.readouterr().out.split())


def test_a_cache_entry_that_cannot_be_written_keeps_the_run(tmp_path, caplog):
    from calibration.data.setups import build
    from calibration.run.runner import Runner, RunSpec
    rig, params = build("drop", {"bean.length_mm": 6, "bean.width_mm": 6, "bean.thickness_mm": 6, "bean.n_spheres": 1,
                                 "drop_height_mm": 50})
    spec = RunSpec.of(rig, params, 0)
    runner = Runner(tmp_path / "cache", jobs=1, progress=False)
    key = spec.key()
    runner.cache._path(key).mkdir(parents=True)  # a folder where the entry goes
    with caplog.at_level("WARNING", logger="beancal"):
        runs = runner.run([spec])
    assert runs.observations[0].ok and runs.computed == 1
    assert "could not store a run" in caplog.text


def test_a_virtual_lab_that_measured_nothing_fails_and_writes_nothing(tmp_path, capsys):
    module = tmp_path / "broken.py"
    module.write_text("from beans.effects import Effect, EffectParameter\n\nclass Broken(Effect):\n"
                      "    name = 'broken_on_step'\n    summary = explanation = reference = 'test'\n"
                      "    strength = 'k'\n    parameters = {'k': EffectParameter('1', 0.0, 1.0, 0.5, 'strength')}\n\n"
                      "    def before_step(self, world):\n        raise RuntimeError('my bug')\n")
    conditions = tmp_path / "c.csv"
    conditions.write_text("rig,drop_height_mm\ndrop,50\n")
    params = tmp_path / "p.json"
    params.write_text(json.dumps(PARAMS))
    out = tmp_path / "lab.csv"
    code = main(["fake-lab", "--params", str(params), "--effect", "broken_on_step:k=0.5", "--conditions",
                 str(conditions), "--out", str(out), "--repeats", "2", "--effect-module", str(module), "--no-progress",
                 "--jobs", "1", *SPHERE_SETS])
    assert code == 1 and not out.exists()
    assert "virtual lab: every one of its 2 runs failed, so it measured nothing" in capsys.readouterr().err


@pytest.mark.parametrize("edit,needle", [
    ("repose_deg = 31.28", "repose_deg = 95"),
    ("n_seeds = 1000", "n_seeds = 3"),
])
def test_a_bean_bean_experiment_is_checked_before_any_heap(tmp_path, capsys, monkeypatch, edit, needle):
    from importlib import resources
    text = resources.files("beancal_assets").joinpath("paper.toml").read_text()
    assert edit in text
    exp = tmp_path / "exp.toml"
    exp.write_text(text.replace(edit, needle))
    import calibration.run.runner as runner_module
    monkeypatch.setattr(runner_module.Runner, "run", lambda *a, **k: pytest.fail("heaps started on a bad experiment"))
    for method in ("paper", "waves"):
        assert main(["calibrate", "bean", str(exp), "--method", method, "--out", str(tmp_path / method),
                     "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert "[bench.repose]" in err and str(exp) in err, err


def test_a_bean_bean_check_of_too_many_heaps_is_refused_before_any_run(tmp_path, capsys, monkeypatch):
    import calibration.run.runner as runner_module
    monkeypatch.setattr(runner_module.Runner, "run", lambda *a, **k: pytest.fail("runs started on bad input"))
    assert main(["reproduce", "--bean-bean-check", "99", "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "--bean-bean-check = 99: must be a number of heaps in 1-50" in capsys.readouterr().err
    # The default method's bean-bean half is the check: no heaps is not a check.
    assert main(["reproduce", "--bean-bean-check", "0", "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "--bean-bean-check = 0: must be a number of heaps in 1-50 with --method check" in capsys.readouterr().err
    assert main(["reproduce", "--method", "waves", "--bean-bean-check", "51", "--out", str(tmp_path / "o"),
                 "--no-progress"]) == 2
    assert "--bean-bean-check = 51: must be a number of heaps in 0-50" in capsys.readouterr().err


def test_a_replicate_numbered_from_0_is_a_label_like_any_other(tmp_path):
    """Scripts number replicates from 0: such a file reads as the same measurements as one numbered from 1."""
    from calibration.data.measurements import load_measurements
    folder = tmp_path
    (folder / "zero.csv").write_text(HEADER + "drop,rebound_mm,70,0,360\ndrop,rebound_mm,72,1,360\n")
    (folder / "one.csv").write_text(HEADER + "drop,rebound_mm,70,1,360\ndrop,rebound_mm,72,2,360\n")
    zero, one = load_measurements(folder / "zero.csv"), load_measurements(folder / "one.csv")
    assert [list(v) for v in zero.groups.values()] == [list(v) for v in one.groups.values()] == [[70.0, 72.0]]


@pytest.mark.parametrize("args", [
    ["compare", "{d}", "--params", "{p}"], ["compare", "{m}", "--params", "{d}"], ["repose-image", "{d}"],
    ["calibrate", "steel", "{d}"], ["fake-lab", "--params", "{p}", "--effect", "none", "--conditions", "{d}",
                                    "--out", "{o}"],
])
def test_a_folder_where_a_file_is_expected_is_called_a_folder(tmp_path, capsys, args):
    (tmp_path / "p.json").write_text('{"bean_steel.restitution": 0.5}')
    (tmp_path / "m.csv").write_text(HEADER + "drop,rebound_mm,70,1,360\n")
    names = {"d": str(tmp_path), "p": str(tmp_path / "p.json"), "m": str(tmp_path / "m.csv"), "o": str(tmp_path / "o.csv")}
    assert main([a.format(**names) for a in args]) == 2
    assert f"{str(tmp_path)!r}: is a folder; give the file in it" in capsys.readouterr().err


ONE_SPHERE_ARGS = ["--set", "bean.n_spheres=1", "--set", "bean.length_mm=6", "--set", "bean.width_mm=6",
                   "--set", "bean.thickness_mm=6", "--no-progress"]


def test_a_params_file_says_what_it_sets_and_what_was_filled(tmp_path, capsys):
    """The one rule (calibration/data/params.py): a key the file lacks takes the paper's calibrated value, and the
    command says so first; `compare m.csv --params {}` had reported the paper's model as "the model" without a
    word. The keys named are the ones the measured tests use (a drop: the three bean-steel ones)."""
    meas = tmp_path / "m.csv"
    meas.write_text(HEADER + "drop,rebound_mm,70,1,360\ndrop,rebound_mm,72,2,360\n")
    empty, partial, full = tmp_path / "e.json", tmp_path / "p.json", tmp_path / "f.json"
    empty.write_text("{}")
    partial.write_text('{"bean_steel.restitution": 0.5}')
    full.write_text('{"bean_steel.restitution": 0.5, "bean_steel.static_friction": 0.45, '
                    '"bean_steel.rolling_friction": 0.05}')
    assert main(["compare", str(meas), "--params", str(empty), "--repeats", "2", *ONE_SPHERE_ARGS]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("params: 3 of the 3 contact keys these tests use are not in the file")
    assert main(["compare", str(meas), "--params", str(partial), "--repeats", "2", "--json", *ONE_SPHERE_ARGS]) == 0
    source = json.loads(capsys.readouterr().out)["params_source"]
    assert source["bean_steel.restitution"] == "the file p.json"
    assert source["bean_steel.static_friction"].startswith("the paper's calibrated value")
    assert set(source) == {"bean_steel.restitution", "bean_steel.static_friction", "bean_steel.rolling_friction"}
    assert main(["compare", str(meas), "--params", str(full), "--repeats", "2", *ONE_SPHERE_ARGS]) == 0
    assert not capsys.readouterr().out.startswith("params:")
    conditions = tmp_path / "c.csv"
    conditions.write_text("rig,drop_height_mm\ndrop,200\n")
    assert main(["fake-lab", "--params", str(partial), "--effect", "none", "--conditions", str(conditions),
                 "--repeats", "2", "--out", str(tmp_path / "o.csv"), *ONE_SPHERE_ARGS]) == 0
    assert capsys.readouterr().out.startswith("params: 2 of the 3 contact keys")


def test_a_bean_bean_test_needs_the_bean_bean_keys_too(tmp_path):
    from calibration.data.params import FILLED, params_source
    f = tmp_path / "p.json"
    f.write_text('{"bean_steel.restitution": 0.5, "bean_bean.restitution": 0.4}')
    source = params_source(f, {"bed_drop"})
    assert len(source) == 6 and source["bean_bean.restitution"] == "the file p.json"
    assert sum(v == FILLED for v in source.values()) == 4


@pytest.mark.parametrize("body,needle", [
    ("calibration = 5\n", "calibration = 5 is a number; it must be a table ([calibration]"),
    ("[calibration]\nbean_steel = 5\n", "calibration.bean_steel = 5 is a number; it must be a table"),
    ("[calibration.bean_steel]\nrestitution = 0.5\n", "calibration.bean_steel.restitution = 0.5 is a number; it must "
                                                      "be a table ([calibration.bean_steel.restitution]"),
    ("[calibration.bean_bean]\nsteepest_ascent = \"x\"\n", "calibration.bean_bean.steepest_ascent = 'x' is text"),
    ("[bean]\nsize = [1, 2]\n", "bean.size = [1, 2] is a list; it must be a table"),
])
def test_an_experiment_file_is_checked_by_type_before_any_run(tmp_path, capsys, body, needle):
    """Experiment files are checked table by table (calibration/data/experiment.py TABLES) as they are read:
    `calibration = 5` had started the calibration and `[calibration] bean_steel = 5` ended in a TypeError (exit 1)."""
    f = tmp_path / "e.toml"
    f.write_text(body + "[bench.drop]\nrebound_mm = 71\ndrop_height_mm = 360\n")
    assert main(["calibrate", "steel", str(f), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert needle in capsys.readouterr().err


@pytest.mark.parametrize("args,needle", [
    (["bed_slide", "--set", "n_beans=25", "--set", "bed_size_mm=30", "--set", "sled_layout=grid", "--set",
      "sled_axis=across"], "a sled of 25 beans needs a bed of at least 71 mm"),
    # The default sled is a line down the slope: 25 beans end to end (12.76 mm apiece) and one bed bean's offset.
    (["bed_slide", "--set", "n_beans=25", "--set", "bed_size_mm=30"],
     "a sled of 25 beans needs a bed of at least 330 mm"),
    (["bed_drop", "--set", "bed_size_mm=30", "--set", "bean.length_mm=40", "--set", "bean.width_mm=20",
      "--set", "bean.thickness_mm=15"], "must be at least three bean lengths (120 mm for a 40 mm bean)"),
    (["hopper", "--set", "orifice_diameter_mm=6"], "orifice_diameter_mm = 6: must exceed the bean's width (6.07 mm)"),
    (["hopper", "--set", "silo_diameter_mm=60", "--set", "orifice_diameter_mm=40", "--set", "bean.length_mm=40",
      "--set", "bean.width_mm=20", "--set", "bean.thickness_mm=15"],
     "silo_diameter_mm = 60: must be at least two bean lengths (80 mm)"),
])
def test_a_rig_no_bench_could_build_is_refused_before_any_run(capsys, args, needle):
    """Each bed rig and the silo check their geometry as a whole (rigs/bed_slide.py sled_span_mm: the sled's glued
    grid and its seeded offset; rigs/drop.py: three bean lengths of bed; rigs/hopper.py: a bean through the orifice
    end-on, across the silo), issue 47 item 2: each had given a number or a failed run."""
    assert main(["run", *args]) == 2
    assert needle in capsys.readouterr().err


def test_every_key_of_every_rig_refuses_a_hostile_value_naming_the_key():
    """Issue 47 item 6, the sweep kept as a test: each setup, bean and contact key of each rig, given nan, +-inf,
    -1e300, 1e300, text or nothing, is refused by the builder every command uses with a ValueError that names the
    key (never another exception, never a rig). Its first run found seven keys that took 1e300 (the frictions,
    the bean's density and seed weight, the heap's solver residual): each has its bound now."""
    from calibration.data.setups import build, key_help
    from rigs import RIGS
    for rig in sorted(RIGS):
        for key in key_help(rig):
            for value in ("nan", "inf", "-inf", "-1e300", "1e300", "abc", ""):
                try:
                    build(rig, {key: value})
                except ValueError as exc:
                    assert key.split(".")[-1] in str(exc), (rig, key, value, str(exc))
                    continue
                raise AssertionError(f"{rig}: {key} = {value} built a rig")


def test_a_seed_weight_denser_than_any_solid_is_refused_and_the_papers_is_not():
    from beans import BeanSpec
    BeanSpec(mass_source="thousand_seed_weight")            # 249.2 g: 1490 kg/m^3 over the ellipsoid
    with pytest.raises(ValueError, match="denser than any solid .* at most 3777 g"):
        BeanSpec(thousand_seed_weight_g=5000.0, mass_source="thousand_seed_weight")
    BeanSpec(thousand_seed_weight_g=5000.0)                 # unused (the mass from density): its own bound only
