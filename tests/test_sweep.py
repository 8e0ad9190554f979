"""The sweep runner: cache, resume, parallel and Dask equality, CLI errors."""
import csv
import json

import pytest

from beans import BeanSpec, ContactPair, ContactParams
from calibration.cli import main
from calibration.run.runner import RunCache, Runner, grid_specs
from calibration.run.sweep import parse_vary
from rigs import DropRig

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
PARAMS = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.4, 0.0, 0.0))


def _specs():
    rig = DropRig(bean=SPHERE, drop_height_mm=50.0)
    return grid_specs(rig, PARAMS, [{"bean_steel.restitution": e} for e in (0.3, 0.5, 0.7)], repeats=2)


class _Interrupt(Exception):
    pass


def test_resume_after_interruption_recomputes_nothing(tmp_path):
    specs = _specs()
    cache = RunCache(tmp_path / "cache")
    out = tmp_path / "runs.csv"

    def stop_after_two(i, obs, seen=[]):
        seen.append(i)
        if len(seen) == 2:
            raise _Interrupt()

    with pytest.raises(_Interrupt):
        Runner(cache, jobs=1, progress=False).run(specs, out_csv=out, on_result=stop_after_two)
    # The two finished runs reached the results file as they finished, under a name that says it is unfinished:
    # the results file itself appears only when the batch is whole.
    assert not out.exists()
    with open(tmp_path / "runs.csv.partial") as fh:
        assert len(list(csv.DictReader(fh))) == 2
    resumed = Runner(cache, jobs=1, progress=False).run(specs, out_csv=out)
    assert (resumed.computed, resumed.cached) == (4, 2)
    again = Runner(cache, jobs=1, progress=False).run(specs, out_csv=out)
    assert (again.computed, again.cached) == (0, 6)
    assert again.observations == resumed.observations
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6 and [int(r["point"]) for r in rows] == [0, 0, 1, 1, 2, 2]
    assert all(r["status"] == "ok" and r["bean_steel.restitution"] for r in rows)
    assert not (tmp_path / "runs.csv.partial").exists()


def test_a_batch_of_two_rigs_writes_one_table_whose_rows_line_up(tmp_path):
    """A wave of a joint calibration runs heaps and bed tests as one batch: the results CSV has both rigs' setup
    keys and observables as columns (empty where not a row's own), in the rows appended as runs finish and in the
    file rewritten at the end."""
    from calibration.run.runner import RunSpec
    from calibration.data.setups import build_rig
    bed = build_rig("bed_drop", {"bed_size_mm": 30.0, "drop_height_mm": 50.0})
    specs = _specs()[:2] + [RunSpec.of(bed, PARAMS, 7, point=5)]
    out = tmp_path / "runs.csv"

    def check_partial(i, obs):
        with open(tmp_path / "runs.csv.partial") as fh:
            lines = fh.read().splitlines()
        assert all(line.count(",") == lines[0].count(",") for line in lines)  # appended rows fit the header

    runs = Runner(RunCache(tmp_path / "c"), jobs=1, progress=False).run(specs, out_csv=out, on_result=check_partial)
    with open(out) as fh:
        rows = list(csv.DictReader(fh))
    assert [r["rig"] for r in rows] == ["drop", "drop", "bed_drop"]
    assert rows[0]["bed_size_mm"] == "" and float(rows[2]["bed_size_mm"]) == 30.0
    assert float(rows[2]["rebound_mm"]) == pytest.approx(runs.observations[2].values["rebound_mm"])


def test_one_and_two_jobs_give_identical_results(tmp_path):
    specs = _specs()
    one = Runner(RunCache(tmp_path / "a"), jobs=1, progress=False).run(specs)
    two = Runner(RunCache(tmp_path / "b"), jobs=2, progress=False).run(specs)
    assert [o.values for o in one.observations] == [o.values for o in two.observations]


def test_dask_cluster_equals_local(tmp_path):
    distributed = pytest.importorskip("distributed")
    specs = _specs()[:4]
    local = Runner(RunCache(tmp_path / "local"), jobs=1, progress=False).run(specs)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        remote = Runner(RunCache(tmp_path / "dask"), scheduler=cluster.scheduler_address, progress=False).run(specs)
    assert remote.computed == 4
    assert [o.values for o in remote.observations] == [o.values for o in local.observations]


