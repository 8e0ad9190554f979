"""BENCHMARKS.md is generated from bench/results/*.jsonl (bench/benchmarks_table.py): the committed file is what
the committed rows give, every row carries what a kept result must (commit, date, machine, arguments, figures), and
a new row changes the table."""
import json

import bench.benchmarks_table as table
from bench.results_log import append_result

KEYS = {"bench", "part", "commit", "date", "machine", "argv", "figures"}


def test_benchmarks_md_is_what_the_rows_give():
    assert table.main(["--check"]) == 0, "run python -m bench.benchmarks_table and commit BENCHMARKS.md"


def test_every_row_carries_its_provenance():
    for path in table.RESULTS.glob("*.jsonl"):
        for n, line in enumerate(path.read_text().splitlines(), 1):
            row = json.loads(line)
            assert KEYS <= set(row), f"{path.name} row {n} lacks {sorted(KEYS - set(row))}"
            assert row["bench"] == path.stem and row["machine"].get("cores")


def test_a_new_row_is_the_latest_figure(tmp_path, monkeypatch):
    import bench.results_log as log
    monkeypatch.setattr(log, "RESULTS", tmp_path)
    monkeypatch.setattr(table, "RESULTS", tmp_path)
    append_result("suite", "fast lane", {"command": "x"}, {"min": 2.5})
    append_result("suite", "fast lane", {"command": "x"}, {"min": 1.9})
    text = table.render()
    assert "| `suite` | fast lane | min 1.9 |" in text and "min 2.5" not in text
