"""History matching in waves: rule out the parameters a stochastic simulator cannot reconcile with a measurement.

The method of Vernon, Goldstein & Bower (2010, Bayesian Analysis 5, 619-669; the R package hmer): an emulator of
the simulator's *mean* output is fitted to the runs made so far, and a parameter point x is implausible when

    I(x) = |z - E[f(x)]| / sqrt(V_obs + V_em(x) + V_disc) > cutoff      (3 by default; Pukelsheim's 3-sigma rule)

with z the measurement, V_obs the variance of the measured mean, V_em(x) the emulator's variance of the model's
mean at x (not one run's scatter: calibration/diagnosis/mean_emulator.py) and V_disc a model discrepancy.
Each wave runs new points only inside the region not yet ruled out, so the emulator becomes accurate where it
matters; the waves stop when that region stops shrinking or the emulator there is already more certain than the
measurement. The answer is the not-ruled-out set, not a point.

Nothing here knows about rigs: ``simulate(points, wave)`` returns one value (or None for a failed run) per point,
so the method is tested on functions whose answer is known (tests/test_history_matching.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.stats import qmc

from calibration.diagnosis.mean_emulator import ConditionEmulator

CUTOFF = 3.0
CLOUD = 20000          # candidate points per wave to map the not-ruled-out region
SHRINK_STOP = 0.10     # stop when a wave shrinks the region by less than this fraction of it


@dataclass
class Wave:
    points: np.ndarray               # (n, d) parameters run in this wave
    values: list                     # one value per point (None: failed run)
    fraction: float                  # of the box not ruled out after this wave's emulator
    emulator_sd_max: float           # largest emulator sd over the not-ruled-out region
    run_sd: float                    # one run's scatter as the emulator estimates it
    emulator: ConditionEmulator = field(default=None, repr=False)
    v_obs: float = 0.0

    def as_dict(self) -> dict:
        return {"runs": len(self.points), "failed": sum(v is None for v in self.values), "fraction": self.fraction,
                "emulator_sd_max": self.emulator_sd_max, "run_sd": self.run_sd}


@dataclass
class MatchResult:
    names: list
    bounds: np.ndarray
    target: float
    obs_sd: float
    waves: list
    plausible: np.ndarray            # (m, d) candidate points not ruled out by the last emulator
    implausibility: np.ndarray       # (m,) their I
    emulator: ConditionEmulator = field(repr=False)
    stop_reason: str = ""

    def contains(self, points, v_disc: float = 0.0, cutoff: float = CUTOFF) -> np.ndarray:
        """Whether each point survives every wave (not ruled out by any wave's emulator)."""
        points = np.atleast_2d(np.asarray(points, float))
        ok = np.ones(len(points), bool)
        for w in self.waves:
            I, _ = implausibility(w.emulator, points, self.target, w.v_obs, v_disc)
            ok &= I <= cutoff
        return ok

    @property
    def fraction(self) -> float:
        return self.waves[-1].fraction if self.waves else 1.0

    def ranges(self) -> dict:
        if not len(self.plausible):
            return {}
        return {n: [float(self.plausible[:, i].min()), float(self.plausible[:, i].max())]
                for i, n in enumerate(self.names)}

    def all_runs(self) -> tuple[np.ndarray, list]:
        pts = np.concatenate([w.points for w in self.waves]) if self.waves else np.zeros((0, len(self.names)))
        return pts, [v for w in self.waves for v in w.values]


def space_filling(n: int, bounds: np.ndarray, seed: int) -> np.ndarray:
    """n points of a scrambled Latin hypercube over the box (scipy.stats.qmc), seeded."""
    unit = qmc.LatinHypercube(d=len(bounds), seed=seed).random(n)
    return qmc.scale(unit, bounds[:, 0], bounds[:, 1])


def maximin_subset(candidates: np.ndarray, n: int, bounds: np.ndarray, existing: np.ndarray) -> np.ndarray:
    """n of the candidates chosen greedily, each the farthest (in box-scaled units) from the points already
    run and chosen: the next wave spreads over the region instead of clustering where the cloud is dense."""
    width = bounds[:, 1] - bounds[:, 0]
    cu = (candidates - bounds[:, 0]) / width
    chosen = []
    ref = (existing - bounds[:, 0]) / width if len(existing) else np.zeros((0, len(bounds)))
    dmin = np.full(len(cu), np.inf) if not len(ref) else \
        np.min(np.linalg.norm(cu[:, None, :] - ref[None, :, :], axis=2), axis=1)
    for _ in range(min(n, len(cu))):
        i = int(np.argmax(dmin))
        chosen.append(i)
        dmin = np.minimum(dmin, np.linalg.norm(cu - cu[i], axis=1))
    return candidates[chosen]


def implausibility(emulator: ConditionEmulator, points: np.ndarray, target: float, v_obs: float,
                   v_disc: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(I, emulator sd) at each point: the emulator's mean and the variance of that mean against the target.

    The variance is at least run scatter^2 / runs: no emulator knows the mean anywhere better than the mean of
    all its runs would (a GP fitted to noise alone turns flat, and takes its prior mean, the runs' average, as
    exact: 0.12 deg where 9 runs of sd 8.5 deg say 2.8)."""
    mean, var = emulator.predict_many(points)
    var = np.maximum(var, emulator.run_sd_ ** 2 / max(1, emulator.n_runs_))
    return np.abs(target - mean) / np.sqrt(v_obs + var + v_disc), np.sqrt(var)


def history_match(simulate: Callable[[np.ndarray, int], list], names, bounds, target: float, *,
                  obs_sd: float | None = None, obs_repeats: int = 10, wave_sizes=(8, 6, 6), cutoff: float = CUTOFF,
                  discrepancy_sd: float = 0.0, replicated_points: int = 3, replicate_runs: int = 1,
                  seed: int = 0) -> MatchResult:
    """Waves of runs until the not-ruled-out region stops shrinking.

    simulate(points, wave) -> one value per point (None for a failed run); a point listed twice is two runs.
    wave_sizes : design points per wave; wave 1 also reruns its first ``replicated_points`` points
        ``replicate_runs`` more times, so one run's scatter is measured, not guessed.
    obs_sd : standard error of the measured mean; None: the model's own run scatter / sqrt(obs_repeats) (the
        measurement's repeatability taken as the model's, when the bench reports no spread).
    """
    bounds = np.asarray(bounds, float)
    rng_seed = int(seed)
    waves: list[Wave] = []
    cloud = space_filling(CLOUD, bounds, rng_seed + 1)
    region = cloud
    stop = f"ran the {len(wave_sizes)} waves allowed"
    emulator = None
    I = np.zeros(len(cloud))
    in_region = np.ones(len(cloud), bool)
    for w, size in enumerate(wave_sizes):
        if w == 0:
            points = space_filling(size, bounds, rng_seed)
            # Replicates measure one run's scatter directly: with one run a point a GP's white-noise term can
            # collapse and the emulator interpolate the noise (seen here: 0.0003 deg on heaps of sd 1.8).
            points = np.concatenate([points] + [points[:replicated_points]] * replicate_runs)
        else:
            done = np.concatenate([wv.points for wv in waves])
            points = maximin_subset(region, size, bounds, done)
        values = simulate(points, w)
        all_pts = np.concatenate([wv.points for wv in waves] + [points])
        all_vals = [v for wv in waves for v in wv.values] + list(values)
        ok = [i for i, v in enumerate(all_vals) if v is not None]
        if len(ok) < len(names) + 2:
            raise ValueError(f"history matching: only {len(ok)} of {len(all_vals)} runs succeeded, too few to "
                             "emulate")
        thetas, groups = _grouped(all_pts[ok], [all_vals[i] for i in ok])
        fallback = None
        if not any(len(g) > 1 for g in groups):
            # No replicate survived (failed runs): a linear fit's residual scatter stands in for one run's. It
            # holds the linear model's misfit too, so it errs wide (a larger set), never narrow.
            X = np.column_stack([np.ones(len(thetas)), (thetas - bounds[:, 0]) / (bounds[:, 1] - bounds[:, 0])])
            y = np.array([g[0] for g in groups])
            resid = y - X @ np.linalg.lstsq(X, y, rcond=None)[0]
            fallback = float(math.sqrt((resid ** 2).sum() / max(1, len(y) - X.shape[1])))
        emulator = ConditionEmulator(names, bounds, transform_log=False, seed=rng_seed).fit(thetas, groups,
                                                                                            run_sd=fallback)
        run_sd = emulator.run_sd_
        v_obs = (obs_sd if obs_sd is not None else run_sd / math.sqrt(obs_repeats)) ** 2
        I, sd = implausibility(emulator, cloud, target, v_obs, discrepancy_sd ** 2)
        # Nested waves: a point ruled out stays out (each wave's emulator was fitted for the region left by the
        # last one; outside it, it has few runs to stand on).
        keep = (I <= cutoff) & in_region
        in_region = keep
        previous = waves[-1].fraction if waves else 1.0
        fraction = float(keep.mean())
        region = cloud[keep]
        waves.append(Wave(points, list(values), fraction, float(sd[keep].max()) if keep.any() else 0.0, run_sd,
                          emulator, v_obs))
        if not keep.any():
            stop = "every point is ruled out: the model cannot reach the measurement inside the box"
            break
        if w > 0 and previous - fraction < SHRINK_STOP * previous:
            stop = f"wave {w + 1} shrank the region by less than {SHRINK_STOP:.0%} of it"
            break
        if waves[-1].emulator_sd_max < math.sqrt(v_obs):
            stop = (f"the emulator's sd ({waves[-1].emulator_sd_max:.3g}) is below the measurement's "
                    f"({math.sqrt(v_obs):.3g}) everywhere in the region")
            break
    keep = in_region
    return MatchResult(list(names), bounds, float(target), math.sqrt(v_obs), waves, cloud[keep], I[keep],
                       emulator, stop)


def _grouped(points: np.ndarray, values: list) -> tuple[np.ndarray, list]:
    """Runs at the same point as one group of replicates (the emulator models each point's mean)."""
    unique, which = np.unique(points, axis=0, return_inverse=True)
    which = np.asarray(which).ravel()
    return unique, [np.array([v for v, k in zip(values, which) if k == j], float) for j in range(len(unique))]


def point_answer(result: MatchResult) -> tuple[np.ndarray, str]:
    """The point reported with the set: of the members with I <= 1 (else <= 2, else all members), the one nearest
    their centroid (box-scaled), so it sits inside the set rather than on its edge. Not the least implausible
    point: with the measurement at the edge of the model's reach that lies in a corner of the box, where the
    emulator extrapolates (a 250-bean calibration's did: verified 3 deg below the bench)."""
    if not len(result.plausible):
        raise ValueError("no plausible point: the set is empty")
    width = result.bounds[:, 1] - result.bounds[:, 0]
    for level in (1.0, 2.0, math.inf):
        core = result.plausible[result.implausibility <= level]
        if len(core):
            break
    centre = core.mean(axis=0)
    i = int(np.argmin(np.linalg.norm((core - centre) / width, axis=1)))
    which = "members" if level == math.inf else f"members with I <= {level:g}"
    return core[i], f"the member nearest the centroid of the {which}"


def principal_axes(result: MatchResult) -> list[dict]:
    """The set's principal axes in box-scaled units, narrowest first: a narrow axis is a combination of the
    parameters the measurement pins, a wide one a combination it leaves free. Each: {direction {name: weight}
    (unit length, natural units per box width), spread (sd of the set along it, as a fraction of the box)}."""
    width = result.bounds[:, 1] - result.bounds[:, 0]
    u = (result.plausible - result.bounds[:, 0]) / width
    if len(u) < len(result.names) + 1:
        return []
    evals, evecs = np.linalg.eigh(np.cov(u.T))
    out = []
    for k in np.argsort(evals):
        v = evecs[:, k]
        v = v * np.sign(v[np.argmax(np.abs(v))])
        out.append({"direction": dict(zip(result.names, map(float, v))), "spread": float(math.sqrt(max(evals[k], 0)))})
    return out
