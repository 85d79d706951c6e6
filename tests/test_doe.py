"""Designs of experiments against their defining properties, counted independently of scipy: a full
factorial is the Cartesian product of its levels, a Latin hypercube fills every stratum once, a Sobol'
net every elementary dyadic box equally, a Halton sequence every base-b interval once; a low-
discrepancy design is more uniform than independent uniform draws."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.stats import qmc

from workbench.doe import full_factorial, read_points, scaled, unit_points
from workbench.problems.base import Variable


def counts(x: np.ndarray, cells: int) -> np.ndarray:
    """How many of the values ``x`` in [0, 1) fall in each of ``cells`` equal intervals."""
    return np.bincount(np.floor(x * cells).astype(int), minlength=cells)


def test_a_full_factorial_is_the_product_of_its_levels_ends_included():
    points = full_factorial([3, 2, 1])
    expected = list(itertools.product([0.0, 0.5, 1.0], [0.0, 1.0], [0.5]))
    assert points.tolist() == [list(p) for p in expected]  # exact: linspace of 3 and 2 levels


@pytest.mark.parametrize("n", [1, 7, 50])
def test_a_latin_hypercube_fills_every_stratum_of_every_variable_once(n):
    x = unit_points("latin_hypercube", 4, n, seed=3)
    assert x.shape == (n, 4) and ((x >= 0) & (x < 1)).all()
    for j in range(4):
        assert (counts(x[:, j], n) == 1).all()


@pytest.mark.parametrize("m", [3, 6])
def test_a_sobol_design_of_two_to_the_m_points_is_a_net(m):
    """Every projection on one variable is a (0, m, 1)-net: each of the 2^m dyadic intervals holds one
    point; the first two variables of Sobol' form a (0, m, 2)-net, kept by Owen's scrambling: every
    dyadic box of area 2^-m (2^a × 2^(m-a) cells) holds exactly one point."""
    n = 2 ** m
    x = unit_points("sobol", 3, n, seed=11)
    for j in range(3):
        assert (counts(x[:, j], n) == 1).all()
    for a in range(m + 1):
        row, column = np.floor(x[:, 0] * 2 ** a), np.floor(x[:, 1] * 2 ** (m - a))
        cells = (row * 2 ** (m - a) + column).astype(int)
        assert (np.bincount(cells, minlength=n) == 1).all(), a


def test_a_halton_design_stratifies_each_variable_in_its_prime_base():
    """Variable j is van der Corput in the j-th prime: its first b^k points hit each of the b^k
    intervals once (digit scrambling permutes the intervals, never doubles one)."""
    for j, (base, k) in enumerate([(2, 5), (3, 3), (5, 2)]):
        n = base ** k
        x = unit_points("halton", 3, n, seed=5)
        assert (counts(x[:, j], n) == 1).all(), base


def test_low_discrepancy_designs_are_more_uniform_than_independent_draws():
    """Centred L2 discrepancy (Hickernell 1998) of 256 points in 3 variables: Sobol' and Halton below
    every one of 20 seeded sets of independent uniform draws, and below their mean by far (the
    discrepancy of random points falls as n^-1/2, that of a net nearly as n^-1)."""
    rng = np.random.default_rng(0)
    random = [qmc.discrepancy(rng.random((256, 3))) for _ in range(20)]
    for kind in ("sobol", "halton", "latin_hypercube"):
        d = qmc.discrepancy(unit_points(kind, 3, 256, seed=1))
        assert d < min(random), (kind, d, min(random))
    assert qmc.discrepancy(unit_points("sobol", 3, 256, seed=1)) < np.mean(random) / 4


def test_designs_are_deterministic_given_the_seed():
    a, b = unit_points("sobol", 2, 64, seed=4), unit_points("sobol", 2, 64, seed=4)
    assert np.array_equal(a, b) and not np.array_equal(a, unit_points("sobol", 2, 64, seed=5))


def test_scaling_maps_the_unit_cube_onto_the_bounds():
    x = scaled(np.array([[0.0, 1.0], [0.5, 0.25]]), [1000.0, -0.5], [3000.0, 0.5])
    assert x.tolist() == [[1000.0, 0.5], [2000.0, -0.25]]  # exact binary fractions


@pytest.mark.parametrize("call, message", [
    (lambda: unit_points("random", 2, 8), "design kind 'random' is not one of full_factorial"),
    (lambda: unit_points("sobol", 2, 100), "got 100, use 64 or 128"),
    (lambda: unit_points("latin_hypercube", 2, 0), "n ≥ 1, got 0"),
    (lambda: unit_points("halton", 0, 8), "at least one variable, got 0"),
    (lambda: unit_points("halton", 2, 8, seed=-1), "seed must be an integer ≥ 0, got -1"),
    (lambda: unit_points("full_factorial", 2, levels=[3]), "one level count per variable (2)"),
    (lambda: full_factorial([3, 0]), "at least one level per variable"),
    (lambda: scaled(np.zeros((2, 2)), [0.0, 1.0], [1.0, 1.0]), "lower < upper"),
    (lambda: scaled(np.zeros((2, 2)), [0.0, float("nan")], [1.0, 2.0]), "finite"),
    (lambda: scaled(np.zeros((2, 3)), [0.0, 0.0], [1.0, 1.0]), "one lower and upper bound per column"),
])
def test_bad_input_is_one_line(call, message):
    with pytest.raises(ValueError) as info:
        call()
    assert message in str(info.value) and "\n" not in str(info.value)


VARIABLES = (Variable("load", 2000.0, 6000.0, "N"), Variable("slip", 0.0, 0.5, ""))


def test_a_csv_design_is_read_in_si_in_the_variables_order(tmp_path):
    """Columns in any order, units converted: 2.5 kN is 2500 N, a slip column without a unit is the
    variable's own (dimensionless) unit; 20 % reads as 0.2 through pint's percent."""
    path = tmp_path / "points.csv"
    path.write_text("slip [percent],load [kN]\n20,2.5\n\n35,6\n")
    # 35 × 0.01 is 0.35 to one rounding of the product (percent's factor is the double nearest 0.01)
    np.testing.assert_allclose(read_points(path, VARIABLES), [[2500.0, 0.2], [6000.0, 0.35]], rtol=1e-15)
    path.write_text("load,slip\n3000,0.1\n")
    assert read_points(path, VARIABLES).tolist() == [[3000.0, 0.1]]


@pytest.mark.parametrize("text, message", [
    ("", "empty; expected a header naming load, slip"),
    ("load [kN]\n3\n", "the header names load; expected each of load, slip once"),
    ("load [kN],slip,load\n3,0.1,3\n", "expected each of load, slip once"),
    ("load [kg],slip\n3,0.1\n", "column load: '1 kg' has dimension [mass]"),
    ("load [kN],slip\n3\n", "row 2 has 1 values; the header has 2"),
    ("load [kN],slip\n3,abc\n", "row 2, column slip: 'abc' is not a number"),
    ("load [kN],slip\n7,0.1\n", "row 2, column load: 7000 N is not a finite value within the variable's "
                                "bounds 2000 … 6000 N"),
    ("load [kN],slip\nnan,0.1\n", "row 2, column load: nan N is not a finite value"),
    ("load kN,slip\n3,0.1\n", "header cell 'load kN' is not 'name' or 'name [unit]'"),
])
def test_a_bad_csv_design_is_one_line_naming_the_file(tmp_path, text, message):
    path = tmp_path / "points.csv"
    path.write_text(text)
    with pytest.raises(ValueError) as info:
        read_points(path, VARIABLES)
    assert str(info.value).startswith(f"{path}: ") and message in str(info.value), str(info.value)
    assert "\n" not in str(info.value)
