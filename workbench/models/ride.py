"""Ride responses of the quarter car: exact random RMS, time simulation, transmissibility.

The quarter car of :mod:`workbench.models.quarter_car` (Eq. 3.85–3.89,
damping matrix corrected) in series with the ISO 2631-1 Wk filter of
:mod:`workbench.models.iso2631` on body acceleration: 12 states, driven by the
road *velocity*. On an ISO 8608 road with waviness 2 the road velocity is
white (:func:`workbench.models.road.iso8608_velocity_psd`), so every RMS
response is exact from the stationary covariance ``P`` of one Lyapunov
equation ``A P + P Aᵀ + B q Bᵀ = 0`` with ``q = S_v / 2`` the intensity of
white noise of one-sided PSD ``S_v`` (m²/s² per Hz).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from workbench.models import backend as bk
from workbench.models import iso2631, lyapunov, quarter_car

#: Output names of :func:`ride_state_space`, in row order.
OUTPUTS = ("accel", "accel_wk", "travel", "tyre_load")
#: Keys of :func:`random_rms` and of :attr:`RideSimulation.rms`.
RMS_KEYS = ("accel_rms", "accel_wk_rms", "travel_rms", "tyre_load_rms")


def random_rms(ms: Any, mu: Any, ks: Any, cs: Any, kt: Any, velocity_psd: Any) -> dict[str, Any]:
    """Exact RMS ride responses to white road velocity, from one Lyapunov equation.

    Parameters
    ----------
    ms, mu
        Sprung and unsprung mass (kg): ``m2`` and ``m1`` of Eq. 3.85.
    ks, cs
        Suspension stiffness (N/m) and damping (N·s/m): ``k2``, ``c2``.
    kt
        Tyre stiffness (N/m): ``k1``.
    velocity_psd
        One-sided PSD of the road velocity (m²/s² per Hz), e.g.
        ``road.iso8608_velocity_psd("C", 20.0)``.

    Each argument is a float, a NumPy array (broadcast together: a population)
    or a CasADi ``SX``/``MX`` scalar; the outputs are of the same kind.

    Returns
    -------
    dict
        ``accel_rms`` (m/s², unweighted body acceleration), ``accel_wk_rms``
        (m/s², ISO 2631-1 Wk weighted), ``travel_rms`` (m, suspension
        deflection), ``tyre_load_rms`` (N, dynamic tyre load).

    Notes
    -----
    The covariance is solved by :func:`lyapunov.lyap_cascade` for the state
    matrix ``[[A_car, 0], [B_wk C_accel, A_wk]]`` and ``Q = blkdiag(B q Bᵀ,
    0)``; the car block gives the unweighted variances ``C P11 Cᵀ`` and the
    filter block the weighted one ``C_wk P22 C_wkᵀ``.

    Examples
    --------
    >>> from workbench.models import road
    >>> r = random_rms(400.0, 50.0, 20000.0, 1500.0, 200000.0,
    ...                road.iso8608_velocity_psd("C", 20.0))
    >>> round(float(r["travel_rms"]), 5)  # sqrt(S_v (ms + mu) / (4 cs))
    0.01231
    """
    A, B, C, _ = quarter_car.state_space(ms, mu, ks, cs, kt)
    Af, Bf, Cf, _ = iso2631.wk_state_space()
    A21 = bk.mtimes(Bf, bk.block(C, slice(0, 1), slice(None)))
    Q1 = bk.mtimes(B, bk.mtimes(bk.matrix([[0.5 * velocity_psd]]), bk.transpose(B)))
    P11, _, P22 = lyapunov.lyap_cascade(A, A21, Af, Q1)
    cov = bk.mtimes(C, bk.mtimes(P11, bk.transpose(C)))
    wk = bk.mtimes(Cf, bk.mtimes(P22, Cf.T))
    return {
        "accel_rms": bk.sqrt(bk.entry(cov, 0, 0)),
        "accel_wk_rms": bk.sqrt(bk.entry(wk, 0, 0)),
        "travel_rms": bk.sqrt(bk.entry(cov, 1, 1)),
        "tyre_load_rms": bk.sqrt(bk.entry(cov, 2, 2)),
    }


def ride_state_space(ms: float, mu: float, ks: float, cs: float,
                     kt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Quarter car with the Wk filter on body acceleration (NumPy, float parameters).

    Returns
    -------
    (A, B, C, D)
        12 states (the 4 of :func:`quarter_car.state_space`, then the 8 Wk
        filter states), input road velocity (m/s), outputs :data:`OUTPUTS`:
        body acceleration, Wk-weighted body acceleration (m/s²), suspension
        deflection (m), dynamic tyre load (N). ``D = 0``.
    """
    A, B, C, D = (np.asarray(m, dtype=float) for m in quarter_car.state_space(ms, mu, ks, cs, kt))
    Af, Bf, Cf, Df = iso2631.wk_state_space()
    n, nf = A.shape[0], Af.shape[0]
    Aa = np.block([[A, np.zeros((n, nf))], [Bf @ C[:1], Af]])
    Ba = np.vstack([B, Bf @ D[:1]])
    Ca = np.block([[C[:1], np.zeros((1, nf))], [Df @ C[:1], Cf], [C[1:], np.zeros((2, nf))]])
    Da = np.vstack([D[:1], Df @ D[:1], D[1:]])
    return Aa, Ba, Ca, Da


