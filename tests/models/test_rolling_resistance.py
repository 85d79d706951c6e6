"""Rolling resistance and mobility numbers (Eq. 3.23–3.40) against hand-derived references."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.models import rolling_resistance as rr
from workbench.models import terrain

# sandy loam, 15 % moisture (data-and-settings.md, Wong): n, k_c (N/m^(n+1)), k_phi (N/m^(n+2))
N, KC, KPHI = 0.7, 5.27e3, 1515.04e3
W, b, d = 3000.0, 0.22, 0.85


def test_bekker_tyre_resistance_is_eq_3_25_at_the_ground_pressure_sinkage():
    p = 131e3 + 20e3  # inflation + carcass
    z = (p / (KC / b + KPHI)) ** (1 / N)
    assert rr.bekker_tyre_resistance(b, 131e3, 20e3, N, KC, KPHI) == pytest.approx(
        terrain.compaction_resistance(z, b, KC / b + KPHI, N), rel=1e-12)


def test_gee_clough_slip_factor_is_one_at_zero_slip_and_decreases():
    assert rr.gee_clough_slip_factor(0.0, N) == 1.0
    assert rr.gee_clough_slip_factor(0.2, N) == pytest.approx(1.2 ** (-0.7 / 2.4))


def test_uffelmann_resistance_is_pressure_times_sinkage_times_width():
    c = 10e3
    z = rr.uffelmann_sinkage(W, b, d, c)
    assert rr.uffelmann_resistance(W, b, d, c) == pytest.approx(b * 5.7 * c * z, rel=1e-12)


def test_hetherington_littleton_by_hand():
    gamma, nq = 16e3, 30.0
    assert rr.hetherington_littleton_resistance(W, b, d, gamma, nq) == pytest.approx(
        (2 * 3000.0**4 / (0.22 * 0.85**2 * 16e3 * 30.0)) ** (1 / 3), rel=1e-12)


def test_wismer_luth_crr_times_load_is_eq_3_34_fig_3_10_setting():
    ci, bb, dd = 700e3, 0.2, 0.7  # Fig. 3.10
    loads = np.array([1e3, 5e3, 10e3])
    cn = rr.wismer_luth_wheel_numeric(ci, loads, bb, dd)
    np.testing.assert_allclose(rr.wismer_luth_crr(cn) * loads, 1.2 * loads**2 / (ci * bb * dd) + 0.04 * loads,
                               rtol=1e-12)


def test_mobility_numbers_by_hand_and_brixius_errata():
    ci, delta, h = 600e3, 0.02, 0.15
    clay = ci * b * d / W * np.sqrt(delta / h)
    assert rr.freitag_clay_number(ci, W, b, d, delta, h) == pytest.approx(clay)
    assert rr.turnage_mobility_number(ci, W, b, d, delta, h) == pytest.approx(clay / (1 + b / (2 * d)))
    # Brixius with (1 + 5 delta/h), not the printed (1 + 5/h)
    assert rr.brixius_mobility_number(ci, W, b, d, delta, h) == pytest.approx(
        clay * (1 + 5 * delta / h) / (1 + 3 * b / d))
    assert rr.rowland_mobility_number(ci, W, b, d, delta, h) == pytest.approx(
        ci * b**0.85 * d**1.15 / W * np.sqrt(delta / h))


@pytest.mark.parametrize("fn", [rr.freitag_clay_number, rr.turnage_mobility_number,
                                rr.brixius_mobility_number, rr.rowland_mobility_number])
def test_mobility_numbers_are_dimensionless(fn):
    """Scaling lengths by s and loads by s² (pressures unchanged) leaves a dimensionless number unchanged."""
    s = 2.7
    args = (600e3, W, b, d, 0.02, 0.15)
    scaled = (600e3, W * s**2, b * s, d * s, 0.02 * s, 0.15 * s)
    assert fn(*scaled) == pytest.approx(fn(*args), rel=1e-12)
    g = 2e6  # Pa/m: scales as 1/s
    assert rr.freitag_sand_number(g / s, *scaled[1:]) == pytest.approx(rr.freitag_sand_number(g, *args[1:]))


def test_crr_relations_by_hand():
    m = 20.0
    assert rr.rowland_crr(m) == pytest.approx(3 * 20.0**-2.7)
    assert rr.dwyer_crr(m) == pytest.approx(0.287 / 20 + 0.049)
    assert rr.mcallister_crr(m, "cross") == pytest.approx(0.323 / 20 + 0.054)
    assert rr.mcallister_crr(m, "radial") == pytest.approx(0.321 / 20 + 0.037)


def test_taghavifar_mardani_regression_in_book_units():
    # W = 3 kN, P = 131 kPa, V = 0.5 m/s: 10*9 + 3.2*3 - 0.37*131 - 25*0.5 + 103.56
    assert rr.taghavifar_mardani_rolling_resistance(3000.0, 131e3, 0.5) == pytest.approx(142.19, abs=1e-9)


def test_casadi_and_numpy_agree():
    import casadi as ca

    x = ca.SX.sym("w")
    f = ca.Function("f", [x], [rr.hetherington_littleton_resistance(x, b, d, 16e3, 30.0)
                               + rr.brixius_mobility_number(600e3, x, b, d, 0.02, 0.15)])
    for load in (1e3, 3e3, 7e3):
        assert float(f(load)) == pytest.approx(rr.hetherington_littleton_resistance(load, b, d, 16e3, 30.0)
                                               + rr.brixius_mobility_number(600e3, load, b, d, 0.02, 0.15),
                                               rel=1e-12)


def test_gee_clough_sommer_friction_number_is_m3_times_phi_to_the_n():
    args = (600e3, 3500.0, 0.22, 0.82, 0.02, 0.143)
    m3 = rr.turnage_mobility_number(*args)
    # by hand: CI b d / W sqrt(δ/h) / (1 + b/(2d)), times φ^n
    hand = 600e3 * 0.22 * 0.82 / 3500.0 * (0.02 / 0.143) ** 0.5 / (1 + 0.22 / 1.64)
    assert m3 == pytest.approx(hand, rel=1e-12)
    assert rr.gee_clough_sommer_friction_number(*args, 0.5, 0.0) == pytest.approx(m3, rel=1e-12)
    assert rr.gee_clough_sommer_friction_number(*args, 0.5, 2.0) == pytest.approx(0.25 * hand, rel=1e-12)
