"""Training surrogates of one output: every kind fitted over repeated splits, compared, the best kept.

The book compares its data-driven models (Sec. 5.2–5.3: ANFIS, SVR, TS fuzzy, the MLP) by their
training, validation and testing figures over shuffled splits (Table 5.2); :func:`train` does this for
any data set and any of :data:`~workbench.surrogates.io.KINDS`, the Gaussian process included. For each
kind it

1. runs :func:`~workbench.surrogates.validation.cross_validate` over ``repeats`` shuffled train /
   validation / test splits, each fit choosing its kind's hyper-parameters on the validation rows
   (below), and records the per-repeat :class:`~workbench.surrogates.metrics.Scores` and the wall time;
2. on one more split of the same seed (the *final* split, drawn after the ``repeats``), chooses the
   hyper-parameters on its validation rows as in 1., refits the model with them on its training and
   validation rows together, and scores the refitted model on its test rows, which no fit saw.

The best kind has the lowest mean validation RMSE (Eq. 5.8) over the repeats, the first in ``kinds``
on a tie. Per kind (defaults in the options classes; all five kinds on 300 points in 3 inputs train in
25–29 s on one core, four fifths of it in the SVR's dual QPs and the GP's likelihood searches, slow on
noiseless data, whose noise level runs to its lower bound):

``mlp``
    :func:`~workbench.surrogates.mlp.search_topology` over a small grid of one and two hidden layers
    (the book's search over ``N1`` and ``(N1, N2)``, Fig. 5.12) with early stopping on the validation
    rows; the refit trains the chosen topology on all its rows to Levenberg–Marquardt's own stopping
    tests or its ``epochs`` (:class:`MLPOptions`).
``svr``
    RBF ε-SVR (:func:`~workbench.surrogates.svr.fit_svr`) with ``C``, ``ε`` and ``γ`` chosen from small
    grids, ``C`` and ``ε`` in multiples of the training outputs' standard deviation and ``γ`` of
    scikit-learn's ``"scale"`` rule: from the first value of each, ``C`` is swept over its grid at the
    current ``ε`` and ``γ`` and the value of lowest validation RMSE kept (the first in grid order on a
    tie), then ``ε``, then ``γ`` — one axis at a time, so ``1 + Σ (m_k - 1)`` fits instead of ``Π m_k``
    (4 instead of 8 for the default 2 × 2 × 2, half of the training time of all five kinds), at the risk
    of missing a better combination that no single sweep reaches. The refit keeps the chosen ``C``,
    ``ε`` and ``γ`` (:class:`SVROptions`).
``anfis``
    Grid ANFIS with 2 MFs per input (:func:`~workbench.surrogates.anfis.fit_anfis`), the epoch kept by
    the validation RMSE; the refit keeps the epoch of lowest training RMSE (:class:`ANFISOptions`).
``ts_fuzzy``
    A 3-rule TS model tuned by differential evolution (:func:`~workbench.surrogates.ts_fuzzy.fit_ts_fuzzy`)
    on the training rows (:class:`TSFuzzyOptions`).
``gp``
    A Gaussian process (:func:`~workbench.surrogates.gp.fit_gp`), its marginal likelihood searched from
    the default start and one seeded restart (:class:`GPOptions`).

The seeded fits (MLP starts, DE, GP restarts) use ``seed`` in every repeat, and the splits are drawn
from ``seed``: the same call gives the same result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from workbench.surrogates.anfis import ANFIS, fit_anfis
from workbench.surrogates.base import Scaling, Surrogate, check_inputs, check_outputs
from workbench.surrogates.gp import GaussianProcess, fit_gp
from workbench.surrogates.io import KINDS, Assessment, Kind, TrainedSurrogate
from workbench.surrogates.metrics import scores
from workbench.surrogates.mlp import ACTIVATIONS, MLP, Activation, LMSettings, fit_mlp, search_topology
from workbench.surrogates.svr import SVR, fit_svr, scale_gamma
from workbench.surrogates.ts_fuzzy import TSFuzzy, fit_ts_fuzzy
from workbench.surrogates.validation import Split, Validation, cross_validate, splits

__all__ = ["ANFISOptions", "GPOptions", "KindResult", "MLPOptions", "Options", "SVROptions", "TSFuzzyOptions",
           "Training", "train"]


def _positive_int(value: Any, name: str, minimum: int = 1) -> None:
    number = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not number or int(value) != value or value < minimum:
        raise ValueError(f"{name} = {value!r}: allowed an integer ≥ {minimum}")


def _grid(values: Sequence[float], name: str) -> None:
    numbers = isinstance(values, tuple) and all(isinstance(v, int | float) and not isinstance(v, bool)
                                                for v in values)
    if not numbers or not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise ValueError(f"{name} = {values!r}: allowed a non-empty tuple of finite numbers > 0")


@dataclass(frozen=True)
class MLPOptions:
    """The MLP's topology grid (:func:`~workbench.surrogates.mlp.search_topology`), random starts per
    topology, Levenberg–Marquardt's most epochs, and the hidden activation."""

    candidates: tuple[tuple[int, ...], ...] = ((4,), (8,), (4, 4))
    inits: int = 2
    epochs: int = 200
    activation: Activation = "tanh"

    def __post_init__(self) -> None:
        if not self.candidates or not all(len(c) >= 1 and all(int(k) == k and k >= 1 for k in c)
                                          for c in self.candidates):
            raise ValueError(f"candidates = {self.candidates!r}: allowed a non-empty tuple of hidden-layer "
                             f"sizes, e.g. ((4,), (8, 4))")
        _positive_int(self.inits, "inits")
        _positive_int(self.epochs, "epochs")
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"activation {self.activation!r}: allowed one of {', '.join(ACTIVATIONS)}")


