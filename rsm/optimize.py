"""Optimise a fitted surface inside bounds, and find every factor combination that reaches a target."""
from __future__ import annotations

import itertools

import numpy as np
from scipy import optimize


def _check_bounds(bounds, k):
    b = np.asarray(bounds, float)
    if b.shape != (k, 2) or np.any(b[:, 1] <= b[:, 0]):
        raise ValueError(f"bounds: need {k} (low, high) pairs with low < high, got {bounds!r}")
    return b


def optimize_surface(model, bounds, *, goal: str = "minimize", target: float | None = None, starts: int = 20,
                     seed: int = 0) -> dict:
    """Minimise, maximise or hit ``target`` with the fitted surface inside ``bounds`` (eq. 14 of the paper).

    Multiple starts (seeded uniform draws inside the bounds, plus the centre) guard against local optima of a
    saddle-shaped quadratic. Returns {"x": best point, "value": prediction there, "starts": [...]}.
    """
    k = model.n_features_in_
    b = _check_bounds(bounds, k)
    if goal not in ("minimize", "maximize", "target"):
        raise ValueError(f"goal = {goal!r}: must be minimize, maximize or target")
    if goal == "target" and target is None:
        raise ValueError("goal = 'target' needs a target value")
    sign = -1.0 if goal == "maximize" else 1.0

    def objective(x):
        v = float(model.predict(x[None, :])[0])
        return (v - target) ** 2 if goal == "target" else sign * v

    rng = np.random.default_rng(seed)
    x0s = np.vstack([b.mean(axis=1), b[:, 0] + rng.random((max(starts - 1, 0), k)) * (b[:, 1] - b[:, 0])])
    runs = []
    for x0 in x0s:
        res = optimize.minimize(objective, x0, method="L-BFGS-B", bounds=b)
        runs.append({"x": res.x.tolist(), "value": float(model.predict(res.x[None, :])[0]), "objective": float(res.fun)})
    best = min(runs, key=lambda r: r["objective"])
    return {"x": best["x"], "value": best["value"], "goal": goal, "target": target, "starts": runs, "seed": seed}


def target_set(model, bounds, target: float, tolerance: float, *, points_per_axis: int = 41) -> dict:
    """All grid points inside ``bounds`` where the surface is within ``tolerance`` of ``target``.

    A response surface rarely has one answer: for three factors the solutions of f = target form a surface in
    factor space. Returns {"points": (M, k) list, "predictions": (M,) list, "fraction": share of the box}.
    """
    k = model.n_features_in_
    b = _check_bounds(bounds, k)
    axes = [np.linspace(lo, hi, points_per_axis) for lo, hi in b]
    grid = np.array(list(itertools.product(*axes)))
    pred = model.predict(grid)
    hit = np.abs(pred - target) <= tolerance
    return {"points": grid[hit].tolist(), "predictions": pred[hit].tolist(), "fraction": float(hit.mean()),
            "target": target, "tolerance": tolerance}
