"""The run stage holds nothing silently wrong: a cache entry is served only to the run and the code it belongs
to, a cached batch reaches no cluster, workers end with their parent. Small worlds: a one-sphere bean dropped 50 mm."""
import json
from pathlib import Path

import pytest

from beans import BeanSpec, ContactPair, ContactParams
from calibration.cli import main
from calibration.run.runner import RunCache, Runner, RunSpec, grid_specs
from rigs import DropRig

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
    monkeypatch.setattr(spec_module, "code_fingerprint", lambda rig: "other code")
    assert _spec().key() != plain  # a cache made by other code of beans/ or rigs/ is not served


def test_the_code_fingerprint_is_the_rigs_own_code_without_its_docstrings():
    """A run's key covers the code of beans/ and rigs/ its rig imports (calibration/run/spec.py), as syntax trees
    without docstrings: a reworded docstring or comment, or another rig's module, keeps every cached run; a
    changed line of code does not."""
    from calibration.run.spec import code_digest, run_modules
    code = 'def f(x):\n    """Twice x."""\n    return 2 * x  # doubled\n'
    assert code_digest(code) == code_digest(code.replace("Twice x.", "x doubled.").replace("# doubled", "# x2"))
    assert code_digest(code) != code_digest(code.replace("2 * x", "3 * x"))
    repose = dict(run_modules("repose"))
    assert "rigs.repose" in repose and "beans.coefficients" in repose and "rigs.world" in repose
    assert "rigs.bed_roll" not in repose and "rigs" not in repose  # another rig's file; the rigs' list
    assert "rigs.bed" in dict(run_modules("bed_roll")) and "rigs.repose" not in dict(run_modules("bed_roll"))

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

def test_no_cluster_is_reached_when_every_run_is_cached_and_a_bad_one_is_bad_input(tmp_path, capsys):
    """A well-formed address is only dialled when a run needs it (a batch found whole in the cache reaches no
    cluster); a malformed one is refused at once, needed or not (issue 26). (One that cannot be reached when runs
    need it is bad input too, after dask's 30 s connect timeout: not tested here for that wait.)"""
    cache = RunCache(tmp_path / "cache")
    spec = _spec()
    Runner(cache, jobs=1, progress=False).run([spec])
    again = Runner(cache, scheduler="tcp://127.0.0.1:9", progress=False).run([spec])   # nothing listens on port 9
    assert again.cached == 1
    with pytest.raises(ValueError, match="scheduler = 'notaurl': must be a dask.distributed address"):
        Runner(cache, scheduler="notaurl", progress=False)
    assert main(["run", "drop", "--repeats", "1", "--scheduler", "notaurl", "--cache", str(tmp_path / "c2"),
                 "--no-progress"]) == 2
    assert "--scheduler = 'notaurl': must be a dask.distributed address" in capsys.readouterr().err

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


