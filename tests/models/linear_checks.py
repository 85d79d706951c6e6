"""Independent evaluations the ride-model tests share: a frequency response and a quadratic form's Hessian."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, s: complex) -> np.ndarray:
    """``C (sI - A)⁻¹ B + D`` at one complex frequency, batched over leading axes."""
    return C @ np.linalg.solve(s * np.eye(A.shape[-1]) - A, B) + D


def quadratic_hessian(f: Callable[[np.ndarray], float], n: int) -> np.ndarray:
    """Central-difference Hessian with unit steps: exact for a quadratic form up to rounding."""
    E = np.eye(n)
    return np.array([[(f(E[i] + E[j]) - f(E[i] - E[j]) - f(E[j] - E[i]) + f(-E[i] - E[j])) / 4
                      for j in range(n)] for i in range(n)])


def second_order_response(M: np.ndarray, C: np.ndarray, K: np.ndarray, forcing: np.ndarray, s: complex,
                          n_road: int) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates ``q`` of ``(K + s²M + sC) q = forcing`` per unit input, where the first ``n_road``
    inputs are road *velocities* (a state space's inputs; the forcing is per unit road elevation, so
    those columns are divided by ``s``), and the road elevations ``y_b`` per unit input (``n_road`` rows)."""
    q = np.linalg.solve(K + s**2 * M + s * C, forcing)
    q[:, :n_road] /= s
    yb = np.zeros((n_road, forcing.shape[1]), dtype=complex)
    yb[:, :n_road] = np.eye(n_road) / s
    return q, yb
