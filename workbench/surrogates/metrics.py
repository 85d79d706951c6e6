"""Goodness of fit of a surrogate's predictions, the figures the book reports for its models (Sec. 5.2).

``mse``
    Mean squared error, book Eq. 5.31: ``Σ (y_i - ŷ_i)² / n``.
``rmse``
    Root mean squared error, book Eq. 5.8: ``sqrt(mse)``.
``mae``
    Mean absolute error ``Σ |y_i - ŷ_i| / n``.
``r2``
    Coefficient of determination ``1 - SSE/SST`` with ``SST = Σ (y_i - ȳ)²``. The book's Eq. 5.9
    prints the ratio ``Σ (ŷ_i - ȳ)² / Σ (y_i - ȳ)²`` instead, which equals ``1 - SSE/SST`` only for a
    least-squares fit with an intercept scored on its own training data; for any other model (or on
    test data) the ratio can exceed 1 for a poor fit, so the workbench reports ``1 - SSE/SST``
    (Kvålseth 1985, "Cautionary note about R²", *The American Statistician* 39, 279–285), which is
    negative for a model worse than the mean of ``y``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Scores", "scores"]


@dataclass(frozen=True)
class Scores:
    """Goodness of fit of ``n`` predictions (:func:`scores`)."""

    mse: float   #: mean squared error, Eq. 5.31
    rmse: float  #: root mean squared error, Eq. 5.8
    mae: float   #: mean absolute error
    r2: float    #: ``1 - SSE/SST`` (Eq. 5.9 as corrected)
    n: int       #: number of points scored


def scores(y: Any, y_hat: Any) -> Scores:
    """The :class:`Scores` of predictions ``y_hat`` of the observed values ``y``.

    Parameters
    ----------
    y, y_hat
        Finite 1-D arrays of the same length ``n ≥ 2``; ``y`` not constant (``SST > 0``).

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    """
    y = np.asarray(y, dtype=float)
    y_hat = np.asarray(y_hat, dtype=float)
    if y.ndim != 1 or y_hat.shape != y.shape:
        raise ValueError(f"y has shape {y.shape} and y_hat {y_hat.shape}: "
                         f"allowed two 1-D arrays of one length")
    if y.size < 2:
        raise ValueError(f"{y.size} point(s) to score: allowed n ≥ 2")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(y_hat))):
        raise ValueError("y or y_hat has a non-finite value: allowed finite numbers only")
    sst = float(np.sum((y - y.mean()) ** 2))
    if sst == 0.0:
        raise ValueError("y is constant, so R² = 1 - SSE/SST is undefined: allowed y that varies")
    e = y - y_hat
    sse = float(e @ e)
    mse = sse / y.size
    return Scores(mse=mse, rmse=float(np.sqrt(mse)), mae=float(np.mean(np.abs(e))), r2=1.0 - sse / sst,
                  n=int(y.size))