def test_ctrl_c_ends_a_parallel_sweep_at_once_and_leaves_no_finished_looking_csv(tmp_path):
    """Ctrl-C (SIGINT with its default disposition, as a terminal sends it) in the middle of a two-worker sweep:
    exit 130 within seconds, the workers gone, the runs so far in OUT.partial and no OUT (issue 26). A process
    started in the background by a non-interactive shell inherits SIGINT *ignored* (POSIX; the probe's 'SIGINT did
    not end it in 60 s' was that): it honours SIGTERM."""
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "s.csv"
    cmd = [sys.executable, "-m", "calibration.cli", "sweep", "drop", "--vary", "bean_steel.restitution=0.3:0.6:200",
           "--repeats", "5", "--jobs", "2", "--cache", str(tmp_path / "c"), "--out", str(out), "--no-progress",
           "--set", "bean.length_mm=6", "--set", "bean.width_mm=6", "--set", "bean.thickness_mm=6",
           "--set", "bean.n_spheres=1", "--set", "drop_height_mm=50"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    partial = tmp_path / "s.csv.partial"
    deadline = time.time() + 60
    while time.time() < deadline and not (partial.exists() and partial.read_text().count("\n") > 5):
        time.sleep(0.2)                                  # some runs have finished
    start = time.time()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and time.time() - start < 10, err.decode()[-500:]
    assert "interrupted" in err.decode() and partial.exists() and not out.exists()


def test_the_same_run_twice_in_one_batch_is_computed_once(tmp_path):
    """Two observables of one run matched as two tests ask the runner for the same spec twice: one engine run,
    both get its observation (counted by the on_result callback: two results, one computation)."""
    from beans import ContactPair, ContactParams
    from calibration.run.runner import Runner, RunSpec
    from rigs import DropRig
    spec = RunSpec.of(DropRig(), ContactParams(ContactPair(0.5, 0.5, 0.05), ContactPair(0.445, 0.452, 0.091)), 3)
    seen = []
    runs = Runner(tmp_path / "cache", jobs=1, progress=False).run([spec, spec], on_result=lambda i, o: seen.append(i),
                                                                 out_csv=tmp_path / "runs.csv")
    assert runs.computed == 1 and runs.cached == 0 and sorted(seen) == [0, 1]
    assert runs.observations[0] is runs.observations[1] and runs.observations[0].ok
    assert len((tmp_path / "runs.csv").read_text().strip().splitlines()) == 3   # header and both rows


def test_readings_of_one_run_share_its_simulation_and_each_reads_its_own(tmp_path):
    """A reading offset changes how the bench reads a drop, not the drop: the base run and the runs read with
    offsets of 0, 5.4 and 12 mm are one simulation (one computed, the rest from it) and each rebound is the
    base rebound plus its offset, exactly; the CSV rows and the observations carry each spec's parameters."""
    rig = DropRig(bean=SPHERE, drop_height_mm=50.0)
    offsets = (5.4, 12.0)
    specs = [RunSpec.of(rig, PARAMS, 0)] + [
        RunSpec.of(rig, PARAMS.with_values({"effects.rebound_reading_offset.offset_mm": o}), 0, point=i + 1)
        for i, o in enumerate(offsets)]
    runner = Runner(tmp_path / "cache", jobs=1, progress=False)
    runs = runner.run(specs, out_csv=tmp_path / "runs.csv")
    assert runs.computed == 1
    base = runs.observations[0].values["rebound_mm"]
    for obs, o in zip(runs.observations[1:], offsets):
        assert obs.values["rebound_mm"] == base + o
        assert obs.params["effects.rebound_reading_offset.offset_mm"] == o
    rows = (tmp_path / "runs.csv").read_text().strip().splitlines()
    assert len(rows) == 4 and "effects.rebound_reading_offset.offset_mm" in rows[0]
    # From the cache the next time, the same readings.
    again = runner.run(specs[::-1])
    assert again.computed == 0
    assert [o.values for o in again.observations] == [o.values for o in runs.observations][::-1]
    # The same as the rig reads it run directly (Rig.run applies the reading itself).
    direct = rig.run(PARAMS.with_values({"effects.rebound_reading_offset.offset_mm": 12.0}), seed=0)
    assert direct.values["rebound_mm"] == pytest.approx(runs.observations[2].values["rebound_mm"], abs=1e-9)


def test_an_effect_switched_off_shares_the_base_models_run(tmp_path):
    """A candidate's grid has a row at strength 0, where the effect is never built into the world: those runs
    are the base model's, so the runner simulates one and serves it to every spec (each with its own parameters,
    another setting of the inactive effect included); the premise checked too: run directly, the rig gives the
    base model's numbers exactly with the effect at strength 0. An effect at a strength above 0 is its own run."""
    rig = DropRig(bean=SPHERE, drop_height_mm=50.0)
    off = [{"effects.air_drag.cd": 0.0}, {"effects.cohesion.strength": 0.0, "effects.cohesion.range_mm": 1.5},
           {"effects.velocity_dependent_restitution.k": 0.0, "effects.rebound_reading_offset.offset_mm": 3.0}]
    specs = [RunSpec.of(rig, PARAMS, 0)] + [RunSpec.of(rig, PARAMS.with_values(v), 0, point=i + 1)
                                            for i, v in enumerate(off)]
    on = RunSpec.of(rig, PARAMS.with_values({"effects.air_drag.cd": 1.2}), 0, point=9)
    runs = Runner(tmp_path / "cache", jobs=1, progress=False).run(specs + [on])
    assert runs.computed == 2
    base = runs.observations[0].values
    assert [o.values for o in runs.observations[1:3]] == [base, base]
    assert runs.observations[3].values["rebound_mm"] == base["rebound_mm"] + 3.0  # read with its offset
    assert [o.params for o in runs.observations] == [s.params for s in specs + [on]]
    assert runs.observations[4].values["rebound_mm"] < base["rebound_mm"]  # drag at Cd 1.2 is another run
    for values in off[:2]:
        assert rig.run(PARAMS.with_values(values), seed=0).values == rig.run(PARAMS, seed=0).values
