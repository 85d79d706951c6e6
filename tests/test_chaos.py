"""Polynomial chaos (workbench.chaos): Ishigami closed forms, exact polynomials, chaospy, Monte Carlo,
explicit leave-one-out refits, bad input."""

from __future__ import annotations

import itertools
import math
import re
from statistics import NormalDist

import chaospy
import numpy as np
import pytest
import scipy.integrate
from numpy.polynomial import legendre

from workbench.chaos import chaos_design, fit_chaos, n_terms
from workbench.uncertainty import (
    JointDistribution,
    LogNormal,
    Normal,
    Truncated,
    Uniform,
    mean_estimate,
    sd_estimate,
)

A, B = 7.0, 0.1  # Ishigami constants


def _ishigami(X: np.ndarray) -> np.ndarray:
    return np.sin(X[:, 0]) + A * np.sin(X[:, 1]) ** 2 + B * X[:, 2] ** 4 * np.sin(X[:, 0])


def _ishigami_truncation_sd(order: int) -> float:
    """Standard deviation of what a total-degree-``order`` projection of the Ishigami function leaves
    out, by 60-point Gauss–Legendre quadrature (independent of chaospy).

    f = sin x₁ · g(x₃) + a sin² x₂ with g = 1 + b x₃⁴ = Σ_k g_k ψ_k(x₃) (k ≤ 4, ψ orthonormal
    Legendre on [−π, π]); the products ψ_j(x₁) ψ_k(x₃) and ψ_j(x₂) are orthonormal, so the neglected
    variance is Σ_k g_k² r(sin, order − k) + a² r(sin², order), r(h, p) the variance of h beyond
    degree p.
    """
    x, w = legendre.leggauss(60)
    w = w / 2.0  # the uniform probability measure on [-1, 1], i.e. on [-π, π] after t = πx
    t = np.pi * x
    psi = [legendre.legval(x, np.eye(k + 1)[k]) * math.sqrt(2 * k + 1) for k in range(order + 1)]

    def beyond(h: np.ndarray, p: int) -> float:
        return float(w @ h**2 - sum((w @ (h * psi[k])) ** 2 for k in range(p + 1)))

    g = 1.0 + B * t**4
    left = sum((w @ (g * psi[k])) ** 2 * beyond(np.sin(t), order - k) for k in range(5))
    return math.sqrt(left + A**2 * beyond(np.sin(t) ** 2, order))


def test_ishigami_mean_variance_and_sobol_indices():
    """Ishigami (uniform on [−π, π]³, a = 7, b = 0.1), order 12 (455 terms) on 1024 scrambled Sobol'
    points (seed 0), against the closed forms: mean a/2, V = a²/8 + bπ⁴/5 + b²π⁸/18 + 1/2,
    V₁ = (1 + bπ⁴/5)²/2, V₂ = a²/8, V₁₃ = b²π⁸(1/18 − 1/50), V₃ = 0 (Ishigami & Homma 1990; the
    closed forms as in Sudret 2008).

    Tolerance from the truncation error: the left-out part has standard deviation σ_r = 2.6e-4 at
    order 12 (Gauss–Legendre, :func:`_ishigami_truncation_sd`). Least squares aliases it into the
    kept coefficients, ‖δc‖ ≲ σ_r on a well-conditioned design, so |δ mean| ≤ σ_r,
    |δV| ≤ 2√V σ_r + σ_r² (Cauchy–Schwarz on Σc²) and |δS| ≤ 2σ_r/√V + |δV|/V ≈ 3e-4; measured
    1e-5, 3e-4 and 5e-6. The published four-digit values agree within their rounding, 5e-5, plus that.
    """
    order = 12
    joint = JointDistribution(("x1", "x2", "x3"), (Uniform(-np.pi, np.pi),) * 3)
    design = chaos_design(joint, order)
    assert design.points.shape == (1024, 3) and n_terms(3, order) == 455
    pce = fit_chaos(joint, design.points, _ishigami(design.points), order)
    V = A**2 / 8 + B * np.pi**4 / 5 + B**2 * np.pi**8 / 18 + 0.5
    V1, V2, V13 = 0.5 * (1 + B * np.pi**4 / 5) ** 2, A**2 / 8, B**2 * np.pi**8 * (1 / 18 - 1 / 50)
    sr = _ishigami_truncation_sd(order)
    assert 1e-4 < sr < 1e-3  # the error budget the tolerances below are built from
    dV = 2 * math.sqrt(V) * sr + sr**2
    assert pce.mean == pytest.approx(A / 2, abs=sr)
    assert pce.variance == pytest.approx(V, abs=dV)
    assert pce.sd == pytest.approx(math.sqrt(V), abs=dV / (2 * math.sqrt(V)))
    dS = 2 * sr / math.sqrt(V) + dV / V
    np.testing.assert_allclose(pce.first_order, np.array([V1, V2, 0.0]) / V, atol=dS)
    np.testing.assert_allclose(pce.total_order, np.array([V1 + V13, V2, V13]) / V, atol=dS)
    np.testing.assert_allclose(pce.first_order, [0.3139, 0.4424, 0.0], atol=5e-5 + dS)
    np.testing.assert_allclose(pce.total_order, [0.5576, 0.4424, 0.2437], atol=5e-5 + dS)
    # the leave-one-out error estimates the relative error of a prediction at new points: against
    # 20000 Monte Carlo points (seed 9) it is 2.1e-7 vs 5.6e-8 (LOO is pessimistic by the leverage
    # of a 2.25× oversampled design); assert within a factor 10 either way
    Xv = joint.sample(20000, seed=9)
    yv = _ishigami(Xv)
    assert 0.1 < pce.loo_error / (np.mean((pce.predict(Xv) - yv) ** 2) / np.var(yv)) < 10
    assert not pce.in_germ and pce.order == order and pce.terms.shape == (455, 3)


