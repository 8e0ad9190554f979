"""Nothing silently wrong from the run cache, valid JSON always, clear failures instead of hangs (issue 16 items
1, 2, 5, 6, 11). Small worlds: a one-sphere bean dropped 50 mm."""
import json

import numpy as np
import pytest

from beans import BeanSpec, ContactPair, ContactParams, build_bean_model
from calibration.cli import main
from calibration.jsonio import dumps
from calibration.runner import RunCache, Runner, RunSpec, grid_specs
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
    import calibration.runner as runner
    plain = _spec().key()
    monkeypatch.setattr(runner, "code_fingerprint", lambda: "other code")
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
        from calibration.runner import _payload_digest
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


def test_no_cluster_is_reached_when_every_run_is_cached_and_a_bad_one_is_bad_input(tmp_path, capsys):
    cache = RunCache(tmp_path / "cache")
    spec = _spec()
    Runner(cache, jobs=1, progress=False).run([spec])
    again = Runner(cache, scheduler="notaurl", progress=False).run([spec])
    assert again.cached == 1
    assert main(["run", "drop", "--repeats", "1", "--scheduler", "notaurl", "--cache", str(tmp_path / "c2"),
                 "--no-progress"]) == 2
    assert "scheduler 'notaurl': cannot reach a dask.distributed scheduler" in capsys.readouterr().err
