"""The statistics of model against measurements: per condition, per rig and observable, overall; in numbers and words.

Per condition: measured mean and 95 % CI (Student t over the replicates), simulated mean and 95 % CI over the
seeds, residual (measured - simulated), standardised residual (residual over the combined standard error) and
implausibility (|residual| over the combined standard error; flagged above 3, Pukelsheim's three-sigma rule as
used in history matching). Per rig and observable: RMS relative error and, for each condition variable that
varies, a weighted least-squares test of the relative residual's trend against it. Overall: RMS relative error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from calibration.diagnosis.measurements import MeasurementSet

IMPLAUSIBLE = 3.0


def _mean_ci(values):
    v = np.asarray(values, float)
    n = len(v)
    if n == 0:
        return float("nan"), float("nan"), (float("nan"), float("nan")), 0
    mean = float(v.mean())
    if n < 2:
        return mean, float("nan"), (float("nan"), float("nan")), n
    se = float(v.std(ddof=1) / math.sqrt(n))
    half = float(stats.t.ppf(0.975, n - 1)) * se
    return mean, se, (mean - half, mean + half), n


def condition_stats(measurements: MeasurementSet, simulated: dict) -> list[dict]:
    """One record per (condition, observable)."""
    records = []
    for (cond, obs), values in measurements.groups.items():
        runs = simulated[cond]
        sim_values = [o.values[obs] for o in runs if o.ok]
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
            "failed_runs": len(failures), "failure_reasons": sorted(set(failures)),
            "residual": residual, "relative_error": residual / m_mean if m_mean else float("nan"),
            "standardised_residual": z, "implausibility": abs(z) if math.isfinite(z) else float("nan"),
            "implausible": bool(math.isfinite(z) and abs(z) > IMPLAUSIBLE),
        })
    return records


def _trend(records, variable):
    """Weighted LSQ slope of the relative residual (measured / simulated - 1) against a condition variable."""
    x = np.array([r["condition"][variable] for r in records], float)
    y = np.array([r["measured_mean"] / r["simulated_mean"] - 1 for r in records], float)
    se = np.array([math.sqrt(sum(v ** 2 for v in ((r["measured_se"] / r["simulated_mean"]) if math.isfinite(r["measured_se"]) else 0.0,
                                               (r["simulated_se"] / r["simulated_mean"]) if math.isfinite(r["simulated_se"]) else 0.0)))
                   for r in records])
    w = 1.0 / np.maximum(se, 1e-3) ** 2
    if len(np.unique(x)) < 3:
        return None
    X = np.column_stack([np.ones_like(x), x])
    W = np.diag(w)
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


def summarise(records: list[dict]) -> dict:
    groups: dict = {}
    for r in records:
        groups.setdefault((r["rig"], r["observable"]), []).append(r)
    per_group, sentences = [], []
    for (rig, obs), recs in groups.items():
        rel = np.array([r["relative_error"] for r in recs], float)
        rms = float(np.sqrt(np.nanmean(rel ** 2)))
        variables = sorted({k for r in recs for k in r["condition"]
                            if isinstance(r["condition"].get(k), (int, float)) and not isinstance(r["condition"].get(k), bool)})
        trends = [t for t in (_trend([r for r in recs if v in r["condition"]], v) for v in variables) if t]
        n_imp = sum(r["implausible"] for r in recs)
        per_group.append({"rig": rig, "observable": obs, "conditions": len(recs), "rms_relative_error": rms,
                          "implausible": n_imp, "trends": trends})
        sentences.append(_sentence(rig, obs, recs, trends, n_imp, rms))
    all_rel = np.array([r["relative_error"] for r in records], float)
    return {"per_rig": per_group, "rms_relative_error": float(np.sqrt(np.nanmean(all_rel ** 2))),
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


def _sentence(rig, obs, recs, trends, n_imp, rms):
    significant = [t for t in trends if t["p_value"] < 0.05]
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
            parts.append(f"the model matches {obs} within the scatter (RMS relative error {100 * rms:.1f} %)")
    text = f"{rig}: " + "; ".join(parts) + f"; {n_imp} of {len(recs)} conditions implausible (|I| > {IMPLAUSIBLE:g})"
    return {"text": text, "fails": bool(n_imp or significant)}


@dataclass
class Comparison:
    records: list
    summary: dict

    def as_dict(self) -> dict:
        return {"conditions": self.records, **self.summary}


def compare_runs(measurements: MeasurementSet, simulated: dict) -> Comparison:
    """Measured against simulated ({condition: [observation, ...]}): per condition, per rig, overall, in words."""
    records = condition_stats(measurements, simulated)
    return Comparison(records, summarise(records))
