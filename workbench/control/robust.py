"""Closed-loop robustness of a controller on an uncertain plant: μ, margins and worst-case gain.

For an uncertain plant ``P`` (:class:`workbench.control.uncertainty.UncertainPlant`:
inputs ``(w, d, u)``, outputs ``(z, e, y)``, ``nmeas`` measurements, ``ncon``
controls, any block structure) and a controller ``K`` (``nmeas`` inputs, ``ncon``
outputs, ``u = K y``), the closed loop ``M = F_l(P, K)`` maps ``(w, d) → (z, e)``.
With the Δ channels closed by ``w = Δ z`` the performance loop is ``F_u(M, Δ)``.
The main loop theorem (Packard & Doyle 1993, Thm 4.3; Zhou, Doyle & Glover 1996, Thm 11.9) says:

- **robust stability**: ``F_u(M, Δ)`` is stable for every admissible Δ with
  ``‖Δ‖∞ < 1/α`` iff ``sup_ω μ_Δ(M11(jω)) ≤ α``; the robust stability margin is
  ``1 / sup_ω μ_RS``;
- **robust performance**: ``‖F_u(M, Δ)‖∞ < 1`` and stable for all ``‖Δ‖∞ ≤ 1``
  iff ``sup_ω μ_RP(M(jω)) < 1``, ``μ_RP`` for the structure ``diag(Δ, Δ_perf)``
  with a full performance block.

Everything here is evaluated on a frequency grid (refined locally around the
peaks); an upper bound is therefore proved at the evaluated frequencies, and a
lower bound is proved outright (an explicit Δ). See ``docs/mu.md``, section
"Robust analysis".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import control
import numpy as np
from scipy.optimize import minimize_scalar

from workbench.control.hinf import lower_lft
from workbench.control.mu import Block, MuSweep, mu_lower_power, mu_upper_balanced, mu_upper_lmi
from workbench.control.norms import HinfNorm, hinf_norm, is_stable
from workbench.control.uncertainty import (
    UncertainPlant,
    UncertaintyStructure,
    upper_lft,
)

__all__ = [
    "DEFAULT_OMEGA",
    "Peak",
    "RobustAnalysis",
    "WorstCase",
    "allpass_interpolant",
    "analyse_loop",
    "LoopMu",
    "frequency_response",
    "loop_mu",
    "loop_mu_upper",
    "mu_bounds",
    "mu_upper_two_blocks",
    "singular_values",
]

#: Default frequency grid (rad/s): 200 points, log-spaced over 0.1 … 1000 rad/s.
DEFAULT_OMEGA = np.logspace(-1, 3, 200)

UpperMethod = Literal["auto", "lmi", "balanced"]


def frequency_response(sys: control.StateSpace, omega: np.ndarray) -> np.ndarray:
    """``G(jω) = C (jωI - A)⁻¹ B + D`` on a grid, vectorised.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    omega : ndarray, shape (n_freq,)
        Frequencies, rad/s.

    Returns
    -------
    ndarray, shape (n_freq, n_outputs, n_inputs)
    """
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if a.shape[0] == 0:
        return np.broadcast_to(d.astype(complex), (w.size, *d.shape)).copy()
    pencil = 1j * w[:, None, None] * np.eye(a.shape[0]) - a
    return c @ np.linalg.solve(pencil, np.broadcast_to(b, (w.size, *b.shape))) + d


def singular_values(sys: control.StateSpace, omega: np.ndarray) -> np.ndarray:
    """The singular values of ``G(jω)`` (:func:`frequency_response`) on a grid, largest first: ``σ_max``
    is column 0 (its supremum over ω is ``‖G‖∞``), ``σ_min`` the last.

    Returns
    -------
    ndarray, shape (n_freq, min(n_outputs, n_inputs))
    """
    return np.linalg.svd(frequency_response(sys, omega), compute_uv=False)


# ---------------------------------------------------------------- μ bounds


def mu_upper_two_blocks(M: np.ndarray, first: int, tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """The D-scaling optimum for two full blocks, ``min_d σ̄(diag(d I, I) M diag(I/d, I))``.

    ``log d ↦ σ̄(e^{S} M e^{-S})`` is convex for diagonal ``S`` (Sezginer & Overton
    1990), so with two full blocks the D-scaling bound is a one-dimensional convex
    minimisation: golden-section search on ``log d ∈ [-ln 1e8, ln 1e8]``, vectorised
    over frequency. For ≤ 3 full blocks this bound equals μ (Doyle 1982), so it
    agrees with :func:`workbench.control.mu.mu_upper_lmi` (the tests check that).
    The value returned is σ̄ evaluated at the final ``d``: a valid upper bound.

    Parameters
    ----------
    M : ndarray, shape (n, n) or (n_freq, n, n)
        Complex matrices.
    first : int
        Size of the first block (the second is ``n - first``).
    tol : float
        Width of the final ``log d`` interval.

    Returns
    -------
    bound : ndarray, shape () or (n_freq,)
    d : ndarray, shape () or (n_freq,)
        The scaling of the first block relative to the second.
    """
    Mb = np.asarray(M, dtype=complex)
    single = Mb.ndim == 2
    Mb = Mb[None] if single else Mb
    n = Mb.shape[-1]
    if not 0 < first < n:
        raise ValueError(f"first block size must lie in 1..{n - 1}, got {first!r}")

    def f(logd: np.ndarray) -> np.ndarray:
        s = np.ones((logd.size, n))
        s[:, :first] = np.exp(logd)[:, None]
        return np.linalg.norm(s[:, :, None] * Mb / s[:, None, :], ord=2, axis=(-2, -1))

    ratio = (np.sqrt(5.0) - 1) / 2
    lo = np.full(Mb.shape[0], -np.log(1e8))
    hi = -lo.copy()
    x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    f1, f2 = f(x1), f(x2)
    while np.max(hi - lo) > tol:
        left = f1 < f2  # minimum in [lo, x2]
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        new = np.where(left, hi - ratio * (hi - lo), lo + ratio * (hi - lo))
        fn = f(new)
        x2, f2, x1, f1 = (np.where(left, x1, new), np.where(left, f1, fn),
                          np.where(left, new, x2), np.where(left, fn, f2))
    logd = 0.5 * (lo + hi)
    bound, d = f(logd), np.exp(logd)
    return (bound[0], d[0]) if single else (bound, d)


def _full_sizes(structure: list[Block]) -> list[int] | None:
    return [b.size for b in structure] if all(b.kind == "full" for b in structure) else None


def mu_bounds(
    M: np.ndarray, structure: list[Block], method: UpperMethod = "auto", n_lmi: int = 8,
    with_lower: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Upper and lower μ bounds on a frequency response, with the scalings and certificates.

    Any structure of :class:`workbench.control.mu.Block`: full, repeated complex scalar
    and real blocks. With real blocks the LMI is the mixed D–G bound and the lower bound
    the mixed power iteration (:func:`workbench.control.mu.mu_lower_power`): both valid
    for real δ; balancing covers real blocks as complex scalars (valid, looser).

    Parameters
    ----------
    M : ndarray, shape (n_freq, n, n)
        ``M(jω)``.
    structure : list of Block
        Block structure.
    method : {"auto", "lmi", "balanced"}
        Upper bound: ``"auto"`` is σ̄ for one full block, :func:`mu_upper_two_blocks`
        for two full blocks, and otherwise balancing everywhere plus
        :func:`workbench.control.mu.mu_upper_lmi` at the ``n_lmi`` frequencies with
        the largest balanced bound; ``"lmi"`` is the LMI at every frequency;
        ``"balanced"`` is :func:`workbench.control.mu.mu_upper_balanced`.
    n_lmi : int
        LMI evaluations for ``"auto"`` with three or more blocks.
    with_lower : bool, default True
        Compute the lower bound (otherwise ``lower`` is zeros and ``Q`` is empty).

    Returns
    -------
    upper, lower : ndarray, shape (n_freq,)
    scale : ndarray, shape (n_freq, n_blocks)
        Block scalings ``d_k`` of the upper bound, normalised so that the last is 1
        (``D = diag(d_k I)``; for scalar blocks the LMI scaling is not diagonal and
        the balanced one is reported).
    Q : ndarray, shape (n_freq, n, n)
        The lower-bound certificates (``ρ(QM) = lower``, ``σ̄(Q) ≤ 1``).
    """
    Mb = np.asarray(M, dtype=complex)
    if with_lower:
        lower, Q = mu_lower_power(Mb, structure)
    else:
        lower, Q = np.zeros(Mb.shape[0]), np.zeros((0, *Mb.shape[1:]), dtype=complex)
    sizes = _full_sizes(structure)
    upper, d = mu_upper_balanced(Mb, structure)
    d = d / d[:, -1:]
    if method == "balanced":
        return np.asarray(upper), np.asarray(lower), d, Q
    if method == "auto" and sizes is not None and len(sizes) == 1:
        return np.linalg.norm(Mb, ord=2, axis=(-2, -1)), np.asarray(lower), np.ones((Mb.shape[0], 1)), Q
    if method == "auto" and sizes is not None and len(sizes) == 2:
        ub, d1 = mu_upper_two_blocks(Mb, sizes[0])
        better = ub < upper
        upper = np.where(better, ub, upper)
        d[:, 0] = np.where(better, d1, d[:, 0])
        return upper, np.asarray(lower), d, Q
    if method not in ("auto", "lmi"):
        raise ValueError(f"unknown upper-bound method {method!r}; allowed: 'auto', 'lmi', 'balanced'")
    upper = np.array(upper, dtype=float)
    where = np.arange(Mb.shape[0]) if method == "lmi" else np.argsort(upper)[::-1][:n_lmi]
    edges = np.cumsum([0] + [b.size for b in structure])[:-1]
    for i in where:
        value, D = mu_upper_lmi(Mb[i], structure)
        if value < upper[i]:
            upper[i] = value
            if sizes is not None:
                dk = np.abs(np.diag(D))[edges]
                d[i] = dk / dk[-1]
    return upper, np.asarray(lower), d, Q


