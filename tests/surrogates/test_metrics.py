"""Goodness-of-fit figures (workbench.surrogates.metrics): scikit-learn, the R² correction, bad input."""

from __future__ import annotations

import re

import numpy as np
import pytest
from sklearn.metrics import mean_absolute_error, mean_squared_error, r2_score

from workbench.surrogates.metrics import scores


def test_scores_match_scikit_learn():
    """MSE (Eq. 5.31), RMSE (Eq. 5.8), MAE and R² = 1 - SSE/SST against sklearn.metrics on 500 values
    (seed 0). Both are sums of 500 terms of size ~1: round-off ~ 500 eps ≈ 1e-13; rtol 1e-12."""
    rng = np.random.default_rng(0)
    y = rng.normal(size=500)
    y_hat = y + rng.normal(scale=0.3, size=500)
    s = scores(y, y_hat)
    assert s.n == 500
    assert s.mse == pytest.approx(mean_squared_error(y, y_hat), rel=1e-12)
    assert s.rmse == pytest.approx(np.sqrt(mean_squared_error(y, y_hat)), rel=1e-12)
    assert s.mae == pytest.approx(mean_absolute_error(y, y_hat), rel=1e-12)
    assert s.r2 == pytest.approx(r2_score(y, y_hat), rel=1e-12)


def test_r2_is_the_printed_ratio_only_for_least_squares_with_intercept():
    """The errata: Eq. 5.9's printed ratio Σ(ŷ-ȳ)²/Σ(y-ȳ)² equals 1 - SSE/SST for an OLS fit with an
    intercept on its own data (orthogonality of residuals and fitted values; the identity holds to
    round-off, κ(X) ≈ 2 here: rtol 1e-10); for a biased prediction the ratio can exceed 1 while
    1 - SSE/SST is negative."""
    rng = np.random.default_rng(1)
    x = rng.uniform(0.0, 1.0, 40)
    y = 2.0 * x + 0.5 + rng.normal(scale=0.2, size=40)
    X = np.column_stack([np.ones_like(x), x])
    y_hat = X @ np.linalg.lstsq(X, y, rcond=None)[0]
    printed = np.sum((y_hat - y.mean()) ** 2) / np.sum((y - y.mean()) ** 2)
    assert scores(y, y_hat).r2 == pytest.approx(printed, rel=1e-10)
    bad = 3.0 * y_hat                                   # a poor model with a wide spread
    printed_bad = np.sum((bad - y.mean()) ** 2) / np.sum((y - y.mean()) ** 2)
    assert printed_bad > 1.0 and scores(y, bad).r2 < 0.0


def test_perfect_prediction_scores_zero_error_and_unit_r2():
    y = np.array([1.0, 2.0, 4.0])
    s = scores(y, y)
    assert (s.mse, s.rmse, s.mae, s.r2, s.n) == (0.0, 0.0, 0.0, 1.0, 3)


@pytest.mark.parametrize("y,y_hat,message", [
    (np.ones(3), np.ones(4), "allowed two 1-D arrays of one length"),
    (np.ones((3, 1)), np.ones((3, 1)), "allowed two 1-D arrays"),
    (np.array([1.0]), np.array([1.0]), "allowed n ≥ 2"),
    (np.array([1.0, np.nan]), np.array([1.0, 2.0]), "non-finite"),
    (np.array([1.0, 2.0]), np.array([1.0, np.inf]), "non-finite"),
    (np.array([2.0, 2.0, 2.0]), np.array([1.0, 2.0, 3.0]), "y is constant"),
])
def test_bad_input_raises_one_clear_line(y, y_hat, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        scores(y, y_hat)
    assert "\n" not in str(info.value)
