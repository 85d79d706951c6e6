"""ε-SVR (workbench.surrogates.svr) against scikit-learn's LIBSVM on the same normalised data, the KKT
conditions of the dual (Eqs. 5.14–5.15), CasADi against NumPy, and refusals."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from sklearn.metrics.pairwise import linear_kernel, polynomial_kernel, rbf_kernel
from sklearn.svm import SVR as SklearnSVR

from workbench.surrogates.base import Scaling, Surrogate
from workbench.surrogates.svr import FREE, MAX_ROWS, fit_svr

C, EPS = 2.0, 0.1
KERNELS = {
    # name: (our and scikit-learn's keyword arguments, an independent kernel matrix of normalised rows)
    "rbf": ({"gamma": "scale"}, lambda A, g: rbf_kernel(A, gamma=g)),
    "linear": ({}, lambda A, g: linear_kernel(A)),
    "poly": ({"gamma": 0.7, "degree": 3, "coef0": 1.0},
             lambda A, g: polynomial_kernel(A, degree=3, gamma=0.7, coef0=1.0)),
}


def _data(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Two inputs on different physical ranges, a smooth response with a little noise."""
    rng = np.random.default_rng(seed)
    X = rng.uniform([0.0, 10.0], [2.0, 50.0], (n, 2))
    return X, np.sin(2.0 * X[:, 0]) + (X[:, 1] / 25.0) ** 2 + 0.05 * rng.standard_normal(n)


X, Y = _data(60, 1)
X_NEW, _ = _data(25, 2)


@pytest.fixture(scope="module", params=list(KERNELS))
def pair(request):
    """Our fit and LIBSVM's on the same Eq. 5.32-normalised data, with LIBSVM's tolerance tightened to
    1e-10 and shrinking off so that it runs to convergence."""
    kw, kernel = KERNELS[request.param]
    ours = fit_svr(X, Y, C=C, epsilon=EPS, kernel=request.param, **kw)
    sk = SklearnSVR(kernel=request.param, C=C, epsilon=EPS, tol=1e-10, shrinking=False, **kw)
    sk.fit(Scaling.of(X).forward(X), Y)
    return ours, sk, kernel


# Tolerances against LIBSVM. OSQP is run to 1e-9 and polished (its KKT residuals are ~1e-15), so the
# differences are LIBSVM's: it keeps kernel entries in single precision (its Qfloat, relative error
# 6e-8) and stops at a KKT violation of 1e-10. Its dual coefficients then differ from ours by ≤ 5e-6
# (measured: rbf 3e-6, linear 3e-8, poly 5e-6) and its predictions by ≤ 2.4e-6; the dual value, which is
# stationary at the optimum, agrees to ~1e-12 relative. The bounds below keep a 10× margin.
BETA_TOL, PRED_TOL, DUAL_RTOL = 5e-5, 2e-5, 1e-9


def test_dual_objective_matches_libsvm(pair):
    ours, sk, kernel = pair
    K = kernel(Scaling.of(X).forward(X), sk._gamma)
    beta = np.zeros(len(Y))
    beta[sk.support_] = sk.dual_coef_[0]
    dual = -0.5 * beta @ K @ beta + Y @ beta - EPS * np.abs(beta).sum()   # Eq. 5.14, α_i α_i* = 0
    assert ours.dual_objective == pytest.approx(dual, rel=DUAL_RTOL)


def test_support_vectors_and_coefficients_match_libsvm(pair):
    ours, sk, _ = pair
    assert set(ours.support_index) == set(sk.support_)
    order = np.argsort(sk.support_)
    np.testing.assert_allclose(ours.dual_coef, sk.dual_coef_[0][order], atol=BETA_TOL)
    assert ours.kernel.gamma == pytest.approx(sk._gamma, rel=1e-15)   # gamma="scale": the same rule


def test_predictions_match_libsvm(pair):
    ours, sk, _ = pair
    np.testing.assert_allclose(ours.predict(X_NEW), sk.predict(Scaling.of(X).forward(X_NEW)), atol=PRED_TOL)
    assert ours.bias == pytest.approx(sk.intercept_[0], abs=PRED_TOL)


# KKT tolerance: OSQP's own (eps_abs = eps_rel = 1e-9). Polishing re-solves the active set's KKT system,
# so the measured violations are round-off (free multipliers off their tube edge by ≤ 3e-13).
KKT_TOL = 1e-9