# ---------------------------------------------------------------- Δ realisation


#: Starts of the power iteration for a loop's μ_RP lower-bound curve (:func:`loop_mu`). One start reaches
#: the four-start bound (:func:`workbench.control.mu.mu_lower_power`'s default) within 2e-5 of the upper
#: bound on the half- and full-car loops and 8e-4 on the yaw loop, at a third of the time (docs/control.md).
LOWER_STARTS = 1


class LoopMu(NamedTuple):
    """μ over a frequency grid of a loop (:func:`loop_mu`): the upper bounds for robust stability and
    robust performance, and the robust-performance lower bound (None when not computed)."""

    rs_upper: np.ndarray
    rp_upper: np.ndarray
    rp_lower: np.ndarray | None


def loop_mu(controller: control.LTI, uncertain: UncertainPlant, omega: np.ndarray,
            upper: UpperMethod = "balanced", *, lower: bool = True) -> LoopMu | None:
    """μ bounds over ``omega`` of ``u = K y`` on ``uncertain``: the upper bounds for robust stability (the Δ
    channels) and robust performance (with the performance block), and with ``lower`` the robust-performance
    lower bound at the same frequencies (:func:`workbench.control.mu.mu_lower_power`, :data:`LOWER_STARTS`
    starts: each value is certified by an explicit Δ, so it never exceeds μ nor the upper bound); ``None``
    when the nominal loop is unstable.

    The cheap per-design curve a family reports beside its other metrics (:func:`mu_bounds` on the loop
    ``F_l(P, K)``, no peak refinement); :func:`analyse_loop` gives bounds with certificates, the
    worst-case gain and refined peaks.
    """
    loop = lower_lft(uncertain.plant, control.ss(controller), uncertain.nmeas, uncertain.ncon)
    if not is_stable(loop):
        return None
    M = frequency_response(loop, omega)
    n = uncertain.structure.n_unc
    blocks = uncertain.structure.rp_blocks()
    rs = mu_bounds(M[:, :n, :n], uncertain.structure.rs_blocks(), upper, with_lower=False)[0]
    rp = mu_bounds(M, blocks, upper, with_lower=False)[0]
    rp_lower = mu_lower_power(M, blocks, n_starts=LOWER_STARTS)[0] if lower else None
    return LoopMu(rs, rp, rp_lower)