@dataclass(frozen=True)
class SVROptions:
    """The SVR's grids, swept one axis at a time in this order (module docstring): ``C`` and ``ε`` in
    multiples of the training outputs' standard deviation, ``γ`` in multiples of scikit-learn's
    ``"scale"`` value (:func:`~workbench.surrogates.svr.scale_gamma`)."""

    C: tuple[float, ...] = (10.0, 100.0)
    epsilon: tuple[float, ...] = (0.01, 0.1)
    gamma: tuple[float, ...] = (0.5, 1.0)

    def __post_init__(self) -> None:
        _grid(self.C, "C")
        _grid(self.epsilon, "epsilon")
        _grid(self.gamma, "gamma")


@dataclass(frozen=True)
class ANFISOptions:
    """ANFIS's MFs per input and most epochs of hybrid learning."""

    mfs_per_input: int = 2
    epochs: int = 100

    def __post_init__(self) -> None:
        _positive_int(self.mfs_per_input, "mfs_per_input")
        _positive_int(self.epochs, "epochs", 0)


@dataclass(frozen=True)
class TSFuzzyOptions:
    """The TS model's rules, and differential evolution's generations and population per parameter."""

    rules: int = 3
    maxiter: int = 50
    popsize: int = 5

    def __post_init__(self) -> None:
        _positive_int(self.rules, "rules")
        _positive_int(self.maxiter, "maxiter")
        _positive_int(self.popsize, "popsize")


@dataclass(frozen=True)
class GPOptions:
    """Restarts of the Gaussian process's hyper-parameter search beyond the first."""

    restarts: int = 1

    def __post_init__(self) -> None:
        _positive_int(self.restarts, "restarts", 0)


Options = MLPOptions | SVROptions | ANFISOptions | TSFuzzyOptions | GPOptions


# ------------------------------------------------------------------------------------ the five kinds
def _select_mlp(X: np.ndarray, y: np.ndarray, Xv: np.ndarray, yv: np.ndarray, o: MLPOptions, seed: int
                ) -> MLP:
    return search_topology(X, y, Xv, yv, o.candidates, seed, o.activation, o.inits,
                           LMSettings(epochs=o.epochs))[0]


def _refit_mlp(m: MLP, X: np.ndarray, y: np.ndarray, o: MLPOptions, seed: int) -> MLP:
    return fit_mlp(X, y, m.layout.sizes[1:-1], seed=seed, activation=o.activation, inits=o.inits,
                   settings=LMSettings(epochs=o.epochs))


