"""Discrete obstacles and impact forces (book Sec. 2.1): crossings against linear simulations, free
flight and a fixed-step integration; the rigid wheel on an edge against closed forms and a contact
simulation."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from tests.models.book_quarter_car import BOOK_CAR
from workbench.models import full_car, impact, obstacle_energy, ride

G = impact.GRAVITY
#: A 5 cm rectangular cleat 0.2 m long: at 10 m/s the wheel flies off its trailing edge.
TALL_CLEAT = impact.Obstacle("cleat", 0.05, 0.2)
#: A 5 cm deep, 0.4 m long pothole: at 10 m/s the road drops away from the wheel inside it.
POTHOLE = impact.Obstacle("pothole", 0.05, 0.4)


# ------------------------------------------------------------------ independent references
def _profile(obstacle, x):
    """The obstacle written out from the book's formulas (Eq. 2.6–2.8), for floats."""
    h, length = obstacle.height, obstacle.length
    if not 0.0 <= x < length:
        return 0.0
    if obstacle.shape == "pothole":
        return -0.5 * h * (1.0 - math.cos(2 * math.pi * x / length))
    return h  # the rectangular cleat


def _rk4(car, obstacle, speed, t_end, dt):
    """Fixed-step RK4 of Eq. 3.85 with gravity and a tyre that cannot pull, no event location.

    Coordinates from the static equilibrium: ``ms ÿ2 = -ks s - cs ṡ``,
    ``mu ÿ1 = ks s + cs ṡ + F_t - F0`` with ``s = y2 - y1``, ``F0 = (ms + mu) g`` and the total tyre
    force ``F_t = max(0, F0 - kt (y1 - r))``. The road is evaluated just inside each step, so a jump
    of the road at a step boundary is seen on the right side. Returns times, tyre force and the
    damper energy per step.
    """
    ms, mu, ks, cs, kt = (car[k] for k in ("ms", "mu", "ks", "cs", "kt"))
    F0 = (ms + mu) * G

    def rhs(state, r):
        y1, y2, v1, v2, _ = state
        s, sd = y2 - y1, v2 - v1
        ft = max(0.0, F0 - kt * (y1 - r))
        return (v1, v2, (ks * s + cs * sd + ft - F0) / mu, (-ks * s - cs * sd) / ms, cs * sd * sd)

    n = int(round(t_end / dt))
    state = (0.0,) * 5
    force = np.empty(n + 1)
    energy_ = np.empty(n + 1)
    for j in range(n + 1):
        t = j * dt
        force[j] = max(0.0, F0 - kt * (state[0] - _profile(obstacle, speed * (t + 1e-9 * dt))))
        energy_[j] = state[4]
        if j == n:
            break
        r0, rm, r1 = (_profile(obstacle, speed * (t + c * dt)) for c in (1e-6, 0.5, 1 - 1e-6))
        k1 = rhs(state, r0)
        k2 = rhs(tuple(a + 0.5 * dt * b for a, b in zip(state, k1)), rm)
        k3 = rhs(tuple(a + 0.5 * dt * b for a, b in zip(state, k2)), rm)
        k4 = rhs(tuple(a + dt * b for a, b in zip(state, k3)), r1)
        state = tuple(a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(state, k1, k2, k3, k4))
    return np.arange(n + 1) * dt, force, energy_


