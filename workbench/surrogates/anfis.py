"""First-order Sugeno ANFIS with Jang's hybrid learning, the book's neuro-fuzzy model (Sec. 5.2.2).

Network (Jang 1993, "ANFIS: adaptive-network-based fuzzy inference system", *IEEE Trans. SMC* 23,
665–685; book Eqs. 5.3–5.7), over the inputs normalised to ``[-1, 1]`` by Eq. 5.32 with the training
ranges (:class:`~.base.Scaling`):

1. membership grades (Eq. 5.3): Gaussian MFs ``μ(x_j) = exp(-½ ((x_j - c)/σ)²)``;
2. firing strengths (Eq. 5.4): rule ``r`` multiplies the grades of its MFs, ``w_r = Π_j μ_rj(x_j)``;
3. normalisation (Eq. 5.5): ``w̄_r = w_r / Σ_s w_s``, computed as a softmax of ``log w_r`` (no
   underflow far from the data);
4. consequents (Eq. 5.6): ``w̄_r f_r`` with the plane ``f_r = p_rᵀ x + r_r``;
5. output (Eq. 5.7): ``f = Σ_r w̄_r f_r``.

The book lists several MF shapes (gaussmf, gbellmf, trapmf, …); Jang used the generalised bell. Gaussian
MFs are used here: two parameters each, and smooth everywhere, so the CasADi expression and its
derivatives exist at every point (the bell's ``|u|^{2b}`` has no derivative in ``b`` at its centre).

Partition
    A grid: input ``j`` has ``m_j`` MFs and there is one rule per combination, ``R = Π_j m_j`` rules
    (at most :data:`MAX_RULES`). The MFs start evenly spaced over ``[-1, 1]`` with neighbours crossing
    at grade ½ (``σ = Δ / (2 sqrt(2 ln 2))`` for centre spacing ``Δ``), as MATLAB's ``genfis1``; a
    single MF sits at 0 with ``σ = 1``.
Hybrid learning (Jang 1993, Sec. IV)
    Each epoch, with the premise parameters ``(c, σ)`` fixed, the consequents are the least-squares
    solution of the layer-4 regressors ``Φ = [w̄_r x, w̄_r]`` (the output is linear in them;
    :func:`least_squares`, minimum-norm when ``Φ`` is rank deficient); then, with the consequents fixed,
    the premises take one gradient-descent step on ``E = ½ mean (f - y)²`` with the analytic gradient
    (:func:`premise_gradient`, :func:`grid_gradient`) of length ``k`` (Jang's
    ``η = k / sqrt(Σ (∂E/∂α)²)``). ``k`` starts at ``step`` and is multiplied by 1.1 after four
    reductions of the training error in a row and by 0.9 after two consecutive increase–reduction pairs
    (Jang's heuristic rules, with MATLAB ``anfis``'s default rates), each rule at most once per four
    epochs. Widths are kept ≥ :data:`MIN_WIDTH`.
Stopping
    After ``epochs`` gradient steps, when the premises are stationary (:data:`STATIONARY`) or, with
    validation data, when the validation RMSE has not improved for ``patience`` epochs. The epoch of the
    lowest validation RMSE (training RMSE without validation data) is kept, with its least-squares
    consequents.

:class:`SugenoModel` (layers 1–5 for any premise layout) and :func:`least_squares` are shared with the
Takagi–Sugeno model of :mod:`workbench.surrogates.ts_fuzzy`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

from workbench.surrogates.base import Scaling, check_inputs, check_outputs, check_training

__all__ = ["ANFIS", "MAX_RULES", "MIN_WIDTH", "SugenoModel", "fit_anfis", "grid_gradient", "grid_rules",
           "least_squares", "normalised_strengths", "premise_gradient", "regressors", "sugeno_output"]

MAX_RULES = 256
"""Largest grid: ``R = Π m_j`` grows exponentially with the inputs, and each rule adds ``d + 1`` unknowns to
the least-squares step and ``n · d`` numbers to the gradient."""
MIN_WIDTH = 1e-2
"""Smallest MF width ``σ`` in normalised input units (1/200 of the input range)."""
STEP_UP, STEP_DOWN = 1.1, 0.9
STATIONARY = 1e-12
"""Training stops when ``‖∂E/∂(c, σ)‖ ≤ STATIONARY · Var(y)``: the premises are stationary to round-off (a
normalised step of length ``k`` would otherwise follow the round-off of an exact fit)."""


def normalised_strengths(Xn: np.ndarray, centres: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """Layers 1–3 (Eqs. 5.3–5.5): ``w̄_r`` at the normalised rows ``Xn`` (``(n, d)``) for rule premises
    ``centres``, ``widths`` of shape ``(..., R, d)``; shape ``(..., n, R)``."""
    u = (Xn[:, None, :] - centres[..., None, :, :]) / widths[..., None, :, :]
    z = -0.5 * np.sum(u * u, axis=-1)
    w = np.exp(z - z.max(axis=-1, keepdims=True))
    return w / w.sum(axis=-1, keepdims=True)


def regressors(wbar: np.ndarray, Xn: np.ndarray) -> np.ndarray:
    """Layer 4 (Eq. 5.6) as a design matrix: ``Φ[i, r(d+1) + j] = w̄_ir x_ij`` and ``Φ[i, r(d+1) + d] =
    w̄_ir``, so that ``f = Φ θ`` with ``θ`` the consequents ``(p_r, r_r)`` rule after rule; shape
    ``(..., n, R (d+1))`` for ``wbar`` of shape ``(..., n, R)``."""
    x1 = np.concatenate([Xn, np.ones((Xn.shape[0], 1))], axis=1)
    return (wbar[..., :, :, None] * x1[:, None, :]).reshape(*wbar.shape[:-1], -1)


def least_squares(Phi: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Minimum-norm least-squares ``θ = argmin ‖Φ θ - y‖`` for one ``(n, M)`` or a stack ``(..., n, M)`` of
    design matrices, shape ``(..., M)``: LAPACK's ``gelsy`` (a complete orthogonal factorisation by
    column-pivoted QR), with directions below ``max(n, M) · eps`` of the largest treated as null, as
    ``numpy.linalg.lstsq``'s default cut-off."""
    n, M = Phi.shape[-2:]
    cond = max(n, M) * np.finfo(float).eps
    stack = Phi.reshape(-1, n, M)
    theta = [scipy.linalg.lstsq(A, y, cond=cond, lapack_driver="gelsy", check_finite=False)[0] for A in stack]
    return np.array(theta).reshape(*Phi.shape[:-2], M)