def loop_mu_upper(controller: control.LTI, uncertain: UncertainPlant, omega: np.ndarray,
                  upper: UpperMethod = "balanced") -> tuple[np.ndarray, np.ndarray] | None:
    """The μ upper bounds ``(rs, rp)`` of :func:`loop_mu` (no lower bound); ``None`` when the nominal loop
    is unstable."""
    curves = loop_mu(controller, uncertain, omega, upper, lower=False)
    return None if curves is None else (curves.rs_upper, curves.rp_upper)


def allpass_interpolant(value: complex, omega0: float) -> control.TransferFunction:
    """A stable real-rational ``δ(s)`` with ``δ(jω0) = value`` and ``|δ(jω)| = |value|`` for all ω.

    ``δ(s) = ±|value| (s - a)/(s + a)``, ``a ≥ 0``: the phase of
    ``(jω0 - a)/(jω0 + a)`` is ``π - 2 atan(ω0/a)``, which sweeps ``(0, π)`` as
    ``a`` goes from 0 to ∞, and the sign covers the other half-circle (Packard &
    Doyle 1993, Sec. 9.1). At ``ω0 = 0`` the value must be real (a constant).

    Parameters
    ----------
    value : complex
        Target value at ``jω0``.
    omega0 : float
        Frequency, rad/s (≥ 0).

    Returns
    -------
    control.TransferFunction
        A constant, or a first-order all-pass times a constant.
    """
    mag, phase = abs(value), float(np.angle(value))
    if omega0 < 0:
        raise ValueError(f"omega0 must be non-negative, got {omega0!r}")
    if omega0 == 0 or mag == 0:
        if abs(np.imag(value)) > 1e-12 * max(mag, 1.0):
            raise ValueError(f"a real-rational δ has a real value at ω = 0, got {value!r}")
        return control.tf([float(np.real(value))], [1.0])
    sign, theta = (1.0, phase) if phase >= 0 else (-1.0, phase + np.pi)  # theta ∈ [0, π]
    if theta < 1e-14:
        return control.tf([sign * mag], [1.0])
    if theta > np.pi - 1e-14:
        return control.tf([-sign * mag], [1.0])
    a = omega0 / np.tan((np.pi - theta) / 2)
    return control.tf([sign * mag, -sign * mag * a], [1.0, a])


