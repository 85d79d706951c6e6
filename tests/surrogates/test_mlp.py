"""Multilayer perceptron by Levenberg–Marquardt (workbench.surrogates.mlp): the analytic Jacobian against
finite differences, LM against MINPACK's, a smooth 3-input fit, the CasADi form against NumPy and finite
differences, the topology search, determinism, bad input."""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import least_squares

from workbench.doe import unit_points
from workbench.surrogates.base import Surrogate
from workbench.surrogates.metrics import scores
from workbench.surrogates.mlp import (
    STOPS,
    Layout,
    LMSettings,
    fit_mlp,
    levenberg_marquardt,
    search_topology,
)


def _bump(X: np.ndarray) -> np.ndarray:
    """sin x1 · sin x2 · sin x3 on [0, π]³: smooth, one interior maximum of 1."""
    return np.sin(X[:, 0]) * np.sin(X[:, 1]) * np.sin(X[:, 2])


@pytest.fixture(scope="module")
def bump_data():
    """256 Sobol' training points, 64 Halton validation points and 1000 Halton test points in [0, π]³."""
    X = np.pi * unit_points("sobol", 3, 256, seed=0)
    X_val = np.pi * unit_points("halton", 3, 64, seed=1)
    X_test = np.pi * unit_points("halton", 3, 1000, seed=2)
    return X, _bump(X), X_val, _bump(X_val), X_test, _bump(X_test)


@pytest.fixture(scope="module")
def bump_mlp(bump_data):
    X, y, X_val, y_val, _, _ = bump_data
    return fit_mlp(X, y, hidden=(12,), X_val=X_val, y_val=y_val, seed=0, inits=5)


@pytest.mark.parametrize("activation", ["tanh", "sigmoid"])
def test_analytic_jacobian_matches_central_differences(activation):
    """A 3-4-3-1 network at Nguyen–Widrow weights (seed 1) on 9 random points: every entry of ∂ŷ/∂w
    against central differences with step h = 1e-6. Their error is h² |ŷ'''|/6 ≈ 1e-12 plus round-off
    eps |ŷ|/h ≈ 1e-10; tolerance 1e-8."""
    layout = Layout((3, 4, 3, 1), activation)
    rng = np.random.default_rng(1)
    w = layout.initial(rng)
    Z = rng.uniform(-1.0, 1.0, (9, 3))
    y, J = layout.jacobian(w, Z)
    np.testing.assert_array_equal(y, layout.outputs(w, Z))
    h = 1e-6
    fd = np.column_stack([(layout.outputs(w + h * e, Z) - layout.outputs(w - h * e, Z)) / (2 * h)
                          for e in np.eye(w.size)])
    assert J.shape == (9, layout.n_weights) == (9, 4 * 4 + 5 * 3 + 4)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-8)


def test_lm_reaches_the_sse_of_minpack_from_the_same_start():
    """Data from a 2-3-1 'teacher' network plus noise sd 0.02 (seed 0, 100 points); both solvers start
    at the teacher's weights plus N(0, 0.3²) noise (seed 0), inside the basin of one minimum.

    Ours stops when no step lowers the SSE for any λ ≤ 1e10 ('damping'), MINPACK's lmdif (its own
    forward-difference Jacobian) at xtol = ftol = gtol = 1e-15, so both sit at the minimum to
    round-off. The Gauss–Newton decrease still available at our end point, gᵀ(JᵀJ)⁻¹g, is asserted
    below 1e-12 · SSE; the two SSE agree to rtol 1e-9 (the remaining gap is that bound plus
    MINPACK's difference-Jacobian error at the end point, both far below 1e-9) and the weights to 1e-4
    (κ(JᵀJ) ≈ 3e4 turns an SSE gap of 1e-15 relative into a weight gap of about 1e-6)."""
    layout = Layout((2, 3, 1))
    teacher = np.array([1.5, 0.0, 0.0, 1.5, 1.0, -1.0, 0.3, -0.2, 0.1, 1.0, -0.8, 0.6, 0.1])
    rng = np.random.default_rng(0)
    Z = rng.uniform(-1.0, 1.0, (100, 2))
    t = layout.outputs(teacher, Z) + rng.normal(scale=0.02, size=100)
    w0 = teacher + np.random.default_rng(0).normal(scale=0.3, size=teacher.size)
    run = levenberg_marquardt(layout, w0, Z, t, settings=LMSettings(epochs=1000, min_grad=0.0))
    ref = least_squares(lambda w: layout.outputs(w, Z) - t, w0, method="lm", ftol=1e-15, xtol=1e-15,
                        gtol=1e-15)
    assert run.stop == "damping" and ref.status > 0
    y, J = layout.jacobian(run.weights, Z)
    g = J.T @ (t - y)
    assert g @ np.linalg.solve(J.T @ J, g) < 1e-12 * run.sse[-1]
    assert run.sse[-1] == pytest.approx(2.0 * ref.cost, rel=1e-9)
    np.testing.assert_allclose(run.weights, ref.x, rtol=0, atol=1e-4)
    assert np.all(np.diff(run.sse) < 0)          # only steps that lower the SSE are accepted


