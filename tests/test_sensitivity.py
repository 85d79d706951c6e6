"""Global sensitivity analysis against closed forms.

Sobol' indices: the Ishigami function (Ishigami & Homma 1990) and Sobol's g-function (Saltelli & Sobol'
1995), whose indices follow from their ANOVA decompositions, and a linear model, whose indices are
``c_i² / Σ c_j²``. The bootstrap intervals are checked for coverage on independent points (where the
bootstrap's model holds) and on the scrambled Sobol' base. Morris: a linear model, whose elementary
effects are its slopes exactly, and the Ishigami function, whose ``μ*`` and ``σ`` on the Morris grid are
finite sums computed here by enumerating the grid. Saltelli's layout and the Morris statistics are also
compared with SALib's own sampler and analyser (independent code paths).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.stats import binom

from workbench.sensitivity import morris_design, morris_effects, sobol_design, sobol_indices

A, B = 7.0, 0.1   # the usual Ishigami constants (Ishigami & Homma 1990)


def ishigami(U: np.ndarray) -> np.ndarray:
    """``sin x1 + a sin² x2 + b x3⁴ sin x1`` with ``x = −π + 2π u`` uniform on ``[−π, π]^3``."""
    x = -np.pi + 2.0 * np.pi * U
    return np.sin(x[:, 0]) + A * np.sin(x[:, 1]) ** 2 + B * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_indices() -> tuple[np.ndarray, np.ndarray, float]:
    """Analytic (S1, ST, V) from the ANOVA terms V1, V2, V13 (V3 = V12 = V23 = V123 = 0)."""
    v1 = 0.5 * (1.0 + B * np.pi ** 4 / 5.0) ** 2
    v2 = A ** 2 / 8.0
    v13 = B ** 2 * np.pi ** 8 * (1.0 / 18.0 - 1.0 / 50.0)
    v = A ** 2 / 8.0 + B * np.pi ** 4 / 5.0 + B ** 2 * np.pi ** 8 / 18.0 + 0.5
    assert v == pytest.approx(v1 + v2 + v13, rel=1e-14)   # the closed form is the sum of its terms
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v, v


G_A = np.array([0.0, 1.0, 4.5, 9.0, 99.0, 99.0])   # Saltelli & Sobol' (1995): important to negligible


def g_function(U: np.ndarray) -> np.ndarray:
    """Sobol's g-function ``∏ (|4 u_i − 2| + a_i) / (1 + a_i)`` on ``[0, 1]^6``."""
    return np.prod((np.abs(4.0 * U - 2.0) + G_A) / (1.0 + G_A), axis=1)


def g_indices() -> tuple[np.ndarray, np.ndarray]:
    """``V_i = 1 / (3 (1 + a_i)²)``, ``V = ∏ (1 + V_i) − 1``, ``S_Ti = V_i ∏_{j≠i} (1 + V_j) / V``."""
    vi = 1.0 / (3.0 * (1.0 + G_A) ** 2)
    v = np.prod(1.0 + vi) - 1.0
    return vi / v, vi * np.prod(1.0 + vi) / (1.0 + vi) / v


def inside(value: np.ndarray, ci: np.ndarray, slack: float = 0.0) -> np.ndarray:
    return (ci[:, 0] - slack <= value) & (value <= ci[:, 1] + slack)


def independent_layout(d: int, n: int, seed: int) -> np.ndarray:
    """Saltelli's layout (A, A_B^1 … A_B^d, B per base point) on independent uniform points, built here
    from its definition: the case the bootstrap models exactly."""
    base = np.random.default_rng(seed).random((n, 2 * d))
    a, b = base[:, :d], base[:, d:]
    rows = [a] + [np.where(np.arange(d) == i, b, a) for i in range(d)] + [b]
    return np.stack(rows, axis=1).reshape(-1, d)


# ----------------------------------------------------------------------------------------- designs


def test_the_sobol_design_is_saltellis_layout_row_for_row_as_salib_draws_it():
    from SALib.sample import sobol as salib_sobol

    d, n = 4, 32
    X = sobol_design(d, n, seed=7)
    problem = {"num_vars": d, "names": list("abcd"), "bounds": [[0.0, 1.0]] * d}
    reference = salib_sobol.sample(problem, n, calc_second_order=False, seed=7)
    assert X.shape == (n * (d + 2), d) and ((X >= 0) & (X < 1)).all()
    assert np.array_equal(X, reference)   # exact: the same Sobol' points copied, scaled by 1 and 0
    blocks = X.reshape(n, d + 2, d)
    a, b = blocks[:, 0], blocks[:, -1]
    for i in range(d):   # A_B^i is A with column i from B
        assert np.array_equal(blocks[:, 1 + i], np.where(np.arange(d) == i, b, a))