def _full_block_delta(value: np.ndarray, omega0: float) -> control.StateSpace:
    """A stable ``Δ(s)`` with ``Δ(jω0) = value`` (rank one) and ``‖Δ‖∞ = σ̄(value)``.

    ``value = σ u vᴴ``: each entry of ``u`` and of ``v̄`` is interpolated by
    :func:`allpass_interpolant`, so ``u(jω)``, ``v(jω)`` keep their norms at every
    frequency and ``Δ(s) = σ u(s) v(s)ᴴ`` has ``σ̄(Δ(jω)) = σ`` (Packard & Doyle 1993,
    Sec. 9.1). Of a value of higher rank only the leading singular triple is kept.
    """
    if value.shape == (1, 1):
        return control.ss(allpass_interpolant(complex(value[0, 0]), omega0))
    u, sv, vh = np.linalg.svd(value)
    left = [control.ss(allpass_interpolant(complex(x), omega0)) for x in u[:, 0]]
    right = [control.ss(allpass_interpolant(complex(x), omega0)) for x in vh[0]]
    column = control.ss(control.append(*left)) * control.ss([], [], [], np.ones((len(left), 1)))
    row = control.ss([], [], [], np.ones((1, len(right)))) * control.ss(control.append(*right))
    return sv[0] * column * row


