"""Energy a quarter-car damper dissipates crossing one obstacle, and the book's regression (Sec. 4.3).

:func:`obstacle_energy` integrates ``∫ cs v² dt`` exactly for a piecewise-linear profile (exact
discretisation, Van Loan's integral over each step, the exact free-decay tail); :func:`book_regressors`
builds the regression form of Eq. 4.18–4.23 and :func:`taghavifar_energy` is the book's printed fit in
SI. Fit the form to computed energies with :func:`workbench.regression.linear_fit`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from workbench.models import lyapunov, quarter_car, ride, road
from workbench.models.checks import check, positive

#: Obstacle shapes of :func:`obstacle_energy` and the :mod:`workbench.models.road`
#: profile each one uses.
OBSTACLE_SHAPES = ("sine", "triangle", "bump")
#: Column names of :func:`book_regressors` (the form of the book's regression after
#: Eq. 4.23 with the slip term at a fixed slip).
BOOK_REGRESSORS = ("1", "V", "H W", "H^2 V", "V H W")

_PROFILES = {"sine": road.sinusoid, "triangle": road.triangle, "bump": road.bump}


def _van_loan_cost(A: np.ndarray, B: np.ndarray, Qx: np.ndarray, dt: float) -> np.ndarray:
    """``M`` with ``∫_0^dt x(τ)ᵀ Qx x(τ) dτ = zᵀ M z``, ``z = (x(0), u)``, ``u`` held over the step.

    Van Loan (1978), "Computing integrals involving the matrix exponential", IEEE TAC 23(3):
    for ``F = [[A, B], [0, 0]]`` and ``Qz = blkdiag(Qx, 0)``,
    ``expm([[-Fᵀ, Qz], [0, F]] dt) = [[·, G12], [0, G22]]`` and the integral is ``G22ᵀ G12``.
    """
    import scipy.linalg  # on first use: the CLI starts without SciPy

    n, m = B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    Qz = np.zeros_like(F)
    Qz[:n, :n] = Qx
    big = np.block([[-F.T, Qz], [np.zeros_like(F), F]])
    G = scipy.linalg.expm(big * dt)
    k = n + m
    M = G[k:, k:].T @ G[:k, k:]
    return 0.5 * (M + M.T)


def obstacle_energy(ms: float, mu: float, ks: float, cs: float, kt: float, height: float,
                    length: float, speed: float, shape: str = "triangle",
                    steps: int = 2000) -> float:
    """Energy the quarter-car damper dissipates crossing one obstacle, ``∫ cs v² dt`` (J).

    Parameters
    ----------
    ms, mu, ks, cs, kt
        Quarter car (kg, N/m, N·s/m) as in :func:`damper_velocity_variance`; floats.
    height, length
        Obstacle height ``h`` and length ``l`` (m), > 0.
    speed
        Forward speed ``V`` (m/s), > 0.
    shape
        One of :data:`OBSTACLE_SHAPES`: ``"sine"`` one wave ``h sin(2πx/l)`` of Eq. 4.22
        (:func:`road.sinusoid`: the book prints no amplitude and the range
        ``0 < x < 2π``, the range of the argument); ``"triangle"`` Eq. 4.23 corrected
        (:func:`road.triangle`: apex ``h`` at ``l/2``, second branch ``a (l - x)``);
        ``"bump"`` the raised cosine ``h (1 - cos 2πx/l)/2`` (:func:`road.bump`).
    steps
        Zero-order-hold steps across the obstacle (even, >= 2).

    Returns
    -------
    float
        Energy (J) from the car at rest on level ground until it is at rest again.

    Notes
    -----
    The road elevation is sampled at ``steps + 1`` points across the obstacle and
    joined linearly, so the road velocity is constant over each step: the exact
    discretisation (:func:`ride.discretise`, :func:`ride.propagate`) gives the states
    and Van Loan's integral gives ``∫ cs v² dt`` over each step exactly. After the
    obstacle the free decay from state ``x_N`` dissipates ``x_Nᵀ W x_N`` with
    ``Aᵀ W + W A + cs hᵀ h = 0``, ``v = h x`` (:func:`lyapunov.lyap`). So the energy is
    exact for the piecewise-linear profile: for the triangle (apex on a sample) it is
    exact; for the smooth shapes the error is ``O((l/steps)²)``. The linear model
    scales as ``h²``.
    """
    scalars = dict(ms=ms, mu=mu, ks=ks, cs=cs, kt=kt, height=height, length=length, speed=speed)
    positive(**scalars)
    for name, value in scalars.items():
        if np.ndim(value) != 0:
            raise ValueError(f"{name} has shape {np.shape(value)} (allowed: a float; loop over a population)")
    if shape not in _PROFILES:
        raise ValueError(f"shape = {shape!r} is not allowed (allowed: {', '.join(OBSTACLE_SHAPES)})")
    if not (isinstance(steps, (int, np.integer)) and steps >= 2 and steps % 2 == 0):
        raise ValueError(f"steps = {steps!r} is not allowed (allowed: an even integer >= 2)")
    A, B, _, _ = (np.asarray(m, dtype=float) for m in quarter_car.state_space(ms, mu, ks, cs, kt))
    dt = length / speed / steps
    x = np.linspace(0.0, length, steps + 1)
    profile = np.asarray(_PROFILES[shape](x, height, length), dtype=float)
    profile[0] = profile[-1] = 0.0  # level ground on both sides (sin 2π is -2.4e-16, not 0)
    u = np.diff(profile) / dt
    Phi, Gamma = ride.discretise(A, B, dt)
    X = ride.propagate(Phi, u[:, None] @ Gamma.T)
    h = np.array([[0.0, 0.0, -1.0, 1.0]])  # v = ẏ2 - ẏ1
    Qx = cs * (h.T @ h)
    M = _van_loan_cost(A, B, Qx, dt)
    Z = np.column_stack([X[:-1], u])
    crossing = float(np.einsum("ki,ij,kj->", Z, M, Z))
    W = lyapunov.lyap(A.T, Qx)
    tail = float(X[-1] @ W @ X[-1])
    return crossing + tail


def book_regressors(height: Any, speed: Any, load: Any) -> np.ndarray:
    """Design matrix of the book's obstacle-energy regression form (after Eq. 4.23).

    The book (Taghavifar et al.) fits ``E = b0 + b1 V + b2 H W + b3 H² V + b4 V H S W``
    with slip ``S``; a quarter car has no slip, so at a fixed slip the last term is
    ``b4' V H W``. Columns :data:`BOOK_REGRESSORS`: ``1, V, H W, H² V, V H W`` in SI
    (``height`` H in m, ``speed`` V in m/s, ``load`` W in N), shape ``(n, 5)``.
    Arguments broadcast to one 1-D shape ``(n,)``; finite, > 0.
    """
    positive(height=height, speed=speed, load=load)
    H, V, W = (np.ravel(a) for a in np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                                         for v in (height, speed, load))))
    return np.column_stack([np.ones_like(H), V, H * W, H**2 * V, V * H * W])


def taghavifar_energy(speed: Any, height: Any, load: Any, slip: Any) -> Any:
    """The book's printed regression of wheel–obstacle energy (after Eq. 4.23), in J.

    ``E[kJ] = -0.23943 + 4.80147 V + 0.02701 H W + 0.09068 H² V + 0.12042 V H S W`` with
    ``V`` in m/s, ``H`` in cm, ``W`` in kN and ``S`` in %; here ``speed`` (m/s),
    ``height`` (m), ``load`` (N) and ``slip`` (fraction, 0.1 = 10 %) in SI and the
    result in J. It is the measured work of the wheel-tester forces (Eq. 4.18–4.20),
    not damper dissipation. Floats, NumPy arrays or CasADi expressions.
    """
    positive(speed=speed, height=height, load=load)
    check("slip", slip, strict=False, upper=1.0, allowed="in [0, 1]")
    V, H, W, S = speed, 100.0 * height, load / 1000.0, 100.0 * slip
    return 1000.0 * (-0.23943 + 4.80147 * V + 0.02701 * H * W + 0.09068 * H**2 * V
                     + 0.12042 * V * H * S * W)
