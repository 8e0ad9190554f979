"""Nothing silently wrong from the run cache, valid JSON always, clear failures instead of hangs (issue 16 items
1, 2, 5, 6, 11). Small worlds: a one-sphere bean dropped 50 mm."""
import json
from pathlib import Path

import numpy as np
import pytest

from beans import BeanSpec, ContactPair, ContactParams, build_bean_model
from calibration.cli import main
from calibration.data.jsonio import dumps
from calibration.run.runner import RunCache, Runner, RunSpec, grid_specs
from rigs import DropRig, SimulationFailure

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
PARAMS = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.0, 0.0))


def _spec():
    return grid_specs(DropRig(bean=SPHERE, drop_height_mm=50.0), PARAMS, [{}], repeats=1)[0]


def test_the_key_follows_effect_module_content_and_the_code(tmp_path, monkeypatch):
    module = tmp_path / "my_effect.py"
    module.write_text("X = 1\n")
    spec = RunSpec(**{**_spec().__dict__, "effect_modules": (str(module),)})
    before = spec.key()
    module.write_text("X = 2  # an edited effect must not be served the old runs\n")
    assert spec.key() != before
    import calibration.run.spec as spec_module
    plain = _spec().key()
    monkeypatch.setattr(spec_module, "code_fingerprint", lambda: "other code")
    assert _spec().key() != plain  # a cache made by other code of beans/ or rigs/ is not served


@pytest.mark.parametrize("tamper", ["value", "shape", "another_run", "truncated"])
def test_an_untrustworthy_cache_entry_is_recomputed(tmp_path, tamper):
    cache = RunCache(tmp_path / "cache")
    spec = _spec()
    first = Runner(cache, jobs=1, progress=False).run([spec]).observations[0]
    path = cache._path(spec.key())
    entry = json.loads(path.read_text())
    if tamper == "value":       # an edit: the checksum no longer matches
        entry["observation"]["values"]["rebound_mm"] = 9999.0
        path.write_text(json.dumps(entry))
    elif tamper == "shape":     # the right name, a wrong shape
        path.write_text(json.dumps({"status": "ok"}))
    elif tamper == "another_run":  # a consistent entry, but of another seed
        other = Runner(RunCache(tmp_path / "other"), jobs=1, progress=False).run(
            [RunSpec(**{**spec.__dict__, "seed": 5})]).observations[0]
        from calibration.run.cache import _payload_digest
        obs = other.as_dict()
        path.write_text(json.dumps({"key": spec.key(), "sha256": _payload_digest(obs), "observation": obs}))
    else:
        path.write_text(path.read_text()[:40])
    again = Runner(cache, jobs=1, progress=False).run([spec])
    assert (again.computed, again.cached, cache.rejected) == (1, 0, 1)
    assert again.observations[0].values == first.values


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


def test_a_bean_that_cannot_fit_the_tube_fails_the_run_instead_of_hanging():
    from rigs.packing import fill_cylinder
    big = build_bean_model(BeanSpec(length_mm=16.0, width_mm=16.0, thickness_mm=16.0, n_spheres=1))
    with pytest.raises(SimulationFailure, match="the packing failed: no bean could be placed inside the 15 mm tube"):
        fill_cylinder(big, np.random.default_rng(0), 10, 15.0)


def test_a_heap_too_low_to_have_flanks_is_a_failed_run():
    """Issue 16 item 4: 30 beans through a 15 mm tube spread into a layer ~9 mm high (1.6 bean thicknesses, seeds
    0 and 1 when this was written) that used to report 'ok' at 3-5 deg. With the default lowest heap of two bean
    thicknesses (10.8 mm for the default bean) it is a failed run with the heights in its reason; the same heap
    with the limit lowered to one thickness gives its (meaningless) number, so the reason is the height check."""
    from rigs import ReposeRig
    params = ContactParams(bean_bean=ContactPair(0.5, 0.5, 0.05), bean_steel=ContactPair(0.45, 0.45, 0.09))
    setup = dict(n_seeds=30, cylinder_diameter_mm=15.0, fill_s=0.1, lift_speed_mm_s=60.0, renderer="silhouette",
                 image_views=1)
    low = ReposeRig(**setup).run(params, seed=0)
    assert not low.ok and low.values == {}
    assert "too low to have flanks" in low.reason and "less than 2 bean thicknesses (10.8 mm)" in low.reason
    assert ReposeRig(**setup, min_heap_height_beans=1.0).run(params, seed=0).values["heap_height_mm"] < 10.8


def test_no_cluster_is_reached_when_every_run_is_cached_and_a_bad_one_is_bad_input(tmp_path, capsys):
    cache = RunCache(tmp_path / "cache")
    spec = _spec()
    Runner(cache, jobs=1, progress=False).run([spec])
    again = Runner(cache, scheduler="notaurl", progress=False).run([spec])
    assert again.cached == 1
    assert main(["run", "drop", "--repeats", "1", "--scheduler", "notaurl", "--cache", str(tmp_path / "c2"),
                 "--no-progress"]) == 2
    assert "scheduler 'notaurl': cannot reach a dask.distributed scheduler" in capsys.readouterr().err


