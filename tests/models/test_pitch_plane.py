"""Pitch-plane (bicycle) ride model, Eq. 3.92-3.95: matrices, state space, modes, decoupling.

Signs as the module (ISO 8855): pitch θ positive nose-down, body points z - a θ (front), z + b θ (rear)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tests.models.linear_checks import quadratic_hessian, response, second_order_response
from workbench.models import lyapunov, ride
from workbench.models import pitch_plane as pp
from workbench.models import quarter_car as qc

# ms, I, a, b, ks_f, ks_r, cs_f, cs_r, mu_f, mu_r, kt_f, kt_r: a mid-size car body, dynamic index
# I/(m a b) = 0.83 so bounce and pitch are coupled
CAR = (1200.0, 1800.0, 1.2, 1.5, 3.0e4, 2.8e4, 2.0e3, 1.8e3, 45.0, 40.0, 2.0e5, 2.1e5)
FREQS_HZ = (0.3, 1.1, 2.5, 9.0, 12.0, 40.0)




def _energies(ms, inertia, a, b, ksf, ksr, csf, csr, muf, mur, ktf, ktr):
    """Kinetic energy, potential energy (road at rest) and Rayleigh dissipation of q = (z, θ, y_f, y_r),
    written from the geometry: the body points above the axles are z - a θ (front) and z + b θ."""
    def kinetic(v):
        return 0.5 * (ms * v[0]**2 + inertia * v[1]**2 + muf * v[2]**2 + mur * v[3]**2)

    def potential(q):
        front, rear = q[0] - a * q[1] - q[2], q[0] + b * q[1] - q[3]
        return 0.5 * (ksf * front**2 + ksr * rear**2 + ktf * q[2]**2 + ktr * q[3]**2)

    def dissipation(v):
        return 0.5 * (csf * (v[0] - a * v[1] - v[2])**2 + csr * (v[0] + b * v[1] - v[3])**2)

    return kinetic, potential, dissipation


def _matrices(p):
    ms, inertia, a, b, ksf, ksr, csf, csr, muf, mur, ktf, ktr = p
    return (pp.mass_matrix(ms, inertia, muf, mur), pp.damping_matrix(a, b, csf, csr),
            pp.stiffness_matrix(a, b, ksf, ksr, ktf, ktr))


@pytest.fixture
def population():
    rng = np.random.default_rng(11)
    n = 20
    return (rng.uniform(300, 2500, n), rng.uniform(200, 4000, n), rng.uniform(0.8, 1.8, n),
            rng.uniform(0.8, 1.8, n), rng.uniform(1e4, 8e4, n), rng.uniform(1e4, 8e4, n),
            rng.uniform(0.0, 4e3, n), rng.uniform(0.0, 4e3, n), rng.uniform(25, 90, n),
            rng.uniform(25, 90, n), rng.uniform(1.2e5, 4e5, n), rng.uniform(1.2e5, 4e5, n))


def test_matrices_are_the_hessians_of_the_energies(population):
    for i in range(5):
        p = tuple(v[i] for v in population)
        T, V, R = _energies(*p)
        M, C, K = _matrices(p)
        # polarisation of a quadratic: three evaluations of terms up to ~1e5 each, so ~1e-11 absolute
        # against entries >= ~10; measured 2e-16 relative
        np.testing.assert_allclose(M, quadratic_hessian(T, 4), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(C, quadratic_hessian(R, 4), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(K, quadratic_hessian(V, 4), rtol=1e-12, atol=1e-9)
        np.testing.assert_array_equal(C, np.swapaxes(C, -1, -2))
        assert np.all(np.linalg.eigvalsh(K) > 0)


def test_matrices_reproduce_the_book_equations_3_92_to_3_95():
    """The book's rows (R = front at l1 = a, L = rear at l2 = b, y_R2 = y_s + l1 θ_b, y_L2 = y_s - l2 θ_b)
    in its coordinates q_b = T q, T = diag(1, -1, 1, 1) (θ_b = -θ, nose up); its generalised forces
    are T times ours."""
    m2, inertia, l1, l2, kR2, kL2, cR1, cL1, mR, mL, kR1, kL1 = CAR
    M, C, K = _matrices(CAR)
    rng = np.random.default_rng(3)
    for _ in range(5):
        (ys, th, yR1, yL1), (vs, om, vR1, vL1), acc, (yRb, yLb) = (rng.normal(size=4), rng.normal(size=4),
                                                                  rng.normal(size=4), rng.normal(size=2))
        yR2, yL2, vR2, vL2 = ys + l1 * th, ys - l2 * th, vs + l1 * om, vs - l2 * om
        book = [
            m2 * acc[0] + cR1 * (vR2 - vR1) + cL1 * (vL2 - vL1) + kR2 * (yR2 - yR1) + kL2 * (yL2 - yL1),
            inertia * acc[1] + l1 * (cR1 * (vR2 - vR1) + kR2 * (yR2 - yR1))
            - l2 * (cL1 * (vL2 - vL1) + kL2 * (yL2 - yL1)),
            mR * acc[2] - cR1 * (vR2 - vR1) - kR2 * (yR2 - yR1) + kR1 * (yR1 - yRb),
            mL * acc[3] - cL1 * (vL2 - vL1) - kL2 * (yL2 - yL1) + kL1 * (yL1 - yLb),
        ]
        T = np.diag([1.0, -1.0, 1.0, 1.0])
        q, v = T @ [ys, th, yR1, yL1], T @ [vs, om, vR1, vL1]
        ours = M @ (T @ acc) + C @ v + K @ q - np.array([0.0, 0.0, kR1 * yRb, kL1 * yLb])
        book = T @ book
        # sums of ~10 terms of size <= 1e6: rounding ~1e-9 absolute; measured 2e-16 relative
        np.testing.assert_allclose(ours, book, rtol=1e-12, atol=1e-8)


def test_state_space_is_the_second_order_form_with_every_output():
    """(K - ω²M + jωC) q = kt y_b + G_u F solved directly; the outputs written from q here."""
    ms, inertia, a, b, ksf, ksr, csf, csr, muf, mur, ktf, ktr = CAR
    seat = 0.4
    M, Cd, K = _matrices(CAR)
    sys = pp.actuated_state_space(*CAR, seat=seat)
    # generalised forces per unit input: road elevation under front / rear (k_t on the wheel), and a
    # force pushing the body up and the wheel down at the front / rear (virtual work F δs)
    forcing = np.array([[0.0, 0.0, 1.0, 1.0], [0.0, 0.0, -a, b],
                        [ktf, 0.0, -1.0, 0.0], [0.0, ktr, 0.0, -1.0]])
    for f in FREQS_HZ:
        s = 2j * np.pi * f
        q, yb = second_order_response(M, Cd, K, forcing, s, n_road=2)
        z, th, yf, yr = q
        travel_f, travel_r = z - a * th - yf, z + b * th - yr
        expected = np.array([s**2 * z, s**2 * th, s**2 * (z - seat * th), travel_f, travel_r,
                             ktf * (yb[0] - yf), ktr * (yb[1] - yr),
                             s * travel_f, s * travel_r])
        # two LAPACK solves, cond(sI - A) <= ~1e5 at these frequencies: κ·eps ≈ 2e-11; measured 7e-15
        np.testing.assert_allclose(response(*sys, s), expected, rtol=1e-9,
                                   atol=1e-12 * np.abs(expected).max())
    passive = pp.state_space(*CAR, seat=seat)
    np.testing.assert_array_equal(passive[1], sys[1][:, :2])
    np.testing.assert_array_equal(passive[3], 0.0)


def test_dynamic_index_one_gives_two_quarter_cars():
    """I = m a b: the body is two point masses m b/L over the front and m a/L over the rear axle, so
    each axle is the quarter car of workbench.models.quarter_car and the other axle's inputs do not
    reach it (Gillespie 1992, Ch. 5, dynamic index 1)."""
    ms, _, a, b, ksf, ksr, csf, csr, muf, mur, ktf, ktr = CAR
    L = a + b
    car = (ms, ms * a * b, *CAR[2:])
    front = qc.actuated_state_space(ms * b / L, muf, ksf, csf, ktf)
    rear = qc.actuated_state_space(ms * a / L, mur, ksr, csr, ktr)
    at_front, at_rear = pp.actuated_state_space(*car, seat=a), pp.actuated_state_space(*car, seat=-b)
    for f in FREQS_HZ:
        s = 2j * np.pi * f
        Hf, Hr = response(*at_front, s), response(*at_rear, s)
        Qf, Qr = response(*front, s), response(*rear, s)
        # rows (seat accel, travel, tyre load), columns (road velocity, force) of each axle; the
        # quarter car has κ(sI - A) <= 1e4 and the pitch plane <= 1e5: measured 5e-16
        np.testing.assert_allclose(Hf[[2, 3, 5]][:, [0, 2]], Qf, rtol=1e-9)
        np.testing.assert_allclose(Hr[[2, 4, 6]][:, [1, 3]], Qr, rtol=1e-9)
        # cross coupling: rear inputs at the front point and vice versa vanish to rounding
        scale = np.abs(Qf).max(axis=0)
        np.testing.assert_allclose(Hf[[2, 3, 5]][:, [1, 3]] / scale, 0.0, atol=1e-10)
    omega, _ = pp.modes(*car[:6], muf, mur, ktf, ktr)
    quarter = np.sort([*qc.natural_frequencies(ms * b / L, muf, ksf, ktf),
                       *qc.natural_frequencies(ms * a / L, mur, ksr, ktr)])
    # symmetric eigensolver, eigenvalues relative error ~ κ eps with κ = λmax/λ <= 200: measured 1e-15
    np.testing.assert_allclose(omega, quarter, rtol=1e-11)


def test_modes_solve_the_undamped_eigenproblem(population):
    p = population
    omega, shapes = pp.modes(*p[:6], *p[8:])
    M, _, K = _matrices(p)
    residual = K @ shapes - M @ shapes * omega[:, None, :] ** 2
    # backward-stable eigh of M^-½ K M^-½: residual <= ~10 eps ‖K‖ ‖φ‖; measured 2e-12 relative
    assert np.max(np.abs(residual)) < 1e-10 * np.max(np.abs(K)) * np.max(np.abs(shapes))
    np.testing.assert_allclose(np.swapaxes(shapes, -1, -2) @ M @ shapes, np.broadcast_to(np.eye(4), M.shape),
                               atol=1e-12)
    # second method: the undamped state matrix has eigenvalues ±jω; κ(λ)·eps·‖A‖/|λ| <= 1e-11
    A = pp.state_space(*p[:6], 0.0 * p[6], 0.0 * p[7], *p[8:])[0]
    lam = np.sort(np.abs(np.linalg.eigvals(A).imag), axis=-1)[:, ::2]
    np.testing.assert_allclose(omega, lam, rtol=1e-9)
    assert np.all(np.diff(omega, axis=-1) >= 0)


def test_static_gains_are_the_closed_forms():
    """A steady force is carried by its own suspension (s = F/k_s) and changes no tyre load; a steady
    road velocity moves the car as a rigid body (no deflection, heave rate (b v_f + a v_r)/L, pitch
    rate (v_r - v_f)/L nose-down)."""
    ms, inertia, a, b, ksf, ksr = CAR[:6]
    A, B, C, D = pp.actuated_state_space(*CAR, seat=0.7)
    x = -np.linalg.solve(A, B)  # steady states per unit input
    y = C @ x + D
    L = a + b
    # cond(A) ~ 1e5: κ·eps ≈ 2e-11 relative to the largest gain; measured 5e-12 relative
    np.testing.assert_allclose(y[:, 2], [0, 0, 0, 1 / ksf, 0, 0, 0, 0, 0], atol=1e-14)
    np.testing.assert_allclose(y[:, 3], [0, 0, 0, 0, 1 / ksr, 0, 0, 0, 0], atol=1e-14)
    np.testing.assert_allclose(y[:, :2], 0.0, atol=1e-9)
    np.testing.assert_allclose(x[4:6, :2], [[b / L, a / L], [-1 / L, 1 / L]], rtol=1e-10)
    np.testing.assert_allclose(x[6:, :2], np.eye(2), rtol=1e-10, atol=1e-12)


def test_time_simulation_of_a_ramp_and_a_force_step_settles_to_the_steady_state():
    A, B, C, D = pp.actuated_state_space(*CAR, seat=-0.3)
    u = np.array([0.05, -0.02, 400.0, -250.0])  # road ramps (m/s) under both axles, force steps (N)
    dt, T = 0.01, 20.0
    n = int(T / dt)
    X = ride.lsim(A, B, np.eye(8), np.zeros((8, 4)), np.tile(u, (n, 1)), dt)
    Y = ride.lsim(A, B, C, D, np.tile(u, (n, 1)), dt)
    x_ss = -np.linalg.solve(A, B @ u)
    # slowest mode decays as exp(-σ t); after T the transient is below exp(-σ T) times its start
    sigma = -np.max(np.linalg.eigvals(A).real)
    assert np.exp(-sigma * T) < 1e-9
    atol = 1e-9 * np.abs(x_ss).max()  # plus the rounding of 2000 exact ZOH steps; measured 3e-11 of it
    np.testing.assert_allclose(X[-1], x_ss, rtol=1e-7, atol=atol)
    # an output row errs by at most |C| times the state error (the tyre loads by k_t δd)
    y_ss = C @ x_ss + D @ u
    assert np.all(np.abs(Y[-1] - y_ss) <= 1e-7 * np.abs(y_ss) + np.abs(C) @ np.full(8, atol))


def test_white_road_velocity_gives_the_quarter_car_covariance():
    """Relative coordinates: independent white road velocities under both axles give finite variances,
    and with dynamic index 1 each axle's travel equals the quarter car's closed form
    sqrt(S_v (m_s + m_u) / (4 c_s)) (intensity q = S_v / 2)."""
    ms, _, a, b, ksf, ksr, csf, csr, muf, mur, ktf, ktr = CAR
    car = (ms, ms * a * b, *CAR[2:])
    A, B, C, _ = pp.state_space(*car)
    S_v = 3.6e-4
    P = lyapunov.lyap(A, 0.5 * S_v * B @ B.T)
    var = np.diag(C @ P @ C.T)
    L = a + b
    expected = [S_v * (ms * b / L + muf) / (4 * csf), S_v * (ms * a / L + mur) / (4 * csr)]
    # the 8-state solve by diagonalisation with a residual check (1e-9): measured 3e-15
    np.testing.assert_allclose(var[3:5], expected, rtol=1e-8)


def test_numpy_batch_is_a_loop_of_scalars_and_casadi_gives_the_same_numbers(population):
    seat = np.linspace(-1.0, 1.0, population[0].size)
    batch = pp.actuated_state_space(*population, seat=seat)
    for i in range(population[0].size):
        one = pp.actuated_state_space(*(float(v[i]) for v in population), seat=float(seat[i]))
        for mb, m1 in zip(batch, one):
            np.testing.assert_array_equal(mb[i], m1)  # the same operations elementwise: bit for bit
    sym = ca.SX.sym("p", 13)
    mats = pp.actuated_state_space(*(sym[i] for i in range(12)), seat=sym[12])
    f = ca.Function("f", [sym], [ca.vertcat(*(ca.vec(m) for m in mats))])
    point = [*CAR, 0.35]
    ref = pp.actuated_state_space(*CAR, seat=0.35)
    # the same formula evaluated twice (CasADi may reorder products): a few ulps; measured 2e-16
    flat = np.concatenate([m.ravel(order="F") for m in ref])
    np.testing.assert_allclose(np.asarray(f(point)).ravel(), flat, rtol=1e-13, atol=1e-13)
    for fn, args in ((pp.mass_matrix, (0, 1, 8, 9)), (pp.damping_matrix, (2, 3, 6, 7)),
                     (pp.stiffness_matrix, (2, 3, 4, 5, 10, 11))):
        g = ca.Function("g", [sym], [fn(*(sym[i] for i in args))])
        np.testing.assert_allclose(np.asarray(g(point)), fn(*(CAR[i] for i in args)), rtol=1e-14)


@pytest.mark.parametrize(("index", "value", "name"), [
    (0, -1.0, "ms"), (1, 0.0, "iy"), (2, 0.0, "a"), (3, -1.5, "b"), (4, np.nan, "ksf"),
    (7, -1.0, "csr"), (11, np.inf, "ktr"), (8, "heavy", "muf"),
])
def test_bad_parameters_name_the_argument(index, value, name):
    p = list(CAR)
    p[index] = value
    with pytest.raises(ValueError, match=f"^{name}"):
        pp.actuated_state_space(*p)


def test_bad_shapes_and_seat_are_refused_and_zero_damping_is_allowed():
    p = list(CAR)
    p[0], p[1] = np.full(3, 1200.0), np.full(2, 1800.0)
    with pytest.raises(ValueError, match="do not broadcast"):
        pp.state_space(*p)
    with pytest.raises(ValueError, match="^seat"):
        pp.state_space(*CAR, seat=np.nan)
    with pytest.raises(ValueError, match="CasADi"):
        pp.modes(ca.SX.sym("m"), *CAR[1:6], *CAR[8:])
    undamped = pp.state_space(*CAR[:6], 0.0, 0.0, *CAR[8:])[0]
    assert np.allclose(np.linalg.eigvals(undamped).real, 0.0, atol=1e-6)  # no damping: ±jω only