def test_the_morris_design_moves_each_input_once_by_delta_on_the_grid():
    d, r, p = 5, 12, 6
    X = morris_design(d, r, levels=p, seed=3)
    assert X.shape == (r * (d + 1), d)
    grid = X * (p - 1)
    assert np.allclose(grid, np.round(grid), atol=1e-12)   # on {0, 1/(p-1), …, 1}; round-off of k/(p-1)
    assert ((X >= 0) & (X <= 1)).all()
    steps = np.diff(X.reshape(r, d + 1, d), axis=1)
    moved = np.abs(steps) > 1e-12
    assert (moved.sum(axis=2) == 1).all() and (moved.sum(axis=1) == 1).all()   # one input per step, once
    assert np.allclose(np.abs(steps[moved]), p / (2.0 * (p - 1)), atol=1e-12)   # Δ = p / (2 (p − 1))


def test_designs_and_indices_are_deterministic_in_seed_and_ignore_numpys_global_state():
    X = sobol_design(3, 64, seed=5)
    assert np.array_equal(X, sobol_design(3, 64, seed=5)) and not np.array_equal(X, sobol_design(3, 64, 6))
    M = morris_design(3, 10, seed=5)
    assert np.array_equal(M, morris_design(3, 10, seed=5)) and not np.array_equal(M, morris_design(3, 10))
    Y, YM = ishigami(X), ishigami(M)
    np.random.seed(1)
    state = np.random.get_state()
    s1, m1 = sobol_indices(Y, 3, seed=0, resamples=200), morris_effects(M, YM, seed=0, resamples=200)
    after = np.random.get_state()
    assert all(np.array_equal(u, v) for u, v in zip(state[1:3], after[1:3]))   # no global draw (seed 0 too)
    np.random.seed(2)
    s2, m2 = sobol_indices(Y, 3, seed=0, resamples=200), morris_effects(M, YM, seed=0, resamples=200)
    assert np.array_equal(s1.first_ci, s2.first_ci) and np.array_equal(s1.total_ci, s2.total_ci)
    assert np.array_equal(m1.mu_star_ci, m2.mu_star_ci)
    s3 = sobol_indices(Y, 3, seed=1, resamples=200)
    assert np.array_equal(s3.first, s1.first) and not np.array_equal(s3.first_ci, s1.first_ci)


# ----------------------------------------------------------------------------------- Sobol' indices


def test_ishigami_indices_lie_in_their_intervals_at_n_4096():
    s1, st, v = ishigami_indices()
    assert np.allclose(s1, [0.3139, 0.4424, 0.0], atol=1e-4) and np.allclose(st, [0.5576, 0.4424, 0.2437],
                                                                              atol=1e-4)  # published, 4 d.p.
    r = sobol_indices(ishigami(sobol_design(3, 2 ** 12, seed=1)), 3, names=("x1", "x2", "x3"), seed=1)
    assert r.n == 2 ** 12 and r.names == ("x1", "x2", "x3") and r.confidence == 0.95
    assert inside(s1, r.first_ci).all() and inside(st, r.total_ci).all()
    assert r.ranked() == [0, 1, 2]   # ST gaps 0.12 and 0.20 against interval half-widths ≤ 0.05
    # Independent-point standard error of a variance of 2N = 8192 points is V sqrt((κ − 1)/2N) = 1.75 %
    # for the Ishigami kurtosis κ = 3.51 (2e6-point Monte Carlo); 7 % is four of those (the Sobol' base
    # does far better).
    assert r.variance == pytest.approx(v, rel=0.07)