# -- item 3: rsm fit refuses what it cannot estimate, and scales -------------------------------------------------
def _table(tmp_path, X, y):
    path = tmp_path / "design.csv"
    path.write_text("A,B,C,y\n" + "".join(f"{a},{b},{c},{v}\n" for (a, b, c), v in zip(X, y)))
    return path


@pytest.mark.parametrize("make,needle", [
    (lambda X: np.column_stack([X[:, 0], 2 * X[:, 0], X[:, 2]]), "B, AB, B2, BC are aliased"),
    (lambda X: np.column_stack([X[:, 0], X[:, 1], np.full(len(X), 0.3)]), "C, AC, BC, C2 are aliased"),
    (lambda X: np.repeat(X[:1], len(X), axis=0), "A, B, C, A2, AB, AC, B2, BC, C2 are aliased"),
])
def test_rsm_fit_names_aliased_terms_and_exits_2(tmp_path, capsys, make, needle):
    from rsm import central_composite
    X = central_composite(3, center_points=9)
    y = 1 + X[:, 0] + np.random.default_rng(0).normal(0, 0.1, len(X))
    path = _table(tmp_path, make(X), y)
    assert main(["rsm", "fit", str(path), "--factors", "A,B,C", "--response", "y"]) == 2
    assert needle in capsys.readouterr().err


def test_anova_of_many_runs_needs_no_n_by_n_matrix():
    """60 000 runs: the hat matrix would be 28.8 GB; leverages from a thin QR need 5 MB."""
    from rsm import anova
    rng = np.random.default_rng(1)
    X = rng.random((60_000, 3))
    table = anova(X, X.sum(axis=1) + rng.normal(0, 0.1, len(X)))
    # y = sum(x) + N(0, 0.1): R² = var(sum x) / (var(sum x) + 0.01) = 0.25 / 0.26 (x ~ U(0, 1), var 1/12 each).
    assert table.r2 == pytest.approx(0.25 / 0.26, abs=0.005) and table.r2_pred == pytest.approx(table.r2, abs=1e-3)


# -- item 8: the experiment file is checked whole before any run -------------------------------------------------
@pytest.mark.parametrize("edit,needle", [
    ('rebound_mm = nan', "'bench.drop.rebound_mm' = nan: must be a finite number"),
    ('rebound_mm = 0', "'bench.drop.rebound_mm' = 0: must be > 0"),
    ('rebound_mm = [71.0]', "'bench.drop.rebound_mm' = [71.0]: must be a finite number"),
    ('[calibration.bean_steel.restitution]\nlevels = 2', "levels = 2: must be an integer >= 3"),
    ('[calibration.bean_steel.restitution]\nlevls = 5', "unknown key levls"),
    ('[calibration.bean_steel.restitutoin]\nlevels = 5', "restitutoin] is not a parameter"),
    ('[calibration.bean_steel.restitution]\nrange = 5', "range = 5: must be [low, high]"),
    ('[calibration.bean_steel.restitution]\nrange = [0.6, 1.2]', "must satisfy 0 < low < high <= 1"),
])
def test_calibrate_steel_rejects_a_bad_experiment_before_any_run(tmp_path, capsys, edit, needle, monkeypatch):
    import calibration.paper.steel as sf
    base = ("[bench.drop]\ndrop_height_mm = 360\nrebound_mm = 71.0\n[bench.slide]\nslide_angle_deg = 24.15\n"
            "[bench.roll]\nincline_deg = 30\nrelease_mm = 50\nroll_distance_mm = 237.2\n")
    text = base.replace("rebound_mm = 71.0", edit) if edit.startswith("rebound_mm") else base + edit + "\n"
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
    from calibration.data.measurements import Condition, build_rig
    from calibration.data.setups import parse_setup_overrides
    overrides = parse_setup_overrides(["drop_height_mm=200", "time_step_s=2.5e-4"])
    drop = build_rig(Condition("drop", ()), overrides)
    roll = build_rig(Condition("roll", (("release_mm", 25.0),)), overrides)  # a TypeError from RollRig before
    assert drop.drop_height_mm == 200.0 and roll.release_mm == 25.0 and roll.time_step_s == 2.5e-4
    with pytest.raises(ValueError, match="time_step_s"):
        build_rig(Condition("drop", ()), parse_setup_overrides(["time_step_s=1"]))