def _block_delta(values: np.ndarray, structure: UncertaintyStructure, omega0: float) -> control.StateSpace:
    """Block-diagonal ``Δ(s)`` with ``Δ(jω0)`` = the diagonal blocks of ``values`` (``n_unc × n_unc``).

    Full blocks: :func:`_full_block_delta`; repeated complex scalars: the all-pass
    interpolant of the scalar times ``I``; real blocks: the real constant times ``I``.
    """
    parts, start = [], 0
    for blk in structure.blocks:
        value = values[start:start + blk.size, start:start + blk.size]
        start += blk.size
        if blk.kind == "complex":
            parts.append(_full_block_delta(value, omega0))
            continue
        scalar = complex(value[0, 0])
        sys = (control.tf([float(np.real(scalar))], [1.0]) if blk.kind == "real"
               else allpass_interpolant(scalar, omega0))
        parts.append(control.ss(sys) * control.ss([], [], [], np.eye(blk.size)))
    return control.append(*parts) if len(parts) > 1 else parts[0]


# ---------------------------------------------------------------- analysis


class Peak(NamedTuple):
    """Peak of a μ sweep after local refinement.

    Attributes
    ----------
    upper : float
        Largest upper bound over the grid and the refined point.
    lower : float
        Largest lower bound found (a proved lower bound on sup_ω μ).
    omega : float
        Frequency of ``upper``, rad/s.
    lower_omega : float
        Frequency of ``lower``, rad/s (where its certificate Δ makes ``I - M Δ`` singular).
    """

    upper: float
    lower: float
    omega: float
    lower_omega: float


@dataclass(frozen=True)
class WorstCase:
    """Worst-case performance gain ``sup_{‖Δ‖∞ ≤ 1} ‖F_u(M, Δ)‖∞``, bracketed.

    Attributes
    ----------
    lower : float
        ``‖F_u(M, Δ_w)‖∞`` for the explicit admissible ``delta`` (``inf`` if it
        destabilises the loop): proved.
    upper : float
        Smallest γ (bisection, relative 1e-4) with ``sup μ_RP(diag(I, I/γ) M) < 1``
        over the evaluated frequencies (``inf`` if the robust stability bound is ≥ 1).
    delta : control.StateSpace
        The worst Δ found (‖Δ‖∞ = 1, all-pass blocks).
    omega : float
        Frequency at which ``delta`` was built.
    """

    lower: float
    upper: float
    delta: control.StateSpace
    omega: float


@dataclass(frozen=True)
class RobustAnalysis:
    """Result of :func:`robust_analysis` / :func:`analyse_loop`.

    Attributes
    ----------
    nominal : HinfNorm
        ``‖M22‖∞`` (``d → e`` with Δ = 0), by :func:`workbench.control.norms.hinf_norm`.
    rs, rp : MuSweep
        μ bounds for robust stability (``M11``, Δ blocks) and robust performance
        (``M``, Δ blocks plus the full performance block) on the evaluated grid.
        With real blocks the upper bound is the D–G bound and the lower bound the mixed
        power iteration of :mod:`workbench.control.mu`: both hold for real δ.
    rs_peak, rp_peak : Peak
        Their refined peaks.
    rp_scale : ndarray, shape (n_freq, n_blocks + 1)
        D-scales of the RP upper bound (the last, performance, block normalised to 1).
    destabilising : control.StateSpace or None
        Δ that puts a closed-loop pole at ``j rs_peak.lower_omega``, of size ``‖Δ‖∞ =
        1/rs_peak.lower`` (from the RS lower-bound certificate; real blocks are constants);
        ``None`` when the lower bound is 0.
    worst_case : WorstCase
    """

    nominal: HinfNorm
    rs: MuSweep
    rp: MuSweep
    rs_peak: Peak
    rp_peak: Peak
    rp_scale: np.ndarray
    destabilising: control.StateSpace | None
    worst_case: WorstCase

    @property
    def rs_margin(self) -> float:
        """``1 / sup μ_RS`` (upper bound): stable for every admissible ``‖Δ‖∞`` below it."""
        return 1.0 / self.rs_peak.upper

    @property
    def rp_margin(self) -> float:
        """``1 / sup μ_RP`` (upper bound): performance ``< 1/margin`` holds for ``‖Δ‖∞`` below it."""
        return 1.0 / self.rp_peak.upper


