"""The statistics of model against measurements: per condition, per rig and observable, overall; in numbers and words.

Per condition: measured mean and 95 % CI (Student t over the replicates), simulated mean and 95 % CI over the
seeds, residual (measured - simulated), standardised residual (residual over the combined standard error) and
implausibility (|residual| over the combined standard error; flagged above the cutoff 3, Pukelsheim's three-sigma rule as
used in history matching). Per rig and observable: RMS relative error and, for each condition variable that
varies, a weighted least-squares test of the relative residual's trend against it. Overall: RMS relative error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import stats

from calibration.data.measurements import MeasurementSet
from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF, SCATTER_ALPHA, TREND_ALPHA, rms_relative, summarize


def _mean_ci(values):
    """(mean, se, ci95 pair, n) of a sample by the shared rule; NaN where one replicate leaves them unknown (the
    records' arithmetic and JSON take NaN as missing: jsonio writes it as null)."""
    s = summarize(values)
    nan = float("nan")
    return (nan if s.mean is None else s.mean, nan if s.se is None else s.se,
            (nan, nan) if s.ci95 is None else s.ci95, s.n)


def condition_stats(measurements: MeasurementSet, simulated: dict) -> list[dict]:
    """One record per (condition, observable)."""
    records = []
    for (cond, obs), values in measurements.groups.items():
        runs = simulated[cond]
        sim_values = [o.values[obs] for o in runs if o.ok]
        # (seed, value) of every run: compare runs every condition with the same seeds (common random numbers), so
        # the simulated means of two conditions share their seeds' luck; the trend test needs that covariance.
        sim_runs = [[int(o.seed), float(o.values[obs])] for o in runs if o.ok]
        failures = [o.reason for o in runs if not o.ok]
        m_mean, m_se, m_ci, m_n = _mean_ci(values)
        s_mean, s_se, s_ci, s_n = _mean_ci(sim_values)
        # A single bench value has no spread of its own: its standard error is unknown, so only the
        # simulation's counts (the implausibility is then a lower bound on how far off the model is).
        combined = math.sqrt(sum(x ** 2 for x in (m_se, s_se) if math.isfinite(x)))
        residual = m_mean - s_mean
        z = residual / combined if combined > 0 else float("nan")
        records.append({
            "rig": cond.rig, "condition": cond.as_dict(), "label": cond.label(), "observable": obs,
            "measured_mean": m_mean, "measured_ci95": list(m_ci), "measured_n": m_n, "measured_se": m_se,
            "simulated_mean": s_mean, "simulated_ci95": list(s_ci), "simulated_n": s_n, "simulated_se": s_se,
            "simulated_runs": sim_runs,
            # One replicate's and one run's scatter, relative (sd / mean): the bench's and the model's.
            "measured_cv": _cv(m_se, m_n, m_mean), "simulated_cv": _cv(s_se, s_n, s_mean),
            "failed_runs": len(failures), "failure_reasons": sorted(set(failures)),
            # Undefined against a measured mean of 0 (legal data: a bean that did not bounce): None, never NaN.
            "residual": residual, "relative_error": residual / m_mean if m_mean else None,
            "standardised_residual": z, "implausibility": abs(z) if math.isfinite(z) else float("nan"),
            "implausible": bool(math.isfinite(z) and abs(z) > IMPLAUSIBILITY_CUTOFF),
        })
    return records


def simulated_mean_covariance(records) -> np.ndarray:
    """Covariance of the records' simulated means. Runs with the same seed at two conditions are paired (the
    Runner's seeds are the same at every condition of a comparison): cov(mean_i, mean_j) = n_ij c_ij / (n_i n_j),
    c_ij the covariance of the n_ij paired runs; conditions with no common seeds (or fewer than 3) are taken as
    independent. Made positive semi-definite (pairwise estimates need not be)."""
    k = len(records)
    runs = [dict((int(seed), v) for seed, v in r.get("simulated_runs", [])) for r in records]
    cov = np.zeros((k, k))
    for i in range(k):
        se = records[i]["simulated_se"]
        cov[i, i] = se ** 2 if math.isfinite(se) else 0.0
        for j in range(i):
            common = sorted(set(runs[i]) & set(runs[j]))
            if len(common) < 3 or not (cov[i, i] and cov[j, j]):
                continue
            a = np.array([runs[i][s] for s in common])
            b = np.array([runs[j][s] for s in common])
            c = float(np.cov(a, b)[0, 1]) * len(common) / (len(runs[i]) * len(runs[j]))
            cov[i, j] = cov[j, i] = c
    w, v = np.linalg.eigh(cov)
    return (v * np.clip(w, 0, None)) @ v.T


def _trend(records, variable):
    """Generalised least-squares slope of the relative residual (measured / simulated - 1) against a condition
    variable. The bench's replicates are independent between conditions, the model's runs are not (common seeds:
    a seed that tumbles the bean high at one height tends to at all of them): the residuals' covariance is the
    measured means' variances plus the simulated means' covariance, both through the ratio's first-order terms.
    A shared luck of the seeds then moves every residual together and is taken up by the intercept, not
    counted as noise against the slope."""
    x = np.array([r["condition"][variable] for r in records], float)
    if len(np.unique(x)) < 3:
        return None
    m = np.array([r["measured_mean"] for r in records], float)
    s = np.array([r["simulated_mean"] for r in records], float)
    y = m / s - 1
    m_var = np.array([r["measured_se"] ** 2 if math.isfinite(r["measured_se"]) else 0.0 for r in records])
    jac = -m / s ** 2                                   # d(m/s)/ds; d(m/s)/dm = 1/s
    cov_y = np.diag(m_var / s ** 2) + np.outer(jac, jac) * simulated_mean_covariance(records)
    # A floor (0.1 % of the ratio on the diagonal) so that noiseless stand-ins still give a finite test.
    cov_y += np.diag(np.full(len(x), 1e-6))
    X = np.column_stack([np.ones_like(x), x])
    W = np.linalg.inv(cov_y)
    cov = np.linalg.inv(X.T @ W @ X)
    beta = cov @ X.T @ W @ y
    resid = y - X @ beta
    dof = len(x) - 2
    # Scale by the observed scatter when it exceeds the stated errors (never trust small error bars blindly).
    s2 = max(float(resid @ W @ resid) / dof, 1.0) if dof > 0 else 1.0
    se_slope = math.sqrt(cov[1, 1] * s2)
    t = beta[1] / se_slope if se_slope > 0 else float("inf")
    p = float(2 * stats.t.sf(abs(t), dof)) if dof > 0 else float("nan")
    order = np.argsort(x)
    return {"variable": variable, "slope_per_unit": float(beta[1]), "p_value": p,
            "low": float(x[order[0]]), "high": float(x[order[-1]]),
            "ratio_at_low": float(1 + y[order[0]]), "ratio_at_high": float(1 + y[order[-1]])}


def _cv(se: float, n: int, mean: float) -> float:
    return se * math.sqrt(n) / abs(mean) if n >= 2 and mean and math.isfinite(se) else float("nan")


def scatter_test(records: list[dict]) -> dict | None:
    """The bench's replicate scatter against the model's run scatter over a rig's conditions: relative variances
    pooled over the conditions (weights n - 1), their ratio and a two-sided F test. None without replicates on
    both sides, or for a model that does not scatter at all (a deterministic stand-in: nothing to compare)."""
    def pooled(cv_key, n_key):
        pairs = [(r[cv_key], r[n_key] - 1) for r in records if math.isfinite(r[cv_key]) and r[n_key] >= 2]
        dof = sum(d for _, d in pairs)
        return (math.sqrt(sum(c ** 2 * d for c, d in pairs) / dof), dof) if dof else (float("nan"), 0)
    cv_m, dof_m = pooled("measured_cv", "measured_n")
    cv_s, dof_s = pooled("simulated_cv", "simulated_n")
    if not (dof_m and dof_s) or cv_s == 0:
        return None
    f = cv_m ** 2 / cv_s ** 2
    p = float(min(1.0, 2 * min(stats.f.cdf(f, dof_m, dof_s), stats.f.sf(f, dof_m, dof_s))))
    return {"measured_cv": cv_m, "simulated_cv": cv_s, "ratio": cv_m / cv_s, "p_value": p,
            "dof": [dof_m, dof_s]}


def summarise(records: list[dict]) -> dict:
    groups: dict = {}
    for r in records:
        groups.setdefault((r["rig"], r["observable"]), []).append(r)
    per_group, sentences = [], []
    for (rig, obs), recs in groups.items():
        rms = rms_relative(r["relative_error"] for r in recs)
        variables = sorted({k for r in recs for k in r["condition"]
                            if isinstance(r["condition"].get(k), (int, float)) and not isinstance(r["condition"].get(k), bool)})
        trends = [t for t in (_trend([r for r in recs if v in r["condition"]], v) for v in variables) if t]
        n_imp = sum(r["implausible"] for r in recs)
        scatter = scatter_test(recs)
        per_group.append({"rig": rig, "observable": obs, "conditions": len(recs), "rms_relative_error": rms,
                          "implausible": n_imp, "trends": trends, "scatter": scatter})
        sentences.append(_sentence(rig, obs, recs, trends, n_imp, rms, scatter))
    return {"per_rig": per_group, "rms_relative_error": rms_relative(r["relative_error"] for r in records),
            "where_it_fails": [s for s in sentences if s["fails"]], "sentences": [s["text"] for s in sentences]}


def _ratio_phrase(obs, var, recs):
    """For an observable in the unit of the condition (rebound_mm over drop_height_mm): how the ratio moves."""
    if obs.rsplit("_", 1)[-1] != var.rsplit("_", 1)[-1]:
        return ""
    recs = sorted((r for r in recs if var in r["condition"]), key=lambda r: r["condition"][var])
    lo, hi = recs[0], recs[-1]
    m0, m1 = lo["measured_mean"] / lo["condition"][var], hi["measured_mean"] / hi["condition"][var]
    s0, s1 = lo["simulated_mean"] / lo["condition"][var], hi["simulated_mean"] / hi["condition"][var]

    def move(a, b):
        return "stays flat" if abs(b / a - 1) < 0.05 else ("falls" if b < a else "rises")
    return (f"the ratio {obs}/{var} {move(m0, m1)} ({m0:.3g} -> {m1:.3g}) across {var} "
            f"{lo['condition'][var]:g}-{hi['condition'][var]:g} while the model's {move(s0, s1)} ({s0:.3g} -> {s1:.3g})")


def _sentence(rig, obs, recs, trends, n_imp, rms, scatter=None):
    significant = [t for t in trends if t["p_value"] < TREND_ALPHA]
    parts = []
    for t in significant:
        direction = "falls" if t["slope_per_unit"] < 0 else "rises"
        ratio = _ratio_phrase(obs, t["variable"], recs)
        parts.append((ratio + "; " if ratio else "") +
                     f"measured {obs} {direction} relative to the model as {t['variable']} rises "
                     f"({t['ratio_at_low']:.2f}x the model's at {t['variable']} = {t['low']:g}, "
                     f"{t['ratio_at_high']:.2f}x at {t['high']:g}; trend p = {t['p_value']:.2g})")
    if not parts:
        mean_ratio = float(np.nanmean([r["measured_mean"] / r["simulated_mean"] for r in recs]))
        if n_imp:
            parts.append(f"measured {obs} is {mean_ratio:.2f}x the model's with no clear trend")
        else:
            rms_text = "undefined: every measured mean is 0" if rms is None else f"{100 * rms:.1f} %"
            parts.append(f"the model matches {obs} within the scatter (RMS relative error {rms_text})")
    scatter_differs = scatter is not None and scatter["p_value"] < SCATTER_ALPHA
    if scatter_differs:
        who = ("the model's bean varies more from run to run than yours do (how it lands or lies matters more in "
               "the model than on the bench)" if scatter["simulated_cv"] > scatter["measured_cv"] else
               "your beans vary more than the model's one bean (bean-to-bean size and shape, or measurement noise, "
               "which the model does not have)")
        parts.append(f"your {obs} scatter {100 * scatter['measured_cv']:.0f} % a replicate, the model's "
                     f"{100 * scatter['simulated_cv']:.0f} % a run (F test p = {scatter['p_value']:.2g}): {who}")
    text = f"{rig}: " + "; ".join(parts) + f"; {n_imp} of {len(recs)} conditions implausible (|I| > {IMPLAUSIBILITY_CUTOFF:g})"
    return {"text": text, "fails": bool(n_imp or significant or scatter_differs)}


class ConditionRow(NamedTuple):
    """One compared condition, read by attribute (``Comparison.rows()``); the full record is in ``records``."""

    rig: str
    label: str
    observable: str
    measured_mean: float
    simulated_mean: float
    implausibility: float
    implausible: bool


@dataclass
class Comparison:
    records: list    # one dict a (condition, observable): the JSON form, every statistic
    summary: dict

    def rows(self) -> list[ConditionRow]:
        """The conditions, each as a ConditionRow."""
        return [ConditionRow(*(r[f] for f in ConditionRow._fields)) for r in self.records]

    @property
    def sentences(self) -> list[str]:
        """Per rig and observable, in words: where the model fails or that it matches."""
        return list(self.summary["sentences"])

    def to_dict(self) -> dict:
        return {"conditions": self.records, **self.summary}


def compare_runs(measurements: MeasurementSet, simulated: dict) -> Comparison:
    """Measured against simulated ({condition: [observation, ...]}): per condition, per rig, overall, in words."""
    records = condition_stats(measurements, simulated)
    return Comparison(records, summarise(records))