def _flight(car, y, t0, t):
    """Analytic free flight of the quarter car from the state ``y = (y1, y2, ẏ1, ẏ2)`` at ``t0``.

    In the air the tyre force is zero, so (equilibrium coordinates) the centre of mass falls
    freely, ``z̈ = -g``, and the travel ``s = y2 - y1`` is a free damped oscillator,
    ``m_r s̈ + cs ṡ + ks s = m_r F0/mu`` with ``1/m_r = 1/ms + 1/mu``, about ``s* = ms g/ks``.
    """
    ms, mu, ks, cs = (car[k] for k in ("ms", "mu", "ks", "cs"))
    m, mr = ms + mu, ms * mu / (ms + mu)
    y1, y2, v1, v2 = y
    z0, w0 = (ms * y2 + mu * y1) / m, (ms * v2 + mu * v1) / m
    tau = np.asarray(t) - t0
    z = z0 + w0 * tau - 0.5 * G * tau**2
    sigma, wn2 = cs / (2 * mr), ks / mr
    wd = math.sqrt(wn2 - sigma**2)  # under-damped for the book car (ζ = 0.61)
    u0, ud0 = y2 - y1 - ms * G / ks, v2 - v1
    decay = np.exp(-sigma * tau)
    s = ms * G / ks + decay * (u0 * np.cos(wd * tau) + (ud0 + sigma * u0) / wd * np.sin(wd * tau))
    return z - ms / m * s, z + mu / m * s  # wheel, body


# ------------------------------------------------------------------ linear and small obstacles
@pytest.mark.parametrize("unilateral, height", [(False, 0.05), (True, 0.01)])
def test_point_follower_equals_the_linear_simulation(unilateral, height):
    # Trapezoidal cleat (Eq. 2.8) with its kinks on the sample grid: the road joined linearly between
    # samples is exact, so ride.simulate (exact ZOH discretisation) is an exact reference.
    obstacle = impact.Obstacle("cleat", height, 0.3, ramp=0.05)
    dt, V = 1e-3, 10.0
    c = impact.quarter_car_crossing(**BOOK_CAR, obstacle=obstacle, speed=V, unilateral=unilateral, dt=dt)
    profile = obstacle.elevation(V * np.arange(c.t.size + 1) * dt)
    sim = ride.simulate(**BOOK_CAR, road_profile=profile, dt=dt)
    np.testing.assert_allclose(c.t, np.arange(c.t.size) * dt, rtol=0, atol=1e-12)
    if unilateral:  # the 1 cm cleat stays far from lift-off: the unilateral tyre is the linear one
        assert c.min_tyre_force[0] > 0.5 * c.static_load[0] and c.airborne == ((),)
    # DOP853 at its default rtol 1e-9 against exact ZOH: the error is the integrator's (measured
    # 4.6e-8 of the peak acceleration, 2.2e-8 of travel and tyre force); tolerance 5e-7 of each peak
    for mine, ref in ((c.body_accel[:, 0], sim.accel), (c.travel[:, 0], sim.travel),
                      (c.tyre_force[:, 0] - c.static_load[0], sim.tyre_load)):
        np.testing.assert_allclose(mine, ref, rtol=0, atol=5e-7 * np.max(np.abs(ref)))
    assert c.static_load[0] == pytest.approx((BOOK_CAR["ms"] + BOOK_CAR["mu"]) * G, rel=1e-14)


@pytest.mark.parametrize("shape, tol", [("triangle", 1e-8), ("bump", 1e-5), ("sine", 1e-5)])
def test_linear_damper_energy_equals_obstacle_energy(shape, tol):
    obstacle = impact.Obstacle(shape, 0.05, 0.5)
    c = impact.quarter_car_crossing(**BOOK_CAR, obstacle=obstacle, speed=5.0, unilateral=False)
    ref = obstacle_energy.obstacle_energy(**BOOK_CAR, height=0.05, length=0.5, speed=5.0, shape=shape,
                                          steps=2000)
    # triangle: obstacle_energy is exact (apex on a sample), so the error is DOP853's (measured 3e-10);
    # bump and sine: obstacle_energy is O((l/steps)²) (measured 1.5e-6 and 1.6e-6)
    assert c.damper_energy == pytest.approx(ref, rel=tol)
    assert 0 < c.tail_energy < 1e-3 * c.damper_energy  # 2 s of settling leave little for the tail


