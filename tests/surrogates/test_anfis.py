"""Grid ANFIS with hybrid learning (workbench.surrogates.anfis): its layers rebuilt independently from
Eqs. 5.3–5.7, the LSE step against numpy.linalg.lstsq, the analytic premise gradient against finite
differences, exact reproduction of representable data, accuracy on a smooth function, and refusals."""

from __future__ import annotations

import dataclasses
import itertools

import casadi as ca
import numpy as np
import pytest

from workbench.surrogates.anfis import MAX_RULES, fit_anfis, grid_gradient, grid_rules, premise_gradient
from workbench.surrogates.base import Scaling, Surrogate


def _smooth(X: np.ndarray) -> np.ndarray:
    return np.sin(1.5 * X[:, 0]) * np.cos(X[:, 1]) + 0.3 * X[:, 0] * X[:, 1]


RNG = np.random.default_rng(0)
X = RNG.uniform(-2.0, 2.0, (200, 2))
Y = _smooth(X)
X_VAL = RNG.uniform(-2.0, 2.0, (100, 2))
Y_VAL = _smooth(X_VAL)


def _layers(model, X: np.ndarray) -> np.ndarray:
    """The layer-4 regressors of a fitted grid ANFIS, written out from Eqs. 5.3–5.6: one Gaussian grade
    per input and MF, one rule per combination of MFs (last input fastest), product, normalisation."""
    Xn = model.scaling.forward(X)
    offsets = np.concatenate([[0], np.cumsum(model.mfs)[:-1]])
    grades = [[np.exp(-0.5 * ((Xn[:, j] - model.mf_centres[o + k]) / model.mf_widths[o + k]) ** 2)
               for k in range(m)] for j, (o, m) in enumerate(zip(offsets, model.mfs))]
    w = np.array([np.prod([grades[j][k] for j, k in enumerate(combo)], axis=0)
                  for combo in itertools.product(*[range(m) for m in model.mfs])]).T
    wbar = w / w.sum(axis=1, keepdims=True)
    return np.hstack([np.column_stack([wbar[:, [r]] * Xn, wbar[:, r]]) for r in range(w.shape[1])])


@pytest.mark.parametrize("epochs", [0, 30])
def test_consequents_are_lstsq_of_the_layer4_regressors(epochs):
    model = fit_anfis(X, Y, mfs_per_input=3, epochs=epochs)
    Phi = _layers(model, X)
    theta, *_ = np.linalg.lstsq(Phi, Y, rcond=None)
    # Two solvers of one problem (QR with pivoting, SVD): they agree to ~cond(Φ) · eps relative
    # (cond(Φ) = 104 and 434 here; measured differences 2e-14 and 9e-14).
    cond = np.linalg.cond(Phi)
    assert cond < 1e5
    np.testing.assert_allclose(model.consequents.ravel(), theta, rtol=0,
                               atol=100 * cond * np.finfo(float).eps * np.abs(theta).max())
    # and the network's output is Φ θ (Eq. 5.7)
    np.testing.assert_allclose(model.predict(X), Phi @ model.consequents.ravel(), rtol=0, atol=1e-13)


def test_premise_gradient_matches_finite_differences():
    rng = np.random.default_rng(3)
    model = fit_anfis(X, Y, mfs_per_input=(3, 2), epochs=5)
    Xn, theta = model.scaling.forward(X), model.consequents
    c = model.mf_centres + 0.1 * rng.standard_normal(model.mf_centres.shape)   # off the grid's symmetry
    s = model.mf_widths * rng.uniform(0.8, 1.2, model.mf_widths.shape)

    def loss(c: np.ndarray, s: np.ndarray) -> float:
        moved = dataclasses.replace(model, mf_centres=c, mf_widths=s)
        return 0.5 * np.mean((_layers(moved, X) @ theta.ravel() - Y) ** 2)

    gc, gs = grid_gradient(Xn, Y, c, s, model.rule_mfs, theta)
    # Central differences: truncation ~h² ≈ 1e-12, round-off ~eps E / h ≈ 1e-12 (E ≈ 0.025); measured
    # relative error ≤ 1.2e-10.
    h = 1e-6
    for k in range(len(c)):
        e = np.eye(len(c))[k] * h
        assert gc[k] == pytest.approx((loss(c + e, s) - loss(c - e, s)) / (2 * h), rel=1e-6, abs=1e-10)
        assert gs[k] == pytest.approx((loss(c, s + e) - loss(c, s - e)) / (2 * h), rel=1e-6, abs=1e-10)
    # the rule-level gradient summed over the rules sharing an MF is the MF's gradient
    rc, _ = premise_gradient(Xn, Y, c[model.rule_mfs], s[model.rule_mfs], theta)
    assert rc[model.rule_mfs == 0].sum() == pytest.approx(gc[0], rel=1e-12)