def test_kkt_conditions_of_the_dual(pair):
    ours, _, _ = pair
    a, a_s, r = ours.alpha, ours.alpha_star, Y - ours.predict(X)
    tol = FREE * C      # what the fit calls "at a bound"
    assert np.all(a >= 0) and np.all(a <= C) and np.all(a_s >= 0) and np.all(a_s <= C)
    assert abs(np.sum(a - a_s)) < 1e-9 * C                          # Eq. 5.15
    assert np.max(a * a_s) < 1e-12                                   # never both edges of the tube
    zero, upper = a < tol, a > C - tol
    assert np.all(r[zero] <= EPS + KKT_TOL)                          # α_i = 0: on or below the upper edge
    assert np.all(np.abs(r[~zero & ~upper] - EPS) < KKT_TOL)         # 0 < α_i < C: on the upper edge
    assert np.all(r[upper] >= EPS - KKT_TOL)                         # α_i = C: on or above it
    zero, upper = a_s < tol, a_s > C - tol
    assert np.all(r[zero] >= -EPS - KKT_TOL)
    assert np.all(np.abs(r[~zero & ~upper] + EPS) < KKT_TOL)
    assert np.all(r[upper] <= -EPS + KKT_TOL)
    assert ours.bias_from_free


def test_epsilon_tube(pair):
    ours, _, _ = pair
    r = np.abs(Y - ours.predict(X))
    inside = np.ones(len(Y), bool)
    inside[ours.support_index] = False
    assert inside.any() and not inside.all()
    assert np.all(r[inside] <= EPS + KKT_TOL)       # non-support vectors lie in the tube (Eq. 5.11)
    assert np.all(r[~inside] >= EPS - KKT_TOL)      # support vectors on its edge or outside


def test_bias_without_free_multipliers_is_the_midpoint():
    """With ε wider than half the range of y every point is inside the tube: no support vectors, and the
    KKT conditions only say max y - ε ≤ b ≤ min y + ε; the midpoint is (max y + min y) / 2."""
    model = fit_svr(X, Y, C=C, epsilon=0.6 * np.ptp(Y), kernel="rbf")
    assert len(model.dual_coef) == 0 and not model.bias_from_free
    assert model.bias == pytest.approx(0.5 * (Y.max() + Y.min()), rel=1e-12)   # round-off of two sums
    np.testing.assert_array_equal(model.predict(X_NEW), model.bias)
    x = ca.SX.sym("x", 2)
    assert float(ca.Function("f", [x], [model.expression([x[0], x[1]])])(X_NEW[0])) == model.bias


@pytest.mark.parametrize("kernel", list(KERNELS))
def test_casadi_expression_and_gradient(kernel):
    model = fit_svr(X, Y, C=C, epsilon=EPS, kernel=kernel, **KERNELS[kernel][0])
    assert isinstance(model, Surrogate) and model.differentiable
    x = ca.SX.sym("x", 2)
    e = model.expression([x[0], x[1]])
    f = ca.Function("f", [x], [e, ca.gradient(e, x)])
    pts = np.vstack([X_NEW, [[-0.5, 60.0]]])    # and one point outside the training box
    values = np.array([float(f(p)[0]) for p in pts])
    # The same sums in another order: round-off of ~20 terms of size ≤ C · 14 (measured ≤ 4e-15).
    np.testing.assert_allclose(values, model.predict(pts), rtol=0, atol=1e-12)
    # Central differences with h ~1e-5 of each input's range: truncation ~h² f''' and round-off ~1e-16/h,
    # both ≲ 1e-10 relative (measured ≤ 1e-9).
    h = np.array([1e-5, 2e-4])
    steps = np.diag(h)
    for p in pts[:5]:
        grad = np.array(f(p)[1]).ravel()
        fd = (model.predict(p + steps) - model.predict(p - steps)) / (2 * h)
        np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("kwargs, match", [
    ({"C": 0.0}, "C = 0.0"),
    ({"C": -1.0}, "C = -1.0"),
    ({"epsilon": -0.1}, "epsilon"),
    ({"kernel": "sigmoid"}, "kernel 'sigmoid'"),
    ({"gamma": "auto"}, "gamma = 'auto'"),
    ({"gamma": -1.0}, "gamma = -1.0"),
    ({"kernel": "poly", "degree": 0}, "degree = 0"),
])
def test_refusals(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fit_svr(X, Y, **kwargs)


def test_refused_data():
    bad = X.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="X has shape"):
        fit_svr(bad, Y)
    with pytest.raises(ValueError, match="y has shape"):
        fit_svr(X, Y[:-1])
    with pytest.raises(ValueError, match=f"allowed 2 ≤ n ≤ {MAX_ROWS}"):
        fit_svr(np.zeros((MAX_ROWS + 1, 1)), np.zeros(MAX_ROWS + 1))
    model = fit_svr(X, Y)
    with pytest.raises(ValueError, match=r"allowed a finite 2-D \(n, 2\)"):
        model.predict(X[:, :1])
    with pytest.raises(ValueError, match="1 input scalars"):
        model.expression([ca.SX.sym("x")])
