"""Least squares with t-intervals (workbench.regression): coverage, a second solver, bad input."""

from __future__ import annotations

import re

import numpy as np
import pytest

from workbench.models.obstacle_energy import BOOK_REGRESSORS, book_regressors
from workbench.regression import linear_fit


def test_linear_fit_confidence_intervals_cover_known_coefficients():
    """4000 synthetic responses on the book-form design with known b and Gaussian noise (seed 5).

    Each 95 % interval covers its coefficient with probability 0.95; the binomial standard error
    of the coverage over 4000 replicates is sqrt(0.95 · 0.05 / 4000) = 0.0034; tolerance 0.014
    (4 SE) for each of the five coefficients.
    """
    H, V, W = np.meshgrid([0.02, 0.04, 0.06], [1.0, 2.0, 4.0], [2000.0, 3000.0, 4000.0])
    X = book_regressors(H, V, W)
    b_true = np.array([5.0, 20.0, 0.3, 5000.0, 0.1])
    rng = np.random.default_rng(5)
    Y = (X @ b_true)[:, None] + rng.normal(0.0, 8.0, (X.shape[0], 4000))
    fit = linear_fit(X, Y, names=BOOK_REGRESSORS)
    covered = (fit.ci[..., 0] <= b_true[:, None]) & (b_true[:, None] <= fit.ci[..., 1])
    np.testing.assert_allclose(covered.mean(axis=1), 0.95, atol=0.014)
    # the same numbers by NumPy's SVD least squares and pseudo-inverse (backward stable; the
    # columns span 1 to 5e3 in scale, κ(X) ≈ 2e5, so κ eps ≈ 4e-11: rtol 1e-8)
    ref = np.linalg.lstsq(X, Y[:, 0], rcond=None)[0]
    np.testing.assert_allclose(fit.coef[:, 0], ref, rtol=1e-8)
    resid = Y[:, 0] - X @ ref
    s2 = resid @ resid / (X.shape[0] - 5)
    pinv = np.linalg.pinv(X)
    np.testing.assert_allclose(fit.stderr[:, 0], np.sqrt(s2 * np.sum(pinv**2, axis=1)), rtol=1e-8)
    sst = np.sum((Y[:, 0] - Y[:, 0].mean()) ** 2)
    assert fit.r2[0] == pytest.approx(1 - resid @ resid / sst, rel=1e-9)
    assert fit.dof == X.shape[0] - 5


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("call,message", [
    (lambda: linear_fit(np.ones((3, 3)), np.ones(3)), "n > p"),
    (lambda: linear_fit(np.ones((5, 2)), np.ones(5)), "rank deficient"),
    (lambda: linear_fit(np.eye(5)[:, :2], np.ones(4)), "y has shape"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)
