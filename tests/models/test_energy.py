"""Damper power on random roads and the regenerative damper (book Ch. 4): closed forms, quadrature, time
simulation, circuits."""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest
import scipy.integrate

from tests.models.book_quarter_car import BOOK_CAR, damper_velocity_gain2
from workbench.models import energy, quarter_car, ride, road


# ------------------------------------------------------------------ random roads
@pytest.fixture(scope="module")
def population():
    rng = np.random.default_rng(7)
    n = 200
    return dict(ms=rng.uniform(200, 800, n), mu=rng.uniform(30, 90, n),
                ks=rng.uniform(8e3, 1e5, n), cs=rng.uniform(300, 8e3, n),
                kt=rng.uniform(1e5, 5e5, n))


def test_damper_velocity_variance_matches_the_closed_form_over_a_population(population):
    S = road.iso8608_velocity_psd("C", 20.0)
    var = energy.damper_velocity_variance(**population, velocity_psd=S)
    # I4 integral table for H = -kt ms s²/Δ: (1/2π)∫|H|² dω = kt/(2 cs), variance = (S/2) of it;
    # hence the mean power cs E[v²] = kt S/4 (Zuo & Zhang 2013), whatever ms, mu, ks, cs.
    reference = population["kt"] * S / (4 * population["cs"])
    assert var.shape == (200,)
    # batched Kronecker Lyapunov solve, κ(operator) <= 1e4 here: κ eps ≈ 2e-12; measured 3e-15
    np.testing.assert_allclose(var, reference, rtol=1e-10)
    np.testing.assert_allclose(energy.mean_damper_power(population["cs"], var),
                               population["kt"] * S / 4, rtol=1e-10)


@pytest.mark.parametrize("car", [BOOK_CAR, dict(ms=250.0, mu=70.0, ks=60000.0, cs=5000.0, kt=1.5e5)])
def test_damper_velocity_variance_matches_frequency_quadrature(car):
    S = road.iso8608_velocity_psd("B", 30.0)

    def integrand(u):  # f = e^u (Hz): the integrand spans decades
        f = np.exp(u)
        return damper_velocity_gain2(**car, omega=2 * np.pi * f) * S * f

    edges = np.log([1e-6, 0.3, 3.0, 30.0, 300.0, 1e5, 1e9])
    quad = sum(scipy.integrate.quad(integrand, a, b, limit=400, epsabs=0, epsrel=1e-12)[0]
               for a, b in zip(edges[:-1], edges[1:]))
    # adaptive quadrature at epsrel 1e-12 per piece; the tail beyond 1e9 Hz is ~ f^-3, 1e-25
    assert energy.damper_velocity_variance(**car, velocity_psd=S) == pytest.approx(quad, rel=1e-9)


