"""Takagi–Sugeno model tuned by differential evolution (workbench.surrogates.ts_fuzzy): recovery of a
known TS model's output, DE against its initial population and against least squares at fixed
premises (both recomputed here from Eqs. 5.26–5.30 and numpy.linalg.lstsq), CasADi against NumPy,
determinism in the seed, and refusals."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from workbench.doe import unit_points
from workbench.surrogates.base import Scaling, Surrogate
from workbench.surrogates.ts_fuzzy import MAX_PARAMETERS, fit_ts_fuzzy

# A known two-rule TS model on raw inputs x1 ∈ [0, 4], x2 ∈ [10, 20] (Eqs. 5.26–5.30). An affine change
# of the inputs keeps a TS model a TS model, so the normalised fit can represent it exactly.
C_TRUE = np.array([[1.0, 17.0], [3.0, 12.0]])
S_TRUE = np.array([[1.0, 3.0], [0.8, 2.5]])
P_TRUE = np.array([[0.5, -0.1, 2.0], [-0.8, 0.2, 1.0]])
LO, HI = np.array([0.0, 10.0]), np.array([4.0, 20.0])


def _strengths(Xn: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Eqs. 5.26–5.28: Gaussian grades, their product per rule, normalised over the rules."""
    w = np.exp(-0.5 * np.sum(((Xn[:, None, :] - c) / s) ** 2, axis=2))
    return w / w.sum(axis=1, keepdims=True)


def _truth(X: np.ndarray) -> np.ndarray:
    return np.sum(_strengths(X, C_TRUE, S_TRUE) * (X @ P_TRUE[:, :2].T + P_TRUE[:, 2]), axis=1)


def _lse_mse(Xn: np.ndarray, y: np.ndarray, c: np.ndarray, s: np.ndarray) -> float:
    """Training MSE of the least-squares consequents (Eq. 5.29 regressors) at premises ``c``, ``s``."""
    wbar = _strengths(Xn, c, s)
    Phi = np.hstack([np.column_stack([wbar[:, [r]] * Xn, wbar[:, r]]) for r in range(len(c))])
    theta, *_ = np.linalg.lstsq(Phi, y, rcond=None)
    return float(np.mean((Phi @ theta - y) ** 2))


RNG = np.random.default_rng(0)
X = RNG.uniform(LO, HI, (120, 2))
Y = _truth(X)
X_TEST = RNG.uniform(LO, HI, (300, 2))
BUDGET = {"rules": 2, "seed": 0, "maxiter": 150, "popsize": 10}   # 80 members × 150 generations


@pytest.fixture(scope="module")
def hybrid():
    return fit_ts_fuzzy(X, Y, **BUDGET)


@pytest.fixture(scope="module")
def pure():
    return fit_ts_fuzzy(X, Y, consequents="de", **BUDGET)


def _r2(y: np.ndarray, y_hat: np.ndarray) -> float:
    return 1.0 - np.sum((y - y_hat) ** 2) / np.sum((y - y.mean()) ** 2)


def test_recovers_a_known_ts_model(hybrid):
    # Measured test R² 0.9999997 (MSE 6e-8 against Var(y) 0.28). DE's path depends on round-off through
    # its selections, so the bound leaves 1 - R² a 3000× margin.
    assert _r2(_truth(X_TEST), hybrid.predict(X_TEST)) > 0.999
    assert hybrid.mse == pytest.approx(np.mean((hybrid.predict(X) - Y) ** 2), rel=1e-9)
    assert isinstance(hybrid, Surrogate) and hybrid.differentiable
    assert hybrid.generations <= BUDGET["maxiter"] and hybrid.evaluations >= 80 * hybrid.generations


def test_initial_population_recomputed(hybrid):
    """The best of DE's initial population, rebuilt from the documented design (a seeded Latin hypercube
    over centres in [-1, 1] and widths in [0.1, 2]) with least-squares consequents."""
    lower = np.r_[np.full(4, -1.0), np.full(4, 0.1)]
    upper = np.r_[np.full(4, 1.0), np.full(4, 2.0)]
    members = lower + unit_points("latin_hypercube", 8, n=80, seed=0) * (upper - lower)
    Xn = Scaling.of(X).forward(X)
    best = min(_lse_mse(Xn, Y, v[:4].reshape(2, 2), v[4:].reshape(2, 2)) for v in members)
    assert hybrid.initial_mse == pytest.approx(best, rel=1e-9)   # two least-squares solvers, cond ≲ 1e3


