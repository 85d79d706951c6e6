"""System norms of continuous-time state-space systems, computed independently.

These are the certificates synthesis results report ("achieved norm, verified
independently of the synthesis routine"), so nothing here calls
python-control's own norm or synthesis routines: the H∞ norm comes from the
imaginary-axis eigenvalues of a Hamiltonian matrix (Boyd, Balakrishnan &
Kabamba 1989; Bruinsma & Steinbuch 1990), the H2 norm from the
controllability Gramian (a Lyapunov equation solved by SciPy). See
``docs/control.md``.
"""

from __future__ import annotations

from typing import NamedTuple

import control
import numpy as np
import scipy.linalg
import scipy.optimize

#: An eigenvalue ``λ`` of the Hamiltonian ``H`` counts as imaginary when
#: ``|Re λ| <= IMAG_TOL * ‖H‖₁``: the rounding error of a computed eigenvalue
#: scales with ``‖H‖`` (times its condition number), not with ``|λ|``.
IMAG_TOL = 1e-8

#: A system is stable when every pole has ``Re p < -STABILITY_TOL * max(1, |p|)``.
STABILITY_TOL = 1e-12

_MAX_ITER = 100


class HinfNorm(NamedTuple):
    """H∞ norm and the frequency where it is attained.

    Attributes
    ----------
    norm : float
        ``σ̄(G(jω))`` at ``frequency``: attained, so a lower bound on the true
        norm, and the Hamiltonian test certifies ``true norm < norm (1 + 2 rtol)``
        up to the resolution of the imaginary-axis test (:data:`IMAG_TOL`).
    frequency : float
        ``ω`` (rad/s) with ``σ̄(G(jω)) = norm``; ``inf`` when the peak is the
        direct feedthrough ``D``.
    """

    norm: float
    frequency: float


def _matrices(sys: control.LTI) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    if not isinstance(sys, control.LTI) or not sys.isctime():
        raise ValueError("expected a continuous-time python-control system (StateSpace or TransferFunction)")
    ss = sys if isinstance(sys, control.StateSpace) else control.ss(sys)
    return (
        np.asarray(ss.A, dtype=float),
        np.asarray(ss.B, dtype=float),
        np.asarray(ss.C, dtype=float),
        np.asarray(ss.D, dtype=float),
    )


def _poles(a: np.ndarray) -> np.ndarray:
    return scipy.linalg.eigvals(a) if a.size else np.zeros(0, dtype=complex)


def is_stable(sys: control.LTI) -> bool:
    """Whether every pole of ``sys`` lies strictly in the open left half-plane.

    Parameters
    ----------
    sys : control.LTI
        Continuous-time system.

    Returns
    -------
    bool
        ``True`` when each eigenvalue ``p`` of ``A`` has
        ``Re p < -STABILITY_TOL * max(1, |p|)`` (a system without states is stable).
    """
    a = _matrices(sys)[0]
    p = _poles(a)
    return bool(np.all(p.real < -STABILITY_TOL * np.maximum(1.0, np.abs(p))))


def _require_stable(sys: control.LTI, which: str) -> None:
    if not is_stable(sys):
        p = _poles(_matrices(sys)[0])
        worst = p[np.argmax(p.real)]
        raise ValueError(
            f"the {which} norm is defined only for stable systems; this one has a pole at {worst:.6g}"
        )


def _sigma_max(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, w: float) -> float:
    if not np.isfinite(w) or a.size == 0 or b.size == 0 or c.size == 0:
        return float(np.linalg.norm(d, 2)) if d.size else 0.0
    g = c @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b) + d
    return float(np.linalg.norm(g, 2))


def _imaginary_frequencies(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, gamma: float
) -> np.ndarray:
    """Sorted ``ω >= 0`` where ``γ`` is a singular value of ``G(jω)``.

    These are the imaginary-axis eigenvalues ``jω`` of the Hamiltonian
    ``H(γ) = [[Ā, B R⁻¹ Bᵀ], [-Cᵀ (I + D R⁻¹ Dᵀ) C, -Āᵀ]]`` with
    ``R = γ² I - Dᵀ D`` (positive definite for ``γ > σ̄(D)``) and
    ``Ā = A + B R⁻¹ Dᵀ C``.
    """
    r = gamma**2 * np.eye(d.shape[1]) - d.T @ d
    r_inv_bt = np.linalg.solve(r, b.T)
    r_inv_dt_c = np.linalg.solve(r, d.T @ c)
    a_bar = a + b @ r_inv_dt_c
    lower_left = -(c.T @ c + c.T @ d @ r_inv_dt_c)
    h = np.block([[a_bar, b @ r_inv_bt], [lower_left, -a_bar.T]])
    lam = scipy.linalg.eigvals(h)
    on_axis = np.abs(lam.real) <= IMAG_TOL * np.linalg.norm(h, 1)
    return np.unique(np.abs(lam[on_axis].imag))