def _refine(fun, omega: np.ndarray, upper: np.ndarray) -> tuple[float, float]:
    """Maximise ``fun(ω)`` (scalar) between the grid neighbours of the grid maximum of ``upper``."""
    i = int(np.argmax(upper))
    lo, hi = np.log(omega[max(i - 1, 0)]), np.log(omega[min(i + 1, omega.size - 1)])
    if hi <= lo:
        return float(omega[i]), float(upper[i])
    res = minimize_scalar(lambda x: -fun(np.exp(x)), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-6})
    w = float(np.exp(res.x))
    value = float(fun(w))
    return (w, value) if value > upper[i] else (float(omega[i]), float(upper[i]))


def _sweep(M: np.ndarray, structure: list[Block], omega: np.ndarray, method: UpperMethod,
           response) -> tuple[MuSweep, Peak, np.ndarray, np.ndarray]:
    """μ bounds on the grid, refined at the peak; returns the sweep, its peak, the D-scales and the
    lower-bound certificate ``Q`` at ``peak.lower_omega``."""
    upper, lower, scale, Q = mu_bounds(M, structure, method)
    w_ref, _ = _refine(lambda w: float(mu_bounds(response(w), structure, method, with_lower=False)[0][0]),
                       omega, upper)
    up_r, lo_r, _, q_r = mu_bounds(response(w_ref), structure, method)
    sweep = MuSweep(upper=upper, lower=lower, omega=omega, peak_index=int(np.argmax(upper)))
    up = max(sweep.peak_upper, float(up_r[0]))
    i_lo = int(np.argmax(lower))
    refined_lower = float(lo_r[0]) >= float(lower[i_lo])
    peak = Peak(up, float(lo_r[0]) if refined_lower else float(lower[i_lo]),
                w_ref if up_r[0] >= sweep.peak_upper else sweep.omega_peak,
                w_ref if refined_lower else float(omega[i_lo]))
    return sweep, peak, scale, q_r[0] if refined_lower else Q[i_lo]


def _fu_response(M: np.ndarray, delta: np.ndarray, n: int) -> np.ndarray:
    """``F_u(M, Δ)`` pointwise; ``M`` (..., n + p, n + q), ``Δ`` (..., n, n)."""
    m11, m12, m21, m22 = M[..., :n, :n], M[..., :n, n:], M[..., n:, :n], M[..., n:, n:]
    eye = np.eye(n)
    return m22 + m21 @ delta @ np.linalg.solve(eye - m11 @ delta, m12)


def _block_candidates(M: np.ndarray, structure: UncertaintyStructure, k: int, n_phase: int) -> np.ndarray:
    """Admissible values of block ``k`` to scan, shape ``(n_freq, n_cand, m, m)``.

    Real: ``δ I``, δ on a grid of ``[-1, 1]``; repeated complex scalar: ``e^{jθ} I``;
    full ``m × m``: ``e^{jθ} u vᴴ`` with ``v`` the leading left singular vector of
    ``M_{z_k d}`` (the direction the performance inputs drive into the block) and
    ``u`` the leading right singular vector of ``M_{e w_k}`` (the block output that
    reaches the performance outputs most); for ``m = 1`` that is ``e^{jθ}``.
    """
    n = structure.n_unc
    blk = structure.blocks[k]
    rows = structure.index(blk.name)
    m, nf = blk.size, M.shape[0]
    if blk.kind == "real":
        scal = np.linspace(-1.0, 1.0, n_phase).astype(complex)
    else:
        scal = np.exp(1j * np.linspace(-np.pi, np.pi, n_phase, endpoint=False))
    if blk.kind != "complex" or m == 1:
        return np.broadcast_to(scal[None, :, None, None] * np.eye(m), (nf, scal.size, m, m))
    v = np.linalg.svd(M[:, rows, n:])[0][:, :, 0]  # (nf, m)
    u = np.linalg.svd(M[:, n:, rows])[2][:, 0, :].conj()  # (nf, m)
    direction = u[:, :, None] * v.conj()[:, None, :]
    return scal[None, :, None, None] * direction[:, None]