def test_hybrid_learning_improves_on_least_squares_alone():
    lse = fit_anfis(X, Y, mfs_per_input=3, epochs=0)
    hybrid = fit_anfis(X, Y, mfs_per_input=3, epochs=100)
    rmse = np.sqrt(np.mean((hybrid.predict(X) - Y) ** 2))
    assert hybrid.train_rmse[0] == pytest.approx(lse.train_rmse[0], rel=1e-12)   # the same start
    assert rmse == pytest.approx(hybrid.train_rmse.min(), rel=1e-9)               # the best epoch is kept
    # The premise steps cut the RMSE from 0.032 to 0.0044 (measured); half is a robust margin.
    assert rmse < 0.5 * np.sqrt(np.mean((lse.predict(X) - Y) ** 2))


def test_step_size_follows_jangs_rules():
    model = fit_anfis(X, Y, mfs_per_input=3, epochs=100)
    k, e = model.step_sizes, model.train_rmse
    assert k[0] == 0.01
    ratios = k[1:] / k[:-1]
    changed = np.flatnonzero(~np.isclose(ratios, 1.0, rtol=1e-12)) + 1   # epochs whose step differs
    assert len(changed) > 0
    for t in changed:
        diffs = np.diff(e[t - 4:t + 1])
        if np.isclose(ratios[t - 1], 1.1):
            assert np.all(diffs < 0)                              # four reductions in a row
        else:
            assert np.isclose(ratios[t - 1], 0.9)
            assert np.array_equal(np.sign(diffs), [1, -1, 1, -1])  # two increase–reduction pairs


def test_validation_stopping_keeps_the_best_epoch():
    """Few noisy points: the validation RMSE turns up after some epochs (overfitting) and training stops
    ``patience`` epochs after its minimum, keeping that epoch's model."""
    rng = np.random.default_rng(5)
    Xtr, Xv = rng.uniform(-2.0, 2.0, (80, 2)), rng.uniform(-2.0, 2.0, (80, 2))
    ytr, yv = (_smooth(A) + 0.2 * rng.standard_normal(80) for A in (Xtr, Xv))
    model = fit_anfis(Xtr, ytr, mfs_per_input=3, epochs=400, X_val=Xv, y_val=yv, patience=5)
    v = model.val_rmse
    assert model.best_epoch == int(np.argmin(v)) > 0
    assert len(v) == len(model.train_rmse) and len(v) - 1 < 400            # stopped early …
    assert len(v) - 1 - model.best_epoch == 5                               # … patience epochs later
    assert np.sqrt(np.mean((model.predict(Xv) - yv) ** 2)) == pytest.approx(v.min(), rel=1e-9)
    assert v[-1] > v.min()


def test_single_rule_reproduces_a_plane():
    """One MF per input is one rule: the model is the least-squares plane, exact for planar data."""
    Xr = RNG.uniform([0.0, 10.0, -5.0], [4.0, 20.0, 5.0], (30, 3))
    a, b = np.array([1.5, -0.2, 3.0]), 7.0
    model = fit_anfis(Xr, Xr @ a + b, mfs_per_input=1, epochs=10)
    sc = Scaling.of(Xr)
    half = (sc.upper - sc.lower) / 2     # x = lower + (x_n + 1) · half, so the plane in x_n is:
    np.testing.assert_allclose(model.consequents[0], np.r_[a * half, b + a @ (sc.lower + half)],
                               rtol=1e-12, atol=1e-12)   # round-off of a 4-unknown QR/SVD solve
    X_new = RNG.uniform(-1.0, 6.0, (10, 3))
    np.testing.assert_allclose(model.predict(X_new), X_new @ a + b, rtol=1e-12, atol=1e-11)


