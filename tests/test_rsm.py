"""rsm: designs, the QuadraticRSM estimator, the ANOVA (validated on the paper's Tables 4-5), optimisation."""
import json
import warnings

import numpy as np
import pytest

from calibration.cli import main
from calibration.paper.rsm_fit import read_table
from rsm.anova import anova
from rsm.designs import box_behnken, central_composite, rotatable_alpha, steepest_ascent_path, to_coded, to_natural
from rsm.model import QuadraticRSM
from rsm.optimize import optimize_surface, target_set

TABLE4 = "assets/table4_ccd.csv"


@pytest.fixture(scope="module")
def table4():
    d = read_table(TABLE4, ["A", "B", "C", "delta_pct"])
    return np.column_stack([d["A"], d["B"], d["C"]]), d["delta_pct"]


def test_steepest_ascent_reproduces_table2():
    path = steepest_ascent_path((0.34, 0.30, 0.065), (0.52, 0.60, 0.125), 7)
    t2 = read_table("assets/table2_steepest_ascent.csv", ["A", "B", "C"])
    assert np.allclose(path, np.column_stack([t2["A"], t2["B"], t2["C"]]), atol=1e-12)


def test_ccd_matches_the_papers_layout():
    d = central_composite(3, center_points=9)
    assert d.shape == (23, 3) and rotatable_alpha(3) == pytest.approx(1.682, abs=5e-4)
    assert (np.abs(d[:8]) == 1).all() and (np.abs(d[8:14]).max(axis=1) == pytest.approx(1.6818, abs=1e-4))
    assert (d[14:] == 0).all()
    assert central_composite(5, center_points=2).shape == (32 + 10 + 2, 5)
    assert box_behnken(3, center_points=3).shape == (15, 3)
    nat = to_natural(d, [0.43, 0.45, 0.095], [0.03, 0.05, 0.01])
    assert np.allclose(to_coded(nat, [0.43, 0.45, 0.095], [0.03, 0.05, 0.01]), d)
    with pytest.raises(ValueError, match="n_factors"):
        central_composite(1)


def test_quadratic_rsm_passes_sklearn_check_estimator():
    from sklearn.utils.estimator_checks import check_estimator
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_estimator(QuadraticRSM())


def test_table4_reproduces_eq13(table4):
    X, y = table4
    m = QuadraticRSM().fit(X, y)
    printed = {"intercept": 897.17, "A": -2211.69, "B": -1064.91, "C": -3974.84, "AB": 1600.14, "AC": 2459.99,
               "A2": 1484.22, "B2": 372.32, "C2": 14902.63}
    for term, value in printed.items():
        assert round(m.coef_[term], 2) == pytest.approx(value, abs=0.005), term
    # eq. (13) prints 459.99 for BC; Table 4 as printed gives 455.99 (docs/paper-notes.md, erratum 6).
    assert round(m.coef_["BC"], 2) == pytest.approx(455.99, abs=0.005)


def test_table4_reproduces_table5(table4):
    X, y = table4
    t = anova(X, y)
    r = t.rows
    assert (r["model"]["ss"], r["model"]["df"]) == (pytest.approx(204.90, abs=0.005), 9)
    assert r["model"]["f"] == pytest.approx(126.86, abs=0.005)
    assert (r["residual"]["ss"], r["residual"]["df"]) == (pytest.approx(2.33, abs=0.005), 13)
    lof, pe = r["lack_of_fit"], r["pure_error"]
    assert (lof["ss"], lof["df"], lof["f"], lof["p"]) == (pytest.approx(0.44, abs=0.005), 5,
                                                          pytest.approx(0.37, abs=0.005), pytest.approx(0.8557, abs=5e-5))
    assert (pe["ss"], pe["df"]) == (pytest.approx(1.89, abs=0.005), 8)
    assert (r["total"]["ss"], r["total"]["df"]) == (pytest.approx(207.23, abs=0.005), 22)
    assert t.r2 == pytest.approx(0.9887, abs=5e-5)
    # Each term's F and p as printed (Table 5), to its printed precision; "<0.0001" as an upper bound.
    printed = {"A": (26.96, 0.0002), "B": (0.53, 0.4808), "C": (137.84, None), "AB": (247.37, None),
               "AC": (28.50, 0.0001), "BC": (2.72, 0.1230), "A2": (281.09, None), "B2": (136.48, None),
               "C2": (390.92, None)}
    ss = {"A": 4.84, "B": 0.095, "C": 24.74, "AB": 44.39, "AC": 5.11, "BC": 0.49, "A2": 50.44, "B2": 24.49, "C2": 70.15}
    for term, (f, p) in printed.items():
        assert r[term]["ss"] == pytest.approx(ss[term], abs=0.0051), term
        assert r[term]["f"] == pytest.approx(f, abs=0.005), term
        if p is None:
            assert r[term]["p"] < 0.0001, term
        else:
            assert r[term]["p"] == pytest.approx(p, abs=5e-5), term


def test_prediction_standard_errors_grow_away_from_the_data(table4):
    X, y = table4
    m = QuadraticRSM().fit(X, y)
    _, se = m.predict_with_se(np.array([[0.43, 0.45, 0.095], [0.52, 0.60, 0.125]]))
    assert 0 < se[0] < se[1]


def test_optimum_inside_eq14_bounds(table4):
    X, y = table4
    m = QuadraticRSM().fit(X, y)
    bounds = [(0.37, 0.49), (0.35, 0.55), (0.075, 0.115)]
    best = optimize_surface(m, bounds, starts=10, seed=1)
    # docs/paper-notes.md erratum 7: the minimum lies near (0.370, 0.550, 0.094), not at the reported (0.39, 0.53, 0.092).
    assert best["x"] == pytest.approx([0.370, 0.550, 0.094], abs=0.002)
    assert best["value"] < float(m.predict([[0.39, 0.53, 0.092]])[0])
    hit = optimize_surface(m, bounds, goal="target", target=5.0, starts=5, seed=1)
    assert hit["value"] == pytest.approx(5.0, abs=1e-3)
    s = target_set(m, bounds, 5.0, 0.25, points_per_axis=15)
    assert len(s["points"]) > 5 and all(abs(v - 5.0) <= 0.25 for v in s["predictions"])


def test_anova_errors_and_no_replicates():
    rng = np.random.default_rng(0)
    X = rng.random((8, 3))
    with pytest.raises(ValueError, match="too few runs"):
        anova(X, rng.random(8))
    X = rng.random((15, 3))
    t = anova(X, X.sum(axis=1) ** 2 + rng.normal(0, 0.01, 15))
    assert "lack_of_fit" not in t.rows and "no replicated runs" in t.notes[0]


def test_rsm_fit_cli(tmp_path, capsys):
    assert main(["rsm", "fit", TABLE4, "--factors", "A,B,C", "--response", "delta_pct", "--json",
                 "--plots", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["coefficients"]) == {"intercept", "A", "B", "C", "AB", "AC", "BC", "A2", "B2", "C2"}
    assert {"model", "A", "residual", "lack_of_fit", "pure_error", "total"} <= set(out["anova"])
    assert out["r2"] == pytest.approx(0.9887, abs=5e-5) and "r2_adj" in out and "r2_pred" in out
    assert len(list(tmp_path.glob("*.png"))) == 4
    assert main(["rsm", "fit", TABLE4, "--factors", "A,B,D", "--response", "delta_pct"]) == 2
    assert "no column 'D'" in capsys.readouterr().err