def hinf_norm(sys: control.LTI, rtol: float = 1e-8) -> HinfNorm:
    """H∞ norm of a stable continuous-time system by the Hamiltonian level-set method.

    ``‖G‖∞ = sup_ω σ̄(G(jω))``. For a level ``γ > σ̄(D)``, ``γ`` is a singular
    value of ``G(jω)`` exactly when ``jω`` is an eigenvalue of the Hamiltonian
    ``H(γ)`` (Boyd, Balakrishnan & Kabamba 1989), so ``γ > ‖G‖∞`` if and only if
    ``H(γ)`` has no imaginary eigenvalue. Starting from a lower bound (``D``,
    ``ω = 0``, the pole frequencies), each iteration takes
    ``γ = (1 + 2 rtol) γ_lb``, finds the frequencies where ``σ̄`` crosses ``γ``
    and raises ``γ_lb`` to the largest ``σ̄`` at the midpoints of consecutive
    crossings (Bruinsma & Steinbuch 1990, quadratic convergence); it stops when
    ``H(γ)`` has no imaginary eigenvalue (or no midpoint rises above ``γ``:
    the crossings were numerical noise).

    Parameters
    ----------
    sys : control.LTI
        Stable continuous-time system (``StateSpace``, or anything
        ``control.ss`` converts); ``D ≠ 0`` is allowed.
    rtol : float, default 1e-8
        Relative gap between the returned, attained value and the certified
        upper bound.

    Returns
    -------
    HinfNorm
        ``(norm, frequency)``.

    Raises
    ------
    ValueError
        If ``sys`` is not continuous-time or not stable (the norm is not defined).

    Examples
    --------
    >>> import control
    >>> round(hinf_norm(control.tf([1], [1, 2])).norm, 9)  # 1/(s + a): 1/a at ω = 0
    0.5
    """
    if not rtol > 0:
        raise ValueError(f"rtol must be positive, got {rtol!r}")
    _require_stable(sys, "H∞")
    a, b, c, d = _matrices(sys)
    if a.size == 0 or b.size == 0 or c.size == 0:
        return HinfNorm(_sigma_max(a, b, c, d, np.inf), np.inf)
    poles = _poles(a)
    candidates = [np.inf, 0.0, *np.abs(poles)]
    if poles.size:
        # The pole of least relative damping |Re p| / |p| (Bruinsma–Steinbuch's start).
        p = poles[np.argmin(np.abs(poles.real) / np.abs(poles))]
        candidates.append(abs(p.imag))
    sigmas = [_sigma_max(a, b, c, d, w) for w in candidates]
    k = int(np.argmax(sigmas))
    gamma_lb, w_peak = sigmas[k], candidates[k]
    if gamma_lb == 0.0:
        return HinfNorm(0.0, 0.0)
    bracket: tuple[float, float] | None = None
    for _ in range(_MAX_ITER):
        gamma = (1.0 + 2.0 * rtol) * gamma_lb
        w = _imaginary_frequencies(a, b, c, d, gamma)
        if w.size == 0:
            break
        w = np.union1d([0.0], w)
        if w.size < 2:
            break
        mids = (w[:-1] + w[1:]) / 2.0
        s = [_sigma_max(a, b, c, d, m) for m in mids]
        k = int(np.argmax(s))
        if s[k] > gamma_lb:
            gamma_lb, w_peak, bracket = s[k], float(mids[k]), (float(w[k]), float(w[k + 1]))
        if s[k] <= gamma:
            break
    else:
        raise RuntimeError(f"hinf_norm did not converge in {_MAX_ITER} iterations")
    if bracket is not None:
        # Polish the attained value inside the last crossing interval: near the peak
        # the Hamiltonian's eigenvalues coalesce and resolve γ only to about sqrt(eps).
        res = scipy.optimize.minimize_scalar(
            lambda x: -_sigma_max(a, b, c, d, x), bounds=bracket, method="bounded", options={"xatol": 1e-14}
        )
        if -res.fun > gamma_lb:
            gamma_lb, w_peak = float(-res.fun), float(res.x)
    return HinfNorm(float(gamma_lb), float(w_peak))


def h2_norm(sys: control.LTI) -> float:
    """H2 norm of a stable, strictly proper continuous-time system.

    ``‖G‖₂² = (1/2π) ∫ ‖G(jω)‖_F² dω = trace(C P Cᵀ)``, where the controllability
    Gramian ``P`` solves ``A P + P Aᵀ + B Bᵀ = 0`` (Zhou, Doyle & Glover 1996,
    Lemma 4.4), solved with ``scipy.linalg.solve_continuous_lyapunov``.

    Parameters
    ----------
    sys : control.LTI
        Stable continuous-time system with ``D = 0``.

    Returns
    -------
    float
        The H2 norm.

    Raises
    ------
    ValueError
        If ``sys`` is not continuous-time, not stable, or has ``D ≠ 0`` (the
        integral diverges).

    Examples
    --------
    >>> import control
    >>> round(h2_norm(control.tf([1], [1, 2])), 12)  # 1/(s + a): 1/sqrt(2a)
    0.5
    """
    _require_stable(sys, "H2")
    a, b, c, d = _matrices(sys)
    if np.any(d != 0):
        raise ValueError("the H2 norm of a system with D ≠ 0 is infinite (it is defined only for D = 0)")
    if a.size == 0:
        return 0.0
    p = scipy.linalg.solve_continuous_lyapunov(a, -b @ b.T)
    return float(np.sqrt(max(np.trace(c @ p @ c.T), 0.0)))