# ------------------------------------------------------------------ lift-off
@pytest.mark.parametrize("obstacle", [TALL_CLEAT, POTHOLE], ids=["cleat", "pothole"])
def test_airborne_phase_is_free_flight(obstacle):
    c = impact.quarter_car_crossing(**BOOK_CAR, obstacle=obstacle, speed=10.0, dt=2e-4)
    assert c.min_tyre_force[0] == 0.0 and c.airborne_time[0] > 0.01
    (t_off, t_on), *rest = c.airborne[0]
    inside = np.flatnonzero((c.t > t_off) & (c.t < t_on))
    j0 = inside[0]
    y0 = (*c.q[j0], *c.qdot[j0])
    wheel, body = _flight(BOOK_CAR, y0, c.t[j0], c.t[inside])
    # the flight is analytic; DOP853 at rtol 1e-9 (atol 1e-9 of h): measured 1e-11 m; tolerance 1e-9 m
    np.testing.assert_allclose(c.q[inside, 0], wheel, rtol=0, atol=1e-9)
    np.testing.assert_allclose(c.q[inside, 1], body, rtol=0, atol=1e-9)
    assert np.all(c.tyre_force[inside, 0] == 0.0)
    F0, kt = c.static_load[0], BOOK_CAR["kt"]

    def gap(t):  # touch-down where the wheel is F0/kt above the road (static tyre compression)
        return kt * (_flight(BOOK_CAR, y0, c.t[j0], t)[0] - obstacle.elevation(10.0 * t)) - F0

    t_touch = scipy.optimize.brentq(gap, c.t[j0], t_on + 1e-3, xtol=1e-14)
    # event location on the DOP853 dense output: measured 4e-12 s; tolerance 1e-9 s
    assert t_on == pytest.approx(t_touch, abs=1e-9)


@pytest.mark.parametrize("obstacle", [TALL_CLEAT, POTHOLE], ids=["cleat", "pothole"])
def test_lift_off_against_fixed_step_integration(obstacle):
    dt_ref, t_end = 1e-5, 0.4
    c = impact.quarter_car_crossing(**BOOK_CAR, obstacle=obstacle, speed=10.0, dt=1e-3)
    t, force, _ = _rk4(BOOK_CAR, obstacle, 10.0, t_end, dt_ref)
    on_grid = slice(0, None, 100)  # the crossing's samples j·1e-3 s
    n = min(c.t.size, t[on_grid].size)
    # RK4 at 1e-5 s without events, its order lost at the lift-off kinks: measured 2.6e-9 (cleat) and
    # 2.1e-8 (pothole) of the peak force; tolerance 5e-7 of it
    np.testing.assert_allclose(c.tyre_force[:n, 0], force[on_grid][:n], rtol=0, atol=5e-7 * force.max())
    # the airborne intervals, from the zero runs of the RK4 force (resolution dt_ref)
    air = force == 0.0
    edges = np.flatnonzero(np.diff(air.astype(int)))
    ref_intervals = [(t[a + 1], t[b + 1]) for a, b in zip(edges[::2], edges[1::2])]
    assert len(ref_intervals) == len(c.airborne[0]) >= 1
    for (a, b), (ra, rb) in zip(c.airborne[0], ref_intervals):
        assert a == pytest.approx(ra, abs=1.5 * dt_ref) and b == pytest.approx(rb, abs=1.5 * dt_ref)
    # peaks sampled every 1e-3 s plus events and kinks against the 1e-5 s series: the cleat's peak
    # is at its leading edge (a kink, sampled exactly: measured 0); the pothole's is smooth, sampled
    # to (π f dt)²/2 = 5e-4 at the 10 Hz wheel hop (measured 9.7e-5); tolerance 2e-3
    assert c.peak_tyre_force[0] == pytest.approx(force.max(), rel=2e-3)


def test_lift_off_energy_matches_the_fixed_step_integration():
    c = impact.quarter_car_crossing(**BOOK_CAR, obstacle=TALL_CLEAT, speed=10.0, dt=1e-3, settle=0.5)
    t, _, work = _rk4(BOOK_CAR, TALL_CLEAT, 10.0, float(c.t[-1]), 1e-5)
    # the crossing's energy before its linear tail is ∫ cs ṡ² up to its last sample; measured
    # 3.5e-9 relative (RK4's error); tolerance 1e-6
    assert c.damper_energy - c.tail_energy == pytest.approx(work[-1], rel=1e-6)
    linear = impact.quarter_car_crossing(**BOOK_CAR, obstacle=TALL_CLEAT, speed=10.0, unilateral=False)
    assert linear.min_tyre_force[0] < 0.0  # the linear tyre would have to pull
    assert c.travel_max[0] > linear.travel_max[0] - 1e-3  # the flying wheel hangs down on the spring