def test_damper_power_matches_a_time_simulation_on_a_synthesised_road():
    """Book car on class C at 20 m/s: a 400 m profile by inverse DFT, driven twice, second lap kept.

    The synthesised profile (seed 11) is periodic with fixed line amplitudes and random phases, so
    the mean square over one lap in periodic steady state does not depend on the phases: there is
    no Monte Carlo scatter (a second seed gives the same mean to 1e-12). The reference is the line
    sum Σ cs |jω H(jω)|² G_d(n_k) Δn of the continuous car over the synthesised lines.
    """
    V, dx, length = 20.0, 0.01, 400.0
    dt = dx / V
    _, z = road.iso8608_profile("C", length, dx, np.random.default_rng(11), band=(0.01, 10.0))
    laps = np.concatenate([z, z, z[:1]])
    A, B, _, _ = (np.asarray(m) for m in quarter_car.state_space(**BOOK_CAR))
    Phi, Gamma = ride.discretise(A, B, dt)
    X = ride.propagate(Phi, (np.diff(laps) / dt)[:, None] @ Gamma.T)[:-1]
    v = X[len(z):, 3] - X[len(z):, 2]
    simulated = BOOK_CAR["cs"] * np.mean(v**2)

    n = len(z)
    dn = 1.0 / (n * dx)
    k = np.arange(1, (n + 1) // 2)
    nu = k * dn
    nu = nu[(nu >= 0.01) & (nu <= 10.0)]
    omega = 2 * np.pi * nu * V
    lines = BOOK_CAR["cs"] * np.sum(damper_velocity_gain2(**BOOK_CAR, omega=omega) * omega**2
                                    * road.iso8608_displacement_psd("C", nu) * dn)
    # joining the samples linearly averages the road velocity over each 0.5 ms step, an
    # attenuation 1 - (π f dt)²/3 of each line weighted by the f^-2 tail of the damper-velocity
    # spectrum up to the 200 Hz band edge: a few 1e-4 (measured 1.65e-4)
    assert simulated == pytest.approx(lines, rel=5e-4)
    # the band (0.2-200 Hz at 20 m/s) holds all but 1e-5 of the white-road power kt S_v/4
    exact = energy.mean_damper_power(BOOK_CAR["cs"], energy.damper_velocity_variance(
        **BOOK_CAR, velocity_psd=road.iso8608_velocity_psd("C", V)))
    assert lines == pytest.approx(exact, rel=5e-5)


def test_power_rms_is_the_gaussian_fourth_moment_of_simulated_damper_power():
    """RMS of the instantaneous power cs v² is sqrt(3) times its mean for Gaussian v.

    Four 4 km class-C profiles at 20 m/s (seeds 0-3), each a periodic steady state; the ratio
    sqrt(E[P²])/(sqrt(3) E[P]) per lap scatters by 1 % (standard deviation of the four measured
    0.01), so the mean of four has a standard error of 0.005; tolerance 0.025 = 5 SE.
    """
    V, dx, length = 20.0, 0.02, 4000.0
    dt = dx / V
    A, B, _, _ = (np.asarray(m) for m in quarter_car.state_space(**BOOK_CAR))
    Phi, Gamma = ride.discretise(A, B, dt)
    ratios = []
    for seed in range(4):
        _, z = road.iso8608_profile("C", length, dx, np.random.default_rng(seed), band=(0.01, 10.0))
        laps = np.concatenate([z, z, z[:1]])
        X = ride.propagate(Phi, (np.diff(laps) / dt)[:, None] @ Gamma.T)[:-1]
        power = BOOK_CAR["cs"] * (X[len(z):, 3] - X[len(z):, 2]) ** 2
        ratios.append(np.sqrt(np.mean(power**2)) / np.mean(power))
    sweep = energy.power_speed_sweep(**BOOK_CAR, road_class="C", speeds=np.array([V]))
    expected = float(sweep["power_rms"][0] / sweep["mean_power"][0])
    assert expected == pytest.approx(np.sqrt(3.0), rel=1e-12)
    assert np.mean(ratios) == pytest.approx(expected, rel=0.025)


def test_speed_sweep_is_linear_in_speed_and_broadcasts_over_a_population(population):
    speeds = np.linspace(5.0, 60.0, 12)
    r = energy.power_speed_sweep(**population, road_class="B", speeds=speeds)
    assert set(r) == set(energy.SWEEP_KEYS)
    assert r["mean_power"].shape == (12, 200)
    # ISO 8608: S_v = 4π² G_d(n0) n0² V, so P = π² G_d(n0) n0² V kt (waviness 2, white velocity)
    reference = np.pi**2 * 64e-6 * 0.1**2 * speeds[:, None] * population["kt"]
    np.testing.assert_allclose(r["mean_power"], reference, rtol=1e-10)  # as the population test
    np.testing.assert_allclose(r["speed"][:, 0], speeds, rtol=0)
    np.testing.assert_allclose(r["velocity_rms"] ** 2 * population["cs"], reference, rtol=1e-10)


def test_book_car_at_60_m_per_s_by_hand():
    r = energy.power_speed_sweep(**BOOK_CAR, road_class="B", speeds=60.0)
    # π² G_d(n0) n0² V kt with class B's G_d = 64e-6 m³: 75.80 W, the figure docs/models.md quotes (the
    # book's Fig. 4.10 prints 67.5 W for its car); a Lyapunov solve against the closed form, as above
    closed_form = np.pi**2 * 64e-6 * 0.1**2 * 60.0 * BOOK_CAR["kt"]
    assert float(r["mean_power"]) == pytest.approx(closed_form, rel=1e-10)
    assert round(closed_form, 2) == 75.80


def test_damper_variance_casadi_matches_numpy_values_and_gradient():
    names = ("ms", "mu", "ks", "cs", "kt", "S")
    sym = [ca.SX.sym(n) for n in names]
    expr = energy.damper_velocity_variance(*sym)
    fun = ca.Function("f", sym, [expr, ca.gradient(expr, ca.vertcat(*sym))])
    point = (*BOOK_CAR.values(), road.iso8608_velocity_psd("C", 20.0))
    value, grad = (np.asarray(v, dtype=float).ravel() for v in fun(*point))
    ms, mu, ks, cs, kt, S = point
    # NumPy path and the closed form kt S/(4 cs): one 16 x 16 solve, κ ≈ 1e4 → 1e-12
    assert value[0] == pytest.approx(float(energy.damper_velocity_variance(*point)), rel=1e-12)
    expected_grad = [0.0, 0.0, 0.0, -kt * S / (4 * cs**2), S / (4 * cs), kt / (4 * cs)]
    # exact derivatives of the linear solve; entries that vanish analytically are rounding, 1e-15
    np.testing.assert_allclose(grad, expected_grad, rtol=1e-9, atol=1e-14)


# ------------------------------------------------------------------ regenerative damper
@pytest.mark.parametrize("efficiency", [1.0, 0.8])
def test_em_damper_matches_a_circuit_derivation(efficiency):
    """A ball screw (lead 10 mm) drives a motor (k_e = 0.05 V s/rad) into R_c + R_L; v = V0 sin ωt."""
    k_e, lead, r_c, r_l = 0.05, 0.010, 0.4, 1.6
    ratio = 100 * 2 * np.pi  # 1 m of stroke is 100 turns of a 10 mm lead
    assert energy.ball_screw_ratio(lead) == pytest.approx(ratio, rel=1e-15)
    V0, omega = 0.3, 2 * np.pi * 1.5
    t = np.linspace(0.0, 2 * np.pi / omega, 4001)[:-1]  # one period: the sample mean is exact
    v = V0 * np.sin(omega * t)
    rotor_speed = ratio * v  # rad/s
    emf = k_e * rotor_speed  # V
    current = emf / (r_c + r_l)  # A
    torque = k_e * current  # N m
    force = ratio * torque / efficiency  # N: the screw passes on η of the input power
    c_circuit = np.mean(force * v) / np.mean(v**2)
    assert energy.regenerative_damping(k_e, ratio, r_c, r_l, efficiency) == pytest.approx(
        c_circuit, rel=1e-12)  # equally spaced samples of a whole period: sums exact to rounding
    p = energy.regenerative_powers(k_e, ratio, r_c, r_l, V0**2 / 2, efficiency)
    assert p["absorbed"] == pytest.approx(np.mean(force * v), rel=1e-12)
    assert p["load"] == pytest.approx(np.mean(current**2 * r_l), rel=1e-12)
    assert p["coil"] == pytest.approx(np.mean(current**2 * r_c), rel=1e-12)
    assert p["transmission"] == pytest.approx(np.mean(force * v - torque * rotor_speed),
                                              rel=1e-9, abs=1e-12)


def test_rack_ratio_by_hand():
    # a 20 mm pinion turns 1/(2π 0.02) times per metre; a 3:1 gearbox triples the motor speed
    assert energy.rack_ratio(0.02, 3.0) == pytest.approx(3.0 / 0.02, rel=1e-15)


def test_em_casadi_matches_numpy():
    e = [ca.SX.sym(n) for n in ("ke", "r", "rc", "rl", "v2", "eta")]
    powers = energy.regenerative_powers(*e[:5], efficiency=e[5])
    fun = ca.Function("em", e, [powers[key] for key in energy.EM_POWER_KEYS])
    point = (0.08, 628.0, 0.5, 2.0, 0.04, 0.9)
    ref = energy.regenerative_powers(*point[:5], efficiency=point[5])
    np.testing.assert_allclose([float(v) for v in fun(*point)],
                               [ref[key] for key in energy.EM_POWER_KEYS], rtol=1e-14)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("call,message", [
    (lambda: energy.damper_velocity_variance(400.0, 50.0, 15000.0, -1.0, 2e5, 1e-3), "cs"),
    (lambda: energy.damper_velocity_variance(400.0, np.nan, 15000.0, 1e3, 2e5, 1e-3), "mu"),
    (lambda: energy.mean_damper_power(1000.0, -0.1), "velocity_variance"),
    (lambda: energy.damper_velocity_variance(np.ones(3) * 400, np.ones(4) * 50, 15000.0, 1e3, 2e5,
                                             1e-3), "ms (3,), mu (4,)"),
    (lambda: energy.power_speed_sweep(**BOOK_CAR, road_class="C", speeds=[10.0, 0.0]), "speeds"),
    (lambda: energy.power_speed_sweep(**BOOK_CAR, road_class="Z", speeds=10.0), "road class"),
    (lambda: energy.regenerative_damping(0.05, 628.0, 0.0, 0.0), "r_coil + r_load"),
    (lambda: energy.regenerative_damping(0.05, 628.0, 0.5, 1.0, 1.2), "efficiency"),
])
def test_bad_input_raises_one_clear_line(call, message):
    with pytest.raises(ValueError, match=re.escape(message)) as info:
        call()
    assert "\n" not in str(info.value)
