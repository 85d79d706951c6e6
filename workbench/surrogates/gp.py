"""Gaussian-process regression (kriging), a data-driven model to compare with the book's (Sec. 5.2).

Rasmussen & Williams (2006), *Gaussian Processes for Machine Learning*, MIT Press, Ch. 2 and 5, fitted
with scikit-learn's ``GaussianProcessRegressor``. Inputs are normalised to ``[-1, 1]`` by Eq. 5.32
(:class:`~.base.Scaling`) and the output is standardised, ``u = (y - ȳ) / s_y``. The covariance of
``u`` is

    ``k(z, z') = σ_f² exp(-½ Σ_j (z_j - z'_j)² / ℓ_j²) + σ_n² [z = z']``

(constant × RBF with one length scale ``ℓ_j`` per input, plus white noise), with ``σ_f², ℓ, σ_n²``
maximising the log marginal likelihood (L-BFGS-B, at most 200 iterations, from the initial values
and from ``restarts`` seeded random starts, log-uniform within the bounds). The posterior mean at a
new point is

    ``ŷ(x) = ȳ + s_y Σ_i α_i σ_f² exp(-½ Σ_j (z_j - z_ij)² / ℓ_j²)``,  ``α = (K + σ_n² I)⁻¹ u``

(R&W Eq. 2.25; the noise term does not couple a new point to the training points), a smooth function
that :meth:`GaussianProcess.expression` writes out in CasADi. :meth:`GaussianProcess.predict_sd` is
the predictive standard deviation of a new observation at ``x`` (R&W Eq. 2.26 plus the noise
variance), in raw output units.

:func:`restore_gp` rebuilds a fitted process from its hyper-parameters, standardised training data and
weights ``α`` (a saved surrogate, :mod:`workbench.surrogates.io`) without a new hyper-parameter search;
its posterior mean is the original's bit for bit.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from workbench.surrogates.base import Scaling, check_inputs, check_outputs, check_training

__all__ = ["GaussianProcess", "fit_gp", "restore_gp"]

AMPLITUDE_BOUNDS = (1e-3, 1e3)       # σ_f², in units of the output variance
LENGTH_SCALE_BOUNDS = (1e-2, 1e3)    # ℓ_j, in normalised input units (the box has width 2)
NOISE_BOUNDS = (1e-10, 1.0)          # σ_n², in units of the output variance
MAX_ITERATIONS = 200                 # of each L-BFGS-B search of the hyper-parameters


def _kernel(amplitude: float, length_scales: np.ndarray, noise: float) -> Any:
    """``σ_f² · RBF(ℓ) + WhiteKernel(σ_n²)`` (module docstring) with the search bounds of this module."""
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    return (ConstantKernel(amplitude, AMPLITUDE_BOUNDS) * RBF(length_scales, LENGTH_SCALE_BOUNDS)
            + WhiteKernel(noise, NOISE_BOUNDS))


def _lbfgsb(objective: Any, theta0: np.ndarray, bounds: np.ndarray) -> tuple[np.ndarray, float]:
    """scikit-learn's optimizer callable: L-BFGS-B on the log hyper-parameters, at most
    :data:`MAX_ITERATIONS` iterations, so that a restart in a flat region of the likelihood (length
    scales far below the point spacing) ends soon and loses to the others."""
    import scipy.optimize

    result = scipy.optimize.minimize(objective, theta0, method="L-BFGS-B", jac=True, bounds=bounds,
                                     options={"maxiter": MAX_ITERATIONS})
    return result.x, float(result.fun)


@dataclass(frozen=True)
class GaussianProcess:
    """A fitted Gaussian process (:func:`fit_gp`); satisfies :class:`~.base.Surrogate`."""

    x_scaling: Scaling   #: Eq. 5.32 ranges of the training inputs
    y_mean: float        #: ``ȳ`` of the training outputs
    y_sd: float          #: ``s_y`` of the training outputs
    regressor: Any       #: the fitted ``sklearn.gaussian_process.GaussianProcessRegressor``

    differentiable = True

    @property
    def name(self) -> str:
        n, d = self.regressor.X_train_.shape
        return f"gp rbf d={d} n={n}"

    @property
    def amplitude(self) -> float:
        """``σ_f²`` (standardised output units)."""
        return float(self.regressor.kernel_.k1.k1.constant_value)

    @property
    def length_scales(self) -> np.ndarray:
        """``ℓ_j`` (normalised input units), shape ``(d,)``."""
        return np.atleast_1d(np.asarray(self.regressor.kernel_.k1.k2.length_scale, dtype=float))

    @property
    def noise(self) -> float:
        """``σ_n²`` (standardised output units); the noise sd in raw units is ``s_y sqrt(σ_n²)``."""
        return float(self.regressor.kernel_.k2.noise_level)

    def _normalised(self, X: Any) -> np.ndarray:
        return self.x_scaling.forward(check_inputs(X, "X", self.regressor.X_train_.shape[1]))

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Posterior mean at the raw input rows of ``X`` (``(n, d)``), shape ``(n,)``."""
        return self.y_mean + self.y_sd * self.regressor.predict(self._normalised(X))

    def predict_sd(self, X: np.ndarray) -> np.ndarray:
        """Predictive standard deviation of an observation at the rows of ``X``, noise included, shape
        ``(n,)``."""
        return self.y_sd * self.regressor.predict(self._normalised(X), return_std=True)[1]

    def expression(self, x: list[Any]) -> Any:
        """The posterior mean as a CasADi expression of the ``d`` raw input scalars ``x``."""
        Zt = self.regressor.X_train_
        n, d = Zt.shape
        if len(x) != d:
            raise ValueError(f"{len(x)} input scalars: allowed {d}, one per input of {self.name}")
        z = ca.vertcat(*self.x_scaling.forward_symbolic(list(x))).T        # 1 × d
        scaled = (ca.repmat(z, n, 1) - ca.DM(Zt)) / ca.repmat(ca.DM(self.length_scales).T, n, 1)
        k = self.amplitude * ca.exp(-0.5 * ca.sum2(scaled ** 2))           # n × 1
        return self.y_mean + self.y_sd * ca.dot(ca.DM(self.regressor.alpha_), k)


