"""Bench measurements from anywhere: a tidy CSV, validated whole before anything is used.

Columns: ``rig``, ``observable``, ``value``, ``replicate``, and one column per condition named by a rig's setup
key (``drop_height_mm``, ``incline_deg``, ``release_mm``, ``tilt_rate_deg_s``, ``n_beans``, ``bean.length_mm``,
...), left empty where the rig's default applies. Observables are the rigs' own names. A replicate is a label: any
whole number from 0, or empty (rows of one condition and observable are its replicates whatever their labels).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from beans.atomic import write_atomically
from calibration.data.paper import paper_data
from calibration.data.setups import build_rig, parse_value, setup_kinds
from calibration.data.tables import read_csv, rows_to_csv
from calibration.errors import InputError
from rigs import RIGS, Rig

BASE_COLUMNS = ("rig", "observable", "value", "replicate")
# The bench measures these; the other observables (restitution_eq7, ...) are derived from them.
MEASURED_OBSERVABLES = {name: cls.measured_observables() for name, cls in RIGS.items()}


def condition_columns(rig_name: str) -> dict[str, type]:
    """Setup keys a measurement row of this rig may set, with their types."""
    return setup_kinds(rig_name)


@dataclass(frozen=True)
class Condition:
    """One bench condition: a rig and the setup values given explicitly (sorted (key, value) pairs)."""

    rig: str
    values: tuple

    def as_dict(self) -> dict:
        return dict(self.values)

    def make_rig(self, setup_overrides: dict | None = None) -> Rig:
        """The rig for this condition: the paper's bench setup, then the overrides (where the rig has the key),
        then the condition's own values (``setups.build_rig``)."""
        return build_rig(self.rig, self.as_dict(), overrides=setup_overrides)

    def label(self) -> str:
        return self.rig + ("" if not self.values else " " + ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                                               for k, v in self.values))


@dataclass(frozen=True)
class MeasurementSet:
    """Measured values grouped by (condition, observable)."""

    groups: dict  # (Condition, observable) -> np.ndarray of values
    source: str
    failed_runs: int = 0  # a virtual lab's runs that failed and were left out (none in a bench's file)

    def conditions(self) -> list[Condition]:
        seen = []
        for cond, _ in self.groups:
            if cond not in seen:
                seen.append(cond)
        return seen

    def save(self, path: str | Path) -> None:
        """The tidy CSV ``load_measurements`` reads, written whole (``write_measurements``)."""
        write_measurements(self.rows(), path)

    def rows(self) -> list[dict]:
        """One tidy row a replicate: rig, observable, value, replicate (from 1 a group) and the condition."""
        out = []
        for (cond, obs), values in self.groups.items():
            for i, v in enumerate(values, start=1):
                out.append({"rig": cond.rig, "observable": obs, "value": float(v), "replicate": i, **cond.as_dict()})
        return out


def _parse(value: str, kind: type, where: str):
    try:
        return parse_value(where, value, kind)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _condition(row: dict, header: list[str], rig_name: str, skip, where: str, built: dict) -> tuple[Condition, Rig]:
    """The condition a row describes (its non-empty setup columns, parsed) and its rig, checked against the rig;
    ``built`` keeps each condition's rig (a condition is checked once however many rows give it)."""
    allowed = condition_columns(rig_name)
    cond = {}
    for column in header:
        if column in skip or not (row.get(column) or "").strip():
            continue
        if column not in allowed:
            raise InputError(f"{where}, column {column!r}: not a setup key of rig {rig_name!r} (leave it empty)")
        cond[column] = _parse(row[column], allowed[column], f"{where}, column {column!r}")
    condition = Condition(rig_name, tuple(sorted(cond.items())))
    if condition not in built:
        try:
            built[condition] = condition.make_rig()
        except ValueError as exc:
            raise InputError(f"{where}: condition outside what rig {rig_name!r} accepts: {exc}") from None
    return condition, built[condition]


def _rig_name(row: dict, where: str) -> str:
    rig_name = (row.get("rig") or "").strip()
    if rig_name not in RIGS:
        raise InputError(f"{where}, column 'rig': unknown rig {rig_name!r}; allowed: {', '.join(sorted(RIGS))}")
    return rig_name


