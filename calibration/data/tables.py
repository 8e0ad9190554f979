"""The one reader and the one writer of CSV. The reader takes the files users write (measurements, conditions,
design tables) as spreadsheets write them: a UTF-8 byte-order mark is skipped, and a header without commas but
with semicolons or tabs sets the delimiter (with semicolons, a decimal comma in a number, 1,5, reads as 1.5:
unambiguous there)."""
from __future__ import annotations

import csv
import io
import re
from pathlib import Path

from calibration.data.limits import MAX_CSV_FIELD
from calibration.errors import InputError

_DECIMAL_COMMA = re.compile(r"^\s*[-+]?\d+,\d+(?:[eE][-+]?\d+)?\s*$")


def _delimiter(header_line: str) -> str:
    if "," in header_line:
        return ","
    for d in (";", "\t"):
        if d in header_line:
            return d
    return ","


def read_csv(path: str | Path, what: str) -> tuple[list[str], list[tuple[int, dict]]]:
    """(header, [(line number, row), ...]) of a CSV with a header row; blank lines and lines starting with # are
    left out, and each row keeps its line number in the file ("row N" in every message is line N), so that an
    error can point at it. InputError
    names ``what``, the file and the line when the file does not exist or cannot be read as text, a column name
    appears twice, a cell is longer than ``MAX_CSV_FIELD`` or a row has more cells than the header."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{what} {str(path)!r}: " + ("is a folder; give the file in it" if path.is_dir()
                                                        else "no such file"))
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            numbered = [(n, line) for n, line in enumerate(fh, start=1)
                        if line.strip() and not line.lstrip().startswith("#")]
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {str(path)!r}: not UTF-8 text ({exc.reason} at byte {exc.start}); save it as "
                         "CSV UTF-8") from None
    if not numbered:
        return [], []
    delimiter = _delimiter(numbered[0][1])
    reader = csv.reader((line for _, line in numbered), delimiter=delimiter)
    parsed = []
    try:
        for i, cells in enumerate(reader):
            parsed.append((numbered[i][0], cells))
    except csv.Error as exc:  # an unclosed quote, a cell beyond the csv module's own limit
        line = numbered[min(len(parsed), len(numbered) - 1)][0]
        raise InputError(f"{what} {str(path)!r}, row {line}: not valid CSV ({exc})") from None
    (_, header_cells), body = parsed[0], parsed[1:]
    header = [h.strip() for h in header_cells]
    seen: dict[str, int] = {}
    for k, name in enumerate(header, start=1):
        if name in seen:
            raise InputError(f"{what} {str(path)!r}: column {name!r} appears twice in the header (columns {seen[name]} "
                             f"and {k}); give each column once")
        seen[name] = k
    rows = []
    for line, cells in body:
        long = next((c for c in cells if len(c) > MAX_CSV_FIELD), None)
        if long is not None:
            raise InputError(f"{what} {str(path)!r}, row {line}: a cell of {len(long)} characters (at most "
                             f"{MAX_CSV_FIELD})")
        if len(cells) > len(header) and any(c.strip() for c in cells[len(header):]):
            raise InputError(f"{what} {str(path)!r}, row {line}: {len(cells)} cells where the header has "
                             f"{len(header)} columns")
        values = cells[:len(header)] + [""] * (len(header) - len(cells))
        if delimiter == ";":
            values = [v.replace(",", ".") if _DECIMAL_COMMA.match(v) else v for v in values]
        rows.append((line, dict(zip(header, values))))
    return header, rows


def rows_to_csv(rows: list[dict], columns: list[str] | None = None) -> str:
    """CSV text of the rows: every key of any row is a column (in the order first seen), empty where a row has
    none (a batch of several rigs has each rig's setup keys)."""
    if not rows:
        return ""
    columns = columns or list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, restval="", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()