def fit_gp(X: Any, y: Any, seed: int = 0, restarts: int = 5) -> GaussianProcess:
    """Fit a Gaussian process to raw inputs ``X`` (``(n, d)``) and outputs ``y`` (``(n,)``).

    Parameters
    ----------
    X, y
        Finite training data, ``n ≥ 2``, ``y`` not constant.
    seed
        Seed of the random restarts of the hyper-parameter search, ≥ 0.
    restarts
        Number of restarts beyond the first search (from ``σ_f² = 1, ℓ = 1, σ_n² = 1e-2``), ≥ 0.

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    """
    from sklearn.gaussian_process import GaussianProcessRegressor

    X, y = check_training(X, y, min_points=2)
    n, d = X.shape
    y_sd = float(y.std())
    if y_sd == 0.0:
        raise ValueError("y is constant: allowed outputs that vary (a GP standardises them)")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed = {seed!r}: allowed an integer ≥ 0")
    if int(restarts) != restarts or restarts < 0:
        raise ValueError(f"restarts = {restarts!r}: allowed an integer ≥ 0")
    kernel = _kernel(1.0, np.ones(d), 1e-2)
    x_scaling = Scaling.of(X)
    y_mean = float(y.mean())
    regressor = GaussianProcessRegressor(kernel, optimizer=_lbfgsb, n_restarts_optimizer=int(restarts),
                                         random_state=int(seed))
    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings():  # a noise level at its bound on noiseless physics data is expected
        warnings.simplefilter("ignore", ConvergenceWarning)
        regressor.fit(x_scaling.forward(X), (y - y_mean) / y_sd)
    return GaussianProcess(x_scaling=x_scaling, y_mean=y_mean, y_sd=y_sd, regressor=regressor)


def restore_gp(x_scaling: Scaling, y_mean: float, y_sd: float, amplitude: float, length_scales: Any,
               noise: float, inputs: Any, targets: Any, alpha: Any) -> GaussianProcess:
    """A fitted :class:`GaussianProcess` rebuilt from what defines it, with no hyper-parameter search.

    Parameters
    ----------
    x_scaling, y_mean, y_sd
        As the fitted process's fields.
    amplitude, length_scales, noise
        ``σ_f²``, ``ℓ`` (``(d,)``) and ``σ_n²`` (:attr:`GaussianProcess.amplitude` …).
    inputs, targets
        The normalised training inputs ``z_i`` (``(n, d)``, the regressor's ``X_train_``) and standardised
        outputs ``u_i`` (``(n,)``, its ``y_train_``).
    alpha
        The weights ``α = (K + σ_n² I)⁻¹ u`` (``(n,)``, its ``alpha_``), kept as given: recomputing them
        from a Cholesky factor would change them by round-off, by up to ``cond(K) · eps`` relative for a
        near-interpolating fit. The factor itself is recomputed (scikit-learn's fit with the
        optimizer off); only :meth:`GaussianProcess.predict_sd` uses it.

    Raises
    ------
    ValueError
        One line, for inconsistent shapes or non-finite values.
    """
    from sklearn.gaussian_process import GaussianProcessRegressor

    Z = check_inputs(inputs, "inputs")
    n, d = Z.shape
    u = check_outputs(targets, "targets", n)
    a = check_outputs(alpha, "alpha", n)
    ell = np.asarray(length_scales, dtype=float)
    if ell.shape != (d,) or x_scaling.lower.shape != (d,) or not np.all(np.isfinite(ell) & (ell > 0)):
        raise ValueError(f"length scales of shape {ell.shape} and scaling of {x_scaling.lower.shape}: "
                         f"allowed ({d},) each, one per input, positive length scales")
    if not all(np.isfinite(v) and v > 0 for v in (amplitude, noise, y_sd)) or not np.isfinite(y_mean):
        raise ValueError("amplitude, noise and y_sd: allowed finite numbers > 0 (and a finite y_mean)")
    regressor = GaussianProcessRegressor(_kernel(float(amplitude), ell, float(noise)), optimizer=None)
    regressor.fit(Z, u)
    regressor.alpha_ = a.copy()
    return GaussianProcess(x_scaling=x_scaling, y_mean=float(y_mean), y_sd=float(y_sd), regressor=regressor)
