"""`beancal rsm fit`: a quadratic response surface and its ANOVA on any design table (CSV)."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np


def read_table(path: str | Path, columns: list[str]) -> dict[str, np.ndarray]:
    """Numeric columns of a CSV with a header (lines starting with # are comments).

    Raises ValueError naming the file, the column and the row for a missing column or a non-numeric cell.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"table {str(path)!r}: no such file")
    with open(path, newline="", encoding="utf-8") as fh:
        lines = [line for line in fh if line.strip() and not line.lstrip().startswith("#")]
    reader = csv.DictReader(lines)
    header = reader.fieldnames or []
    missing = [c for c in columns if c not in header]
    if missing:
        raise ValueError(f"table {str(path)!r}: no column {missing[0]!r}; columns are: {', '.join(header)}")
    out = {c: [] for c in columns}
    for row_no, row in enumerate(reader, start=2):
        for c in columns:
            try:
                out[c].append(float(row[c]))
            except (TypeError, ValueError):
                raise ValueError(f"table {str(path)!r}, row {row_no}, column {c!r}: {row[c]!r} is not a number") from None
    return {c: np.asarray(v) for c, v in out.items()}


def rsm_fit(table: str, factors: list[str], response: str, plots_dir: str | None = None) -> dict:
    from rsm.anova import anova
    from rsm.model import QuadraticRSM
    from rsm.plots import diagnostic_plots, surface_plots
    if len(factors) < 1 or len(set(factors)) != len(factors):
        raise ValueError(f"--factors {','.join(factors)!r}: need distinct column names")
    if response in factors:
        raise ValueError(f"--response {response!r} is also a factor")
    data = read_table(table, factors + [response])
    X = np.column_stack([data[f] for f in factors])
    y = data[response]
    names = [chr(ord("A") + i) for i in range(len(factors))]
    table_anova = anova(X, y, factor_names=names)  # raises on too few runs
    model = QuadraticRSM(factor_names=names).fit(X, y)
    result = {
        "table": str(table), "factors": dict(zip(names, factors)), "response": response, "runs": int(len(y)),
        "coefficients": model.coef_, "coefficients_coded": model.coef_coded_,
        "coding": {"center": model.center_.tolist(), "step": model.step_.tolist()},
        "equation": model.equation(), **table_anova.as_dict(),
    }
    if plots_dir:
        bounds = np.column_stack([X.min(axis=0), X.max(axis=0)])
        paths = surface_plots(model, bounds, plots_dir, names=factors, response=response)
        paths += diagnostic_plots(model, X, y, plots_dir, response=response)
        result["plots"] = [str(p) for p in paths]
    result["_anova_text"] = table_anova.format()
    return result


def format_fit(result: dict) -> str:
    lines = [f"quadratic response surface of {result['response']} on "
             + ", ".join(f"{k} = {v}" for k, v in result["factors"].items()) + f" ({result['runs']} runs)",
             f"natural units: {result['response']} = {result['equation']}",
             "coded units (" + ", ".join(f"{k}: {c:.4g} ± {s:.4g}" for k, c, s in zip(
                 result["factors"], result["coding"]["center"], result["coding"]["step"])) + "):",
             "  " + ", ".join(f"{t} {v:.4f}" for t, v in result["coefficients_coded"].items()), "",
             result["_anova_text"]]
    if "plots" in result:
        lines.append("plots: " + ", ".join(result["plots"]))
    return "\n".join(lines)


def public(result: dict) -> dict:
    return {k: v for k, v in result.items() if not k.startswith("_")}


def to_json(result: dict) -> str:
    return json.dumps(public(result), indent=2)