def test_data_from_the_initial_grid_is_reproduced_to_round_off():
    """Data made by a 3×2 ANFIS whose MFs are the documented start (centres evenly spaced on [-1, 1],
    neighbours crossing at ½) and random consequents: the first least-squares step recovers the
    consequents, the residual is zero, and training stops there: the premise gradient is round-off."""
    rng = np.random.default_rng(7)
    Xr = np.vstack([[[0.0, 10.0], [4.0, 20.0]], rng.uniform([0.0, 10.0], [4.0, 20.0], (60, 2))])
    Xn = 2.0 * (Xr - [0.0, 10.0]) / [4.0, 10.0] - 1.0
    sig3, sig2 = 1.0 / (2 * np.sqrt(2 * np.log(2))), 2.0 / (2 * np.sqrt(2 * np.log(2)))
    g1 = np.exp(-0.5 * ((Xn[:, [0]] - [-1.0, 0.0, 1.0]) / sig3) ** 2)
    g2 = np.exp(-0.5 * ((Xn[:, [1]] - [-1.0, 1.0]) / sig2) ** 2)
    assert np.exp(-0.5 * (0.5 / sig3) ** 2) == pytest.approx(0.5)          # crossing at ½
    w = (g1[:, :, None] * g2[:, None, :]).reshape(len(Xr), 6)
    wbar = w / w.sum(axis=1, keepdims=True)
    theta = rng.uniform(-2.0, 2.0, (6, 3))
    y = np.sum(wbar * (Xn @ theta[:, :2].T + theta[:, 2]), axis=1)
    model = fit_anfis(Xr, y, mfs_per_input=(3, 2), epochs=20)
    # 18 unknowns from 62 rows, cond(Φ) ~1e2: round-off ~1e-13
    np.testing.assert_allclose(model.consequents, theta, rtol=0, atol=1e-10)
    assert model.train_rmse.tolist() == [pytest.approx(0.0, abs=1e-12)]    # one epoch: stationary
    np.testing.assert_allclose(model.mf_centres, [-1.0, 0.0, 1.0, -1.0, 1.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(model.predict(Xr), y, rtol=0, atol=1e-12)


def test_three_inputs_smooth_function_test_r2():
    def f(X: np.ndarray) -> np.ndarray:
        return np.sin(X[:, 0]) * np.exp(-0.3 * X[:, 1]) + 0.5 * X[:, 2] ** 2 - 0.2 * X[:, 0] * X[:, 2]

    rng = np.random.default_rng(11)
    Xtr, Xv, Xte = (rng.uniform(-2.0, 2.0, (k, 3)) for k in (300, 100, 400))
    yt = f(Xte)

    def r2(model) -> float:
        return 1.0 - np.sum((yt - model.predict(Xte)) ** 2) / np.sum((yt - yt.mean()) ** 2)

    # 18 rules, 72 consequents from 300 noise-free points: measured test R² 0.998052 after the least-squares
    # step alone and 0.9999986 after 100 hybrid epochs; the bounds keep a 10× margin on 1 - R².
    hybrid = fit_anfis(Xtr, f(Xtr), mfs_per_input=(3, 2, 3), epochs=100, X_val=Xv, y_val=f(Xv))
    assert r2(hybrid) > 1.0 - 1e-5
    assert r2(fit_anfis(Xtr, f(Xtr), mfs_per_input=(3, 2, 3), epochs=0)) < 1.0 - 1e-4


def test_casadi_expression_and_gradient():
    model = fit_anfis(X, Y, mfs_per_input=3, epochs=20)
    assert isinstance(model, Surrogate) and model.differentiable
    x = ca.SX.sym("x", 2)
    e = model.expression([x[0], x[1]])
    f = ca.Function("f", [x], [e, ca.gradient(e, x)])
    pts = np.vstack([X_VAL[:10], [[5.0, -9.0], [40.0, 40.0]]])    # and far outside the training box
    values = np.array([float(f(p)[0]) for p in pts])
    np.testing.assert_allclose(values, model.predict(pts), rtol=0, atol=1e-12)   # sums of 9 terms
    h = 1e-6   # central differences: truncation ~h², round-off ~1e-16/h: ≲ 1e-9
    for p in pts[:5]:
        fd = (model.predict(p + h * np.eye(2)) - model.predict(p - h * np.eye(2))) / (2 * h)
        np.testing.assert_allclose(np.array(f(p)[1]).ravel(), fd, rtol=1e-6, atol=1e-8)


def test_grid_rules_enumerate_every_combination():
    assert grid_rules((2, 3)).tolist() == [[0, 2], [0, 3], [0, 4], [1, 2], [1, 3], [1, 4]]


@pytest.mark.parametrize("kwargs, match", [
    ({"mfs_per_input": 0}, "mfs_per_input = 0"),
    ({"mfs_per_input": (2, 2, 2)}, "allowed an integer ≥ 1 or 2 of them"),
    ({"mfs_per_input": 17}, f"289 rules: allowed ≤ {MAX_RULES}"),
    ({"mfs_per_input": 9}, "allowed n ≥ 243"),
    ({"epochs": -1}, "epochs = -1"),
    ({"step": 0.0}, "step = 0.0"),
    ({"patience": 0}, "patience = 0"),
    ({"X_val": X_VAL}, "both"),
])
def test_refusals(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fit_anfis(X, Y, **kwargs)


def test_refused_data():
    with pytest.raises(ValueError, match="y has shape"):
        fit_anfis(X, Y[:, None])
    with pytest.raises(ValueError, match="X_val has shape"):
        fit_anfis(X, Y, X_val=X_VAL[:, :1], y_val=Y_VAL)
    model = fit_anfis(X, Y, epochs=0)
    with pytest.raises(ValueError, match="X has shape"):
        model.predict(np.full((2, 2), np.inf))