def test_de_improves_on_its_initial_population(hybrid, pure):
    # DE's selection (Eq. 5.25) never loses its best member; measured: 0.011 → 6e-8 (premises by DE,
    # consequents by least squares) and 0.27 → 0.0058 (pure DE).
    for model in (hybrid, pure):
        assert model.mse < 0.2 * model.initial_mse


def test_not_worse_than_least_squares_at_fixed_premises(hybrid, pure):
    """Least squares alone at hand-placed premises (centres on the box's diagonal, half-range widths) is
    the baseline DE must beat; and pure DE's consequents cannot beat least squares at its own premises."""
    Xn = Scaling.of(X).forward(X)
    fixed = _lse_mse(Xn, Y, np.array([[-0.5, -0.5], [0.5, 0.5]]), np.full((2, 2), 0.5))
    assert hybrid.mse < 1e-3 * fixed      # measured: 6e-8 against 0.21
    assert pure.mse < fixed               # measured: 0.0058
    assert pure.mse >= _lse_mse(Xn, Y, pure.centres, pure.widths) * (1 - 1e-9)   # measured 0.0028
    # the better-conditioned variant wins at the same budget (measured 6e-8 against 0.0058)
    assert hybrid.mse < 1e-2 * pure.mse


def test_casadi_expression_and_gradient(hybrid):
    x = ca.MX.sym("x", 2)
    e = hybrid.expression([x[0], x[1]])
    f = ca.Function("f", [x], [e, ca.gradient(e, x)])
    pts = np.vstack([X_TEST[:10], [[-3.0, 40.0]]])   # and one point well outside the training box
    values = np.array([float(f(p)[0]) for p in pts])
    np.testing.assert_allclose(values, hybrid.predict(pts), rtol=0, atol=1e-12)   # measured 4e-16
    h = np.array([1e-6, 2.5e-6])   # central differences, ~1e-6 of each range: measured relative error 4e-10
    for p in pts[:5]:
        fd = (hybrid.predict(p + np.diag(h)) - hybrid.predict(p - np.diag(h))) / (2 * h)
        np.testing.assert_allclose(np.array(f(p)[1]).ravel(), fd, rtol=1e-6, atol=1e-8)


def test_deterministic_in_the_seed():
    a, b = (fit_ts_fuzzy(X, Y, rules=2, seed=3, maxiter=15, popsize=5) for _ in range(2))
    c = fit_ts_fuzzy(X, Y, rules=2, seed=4, maxiter=15, popsize=5)
    for field in ("centres", "widths", "consequents"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert a.mse == b.mse and a.mse != c.mse
    assert not np.array_equal(a.centres, c.centres)


@pytest.mark.parametrize("kwargs, match", [
    ({"rules": 0}, "rules = 0"),
    ({"consequents": "ga"}, "consequents = 'ga'"),
    ({"rules": 40, "consequents": "de"}, f"280 DE parameters for 40 rules on 2 inputs: allowed ≤ "
                                          f"{MAX_PARAMETERS}"),
    ({"rules": 41}, "allowed n ≥ 123"),
    ({"seed": -1}, "seed = -1"),
    ({"maxiter": 0}, "maxiter = 0"),
    ({"popsize": 0}, "popsize = 0"),
    ({"mutation": 0.0}, "mutation = 0.0"),
    ({"mutation": 2.5}, "mutation = 2.5"),
    ({"recombination": 1.5}, "recombination = 1.5"),
])
def test_refusals(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fit_ts_fuzzy(X, Y, **kwargs)


def test_refused_data(hybrid):
    with pytest.raises(ValueError, match="y has shape"):
        fit_ts_fuzzy(X, np.r_[Y[:-1], np.nan])
    with pytest.raises(ValueError, match=r"allowed a finite 2-D \(n, 2\)"):
        hybrid.predict(X[0])
    with pytest.raises(ValueError, match="3 input scalars"):
        hybrid.expression(list(ca.SX.sym("x", 3).elements()))