# -- item 12: user effects are checked, cannot replace a built-in, and fail a run rather than the command ----------
EFFECT = '''
from beans.effects import Effect, EffectParameter

class Mine(Effect):
    name = "{name}"
    summary = explanation = reference = "test"
    strength = "k"
    parameters = {{"k": EffectParameter("1", {low}, {high}, {default}, "strength")}}

    def before_step(self, world):
        {body}
'''


@pytest.mark.parametrize("fields,needle", [
    (dict(name="mine", low=0.0, high=1.0, default=2.0, body="pass"), "needs low <= default <= high"),
    (dict(name="mine", low=1.0, high=0.0, default=0.5, body="pass"), "needs low <= default <= high"),
    (dict(name="air_drag", low=0.0, high=1.0, default=0.5, body="pass"), "a built-in effect has that name"),
])
def test_bad_user_effects_are_refused(tmp_path, fields, needle):
    from beans.effects import EffectRegistry
    module = tmp_path / "mine.py"
    module.write_text(EFFECT.format(**fields))
    with pytest.raises(ValueError, match=needle):
        EffectRegistry().load_module(module)


def test_an_effect_that_raises_fails_the_run(tmp_path, monkeypatch):
    from beans.effects import REGISTRY
    # The process-wide registry is restored afterwards: later runs must not record (or load) this module.
    monkeypatch.setattr(REGISTRY, "_classes", dict(REGISTRY._classes))
    monkeypatch.setattr(REGISTRY, "modules", list(REGISTRY.modules))
    module = tmp_path / "broken.py"
    module.write_text(EFFECT.format(name="broken_effect", low=0.0, high=1.0, default=0.5,
                                    body="raise RuntimeError('my bug')"))
    REGISTRY.load_module(module)
    obs = DropRig(bean=SPHERE, drop_height_mm=50.0).run(PARAMS.with_values({"effects.broken_effect.k": 0.5}), seed=0)
    assert obs.status == "failed" and "effect 'broken_effect' raised RuntimeError: my bug" in obs.reason


# -- item 14: CSVs as spreadsheets write them ----------------------------------------------------------------------
@pytest.mark.parametrize("text", [
    "\ufeffrig,observable,value,replicate,drop_height_mm\ndrop,rebound_mm,70.5,1,360\n",          # BOM (Excel)
    "rig;observable;value;replicate;drop_height_mm\ndrop;rebound_mm;70,5;1;360\n",                 # ; and 70,5
    "rig\tobservable\tvalue\treplicate\tdrop_height_mm\ndrop\trebound_mm\t70.5\t1\t360\n",          # tabs
])
def test_measurements_from_a_spreadsheet(tmp_path, text):
    from calibration.diagnosis import load_measurements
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


def test_a_large_bean_is_checked_on_a_grid_scaled_to_its_size():
    """A 40 x 20 x 20 mm bean (took > 20 s at a fixed 0.05 mm grid): 200 cells along its length, so its volume
    check is as accurate, relative to its size, as a 10 mm bean's at 0.05 mm (the midpoint rule's error goes
    as (spacing / size)^2: ~0.1 %; the fit itself matches volume to ~0.2 %, hence 1 %)."""
    from beans.clump import union_mass_properties
    model = build_bean_model(BeanSpec(length_mm=40.0, width_mm=20.0, thickness_mm=20.0))
    assert abs(model.fit.quality()["volume_error_pct"]) < 1.0
    # One sphere of radius 10 mm: 4/3 pi r^3 = 4188.8 mm^3 at the size-scaled spacing (0.1 mm).
    volume, _, _ = union_mass_properties(np.zeros((1, 3)), np.array([10.0]))
    assert volume == pytest.approx(4 / 3 * np.pi * 1000, rel=0.002)


WORKERS_THEN_KILLED = """
import os, signal, sys, time
from joblib import Parallel, delayed, parallel_config
from calibration.run import runner

def pid(_):
    time.sleep(0.3)            # long enough that both workers take tasks
    return os.getpid()

with parallel_config(backend="loky", initializer=runner._exit_with_parent, initargs=(os.getpid(),)):
    pids = set(Parallel(n_jobs=2)(delayed(pid)(i) for i in range(20)))
print(" ".join(map(str, sorted(pids))), flush=True)
os.kill(os.getpid(), signal.SIGKILL)
"""


def test_workers_end_with_a_killed_parent(tmp_path):
    """Issue 16 item 13: workers of a parent killed with SIGKILL used to idle for loky's 300 s; the Runner's
    worker initializer ends them within about a second (5 s allowed: the watch polls every second and the
    machine may be busy)."""
    import os
    import subprocess
    import sys
    import time
    script = tmp_path / "killed.py"
    script.write_text(WORKERS_THEN_KILLED)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])}
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=60)
    assert done.returncode == -9
    pids = [int(p) for p in done.stdout.split()]
    assert len(pids) == 2

    def alive(pid):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True
    deadline = time.monotonic() + 5.0
    while any(map(alive, pids)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(map(alive, pids))
