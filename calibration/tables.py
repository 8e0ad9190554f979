"""The one reader of the CSV files users write (measurements, conditions, design tables)."""
from __future__ import annotations

import csv
from pathlib import Path

from calibration.errors import InputError


def read_csv(path: str | Path, what: str) -> tuple[list[str], list[tuple[int, dict]]]:
    """(header, [(line number, row), ...]) of a CSV with a header row; blank lines and lines starting with # are
    left out, and each row keeps its line number in the file, so that an error can point at it. InputError
    names ``what`` and the file when it does not exist."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{what} {str(path)!r}: no such file")
    with open(path, newline="", encoding="utf-8") as fh:
        numbered = [(n, line) for n, line in enumerate(fh, start=1)
                    if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        return [], []
    reader = csv.DictReader(line for _, line in numbered)
    header = list(reader.fieldnames or [])
    return header, [(numbered[i][0], row) for i, row in enumerate(reader, start=1)]