def test_failed_runs_are_recorded_and_counted(tmp_path):
    from rigs import RollRig
    rig = RollRig(max_time_s=0.2)  # too short: every run is "still moving"
    specs = grid_specs(rig, ContactParams(ContactPair(0.5, 0, 0), ContactPair(0.445, 0.45, 0.06)), [{}], repeats=1)
    result = Runner(RunCache(tmp_path / "c"), jobs=1, progress=False).run(specs, out_csv=tmp_path / "f.csv")
    assert result.failed == 1 and "still moving" in next(iter(result.failure_reasons()))
    row = next(csv.DictReader(open(tmp_path / "f.csv")))
    assert row["status"] == "failed" and row["roll_distance_mm"] == ""


@pytest.mark.parametrize("spec,needle", [
    ("bean_steel.restitution=0.3:0.6", "expected KEY=LO:HI:N"),
    ("bean_steel.restitution=0.3:0.6:x", "N must be an integer"),
    ("bean_steel.restitution=a:0.6:3", "LO and HI must be numbers"),
    ("bean_steel.restitution=0.6:0.3:3", "must not be below LO"),
    ("bean_steel.restitution=0.3:0.6:0", "N must be an integer >= 1"),
])
def test_parse_vary_errors(spec, needle):
    with pytest.raises(ValueError, match=needle):
        parse_vary(spec)


@pytest.mark.parametrize("args,needle", [
    (["--vary", "bean_steel.restitution=0.3:0.6"], "expected KEY=LO:HI:N"),
    (["--vary", "bean_steel.stickiness=0.3:0.6:3"], "unknown key"),
    (["--vary", "bean_steel.restitution=0.0:0.6:3"], "bean_steel.restitution = 0.0"),
    (["--vary", "drop_height_mm=1:400:2"], "drop_height_mm"),
])
def test_sweep_cli_bad_vary_exits_2(args, needle, tmp_path, capsys):
    assert main(["sweep", "drop", *args, "--out", str(tmp_path / "x.csv"), "--no-progress"]) == 2
    assert needle in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()


def test_sweep_cli_grid_and_json(tmp_path, capsys):
    out = tmp_path / "grid.csv"
    args = ["sweep", "drop", "--vary", "bean_steel.restitution=0.3:0.5:2", "--vary", "drop_height_mm=50:100:2",
            "--set", "bean.n_spheres=1", "--set", "bean.length_mm=6", "--set", "bean.width_mm=6",
            "--set", "bean.thickness_mm=6", "--repeats", "1", "--jobs", "1", "--out", str(out), "--json",
            "--no-progress"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["runs"] == 4 and len(summary["points"]) == 4 and summary["failed"] == 0
    # A sphere rebounds to e^2 H: the grid's corners prove both keys were applied.
    corner = next(p for p in summary["points"] if p["values"] == {"bean_steel.restitution": 0.5, "drop_height_mm": 100.0})
    assert corner["rebound_mm"]["mean"] == pytest.approx(25.0, rel=0.02)


@pytest.mark.slow  # a subprocess sweep of 12-sphere drops, stopped and resumed (~20 s)
def test_a_sweep_terminated_midway_resumes_with_only_what_is_missing(tmp_path):
    """Issue 47 item 6: SIGTERM (a scheduler's stop) in the middle of a sweep ends it like Ctrl-C (exit 143, said
    in one line): the runs finished are in the cache, the output CSV is not written half (rows go to OUT.partial
    until the batch is whole), and the same command then computes only the runs the cache lacks and writes the
    whole CSV."""
    import signal
    import subprocess
    import sys
    import time
    cache, out = tmp_path / "cache", tmp_path / "sweep.csv"
    cmd = [sys.executable, "-m", "calibration.cli", "sweep", "drop", "--vary", "drop_height_mm=100:600:6",
           "--repeats", "1", "--out", str(out), "--cache", str(cache), "--jobs", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while len(list(cache.glob("*/*.json"))) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be stopped"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    finished = len(list(cache.glob("*/*.json")))
    assert proc.returncode == 143 and "terminated (finished runs are in the cache; rerun to resume)" in err
    assert not out.exists() and 2 <= finished < 6
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"({6 - finished} computed, {finished} from cache, 0 failed)" in again.stdout
    rows = list(csv.DictReader(open(out)))
    assert len(rows) == 6 and sorted(float(r["drop_height_mm"]) for r in rows) == [100, 200, 300, 400, 500, 600]
