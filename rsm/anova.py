"""ANOVA of a quadratic response surface, laid out as Design-Expert does.

Term sums of squares are partial (type III) and computed in coded units (each factor centred), which is what
makes the main effects' rows match Design-Expert's: in natural units a main effect's partial SS also absorbs
parts of the interactions. Lack of fit is split from pure error using the replicated points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats
from sklearn.preprocessing import PolynomialFeatures

from rsm.model import term_names, term_order


@dataclass
class AnovaTable:
    rows: dict = field(default_factory=dict)  # source -> {ss, df, ms, f, p}
    r2: float = float("nan")
    r2_adj: float = float("nan")
    r2_pred: float = float("nan")
    cv_pct: float = float("nan")
    adequate_precision: float = float("nan")
    press: float = float("nan")
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"anova": self.rows, "r2": self.r2, "r2_adj": self.r2_adj, "r2_pred": self.r2_pred,
                "cv_pct": self.cv_pct, "adequate_precision": self.adequate_precision, "press": self.press,
                "notes": self.notes}

    def format(self) -> str:
        lines = [f"{'source':>12} {'SS':>11} {'df':>4} {'MS':>11} {'F':>9} {'p':>9}"]
        for source, r in self.rows.items():
            def f(v, w, fmt):
                return f"{'':>{w}}" if v is None else f"{v:>{w}{fmt}}"
            lines.append(f"{source:>12} {f(r['ss'], 11, '.4f')} {r['df']:>4} {f(r.get('ms'), 11, '.4f')} "
                         f"{f(r.get('f'), 9, '.2f')} {f(r.get('p'), 9, '.4f')}")
        lines.append(f"R² {self.r2:.4f}   adjusted R² {self.r2_adj:.4f}   predicted R² {self.r2_pred:.4f}   "
                     f"CV {self.cv_pct:.2f} %   adequate precision {self.adequate_precision:.2f}")
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)


def _sse(M, y):
    beta, *_ = np.linalg.lstsq(M, y, rcond=None)
    r = y - M @ beta
    return float(r @ r), beta


def anova(X, y, *, center=None, step=None, factor_names=None) -> AnovaTable:
    """Design-Expert-style ANOVA of the full quadratic model of y on X (shape (N, k)).

    center, step : the coding used for the partial SS (default: midpoint and half-range of X). Only the
        centre changes the main effects' rows; the step does not change any SS.
    Raises ValueError when there are too few runs for the model (N must exceed the 1 + 2k + k(k-1)/2 terms) or
    when the design cannot estimate every term (aliased terms, named, as Design-Expert refuses them: a constant
    factor, one factor a multiple of another, too few distinct points).
    """
    X, y = np.asarray(X, float), np.asarray(y, float)
    if X.ndim != 2 or y.shape != (len(X),):
        raise ValueError(f"anova: need X of shape (N, k) and y of shape (N,), got {X.shape}, {y.shape}")
    n, k = X.shape
    p = 1 + 2 * k + k * (k - 1) // 2
    if n <= p:
        raise ValueError(f"too few runs for a quadratic model in {k} factors: {n} runs, need more than {p} "
                         f"(the model has {p} coefficients and the residual needs at least one degree of freedom)")
    lo, hi = X.min(axis=0), X.max(axis=0)
    center = (lo + hi) / 2 if center is None else np.asarray(center, float)
    step = np.where(hi > lo, (hi - lo) / 2, 1.0) if step is None else np.asarray(step, float)
    coded = (X - center) / step
    M = np.column_stack([np.ones(n), PolynomialFeatures(2, include_bias=False).fit_transform(coded)])
    names = term_names(k, factor_names)
    aliased = aliased_terms(M, ["intercept"] + names)
    if aliased:
        raise ValueError(f"the design cannot estimate every term of the quadratic model: {', '.join(aliased)} "
                         f"{'is' if len(aliased) == 1 else 'are'} aliased with earlier terms (a constant factor, one "
                         "factor a multiple of another, or too few distinct points); drop or vary the factors "
                         "involved")
    sse, _ = _sse(M, y)
    sst = float(((y - y.mean()) ** 2).sum())
    df_res = n - p
    mse = sse / df_res
    table = AnovaTable()
    model_ss = sst - sse
    table.rows["model"] = _row(model_ss, p - 1, mse, df_res)
    order = term_order(k, factor_names)
    for name in order:
        j = 1 + names.index(name)
        ss = _sse(np.delete(M, j, axis=1), y)[0] - sse
        table.rows[name] = _row(ss, 1, mse, df_res)
    table.rows["residual"] = {"ss": sse, "df": int(df_res), "ms": mse, "f": None, "p": None}
    # Pure error from replicated factor settings; lack of fit is the rest of the residual.
    _, groups = np.unique(np.round(X, 10), axis=0, return_inverse=True)
    groups = groups.ravel()
    n_groups = groups.max() + 1
    ss_pe = float(sum(((y[groups == g] - y[groups == g].mean()) ** 2).sum() for g in range(n_groups)))
    df_pe = int(n - n_groups)
    df_lof = int(n_groups - p)
    if df_pe > 0 and df_lof > 0:
        ms_pe = ss_pe / df_pe
        ss_lof = sse - ss_pe
        f_lof = (ss_lof / df_lof) / ms_pe if ms_pe > 0 else float("inf")
        table.rows["lack_of_fit"] = {"ss": ss_lof, "df": df_lof, "ms": ss_lof / df_lof, "f": f_lof,
                                     "p": float(stats.f.sf(f_lof, df_lof, df_pe))}
        table.rows["pure_error"] = {"ss": ss_pe, "df": df_pe, "ms": ms_pe, "f": None, "p": None}
    elif df_pe == 0:
        table.notes.append("no replicated runs: lack of fit cannot be separated from pure error "
                           "(add centre points or repeat a run)")
    else:
        table.notes.append("no distinct points beyond the model's terms: lack of fit has no degrees of freedom")
    table.rows["total"] = {"ss": sst, "df": int(n - 1), "ms": None, "f": None, "p": None}
    table.r2 = 1 - sse / sst
    table.r2_adj = 1 - mse / (sst / (n - 1))
    # Leverages from a thin QR (N x p), not the N x N hat matrix: 100k runs need 8 MB, not 75 GB.
    Q, _ = np.linalg.qr(M)
    fitted = Q @ (Q.T @ y)
    resid = y - fitted
    h = np.clip((Q ** 2).sum(axis=1), None, 1 - 1e-12)
    table.press = float(((resid / (1 - h)) ** 2).sum())
    table.r2_pred = 1 - table.press / sst
    table.cv_pct = 100 * np.sqrt(mse) / float(np.mean(y))
    table.adequate_precision = float((fitted.max() - fitted.min()) / np.sqrt(p * mse / n))
    return table


def _row(ss, df, mse, df_res):
    f = (ss / df) / mse if mse > 0 else float("inf")
    return {"ss": float(ss), "df": df, "ms": float(ss / df), "f": float(f), "p": float(stats.f.sf(f, df, df_res))}


def repeats_for_significance(f_model: float, df_model: int, df_resid: int, level: float = 0.05) -> int | None:
    """Repeats per design point that would make a model with this F significant, if the factors' effects are
    what the design saw: averaging r runs divides the scatter's variance by r, so the model's mean square
    becomes r (MS_model - MS_resid) + MS_resid and F_r = 1 + r (F - 1). None when F <= 1 (no effect seen above
    the scatter, nothing to scale). The residual df is kept as it is (conservative: more runs only add df)."""
    if not math.isfinite(f_model) or f_model <= 1.0:
        return None
    f_crit = float(stats.f.ppf(1.0 - level, df_model, df_resid))
    return max(2, math.ceil((f_crit - 1.0) / (f_model - 1.0)))


def aliased_terms(M: np.ndarray, names: list[str], tol: float = 1e-9) -> list[str]:
    """Columns of the model matrix M (N, p) that are linear combinations of the columns before them, by name:
    taken in model order, a term that does not raise the rank cannot be estimated apart from the others."""
    out, rank = [], 0
    scale = np.linalg.norm(M, axis=0)
    scale[scale == 0] = 1.0
    Ms = M / scale
    for j in range(M.shape[1]):
        r = np.linalg.matrix_rank(Ms[:, : j + 1], tol=tol * max(1, np.sqrt(len(M))))
        if r == rank:
            out.append(names[j])
        rank = r
    return out
