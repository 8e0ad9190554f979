"""The one home of how a benchmark keeps its figures: one JSON line per figure set appended to
bench/results/NAME.jsonl, with the commit, the date, the machine and the arguments beside them (the table a reader
sees is made from the latest rows; history is the file itself and git)."""
from __future__ import annotations

import datetime as dt
import json
import os
import platform
import subprocess
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def machine() -> dict:
    """The CPU model, its cores and the Python that ran the benchmark."""
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version()}


def commit() -> str:
    """The checkout's short commit, '+dirty' when it has uncommitted changes."""
    here = Path(__file__).parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=here).stdout
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=here).stdout
    except OSError:
        return "unknown"
    return head.strip() + ("+dirty" if dirty.strip() else "")


def append_result(name: str, part: str, argv: dict, figures: dict) -> Path:
    """One line {bench, part, commit, date, machine, argv, figures} appended to bench/results/NAME.jsonl."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    row = {"bench": name, "part": part, "commit": commit(), "date": dt.date.today().isoformat(),
           "machine": machine(), "argv": argv, "figures": figures}
    path = RESULTS / f"{name}.jsonl"
    with open(path, "a", encoding="utf-8") as f:
        f.write(json.dumps(row) + "\n")
    return path