def sugeno_output(Xn: np.ndarray, centres: np.ndarray, widths: np.ndarray, consequents: np.ndarray
                  ) -> np.ndarray:
    """Layer 5 (Eq. 5.7): ``f = Σ_r w̄_r (p_rᵀ x + r_r)`` at the normalised rows ``Xn``, for premises of
    shape ``(..., R, d)`` and consequents ``(..., R, d + 1)``; shape ``(..., n)``."""
    wbar = normalised_strengths(Xn, centres, widths)
    return np.einsum("...nk,...k->...n", regressors(wbar, Xn),
                     consequents.reshape(*consequents.shape[:-2], -1))


def premise_gradient(Xn: np.ndarray, y: np.ndarray, centres: np.ndarray, widths: np.ndarray,
                     consequents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``∂E/∂c_rj`` and ``∂E/∂σ_rj`` of ``E = ½ mean (f - y)²`` with the consequents fixed, shapes ``(R, d)``.

    With ``z_r = log w_r``, ``∂f/∂z_r = w̄_r (f_r - f)``, ``∂z_r/∂c_rj = u_rj / σ_rj`` and
    ``∂z_r/∂σ_rj = u_rj² / σ_rj`` for ``u_rj = (x_j - c_rj) / σ_rj`` (Jang 1993's backward pass)."""
    wbar = normalised_strengths(Xn, centres, widths)
    F = Xn @ consequents[:, :-1].T + consequents[:, -1]
    f = np.sum(wbar * F, axis=1)
    G = ((f - y) / len(y))[:, None] * wbar * (F - f[:, None])
    u = (Xn[:, None, :] - centres) / widths
    return np.einsum("nr,nrd->rd", G, u) / widths, np.einsum("nr,nrd->rd", G, u * u) / widths


def grid_gradient(Xn: np.ndarray, y: np.ndarray, mf_centres: np.ndarray, mf_widths: np.ndarray,
                  rule_mfs: np.ndarray, consequents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`premise_gradient` with respect to the MFs of a grid (``mf_*`` of shape ``(K,)``, rule ``r``
    using MF ``rule_mfs[r, j]`` on input ``j``): each MF collects the terms of the rules that use it."""
    gc, gs = premise_gradient(Xn, y, mf_centres[rule_mfs], mf_widths[rule_mfs], consequents)
    K = len(mf_centres)
    return (np.bincount(rule_mfs.ravel(), weights=gc.ravel(), minlength=K),
            np.bincount(rule_mfs.ravel(), weights=gs.ravel(), minlength=K))


@dataclass(frozen=True)
class SugenoModel:
    """A first-order Sugeno (Takagi–Sugeno) rule base with Gaussian MFs, Eqs. 5.3–5.7 / 5.26–5.30;
    satisfies :class:`~.base.Surrogate`. Premises and consequents are in normalised inputs."""

    name: str
    scaling: Scaling          #: Eq. 5.32 ranges of the training inputs
    centres: np.ndarray       #: ``(R, d)`` MF centre of rule ``r`` on input ``j``
    widths: np.ndarray        #: ``(R, d)`` MF width ``σ``
    consequents: np.ndarray   #: ``(R, d + 1)`` plane of rule ``r``: ``p_r1 … p_rd, r_r``

    differentiable = True

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Eq. 5.7 at the raw input rows of ``X`` (``(n, d)``), shape ``(n,)``."""
        Xn = self.scaling.forward(check_inputs(X, "X", self.centres.shape[1]))
        return sugeno_output(Xn, self.centres, self.widths, self.consequents)

    def expression(self, x: list[Any]) -> Any:
        """Eqs. 5.3–5.7 as a CasADi expression of the ``d`` raw input scalars ``x``."""
        R, d = self.centres.shape
        if len(x) != d:
            raise ValueError(f"{len(x)} input scalars: allowed {d}, one per input of {self.name}")
        xn = ca.vertcat(*self.scaling.forward_symbolic(list(x)))
        u = (ca.repmat(ca.transpose(xn), R, 1) - ca.DM(self.centres)) / ca.DM(self.widths)
        z = -0.5 * ca.sum2(u**2)
        w = ca.exp(z - ca.mmax(z))
        f = ca.mtimes(ca.DM(self.consequents[:, :-1]), xn) + ca.DM(self.consequents[:, -1])
        return ca.dot(w, f) / ca.sum1(w)


@dataclass(frozen=True)
class ANFIS(SugenoModel):
    """A grid-partition ANFIS trained by :func:`fit_anfis`. ``centres``/``widths`` are the grid's MF
    parameters per rule, ``mf_centres[rule_mfs]``/``mf_widths[rule_mfs]``."""

    mfs: tuple[int, ...]      #: MFs per input ``m_j``
    mf_centres: np.ndarray    #: ``(Σ m_j,)`` the MFs of input 0, then input 1, …
    mf_widths: np.ndarray     #: ``(Σ m_j,)``
    rule_mfs: np.ndarray      #: ``(R, d)`` index into ``mf_*`` of the MF of rule ``r`` on input ``j``
    train_rmse: np.ndarray    #: training RMSE after the least-squares step of each epoch (epoch 0: LSE only)
    val_rmse: np.ndarray      #: validation RMSE of each epoch (empty without validation data)
    step_sizes: np.ndarray    #: ``k`` used for the gradient step after each epoch
    best_epoch: int           #: the epoch kept


def grid_rules(mfs: Sequence[int]) -> np.ndarray:
    """The ``(Π m_j, d)`` rules of a grid partition as indices into the concatenated MFs of the inputs,
    the last input varying fastest."""
    offsets = np.concatenate([[0], np.cumsum(mfs)[:-1]])
    axes = np.meshgrid(*[o + np.arange(m) for o, m in zip(offsets, mfs)], indexing="ij")
    return np.stack([a.ravel() for a in axes], axis=1)


def _initial_mfs(mfs: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    centres, widths = [], []
    for m in mfs:
        if m == 1:
            centres.append(np.zeros(1))
            widths.append(np.ones(1))
        else:
            centres.append(np.linspace(-1.0, 1.0, m))
            widths.append(np.full(m, (2.0 / (m - 1)) / (2.0 * np.sqrt(2.0 * np.log(2.0)))))
    return np.concatenate(centres), np.concatenate(widths)


def _rmse(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(e * e)))


def fit_anfis(X: Any, y: Any, mfs_per_input: int | Sequence[int] = 2, epochs: int = 100,
              X_val: Any = None, y_val: Any = None, step: float = 0.01, patience: int = 10) -> ANFIS:
    """Fit a grid-partition first-order Sugeno ANFIS by Jang's hybrid learning (module docstring).

    Parameters
    ----------
    X, y
        Training data, finite, shapes ``(n, d)`` and ``(n,)``, with ``n ≥ R (d + 1)`` (the consequents).
    mfs_per_input
        MFs per input, one count for all or one per input, each ≥ 1; ``Π m_j ≤`` :data:`MAX_RULES`.
    epochs
        Gradient steps on the premises, ≥ 0 (0: least squares at the initial MFs only).
    X_val, y_val
        Validation data for stopping and for choosing the epoch kept (both or neither).
    step
        Initial step length ``k`` in normalised input units, > 0.
    patience
        Epochs without a better validation RMSE before stopping, ≥ 1.

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    """
    X, y = check_training(X, y)
    n, d = X.shape
    mfs = (mfs_per_input,) * d if isinstance(mfs_per_input, int | np.integer) else tuple(mfs_per_input)
    if len(mfs) != d or any(int(m) != m or m < 1 for m in mfs):
        raise ValueError(f"mfs_per_input = {mfs_per_input!r}: allowed an integer ≥ 1 or {d} of them, one "
                         f"per input")
    mfs = tuple(int(m) for m in mfs)
    R = int(np.prod(mfs))
    if R > MAX_RULES:
        raise ValueError(f"a {'×'.join(map(str, mfs))} grid has {R} rules: allowed ≤ {MAX_RULES}, since a "
                         f"grid grows as m^d (use fewer MFs per input, or ts_fuzzy's rules)")
    if n < R * (d + 1):
        raise ValueError(f"{n} training points: allowed n ≥ {R * (d + 1)}, the {R} rules' consequent "
                         f"parameters")
    if int(epochs) != epochs or epochs < 0:
        raise ValueError(f"epochs = {epochs!r}: allowed an integer ≥ 0")
    if int(patience) != patience or patience < 1:
        raise ValueError(f"patience = {patience!r}: allowed an integer ≥ 1")
    if not (np.isfinite(step) and step > 0):
        raise ValueError(f"step = {step!r}: allowed a finite number > 0")
    if (X_val is None) != (y_val is None):
        raise ValueError("X_val and y_val: allowed both (validation data) or neither")
    scaling = Scaling.of(X)
    Xn = scaling.forward(X)
    if X_val is not None:
        X_val = check_inputs(X_val, "X_val", d)
        y_val = check_outputs(y_val, "y_val", X_val.shape[0])
        Xv = scaling.forward(X_val)
    rule_mfs = grid_rules(mfs)
    mf_c, mf_s = _initial_mfs(mfs)
    k = float(step)
    y_var = float(np.var(y))
    train, val, steps = [], [], []
    best: tuple[float, int, np.ndarray, np.ndarray, np.ndarray] | None = None
    last_up = last_down = 0
    for epoch in range(int(epochs) + 1):
        C, S = mf_c[rule_mfs], mf_s[rule_mfs]
        Phi = regressors(normalised_strengths(Xn, C, S), Xn)
        flat = least_squares(Phi, y)
        theta = flat.reshape(R, d + 1)
        train.append(_rmse(Phi @ flat - y))
        if X_val is not None:
            val.append(_rmse(sugeno_output(Xv, C, S, theta) - y_val))
        score = val[-1] if val else train[-1]
        if best is None or score < best[0]:
            best = (score, epoch, mf_c.copy(), mf_s.copy(), theta)
        if epoch == epochs or (val and epoch - best[1] >= patience):
            break
        diffs = np.diff(train[-5:])
        if len(diffs) == 4 and epoch - last_up >= 4 and np.all(diffs < 0):
            k, last_up = k * STEP_UP, epoch
        if len(diffs) == 4 and epoch - last_down >= 4 and np.all(np.sign(diffs) == [1, -1, 1, -1]):
            k, last_down = k * STEP_DOWN, epoch
        g_c, g_s = grid_gradient(Xn, y, mf_c, mf_s, rule_mfs, theta)
        norm = float(np.sqrt(g_c @ g_c + g_s @ g_s))
        if norm <= STATIONARY * y_var:
            break
        steps.append(k)
        mf_c = mf_c - k * g_c / norm
        mf_s = np.maximum(mf_s - k * g_s / norm, MIN_WIDTH)
    _, best_epoch, mf_c, mf_s, theta = best
    return ANFIS(name=f"anfis {'x'.join(map(str, mfs))} ({R} rules)", scaling=scaling,
                 centres=mf_c[rule_mfs], widths=mf_s[rule_mfs], consequents=theta, mfs=mfs,
                 mf_centres=mf_c, mf_widths=mf_s, rule_mfs=rule_mfs, train_rmse=np.array(train),
                 val_rmse=np.array(val), step_sizes=np.array(steps), best_epoch=best_epoch)
