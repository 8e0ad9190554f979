"""The README's Python example runs as printed (a notebook user's first contact with the library)."""
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) == 2, "the README has two Python examples: the library, the calibrated bean in use"
    monkeypatch.chdir(tmp_path)  # its Runner caches in .beancal-cache here
    namespace = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)
    check = namespace["check"]
    # The paper's three bench conditions (drop, slide, roll), each simulated 4 times, measured and simulated.
    assert [r.rig for r in check.base.rows()] == ["drop", "slide", "roll"]
    assert all(r["simulated_n"] == 4 for r in check.base.records)
    out = capsys.readouterr().out
    assert "measured" in out and "simulated" in out and len(check.base.sentences) == 3
    assert (tmp_path / ".beancal-cache").is_dir()


def test_readme_calibrated_bean_example_runs_and_the_bean_comes_to_rest_on_the_plate(capsys):
    """The second block: a bean released 30 mm over a 10 mm plate (top at 5 mm) lies on it after 1 s, its
    centre of mass half a thickness above the top: 5 + 2.7 mm, within 0.5 mm (a bean tipped onto its edge would
    sit 3 mm higher)."""
    import numpy as np
    block = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)[1]
    namespace = {}
    exec(compile(block, "README.md", "exec"), namespace)
    bean, rest = namespace["bean"], namespace["rest_m"]
    assert rest[2] == __import__("pytest").approx(0.005 - bean.model.lowest_point_offset(np.eye(3)), abs=5e-4)
    assert "declared" not in namespace["bean"].provenance["values"]["bean_steel.restitution"]
    assert "0.35" in capsys.readouterr().out


def test_readme_is_a_users_document_with_two_quick_start_commands():
    text = README.read_text()
    assert len(text.splitlines()) < 200
    quick = text.split("## Quick start", 1)[1].split("```bash\n", 1)[1].split("```", 1)[0]
    assert quick.splitlines() == ['pip install . && beancal reproduce', 'pip install ".[test]" && python -m pytest -q']


def test_readme_worked_example_files_are_the_bench_labs():
    """The worked example's parameters and conditions are bench/bench_diagnose_bean.py's (its bed cases' base and
    sets), so `fake-lab --seed N` in the README is that bench's lab N and the rates quoted beside it are its own."""
    from calibration.data import load_params
    from calibration.data.measurements import load_conditions
    from tests.helpers import SILO_PARAMS
    docs = README.parent / "docs"
    assert load_params(docs / "bean-bean-params.json").as_dict() == SILO_PARAMS.as_dict()
    drops = load_conditions(docs / "bed-drops.csv")
    assert [c.rig for c in drops] == ["bed_drop"] * 4
    assert [dict(c.values)["drop_height_mm"] for c in drops] == [100.0, 300.0, 500.0, 700.0]
    assert "docs/bed-drops.csv --seed 2" in README.read_text()