def test_body_on_one_corner_is_the_quarter_car():
    qc = impact.quarter_car_crossing(**BOOK_CAR, obstacle=TALL_CLEAT, speed=10.0, dt=1e-3)
    body = impact.body_crossing(("heave",), ms=400.0, x=[0.0], y=[0.0], ks=[15000.0], cs=[1000.0], mu=[50.0],
                                kt=[200000.0], obstacle=TALL_CLEAT, speed=10.0, dt=1e-3)
    assert body.coordinates == ("heave", "wheel_0") and qc.coordinates == ("wheel", "body")
    # two realisations of the same equations (sprung_body and quarter_car), one integrator: rtol 1e-9
    np.testing.assert_allclose(body.q[:, ::-1], qc.q, rtol=0, atol=1e-9 * TALL_CLEAT.height)
    np.testing.assert_allclose(body.tyre_force, qc.tyre_force, rtol=0, atol=1e-6 * qc.peak_tyre_force[0])
    np.testing.assert_allclose(np.ravel(body.airborne), np.ravel(qc.airborne), rtol=0, atol=1e-9)


# ------------------------------------------------------------------ full car
CAR7 = full_car.FullCarParams(ms=1200.0, iy=1500.0, ix=450.0, a=1.2, b=1.4, tf=0.75, tr=0.75, ksf=22000.0,
                              ksr=20000.0, csf=1600.0, csr=1400.0, muf=40.0, mur=35.0, ktf=200000.0,
                              ktr=200000.0, karf=20000.0, karr=8000.0)


def test_full_car_static_loads_and_linear_crossing_match_lsim():
    obstacle = impact.Obstacle("cleat", 0.04, 0.3, ramp=0.05)
    V, dt = 10.0, 1e-3  # the rear axle follows (a + b)/V = 0.26 s later: on the grid
    left = (True, False, True, False)
    c = impact.full_car_crossing(CAR7, obstacle, V, hit=left, unilateral=False, dt=dt, settle=1.0)
    L = CAR7.a + CAR7.b
    # symmetric car: each axle's share of the sprung weight is statically determinate
    front = G * (CAR7.ms * CAR7.b / (2 * L) + CAR7.muf)
    rear = G * (CAR7.ms * CAR7.a / (2 * L) + CAR7.mur)
    np.testing.assert_allclose(c.static_load, [front, front, rear, rear], rtol=1e-12)
    t = np.arange(c.t.size + 1) * dt
    r = np.zeros((t.size, 4))
    r[:, 0] = obstacle.elevation(V * t)
    r[:, 2] = obstacle.elevation(V * t - L)
    A, B, C, D = (np.asarray(m) for m in full_car.state_space(CAR7))
    y = ride.lsim(A, B, C, D, np.diff(r, axis=0) / dt, dt)
    idx = {name: i for i, name in enumerate(full_car.OUTPUTS)}
    tyre = y[:, [idx[f"tyre_load_{k}"] for k in full_car.CORNERS]]
    travel = y[:, [idx[f"travel_{k}"] for k in full_car.CORNERS]]
    accel = y[:, [idx["heave_accel"], idx["pitch_accel"], idx["roll_accel"]]]
    np.testing.assert_allclose(c.road, r[:-1], rtol=0, atol=1e-15)
    # DOP853 at rtol 1e-9 against exact ZOH of the relative-coordinate realisation: measured 8e-9 of
    # each series' peak; tolerance 1e-7
    for mine, ref in ((c.tyre_force - c.static_load, tyre), (c.travel, travel), (c.body_accel, accel)):
        np.testing.assert_allclose(mine, ref, rtol=0, atol=1e-7 * np.max(np.abs(ref)))
    assert np.max(np.abs(c.body_accel[:, 2])) > 0.1  # one track: the body rolls