# ----------------------------------------------------------------------- a polynomial is reproduced
MONOMIALS = {(0, 0, 0): 1.0, (1, 0, 0): 2.0, (2, 1, 0): -1.0, (0, 0, 3): 0.5, (1, 0, 1): 1.0}
PHI = NormalDist()


def _polynomial(X: np.ndarray) -> np.ndarray:
    return sum(c * np.prod(X ** np.array(e), axis=1) for e, c in MONOMIALS.items())


def _raw_moments() -> list[list[float]]:
    """E x_jᵏ, k ≤ 6, of a ~ N(1, 0.5²), b ~ N(0, 1) truncated below at −0.5, c ~ LogNormal(1, 0.3),
    written out: normal by the binomial sum of central moments, lognormal exp(k²σ²/2), truncated
    normal by adaptive quadrature of its explicit density (error ≈ 1e-14)."""
    central = [math.prod(range(i - 1, 0, -2)) * 0.5**i if i % 2 == 0 else 0.0 for i in range(7)]  # (i−1)!! σⁱ
    normal = [sum(math.comb(k, i) * 1.0 ** (k - i) * central[i] for i in range(k + 1)) for k in range(7)]
    Z = 1 - PHI.cdf(-0.5)
    trunc = [scipy.integrate.quad(lambda x, k=k: x**k * PHI.pdf(x) / Z, -0.5, np.inf, epsabs=1e-14)[0]
             for k in range(7)]
    lognormal = [math.exp(0.5 * (k * 0.3) ** 2) for k in range(7)]
    return [normal, trunc, lognormal]


def test_a_polynomial_is_reproduced_by_a_chaos_of_its_degree():
    """f = 1 + 2a − a²b + 0.5c³ + ac (degree 3) with independent normal, truncated-normal and
    lognormal inputs: the order-3 expansion in the marginals' own polynomials is f itself.

    Predictions at 1000 new points equal f to round-off: atol 1e-10 (|f| ≲ 40, the basis matrix's
    condition number ≈ 6 on 64 points, eps·κ·|f| ≈ 5e-14; measured 2e-14). Mean and variance equal the exact
    moments of f from the inputs' raw moments (rtol 1e-9: the chaospy Stieltjes polynomials of the
    truncated and lognormal laws are orthonormal to ≈ 1e-13, the moments' quadrature to 1e-14), and
    the Sobol' indices are chaospy's own (fit_regression, Sens_m, Sens_t: a second implementation)
    on the same points (atol 1e-9).
    """
    joint = JointDistribution(("a", "b", "c"), (Normal(1.0, 0.5), Truncated(Normal(0.0, 1.0), lower=-0.5),
                                                LogNormal(1.0, 0.3)))
    design = chaos_design(joint, 3, seed=2)
    assert design.points.shape == (64, 3)  # 2 × 20 terms, rounded up to a power of two
    y = _polynomial(design.points)
    pce = fit_chaos(joint, design.points, y, 3)
    X = joint.sample(1000, seed=5)
    np.testing.assert_allclose(pce.predict(X), _polynomial(X), rtol=0, atol=1e-10)
    assert pce.loo_error < 1e-20  # exact fit: the residuals are round-off (≈ 1e-14 against var y ≈ 5)

    m = _raw_moments()
    mean = sum(c * np.prod([m[j][e[j]] for j in range(3)]) for e, c in MONOMIALS.items())
    second = sum(c1 * c2 * np.prod([m[j][e1[j] + e2[j]] for j in range(3)])
                 for (e1, c1), (e2, c2) in itertools.product(MONOMIALS.items(), repeat=2))
    assert pce.mean == pytest.approx(mean, rel=1e-9)
    assert pce.variance == pytest.approx(second - mean**2, rel=1e-9)

    dist = chaospy.J(chaospy.Normal(1.0, 0.5), chaospy.TruncNormal(-0.5, np.inf, 0.0, 1.0),
                     chaospy.LogNormal(0.0, 0.3))
    approx = chaospy.fit_regression(chaospy.generate_expansion(3, dist, normed=True), design.points.T, y)
    np.testing.assert_allclose(pce.first_order, chaospy.Sens_m(approx, dist), atol=1e-9)
    np.testing.assert_allclose(pce.total_order, chaospy.Sens_t(approx, dist), atol=1e-9)


