"""Uncertain inputs and estimates (workbench.uncertainty): closed forms, scipy, coverage, bad input."""

from __future__ import annotations

import math
import re
from statistics import NormalDist

import numpy as np
import pytest
import scipy.integrate
import scipy.stats

from workbench.uncertainty import (
    JointDistribution,
    LogNormal,
    Normal,
    Truncated,
    Uniform,
    convergence,
    marginal,
    mean_estimate,
    probability_estimate,
    quantile_estimate,
    replicated_mean_estimate,
    sd_estimate,
)

PHI = NormalDist()  # the standard normal of the standard library: a reference independent of scipy
U = np.array([1e-9, 0.01, 0.3, 0.5, 0.77, 0.99, 1 - 1e-9])


# ------------------------------------------------------------------------------------------ marginals
def test_normal_lognormal_uniform_against_closed_forms():
    """ppf, cdf, mean and sd against the textbook formulas (statistics.NormalDist for Φ, Φ⁻¹).

    Both sides are a few correctly rounded operations on the same numbers: rtol 1e-12 (the tails at
    u = 1e-9 carry the condition of Φ⁻¹ there, |z Φ⁻¹'| ≈ 6, still far below 1e-12 / eps).
    """
    z = np.array([PHI.inv_cdf(u) for u in U])
    n = Normal(mean=2.5, sd=0.4)
    np.testing.assert_allclose(n.ppf(U), 2.5 + 0.4 * z, rtol=1e-12)
    np.testing.assert_allclose(n.cdf(2.5 + 0.4 * z), U, rtol=1e-12)
    assert (n.mean, n.sd, n.support) == (2.5, 0.4, (-math.inf, math.inf))

    ln = LogNormal(median=3.0, log_sd=0.5)
    np.testing.assert_allclose(ln.ppf(U), 3.0 * np.exp(0.5 * z), rtol=1e-12)
    np.testing.assert_allclose(ln.cdf(3.0 * np.exp(0.5 * z)), U, rtol=1e-12)
    assert ln.mean == pytest.approx(3.0 * math.exp(0.125), rel=1e-14)
    assert ln.sd == pytest.approx(math.sqrt(math.expm1(0.25) * math.exp(2 * math.log(3.0) + 0.25)), rel=1e-13)
    assert ln.cdf(np.array([-1.0, 0.0])).tolist() == [0.0, 0.0] and ln.support == (0.0, math.inf)
    # mean and coefficient of variation: the same lognormal written the other way round
    m = LogNormal.from_mean_cv(mean=1200.0, cv=0.15)
    assert (m.mean, m.sd / m.mean) == (pytest.approx(1200.0, rel=1e-14), pytest.approx(0.15, rel=1e-13))

    u = Uniform(lower=-1.0, upper=3.0)
    np.testing.assert_allclose(u.ppf(U), -1.0 + 4.0 * U, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(u.cdf(np.array([-2.0, 0.0, 3.5])), [0.0, 0.25, 1.0], rtol=1e-15)
    assert (u.mean, u.sd, u.support) == (1.0, pytest.approx(4.0 / math.sqrt(12.0), rel=1e-15), (-1.0, 3.0))


@pytest.mark.parametrize("lower,upper", [(0.0, None), (None, 1.2), (-0.5, 2.0), (4.0, None)])
def test_truncated_normal_moments_from_the_mills_ratio(lower, upper):
    """Truncated N(1, 0.8²): mean μ + σ(φ(α) − φ(β))/Z and variance
    σ²[1 + (αφ(α) − βφ(β))/Z − ((φ(α) − φ(β))/Z)²], Z = Φ(β) − Φ(α) (Johnson, Kotz & Balakrishnan
    1994, Ch. 13), with the standard library's Φ; the cdf is (Φ((x−μ)/σ) − Φ(α))/Z.

    (4, None) cuts 3.75 σ above the mean (Z = 9e-5), where the formula loses ~ 4 digits to
    cancellation in Z and in the variance bracket: rtol 1e-9 everywhere (1e-12 × 1e3 headroom).
    """
    mu, sigma = 1.0, 0.8
    t = Truncated(Normal(mu, sigma), lower=lower, upper=upper)
    a = -math.inf if lower is None else (lower - mu) / sigma
    b = math.inf if upper is None else (upper - mu) / sigma

    def phi(x: float) -> float:
        return 0.0 if math.isinf(x) else PHI.pdf(x)

    Z = PHI.cdf(b) - PHI.cdf(a) if a < 0 else (1 - PHI.cdf(a)) - (1 - PHI.cdf(b))
    r = (phi(a) - phi(b)) / Z
    xa = 0.0 if math.isinf(a) else a * phi(a)
    xb = 0.0 if math.isinf(b) else b * phi(b)
    assert t.mean == pytest.approx(mu + sigma * r, rel=1e-9)
    assert t.sd == pytest.approx(sigma * math.sqrt(1 + (xa - xb) / Z - r * r), rel=1e-9)
    assert t.support == (-math.inf if lower is None else lower, math.inf if upper is None else upper)
    x = t.ppf(U[1:-1])
    cdf = np.array([(PHI.cdf((v - mu) / sigma) - PHI.cdf(a)) / Z for v in x]) if a < 0 else \
        np.array([((1 - PHI.cdf(a)) - (1 - PHI.cdf((v - mu) / sigma))) / Z for v in x])
    np.testing.assert_allclose(cdf, U[1:-1], rtol=1e-9)


def test_truncated_lognormal_moments_against_quadrature():
    """Truncated LogNormal(median 2, log_sd 0.6) to [1, 5]: mean and sd against adaptive quadrature
    (scipy.integrate.quad, absolute error ≈ 1e-13 here) of x·f(x), x²·f(x) with the density written
    out, f(x) = φ((ln x − ln 2)/0.6) / (0.6 x Z); rtol 1e-9 leaves room for the quadrature error."""
    t = Truncated(LogNormal(2.0, 0.6), lower=1.0, upper=5.0)
    za, zb = math.log(1.0 / 2.0) / 0.6, math.log(5.0 / 2.0) / 0.6
    Z = PHI.cdf(zb) - PHI.cdf(za)

    def f(x: float) -> float:
        return PHI.pdf(math.log(x / 2.0) / 0.6) / (0.6 * x * Z)

    m1 = scipy.integrate.quad(lambda x: x * f(x), 1.0, 5.0, epsabs=1e-14)[0]
    m2 = scipy.integrate.quad(lambda x: x * x * f(x), 1.0, 5.0, epsabs=1e-14)[0]
    assert t.mean == pytest.approx(m1, rel=1e-9)
    assert t.sd == pytest.approx(math.sqrt(m2 - m1 * m1), rel=1e-9)
    assert t.pdf(np.array([2.0]))[0] == pytest.approx(f(2.0), rel=1e-12)  # same formula: round-off
    assert t.cdf(np.array([0.5, 5.5])).tolist() == [0.0, 1.0] and t.support == (1.0, 5.0)


def test_nataf_maps_are_accurate_in_both_tails():
    """from_normal(z) = F⁻¹(Φ(z)) through the survival function above the median: a Normal gives
    mean + sd·z and a LogNormal median·exp(log_sd·z) even at z = ±30, where Φ(30) rounds to 1 and a
    plain ppf(Φ(z)) would give inf (rtol 1e-12: a few rounded operations); to_normal inverts it.

    For a law with a finite upper end the round trip is limited by the spacing of doubles next to
    that end: at z = 6 the tail Φ(−6) = 1e-9 is resolved to 2e-16/1e-9, a z error ≈ 4e-8; atol 1e-6.
    """
    z = np.array([-30.0, -8.0, -1.0, 0.0, 0.5, 8.0, 30.0])
    np.testing.assert_allclose(Normal(5.0, 2.0).from_normal(z), 5.0 + 2.0 * z, rtol=1e-12)
    np.testing.assert_allclose(LogNormal(3.0, 0.2).from_normal(z), 3.0 * np.exp(0.2 * z), rtol=1e-12)
    for m in (Normal(5.0, 2.0), LogNormal(3.0, 0.2)):
        np.testing.assert_allclose(m.to_normal(m.from_normal(z)), z, rtol=1e-12)
    inner = np.linspace(-6.0, 6.0, 25)
    for m in (Uniform(0.0, 2.0), Truncated(Normal(0, 1), lower=-1), Truncated(LogNormal(1, 1), 0.5, 3.0)):
        np.testing.assert_allclose(m.to_normal(m.from_normal(inner)), inner, atol=1e-6)


def test_marginal_from_keyword_values():
    """What a spec table gives: a kind and SI keyword values; a lognormal by mean and coefficient of
    variation has that mean and sd = cv·mean (closed form, rtol 1e-13: log/exp round-off), and bounds
    make a normal or lognormal Truncated (its mean above the base's when cut from below)."""
    assert marginal("normal", mean=1.0, sd=2.0) == Normal(1.0, 2.0)
    assert marginal("uniform", lower=0.0, upper=5.0) == Uniform(0.0, 5.0)
    m = marginal("lognormal", mean=800.0, cv=0.25)
    assert (m.mean, m.sd) == (pytest.approx(800.0, rel=1e-13), pytest.approx(200.0, rel=1e-13))
    assert marginal("lognormal", median=2.0, log_sd=0.1) == LogNormal(2.0, 0.1)
    t = marginal("normal", mean=1.0, sd=1.0, lower=0.0)
    assert t == Truncated(Normal(1.0, 1.0), lower=0.0) and t.mean > 1.0


# ----------------------------------------------------------------------------------- joint sampling
@pytest.mark.parametrize("method", ["mc", "sobol", "latin_hypercube"])
def test_sampled_correlation_of_a_correlated_normal_pair(method):
    """Two normals with normal-space (hence Pearson) correlation 0.6, 2¹⁴ points: the sample
    correlation's standard error is (1 − ρ²)/√n = 0.0050; tolerance 4 SE = 0.020 (seed 3; QMC and
    LHS points are at least as accurate as independent ones for this smooth statistic)."""
    rho, n = 0.6, 2**14
    joint = JointDistribution(("a", "b"), (Normal(10.0, 2.0), Normal(-1.0, 0.5)), [[1.0, rho], [rho, 1.0]])
    X = joint.sample(n, method=method, seed=3)
    assert X.shape == (n, 2)
    assert np.corrcoef(X.T)[0, 1] == pytest.approx(rho, abs=4 * (1 - rho**2) / math.sqrt(n))
    # the marginals are untouched by the copula: means within 4 standard errors sd/√n
    assert np.all(np.abs(X.mean(axis=0) - [10.0, -1.0]) <= 4 * np.array([2.0, 0.5]) / math.sqrt(n))


def test_from_unit_clips_the_cube_faces():
    """Unit points at exactly 0 and 1 give finite physical values for unbounded marginals (clipped to
    Φ⁻¹(2⁻⁵³) = −8.2) and the support's ends for bounded ones (Uniform: within 1e-15 of them)."""
    joint = JointDistribution(("a", "b"), (Normal(0.0, 1.0), Uniform(2.0, 4.0)))
    X = joint.from_unit(np.array([[0.0, 0.0], [1.0, 1.0]]))
    assert np.isfinite(X).all()
    assert X[0, 0] == pytest.approx(PHI.inv_cdf(2.0**-53), rel=1e-12)
    np.testing.assert_allclose(X[:, 1], [2.0, 4.0], atol=1e-14)


@pytest.mark.parametrize("s1,s2,rho", [(0.4, 0.8, 0.7), (1.0, 0.3, -0.5), (0.6, 0.6, 0.95)])
def test_pearson_correlation_of_two_lognormals_matches_the_closed_form(s1, s2, rho):
    """Nataf: normal-space ρ gives Pearson ρ_X = (exp(ρσ₁σ₂) − 1)/sqrt((exp σ₁² − 1)(exp σ₂² − 1)).
    The 64-point Gauss–Hermite rule integrates exp(c z) with error ~ c¹²⁸/128!, nil for |c| ≤ 2;
    what is left is rounding in the covariance sum: rtol 1e-9."""
    joint = JointDistribution(("a", "b"), (LogNormal(1.0, s1), LogNormal(50.0, s2)), [[1, rho], [rho, 1]])
    expected = math.expm1(rho * s1 * s2) / math.sqrt(math.expm1(s1**2) * math.expm1(s2**2))
    R = joint.pearson_correlation()
    assert R[0, 1] == pytest.approx(expected, rel=1e-9) and R[0, 0] == 1.0
    assert abs(R[0, 1]) < abs(rho)  # the physical correlation is weaker than the normal-space one


def test_pearson_correlation_of_a_mixed_pair_matches_a_large_sample():
    """Uniform × truncated lognormal, normal-space ρ = 0.8 (no closed form): the quadrature value
    against the correlation of 2¹⁸ Monte Carlo points (seed 11), standard error (1 − ρ_X²)/√n ≤ 0.002;
    tolerance 4 SE = 0.008."""
    joint = JointDistribution(("u", "t"), (Uniform(0.0, 1.0), Truncated(LogNormal(1.0, 0.7), upper=2.5)),
                              [[1.0, 0.8], [0.8, 1.0]])
    R = joint.pearson_correlation()
    X = joint.sample(2**18, seed=11)
    assert R[0, 1] == pytest.approx(np.corrcoef(X.T)[0, 1], abs=4 * (1 - R[0, 1] ** 2) / 2**9)


def test_germ_round_trip():
    """to_germ inverts from_germ (a correlated triple with a truncated marginal): 1e-9 absolute in
    z, the conditioning of Φ⁻¹∘F near |z| = 4 times the Cholesky solve (κ(L) ≈ 6) on round-off."""
    marginals = (Normal(0, 1), LogNormal(2, 0.3), Truncated(Normal(0, 1), 0.0))
    joint = JointDistribution(("a", "b", "c"), marginals, [[1, 0.5, 0.2], [0.5, 1, -0.3], [0.2, -0.3, 1]])
    Z = np.random.default_rng(2).standard_normal((500, 3))
    np.testing.assert_allclose(joint.to_germ(joint.from_germ(Z)), Z, atol=1e-9)


# ------------------------------------------------------------------------------------------ estimates
def test_mean_interval_coverage_is_95_percent():
    """2000 samples of 20 uniforms (seed 5): the 95 % t interval covers 0.5 in a fraction whose
    binomial standard error is sqrt(0.95·0.05/2000) = 0.0049; tolerance 4 SE = 0.0195 (the t
    interval is near exact for a uniform at n = 20: kurtosis 1.8, no skew)."""
    Y = np.random.default_rng(5).uniform(0.0, 1.0, (2000, 20))
    covered = [e.lower <= 0.5 <= e.upper for e in map(mean_estimate, Y)]
    assert np.mean(covered) == pytest.approx(0.95, abs=0.0195)
    e = mean_estimate(Y[0], confidence=0.9)  # and the interval is scipy's t interval
    ref = scipy.stats.t.interval(0.9, 19, loc=Y[0].mean(), scale=scipy.stats.sem(Y[0]))
    assert (e.lower, e.upper) == (pytest.approx(ref[0], rel=1e-12), pytest.approx(ref[1], rel=1e-12))


def test_sd_interval_coverage_for_normal_and_heavy_tailed_data():
    """Coverage of the 95 % sd interval over 2000 samples each (seed 4); SE of a coverage 0.0049.

    Normal data, n = 100: within 4 SE = 0.0195 of 0.95. Exponential data (kurtosis 9), n = 4000:
    the kurtosis-corrected interval is asymptotic, within 4 SE + 0.01 (its remaining bias at this n,
    O(1/√n) from estimating κ) of 0.95, while the normal-theory χ² interval on the same samples
    covers only ≈ 0.69 (its variance assumes κ = 3): assert below 0.75.
    """
    rng = np.random.default_rng(4)
    normal = rng.normal(3.0, 2.0, (2000, 100))
    assert np.mean([e.lower <= 2.0 <= e.upper for e in map(sd_estimate, normal)]) == \
        pytest.approx(0.95, abs=0.0195)
    expo = rng.exponential(1.0, (2000, 4000))
    assert np.mean([e.lower <= 1.0 <= e.upper for e in map(sd_estimate, expo)]) == \
        pytest.approx(0.95, abs=0.0295)
    n, s2 = expo.shape[1], expo.var(axis=1, ddof=1)
    chi_lo = np.sqrt((n - 1) * s2 / scipy.stats.chi2.ppf(0.975, n - 1))
    chi_hi = np.sqrt((n - 1) * s2 / scipy.stats.chi2.ppf(0.025, n - 1))
    assert np.mean((chi_lo <= 1.0) & (1.0 <= chi_hi)) < 0.75


@pytest.mark.parametrize("n", [20, 200])
@pytest.mark.parametrize("q", [0.05, 0.5, 0.95])
def test_quantile_interval_is_scipys_order_statistic_interval(n, q):
    """The bounds are the order statistics scipy.stats.quantile_test picks (an independent
    implementation of the same binomial ranks; scipy writes nan where we write ∓inf: no rank
    exists at that n); the point value is numpy.quantile."""
    y = np.random.default_rng(int(100 * q) + n).lognormal(0.0, 1.0, n)
    e = quantile_estimate(y, q, confidence=0.95)
    ref = scipy.stats.quantile_test(y, q=0.0, p=q).confidence_interval(0.95)
    assert e.lower == (ref.low if np.isfinite(ref.low) else -math.inf)
    assert e.upper == (ref.high if np.isfinite(ref.high) else math.inf)
    assert e.value == np.quantile(y, q)


def test_quantile_interval_covers_the_true_quantile():
    """The 0.9 quantile of a standard exponential, −ln 0.1, from 1000 samples of 100 (seed 9): the
    order-statistic interval covers with probability at least 0.95 (exact ranks: 0.9561 at n = 100);
    tolerance 4 binomial SE = 4·sqrt(0.95·0.05/1000) = 0.028 below 0.95."""
    truth = -math.log(0.1)
    Y = np.random.default_rng(9).exponential(1.0, (1000, 100))
    covered = [e.lower <= truth <= e.upper for e in (quantile_estimate(y, 0.9) for y in Y)]
    assert np.mean(covered) >= 0.95 - 0.028


@pytest.mark.parametrize("k,n", [(0, 50), (1, 50), (17, 50), (49, 50), (50, 50), (0, 10000), (3, 10000)])
def test_probability_intervals_match_scipy_binomtest(k, n):
    """Wilson and Clopper–Pearson against scipy.stats.binomtest(k, n).proportion_ci ('wilson',
    'exact'); closed form vs scipy's: rtol 1e-9 (CP: two beta quantiles, scipy solves them its own
    way); and the ends: [0, u] at k = 0, [l, 1] at k = n."""
    ref = scipy.stats.binomtest(k, n)
    for method, name in (("wilson", "wilson"), ("clopper_pearson", "exact")):
        e = probability_estimate(k, n, 0.95, method=method)
        ci = ref.proportion_ci(0.95, method=name)
        assert e.value == k / n
        assert e.lower == pytest.approx(ci.low, rel=1e-9, abs=1e-15)
        assert e.upper == pytest.approx(ci.high, rel=1e-9)
        assert (e.lower == 0.0) == (k == 0) and (e.upper == 1.0) == (k == n)


def _exponential_of_normals() -> tuple[JointDistribution, np.ndarray, float]:
    joint = JointDistribution(("a", "b", "c"), (Normal(1.0, 0.5), Normal(-1.0, 0.3), Normal(0.0, 1.0)))
    c = np.array([0.5, 1.0, 0.3])
    exact = math.exp(c @ [1.0, -1.0, 0.0] + 0.5 * np.sum((c * [0.5, 0.3, 1.0]) ** 2))  # E exp(cᵀX)
    return joint, c, exact


def test_qmc_error_is_smaller_than_monte_carlo_at_equal_n():
    """E exp(cᵀX) for three normals (lognormal mean, closed form), n = 1024, 20 seeds each (0–19):
    root-mean-square error of scrambled Sobol' 3.8e-4 vs Monte Carlo 1.2e-2, a factor 30 (measured);
    assert at least 10 (the 20-seed RMS estimates are each good to ≈ 16 %)."""
    joint, c, exact = _exponential_of_normals()
    rms = {m: math.sqrt(np.mean([(np.exp(joint.sample(1024, m, s) @ c).mean() - exact) ** 2
                                 for s in range(20)])) for m in ("mc", "sobol")}
    assert rms["sobol"] * 10 < rms["mc"]


def test_replicated_qmc_mean_interval_covers():
    """200 repetitions (seeds 0–999) of R = 5 Sobol' scrambles of 256 points each: the t interval over
    replicate means covers the exact mean with probability ≈ 0.95 (Owen 1997); binomial SE 0.0154,
    tolerance 4 SE = 0.062. It is also the t interval of the five means (scipy, rtol 1e-12)."""
    joint, c, exact = _exponential_of_normals()
    R, covered = 5, []
    for k in range(200):
        reps = np.array([np.exp(joint.sample(256, "sobol", k * R + r) @ c) for r in range(R)])
        e = replicated_mean_estimate(reps)
        covered.append(e.lower <= exact <= e.upper)
    assert np.mean(covered) == pytest.approx(0.95, abs=0.062)
    means = reps.mean(axis=1)
    ref = scipy.stats.t.interval(0.95, R - 1, loc=means.mean(), scale=scipy.stats.sem(means))
    assert (e.lower, e.upper) == (pytest.approx(ref[0], rel=1e-12), pytest.approx(ref[1], rel=1e-12))


def test_convergence_intervals_contain_the_truth_and_shrink_like_one_over_root_n():
    """2¹⁶ lognormal values (seed 8; mean, sd and quantiles in closed form) at sizes 256 … 65536:
    every 99.9 % interval contains its true value (15 intervals: P(any miss) ≤ 1.5 %, and the
    quantile intervals are conservative), and the mean interval's width falls by √256 = 16 from
    the first to the last size within 15 % (the ratio of two sample sd's at n = 256 and 65536)."""
    m = LogNormal(2.0, 0.5)
    y = m.ppf(np.random.default_rng(8).uniform(size=2**16))
    levels = (0.05, 0.5, 0.95)
    points = convergence(y, [256, 4096, 65536], quantiles=levels, confidence=0.999)
    assert [p.n for p in points] == [256, 4096, 65536]
    for p in points:
        assert p.quantile_levels == levels and p.mean.confidence == 0.999
        assert p.mean.lower <= m.mean <= p.mean.upper
        assert p.sd.lower <= m.sd <= p.sd.upper
        for q, e in zip(levels, p.quantiles):
            assert e.lower <= 2.0 * math.exp(0.5 * PHI.inv_cdf(q)) <= e.upper
    width = [p.mean.upper - p.mean.lower for p in points]
    assert width[0] / width[-1] == pytest.approx(16.0, rel=0.15)


# ---------------------------------------------------------------------------------------- bad input
R3_NOT_PD = [[1.0, 0.9, -0.9], [0.9, 1.0, 0.9], [-0.9, 0.9, 1.0]]
N01 = Normal(0.0, 1.0)


@pytest.mark.parametrize("call,message", [
    (lambda: Normal(0.0, -1.0), "Normal: sd must be > 0, got -1"),
    (lambda: Normal(math.nan, 1.0), "Normal: mean must be a finite number"),
    (lambda: LogNormal(-2.0, 0.1), "LogNormal: median must be > 0"),
    (lambda: LogNormal.from_mean_cv(1.0, 0.0), "LogNormal: cv must be > 0, got 0"),
    (lambda: Uniform(1.0, 1.0), "Uniform: lower must be < upper"),
    (lambda: Truncated(N01), "give lower, upper or both"),
    (lambda: Truncated(N01, lower=2.0, upper=1.0), "lower must be < upper"),
    (lambda: Truncated(N01, lower=9.0), "keeps probability"),
    (lambda: Truncated(LogNormal(1.0, 0.5), lower=-1.0), "outside the support (0, inf)"),
    (lambda: Truncated(Uniform(0.0, 1.0), lower=0.5), "base must be a Normal or LogNormal"),
    (lambda: JointDistribution(("a", "b", "c"), (N01,) * 3, R3_NOT_PD), "positive definite"),
    (lambda: JointDistribution(("a", "b"), (N01,) * 2, [[1.0, 0.2], [0.3, 1.0]]), "symmetric"),
    (lambda: JointDistribution(("a", "b"), (N01,) * 2, [[2.0, 0.2], [0.2, 1.0]]), "unit diagonal"),
    (lambda: JointDistribution(("a", "b"), (N01,) * 2, [[1.0, 1.5], [1.5, 1.0]]), "in [-1, 1]"),
    (lambda: JointDistribution(("a", "b"), (N01,) * 2, np.eye(3)), "allowed 2×2"),
    (lambda: JointDistribution(("a", "b"), (N01,) * 2, np.ones((2, 3))), "square"),
    (lambda: JointDistribution(("a", "a"), (N01,) * 2), "distinct"),
    (lambda: JointDistribution(("a", "b"), (N01,)), "1 marginals for 2 names"),
    (lambda: JointDistribution(("a",), (N01,)).sample(8, method="random"), "not one of mc, sobol"),
    (lambda: JointDistribution(("a",), (N01,)).sample(100, method="sobol"), "power of two"),
    (lambda: JointDistribution(("a",), (N01,)).from_unit([[1.5]]), "must lie in [0, 1]"),
    (lambda: JointDistribution(("a",), (LogNormal(1, 1),)).to_germ([[-1.0]]), "outside the support"),
    (lambda: mean_estimate([1.0]), "at least 2 values"),
    (lambda: sd_estimate([1.0, 2.0, math.inf, 4.0]), "finite 1-D array"),
    (lambda: quantile_estimate([1.0, 2.0], 1.0), "q must be in (0, 1)"),
    (lambda: probability_estimate(5, 3), "0 ≤ count ≤ n"),
    (lambda: probability_estimate(1, 3, method="agresti"), "not one of wilson, clopper_pearson"),
    (lambda: mean_estimate([1.0, 2.0], confidence=95), "confidence must be in (0, 1)"),
    (lambda: replicated_mean_estimate([[1.0, 2.0]]), "R ≥ 2"),
    (lambda: convergence(np.arange(10.0), [2, 8]), "sizes must be integers in [4, 10]"),
    (lambda: marginal("gamma", shape=2.0), "distribution 'gamma' is not one of normal, lognormal, uniform"),
    (lambda: marginal("lognormal", mean=1.0, sd=0.2),
     "lognormal takes (median, log_sd) or (mean, cv), optionally lower and upper; got mean, sd"),
    (lambda: marginal("uniform", lower=0.0), "uniform takes (lower, upper); got lower"),
    (lambda: marginal("normal", mean=0.0, sd=0.0), "Normal: sd must be > 0, got 0"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)
