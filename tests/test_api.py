"""The notebook API: one import gives every stage, results are typed values with ``to_dict``, parameters are taken
as ``ContactParams`` or dotted keys alike. Small worlds: a one-sphere bean dropped 50 mm."""
import calibration
from calibration import ContactParams, Runner, build, paper_params, repeat, sweep
from calibration.data.params import bean_bean_base

SPHERE = {"bean.length_mm": "6", "bean.width_mm": "6", "bean.thickness_mm": "6", "bean.n_spheres": "1",
          "drop_height_mm": "50"}


def test_one_import_gives_every_stage():
    missing = [name for name in calibration.__all__ if not hasattr(calibration, name)]
    assert not missing
    for name in ("calibrate_steel", "calibrate_bean", "calibrate_bean_waves", "reproduce", "rsm_fit", "compare",
                 "diagnose", "fake_lab", "sweep", "repeat", "bean_report", "measure_repose_angle", "EFFECTS",
                 "paper_params", "paper_measurements", "load_params", "summarize", "IMPLAUSIBILITY_CUTOFF"):
        assert name in calibration.__all__, name


def test_python_values_and_command_line_text_build_the_same_run():
    typed = {"bean.length_mm": 6.0, "bean.width_mm": 6, "bean.thickness_mm": 6.0, "bean.n_spheres": 1,
             "drop_height_mm": 50.0, "bean_steel.restitution": 0.445}
    assert build("drop", typed) == build("drop", {**SPHERE, "bean_steel.restitution": "0.445"})


def test_sweep_and_repeat_return_typed_results(tmp_path):
    runner = Runner(tmp_path / "cache", jobs=1, progress=False)
    done = sweep("drop", [("bean_steel.restitution", [0.4, 0.5])], SPHERE, runner, repeats=2)
    summary = done.to_dict()
    assert summary["runs"] == 4 == len(done.runs.observations) and len(summary["points"]) == 2
    # The rebound grows with restitution (a one-sphere drop: e^2 H to within the engine's few per cent).
    low, high = (p["rebound_mm"]["mean"] for p in summary["points"])
    assert low < high
    rig, params = build("drop", SPHERE)
    rep = repeat(rig, params, [0, 1], runner)
    assert rep.to_dict()["seeds"] == [0, 1] and len(rep.observations) == 2 and not rep.save_heap(tmp_path / "h.csv")


def test_bean_bean_base_takes_params_or_dotted_keys():
    """A bean-bean calibration starts from the bean-steel values however they are given; bean-bean values in a
    ContactParams are not carried in (the calibration sets them)."""
    params = paper_params().with_values({"bean_bean.restitution": 0.2})
    as_keys = {k: v for k, v in params.as_dict().items() if k.startswith("bean_steel.")}
    base = bean_bean_base(params)
    assert isinstance(base, ContactParams) and base == bean_bean_base(as_keys)
    assert base.bean_steel == params.bean_steel and base.bean_bean.restitution != 0.2