# --------------------------------------------------------------------- correlated lognormal inputs
S1, S2, RHO = 0.3, 0.2, 0.6


def _correlated() -> tuple[JointDistribution, float, float]:
    """X₁ ~ LogNormal(2, 0.3), X₂ ~ LogNormal(5, 0.2), normal-space ρ = 0.6; y = X₁X₂ + X₁. In the
    germ, y = 10 exp(c₁Z₁ + c₂Z₂) + 2 exp(s₁Z₁), c₁ = s₁ + ρs₂, c₂ = s₂√(1 − ρ²), so the mean
    and sd are lognormal moments E X₁ᵃX₂ᵇ = exp(aμ₁ + bμ₂ + (a²s₁² + b²s₂² + 2abρs₁s₂)/2)."""
    joint = JointDistribution(("x1", "x2"), (LogNormal(2.0, S1), LogNormal(5.0, S2)), [[1, RHO], [RHO, 1]])
    mu1, mu2 = math.log(2.0), math.log(5.0)

    def moment(a: int, b: int) -> float:
        return math.exp(a * mu1 + b * mu2 + 0.5 * (a * a * S1**2 + b * b * S2**2 + 2 * a * b * RHO * S1 * S2))

    mean = moment(1, 1) + moment(1, 0)
    return joint, mean, math.sqrt(moment(2, 2) + 2 * moment(2, 1) + moment(2, 0) - mean**2)


def _product(X: np.ndarray) -> np.ndarray:
    return X[:, 0] * X[:, 1] + X[:, 0]


def _germ_coefficient(i: int, j: int) -> float:
    """The coefficient of He_i(Z₁)He_j(Z₂)/sqrt(i! j!) in y = 10 exp(c₁Z₁ + c₂Z₂) + 2 exp(s₁Z₁), from
    exp(cZ) = e^{c²/2} Σ_k cᵏ He_k(Z)/k!."""
    c1, c2 = S1 + RHO * S2, S2 * math.sqrt(1 - RHO**2)
    norm = math.sqrt(math.factorial(i) * math.factorial(j))
    value = 10 * math.exp((c1**2 + c2**2) / 2) * c1**i * c2**j / norm
    return value + (2 * math.exp(S1**2 / 2) * S1**i / math.sqrt(math.factorial(i)) if j == 0 else 0.0)


def test_chaos_of_correlated_lognormals_agrees_with_monte_carlo_and_the_closed_form():
    """Order 5 in the Gaussian germ (21 Hermite terms, 64 Sobol' points, seed 0) against 10⁵ Monte
    Carlo draws (seed 1): the PCE mean and sd lie inside the MC 99 % intervals (mean_estimate,
    sd_estimate; 99 % so that the check of two intervals fails by chance with probability ≤ 2 %).

    Against the closed form the error is the truncation's: y's Hermite coefficients beyond degree 5
    (:func:`_germ_coefficient`) have norm σ_r = 3.5e-3, and least squares aliases about that much into
    the kept ones: |δ mean| ≤ σ_r, |δ sd| ≤ σ_r + σ_r²/sd (measured 4e-4 and 1e-3), and each kept
    coefficient within 2σ_r of the exact one (largest error measured 2.7e-3, on He₂(Z₁)).
    """
    joint, mean, sd = _correlated()
    design = chaos_design(joint, 5)
    np.testing.assert_allclose(joint.from_germ(design.germ), design.points, rtol=1e-12)
    pce = fit_chaos(joint, design.points, _product(design.points), 5)
    assert pce.in_germ and design.points.shape == (64, 2)

    y = _product(joint.sample(100_000, seed=1))
    m, s = mean_estimate(y, 0.99), sd_estimate(y, 0.99)
    assert m.lower <= pce.mean <= m.upper
    assert s.lower <= pce.sd <= s.upper

    sr = math.sqrt(sum(_germ_coefficient(i, k - i) ** 2 for k in range(6, 40) for i in range(k + 1)))
    assert pce.mean == pytest.approx(mean, abs=sr)
    assert pce.sd == pytest.approx(sd, abs=sr + sr**2 / sd)
    exact = np.array([_germ_coefficient(*alpha) for alpha in pce.terms])
    np.testing.assert_allclose(pce.coefficients, exact, atol=2 * sr)


