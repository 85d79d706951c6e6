"""Structured singular value μ of complex matrices: upper and lower bounds.

For a block structure **Δ** = {diag(Δ_1, ..., Δ_F, δ_1 I, ..., δ_S I)} of full
complex blocks Δ_k (k×k) and repeated complex scalars δ_j I (m×m),

    μ(M) = 1 / min{σ̄(Δ) : Δ ∈ **Δ**, det(I - M Δ) = 0}   (0 if no Δ makes I - MΔ singular).

μ itself is not computable in polynomial time; this module brackets it:

- :func:`mu_upper_lmi`: the D-scaling bound inf_D σ̄(D M D⁻¹) over D commuting with
  **Δ**, as the LMI  MᴴXM ⪯ β²X,  X = DᴴD, bisected on β (CVXPY + Clarabel). Tight
  for ≤ 3 full blocks (Doyle 1982).
- :func:`mu_upper_balanced`: fast scalings d_k I from the matrix of block norms
  (Osborne balancing or Perron scaling), vectorised over frequencies.
- :func:`mu_lower_power`: the Packard–Doyle power iteration; every iterate gives
  a structured Q with σ̄(Q) ≤ 1 and ρ(QM) ≤ μ(M), so the bound is valid even
  if the iteration has not converged.
- :func:`mu_sweep`: both bounds over a frequency grid and the peak.

Every upper bound returned is σ̄(D M D⁻¹) evaluated in NumPy for the scaling D
that was found, and every lower bound is ρ(QM) for an explicit Q, so neither
depends on a solver tolerance for its validity. See docs/mu.md.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import cvxpy as cp
import numpy as np

__all__ = ["Block", "MuSweep", "mu_lower_power", "mu_sweep", "mu_upper_balanced", "mu_upper_lmi"]

_TINY = 1e-300


@dataclass(frozen=True)
class Block:
    """One block of an uncertainty structure.

    Parameters
    ----------
    size : int
        Block dimension: a full block is ``size × size``; a scalar block is
        δ I with ``size`` the multiplicity of δ.
    kind : {"full", "scalar"}
        Full complex block Δ_k, or repeated complex scalar δ I.
    """

    size: int
    kind: Literal["full", "scalar"] = "full"

    def __post_init__(self) -> None:
        if self.size < 1:
            raise ValueError(f"block size must be >= 1, got {self.size}")
        if self.kind not in ("full", "scalar"):
            raise ValueError(f"block kind must be 'full' or 'scalar', got {self.kind!r}")


Structure = Sequence[int | Block]
"""A block structure: an ``int`` k is a full k×k complex block, a :class:`Block` says which."""


def _blocks(structure: Structure, n: int) -> tuple[list[Block], list[slice]]:
    blocks = [b if isinstance(b, Block) else Block(int(b)) for b in structure]
    if sum(b.size for b in blocks) != n:
        raise ValueError(f"block sizes {[b.size for b in blocks]} do not add up to n = {n}")
    edges = np.cumsum([0] + [b.size for b in blocks])
    return blocks, [slice(int(i), int(j)) for i, j in zip(edges[:-1], edges[1:])]


def _as_batch(M: np.ndarray) -> tuple[np.ndarray, bool]:
    M = np.asarray(M, dtype=complex)
    if M.ndim not in (2, 3) or M.shape[-1] != M.shape[-2]:
        raise ValueError(f"M must be (n, n) or (n_freq, n, n), got shape {M.shape}")
    return (M[None], True) if M.ndim == 2 else (M, False)


def _sigma_max(M: np.ndarray) -> np.ndarray:
    return np.linalg.norm(M, ord=2, axis=(-2, -1))


# ---------------------------------------------------------------- upper bounds


def mu_upper_balanced(
    M: np.ndarray,
    structure: Structure,
    method: Literal["osborne", "perron", "best"] = "best",
    max_iter: int = 200,
    tol: float = 1e-10,
) -> tuple[np.ndarray, np.ndarray]:
    """Fast μ upper bound σ̄(D M D⁻¹) with D = diag(d_k I), vectorised over frequency.

    The scaling is computed on the nonnegative matrix of block norms
    N_kl = ‖M_kl‖ (Frobenius norm for Osborne, 2-norm for Perron):

    - ``"osborne"``: Osborne balancing, d_k ← d_k (c_k / r_k)^{1/2} with r_k, c_k the
      off-diagonal Frobenius norms of block row and column k; it minimises
      ‖D N D⁻¹‖_F. Exact (equal to the D-scaling optimum) for 2×2 matrices with two
      1×1 blocks, since there σ̄ is increasing in ‖·‖_F at fixed |det|.
    - ``"perron"``: d_k = (y_k / x_k)^{1/2} from the right/left Perron vectors of N,
      which gives σ̄(D N D⁻¹) = ρ(N). Exact for entrywise nonnegative M with 1×1
      blocks, where μ = ρ(M).
    - ``"best"``: the smaller of the two, per frequency.

    Scalar blocks δ I are scaled by d_k I too (a subset of the admissible D, so the
    bound stays valid but may be looser than :func:`mu_upper_lmi`).

    Parameters
    ----------
    M : ndarray, shape (n, n) or (n_freq, n, n)
        Complex matrix or frequency response.
    structure : sequence of int or Block
        Block structure; sizes must add up to n.
    method : {"osborne", "perron", "best"}
        Scaling rule.
    max_iter : int
        Maximum Osborne sweeps.
    tol : float
        Osborne stops when every d_k changes by less than this factor (relative).

    Returns
    -------
    bound : ndarray, shape () or (n_freq,)
        σ̄(D M D⁻¹), a valid upper bound on μ(M).
    d : ndarray, shape (n_blocks,) or (n_freq, n_blocks)
        The block scalings (normalised so that max d_k = 1).
    """
    if method not in ("osborne", "perron", "best"):
        raise ValueError(f"unknown method {method!r}")
    Mb, single = _as_batch(M)
    _, slices = _blocks(structure, Mb.shape[-1])
    candidates = []
    if method in ("osborne", "best"):
        candidates.append(_osborne(_block_norms(Mb, slices, "fro"), max_iter, tol))
    if method in ("perron", "best"):
        candidates.append(_perron(_block_norms(Mb, slices, 2)))
    bounds = np.stack([_scaled_sigma(Mb, slices, d) for d in candidates])
    pick = np.argmin(bounds, axis=0)
    idx = np.arange(Mb.shape[0])
    bound, d = bounds[pick, idx], np.stack(candidates)[pick, idx]
    d = d / d.max(axis=-1, keepdims=True)
    return (bound[0], d[0]) if single else (bound, d)


def _block_norms(Mb: np.ndarray, slices: list[slice], ord: int | str) -> np.ndarray:
    N = np.empty((Mb.shape[0], len(slices), len(slices)))
    for k, sk in enumerate(slices):
        for m, sm in enumerate(slices):
            N[:, k, m] = np.linalg.norm(Mb[:, sk, sm], ord=ord, axis=(-2, -1))
    return N


def _regularise(N: np.ndarray) -> np.ndarray:
    """Add a tiny uniform floor so that zero blocks cannot make a scaling singular."""
    scale = np.maximum(N.max(axis=(-2, -1), keepdims=True), _TINY)
    return N + 1e-12 * scale


def _osborne(N: np.ndarray, max_iter: int, tol: float) -> np.ndarray:
    N2 = _regularise(N) ** 2
    nb = N.shape[-1]
    off = 1.0 - np.eye(nb)
    d = np.ones(N.shape[:2])
    for _ in range(max_iter):
        change = 0.0
        for k in range(nb):
            scaled = N2 * (d[:, :, None] / d[:, None, :]) ** 2 * off
            r, c = scaled[:, k, :].sum(-1), scaled[:, :, k].sum(-1)
            f = np.where((r > 0) & (c > 0), (c / np.maximum(r, _TINY)) ** 0.25, 1.0)
            d[:, k] *= f
            change = max(change, float(np.max(np.abs(f - 1.0))))
        if change < tol:
            break
    return d


def _perron(N: np.ndarray) -> np.ndarray:
    N = _regularise(N)
    vals, right = np.linalg.eig(N)
    valsT, left = np.linalg.eig(np.swapaxes(N, -1, -2))
    idx = np.arange(N.shape[0])
    x = np.abs(right[idx, :, np.argmax(vals.real, axis=-1)])
    y = np.abs(left[idx, :, np.argmax(valsT.real, axis=-1)])
    return np.sqrt(np.maximum(y, _TINY) / np.maximum(x, _TINY))


def _scaled_sigma(Mb: np.ndarray, slices: list[slice], d: np.ndarray) -> np.ndarray:
    dfull = np.concatenate([np.repeat(d[:, [k]], s.stop - s.start, axis=1) for k, s in enumerate(slices)], 1)
    return _sigma_max(dfull[:, :, None] * Mb / dfull[:, None, :])


def mu_upper_lmi(
    M: np.ndarray,
    structure: Structure,
    rtol: float = 1e-5,
    cond_max: float = 1e6,
    solver: str = "CLARABEL",
) -> tuple[float, np.ndarray]:
    """D-scaling μ upper bound inf_D σ̄(D M D⁻¹) at one frequency, by LMI bisection.

    For fixed β the convex problem

        minimise t  s.t.  MᴴXM - β²X ⪯ t I,  t ≥ -1,  I ⪯ X ⪯ cond_max · I,

    with X = diag(x_k I_k) for full blocks and X = diag(X_j) (X_j Hermitian) for
    scalar blocks, has t ≤ 0 iff some admissible D = X^{1/2} gives σ̄(D M D⁻¹) ≤ β.
    β is bisected between :func:`mu_lower_power` and :func:`mu_upper_balanced`
    (β² enters as a CVXPY parameter, so the problem is compiled once).

    Parameters
    ----------
    M : ndarray, shape (n, n)
        Complex matrix.
    structure : sequence of int or Block
        Block structure; sizes must add up to n.
    rtol : float
        Bisection stops when (hi - lo) ≤ rtol · hi.
    cond_max : float
        Bound on cond(X) = cond(D)²; scalings more ill-conditioned than this are
        not searched (the bound stays valid, possibly looser).
    solver : str
        CVXPY solver for the semidefinite programme.

    Returns
    -------
    bound : float
        σ̄(D M D⁻¹) evaluated in NumPy for the best D found: a valid upper bound.
    D : ndarray, shape (n, n)
        That scaling (block diagonal, commuting with the structure).
    """
    M = np.asarray(M, dtype=complex)
    if M.ndim != 2:
        raise ValueError(f"mu_upper_lmi takes one (n, n) matrix, got shape {M.shape}; use mu_sweep")
    n = M.shape[0]
    blocks, slices = _blocks(structure, n)
    hi, d = mu_upper_balanced(M, blocks)
    D_best = np.diag(np.concatenate([np.full(b.size, dk) for b, dk in zip(blocks, d)])).astype(complex)
    best = float(hi)
    lo = float(mu_lower_power(M, blocks)[0])
    if hi - lo <= rtol * hi:
        return best, D_best

    beta2 = cp.Parameter(nonneg=True)
    t = cp.Variable()
    parts, constraints = [], []
    lhs = -t * np.eye(n)
    for blk, s in zip(blocks, slices):
        E = np.eye(n)[s]
        ME = E @ M
        if blk.kind == "full":
            x = cp.Variable()
            parts.append(x)
            constraints += [x >= 1, x <= cond_max]
            lhs = lhs + x * (ME.conj().T @ ME) - beta2 * x * (E.T @ E)
        else:
            X = cp.Variable((blk.size, blk.size), hermitian=True)
            parts.append(X)
            constraints += [X >> np.eye(blk.size), X << cond_max * np.eye(blk.size)]
            lhs = lhs + ME.conj().T @ X @ ME - beta2 * (E.T @ X @ E)
    problem = cp.Problem(cp.Minimize(t), [lhs << 0, t >= -1, *constraints])

    while hi - lo > rtol * hi:
        beta = 0.5 * (lo + hi)
        beta2.value = beta**2
        try:
            with warnings.catch_warnings():  # "inaccurate" is fine: the bound is re-evaluated below
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=solver)
            solved = problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
        except cp.SolverError:
            solved = False
        if not solved:
            lo = beta  # a failed solve does not certify β; the returned bound stays valid
            continue
        D = _scaling_from_parts(blocks, [p.value for p in parts])
        value = float(_sigma_max(D @ M @ np.linalg.inv(D)))
        if value < best:
            best, D_best = value, D
        if t.value <= 0:
            hi = beta
        else:
            lo = beta
    return best, D_best


def _scaling_from_parts(blocks: list[Block], values: list) -> np.ndarray:
    """D with DᴴD = X, block by block (√x_k I for full blocks, Cholesky for scalar ones)."""
    Ds = []
    for blk, v in zip(blocks, values):
        if blk.kind == "full":
            Ds.append(np.sqrt(max(float(v), _TINY)) * np.eye(blk.size))
        else:
            X = 0.5 * (v + v.conj().T)
            Ds.append(np.linalg.cholesky(X).conj().T)
    n = sum(b.size for b in blocks)
    D = np.zeros((n, n), dtype=complex)
    i = 0
    for Dk in Ds:
        k = Dk.shape[0]
        D[i : i + k, i : i + k] = Dk
        i += k
    return D


# ---------------------------------------------------------------- lower bound


def mu_lower_power(
    M: np.ndarray,
    structure: Structure,
    n_starts: int = 4,
    max_iter: int = 300,
    tol: float = 1e-10,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """μ lower bound by the Packard–Doyle power iteration, vectorised over frequency.

    Iterates (with a, b, w, z partitioned like the structure)

        a = M b / ‖M b‖,   z = Qᴴ w,   w = Mᴴ z / ‖Mᴴ z‖,   b = Q a,

    where Q = Q(a, w) ∈ **Δ**, σ̄(Q) ≤ 1, aligns the block vectors: for a full block
    Q_k = w_k a_kᴴ / (‖w_k‖ ‖a_k‖), for a scalar block Q_j = q_j I with
    q_j = a_jᴴ w_j / |a_jᴴ w_j|. At a fixed point QMb = β b with β = μ-candidate.
    Since Δ = Q/λ with λ an eigenvalue of QM makes I - MΔ singular, every iterate
    certifies μ(M) ≥ ρ(QM); the maximum over iterates and starts is returned.

    Parameters
    ----------
    M : ndarray, shape (n, n) or (n_freq, n, n)
        Complex matrix or frequency response.
    structure : sequence of int or Block
        Block structure; sizes must add up to n.
    n_starts : int
        Starting vectors: the top right singular vector of M, plus n_starts - 1
        random complex vectors.
    max_iter : int
        Maximum iterations.
    tol : float
        Stop when no frequency's bound improves by more than tol (relative).
    seed : int
        Seed for the random starts.

    Returns
    -------
    bound : ndarray, shape () or (n_freq,)
        max ρ(QM), a valid lower bound on μ(M).
    Q : ndarray, shape (n, n) or (n_freq, n, n)
        The structured Q (σ̄(Q) ≤ 1) attaining it; Δ = Q / bound is destabilising.
    """
    Mb, single = _as_batch(M)
    nf, n, _ = Mb.shape
    blocks, slices = _blocks(structure, n)
    rng = np.random.default_rng(seed)
    v0 = np.linalg.svd(Mb)[2][:, 0, :].conj()
    randoms = [rng.standard_normal((nf, n)) + 1j * rng.standard_normal((nf, n)) for _ in range(n_starts - 1)]
    starts = [v0, *randoms]
    b = np.concatenate(starts)
    Ms = np.concatenate([Mb] * len(starts))
    w = b.copy()
    best = np.zeros(len(b))
    Q_best = np.zeros_like(Ms)
    for _ in range(max_iter):
        a = _normalise(np.einsum("fij,fj->fi", Ms, b))
        z = _apply_q(blocks, slices, a, w, w, adjoint=True)
        w = _normalise(np.einsum("fji,fj->fi", Ms.conj(), z))
        b = _normalise(_apply_q(blocks, slices, a, w, a, adjoint=False))
        Q = _q_matrix(blocks, slices, a, w)
        rho = np.max(np.abs(np.linalg.eigvals(Q @ Ms)), axis=-1)
        improved = rho > best
        gain = np.max((rho - best) / np.maximum(rho, _TINY))
        best = np.where(improved, rho, best)
        Q_best[improved] = Q[improved]
        if gain <= tol:
            break
    per_start = best.reshape(len(starts), nf)
    pick = np.argmax(per_start, axis=0)
    bound = per_start[pick, np.arange(nf)]
    Q_out = Q_best.reshape(len(starts), nf, n, n)[pick, np.arange(nf)]
    return (bound[0], Q_out[0]) if single else (bound, Q_out)


def _normalise(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _TINY)


def _scalar_phase(a: np.ndarray, w: np.ndarray) -> np.ndarray:
    ip = np.einsum("fi,fi->f", a.conj(), w)
    return np.where(np.abs(ip) > _TINY, ip / np.maximum(np.abs(ip), _TINY), 1.0)


def _apply_q(
    blocks: list[Block], slices: list[slice], a: np.ndarray, w: np.ndarray, v: np.ndarray, adjoint: bool
) -> np.ndarray:
    """Q(a, w) v, or Q(a, w)ᴴ v, without forming Q."""
    out = np.empty_like(v)
    for blk, s in zip(blocks, slices):
        ak, wk, vk = a[:, s], w[:, s], v[:, s]
        if blk.kind == "full":
            na = np.linalg.norm(ak, axis=-1, keepdims=True)
            nw = np.linalg.norm(wk, axis=-1, keepdims=True)
            denom = np.maximum(na * nw, _TINY)
            if adjoint:  # a_k w_kᴴ v_k / (‖a‖‖w‖)
                out[:, s] = ak * np.einsum("fi,fi->f", wk.conj(), vk)[:, None] / denom
            else:  # w_k a_kᴴ v_k / (‖a‖‖w‖)
                out[:, s] = wk * np.einsum("fi,fi->f", ak.conj(), vk)[:, None] / denom
        else:
            q = _scalar_phase(ak, wk)
            out[:, s] = (q.conj() if adjoint else q)[:, None] * vk
    return out


def _q_matrix(blocks: list[Block], slices: list[slice], a: np.ndarray, w: np.ndarray) -> np.ndarray:
    Q = np.zeros((a.shape[0], a.shape[1], a.shape[1]), dtype=complex)
    for blk, s in zip(blocks, slices):
        ak, wk = a[:, s], w[:, s]
        if blk.kind == "full":
            denom = np.maximum(np.linalg.norm(ak, axis=-1) * np.linalg.norm(wk, axis=-1), _TINY)
            Q[:, s, s] = wk[:, :, None] * ak.conj()[:, None, :] / denom[:, None, None]
        else:
            Q[:, s, s] = _scalar_phase(ak, wk)[:, None, None] * np.eye(blk.size)
    return Q


# ---------------------------------------------------------------- sweep


@dataclass(frozen=True)
class MuSweep:
    """μ bounds over a frequency grid.

    Attributes
    ----------
    upper, lower : ndarray, shape (n_freq,)
        Upper and lower bounds on μ at each grid point.
    omega : ndarray, shape (n_freq,)
        The grid (rad/s), or the indices 0..n_freq-1 if none was given.
    peak_index : int
        Grid index of the largest upper bound.
    """

    upper: np.ndarray
    lower: np.ndarray
    omega: np.ndarray
    peak_index: int

    @property
    def peak_upper(self) -> float:
        """Largest upper bound on the grid (bounds sup_ω μ from above on the grid)."""
        return float(self.upper[self.peak_index])

    @property
    def peak_lower(self) -> float:
        """Largest lower bound on the grid: a valid lower bound on sup_ω μ."""
        return float(np.max(self.lower))

    @property
    def omega_peak(self) -> float:
        """Frequency of the largest upper bound."""
        return float(self.omega[self.peak_index])


def mu_sweep(
    M_of_freq: np.ndarray,
    structure: Structure,
    omega: np.ndarray | None = None,
    upper: Literal["lmi", "balanced"] = "lmi",
) -> MuSweep:
    """Upper and lower μ bounds of a frequency response, and the peak.

    Parameters
    ----------
    M_of_freq : ndarray, shape (n_freq, n, n)
        M(jω) on the grid.
    structure : sequence of int or Block
        Block structure; sizes must add up to n.
    omega : ndarray, shape (n_freq,), optional
        The grid, for reporting the peak frequency.
    upper : {"lmi", "balanced"}
        ``"lmi"``: :func:`mu_upper_lmi` per frequency (the D-scaling optimum; 50-200
        ms per point for n ≤ 8). ``"balanced"``: :func:`mu_upper_balanced`,
        vectorised (fast, possibly conservative).

    Returns
    -------
    MuSweep
    """
    Mb = np.asarray(M_of_freq, dtype=complex)
    if Mb.ndim != 3:
        raise ValueError(f"M_of_freq must be (n_freq, n, n), got shape {Mb.shape}")
    grid = np.arange(Mb.shape[0], dtype=float) if omega is None else np.asarray(omega, dtype=float)
    if grid.shape != (Mb.shape[0],):
        raise ValueError(f"omega has shape {grid.shape}, expected ({Mb.shape[0]},)")
    lower = np.asarray(mu_lower_power(Mb, structure)[0])
    if upper == "lmi":
        ub = np.array([mu_upper_lmi(Mk, structure)[0] for Mk in Mb])
    elif upper == "balanced":
        ub = np.asarray(mu_upper_balanced(Mb, structure)[0])
    else:
        raise ValueError(f"unknown upper-bound method {upper!r}")
    return MuSweep(upper=ub, lower=lower, omega=grid, peak_index=int(np.argmax(ub)))
