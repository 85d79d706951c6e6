"""Obstacle energy (book Sec. 4.3): Parseval, scaling, the printed regression and its fit."""

from __future__ import annotations

import re

import numpy as np
import pytest
import scipy.integrate

from tests.models.book_quarter_car import BOOK_CAR, damper_velocity_gain2
from workbench.models import obstacle_energy as oe
from workbench.regression import linear_fit


def _obstacle_spectrum_magnitude(shape, h, L, k):
    """|∫_0^L f(x) e^{-ikx} dx| of the obstacle, derived by hand, written without 0/0 at k = k0."""
    k0 = 2 * np.pi / L
    if shape == "triangle":  # a triangle is the convolution of two boxes of width L/2
        return h * L / 2 * np.sinc(k * L / (4 * np.pi)) ** 2
    near = L / 2 * np.abs(np.sinc((k - k0) * L / (2 * np.pi)))  # |sin(kL/2)| / |k - k0|
    if shape == "sine":  # h k0 (1 - e^{-ikL}) / (k0² - k²)
        return 2 * h * k0 * near / (k0 + k)
    # bump: (h/2)(1 - e^{-ikL}) k0² / (ik (k0² - k²)); |sin(kL/2)|/(k |k - k0|) two ways
    ratio = np.where(k < k0 / 2, L / 2 * np.abs(np.sinc(k * L / (2 * np.pi))) / np.abs(k - k0),
                     near / np.maximum(k, 1e-300))
    return h * k0**2 * ratio / (k0 + k)


def _parseval_energy(ms, mu, ks, cs, kt, h, L, V, shape):
    """cs ∫ v² dt = (cs/π) ∫_0^∞ |H(jω)|² |jω Y_b(ω)|² dω, Y_b(ω) = F(ω/V)/V (Parseval)."""
    def integrand(w):
        road_velocity = w * _obstacle_spectrum_magnitude(shape, h, L, w / V) / V
        return cs / np.pi * damper_velocity_gain2(ms, mu, ks, cs, kt, w) * road_velocity**2

    period = 2 * np.pi * V / L  # the spectrum has its zeros a period apart
    edges = np.concatenate([np.arange(40) * period, np.geomspace(40 * period, 1000 * period, 16)])
    return sum(scipy.integrate.quad(integrand, a, b, limit=400, epsabs=0, epsrel=1e-11)[0]
               for a, b in zip(edges[:-1], edges[1:]))


@pytest.mark.parametrize("shape,speed", [("triangle", 2.0), ("triangle", 15.0), ("sine", 5.0),
                                         ("bump", 5.0)])
def test_obstacle_energy_matches_parseval(shape, speed):
    args = dict(**BOOK_CAR, height=0.05, length=0.5, speed=speed, shape=shape)
    simulated = oe.obstacle_energy(**args)
    reference = _parseval_energy(*BOOK_CAR.values(), 0.05, 0.5, speed, shape)
    if shape == "triangle":
        # the piecewise-linear road is the triangle itself: exact up to the quadrature's 1e-11
        assert simulated == pytest.approx(reference, rel=1e-10)
    else:
        # joining 2001 samples of a smooth profile: O((l/steps)²) error, measured 1.6e-6 at 2000
        # steps; 200 steps give 100 times that (second order)
        assert simulated == pytest.approx(reference, rel=5e-6)
        coarse = oe.obstacle_energy(**{**args, "steps": 200})
        assert (coarse - reference) / (simulated - reference) == pytest.approx(100.0, rel=0.01)


def test_obstacle_energy_scales_with_height_squared_and_takes_every_shape():
    for shape in oe.OBSTACLE_SHAPES:
        e1 = oe.obstacle_energy(**BOOK_CAR, height=0.03, length=0.8, speed=4.0, shape=shape)
        e2 = oe.obstacle_energy(**BOOK_CAR, height=0.06, length=0.8, speed=4.0, shape=shape)
        assert e2 == pytest.approx(4 * e1, rel=1e-12)  # a linear car; rounding only


def test_taghavifar_regression_in_si_matches_the_printed_units():
    # V = 1.4 m/s, H = 4 cm, W = 2 kN, S = 12 %: the printed formula in kJ
    printed = -0.23943 + 4.80147 * 1.4 + 0.02701 * 4 * 2 + 0.09068 * 16 * 1.4 + 0.12042 * 1.4 * 4 * 12 * 2
    assert oe.taghavifar_energy(1.4, 0.04, 2000.0, 0.12) == pytest.approx(1000 * printed, rel=1e-14)


def test_book_regressors_columns():
    X = oe.book_regressors(np.array([0.02, 0.04]), 3.0, 2000.0)
    np.testing.assert_allclose(X, [[1, 3, 40, 0.0012, 120], [1, 3, 80, 0.0048, 240]], rtol=1e-15)
    assert len(oe.BOOK_REGRESSORS) == X.shape[1]


def test_linear_fit_recovers_the_exact_height_squared_law_of_simulated_energies():
    heights = np.array([0.01, 0.02, 0.04, 0.07, 0.1])
    E = [oe.obstacle_energy(**BOOK_CAR, height=h, length=0.5, speed=3.0, steps=200)
         for h in heights]
    fit = linear_fit(np.column_stack([np.ones_like(heights), heights, heights**2]), E)
    # the model is linear in h, so E = b h² exactly: the intercept and linear terms vanish
    assert fit.r2 == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.abs(fit.coef[:2]) < 1e-9 * fit.coef[2])


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("call,message", [
    (lambda: oe.obstacle_energy(np.array([400.0, 500.0]), 50.0, 15000.0, 1e3, 2e5, 0.05, 0.5,
                                    3.0), "ms has shape (2,)"),
    (lambda: oe.obstacle_energy(**BOOK_CAR, height=0.05, length=0.5, speed=3.0,
                                    shape="step"), "shape"),
    (lambda: oe.obstacle_energy(**BOOK_CAR, height=0.05, length=0.5, speed=3.0, steps=7),
     "steps"),
    (lambda: oe.taghavifar_energy(1.0, 0.04, 2000.0, 12.0), "slip"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)