def test_interval_width_shrinks_like_one_over_sqrt_n():
    """Between N = 2^10 and 2^12 the bootstrap width halves. Each width carries a few per cent of
    bootstrap noise (percentile ends of 1000 resamples) and sample-to-sample variation of the
    estimator's spread, so a ratio within 25 % of 2 is what 1/sqrt(N) allows."""
    small = sobol_indices(ishigami(sobol_design(3, 2 ** 10, seed=1)), 3, seed=1)
    large = sobol_indices(ishigami(sobol_design(3, 2 ** 12, seed=1)), 3, seed=1)
    ratio = np.r_[np.diff(small.first_ci, axis=1).ravel() / np.diff(large.first_ci, axis=1).ravel(),
                  np.diff(small.total_ci, axis=1).ravel() / np.diff(large.total_ci, axis=1).ravel()]
    assert ((1.5 < ratio) & (ratio < 2.5)).all(), ratio


def _coverage(designs: list[np.ndarray], resamples: int) -> tuple[int, np.ndarray, np.ndarray]:
    """(intervals holding the analytic Ishigami index, estimate errors, bootstrap half-widths / 1.96)."""
    s1, st, _ = ishigami_indices()
    truth = np.r_[s1, st]
    hits, errors, spreads = 0, [], []
    for seed, X in enumerate(designs):
        r = sobol_indices(ishigami(X), 3, seed=seed, resamples=resamples)
        ci = np.vstack([r.first_ci, r.total_ci])
        hits += int(inside(truth, ci).sum())
        errors.append(np.r_[r.first, r.total] - truth)
        spreads.append(np.diff(ci, axis=1).ravel() / (2 * 1.959964))
    return hits, np.array(errors), np.array(spreads)


def test_intervals_cover_95_percent_on_independent_points():
    """60 independent samples × 6 indices: the count of 95 % intervals holding the truth lies within
    the two-sided 0.1 % binomial range of Bin(360, 0.95) (327 … 354; the six intervals of one sample
    are treated as independent, which they nearly are). 90 % intervals would fall below it: they hit
    321 and 325 of 360 for two sets of samples. The spread of the estimates over the samples matches
    the bootstrap's standard error: 60 samples estimate a standard deviation to ±9 %, so a ratio in
    0.7 … 1.4 allows three of those plus the bootstrap's own noise."""
    seeds, n = 60, 2 ** 10
    hits, errors, spreads = _coverage([independent_layout(3, n, 100 + s) for s in range(seeds)], 500)
    trials = seeds * 6
    low, high = binom.ppf(0.0005, trials, 0.95), binom.isf(0.0005, trials, 0.95)
    assert low <= hits <= high, (hits, low, high)
    ratio = errors.std(axis=0, ddof=1) / spreads.mean(axis=0)
    assert ((0.7 < ratio) & (ratio < 1.4)).all(), ratio


def test_intervals_cover_at_least_95_percent_on_the_sobol_base():
    """20 scrambled Sobol' designs × 6 indices: at least the 0.1 % binomial quantile of Bin(120, 0.95)
    (106) of the intervals hold the truth. One-sided: the bootstrap treats the points as independent and
    so over-states the error of a low-discrepancy sample, which may cover more than 95 %."""
    seeds = 20
    hits, _, _ = _coverage([sobol_design(3, 2 ** 9, seed=s) for s in range(seeds)], 500)
    assert hits >= binom.ppf(0.001, seeds * 6, 0.95), hits


def test_g_function_indices_lie_in_their_intervals():
    """A multiplicative structure, from dominant (a = 0) to negligible (a = 99, S ≈ 7e-5) inputs."""
    s1, st = g_indices()
    r = sobol_indices(g_function(sobol_design(6, 2 ** 11, seed=2)), 6, seed=2)
    assert inside(s1, r.first_ci).all() and inside(st, r.total_ci).all()
    assert r.ranked()[:4] == [0, 1, 2, 3] and set(r.ranked()[4:]) == {4, 5}   # 4, 5 tie in truth
    # variance: as for Ishigami, four independent-point standard errors sqrt((κ − 1)/2N) = 2.1 % with
    # κ = 2.87 (2e6-point Monte Carlo) at 2N = 4096
    assert r.variance == pytest.approx(np.prod(1 + 1 / (3 * (1 + G_A) ** 2)) - 1, rel=0.09)


