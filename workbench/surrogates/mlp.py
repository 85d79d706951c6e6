"""Multilayer perceptron trained by Levenberg–Marquardt, the book's neural-network model (Sec. 5.2).

Network
    ``d``–``N1``–…–``1``: hidden layers of ``tanh`` ("tansig") or logistic sigmoid ("logsig") neurons
    and one linear output neuron, as the book's networks (3-N1-1 and 3-N1-N2-1, Fig. 5.11). Inputs are
    normalised to ``[-1, 1]`` by Eq. 5.32 with the training ranges (:class:`~.base.Scaling`); so is
    the output, and predictions are mapped back.
Training
    Levenberg–Marquardt (Levenberg 1944; Marquardt 1963, *J. SIAM* 11, 431–441) on the sum of squared
    errors, as MATLAB's ``trainlm`` the book used (Hagan & Menhaj 1994, "Training feedforward networks
    with the Marquardt algorithm", *IEEE Trans. Neural Netw.* 5, 989–993): each epoch solves Eq. 5.33

        ``(JᵀJ + λ I) δ = Jᵀ E``,   ``w ← w + δ``,

    with ``J = ∂ŷ/∂w`` the Jacobian of the network outputs (so of the residuals ``ŷ - y``) over all
    weights, computed analytically by back-propagating the sensitivities of all samples at once, and
    ``E = y - ŷ``. A step that lowers the SSE is accepted and ``λ`` divided by 10; otherwise ``λ`` is
    multiplied by 10 and the step solved again. Training stops after ``epochs`` accepted steps, when
    the MSE gradient ``‖2 JᵀE / n‖`` falls below ``min_grad``, when ``λ`` exceeds ``lambda_max`` (no
    step lowers the SSE), or, with validation data, when the validation MSE has not improved for
    ``patience`` epochs (early stopping; the weights of the best validation epoch are kept). The
    defaults are ``trainlm``'s (μ = 1e-3, ×0.1 / ×10, μ_max = 1e10, min_grad = 1e-7, max_fail = 6) and
    the book's 1000 epochs.
Initialisation
    Several seeded random starts (the book trains each structure 100 times and keeps the best); hidden
    layers by Nguyen & Widrow (1990, "Improving the learning speed of 2-layer neural networks by
    choosing initial values of the adaptive weights", *Proc. IJCNN* 3, 21–26): each neuron's weight
    vector has length ``0.7 N^(1/n_in)`` and its bias is uniform in ``±`` that length, so the active
    regions of the neurons tile the normalised input box; the output layer is uniform in
    ``±1/sqrt(fan-in)`` with zero bias. The start with the lowest validation MSE (training MSE without
    validation data) is kept.
Topology
    :func:`search_topology` fits each candidate of one or two hidden layers and keeps the one of lowest
    validation MSE, as the book's search over ``N1`` and ``(N1, N2)`` (Fig. 5.12).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, get_args

import casadi as ca
import numpy as np
import scipy.linalg

from workbench.surrogates.base import Scaling, check_inputs, check_outputs, check_training
from workbench.surrogates.metrics import scores

__all__ = ["ACTIVATIONS", "CANDIDATES", "MLP", "STOPS", "Candidate", "LMSettings", "Layout", "Training",
           "fit_mlp", "levenberg_marquardt", "search_topology"]

Activation = Literal["tanh", "sigmoid"]
ACTIVATIONS: tuple[str, ...] = get_args(Activation)
Stop = Literal["epochs", "gradient", "damping", "validation"]
STOPS: tuple[str, ...] = get_args(Stop)
CANDIDATES: tuple[tuple[int, ...], ...] = ((1,), (2,), (4,), (8,), (12,), (4, 4), (8, 4), (8, 8))
"""The default topology grid of :func:`search_topology`: one and two hidden layers."""


def _logistic(a: Any) -> Any:
    """``1 / (1 + e^-a)`` written as ``(1 + tanh(a/2)) / 2``: no overflow, and the same in CasADi."""
    return 0.5 * (1.0 + (ca.tanh(a / 2.0) if isinstance(a, ca.SX | ca.MX) else np.tanh(a / 2.0)))


@dataclass(frozen=True)
class Layout:
    """Layer sizes ``(d, N1, …, 1)`` and the hidden activation; the weights are one flat vector, per layer
    the ``(n_out, n_in)`` weight matrix row by row and then its ``n_out`` biases."""

    sizes: tuple[int, ...]
    activation: Activation = "tanh"

    def __post_init__(self) -> None:
        s = self.sizes
        if len(s) < 3 or any(int(k) != k or k < 1 for k in s) or s[-1] != 1:
            raise ValueError(f"layer sizes {s!r}: allowed (d, N1, ..., 1) with at least one hidden layer and "
                             f"positive integer sizes")
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"activation {self.activation!r}: allowed one of {', '.join(ACTIVATIONS)}")
        object.__setattr__(self, "sizes", tuple(int(k) for k in s))

    @property
    def n_weights(self) -> int:
        return sum((a + 1) * b for a, b in zip(self.sizes[:-1], self.sizes[1:]))

    def unpack(self, w: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """The ``(W, b)`` of each layer, views into ``w``."""
        w = np.asarray(w, dtype=float)
        if w.shape != (self.n_weights,):
            raise ValueError(f"weights of shape {w.shape}: allowed ({self.n_weights},) for {self.sizes}")
        layers, k = [], 0
        for a, b in zip(self.sizes[:-1], self.sizes[1:]):
            layers.append((w[k:k + a * b].reshape(b, a), w[k + a * b:k + a * b + b]))
            k += a * b + b
        return layers

    def _hidden(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Activation and its derivative."""
        if self.activation == "tanh":
            z = np.tanh(a)
            return z, 1.0 - z * z
        z = _logistic(a)
        return z, z * (1.0 - z)

    def outputs(self, w: np.ndarray, Z: np.ndarray) -> np.ndarray:
        """Network outputs at the normalised input rows ``Z`` (``(n, d)``), shape ``(n,)``."""
        *hidden, (W, b) = self.unpack(w)
        z = Z
        for Wl, bl in hidden:
            z = self._hidden(z @ Wl.T + bl)[0]
        return (z @ W.T + b)[:, 0]

    def jacobian(self, w: np.ndarray, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Outputs ``ŷ`` (``(n,)``) and their Jacobian ``∂ŷ/∂w`` (``(n, n_weights)``) by back-propagation.

        With ``a_l = z_{l-1} W_lᵀ + b_l`` and sensitivities ``s_l = ∂ŷ/∂a_l`` (row per sample),
        ``s_L = 1``, ``s_{l-1} = (s_l W_l) ⊙ φ'(a_{l-1})``, ``∂ŷ/∂W_l[j, k] = s_l[j] z_{l-1}[k]`` and
        ``∂ŷ/∂b_l = s_l`` (the Marquardt sensitivities of Hagan & Menhaj 1994, for one output)."""
        layers = self.unpack(w)
        zs, ds = [Z], []
        for Wl, bl in layers[:-1]:
            z, dz = self._hidden(zs[-1] @ Wl.T + bl)
            zs.append(z)
            ds.append(dz)
        W, b = layers[-1]
        y = (zs[-1] @ W.T + b)[:, 0]
        n = Z.shape[0]
        s = np.ones((n, 1))
        blocks: list[np.ndarray] = []
        for level in range(len(layers) - 1, -1, -1):
            blocks[:0] = [(s[:, :, None] * zs[level][:, None, :]).reshape(n, -1), s]
            if level:
                s = (s @ layers[level][0]) * ds[level - 1]
        return y, np.hstack(blocks)

    def initial(self, rng: np.random.Generator) -> np.ndarray:
        """Random starting weights: Nguyen–Widrow hidden layers, ``U(±1/sqrt(fan-in))`` output layer.

        A logistic neuron ``σ(2a) = (1 + tanh a)/2`` gets twice the ``tanh`` weights, so that both have
        the same active region."""
        gain = 1.0 if self.activation == "tanh" else 2.0
        parts = []
        for a, h in zip(self.sizes[:-2], self.sizes[1:-1]):
            beta = 0.7 * h ** (1.0 / a)
            W = rng.uniform(-0.5, 0.5, (h, a))
            W *= beta / np.linalg.norm(W, axis=1, keepdims=True)
            parts += [gain * W.ravel(), gain * rng.uniform(-beta, beta, h)]
        fan_in = self.sizes[-2]
        parts += [rng.uniform(-1.0, 1.0, fan_in) / np.sqrt(fan_in), np.zeros(1)]
        return np.concatenate(parts)

    def expression(self, w: np.ndarray, z: Sequence[Any]) -> Any:
        """The network output as a CasADi expression of the ``d`` normalised input scalars ``z``."""
        *hidden, (W, b) = self.unpack(w)
        v = ca.vertcat(*z)
        for Wl, bl in hidden:
            a = ca.mtimes(ca.DM(Wl), v) + ca.DM(bl)
            v = ca.tanh(a) if self.activation == "tanh" else _logistic(a)
        return ca.mtimes(ca.DM(W), v) + float(b[0])


@dataclass(frozen=True)
class LMSettings:
    """Levenberg–Marquardt options (MATLAB ``trainlm``'s defaults, the book's 1000 epochs)."""

    epochs: int = 1000          #: most accepted steps
    patience: int = 6           #: epochs without a better validation MSE before stopping (max_fail)
    min_grad: float = 1e-7      #: stop when ``‖2 JᵀE / n‖₂`` (MSE gradient, normalised units) is below
    lambda_0: float = 1e-3      #: initial damping λ
    lambda_max: float = 1e10    #: stop when λ exceeds this (no step lowers the SSE)
    lambda_min: float = 1e-15   #: λ is not divided below this (keeps ``JᵀJ + λI`` factorable)

    def __post_init__(self) -> None:
        if int(self.epochs) != self.epochs or self.epochs < 1:
            raise ValueError(f"epochs = {self.epochs!r}: allowed an integer ≥ 1")
        if int(self.patience) != self.patience or self.patience < 1:
            raise ValueError(f"patience = {self.patience!r}: allowed an integer ≥ 1")
        if not (self.min_grad >= 0 and 0 < self.lambda_min <= self.lambda_0 <= self.lambda_max < np.inf):
            raise ValueError(f"min_grad = {self.min_grad!r}, lambda_min, lambda_0, lambda_max = "
                             f"{self.lambda_min!r}, {self.lambda_0!r}, {self.lambda_max!r}: allowed "
                             f"min_grad ≥ 0 and 0 < lambda_min ≤ lambda_0 ≤ lambda_max < inf")


@dataclass(frozen=True)
class Training:
    """What :func:`levenberg_marquardt` did (normalised units throughout)."""

    weights: np.ndarray            #: the weights returned: of the best validation epoch, else the last
    sse: np.ndarray                #: training SSE at the start and after each accepted step
    val_mse: np.ndarray | None     #: validation MSE at the same points, when there was validation data
    best: int                      #: index into ``sse`` of the returned weights
    stop: Stop                     #: why training stopped (:data:`STOPS`)


def levenberg_marquardt(layout: Layout, w0: np.ndarray, Z: np.ndarray, t: np.ndarray,
                        Z_val: np.ndarray | None = None, t_val: np.ndarray | None = None,
                        settings: LMSettings = LMSettings()) -> Training:
    """Train ``layout`` from ``w0`` on normalised inputs ``Z`` (``(n, d)``) and targets ``t`` (``(n,)``)
    by Levenberg–Marquardt, Eq. 5.33, with early stopping on ``(Z_val, t_val)`` when given."""
    w = np.array(w0, dtype=float)
    Z = check_inputs(Z, "Z", layout.sizes[0])
    t = check_outputs(t, "t", Z.shape[0])
    validating = Z_val is not None and t_val is not None
    if validating:
        Z_val = check_inputs(Z_val, "Z_val", layout.sizes[0])
        t_val = check_outputs(t_val, "t_val", Z_val.shape[0])
    elif (Z_val is None) != (t_val is None):
        raise ValueError("Z_val and t_val: allowed both (validation data) or neither")
    y, J = layout.jacobian(w, Z)
    E = t - y
    sse = float(E @ E)
    eye = np.eye(w.size)
    lam = settings.lambda_0
    history = [sse]

    def val_mse(v: np.ndarray) -> float:
        r = t_val - layout.outputs(v, Z_val)
        return float(r @ r) / r.size

    val_history = [val_mse(w)] if validating else []
    best, w_best, fails = 0, w.copy(), 0
    stop: Stop = "epochs"
    for _ in range(settings.epochs):
        g = J.T @ E
        if 2.0 * np.linalg.norm(g) / t.size <= settings.min_grad:
            stop = "gradient"
            break
        H = J.T @ J
        while lam <= settings.lambda_max:
            try:
                delta = scipy.linalg.cho_solve(scipy.linalg.cho_factor(H + lam * eye), g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            E_new = t - layout.outputs(w + delta, Z)
            sse_new = float(E_new @ E_new)
            if sse_new < sse:  # NaN compares False: an overflowing step is rejected
                break
            lam *= 10.0
        else:
            stop = "damping"
            break
        w = w + delta
        lam = max(lam / 10.0, settings.lambda_min)
        y, J = layout.jacobian(w, Z)
        E, sse = t - y, sse_new
        history.append(sse)
        if validating:
            val_history.append(val_mse(w))
            if val_history[-1] < val_history[best]:
                best, w_best, fails = len(history) - 1, w.copy(), 0
            else:
                fails += 1
                if fails >= settings.patience:
                    stop = "validation"
                    break
    if not validating:
        best, w_best = len(history) - 1, w
    return Training(weights=w_best, sse=np.array(history),
                    val_mse=np.array(val_history) if validating else None, best=best, stop=stop)


@dataclass(frozen=True)
class MLP:
    """A fitted multilayer perceptron (:func:`fit_mlp`); satisfies :class:`~.base.Surrogate`."""

    layout: Layout
    x_scaling: Scaling   #: Eq. 5.32 ranges of the training inputs
    y_scaling: Scaling   #: Eq. 5.32 range of the training outputs (one column)
    training: Training   #: the training run of the start that was kept

    differentiable = True

    @property
    def name(self) -> str:
        return "mlp " + "-".join(str(k) for k in self.layout.sizes)

    @property
    def weights(self) -> np.ndarray:
        return self.training.weights

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Predictions at the raw input rows of ``X`` (``(n, d)``), shape ``(n,)``."""
        X = check_inputs(X, "X", self.layout.sizes[0])
        out = self.layout.outputs(self.weights, self.x_scaling.forward(X))
        return self.y_scaling.backward(out[:, None])[:, 0]

    def expression(self, x: list[Any]) -> Any:
        """The same network as a CasADi expression of the ``d`` raw input scalars ``x``."""
        d = self.layout.sizes[0]
        if len(x) != d:
            raise ValueError(f"{len(x)} input scalars: allowed {d}, one per input of {self.name}")
        out = self.layout.expression(self.weights, self.x_scaling.forward_symbolic(list(x)))
        low, high = self.y_scaling.backward(np.array([[-1.0], [1.0]]))[:, 0]
        return low + (out + 1.0) * (0.5 * (high - low))


@dataclass(frozen=True)
class Candidate:
    """One topology tried by :func:`search_topology`; MSEs in raw output units (Eq. 5.31)."""

    hidden: tuple[int, ...]
    n_weights: int
    train_mse: float
    val_mse: float


def fit_mlp(X: Any, y: Any, hidden: Sequence[int] = (8,), X_val: Any = None, y_val: Any = None,
            seed: int = 0, activation: Activation = "tanh", inits: int = 5,
            settings: LMSettings = LMSettings()) -> MLP:
    """Fit a ``d``-``hidden``-1 perceptron by Levenberg–Marquardt from ``inits`` seeded random starts.

    Parameters
    ----------
    X, y
        Training data: finite raw inputs ``(n, d)`` and outputs ``(n,)``, ``n ≥ 2``.
    hidden
        Neurons per hidden layer, e.g. ``(8,)`` for d-8-1 or ``(8, 4)`` for d-8-4-1.
    X_val, y_val
        Validation data (both or neither): early stopping and the choice among the starts. Without
        it, training runs to a stopping test and the start of lowest training SSE is kept.
    seed
        Seed of the random starts (``numpy.random.default_rng``), ≥ 0.
    activation
        Hidden neurons' transfer function, ``"tanh"`` or ``"sigmoid"``.
    inits
        Number of random starts, ≥ 1.
    settings
        Levenberg–Marquardt options.

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    """
    X, y = check_training(X, y, min_points=2)
    n, d = X.shape
    if (X_val is None) != (y_val is None):
        raise ValueError("X_val and y_val: allowed both (validation data) or neither")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed = {seed!r}: allowed an integer ≥ 0")
    if int(inits) != inits or inits < 1:
        raise ValueError(f"inits = {inits!r}: allowed an integer ≥ 1")
    layout = Layout((d, *hidden, 1), activation)
    x_scaling, y_scaling = Scaling.of(X), Scaling.of(y[:, None])
    Z, t = x_scaling.forward(X), y_scaling.forward(y[:, None])[:, 0]
    Z_val = t_val = None
    if X_val is not None:
        X_val = check_inputs(X_val, "X_val", d)
        Z_val = x_scaling.forward(X_val)
        t_val = y_scaling.forward(check_outputs(y_val, "y_val", X_val.shape[0])[:, None])[:, 0]
    rng = np.random.default_rng(int(seed))
    kept, kept_mse = None, np.inf
    for _ in range(int(inits)):
        run = levenberg_marquardt(layout, layout.initial(rng), Z, t, Z_val, t_val, settings)
        mse = run.sse[run.best] / n if run.val_mse is None else run.val_mse[run.best]
        if kept is None or mse < kept_mse:
            kept, kept_mse = run, mse
    return MLP(layout=layout, x_scaling=x_scaling, y_scaling=y_scaling, training=kept)


def search_topology(X: Any, y: Any, X_val: Any, y_val: Any,
                    candidates: Sequence[Sequence[int]] = CANDIDATES, seed: int = 0,
                    activation: Activation = "tanh", inits: int = 5,
                    settings: LMSettings = LMSettings()) -> tuple[MLP, tuple[Candidate, ...]]:
    """Fit every candidate topology (:func:`fit_mlp`, each from the same ``seed``) and keep the one of
    lowest validation MSE (the first such in ``candidates`` on a tie).

    Returns
    -------
    (MLP, tuple of Candidate)
        The network kept, and each candidate's size and training / validation MSE in raw units, in
        the order of ``candidates``.
    """
    if len(candidates) == 0:
        raise ValueError("no candidate topologies: allowed a non-empty sequence of hidden-layer sizes")
    X_val = check_inputs(X_val, "X_val")
    y_val = check_outputs(y_val, "y_val", X_val.shape[0])
    table, kept = [], None
    for hidden in candidates:
        model = fit_mlp(X, y, hidden, X_val, y_val, seed, activation, inits, settings)
        row = Candidate(hidden=tuple(int(k) for k in hidden), n_weights=model.layout.n_weights,
                        train_mse=scores(y, model.predict(X)).mse,
                        val_mse=scores(y_val, model.predict(X_val)).mse)
        if kept is None or row.val_mse < min(r.val_mse for r in table):
            kept = model
        table.append(row)
    return kept, tuple(table)
