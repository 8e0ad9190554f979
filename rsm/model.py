"""QuadraticRSM: a full quadratic response surface as a scikit-learn estimator with named terms."""
from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import PolynomialFeatures
from sklearn.utils.validation import check_is_fitted, validate_data

LETTERS = "ABCDEFGHJKLMNPQRSTUVWXYZ"  # Design-Expert skips I and O


def term_names(n_factors: int, factor_names=None) -> list[str]:
    """Names of the quadratic terms in PolynomialFeatures(2) order, Design-Expert style.

    For three factors: A, B, C, A2, AB, AC, B2, BC, C2 (``term_order`` gives the paper's order).
    """
    names = list(factor_names) if factor_names is not None else list(LETTERS[:n_factors])
    out = list(names)
    for i in range(n_factors):
        for j in range(i, n_factors):
            out.append(f"{names[i]}2" if i == j else f"{names[i]}{names[j]}")
    return out


def term_order(n_factors: int, factor_names=None) -> list[str]:
    """Linear terms, then interactions, then squares (the order of the paper's eq. 13 and Table 5)."""
    names = list(factor_names) if factor_names is not None else list(LETTERS[:n_factors])
    inter = [f"{names[i]}{names[j]}" for i in range(n_factors) for j in range(i + 1, n_factors)]
    return names + inter + [f"{n}2" for n in names]


class QuadraticRSM(RegressorMixin, BaseEstimator):
    """Full second-order polynomial y = b0 + sum bi xi + sum bij xi xj + sum bii xi^2, by least squares.

    Parameters
    ----------
    factor_names : sequence of str or None
        Names of the factors (default A, B, C, ...), used to name the terms.
    coded_center, coded_step : sequence of float or None
        The coding natural = center + coded * step used for ``coef_coded_``; None codes each factor by the
        midpoint and half-range of the training data (so the data span -1..1).

    Attributes
    ----------
    coef_ : dict term -> coefficient in natural units ("intercept" included).
    coef_coded_ : dict term -> coefficient in coded units.
    terms_ : term names in PolynomialFeatures order.  n_features_in_ : int.
    """

    def __init__(self, factor_names=None, coded_center=None, coded_step=None):
        self.factor_names = factor_names
        self.coded_center = coded_center
        self.coded_step = coded_step

    def _design(self, X):
        return PolynomialFeatures(degree=2, include_bias=False).fit_transform(X)

    def fit(self, X, y):
        X, y = validate_data(self, X, y, y_numeric=True)
        n, k = X.shape
        p = 1 + 2 * k + k * (k - 1) // 2
        if self.factor_names is not None and len(self.factor_names) != k:
            raise ValueError(f"factor_names has {len(self.factor_names)} names for {k} factors")
        self.pipeline_ = make_pipeline(PolynomialFeatures(degree=2, include_bias=False), LinearRegression())
        self.pipeline_.fit(X, y)
        self.terms_ = term_names(k, self.factor_names)
        lin = self.pipeline_[-1]
        self.coef_ = {"intercept": float(lin.intercept_), **dict(zip(self.terms_, map(float, lin.coef_)))}
        center, step = self._coding(X)
        self.center_, self.step_ = center, step
        coded = LinearRegression().fit(self._design((X - center) / step), y)
        self.coef_coded_ = {"intercept": float(coded.intercept_), **dict(zip(self.terms_, map(float, coded.coef_)))}
        # For standard errors of predictions: (M^T M)^-1 and the residual mean square.
        M = np.column_stack([np.ones(n), self._design(X)])
        self.xtx_inv_ = np.linalg.pinv(M.T @ M)
        resid = y - self.pipeline_.predict(X)
        self.df_resid_ = n - p
        self.mse_ = float(resid @ resid / self.df_resid_) if self.df_resid_ > 0 else float("nan")
        return self

    def _coding(self, X):
        if self.coded_center is None:
            lo, hi = X.min(axis=0), X.max(axis=0)
            center, step = (lo + hi) / 2.0, (hi - lo) / 2.0
        else:
            center = np.asarray(self.coded_center, float)
            step = np.asarray(self.coded_step, float) if self.coded_step is not None else np.ones_like(center)
        return center, np.where(step == 0, 1.0, step)

    def predict(self, X):
        check_is_fitted(self, "pipeline_")
        X = validate_data(self, X, reset=False)
        return self.pipeline_.predict(X)

    def predict_with_se(self, X):
        """(prediction, standard error of the mean prediction), each shape (N,)."""
        check_is_fitted(self, "pipeline_")
        X = validate_data(self, X, reset=False)
        M = np.column_stack([np.ones(len(X)), self._design(X)])
        var = np.einsum("ij,jk,ik->i", M, self.xtx_inv_, M) * self.mse_
        return self.pipeline_.predict(X), np.sqrt(np.clip(var, 0, None))

    def equation(self, coded: bool = False, digits: int = 2) -> str:
        """The fitted polynomial as text, terms in the paper's order."""
        check_is_fitted(self, "pipeline_")
        coef = self.coef_coded_ if coded else self.coef_
        parts = [f"{coef['intercept']:.{digits}f}"]
        for t in term_order(self.n_features_in_, self.factor_names):
            v = coef[t]
            parts.append(f"{'-' if v < 0 else '+'} {abs(v):.{digits}f}{t.replace('2', '²')}")
        return " ".join(parts)