def test_a_linear_model_has_first_equal_total_equal_to_its_share_of_variance():
    c = np.array([1.0, -2.0, 3.0, 0.5, 0.0])
    share = c ** 2 / np.sum(c ** 2)
    r = sobol_indices(sobol_design(5, 2 ** 10, seed=3) @ c, 5, seed=3)
    assert inside(share, r.first_ci).all() and inside(share, r.total_ci).all()
    # an input with no effect changes no output: A and A_B^i give identical Y, so both estimators
    # and every bootstrap replicate are exactly zero
    assert r.first[4] == r.total[4] == 0.0 and (r.first_ci[4] == 0).all() and (r.total_ci[4] == 0).all()
    assert r.ranked() == [2, 1, 0, 3, 4]
    # V = Σ c² / 12; four independent-point standard errors of a variance of 2N points, with the
    # kurtosis of a sum of uniforms κ = 3 − 1.2 Σ c⁴ / (Σ c²)² (excess kurtosis of a uniform: −6/5)
    kurtosis = 3.0 - 1.2 * np.sum(c ** 4) / np.sum(c ** 2) ** 2
    assert r.variance == pytest.approx(np.sum(c ** 2) / 12, rel=4 * np.sqrt((kurtosis - 1) / (2 * r.n)))


# ---------------------------------------------------------------------------------------- Morris


def test_morris_on_a_linear_model_recovers_its_slopes_exactly():
    """y = Σ c_i x_i with x = lo + u (hi − lo): every elementary effect of input i is c_i (hi_i − lo_i)
    in unit-cube units, so μ = that, μ* = its magnitude, σ = 0 and the bootstrap interval is a point.
    Round-off: a difference of two sums of |y| ≲ 30 divided by Δ = 2/3, ≲ 1e-13; 1e-10 allows it."""
    c, lo, hi = np.array([1.0, -2.0, 3.0, 0.5]), np.array([0, -1, 2, 10.0]), np.array([1, 1, 2.5, 30.0])
    U = morris_design(4, 20, seed=8)
    r = morris_effects(U, (lo + U * (hi - lo)) @ c, names="abcd", seed=8)
    slope = c * (hi - lo)   # 1, -4, 1.5, 10
    assert np.allclose(r.mu, slope, rtol=0, atol=1e-10) and np.allclose(r.mu_star, np.abs(slope), atol=1e-10)
    assert np.allclose(r.sigma, 0.0, atol=1e-10)
    assert np.allclose(r.mu_star_ci, np.abs(slope)[:, None], atol=1e-10)
    assert r.ranked() == [3, 1, 2, 0] and r.trajectories == 20 and r.levels == 4 and r.names == tuple("abcd")