def test_full_car_wheel_lifts_off_a_tall_cleat():
    c = impact.full_car_crossing(CAR7, TALL_CLEAT, 10.0, hit=(True, True, False, False), dt=1e-3, settle=1.0)
    assert np.all(c.min_tyre_force[:2] == 0.0) and np.all(c.airborne_time[:2] > 0.0)
    assert np.all(c.airborne_time[2:] == 0.0)  # the rear wheels never hit it
    np.testing.assert_allclose(c.airborne_time[0], c.airborne_time[1], rtol=1e-9)  # left-right symmetric


# ------------------------------------------------------------------ rigid wheel on an edge
def test_step_climb_matches_the_moment_balance_about_the_edge():
    W, r = 5000.0, 0.4
    h = np.array([0.0, 0.02, 0.1, 0.2, 0.35])
    out = impact.step_climb(W, h, r)
    # derived here: β from the vertical with cos β = 1 - h/r; the edge force is along the radius (it
    # has no moment about the edge); moments about the edge of a pushed wheel:
    # F (r cos β) = W (r sin β)  ->  F = W tan β; a driven wheel: T = W r sin β, friction tan β
    beta = np.arccos(1 - h / r)
    np.testing.assert_allclose(out["push"], W * np.tan(beta), rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(out["torque"], W * r * np.sin(beta), rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(out["friction"], np.tan(beta), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(out["angle"], np.pi / 2 - beta, rtol=1e-13)
    np.testing.assert_allclose(impact.edge_contact_angle(h, r), np.pi / 2 - beta, rtol=1e-13)
    # with rolling resistance the towed wheel needs R_r more, and the edge dynamics are at rest there
    R = 150.0
    push = impact.step_climb(W, h[1:], r, R)["push"]
    np.testing.assert_allclose(push, R + W * np.tan(beta[1:]), rtol=1e-13)
    dyn = impact.edge_dynamics(W / G, 2.0, r, out["angle"][1:], push=push, rolling_resistance=R)
    np.testing.assert_allclose(dyn["angular_acceleration"], 0.0, atol=1e-12)
    np.testing.assert_allclose(dyn["tangential"], 0.0, atol=1e-9)  # Eq. 2.11: the force is radial
    np.testing.assert_allclose(dyn["vertical"], W, rtol=1e-13)
    np.testing.assert_allclose(dyn["normal"], W / np.sin(out["angle"][1:]), rtol=1e-13)


def test_edge_dynamics_conserves_energy_and_newton_about_the_centre():
    m, Ib, r, T, Nt, R = 60.0, 1.8, 0.35, 40.0, 500.0, 80.0
    theta0 = float(impact.edge_contact_angle(0.1, r))

    def rhs(t, y):
        d = impact.edge_dynamics(m, Ib, r, y[0], y[1], torque=T, push=Nt, rolling_resistance=R)
        return [y[1], d["angular_acceleration"]]

    sol = scipy.integrate.solve_ivp(rhs, (0, 0.3), [theta0, 2.0], rtol=1e-12, atol=1e-12, dense_output=True)
    th, w = sol.y
    assert th[0] < np.pi / 2 < th[-1]  # over the top of the edge
    # derived here: pivoting on the edge (I_P = Ī + m r²), the work of T over θ and of N_t - R_r over
    # the centre's x = -r cos θ goes into kinetic and potential energy m g r sin θ
    E = 0.5 * (Ib + m * r**2) * w**2 + m * G * r * np.sin(th) - T * th - (Nt - R) * (-r * np.cos(th))
    np.testing.assert_allclose(E, E[0], rtol=0, atol=1e-9 * abs(E[0]))  # integration tolerance 1e-12
    # the centre's acceleration by central differences of its path (O(h²) = 1e-8 m/s²)
    ts, hstep = np.array([0.05, 0.1, 0.2]), 1e-4
    x = lambda t: -r * np.cos(sol.sol(t)[0])  # noqa: E731
    yc = lambda t: r * np.sin(sol.sol(t)[0])  # noqa: E731
    th_s, w_s = sol.sol(ts)
    d = impact.edge_dynamics(m, Ib, r, th_s, w_s, torque=T, push=Nt, rolling_resistance=R)
    ax = (x(ts + hstep) - 2 * x(ts) + x(ts - hstep)) / hstep**2
    ay = (yc(ts + hstep) - 2 * yc(ts) + yc(ts - hstep)) / hstep**2
    np.testing.assert_allclose(d["accel_x"], ax, rtol=1e-5)
    np.testing.assert_allclose(d["accel_y"], ay, rtol=1e-5)
    # Newton for the centre (edge force + axle forces + weight = m a) and Euler about the centre:
    # the edge's tangential force at distance r turns the wheel, Ī θ̈ = T - r F_τ
    fx, fy = -d["longitudinal"], d["vertical"]
    np.testing.assert_allclose(fx + Nt - R, m * d["accel_x"], rtol=1e-12)
    np.testing.assert_allclose(fy - m * G, m * d["accel_y"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(Ib * d["angular_acceleration"], T - r * d["tangential"], rtol=1e-12)
    s, c = np.sin(th_s), np.cos(th_s)
    np.testing.assert_allclose(np.hypot(d["normal"], d["tangential"]), np.hypot(fx, fy), rtol=1e-12)
    np.testing.assert_allclose(d["normal"], -fx * c + fy * s, rtol=1e-12)


def test_plastic_impact_conserves_angular_momentum_about_the_edge():
    m, r, V = 25.0, 0.3, 3.0
    Ib = 0.5 * m * r**2  # a solid disc
    h = np.array([0.01, 0.05, 0.1, 0.2])
    out = impact.step_impact(m, Ib, r, h, V, contact_time=0.01)
    # derived here (Meriam & Kraige): the edge impulse has no moment about the edge, so
    # (Ī + m r²) ω' = m V (r - h) + Ī V/r; the centre then moves at ω' r perpendicular to the radius
    w1 = (m * V * (r - h) + Ib * V / r) / (Ib + m * r**2)
    np.testing.assert_allclose(out["omega"], w1, rtol=1e-13)
    np.testing.assert_allclose(np.hypot(out["vx"], out["vy"]), w1 * r, rtol=1e-13)
    edge_x = np.sqrt(r**2 - (r - h) ** 2)  # the centre is (-edge_x, r - h) from the edge
    np.testing.assert_allclose(out["vx"] * edge_x - out["vy"] * (r - h), 0.0, atol=1e-12)
    loss = 0.5 * m * V**2 + 0.5 * Ib * (V / r) ** 2 - 0.5 * (Ib + m * r**2) * w1**2
    np.testing.assert_allclose(out["energy_loss"], loss, rtol=1e-12)
    np.testing.assert_allclose(out["impulse_x"], m * (out["vx"] - V), rtol=1e-13)  # Eq. 2.4
    np.testing.assert_allclose(out["longitudinal_force"], -out["impulse_x"] / 0.01, rtol=1e-13)  # Eq. 2.3
    np.testing.assert_allclose(out["vertical_force"], out["impulse_y"] / 0.01, rtol=1e-13)


@pytest.mark.parametrize("zeta", [0.0, 0.3])
def test_step_impact_against_a_contact_simulation(zeta):
    """A rigid disc hits an edge through a stiff Kelvin–Voigt contact with viscous no-slip."""
    m, r, V, h, k = 25.0, 0.3, 2.0, 0.05, 1e13
    Ib = 0.5 * m * r**2
    contact = impact.kelvin_voigt_contact(m, k, zeta)
    c_n = 2 * zeta * math.sqrt(k * m)
    m_t = 1 / (1 / m + r**2 / Ib)
    c_t = m_t / (contact["duration"] / 200)  # slip dies out within 1/200 of the contact

    def forces(y):
        centre, v, wz = y[0:2], y[2:4], y[4]
        dist = math.hypot(*centre)
        n = centre / dist
        t = np.array([n[1], -n[0]])
        delta, delta_dot = r - dist, -v @ n
        slip = v @ t + r * wz
        fn, ft = k * delta + c_n * delta_dot, -c_t * slip
        return fn * n + ft * t, r * ft

    def rhs(_, y):
        F, M = forces(y)
        return [y[2], y[3], F[0] / m, F[1] / m, M / Ib]

    def separated(_, y):
        return r - math.hypot(y[0], y[1]) + 1e-18

    separated.terminal, separated.direction = True, -1
    s0, c0 = 1 - h / r, math.sqrt(h * (2 * r - h)) / r
    y0 = [-r * c0, r * s0, V, 0.0, -V / r]
    sol = scipy.integrate.solve_ivp(rhs, (0, 10 * contact["duration"]), y0, method="DOP853", rtol=1e-11,
                                    atol=1e-14, events=separated, dense_output=True)
    dt = sol.t_events[0][0]
    out = impact.step_impact(m, Ib, r, h, V, contact_time=dt, restitution=contact["restitution"])
    # impulse by direct integration of the sampled force history (Eq. 2.3); the impulse–momentum
    # estimate freezes the geometry, which turns by ~V T_c / r = 3e-5 rad during the 5 µs contact
    # (the error falls as k^-1/2: 2e-4 at k = 1e12): measured 6.4e-5 relative; tolerance 5e-4
    ts = np.linspace(0, dt, 20001)
    F = np.array([forces(sol.sol(t))[0] for t in ts])
    J = scipy.integrate.simpson(F, x=ts, axis=0)
    np.testing.assert_allclose(J, [out["impulse_x"], out["impulse_y"]], rtol=5e-4)
    np.testing.assert_allclose(sol.y[2:4, -1], [out["vx"], out["vy"]], rtol=5e-4)  # Eq. 2.4
    assert sol.y[4, -1] == pytest.approx(-out["omega"], rel=5e-4)
    # the contact lasts half a damped period of the normal spring on the wheel's mass
    assert dt == pytest.approx(contact["duration"], rel=5e-4)
    np.testing.assert_allclose(J / dt, [-out["longitudinal_force"], out["vertical_force"]], rtol=5e-4)
    n0, t0 = np.array([-c0, s0]), np.array([s0, c0])  # radius and tangent at first contact
    assert (J @ t0) / (J @ n0) == pytest.approx(out["friction"], abs=5e-4)  # friction for no slip


def test_kelvin_voigt_contact_closed_forms():
    m, k = 30.0, 4e6
    out = impact.kelvin_voigt_contact(m, k, 0.0)
    assert out["duration"] == pytest.approx(math.pi * math.sqrt(m / k), rel=1e-14)
    assert out["restitution"] == 1.0
    zeta = 0.25

    def back_at_zero(t, y):  # the mass comes in at 1 m/s (y < 0: contact) and leaves where y = 0
        return y[0]

    back_at_zero.terminal, back_at_zero.direction = True, 1
    sol = scipy.integrate.solve_ivp(lambda t, y: [y[1], -(k * y[0] + 2 * zeta * math.sqrt(k * m) * y[1]) / m],
                                    (0, 1), [0.0, -1.0], rtol=1e-12, atol=1e-15, events=back_at_zero)
    out = impact.kelvin_voigt_contact(m, k, zeta)
    # DOP853 at rtol 1e-12 with event location: tolerance 1e-8
    assert out["duration"] == pytest.approx(sol.t_events[0][0], rel=1e-8)
    assert out["restitution"] == pytest.approx(sol.y_events[0][0][1], rel=1e-8)


def test_closed_forms_casadi_match_numpy():
    names = ("m", "I", "r", "h", "V", "dt", "e")
    x = ca.SX.sym("x", len(names))
    point = np.array([25.0, 1.1, 0.3, 0.07, 4.0, 0.005, 0.3])
    sym = impact.step_impact(*(x[i] for i in range(7)))
    num = impact.step_impact(*point)
    climb_sym, climb_num = impact.step_climb(x[0], x[3], x[2], x[1]), impact.step_climb(*point[[0, 3, 2, 1]])
    edge_sym = impact.edge_dynamics(x[0], x[1], x[2], x[3] * 10, x[4], torque=x[5] * 1e4, push=x[6] * 1e3)
    edge_num = impact.edge_dynamics(*point[:3], point[3] * 10, point[4], torque=point[5] * 1e4,
                                    push=point[6] * 1e3)
    kv_sym, kv_num = impact.kelvin_voigt_contact(x[0], x[1] * 1e6, x[6]), impact.kelvin_voigt_contact(
        point[0], point[1] * 1e6, point[6])
    for s_out, n_out in ((sym, num), (climb_sym, climb_num), (edge_sym, edge_num), (kv_sym, kv_num)):
        f = ca.Function("f", [x], [ca.vertcat(*s_out.values())])
        np.testing.assert_allclose(f(point).full().ravel(), [float(v) for v in n_out.values()], rtol=1e-13)


# ------------------------------------------------------------------ bad input
BAD = [
    (lambda: impact.Obstacle("bump", -0.01, 0.5), "height"),
    (lambda: impact.Obstacle("bump", 0.01, float("nan")), "length"),
    (lambda: impact.Obstacle("hole", 0.01, 0.5), "shape"),
    (lambda: impact.Obstacle("bump", 0.01, 0.5, ramp=0.1), "ramp"),
    (lambda: impact.Obstacle("cleat", 0.01, 0.2, ramp=0.15), "ramp"),
    (lambda: impact.quarter_car_crossing(**BOOK_CAR, obstacle=TALL_CLEAT, speed=float("inf")), "speed"),
    (lambda: impact.quarter_car_crossing(**BOOK_CAR, obstacle=TALL_CLEAT, speed=0.0), "speed"),
    (lambda: impact.quarter_car_crossing(**{**BOOK_CAR, "ms": -1.0}, obstacle=TALL_CLEAT, speed=5.0), "ms"),
    (lambda: impact.quarter_car_crossing(**{**BOOK_CAR, "cs": np.ones(3)}, obstacle=TALL_CLEAT, speed=5.0),
     "cs"),
    (lambda: impact.quarter_car_crossing(**BOOK_CAR, obstacle="cleat", speed=5.0), "obstacle"),
    (lambda: impact.quarter_car_crossing(**BOOK_CAR, obstacle=TALL_CLEAT, speed=5.0, settle=-1.0), "settle"),
    (lambda: impact.full_car_crossing(CAR7, TALL_CLEAT, 5.0, hit=(True, False)), "hit"),
    (lambda: impact.body_crossing(("heave",), ms=400.0, x=0.0, y=[0.0], ks=[1e4], cs=[1e3], mu=[50.0],
                                  kt=[2e5], obstacle=TALL_CLEAT, speed=5.0), "x"),
    (lambda: impact.step_climb(5000.0, 0.4, 0.4), "height"),
    (lambda: impact.step_climb(5000.0, 0.5, 0.4), "height"),
    (lambda: impact.step_climb(5000.0, -0.1, 0.4), "height"),
    (lambda: impact.edge_contact_angle(0.1, 0.0), "radius"),
    (lambda: impact.step_impact(25.0, 1.0, 0.3, 0.05, float("nan"), 0.01), "speed"),
    (lambda: impact.step_impact(25.0, 1.0, 0.3, 0.05, 3.0, 0.01, restitution=1.5), "restitution"),
    (lambda: impact.step_impact(25.0, 1.0, 0.3, 0.05, 3.0, 0.0), "contact_time"),
    (lambda: impact.edge_dynamics(25.0, 1.0, 0.3, 3.5), "angle"),
    (lambda: impact.kelvin_voigt_contact(25.0, 1e6, 1.0), "damping_ratio"),
]


@pytest.mark.parametrize("call, name", BAD)
def test_bad_input_is_one_line_naming_the_argument(call, name):
    with pytest.raises(ValueError) as err:
        call()
    message = str(err.value)
    assert "\n" not in message and name in message