def load_measurements(path: str | Path) -> MeasurementSet:
    """Read and validate a measurement CSV; every error names the row (the file's line) and the column."""
    path = Path(path)
    header, rows = read_csv(path, "measurements")
    missing = [c for c in BASE_COLUMNS[:3] if c not in header]
    if missing:
        raise InputError(f"measurements {str(path)!r}: missing column {missing[0]!r} (need rig, observable, value)")
    all_conditions = set()
    for rig_name in RIGS:
        all_conditions |= set(condition_columns(rig_name))
    unknown = [c for c in header if c not in BASE_COLUMNS and c not in all_conditions]
    if unknown:
        raise InputError(f"measurements {str(path)!r}: unknown column {unknown[0]!r}; condition columns are the rigs' "
                         f"setup keys: {', '.join(sorted(all_conditions))}")
    groups: dict = {}
    built: dict = {}
    for row_no, row in rows:
        where = f"measurements {path.name}, row {row_no}"
        rig_name = _rig_name(row, where)
        observable = (row.get("observable") or "").strip()
        measured = RIGS[rig_name].measured_observables()
        if observable not in measured:
            what = ("what the model derives or reads from the beans' positions, not a bench reading"
                    if observable in RIGS[rig_name].observables else "not an observable")
            raise InputError(f"{where}, column 'observable': {observable!r} is {what} of rig {rig_name!r}; give "
                             f"what the bench reads: {', '.join(measured)}")
        value = _parse(row.get("value") or "", float, f"{where}, column 'value'")
        condition, rig = _condition(row, header, rig_name, BASE_COLUMNS, where, built)
        bounds = rig.measurement_bounds().get(observable)
        broken = None if bounds is None else bounds.violation(value)
        if broken:
            raise InputError(f"{where}, column 'value': {observable} = {value:.6g} is not a measurement a bench could "
                             f"make: it {broken}")
        replicate = (row.get("replicate") or "").strip()
        # A replicate is a label (which run of the bench it was), never a count: any whole number from 0 (scripts
        # number from 0, spreadsheets from 1), or empty. ASCII digits only: "²".isdigit() is True.
        if replicate and not (replicate.isascii() and replicate.isdigit()):
            raise InputError(f"{where}, column 'replicate': {replicate!r} must be a whole number >= 0 (a label; or "
                             "empty)")
        groups.setdefault((condition, observable), []).append(value)
    if not groups:
        raise InputError(f"measurements {str(path)!r}: no data rows")
    return MeasurementSet({k: np.asarray(v, float) for k, v in groups.items()}, source=str(path))


def paper_measurements() -> MeasurementSet:
    """The embedded paper data in this form (bench means only: one value each, no replicate spread)."""
    bench = paper_data()["bench"]
    groups = {
        (Condition("drop", (("drop_height_mm", bench["drop"]["drop_height_mm"]),)), "rebound_mm"):
            np.array([bench["drop"]["rebound_mm"]]),
        (Condition("slide", ()), "slide_angle_deg"): np.array([bench["slide"]["slide_angle_deg"]]),
        (Condition("roll", (("incline_deg", bench["roll"]["incline_deg"]), ("release_mm", bench["roll"]["release_mm"]))),
         "roll_distance_mm"): np.array([bench["roll"]["roll_distance_mm"]]),
    }
    return MeasurementSet(groups, source="embedded paper data")


def write_measurements(rows: list[dict], path: str | Path) -> None:
    """Write tidy measurement rows (atomically), condition columns in a stable order."""
    cond_cols = sorted({k for r in rows for k in r if k not in BASE_COLUMNS})
    full = [{**{c: r.get(c, "") for c in BASE_COLUMNS}, **{c: r.get(c, "") for c in cond_cols}} for r in rows]
    write_atomically(path, rows_to_csv(full))


def load_conditions(path: str | Path) -> list[Condition]:
    """A conditions file: a CSV with a ``rig`` column and condition columns, one row a condition."""
    path = Path(path)
    header, rows = read_csv(path, "conditions")
    if "rig" not in header:
        raise InputError(f"conditions {str(path)!r}: missing column 'rig'")
    out, built = [], {}
    for row_no, row in rows:
        where = f"conditions {path.name}, row {row_no}"
        out.append(_condition(row, header, _rig_name(row, where), ("rig",), where, built)[0])
    if not out:
        raise InputError(f"conditions {str(path)!r}: no rows")
    return out