def ishigami_on_the_morris_grid(levels: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact (μ*, σ) of the Ishigami elementary effects that a Morris design of ``levels`` levels draws.

    A step of input i goes between ``u`` and ``u + Δ`` with ``u`` uniform on the lower half of the grid,
    and every other input sits uniformly and independently on any grid level (its base level and its
    random direction and order are independent), so the distribution of ``EE_i`` is a finite sum over
    the grid."""
    grid, delta = np.linspace(0.0, 1.0, levels), levels / (2.0 * (levels - 1))
    mu_star, sigma = [], []
    for i in range(3):
        others = np.array(list(itertools.product(grid, repeat=2)))
        low = np.array([np.insert(o, i, u) for u in grid[:levels // 2] for o in others])
        high = low.copy()
        high[:, i] += delta
        ee = (ishigami(high) - ishigami(low)) / delta
        mu_star.append(np.abs(ee).mean())
        sigma.append(ee.std())
    return np.array(mu_star), np.array(sigma)


def test_morris_on_ishigami_matches_the_exact_grid_expectations():
    """Exact μ* = (7.704, 7.875, 6.249) at 4 levels: x3 matters least by μ* (its effect is zero
    whenever sin x1 = 0), while x1 and x2 are within 0.17 of each other, closer than 1000 trajectories
    resolve, so only x3's place is asserted. σ > 0 for all three: x1 and x3 interact, x2 acts non-linearly
    (its effects are ±7.875). |EE_2| is constant on this grid, so its interval is a point: the ends may
    differ from the truth by round-off only (1e-9)."""
    mu_star, sigma = ishigami_on_the_morris_grid(4)
    # by hand on the levels x ∈ {−π, −π/3, π/3, π}, Δ = 2/3: sin x1 rises by √3/2 on either pair and x3⁴
    # is π⁴ or π⁴/81; sin² x2 changes by ±3/4; x3⁴ changes by ±π⁴ (1 − 1/81), times |sin x1| = √3/2 or 0
    delta, h = 2.0 / 3.0, np.sqrt(3.0) / 2.0
    by_hand = [h * (1 + B * np.pi ** 4 * (1 + 1 / 81) / 2) / delta, 0.75 * A / delta,
               0.5 * B * h * np.pi ** 4 * (1 - 1 / 81) / delta]
    assert np.allclose(mu_star, by_hand, rtol=1e-12)   # the same sums in another order: round-off
    X = morris_design(3, 1000, seed=4)
    r = morris_effects(X, ishigami(X), seed=4)
    assert inside(mu_star, r.mu_star_ci, slack=1e-9).all(), (r.mu_star_ci, mu_star)
    assert r.ranked()[-1] == 2
    # the sample σ of 1000 effects: delta-method standard error σ sqrt((κ − 1) / 4r) ≤ 1.6 % for these
    # two- and three-valued distributions (kurtosis κ ≤ 2); 10 % is six of those
    assert np.allclose(r.sigma, sigma, rtol=0.10) and (r.sigma > 1.0).all()


def test_morris_statistics_agree_with_salib():
    """SALib computes the effects differently (outputs reorganised by the sign of each step, divided by
    Δ); both are one rounding of the same difference, so 1e-12 relative."""
    from SALib.analyze import morris as salib_morris

    X = morris_design(3, 30, levels=6, seed=9)
    Y = ishigami(X)
    r = morris_effects(X, Y, levels=6)
    problem = {"num_vars": 3, "names": ["a", "b", "c"], "bounds": [[0.0, 1.0]] * 3}
    ref = salib_morris.analyze(problem, X, Y, num_levels=6, seed=0)
    for ours, key in ((r.mu, "mu"), (r.mu_star, "mu_star"), (r.sigma, "sigma")):
        assert np.allclose(ours, np.asarray(ref[key], dtype=float), rtol=1e-12, atol=1e-12), key


# -------------------------------------------------------------------------------------- refusals


@pytest.mark.parametrize(("call", "message"), [
    (lambda: sobol_design(3, 1000), "power of two"),
    (lambda: sobol_design(0, 8), "at least one input"),
    (lambda: sobol_design(2, 1), "n ≥ 2"),
    (lambda: sobol_design(2, 8, seed=-1), "seed"),
    (lambda: sobol_indices(np.ones(41), 3), "N·5"),
    (lambda: sobol_indices(np.ones((8, 5)), 3), "1-D"),
    (lambda: sobol_indices(np.full(40, 2.5), 3), "does not vary"),
    (lambda: sobol_indices(np.arange(40.0), 3, names=("a", "b")), "3 distinct names"),
    (lambda: sobol_indices(np.arange(40.0), 3, confidence=95), "confidence"),
    (lambda: sobol_indices(np.arange(40.0), 3, resamples=1), "resamples"),
    (lambda: morris_design(0, 10), "at least one input"),
    (lambda: morris_design(3, 1), "at least 2 trajectories"),
    (lambda: morris_design(3, 10, levels=5), "even number of levels"),
    (lambda: morris_effects(morris_design(3, 4) * 2 - 1, np.ones(16)), "outside [0, 1]"),
    (lambda: morris_effects(morris_design(3, 4), np.ones(16), levels=6), "Δ = 0.6"),
    (lambda: morris_effects(np.random.default_rng(0).random((16, 3)), np.ones(16)), "not a Morris design"),
    (lambda: morris_effects(morris_design(3, 4), np.ones(15)), "allowed 16"),
    (lambda: morris_effects(morris_design(3, 4)[:15], np.ones(15)), "r ≥ 2"),
])
def test_bad_input_is_one_line(call, message):
    with pytest.raises(ValueError) as info:
        call()
    text = str(info.value)
    assert message in text and "\n" not in text, text


def test_non_finite_outputs_are_counted_and_the_first_row_named():
    Y = ishigami(sobol_design(3, 8, seed=0))
    Y[[7, 12]] = [np.nan, np.inf]
    with pytest.raises(ValueError, match=r"2 non-finite value\(s\), the first at row 7"):
        sobol_indices(Y, 3)
    X = morris_design(3, 4)
    with pytest.raises(ValueError, match=r"1 non-finite value\(s\), the first at row 3"):
        morris_effects(X, np.where(np.arange(16) == 3, np.nan, 1.0))