def _worst_delta(M: np.ndarray, structure: UncertaintyStructure, n_phase: int = 181,
                 sweeps: int = 3) -> tuple[int, np.ndarray, float]:
    """Frequency index and block-diagonal value ``Δ0`` (admissible, ``σ̄ ≤ 1`` per block) maximising
    ``σ̄(F_u(M, Δ0))`` pointwise, by cyclic scans block by block (:func:`_block_candidates`;
    exact for a single 1×1 block up to the scan)."""
    n = structure.n_unc
    nf = M.shape[0]
    values = np.zeros((nf, n, n), dtype=complex)
    best = np.linalg.norm(M[:, n:, n:], ord=2, axis=(-2, -1))
    for _ in range(sweeps if len(structure.blocks) > 1 else 1):
        for k, blk in enumerate(structure.blocks):
            sl = structure.index(blk.name)
            cand = _block_candidates(M, structure, k, n_phase)
            trial = np.repeat(values[:, None], cand.shape[1], axis=1)
            trial[:, :, sl, sl] = cand
            with np.errstate(all="ignore"):
                gains = np.linalg.norm(_fu_response(M[:, None], trial, n), ord=2, axis=(-2, -1))
            gains = np.where(np.isfinite(gains), gains, np.inf)
            j = np.argmax(gains, axis=1)
            g = gains[np.arange(nf), j]
            improve = g > best
            values[improve] = trial[np.arange(nf), j][improve]
            best = np.where(improve, g, best)
    i = int(np.argmax(best))
    return i, values[i], float(best[i])


def _worst_case_upper(
    M: np.ndarray, structure: UncertaintyStructure, start: float, rtol: float = 1e-4
) -> float:
    """Smallest γ with ``max μ_RP(diag(I, I/γ) M) < 1`` on the given frequencies (bisection)."""
    n = structure.n_unc
    blocks = structure.rp_blocks()

    sizes = _full_sizes(blocks)
    exact_path = sizes is not None and len(sizes) <= 2  # σ̄ or the two-block bound: cheap, use them

    def ok(gamma: float) -> bool:
        scaled = M.copy()
        scaled[:, n:, :] /= gamma
        if exact_path:
            return bool(np.max(mu_bounds(scaled, blocks, "auto", with_lower=False)[0]) < 1.0)
        # otherwise an LMI per frequency only where the balanced bound does not already prove μ < 1,
        # largest first, stopping at the first frequency the LMI cannot prove either
        balanced = np.asarray(mu_upper_balanced(scaled, blocks)[0])
        for i in np.argsort(balanced)[::-1]:
            if balanced[i] < 1.0:
                return True
            if mu_upper_lmi(scaled[i], blocks)[0] >= 1.0:
                return False
        return True

    rs = mu_bounds(M[:, :n, :n], structure.rs_blocks(), "auto", with_lower=False)[0]
    if np.max(rs) >= 1.0:
        return float("inf")
    hi = max(start, 1e-12)
    for _ in range(200):
        if ok(hi):
            break
        hi *= 2.0
    else:
        return float("inf")
    lo = hi / 2.0
    while ok(lo) and lo > 1e-12:
        hi, lo = lo, lo / 2.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        hi, lo = (mid, lo) if ok(mid) else (hi, mid)
    return hi