def test_fit_of_a_smooth_three_input_function(bump_data, bump_mlp):
    """3-12-1 tanh network, 256 training / 64 validation points, 5 starts: R² > 0.99 on 1000 new points
    (the function varies by ±0.5 about its mean; R² 0.99 is an RMSE of about 0.03). Training SSE
    falls over the accepted LM steps; early stopping keeps the best validation epoch."""
    *_, X_test, y_test = bump_data
    model = bump_mlp
    assert isinstance(model, Surrogate) and model.differentiable and model.name == "mlp 3-12-1"
    assert scores(y_test, model.predict(X_test)).r2 > 0.99
    run = model.training
    assert run.stop in STOPS and np.all(np.diff(run.sse) <= 0)
    assert run.val_mse is not None and run.val_mse[run.best] == run.val_mse.min()


def test_casadi_expression_matches_predict_and_finite_differences(bump_data, bump_mlp):
    """The CasADi network of raw inputs against NumPy's at 50 new points (the same operations in another
    order: rtol 1e-12 of values ~1), and its exact gradient (casadi.jacobian) against central
    differences of predict with step 1e-5 (error h² |f'''|/6 ≈ 1e-10 plus eps/h ≈ 1e-11; atol 1e-7)."""
    *_, X_test, _ = bump_data
    model = bump_mlp
    x = ca.SX.sym("x", 3)
    f = model.expression([x[i] for i in range(3)])
    F = ca.Function("f", [x], [f, ca.jacobian(f, x)])
    P = X_test[:50]
    value, grad = (np.array(v) for v in F(P.T))   # mapped over the columns: 1 × 50 and 1 × (50·3)
    np.testing.assert_allclose(value.ravel(), model.predict(P), rtol=1e-12, atol=1e-12)
    h = 1e-5
    fd = np.column_stack([(model.predict(P + h * e) - model.predict(P - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(grad.reshape(50, 3), fd, rtol=0, atol=1e-7)


def test_topology_search_beats_one_neuron_on_validation(bump_data):
    """Candidates 3-1-1, 3-6-1 and 3-4-4-1 (2 starts each): the kept network has the lowest validation
    MSE of the table, recomputed here from its predictions (the same sums: rtol 1e-12), and beats the
    1-neuron network, which cannot fit a bump in all three inputs."""
    X, y, X_val, y_val, _, _ = bump_data
    model, table = search_topology(X, y, X_val, y_val, candidates=((1,), (6,), (4, 4)), seed=0, inits=2)
    assert [r.hidden for r in table] == [(1,), (6,), (4, 4)]
    assert [r.n_weights for r in table] == [6, 31, 41]
    kept = min(table, key=lambda r: r.val_mse)
    assert model.layout.sizes == (3, *kept.hidden, 1)
    assert scores(y_val, model.predict(X_val)).mse == pytest.approx(kept.val_mse, rel=1e-12)
    assert kept.hidden != (1,) and kept.val_mse < 0.5 * table[0].val_mse


def test_fit_is_deterministic_in_seed():
    """Same seed, same weights bit for bit; another seed, other starting weights."""
    rng = np.random.default_rng(4)
    X = rng.uniform(0.0, 1.0, (40, 2))
    y = np.sin(3.0 * X[:, 0]) + X[:, 1] ** 2
    settings = LMSettings(epochs=30)
    a, b = (fit_mlp(X, y, (4,), seed=7, inits=2, settings=settings) for _ in range(2))
    c = fit_mlp(X, y, (4,), seed=8, inits=2, settings=settings)
    np.testing.assert_array_equal(a.weights, b.weights)
    assert not np.allclose(a.weights, c.weights)


@pytest.mark.parametrize("call,message", [
    (lambda: fit_mlp(np.ones(5), np.ones(5)), "X has shape"),
    (lambda: fit_mlp(np.ones((5, 2)), np.ones(4)), "y has shape"),
    (lambda: fit_mlp([[0.0, np.nan], [1.0, 1.0]], [0.0, 1.0]), "X has shape"),
    (lambda: fit_mlp(np.ones((5, 2)), np.ones(5), hidden=()), "at least one hidden layer"),
    (lambda: fit_mlp(np.ones((5, 2)), np.ones(5), hidden=(0,)), "positive integer sizes"),
    (lambda: fit_mlp(np.ones((5, 2)), np.ones(5), activation="relu"), "allowed one of tanh, sigmoid"),
    (lambda: fit_mlp(np.ones((5, 2)), np.ones(5), X_val=np.ones((3, 2))), "both"),
    (lambda: fit_mlp(np.ones((5, 2)), np.ones(5), X_val=np.ones((3, 3)), y_val=np.ones(3)), "X_val"),
    (lambda: fit_mlp(np.ones((5, 2)), np.ones(5), seed=-1), "seed = -1"),
    (lambda: fit_mlp(np.ones((5, 2)), np.ones(5), inits=0), "inits = 0"),
    (lambda: LMSettings(epochs=0), "epochs = 0"),
    (lambda: LMSettings(lambda_0=-1.0), "lambda_0"),
    (lambda: search_topology(np.ones((5, 2)), np.ones(5), np.ones((3, 2)), np.ones(3), candidates=()),
     "no candidate"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)


def test_prediction_and_expression_refuse_the_wrong_number_of_inputs(bump_mlp):
    with pytest.raises(ValueError, match=re.escape("allowed a finite 2-D (n, 3) array")):
        bump_mlp.predict(np.ones((4, 2)))
    with pytest.raises(ValueError, match=re.escape("allowed 3, one per input of mlp 3-12-1")):
        bump_mlp.expression([ca.SX.sym("x")])
