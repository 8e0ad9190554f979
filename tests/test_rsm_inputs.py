"""`rsm fit` on design tables that cannot support a quadratic, and an ANOVA of many runs."""

import numpy as np
import pytest

from calibration.cli import main


# -- item 3: rsm fit refuses what it cannot estimate, and scales -------------------------------------------------
def _table(tmp_path, X, y):
    path = tmp_path / "design.csv"
    path.write_text("A,B,C,y\n" + "".join(f"{a},{b},{c},{v}\n" for (a, b, c), v in zip(X, y)))
    return path

@pytest.mark.parametrize("make,needle", [
    (lambda X: np.column_stack([X[:, 0], 2 * X[:, 0], X[:, 2]]), "B, AB, B2, BC are aliased"),
    (lambda X: np.column_stack([X[:, 0], X[:, 1], np.full(len(X), 0.3)]), "C, AC, BC, C2 are aliased"),
    (lambda X: np.repeat(X[:1], len(X), axis=0), "A, B, C, A2, AB, AC, B2, BC, C2 are aliased"),
])
def test_rsm_fit_names_aliased_terms_and_exits_2(tmp_path, capsys, make, needle):
    from rsm import central_composite
    X = central_composite(3, center_points=9)
    y = 1 + X[:, 0] + np.random.default_rng(0).normal(0, 0.1, len(X))
    path = _table(tmp_path, make(X), y)
    assert main(["rsm", "fit", str(path), "--factors", "A,B,C", "--response", "y"]) == 2
    assert needle in capsys.readouterr().err

def test_anova_of_many_runs_needs_no_n_by_n_matrix():
    """60 000 runs: the hat matrix would be 28.8 GB; leverages from a thin QR need 5 MB."""
    from rsm import anova
    rng = np.random.default_rng(1)
    X = rng.random((60_000, 3))
    table = anova(X, X.sum(axis=1) + rng.normal(0, 0.1, len(X)))
    # y = sum(x) + N(0, 0.1): R² = var(sum x) / (var(sum x) + 0.01) = 0.25 / 0.26 (x ~ U(0, 1), var 1/12 each).
    assert table.r2 == pytest.approx(0.25 / 0.26, abs=0.005) and table.r2_pred == pytest.approx(table.r2, abs=1e-3)
