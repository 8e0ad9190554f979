"""The README's Python example runs as printed (a notebook user's first contact with the library)."""
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) == 1, "the README has one Python example"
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


def test_readme_is_a_users_document_with_two_quick_start_commands():
    text = README.read_text()
    assert len(text.splitlines()) < 200
    quick = text.split("## Quick start", 1)[1].split("```bash\n", 1)[1].split("```", 1)[0]
    assert quick.splitlines() == ['pip install . && beancal reproduce', 'pip install ".[test]" && python -m pytest -q']