def _select_svr(X: np.ndarray, y: np.ndarray, Xv: np.ndarray, yv: np.ndarray, o: SVROptions, seed: int
                ) -> SVR:
    sd, gamma = float(np.std(y)), scale_gamma(Scaling.of(X).forward(X))
    fitted: dict[tuple[float, float, float], tuple[float, SVR]] = {}

    def rmse(point: tuple[float, float, float]) -> float:
        if point not in fitted:
            C, epsilon, g = point
            model = fit_svr(X, y, C=C * sd, epsilon=epsilon * sd, kernel="rbf", gamma=g * gamma)
            fitted[point] = (scores(yv, model.predict(Xv)).rmse, model)
        return fitted[point][0]

    best = (o.C[0], o.epsilon[0], o.gamma[0])
    for axis, values in enumerate((o.C, o.epsilon, o.gamma)):
        best = min((best[:axis] + (v,) + best[axis + 1:] for v in values), key=rmse)
    return fitted[best][1]


def _refit_svr(m: SVR, X: np.ndarray, y: np.ndarray, o: SVROptions, seed: int) -> SVR:
    return fit_svr(X, y, C=m.C, epsilon=m.epsilon, kernel="rbf", gamma=m.kernel.gamma)


def _select_anfis(X: np.ndarray, y: np.ndarray, Xv: np.ndarray, yv: np.ndarray, o: ANFISOptions, seed: int
                  ) -> ANFIS:
    return fit_anfis(X, y, o.mfs_per_input, o.epochs, X_val=Xv, y_val=yv)


def _refit_anfis(m: ANFIS, X: np.ndarray, y: np.ndarray, o: ANFISOptions, seed: int) -> ANFIS:
    return fit_anfis(X, y, m.mfs, o.epochs)


def _ts_fuzzy(X: np.ndarray, y: np.ndarray, o: TSFuzzyOptions, seed: int) -> TSFuzzy:
    return fit_ts_fuzzy(X, y, o.rules, seed=seed, maxiter=o.maxiter, popsize=o.popsize)


def _gp(X: np.ndarray, y: np.ndarray, o: GPOptions, seed: int) -> GaussianProcess:
    return fit_gp(X, y, seed=seed, restarts=o.restarts)


@dataclass(frozen=True)
class _Method:
    """One kind: its options class; a fit that chooses hyper-parameters on validation rows,
    ``select(X, y, X_val, y_val, options, seed)``; and one that refits a selected model's
    hyper-parameters on other rows, ``refit(model, X, y, options, seed)``."""

    options: type
    select: Callable[..., Surrogate]
    refit: Callable[..., Surrogate]


_METHODS: dict[str, _Method] = {
    "mlp": _Method(MLPOptions, _select_mlp, _refit_mlp),
    "svr": _Method(SVROptions, _select_svr, _refit_svr),
    "anfis": _Method(ANFISOptions, _select_anfis, _refit_anfis),
    # DE and the marginal likelihood fit the training rows only: no hyper-parameter is chosen on validation
    "ts_fuzzy": _Method(TSFuzzyOptions, lambda X, y, Xv, yv, o, seed: _ts_fuzzy(X, y, o, seed),
                        lambda m, X, y, o, seed: _ts_fuzzy(X, y, o, seed)),
    "gp": _Method(GPOptions, lambda X, y, Xv, yv, o, seed: _gp(X, y, o, seed),
                  lambda m, X, y, o, seed: _gp(X, y, o, seed)),
}


# ------------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class KindResult:
    """What :func:`train` found for one kind."""

    kind: Kind
    validation: Validation   #: per-repeat scores on the training, validation and test rows, and their spreads
    model: Surrogate         #: the final model, refitted on the final split's training and validation rows
    final: Assessment        #: final split: validation scores of the selection, test scores of ``model``
    wall_time: float         #: seconds for the cross-validation and the final fit

    @property
    def mean_val_rmse(self) -> float:
        """Mean validation RMSE over the repeats, the figure the best kind is chosen by."""
        return self.validation.val_spread.rmse.mean


@dataclass(frozen=True)
class Training:
    """The result of :func:`train`: each kind's :class:`KindResult`, in the order trained."""

    output: str
    inputs: tuple[str, ...]
    results: tuple[KindResult, ...]
    final_split: Split       #: the split the final models were refitted and tested on
    seed: int

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(r.kind for r in self.results)

    @property
    def best(self) -> str:
        """The kind of lowest mean validation RMSE (the first trained on a tie)."""
        return min(self.results, key=lambda r: r.mean_val_rmse).kind

    def result(self, kind: str) -> KindResult:
        """The result of ``kind``; ``ValueError`` when it was not trained."""
        for r in self.results:
            if r.kind == kind:
                return r
        raise ValueError(f"kind {kind!r} was not trained: allowed {', '.join(self.kinds)}")

    def trained(self, kind: str | None = None) -> TrainedSurrogate:
        """The final model of ``kind`` (default: :attr:`best`) as a
        :class:`~workbench.surrogates.io.TrainedSurrogate`, with its final-split scores."""
        r = self.result(self.best if kind is None else kind)
        return TrainedSurrogate(output=self.output, inputs=self.inputs, model=r.model, scores=r.final,
                                kind=r.kind)


