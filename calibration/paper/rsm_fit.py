"""A quadratic response surface and its ANOVA on any design table (CSV): the library side of `beancal rsm fit`."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from calibration.data.tables import read_csv
from calibration.errors import InputError
from rsm.anova import AnovaTable, anova
from rsm.model import QuadraticRSM


def read_table(path: str | Path, columns: list[str]) -> dict[str, np.ndarray]:
    """Numeric columns of a CSV with a header (lines starting with # are comments).

    Raises InputError naming the file, the column and the row (the file's line) for a missing column or a
    non-numeric cell.
    """
    header, rows = read_csv(path, "table")
    missing = [c for c in columns if c not in header]
    if missing:
        raise InputError(f"table {str(path)!r}: no column {missing[0]!r}; columns are: {', '.join(header)}")
    out = {c: [] for c in columns}
    for row_no, row in rows:
        for c in columns:
            try:
                value = float(row[c])
            except (TypeError, ValueError):
                raise InputError(f"table {str(path)!r}, row {row_no}, column {c!r}: {row[c]!r} is not a number") from None
            if not np.isfinite(value):
                raise InputError(f"table {str(path)!r}, row {row_no}, column {c!r}: {row[c]!r} is not a finite number")
            out[c].append(value)
    return {c: np.asarray(v) for c, v in out.items()}


@dataclass(frozen=True)
class RsmFit:
    """A fitted surface and its ANOVA; ``to_dict()`` is the JSON form (coefficients, coding, equation, ANOVA)."""

    table: str
    factors: dict            # {"A": column, ...}
    response: str
    runs: int
    model: QuadraticRSM = field(repr=False)
    anova: AnovaTable = field(repr=False)
    X: np.ndarray = field(repr=False, compare=False, default=None)  # the design (runs x factors), for the plots
    y: np.ndarray = field(repr=False, compare=False, default=None)
    plots: list | None = None                                       # PNGs drawn by paper.figures.rsm_fit_figures

    def to_dict(self) -> dict:
        out = {"table": self.table, "factors": self.factors, "response": self.response,
               "runs": self.runs,
               "coefficients": self.model.coef_, "coefficients_coded": self.model.coef_coded_,
               "coding": {"center": self.model.center_.tolist(), "step": self.model.step_.tolist()},
               "equation": self.model.equation(), **self.anova.to_dict()}
        if self.plots is not None:
            out["plots"] = self.plots
        return out


def rsm_fit(table: str, factors: list[str], response: str) -> RsmFit:
    """Fit a full quadratic of ``response`` on ``factors`` (columns of the CSV ``table``), with its ANOVA (its
    figures: ``calibration.paper.figures.rsm_fit_figures``)."""
    if len(factors) < 1 or len(set(factors)) != len(factors):
        raise InputError(f"factors {','.join(factors)!r}: need distinct column names")
    if response in factors:
        raise InputError(f"response {response!r} is also a factor")
    data = read_table(table, factors + [response])
    X = np.column_stack([data[f] for f in factors])
    y = data[response]
    if len(y) and np.ptp(y) == 0:
        raise InputError(f"table {str(table)!r}: response {response!r} is {y[0]:g} in every row; a surface needs a "
                         "response that varies")
    names = [chr(ord("A") + i) for i in range(len(factors))]
    try:
        table_anova = anova(X, y, factor_names=names)
    except ValueError as exc:  # too few runs for the terms: the table's fault
        raise InputError(f"table {str(table)!r}: {exc}") from None
    model = QuadraticRSM(factor_names=names).fit(X, y)
    return RsmFit(table=str(table), factors=dict(zip(names, factors)), response=response, runs=int(len(y)), model=model,
                  anova=table_anova, X=X, y=y)
