"""Ordinary least squares with confidence intervals: a generic tool that knows no vehicle.

Used to fit the book's regression forms (the obstacle energy of Sec. 4.3) to computed or measured
data; ``r2`` is ``1 - SSE/SST`` (Eq. 5.9 as corrected in docs/models.md#errata).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["LinearFit", "linear_fit"]


@dataclass(frozen=True)
class LinearFit:
    """Ordinary least-squares fit ``y ≈ X b`` with t-intervals (:func:`linear_fit`).

    For several responses (``y`` of shape ``(n, r)``) every array gains a trailing
    response axis after the coefficient axis.
    """

    names: tuple[str, ...]   #: regressor names
    coef: np.ndarray         #: coefficients ``b``, ``(p,)`` or ``(p, r)``
    stderr: np.ndarray       #: standard errors, like ``coef``
    ci: np.ndarray           #: ``(lower, upper)`` in the last axis: ``coef.shape + (2,)``
    r2: Any                  #: ``1 - SSE/SST`` (Eq. 5.9 corrected), float or ``(r,)``
    sigma: Any               #: residual standard deviation ``sqrt(SSE/(n - p))``
    dof: int                 #: residual degrees of freedom ``n - p``
    level: float             #: confidence level of ``ci``


def linear_fit(X: Any, y: Any, names: tuple[str, ...] | None = None,
               level: float = 0.95) -> LinearFit:
    """Least squares ``min ‖y - X b‖`` with two-sided t confidence intervals.

    Parameters
    ----------
    X
        ``(n, p)`` design matrix of full column rank, ``n > p``, finite.
    y
        ``(n,)`` response, or ``(n, r)`` for ``r`` responses fitted at once.
    names
        ``p`` regressor names (default ``x0 … x{p-1}``).
    level
        Confidence level in (0, 1).

    Returns
    -------
    LinearFit
        ``b`` by a QR factorisation ``X = Q R``; ``stderr = σ sqrt(diag (RᵀR)⁻¹)`` with
        ``σ² = SSE/(n - p)``; ``ci = b ± t_{(1+level)/2, n-p} stderr`` (Student t,
        exact for independent Gaussian errors of equal variance); ``r2 = 1 - SSE/SST``
        with ``SST`` about the mean of ``y``.
    """
    import scipy.linalg
    import scipy.stats

    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    if X.ndim != 2 or not np.all(np.isfinite(X)):
        raise ValueError(f"X has shape {X.shape}: allowed a finite 2-D (n, p) array")
    n, p = X.shape
    if n <= p:
        raise ValueError(f"X has {n} rows and {p} columns: allowed n > p (residual degrees of freedom)")
    if y.shape[:1] != (n,) or y.ndim > 2 or not np.all(np.isfinite(y)):
        raise ValueError(f"y has shape {y.shape}: allowed finite ({n},) or ({n}, r)")
    names = tuple(f"x{i}" for i in range(p)) if names is None else tuple(names)
    if len(names) != p:
        raise ValueError(f"names has {len(names)} entries: allowed {p}, one per column of X")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level = {level!r} is not allowed (allowed: in (0, 1))")
    Q, R = np.linalg.qr(X)
    diag = np.abs(np.diag(R))
    if diag.min() <= 1e-12 * diag.max():
        raise ValueError("X is rank deficient: allowed columns that are linearly independent")
    coef = scipy.linalg.solve_triangular(R, Q.T @ y)
    resid = y - X @ coef
    sse = np.sum(resid**2, axis=0)
    sst = np.sum((y - y.mean(axis=0)) ** 2, axis=0)
    dof = n - p
    sigma = np.sqrt(sse / dof)
    Rinv = scipy.linalg.solve_triangular(R, np.eye(p))
    scale = np.sqrt(np.sum(Rinv**2, axis=1))
    stderr = scale.reshape((p,) + (1,) * (y.ndim - 1)) * sigma
    half = scipy.stats.t.ppf(0.5 * (1.0 + level), dof) * stderr
    return LinearFit(names=names, coef=coef, stderr=stderr,
                     ci=np.stack([coef - half, coef + half], axis=-1),
                     r2=1.0 - sse / sst, sigma=sigma, dof=dof, level=level)