def analyse_loop(
    controller: control.StateSpace,
    uncertain: UncertainPlant,
    omega: np.ndarray | None = None,
    *,
    upper: UpperMethod = "auto",
) -> RobustAnalysis:
    """Robust stability, robust performance and worst-case gain of ``u = K y`` on an uncertain plant.

    Parameters
    ----------
    controller : control.LTI
        ``K``: ``uncertain.nmeas`` inputs, ``uncertain.ncon`` outputs.
    uncertain : UncertainPlant
        The plant with its Δ channels pulled out, its structure, ``nmeas`` and ``ncon``.
    omega : ndarray, optional
        Frequency grid, rad/s (positive); :data:`DEFAULT_OMEGA` by default. The
        nominal H∞ peak frequency is added to it.
    upper : {"auto", "lmi", "balanced"}
        Upper-bound method (:func:`mu_bounds`).

    Returns
    -------
    RobustAnalysis

    Raises
    ------
    ValueError
        If the controller does not have ``nmeas`` inputs and ``ncon`` outputs, or the
        nominal loop is unstable.
    """
    plant, structure = uncertain.plant, uncertain.structure
    k = control.ss(controller)
    if (k.ninputs, k.noutputs) != (uncertain.nmeas, uncertain.ncon):
        raise ValueError(f"controller must have {uncertain.nmeas} inputs (the measurements) and "
                         f"{uncertain.ncon} outputs (the controls), got {k.ninputs} inputs and "
                         f"{k.noutputs} outputs")
    loop = lower_lft(plant, k, uncertain.nmeas, uncertain.ncon)
    if not is_stable(loop):
        worst = np.linalg.eigvals(loop.A)
        raise ValueError(f"the nominal closed loop is unstable (pole at {worst[np.argmax(worst.real)]:.6g}); "
                         "robustness analysis needs a stabilising controller")
    n = structure.n_unc
    nominal = hinf_norm(control.ss(loop.A, loop.B[:, n:], loop.C[n:], loop.D[n:, n:]))
    grid = DEFAULT_OMEGA if omega is None else np.asarray(omega, dtype=float)
    if grid.ndim != 1 or grid.size < 3 or np.any(grid <= 0):
        raise ValueError("omega must be a 1-D grid of at least 3 positive frequencies")
    if np.isfinite(nominal.frequency) and nominal.frequency > 0:
        grid = np.unique(np.append(grid, nominal.frequency))
    M = frequency_response(loop, grid)

    def resp(w: float) -> np.ndarray:
        return frequency_response(loop, np.array([w]))

    rs, rs_peak, _, q_rs = _sweep(M[:, :n, :n], structure.rs_blocks(), grid, upper,
                                  lambda w: resp(w)[:, :n, :n])
    rp, rp_peak, rp_scale, _ = _sweep(M, structure.rp_blocks(), grid, upper, resp)

    # destabilising Δ from the RS lower-bound certificate Q at ω0 = rs_peak.lower_omega: det(I - M11 Δ0) = 0
    destab, lo = None, rs_peak.lower
    if lo > 0:
        if structure.has_real:
            # the mixed lower bound's certificate: Δ0 = Q / lower (real q_i on the real blocks)
            delta0 = q_rs / lo
        else:
            # Δ0 = Q/λ, λ the largest eigenvalue of Q M11 (|λ| = lower): complex blocks scaled by a complex
            # number keep the structure, and λ need not be real when the power iteration has not converged
            eig = np.linalg.eigvals(q_rs @ resp(rs_peak.lower_omega)[0, :n, :n])
            delta0 = q_rs / eig[np.argmax(np.abs(eig))]
        destab = _block_delta(delta0, structure, rs_peak.lower_omega)

    # worst-case gain: explicit Δ (lower), skewed μ bisection (upper)
    if destab is not None and lo >= 1.0:
        # the destabilising Δ is admissible (‖Δ‖∞ = 1/lo ≤ 1) and puts a closed-loop pole at j ω0
        worst = WorstCase(lower=float("inf"), upper=float("inf"), delta=destab, omega=rs_peak.lower_omega)
    else:
        i, values, _ = _worst_delta(M, structure)
        delta = _block_delta(values, structure, float(grid[i]))
        closed = upper_lft(loop, delta, n)
        if is_stable(closed):
            wc = hinf_norm(closed)
            wc_lower = wc.norm
            extra = [wc.frequency] if np.isfinite(wc.frequency) and wc.frequency > 0 else []
        else:
            wc_lower, extra = float("inf"), []
        w_up = np.unique(np.concatenate([grid, extra, [rp_peak.omega]]))
        wc_upper = _worst_case_upper(frequency_response(loop, w_up), structure, max(nominal.norm, 1e-6))
        worst = WorstCase(lower=float(wc_lower), upper=float(wc_upper), delta=delta, omega=float(grid[i]))
    return RobustAnalysis(nominal=nominal, rs=rs, rp=rp, rs_peak=rs_peak, rp_peak=rp_peak, rp_scale=rp_scale,
                          destabilising=destab, worst_case=worst)
