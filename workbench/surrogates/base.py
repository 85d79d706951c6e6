"""What every surrogate offers: a prediction over a batch and, when it is differentiable, a CasADi
expression of the same function, so gradient solvers optimise it with exact derivatives.

A surrogate is fitted by its own module's ``fit_*`` function (each model has its own
hyper-parameters) and returns an object that satisfies :class:`Surrogate`. Inputs are raw
(physical, SI) values; a model normalises them itself (book Eq. 5.32) with the ranges it was fitted
on, kept in :class:`Scaling`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Surrogate(Protocol):
    """A fitted model of one output over ``d`` inputs."""

    name: str
    """Short label of the model kind and its size, e.g. ``"mlp 3-8-1"``."""

    differentiable: bool
    """True when :meth:`expression` gives a smooth CasADi expression (MLP, SVR, ANFIS, GP)."""

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Predictions at the rows of ``X`` (shape ``(n, d)``, raw inputs), shape ``(n,)``."""
        ...

    def expression(self, x: list[Any]) -> Any:
        """The prediction as a CasADi expression of the ``d`` raw input scalars ``x``.

        Raises ``NotImplementedError`` when the model is not differentiable."""
        ...


@dataclass(frozen=True)
class Scaling:
    """Book Eq. 5.32: ``x_n = 2 (x - lower) / (upper - lower) - 1`` per input, from the training ranges.

    A constant input (``upper == lower``) maps to −1."""

    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def of(cls, X: np.ndarray) -> Scaling:
        """The ranges of the columns of ``X``."""
        X = np.asarray(X, dtype=float)
        return cls(lower=X.min(axis=0), upper=X.max(axis=0))

    @property
    def _span(self) -> np.ndarray:
        span = self.upper - self.lower
        return np.where(span > 0, span, 1.0)

    def forward(self, X: np.ndarray) -> np.ndarray:
        """Raw rows to ``[-1, 1]`` (NumPy)."""
        return 2.0 * (np.asarray(X, dtype=float) - self.lower) / self._span - 1.0

    def backward(self, Xn: np.ndarray) -> np.ndarray:
        """``[-1, 1]`` back to raw rows (NumPy)."""
        return (np.asarray(Xn, dtype=float) + 1.0) * self._span / 2.0 + self.lower

    def forward_symbolic(self, x: list[Any]) -> list[Any]:
        """Raw CasADi scalars to ``[-1, 1]``."""
        return [2.0 * (xi - float(lo)) / float(s) - 1.0 for xi, lo, s in zip(x, self.lower, self._span)]


def check_inputs(X: Any, name: str, d: int | None = None) -> np.ndarray:
    """``X`` as a float array, checked to be finite and 2-D ``(n, d)`` (any ``d`` when ``d`` is None)."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or not np.all(np.isfinite(X)) or (d is not None and X.shape[1] != d):
        allowed = "(n, d)" if d is None else f"(n, {d})"
        raise ValueError(f"{name} has shape {X.shape}: allowed a finite 2-D {allowed} array")
    return X


def check_outputs(y: Any, name: str, n: int) -> np.ndarray:
    """``y`` as a float array, checked to be finite with one value per input row, shape ``(n,)``."""
    y = np.asarray(y, dtype=float)
    if y.shape != (n,) or not np.all(np.isfinite(y)):
        raise ValueError(f"{name} has shape {y.shape}: allowed finite ({n},), one value per input row")
    return y


def check_training(X: Any, y: Any, min_points: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Training inputs ``(n, d)`` and outputs ``(n,)`` checked (:func:`check_inputs`,
    :func:`check_outputs`), with at least ``min_points`` points."""
    X = check_inputs(X, "X")
    y = check_outputs(y, "y", X.shape[0])
    if X.shape[0] < min_points:
        raise ValueError(f"{X.shape[0]} training point(s): allowed n ≥ {min_points}")
    return X, y