def transmissibility(ms: float, mu: float, ks: float, cs: float, kt: float,
                     freq_hz: np.ndarray) -> dict[str, np.ndarray]:
    """Magnitudes of the frequency responses per metre of road displacement.

    ``H(jω) = jω C (jω I - A)⁻¹ B`` of :func:`ride_state_space` (its input is
    road velocity, ``ẏ_b = jω y_b``).

    Returns
    -------
    dict
        ``accel`` = ``|ÿ2 / y_b|`` (1/s²), ``accel_wk`` (Wk weighted, 1/s²),
        ``travel`` = ``|(y2 - y1) / y_b|`` (–), ``tyre_load`` =
        ``|k1 (y_b - y1) / y_b|`` (N/m); arrays shaped like ``freq_hz``.
    """
    A, B, C, D = ride_state_space(ms, mu, ks, cs, kt)
    f = np.asarray(freq_hz, dtype=float)
    s = 2j * np.pi * f.ravel()
    resolvent = s[:, None, None] * np.eye(A.shape[0]) - A
    H = (C @ np.linalg.solve(resolvent, np.broadcast_to(B, (s.size,) + B.shape)))[..., 0] + D[:, 0]
    H = H * s[:, None]
    return {name: np.abs(H[:, i]).reshape(f.shape) for i, name in enumerate(OUTPUTS)}


# ------------------------------------------------------------------ simulation
def static_projector(A: np.ndarray) -> np.ndarray:
    """The spectral projector ``Π`` onto the null space of ``A`` (zero for a Hurwitz car).

    A road that rises by ``r`` at once moves the state by ``B_road r``, of which ``Π B_road r`` stays
    (the modes no spring or damper restores, e.g. the full car's road warp) and the rest decays: a
    simulation that starts there carries the road's stationary warp instead of an offset from rest."""
    u, sv, vt = np.linalg.svd(A)
    zero = sv <= 1e-9 * sv[0]
    if not np.any(zero):
        return np.zeros_like(A)
    right, left = vt[zero].T, u[:, zero]
    return right @ np.linalg.solve(left.T @ right, left.T)


def discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation ``(Φ, Γ)`` of ``ẋ = A x + B u``.

    ``expm([[A, B], [0, 0]] dt) = [[Φ, Γ], [0, I]]``: exact when ``u`` is
    constant over each step.
    """
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    import scipy.linalg  # on first use: the CLI starts without SciPy

    E = scipy.linalg.expm(M * dt)
    return E[:n, :n], E[:n, n:]


def propagate(Phi: np.ndarray, v: np.ndarray, x0: np.ndarray | None = None,
              block: int = 16) -> np.ndarray:
    """States of ``x[k+1] = Φ x[k] + v[k]``, ``k = 0 … N-1``: returns ``x[0] … x[N]``.

    Block-recursive, vectorised and exact in exact arithmetic: within each
    block of ``L = block`` steps the forced response is one matrix product
    with the block-Toeplitz matrix of ``Φ^j``; the block start states follow
    ``s[b+1] = Φ^L s[b] + f[b]``, the same recursion with fewer steps, solved
    the same way. No eigendecomposition, so defective ``Φ`` are fine.

    Parameters
    ----------
    Phi
        ``(n, n)`` transition matrix.
    v
        ``(N, n)`` forcing (``Γ u[k]``).
    x0
        Initial state (zeros by default).
    block
        Block length ``L``.

    Returns
    -------
    ``(N + 1, n)`` array.
    """
    N, n = v.shape
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    if N <= block:
        X = np.empty((N + 1, n))
        X[0] = x0
        for k in range(N):
            X[k + 1] = Phi @ X[k] + v[k]
        return X
    L = block
    nb = -(-N // L)
    Vb = np.zeros((nb * L, n))
    Vb[:N] = v
    powers = np.empty((L + 1, n, n))
    powers[0] = np.eye(n)
    for j in range(L):
        powers[j + 1] = Phi @ powers[j]
    # T[(j, s), (m, r)] = (Φ^(m - j))[r, s] for j <= m: forced state at in-block step m + 1
    T = np.zeros((L, n, L, n))
    for m in range(L):
        for j in range(m + 1):
            T[j, :, m, :] = powers[m - j].T
    forced = (Vb.reshape(nb, L * n) @ T.reshape(L * n, L * n)).reshape(nb, L, n)
    starts = propagate(powers[L], forced[:, -1, :], x0, block)[:nb]
    free = (starts @ np.transpose(powers[1:], (2, 0, 1)).reshape(n, L * n)).reshape(nb, L, n)
    X = np.empty((N + 1, n))
    X[0] = x0
    X[1:] = (free + forced).reshape(nb * L, n)[:N]
    return X


def lsim(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, u: np.ndarray,
         dt: float) -> np.ndarray:
    """Exact zero-order-hold response ``y[k] = C x[k] + D u[k]`` from rest.

    Parameters
    ----------
    A, B, C, D
        Continuous-time state space.
    u
        ``(N,)`` or ``(N, n_in)`` input, held constant over each step ``dt``.

    Returns
    -------
    ``(N, n_out)`` outputs at ``t = k dt``.
    """
    u = np.asarray(u, dtype=float).reshape(len(u), -1)
    Phi, Gamma = discretise(A, B, dt)
    X = propagate(Phi, u @ Gamma.T)[:-1]
    return X @ C.T + u @ D.T


@dataclass(frozen=True)
class RideSimulation:
    """Time series of a ride simulation (:func:`simulate`) and their RMS."""

    t: np.ndarray           #: time (s)
    accel: np.ndarray       #: body acceleration (m/s²)
    accel_wk: np.ndarray    #: Wk-weighted body acceleration (m/s²)
    travel: np.ndarray      #: suspension deflection (m)
    tyre_load: np.ndarray   #: dynamic tyre load (N)
    rms: dict[str, float]   #: RMS over ``t >= settle``, keys :data:`RMS_KEYS`


def simulate(ms: float, mu: float, ks: float, cs: float, kt: float, road_profile: np.ndarray,
             dt: float, settle: float = 0.0) -> RideSimulation:
    """Time-domain simulation of the quarter car and Wk filter over a road profile.

    The road elevation samples ``road_profile`` (m, at ``t = k dt``, e.g. an
    ISO 8608 profile from :func:`road.iso8608_profile` with ``dx = V dt``)
    are joined linearly, so the road velocity is constant over each step and
    the zero-order-hold discretisation of :func:`ride_state_space` is exact.
    The car starts at rest; ``settle`` (s) of the start is left out of the
    RMS (the transient).

    Returns
    -------
    RideSimulation
        Series at ``t = k dt``, ``k = 0 … N - 2``, and their RMS.
    """
    A, B, C, D = ride_state_space(ms, mu, ks, cs, kt)
    velocity = np.diff(np.asarray(road_profile, dtype=float)) / dt
    y = lsim(A, B, C, D, velocity, dt)
    t = np.arange(len(velocity)) * dt
    keep = t >= settle
    rms = {key: float(np.sqrt(np.mean(y[keep, i] ** 2))) for i, key in enumerate(RMS_KEYS)}
    return RideSimulation(t, *(y[:, i] for i in range(len(OUTPUTS))), rms=rms)
