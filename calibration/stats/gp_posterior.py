"""A fitted scikit-learn GP's posterior mean and sd without the estimator's input validation: the emulators'
hot path (calibration/stats/mean_emulator.py)."""
from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular


class GPPosterior:
    """A fitted scikit-learn GP's posterior (Rasmussen & Williams, Alg. 2.1) for its constant x RBF kernel,
    evaluated without the estimator's input validation. A diagnosis's fits call ``predict`` ~2 million times on a
    whole bench's set (15 conditions, 7 models, leave-one-out); there the validation (feature names, dataframe
    checks) took 379 of the 582 s spent in the estimator's predict (cProfile, 2026-12-21, docs/diagnosis-rates.md). Same formulas, same numbers (to rounding:
    tests/test_mean_emulator.py compares them with ``GaussianProcessRegressor.predict``)."""

    def __init__(self, constant, length_scale, x_train, alpha, cholesky):
        self.constant, self.length_scale = constant, length_scale
        self.x_train, self.alpha, self.cholesky = x_train, alpha, cholesky

    @classmethod
    def of(cls, gp) -> "GPPosterior | None":
        """The posterior of ``gp``, or None for a kernel of another form (the estimator's own predict then)."""
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Product
        kernel = gp.kernel_
        if not (isinstance(kernel, Product) and isinstance(kernel.k1, ConstantKernel) and isinstance(kernel.k2, RBF)
                and not gp.normalize_y and np.ndim(gp.alpha_) == 1):
            return None
        return cls(float(kernel.k1.constant_value), np.atleast_1d(np.asarray(kernel.k2.length_scale, float)),
                   np.asarray(gp.X_train_, float), np.asarray(gp.alpha_, float), np.asarray(gp.L_, float))

    def mean_std(self, units: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = (units[:, None, :] - self.x_train[None, :, :]) / self.length_scale
        k = self.constant * np.exp(-0.5 * np.einsum("pnd,pnd->pn", d, d))
        v = solve_triangular(self.cholesky, k.T, lower=True, check_finite=False)
        var = self.constant - np.einsum("np,np->p", v, v)
        return k @ self.alpha, np.sqrt(np.maximum(var, 0.0))