def test_germ_sobol_indices_of_correlated_inputs():
    """For correlated inputs the indices are those of the germ (Z₁ drives X₁ and part of X₂, Z₂ the
    rest of X₂). Closed forms from E[y | Z₁] = A e^{c₁Z₁} + 2 e^{s₁Z₁} with A = 10 e^{c₂²/2}, and
    E[y | Z₂] = 10 e^{c₁²/2} e^{c₂Z₂} + const: V₁ = A²e^{c₁²}(e^{c₁²} − 1) + 4e^{s₁²}(e^{s₁²} − 1)
    + 4A e^{(c₁² + s₁²)/2}(e^{c₁s₁} − 1), V₂ = 100 e^{c₁² + c₂²}(e^{c₂²} − 1), S_i = V_i/V and, with
    two variables, S₁ᵀ = 1 − S₂. Order 6 on 256 points (seed 3); the truncation σ_r = 5.9e-4
    (:func:`_germ_coefficient`) against sd 5.8 makes |δS| ≲ 2σ_r/sd ≈ 2e-4: atol 5e-4 (measured 8e-6)."""
    joint, _, sd = _correlated()
    design = chaos_design(joint, 6, n=256, seed=3)
    pce = fit_chaos(joint, design.points, _product(design.points), 6)
    c1, c2 = S1 + RHO * S2, S2 * math.sqrt(1 - RHO**2)
    Acoef = 10 * math.exp(c2**2 / 2)
    V1 = (Acoef**2 * math.exp(c1**2) * math.expm1(c1**2) + 4 * math.exp(S1**2) * math.expm1(S1**2)
          + 4 * Acoef * math.exp((c1**2 + S1**2) / 2) * math.expm1(c1 * S1))
    V2 = 100 * math.exp(c1**2 + c2**2) * math.expm1(c2**2)
    V = sd**2
    np.testing.assert_allclose(pce.first_order, [V1 / V, V2 / V], atol=5e-4)
    np.testing.assert_allclose(pce.total_order, [1 - V2 / V, 1 - V1 / V], atol=5e-4)


# ------------------------------------------------------------------------------ leave-one-out error
def test_leave_one_out_error_equals_explicit_refits():
    """ε_LOO from the leverages against 16 explicit refits, each on the other 15 points, predicting
    the one left out (order 2 in two inputs, 6 terms, 16 Latin-hypercube points, seed 4,
    y = exp(x₁) sin(3x₂) so the fit is not exact). Same least squares two ways on a well-conditioned
    basis (κ ≈ 2): rtol 1e-8."""
    joint = JointDistribution(("x1", "x2"), (Uniform(0.0, 1.0), Normal(0.0, 1.0)))
    X = chaos_design(joint, 2, n=16, seed=4, method="latin_hypercube").points
    y = np.exp(X[:, 0]) * np.sin(3 * X[:, 1])
    pce = fit_chaos(joint, X, y, 2)
    keep = ~np.eye(16, dtype=bool)
    loo = np.array([y[i] - fit_chaos(joint, X[keep[i]], y[keep[i]], 2).predict(X[i:i + 1])[0]
                    for i in range(16)])
    assert pce.loo_error == pytest.approx(np.mean(loo**2) / np.var(y, ddof=1), rel=1e-8)
    assert pce.loo_error > 0.01  # an inexact fit (ε_LOO = 5.7), so not two round-off numbers compared


# ---------------------------------------------------------------------------------------- bad input
IND = JointDistribution(("a", "b"), (Uniform(0.0, 1.0), Normal(0.0, 1.0)))
X16 = IND.sample(16, seed=0)


@pytest.mark.parametrize("call,message", [
    (lambda: fit_chaos(IND, X16[:10], np.ones(10), 2),
     "10 points for 6 terms (order 2, 2 inputs); least squares needs at least 2 × 6 = 12"),
    (lambda: chaos_design(IND, 2, n=8), "needs at least 2 × 6 = 12"),
    (lambda: fit_chaos(IND, X16, np.ones(16), 0), "order must be an integer ≥ 1, got 0"),
    (lambda: fit_chaos(IND, X16, np.ones(15), 2), "y has shape (15,)"),
    (lambda: fit_chaos(IND, X16, np.full(16, np.nan), 2), "allowed finite values"),
    (lambda: fit_chaos(IND, X16[:, :1], np.ones(16), 2), "allowed a finite (n, 2) array"),
    (lambda: fit_chaos(IND, X16 + [2.0, 0.0], np.ones(16), 2), "a has values outside its support [0, 1]"),
    (lambda: fit_chaos(IND, np.ones((16, 2)) * 0.5, np.ones(16), 2), "rank-deficient"),
    (lambda: chaos_design(IND, 2, method="grid"), "not one of mc, sobol"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)
