import json
import subprocess
import sys

import pytest

from calibration.cli import main
from calibration.data.paper import paper_data
from rigs import DropRig
from beans import BeanSpec


def test_run_drop_json(capsys):
    assert main(["run", "drop", "--set", "bean_steel.restitution=0.445", "--repeats", "2", "--seed", "5",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"rig", "setup", "params", "seeds", "observables", "version"}
    assert out["rig"] == "drop" and out["seeds"] == [5, 6]
    assert out["params"]["bean_steel.restitution"] == 0.445
    reb = out["observables"]["rebound_mm"]
    assert len(reb["values"]) == 2 and reb["mean"] == pytest.approx(sum(reb["values"]) / 2)
    assert reb["std"] > 0


def test_run_table(capsys):
    assert main(["run", "drop", "--repeats", "1", "--set", "drop_height_mm=200"]) == 0
    out = capsys.readouterr().out
    assert "rebound_mm" in out and "drop_height_mm=200.0" in out and "mean" in out


@pytest.mark.parametrize("args,needle", [
    (["--set", "bean_steel.stickiness=1"], "unknown key 'bean_steel.stickiness'"),
    (["--set", "bean_steel.restitution=1.5"], "bean_steel.restitution = 1.5"),
    (["--set", "drop_height_mm=tall"], "drop_height_mm = 'tall': must be a number"),
    (["--set", "drop_height_mm"], "expected KEY=VALUE"),
    (["--set", "bean.mass_source=guess"], "bean.mass_source"),
    (["--repeats", "0"], "--repeats"),
])
def test_bad_input_exits_2_with_message(args, needle, capsys):
    assert main(["run", "drop", *args]) == 2
    err = capsys.readouterr().err
    assert needle in err


def test_help_lists_every_key_with_units(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = capsys.readouterr().out
    for key in ("bean_steel.restitution", "bean_bean.rolling_friction", "drop_height_mm", "bean.n_spheres"):
        assert key in out
    assert "mm" in out and "dimensionless" in out


def test_console_script_prints_pure_json():
    # PyBullet's C code prints on stdout when imported and connected; the JSON must still parse.
    proc = subprocess.run([sys.executable, "-m", "calibration.cli", "run", "drop", "--repeats", "1", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["rig"] == "drop"


def test_code_defaults_equal_embedded_paper_data():
    d = paper_data()
    assert DropRig().drop_height_mm == d["bench"]["drop"]["drop_height_mm"]
    spec = BeanSpec()
    assert (spec.length_mm, spec.width_mm, spec.thickness_mm) == (
        d["bean"]["size"]["length_mm"], d["bean"]["size"]["width_mm"], d["bean"]["size"]["thickness_mm"])
    assert spec.density_kg_m3 == d["bean"]["mass"]["density_kg_m3"]


def test_bean_command_reports_fit_and_figure(tmp_path, capsys):
    fig = tmp_path / "clump.png"
    assert main(["bean", "--json", "--figure", str(fig)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["clump_fit"]["n_spheres"] == 12 and abs(out["clump_fit"]["volume_error_pct"]) < 3
    assert fig.stat().st_size > 10_000
    assert main(["bean", "--set", "drop_height_mm=3"]) == 2


def test_run_with_jobs_equals_serial_and_image_needs_repose(capsys):
    assert main(["run", "drop", "--repeats", "2", "--json"]) == 0
    serial = json.loads(capsys.readouterr().out)
    assert main(["run", "drop", "--repeats", "2", "--jobs", "2", "--json"]) == 0
    parallel = json.loads(capsys.readouterr().out)
    assert parallel["observables"] == serial["observables"] and parallel["seeds"] == [0, 1]
    assert main(["run", "drop", "--repeats", "1", "--image", "x.png"]) == 2
    assert "repose" in capsys.readouterr().err
    assert main(["run", "drop", "--jobs", "0"]) == 2


def test_run_repose_saves_the_settled_heap(tmp_path, capsys):
    """--heap writes one row per bean of the first repeat's settled heap: every bean on the floor (centre above
    0, below the heap's top), unit quaternions; and it is the repose rig's option only."""
    import csv
    import numpy as np
    out = tmp_path / "heap.csv"
    assert main(["run", "repose", "--set", "n_seeds=60", "--set", "fill_s=0.3", "--set", "renderer=silhouette",
                 "--repeats", "1", "--heap", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    rows = list(csv.DictReader(open(out)))
    assert len(rows) == 60 and list(rows[0]) == ["bean", "x_mm", "y_mm", "z_mm", "qx", "qy", "qz", "qw"]
    z = np.array([float(r["z_mm"]) for r in rows])
    height = summary["observables"]["heap_height_mm"]["values"][0]
    assert np.all(z > 0) and z.max() < height
    q = np.array([[float(r[k]) for k in ("qx", "qy", "qz", "qw")] for r in rows])
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-5)
    assert main(["run", "drop", "--repeats", "1", "--heap", str(tmp_path / "x.csv")]) == 2
    assert "--heap applies to the repose rig only" in capsys.readouterr().err


def test_an_interrupt_inside_the_c_print_silencing_waits_until_the_streams_are_back():
    """rigs.world.quiet_c_stdout defers SIGINT and SIGTERM while fds 1 and 2 point at /dev/null: the signal is
    delivered after they are restored (the body goes on to its end first), so no interrupt can leave them there.
    A subprocess: the signal handler and the file descriptors are the process's."""
    script = """if True:
        import os, signal, sys
        from rigs.world import quiet_c_stdout
        def stop(signum, frame):
            raise KeyboardInterrupt
        signal.signal(signal.SIGTERM, stop)
        went_on = False
        try:
            with quiet_c_stdout():
                os.kill(os.getpid(), signal.SIGTERM)
                went_on = True
        except KeyboardInterrupt:
            print(f"interrupted after the body: {went_on}", file=sys.stderr)
    """
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]           # this checkout's rigs/, whatever the working directory
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=root)
    assert "interrupted after the body: True" in done.stderr, done.stderr
