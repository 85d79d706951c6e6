"""Repeated train / validation / test splits (workbench.surrogates.validation): partitions, scores of a
least-squares surrogate against scikit-learn on the same rows, the spread, bad input."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from sklearn.linear_model import LinearRegression
from sklearn.metrics import mean_absolute_error, mean_squared_error, r2_score

from workbench.regression import linear_fit
from workbench.surrogates.base import Surrogate
from workbench.surrogates.validation import Spread, cross_validate, splits


def test_splits_are_disjoint_covering_and_sized():
    """n = 101, fractions 0.6/0.2/0.2: round(20.2) = 20 validation and test points, 61 training."""
    parts = splits(101, (0.6, 0.2, 0.2), repeats=7, seed=3)
    assert len(parts) == 7
    for s in parts:
        assert (s.train.size, s.val.size, s.test.size) == (61, 20, 20)
        together = np.concatenate([s.train, s.val, s.test])
        assert np.array_equal(np.sort(together), np.arange(101))     # disjoint and covering
    assert len({tuple(s.test) for s in parts}) == 7                   # each repeat reshuffles


def test_splits_are_deterministic_in_seed():
    a, b, c = splits(50, seed=4), splits(50, seed=4), splits(50, seed=5)
    assert all(np.array_equal(x.test, y.test) and np.array_equal(x.train, y.train) for x, y in zip(a, b))
    assert not all(np.array_equal(x.test, z.test) for x, z in zip(a, c))


@dataclass(frozen=True)
class _Linear:
    """A least-squares plane with intercept, fitted by workbench.regression, as a Surrogate."""

    coef: np.ndarray
    name: str = "linear"
    differentiable: bool = False

    def predict(self, X: np.ndarray) -> np.ndarray:
        return self.coef[0] + np.asarray(X) @ self.coef[1:]

    def expression(self, x: list[Any]) -> Any:
        raise NotImplementedError


def test_cross_validate_scores_match_scikit_learn_on_the_same_rows():
    """Linear data with noise sd σ = 0.3 (seed 2), 80 points, 8 repeats.

    Each repeat's scores equal a scikit-learn LinearRegression fitted on the same training rows and
    scored by sklearn.metrics (two least-squares solvers on a κ ≈ 3 design: rtol 1e-9); the fit never
    receives a test row; the spread is NumPy's mean, sd (ddof 1), min and max of the per-repeat
    figures. The mean test MSE is near σ²(1 + p/n_train) = 0.09 · (1 + 4/56) = 0.096: a 12-point MSE
    has sd σ² sqrt(2/12) = 0.037, the mean of 8 about 0.013 (less independent, as repeats share
    points): tolerance 0.04 ≈ 3 sd. Training R² ≈ Var(Xb)/(Var(Xb) + σ²) = 1.75/1.84 = 0.95.
    """
    rng = np.random.default_rng(2)
    X = rng.uniform(-1.0, 1.0, (80, 3))
    y = 1.0 + X @ np.array([2.0, -1.0, 0.5]) + rng.normal(scale=0.3, size=80)
    seen: list[np.ndarray] = []

    def fit(Xt: np.ndarray, yt: np.ndarray, Xv: np.ndarray, yv: np.ndarray) -> Surrogate:
        seen.append(np.vstack([Xt, Xv]))
        return _Linear(linear_fit(np.column_stack([np.ones(len(yt)), Xt]), yt).coef)

    v = cross_validate(fit, X, y, repeats=8, seed=1)
    assert v.names == ("linear",) * 8
    for s, got, rows, tr, va in zip(v.splits, v.test, seen, v.train, v.val):
        assert not any((rows == X[i]).all(axis=1).any() for i in s.test)
        ref = LinearRegression().fit(X[s.train], y[s.train])
        p = ref.predict(X[s.test])
        assert got.mse == pytest.approx(mean_squared_error(y[s.test], p), rel=1e-9)
        assert got.mae == pytest.approx(mean_absolute_error(y[s.test], p), rel=1e-9)
        assert got.r2 == pytest.approx(r2_score(y[s.test], p), rel=1e-9)
        assert tr.mse == pytest.approx(mean_squared_error(y[s.train], ref.predict(X[s.train])), rel=1e-9)
        assert va.n == s.val.size
    mse = np.array([t.mse for t in v.test])
    spread = v.test_spread.mse
    assert spread == Spread(mean=mse.mean(), sd=mse.std(ddof=1), min=mse.min(), max=mse.max())
    assert spread.mean == pytest.approx(0.096, abs=0.04)
    assert v.train_spread.r2.mean == pytest.approx(0.95, abs=0.03)  # repeat sd ≈ 0.006, plus the sample


@pytest.mark.parametrize("call,message", [
    (lambda: splits(10, (0.5, 0.5, 0.5)), "summing to 1"),
    (lambda: splits(10, (0.8, 0.2, 0.0)), "three positive shares"),
    (lambda: splits(10, repeats=0), "repeats = 0"),
    (lambda: splits(10, seed=-1), "seed = -1"),
    (lambda: splits(5), "at least 2 in every part"),
    (lambda: cross_validate(lambda *a: None, np.ones((20, 2)), np.arange(20.0)), "allowed a Surrogate"),
    (lambda: cross_validate(lambda *a: None, np.ones((20, 2)), np.arange(19.0)), "y has shape"),
    (lambda: cross_validate(lambda *a: None, np.ones(20), np.arange(20.0)), "X has shape"),
    (lambda: cross_validate(lambda *a: None, np.ones((20, 2)), np.arange(20.0), repeats=1), "≥ 2"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)
