"""A single-factor step's statistics: the quadratic response curve through level means, its inverse at a measured
value, and the uncertainty of that inverse (the calibrated value's own 95 % CI).

The CI is a bootstrap over runs: each level's runs are resampled with replacement, the curve refitted to the
resampled level means with the same weights, and the curve solved again; the 2.5 and 97.5 % quantiles of the
solutions are the interval. It assumes the levels' runs are independent of each other (every level its own seeds:
levels that share seeds share their orientations' luck, and resampling them independently would understate it). It
covers the runs' scatter, not the quadratic's shape: on a rig whose runs do not scatter (the slide, the roll) the
interval is the solution itself, and only the verification tests the curve. Checked against repeats of the whole
step with other seeds in ``bench/bench_steel_streams.py``.

Pure numpy: nothing here knows of rigs or PyBullet.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from calibration.stats.rules import CI_QUANTILE, Z_95

# Bootstrap resamples of one step: 2000 puts the 2.5 % quantile's own Monte-Carlo error below ~3 % of the interval.
BOOTSTRAP_RESAMPLES = 2000


def fit_quadratic(x, y, weights=None) -> tuple[np.ndarray, float]:
    """Least-squares y = a x^2 + b x + c, each point weighted by ``weights`` (a level's runs: its mean's variance
    is the runs' over n); returns ([a, b, c], R^2 of the points given, weighted likewise).

    x, y, weights : (L,) arrays, L >= 3.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    w = np.ones_like(x) if weights is None else np.asarray(weights, float)
    if x.shape != y.shape or x.shape != w.shape or x.ndim != 1 or len(x) < 3:
        raise ValueError(f"fit_quadratic: x, y and weights must be 1-D of one length >= 3; got {x.shape}, {y.shape}, "
                         f"{w.shape}")
    coeffs = np.polyfit(x, y, 2, w=np.sqrt(w))
    resid = y - np.polyval(coeffs, x)
    mean = float(np.average(y, weights=w))
    ss_tot = float((w * (y - mean) ** 2).sum())
    r2 = 1.0 - float((w * resid ** 2).sum()) / ss_tot if ss_tot > 0 else float("nan")
    return coeffs, r2


def invert_quadratic(coeffs, target: float, low: float, high: float) -> tuple[float | None, str, str]:
    """Solve curve(x) = target on [low, high].

    Returns (value, status, message) with status "ok", "outside" (the target is outside the curve's values on
    the range; message suggests a range) or "not_monotonic" (the curve turns inside the range, so the answer
    is not unique there).
    """
    a, b, c = (float(v) for v in coeffs)
    grid = np.linspace(low, high, 2001)
    values = np.polyval(coeffs, grid)
    slope = 2 * a * grid + b
    if values.min() <= target <= values.max():
        # Where the target is crossed on the grid: once is an answer, even if a noisy curve turns near an end of the
        # range (a drop curve through 10 runs a level did, at 0.309 on [0.3, 0.6], with the answer at 0.48).
        above = values >= target
        crossings = int(np.count_nonzero(above[1:] != above[:-1]))
        if crossings > 1 or (crossings == 0 and np.any(slope > 0) and np.any(slope < 0)):
            turn = -b / (2 * a)
            return None, "not_monotonic", (
                f"the fitted curve turns at {turn:.4g} inside [{low:g}, {high:g}]; the measured value is reached "
                f"more than once or near the turning point: narrow the range to one side of {turn:.4g}")
        roots = [r.real for r in np.roots([a, b, c - target]) if abs(r.imag) < 1e-12 and low - 1e-12 <= r.real <= high + 1e-12]
        if len(roots) != 1:  # linear curve, a root at an end, or a numerical edge: the crossing on the grid
            i = max(0, min(len(grid) - 2, int(np.flatnonzero(above[1:] != above[:-1])[0]) if crossings else 0))
            f0, f1 = values[i], values[i + 1]
            return float(grid[i] + (target - f0) / (f1 - f0) * (grid[i + 1] - grid[i]) if f1 != f0 else grid[i]), "ok", ""
        return float(roots[0]), "ok", ""
    # Outside: estimate where the response would reach the target from the end nearest to it.
    end = low if abs(values[0] - target) < abs(values[-1] - target) else high
    f_end, s_end = float(np.polyval(coeffs, end)), float(2 * a * end + b)
    estimate = end + (target - f_end) / s_end if s_end != 0 else float("nan")
    span = high - low
    if math.isfinite(estimate):
        suggest = (min(low, estimate - 0.25 * span), max(high, estimate + 0.25 * span))
        hint = f"try the range {suggest[0]:.4g}-{suggest[1]:.4g} (a linear extrapolation puts it near {estimate:.4g})"
    else:
        hint = "the response is flat at the range's end: this parameter may not control this observable here"
    return None, "outside", (f"the measured value {target:g} lies outside the simulated response "
                             f"{values.min():.4g}-{values.max():.4g} on [{low:g}, {high:g}]; {hint}")


@dataclass(frozen=True)
class RootInterval:
    """The calibrated value's 95 % CI from the bootstrap, and what it means on the response.

    ci95 : (low, high) in the parameter's units; a bound is None where more than 2.5 % of the resampled curves do
        not reach the target inside the range on that side (the interval is open there).
    slope : the curve's slope at the solution (response units per parameter unit).
    response_half_width : |slope| x half the interval: how far the response at the solution is unsure (inf where
        the interval is open).
    resamples : bootstrap resamples; unresolved : the share of them whose curve did not reach the target in range.
    """

    ci95: tuple[float | None, float | None]
    slope: float
    response_half_width: float
    resamples: int
    unresolved: float
    method: str = "bootstrap over each level's runs (percentile, weighted refit)"

    def to_dict(self) -> dict:
        return {"ci95": list(self.ci95), "slope": self.slope, "response_half_width": self.response_half_width,
                "resamples": self.resamples, "unresolved": self.unresolved, "method": self.method}


def _roots_in(coeffs: np.ndarray, target: float, low: float, high: float, near: float) -> np.ndarray:
    """Vectorised: each row's (a, b, c) solved for a x^2 + b x + c = target, the root in [low, high] nearest
    ``near``; +inf / -inf where the curve does not reach the target in range (the side it lies beyond), so that
    quantiles stay ordered. coeffs : (B, 3)."""
    a, b, c = coeffs[:, 0], coeffs[:, 1], coeffs[:, 2] - target
    span = high - low
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = b * b - 4 * a * c
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        # The stable pair of roots; a ~ 0 falls back on the line's root.
        q = -0.5 * (b + np.copysign(sq, b))
        r1 = np.where(np.abs(a) > 1e-12 * np.abs(b) / span, q / a, -c / b)
        r2 = c / q
        best = np.full(len(a), np.nan)
        for r in (r1, r2):
            ok = np.isfinite(r) & (r >= low - 1e-9 * span) & (r <= high + 1e-9 * span)
            closer = ok & (~np.isfinite(best) | (np.abs(r - near) < np.abs(best - near)))
            best = np.where(closer, r, best)
    out = best
    missing = ~np.isfinite(out)
    if missing.any():
        # Beyond which end: the curve's end values against the target, with the mean slope's sign.
        f_low = a[missing] * low ** 2 + b[missing] * low + c[missing]
        f_high = a[missing] * high ** 2 + b[missing] * high + c[missing]
        rising = f_high >= f_low
        below = np.maximum(f_low, f_high) < 0   # the whole range under the target
        out[missing] = np.where(below == rising, np.inf, -np.inf)
    return out


def bootstrap_root(level_x, level_runs, target: float, low: float, high: float, value: float, *,
                   seed: int, resamples: int = BOOTSTRAP_RESAMPLES) -> RootInterval:
    """The 95 % CI of the solution of curve(x) = target, the curve refitted to resampled level means.

    level_x : (L,) the levels; level_runs : L sequences of the runs' values at each level (weights are their
    counts); value : the solution from the original runs (the root nearest it is taken in each resample);
    seed : the bootstrap's own generator seed (the same runs and seed give the same interval).
    """
    x = np.asarray(level_x, float)
    runs = [np.asarray(r, float) for r in level_runs]
    if len(x) != len(runs) or len(x) < 3 or any(len(r) == 0 for r in runs):
        raise ValueError(f"bootstrap_root: {len(x)} levels and {len(runs)} run lists; need >= 3 levels, each "
                         "with runs")
    n = np.array([len(r) for r in runs], float)
    if n.max() < 2:
        # One run a level shows no scatter to resample: the interval is unknown, not a point.
        (a, b, _), _ = fit_quadratic(x, [float(r.mean()) for r in runs], n)
        return RootInterval(ci95=(None, None), slope=float(2 * a * value + b), response_half_width=math.inf,
                            resamples=0, unresolved=1.0, method="unknown: no level has two runs")
    rng = np.random.default_rng(seed)
    means = np.empty((resamples, len(x)))
    for i, r in enumerate(runs):
        means[:, i] = r[rng.integers(0, len(r), size=(resamples, len(r)))].mean(axis=1)
    # Weighted least squares for every resample at once: (X' W X)^-1 X' W Y.
    design = np.stack([x ** 2, x, np.ones_like(x)], axis=1)
    lhs = design.T @ (n[:, None] * design)
    coeffs = np.linalg.solve(lhs, design.T @ (n[:, None] * means.T)).T
    roots = _roots_in(coeffs, target, low, high, value)
    unresolved = float(np.mean(~np.isfinite(roots)))
    # The inverted-CDF quantile picks a resample's root (no interpolation between +-inf and a number).
    q_low, q_high = np.quantile(roots, [1 - CI_QUANTILE, CI_QUANTILE], method="inverted_cdf")
    ci = (float(q_low) if math.isfinite(q_low) else None, float(q_high) if math.isfinite(q_high) else None)
    (a, b, _), _ = fit_quadratic(x, [float(r.mean()) for r in runs], n)
    slope = float(2 * a * value + b)
    half = (abs(slope) * (ci[1] - ci[0]) / 2) if None not in ci else math.inf
    return RootInterval(ci95=ci, slope=slope, response_half_width=float(half), resamples=resamples,
                        unresolved=unresolved)


def runs_for_response_half_width(run_sd: float, target_half_width: float, inflation: float = 1.25) -> int:
    """Runs near the solution for the curve's value there to be known to +-``target_half_width`` (95 %): the mean
    of N runs of scatter ``run_sd`` has that half-width at N = (1.96 sd / target)^2, and a quadratic through a few
    close levels loses a little to its slope and curvature (``inflation``, measured by the streams bench)."""
    if not (run_sd > 0 and target_half_width > 0):
        return 0
    return int(math.ceil(inflation * (Z_95 * run_sd / target_half_width) ** 2))
