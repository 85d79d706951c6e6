"""Repeated shuffled train / validation / test splits, and a surrogate's scores over them with their spread.

The book fits its data-driven models (Sec. 5.2) on data "split and shuffled with different
configurations" over many training runs to avoid over-fitting, and reports training, validation and
testing figures (Table 5.2). :func:`splits` draws ``repeats`` independent random permutations of the
``n`` points and cuts each into three disjoint parts that together cover all points;
:func:`cross_validate` fits a model on each training part and scores it (:mod:`.metrics`) on all
three parts. The fit sees the validation part (for early stopping or model selection, as the
MLP's training does); the test part is only scored, so its figures estimate the error on new data.
Figures over repeats are summarised by their mean, sample standard deviation, minimum and maximum.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from workbench.surrogates.base import Surrogate, check_inputs, check_outputs
from workbench.surrogates.metrics import Scores, scores

__all__ = ["ScoreSpread", "Split", "Spread", "Validation", "cross_validate", "splits"]

Fit = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], Surrogate]
"""``fit(X_train, y_train, X_val, y_val) -> Surrogate``."""


@dataclass(frozen=True)
class Split:
    """Row indices of one split: disjoint, together ``0 … n-1``, each part sorted."""

    train: np.ndarray
    val: np.ndarray
    test: np.ndarray


@dataclass(frozen=True)
class Spread:
    """One figure over the repeats: mean, sample standard deviation (``ddof = 1``), minimum, maximum."""

    mean: float
    sd: float
    min: float
    max: float

    @classmethod
    def of(cls, values: Sequence[float]) -> Spread:
        v = np.asarray(values, dtype=float)
        return cls(mean=float(v.mean()), sd=float(v.std(ddof=1)), min=float(v.min()), max=float(v.max()))


@dataclass(frozen=True)
class ScoreSpread:
    """The :class:`Spread` of every figure of :class:`~workbench.surrogates.metrics.Scores`."""

    mse: Spread
    rmse: Spread
    mae: Spread
    r2: Spread

    @classmethod
    def of(cls, runs: Sequence[Scores]) -> ScoreSpread:
        return cls(mse=Spread.of([s.mse for s in runs]), rmse=Spread.of([s.rmse for s in runs]),
                   mae=Spread.of([s.mae for s in runs]), r2=Spread.of([s.r2 for s in runs]))


@dataclass(frozen=True)
class Validation:
    """Scores of one way of fitting over repeated splits (:func:`cross_validate`), one entry per repeat."""

    splits: tuple[Split, ...]
    names: tuple[str, ...]        #: the fitted surrogate's ``name`` in each repeat
    train: tuple[Scores, ...]
    val: tuple[Scores, ...]
    test: tuple[Scores, ...]

    @property
    def train_spread(self) -> ScoreSpread:
        return ScoreSpread.of(self.train)

    @property
    def val_spread(self) -> ScoreSpread:
        return ScoreSpread.of(self.val)

    @property
    def test_spread(self) -> ScoreSpread:
        return ScoreSpread.of(self.test)


def splits(n: int, fractions: tuple[float, float, float] = (0.7, 0.15, 0.15), repeats: int = 10,
           seed: int = 0) -> list[Split]:
    """``repeats`` random train / validation / test splits of ``n`` points.

    Parameters
    ----------
    n
        Number of points.
    fractions
        Shares of the validation and test parts (rounded to whole points, each at least 2); the
        training part takes the rest and must keep at least 2 points. Three positive numbers summing
        to 1.
    repeats
        Number of splits, ≥ 1; each is a fresh permutation of ``0 … n-1``.
    seed
        Seed of the permutations (``numpy.random.default_rng``), ≥ 0.

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    """
    f = np.asarray(fractions, dtype=float)
    if f.shape != (3,) or not np.all(np.isfinite(f)) or np.any(f <= 0) or abs(f.sum() - 1.0) > 1e-9:
        raise ValueError(f"fractions = {fractions!r}: allowed three positive shares (train, val, test) "
                         f"summing to 1")
    if int(repeats) != repeats or repeats < 1:
        raise ValueError(f"repeats = {repeats!r}: allowed an integer ≥ 1")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed = {seed!r}: allowed an integer ≥ 0")
    n = int(n)
    n_val, n_test = (max(2, round(share * n)) for share in f[1:])
    if n - n_val - n_test < 2:
        raise ValueError(f"{n} points leave {n - n_val - n_test} for training after {n_val} validation and "
                         f"{n_test} test points: allowed at least 2 in every part")
    rng = np.random.default_rng(int(seed))
    out = []
    for _ in range(int(repeats)):
        p = rng.permutation(n)
        out.append(Split(train=np.sort(p[n_val + n_test:]), val=np.sort(p[:n_val]),
                         test=np.sort(p[n_val:n_val + n_test])))
    return out


def cross_validate(fit: Fit, X: Any, y: Any, fractions: tuple[float, float, float] = (0.7, 0.15, 0.15),
                   repeats: int = 10, seed: int = 0) -> Validation:
    """Fit and score a surrogate on each of :func:`splits` ``(len(y), fractions, repeats, seed)``.

    Parameters
    ----------
    fit
        ``fit(X_train, y_train, X_val, y_val)`` returning a :class:`~workbench.surrogates.base.Surrogate`;
        it may use the validation rows (early stopping, model selection) and never sees the test rows.
    X, y
        Finite data, shapes ``(n, d)`` and ``(n,)``.
    fractions, repeats, seed
        As for :func:`splits`; ``repeats ≥ 2``, so that the figures have a spread.

    Returns
    -------
    Validation
        Per repeat, the model's name and its :class:`~workbench.surrogates.metrics.Scores` on the
        training, validation and test rows; ``*_spread`` summarise them.

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed (bad data or split options, a part whose
        ``y`` is constant, a fit that does not return a surrogate).
    """
    X = check_inputs(X, "X")
    y = check_outputs(y, "y", X.shape[0])
    if int(repeats) != repeats or repeats < 2:
        raise ValueError(f"repeats = {repeats!r}: allowed an integer ≥ 2 (a spread needs two repeats)")
    parts = splits(len(y), fractions, repeats, seed)
    names, train, val, test = [], [], [], []
    for s in parts:
        model = fit(X[s.train], y[s.train], X[s.val], y[s.val])
        if not isinstance(model, Surrogate):
            raise ValueError(f"fit returned a {type(model).__name__}: allowed a Surrogate (name, "
                             f"differentiable, predict, expression)")
        names.append(model.name)
        train.append(scores(y[s.train], model.predict(X[s.train])))
        val.append(scores(y[s.val], model.predict(X[s.val])))
        test.append(scores(y[s.test], model.predict(X[s.test])))
    return Validation(splits=tuple(parts), names=tuple(names), train=tuple(train), val=tuple(val),
                      test=tuple(test))