def train(X: Any, y: Any, inputs: Sequence[str], output: str, kinds: Sequence[str] = KINDS, repeats: int = 5,
          fractions: tuple[float, float, float] = (0.7, 0.15, 0.15), seed: int = 0,
          options: Mapping[str, Options] | None = None) -> Training:
    """Cross-validate, compare and refit surrogates of ``output`` over ``inputs`` (module docstring).

    Parameters
    ----------
    X, y
        Finite data, shapes ``(n, d)`` (columns in the order of ``inputs``) and ``(n,)``.
    inputs, output
        The names of the ``d`` columns (distinct) and of the modelled output.
    kinds
        Distinct kinds to train, from :data:`~workbench.surrogates.io.KINDS`.
    repeats, fractions, seed
        Splits of :func:`~workbench.surrogates.validation.splits`: ``repeats ≥ 2`` for the
        cross-validation, one more for the final models.
    options
        Kind to its options (:class:`MLPOptions`, :class:`SVROptions`, :class:`ANFISOptions`,
        :class:`TSFuzzyOptions`, :class:`GPOptions`) for the kinds not to train with the defaults.

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed: bad data, names, kinds, options or splits
        (too few points for the fractions), or a fit's own refusal (e.g. fewer training rows than an
        ANFIS grid's consequents).
    """
    X = check_inputs(X, "X")
    n, d = X.shape
    y = check_outputs(y, "y", n)
    inputs = tuple(inputs)
    if len(inputs) != d or len(set(inputs)) != d or not all(isinstance(s, str) and s for s in inputs):
        raise ValueError(f"inputs {inputs!r}: allowed {d} distinct names, one per column of X")
    if not isinstance(output, str) or not output:
        raise ValueError(f"output {output!r}: allowed a non-empty name")
    kinds = tuple(kinds)
    unknown = [k for k in kinds if k not in _METHODS]
    if not kinds or unknown or len(set(kinds)) != len(kinds):
        raise ValueError(f"kinds {list(kinds)!r}: allowed one or more distinct of {', '.join(KINDS)}")
    options = dict(options or {})
    for kind, o in options.items():
        if kind not in kinds:
            raise ValueError(f"options for {kind!r}: allowed options of the kinds trained "
                             f"({', '.join(kinds)})")
        if not isinstance(o, _METHODS[kind].options):
            raise ValueError(f"options[{kind!r}] is a {type(o).__name__}: allowed a "
                             f"{_METHODS[kind].options.__name__}")
    if isinstance(repeats, bool) or int(repeats) != repeats or repeats < 2:
        raise ValueError(f"repeats = {repeats!r}: allowed an integer ≥ 2 (a spread needs two repeats)")
    final = splits(n, fractions, int(repeats) + 1, seed)[-1]
    fit_rows = np.sort(np.r_[final.train, final.val])
    results = []
    # the fits factor matrices of a few hundred rows, where BLAS threads cost more than they save (on two
    # busy cores the GP's fits took 6× longer with them)
    with threadpool_limits(1, user_api="blas"):
        for kind in kinds:
            method = _METHODS[kind]
            o = options.get(kind, method.options())
            t0 = time.perf_counter()
            validation = cross_validate(lambda A, b, Av, bv, m=method, o=o: m.select(A, b, Av, bv, o, seed),
                                        X, y, fractions, int(repeats), seed)
            chosen = method.select(X[final.train], y[final.train], X[final.val], y[final.val], o, seed)
            model = method.refit(chosen, X[fit_rows], y[fit_rows], o, seed)
            assessment = Assessment(validation=scores(y[final.val], chosen.predict(X[final.val])),
                                    test=scores(y[final.test], model.predict(X[final.test])))
            results.append(KindResult(kind=kind, validation=validation, model=model, final=assessment,
                                      wall_time=time.perf_counter() - t0))
    return Training(output=output, inputs=inputs, results=tuple(results), final_split=final, seed=int(seed))
