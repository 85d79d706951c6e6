"""Gaussian-process regression (workbench.surrogates.gp): the CasADi posterior mean against scikit-learn's
predict, interpolation of a noiseless function, the predictive sd against the noise, bad input."""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest

from workbench.doe import scaled, unit_points
from workbench.surrogates.base import Surrogate
from workbench.surrogates.gp import fit_gp
from workbench.surrogates.metrics import scores

# Noiseless data drive the white-noise variance to its lower bound and the amplitude to its upper
# one; scikit-learn warns about each, which is expected here.
pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")

LOWER, UPPER = [0.0, 0.0, -2.0], [3.0, 3.0, 2.0]
NOISE = 0.05


def _f(X: np.ndarray) -> np.ndarray:
    return np.sin(X[:, 0]) * np.cos(X[:, 1]) + 0.1 * X[:, 2] ** 2


@pytest.fixture(scope="module")
def new_points() -> np.ndarray:
    return scaled(unit_points("halton", 3, 500, seed=3), LOWER, UPPER)


@pytest.fixture(scope="module")
def noiseless():
    X = scaled(unit_points("sobol", 3, 64, seed=0), LOWER, UPPER)
    return fit_gp(X, _f(X), seed=0, restarts=2)


@pytest.fixture(scope="module")
def noisy():
    X = scaled(unit_points("halton", 3, 128, seed=1), LOWER, UPPER)
    y = _f(X) + NOISE * np.random.default_rng(1).normal(size=128)
    return X, fit_gp(X, y, seed=0, restarts=1)


@pytest.mark.parametrize("which", ["noiseless", "noisy"])
def test_casadi_expression_equals_scikit_learn_predict(which, noiseless, noisy, new_points):
    """Σ α_i σ_f² exp(-½ Σ_j (z_j - z_ij)²/ℓ_j²) written in CasADi from the fitted hyper-parameters and
    alpha_, against GaussianProcessRegressor.predict at 500 new points. A dot product of n terms is
    exact to γ_n Σ|α_i k_i| ≤ n eps σ_f² Σ|α_i| (Higham 2002, Accuracy and Stability of Numerical
    Algorithms, Sec. 3.1), times s_y; that bound is the tolerance (about 2e-7 for the
    near-interpolating noiseless fit, whose α are large, and 2e-10 for the noisy one; measured 2.5e-9
    and 4e-13)."""
    model = noiseless if which == "noiseless" else noisy[1]
    assert isinstance(model, Surrogate) and model.differentiable
    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], [model.expression([x[i] for i in range(3)])])
    value = np.array(f(new_points.T)).ravel()
    alpha = model.regressor.alpha_
    bound = alpha.size * np.finfo(float).eps * model.amplitude * np.abs(alpha).sum() * model.y_sd
    np.testing.assert_allclose(value, model.predict(new_points), rtol=0, atol=bound)


def test_interpolates_a_noiseless_smooth_function(noiseless, new_points):
    """64 Sobol' points of a smooth function in a 3-D box: R² > 0.999 at 500 new points (the function
    varies by about ±0.6; R² 0.999 is an RMSE of about 0.01), and the mean passes through the data:
    the fitted noise variance sits at its 1e-10 lower bound, a noise sd of 1e-5 output sd (0.51), so
    residuals of a few 1e-6; atol 1e-4."""
    assert scores(_f(new_points), noiseless.predict(new_points)).r2 > 0.999
    X = noiseless.x_scaling.backward(noiseless.regressor.X_train_)
    np.testing.assert_allclose(noiseless.predict(X), _f(X), rtol=0, atol=1e-4)


def test_predicted_sd_at_training_points_is_the_noise_level(noisy):
    """Noise sd 0.05 on 128 points (seed 1). The maximum-likelihood noise sd is within 25 % of 0.05 (its
    relative sd is about 1/sqrt(2n) = 6 %, and it is biased low by the degrees of freedom the smooth
    mean takes, about 10 % here). At a training point the predictive sd of an observation is
    sqrt(σ_n² + v) with latent posterior variance 0 < v < σ_n² (R&W Eq. 2.26 with the point itself in
    the data), so it lies between σ̂_n and sqrt(2) σ̂_n."""
    X, model = noisy
    noise_sd = np.sqrt(model.noise) * model.y_sd
    assert noise_sd == pytest.approx(NOISE, rel=0.25)
    sd = model.predict_sd(X)
    assert np.all(sd > noise_sd) and np.all(sd < np.sqrt(2.0) * noise_sd)
    assert sd.mean() == pytest.approx(NOISE, rel=0.25)


def test_restarts_are_seeded():
    """Same seed, same hyper-parameters bit for bit."""
    X = scaled(unit_points("halton", 3, 30, seed=5), LOWER, UPPER)
    a, b = (fit_gp(X, _f(X), seed=3, restarts=1) for _ in range(2))
    np.testing.assert_array_equal(a.regressor.kernel_.theta, b.regressor.kernel_.theta)


@pytest.mark.parametrize("call,message", [
    (lambda: fit_gp(np.ones(5), np.ones(5)), "X has shape"),
    (lambda: fit_gp(np.ones((1, 2)), np.ones(1)), "n ≥ 2"),
    (lambda: fit_gp([[0.0, np.inf], [1.0, 1.0]], [0.0, 1.0]), "X has shape"),
    (lambda: fit_gp(np.eye(3), np.ones(2)), "y has shape"),
    (lambda: fit_gp(np.eye(3), np.ones(3)), "y is constant"),
    (lambda: fit_gp(np.eye(3), np.arange(3.0), seed=-2), "seed = -2"),
    (lambda: fit_gp(np.eye(3), np.arange(3.0), restarts=-1), "restarts = -1"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)


def test_prediction_refuses_the_wrong_number_of_inputs(noisy):
    _, model = noisy
    with pytest.raises(ValueError, match=re.escape("allowed a finite 2-D (n, 3) array")):
        model.predict_sd(np.ones((2, 4)))
    with pytest.raises(ValueError, match=re.escape("allowed 3, one per input")):
        model.expression([ca.SX.sym("x")] * 2)
