"""Damper power on a harmonic road (book Eq. 4.5–4.16): time simulation, scaling, optimisation."""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from workbench.models import harmonic_power as hp

HARMONIC = dict(m=400.0, c=2000.0, k=40000.0)  # ω_n = 10 rad/s, ζ = 0.25


@pytest.mark.parametrize("eta", [0.5, 1.0, 2.0])
def test_harmonic_formulas_match_a_time_simulation_at_steady_state(eta):
    """Eq. 4.5 integrated from rest in absolute coordinates, with the damper energy as a state.

    The transient decays as exp(-ζ ω_n t) = exp(-2.5 t): after 14 s it is e^-35 ≈ 6e-16 of the
    start, below the integrator tolerance; amplitude and energy are then read over 5 periods.
    """
    m, c, k = HARMONIC.values()
    omega, Y = eta * 10.0, 0.02

    def rhs(t, x):
        y1, v1, _ = x
        yb, vb = Y * np.sin(omega * t), Y * omega * np.cos(omega * t)
        acc = -(c * (v1 - vb) + k * (y1 - yb)) / m
        return [v1, acc, c * (v1 - vb) ** 2]

    period = 2 * np.pi / omega
    t0 = 14.0
    t_end = t0 + 5 * period
    sol = scipy.integrate.solve_ivp(rhs, (0.0, t_end), [0.0, 0.0, 0.0], method="DOP853",
                                    rtol=1e-11, atol=1e-13, dense_output=True)
    t = np.linspace(t0, t_end, 20001)
    y1, _, work = sol.sol(t)
    u = y1 - Y * np.sin(omega * t)
    measured_U = 0.5 * (u.max() - u.min())
    measured_E = (work[-1] - work[0]) / 5
    # DOP853 at rtol 1e-11; the sampled peak of a sine on 4000 points a period is off by at most
    # (π/4000)²/2 = 3e-7 of U
    assert measured_U == pytest.approx(float(hp.relative_amplitude(m, c, k, omega, Y)), rel=1e-6)
    assert measured_E == pytest.approx(float(hp.energy_per_cycle(m, c, k, omega, Y)), rel=1e-8)
    assert measured_E / period == pytest.approx(float(hp.harmonic_power(m, c, k, omega, Y)),
                                                rel=1e-8)


def test_dimensionless_power_is_the_dimensional_power_scaled():
    rng = np.random.default_rng(3)
    n = 300
    m, k = rng.uniform(100, 800, n), rng.uniform(1e4, 2e5, n)
    c, omega = rng.uniform(200, 1e4, n), rng.uniform(1.0, 100.0, n)
    U_max = rng.uniform(0.01, 0.2, n)
    Y_max = hp.max_road_amplitude(m, c, k, omega, U_max)
    # Eq. 4.13 inverts Eq. 4.8: the road of amplitude Y_max drives the travel to U_max
    np.testing.assert_allclose(hp.relative_amplitude(m, c, k, omega, Y_max), U_max, rtol=1e-13)
    P = hp.travel_limited_power(m, c, k, omega, U_max)
    zeta = c / (2 * np.sqrt(k * m))
    eta = omega / np.sqrt(k / m)
    # Eq. 4.14 = Eq. 4.12 at Y_max = c ω² U_max²/2 = m ω³ Y_max U_max P_d (Eq. 4.15-4.16);
    # a few roundings each: 1e-13
    np.testing.assert_allclose(P, hp.harmonic_power(m, c, k, omega, Y_max), rtol=1e-13)
    np.testing.assert_allclose(P, 0.5 * c * omega**2 * U_max**2, rtol=1e-13)
    np.testing.assert_allclose(P / (m * omega**3 * Y_max * U_max),
                               hp.dimensionless_power(zeta, eta), rtol=1e-13)
    np.testing.assert_allclose(hp.damping_ratio(m, c, k), zeta, rtol=1e-15)
    np.testing.assert_allclose(omega / hp.natural_frequency(m, k), eta, rtol=1e-15)


@pytest.mark.parametrize("zeta", [0.05, 0.2, 0.7, 2.0])
def test_dimensionless_power_peaks_at_resonance_at_one_half(zeta):
    res = scipy.optimize.minimize_scalar(lambda e: -hp.dimensionless_power(zeta, e),
                                         bounds=(0.1, 10.0), method="bounded",
                                         options={"xatol": 1e-10})
    # bounded Brent to xatol 1e-10; the peak is quadratic, so η is found to ~sqrt(eps) = 1e-8
    assert res.x == pytest.approx(1.0, abs=1e-6)
    assert -res.fun == pytest.approx(0.5, rel=1e-12)
    # away from η = 1 it rises with ζ (Fig. 4.4)
    eta = np.array([0.3, 0.8, 1.5, 4.0])
    assert np.all(hp.dimensionless_power(1.1 * zeta, eta) > hp.dimensionless_power(zeta, eta))


@pytest.mark.parametrize("eta", [0.4, 0.9, 1.3, 3.0])
def test_optimal_damping_ratio_maximises_the_fixed_amplitude_power(eta):
    m, k, Y = 400.0, 40000.0, 0.02
    omega = eta * np.sqrt(k / m)
    res = scipy.optimize.minimize_scalar(
        lambda z: -hp.harmonic_power(m, 2 * z * np.sqrt(k * m), k, omega, Y),
        bounds=(1e-4, 50.0), method="bounded", options={"xatol": 1e-12})
    # a smooth maximum: Brent locates it to ~sqrt(eps) relative, 1e-7
    assert float(hp.optimal_damping_ratio(eta)) == pytest.approx(res.x, rel=1e-6)


def test_harmonic_casadi_matches_numpy():
    x = [ca.SX.sym(n) for n in ("m", "c", "k", "w", "Y")]
    fun = ca.Function("p", x, [hp.harmonic_power(*x), hp.travel_limited_power(*x),
                               hp.dimensionless_power(x[1] / 2000, x[3] / 10)])
    point = (400.0, 2000.0, 40000.0, 13.0, 0.02)
    got = [float(v) for v in fun(*point)]
    expected = [float(hp.harmonic_power(*point)), float(hp.travel_limited_power(*point)),
                float(hp.dimensionless_power(1.0, 1.3))]
    np.testing.assert_allclose(got, expected, rtol=1e-14)  # the same expression, two backends


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("call,message", [
    (lambda: hp.relative_amplitude(400.0, 2000.0, 4e4, 0.0, 0.02), "omega"),
    (lambda: hp.dimensionless_power("a lot", 1.0), "zeta"),
    (lambda: hp.optimal_damping_ratio(np.array([0.5, 1.0])), "eta"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)
