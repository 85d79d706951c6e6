"""Roll-plane (half car) ride model, Eq. 3.96-3.99 corrected, with an anti-roll bar.

Signs as the module (ISO 8855): roll φ positive left side up, body points z + l_left φ (left) and
z - l_right φ (right); the book's roll lifts the right side."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tests.models.linear_checks import quadratic_hessian, response, second_order_response
from workbench.models import lyapunov, ride
from workbench.models import quarter_car as qc
from workbench.models import roll_plane as rp

# ms, I_x, l_left, l_right, ks_L, ks_R, cs_L, cs_R, mu_L, mu_R, kt_L, kt_R, k_E: the front half of a
# car, CoG 5 cm right of centre, bar 12 kN m/rad
CAR = (600.0, 280.0, 0.80, 0.70, 2.0e4, 2.2e4, 1.5e3, 1.6e3, 38.0, 42.0, 1.9e5, 2.0e5, 1.2e4)
# book coordinates (y, φ_b, y_R1, y_L1) = T (z, φ, w_L, w_R): φ_b = -φ, and the wheels swap order
T_BOOK = np.array([[1.0, 0, 0, 0], [0, -1.0, 0, 0], [0, 0, 0, 1.0], [0, 0, 1.0, 0]])
FREQS_HZ = (0.3, 1.1, 2.5, 9.0, 12.0, 40.0)




def _matrices(p):
    ms, ix, lL, lR, ksL, ksR, csL, csR, muL, muR, ktL, ktR, kE = p
    return (rp.mass_matrix(ms, ix, muL, muR), rp.damping_matrix(lL, lR, csL, csR),
            rp.stiffness_matrix(lL, lR, ksL, ksR, ktL, ktR, kE))


def _printed_stiffness(l1, l2, kR2, kL2, kR1, kL1, kE, fix_96=False, fix_97=False):
    """K read off the stiffness terms of Eq. 3.96-3.99 as printed, in the book's coordinates
    (y, φ_b, y_R1, y_L1) with l1 right and l2 left; ``fix_96`` and ``fix_97`` apply the correction
    ``+ l2 φ → - l2 φ`` in the k_L2 term of each."""
    s96, s97 = (-1.0 if fix_96 else 1.0), (-1.0 if fix_97 else 1.0)
    return np.array([
        [kR2 + kL2, kR2 * l1 + s96 * kL2 * l2, -kR2, -kL2],                              # Eq. 3.96
        [l1 * kR2 - l2 * kL2, l1**2 * kR2 - s97 * l2**2 * kL2 + kE, -l1 * kR2, l2 * kL2],  # Eq. 3.97
        [-kR2, -kR2 * l1, kR2 + kR1, 0.0],                                               # Eq. 3.98
        [-kL2, kL2 * l2, 0.0, kL2 + kL1],                                                # Eq. 3.99
    ])


@pytest.fixture
def population():
    rng = np.random.default_rng(12)
    n = 20
    return (rng.uniform(200, 1500, n), rng.uniform(80, 800, n), rng.uniform(0.5, 1.0, n),
            rng.uniform(0.5, 1.0, n), rng.uniform(1e4, 6e4, n), rng.uniform(1e4, 6e4, n),
            rng.uniform(0.0, 3e3, n), rng.uniform(0.0, 3e3, n), rng.uniform(25, 90, n),
            rng.uniform(25, 90, n), rng.uniform(1.2e5, 4e5, n), rng.uniform(1.2e5, 4e5, n),
            rng.uniform(0.0, 5e4, n))


def test_matrices_are_the_hessians_of_the_energies(population):
    """The bar stores ½ k_E ρ² with ρ = φ - (w_L - w_R)/w, the body roll relative to the wheels."""
    for i in range(5):
        ms, ix, lL, lR, ksL, ksR, csL, csR, muL, muR, ktL, ktR, kE = (v[i] for v in population)
        w = lL + lR

        def kinetic(v, ms=ms, ix=ix, muL=muL, muR=muR):
            return 0.5 * (ms * v[0]**2 + ix * v[1]**2 + muL * v[2]**2 + muR * v[3]**2)

        def potential(q, lL=lL, lR=lR, ksL=ksL, ksR=ksR, ktL=ktL, ktR=ktR, kE=kE, w=w):
            left, right, rho = q[0] + lL * q[1] - q[2], q[0] - lR * q[1] - q[3], q[1] - (q[2] - q[3]) / w
            return 0.5 * (ksL * left**2 + ksR * right**2 + ktL * q[2]**2 + ktR * q[3]**2 + kE * rho**2)

        def dissipation(v, lL=lL, lR=lR, csL=csL, csR=csR):
            return 0.5 * (csL * (v[0] + lL * v[1] - v[2])**2 + csR * (v[0] - lR * v[1] - v[3])**2)

        M, C, K = _matrices(tuple(v[i] for v in population))
        # polarisation: three evaluations of terms up to ~1e5, so ~1e-10 absolute; measured 3e-16 relative
        np.testing.assert_allclose(M, quadratic_hessian(kinetic, 4), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(C, quadratic_hessian(dissipation, 4), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(K, quadratic_hessian(potential, 4), rtol=1e-12, atol=1e-9)


def test_the_erratum_makes_k_symmetric_and_the_printed_equations_do_not(population):
    """With k_L2 (y - y_L1 + l2 φ) printed in Eq. 3.96 and 3.97, K[y, φ] = l1 k_R2 + l2 k_L2 but
    K[φ, y] = l1 k_R2 - l2 k_L2; correcting Eq. 3.96 alone makes K symmetric but leaves the springs'
    roll stiffness l1² k_R2 - l2² k_L2 (indefinite K for a symmetric car without a bar); correcting
    both gives ours (K_ours = Tᵀ K_book T). The printed damping terms are symmetric as they stand."""
    ms, ix, l2, l1, kL2, kR2, cL, cR, muL, muR, kL1, kR1, kE = CAR
    printed = _printed_stiffness(l1, l2, kR2, kL2, kR1, kL1, kE)
    assert abs(printed[0, 1] - printed[1, 0]) == pytest.approx(2 * l2 * kL2)
    half = _printed_stiffness(0.75, 0.75, 2e4, 2e4, 2e5, 2e5, 0.0, fix_96=True)
    np.testing.assert_array_equal(half, half.T)
    assert np.linalg.eigvalsh(half)[0] < 0  # a symmetric car would have no roll stiffness at all
    # both corrections: the book's form with the wheels' stiffness; the bar of Eq. 3.97 (k_E φ) agrees
    # with ours in the body block (its wheel reactions are what the book leaves out)
    corrected = _printed_stiffness(l1, l2, kR2, kL2, kR1, kL1, 0.0, fix_96=True, fix_97=True)
    ours = rp.stiffness_matrix(l2, l1, kL2, kR2, kL1, kR1, 0.0)
    np.testing.assert_allclose(ours, T_BOOK.T @ corrected @ T_BOOK, rtol=1e-14, atol=1e-9)  # rounding
    with_bar = rp.stiffness_matrix(l2, l1, kL2, kR2, kL1, kR1, kE)
    book_bar = _printed_stiffness(l1, l2, kR2, kL2, kR1, kL1, kE, fix_96=True, fix_97=True)
    book_bar = T_BOOK.T @ book_bar @ T_BOOK
    np.testing.assert_allclose(with_bar[:2, :2], book_bar[:2, :2], rtol=1e-14)
    for p in (CAR, tuple(v[0] for v in population)):
        M, C, K = _matrices(p)
        np.testing.assert_array_equal(K, K.T)
        np.testing.assert_array_equal(C, C.T)
        assert np.all(np.linalg.eigvalsh(K) > 0) and np.all(np.linalg.eigvalsh(C) >= -1e-9)


def test_state_space_is_the_second_order_form_with_every_output():
    ms, ix, lL, lR, ksL, ksR, csL, csR, muL, muR, ktL, ktR, kE = CAR
    seat = -0.35  # 35 cm right of the CoG
    M, Cd, K = _matrices(CAR)
    sys = rp.actuated_state_space(*CAR, seat=seat)
    # generalised forces per unit road elevation (k_t on the wheel) and per unit actuator force
    forcing = np.array([[0.0, 0.0, 1.0, 1.0], [0.0, 0.0, lL, -lR],
                        [ktL, 0.0, -1.0, 0.0], [0.0, ktR, 0.0, -1.0]])
    for f in FREQS_HZ:
        s = 2j * np.pi * f
        q, yb = second_order_response(M, Cd, K, forcing, s, n_road=2)
        z, phi, wL, wR = q
        left, right = z + lL * phi - wL, z - lR * phi - wR
        expected = np.array([s**2 * z, s**2 * phi, s**2 * (z + seat * phi), left, right,
                             ktL * (yb[0] - wL), ktR * (yb[1] - wR),
                             s * left, s * right])
        # two LAPACK solves, cond(sI - A) <= ~1e5: κ·eps ≈ 2e-11; measured 3e-14
        np.testing.assert_allclose(response(*sys, s), expected, rtol=1e-9,
                                   atol=1e-12 * np.abs(expected).max())
    passive = rp.state_space(*CAR, seat=seat)
    np.testing.assert_array_equal(passive[1], sys[1][:, :2])
    np.testing.assert_array_equal(passive[3], 0.0)


def test_symmetric_car_splits_into_a_heave_and_a_roll_quarter_car():
    """l1 = l2 = h and equal sides: equal road inputs drive the quarter car (ms/2, mu, ks, cs, kt);
    opposite inputs drive the roll one, body p = h φ, of mass I/(2 h²) on ks + k_E/(2 h²) (the bar
    adds k_E (φ - u/h)²/2 = (k_E/h²)(p - u)²/2 for wheels at ±u)."""
    ms, inertia, h, ks, cs, mu, kt, kE = 600.0, 280.0, 0.75, 2.1e4, 1.55e3, 40.0, 1.95e5, 1.2e4
    car = (ms, inertia, h, h, ks, ks, cs, cs, mu, mu, kt, kt, kE)
    sys = rp.actuated_state_space(*car, seat=h)
    heave = qc.actuated_state_space(ms / 2, mu, ks, cs, kt)
    roll = qc.actuated_state_space(inertia / (2 * h**2), mu, ks + kE / (2 * h**2), cs, kt)
    same, opposite = np.array([1.0, 1.0]) / 2, np.array([1.0, -1.0]) / 2
    for f in FREQS_HZ:
        s = 2j * np.pi * f
        H = response(*sys, s)
        road, force = H[:, :2], H[:, 2:]
        # rows (accel, travel, tyre load) of the quarter car; per unit of both inputs together the
        # half car carries half of each (two wheels); κ(sI - A) <= 1e5: measured 1e-15
        for sub, u, accel in ((heave, same, 0), (roll, opposite, 2)):
            Q = response(*sub, s)
            got = np.array([[(road @ u)[accel], (force @ u)[accel]], [(road @ u)[3], (force @ u)[3]],
                            [(road @ u)[5], (force @ u)[5]]])
            np.testing.assert_allclose(got, Q / 2, rtol=1e-9)
    omega, _ = rp.modes(*car[:6], mu, mu, kt, kt, kE)
    quarter = np.sort([*qc.natural_frequencies(ms / 2, mu, ks, kt),
                       *qc.natural_frequencies(inertia / (2 * h**2), mu, ks + kE / (2 * h**2), kt)])
    # symmetric eigensolver, κ = λmax/λ <= 200: measured 4e-16
    np.testing.assert_allclose(omega, quarter, rtol=1e-11)


def test_anti_roll_bar_raises_roll_frequency_as_the_rigid_body_on_springs():
    """Stiff tyres hold the wheels: the body is the 2-DOF rigid body on two springs and the bar,
    K = [[k_L + k_R, l_L k_L - l_R k_R], [l_L k_L - l_R k_R, l_L² k_L + l_R² k_R + k_E]], M = diag(m, I),
    whose frequencies are the roots of a quadratic; with finite tyres the 4-DOF frequencies tend to
    them as O(k_s/k_t)."""
    ms, inertia, lL, lR, kL, kR = CAR[:6]
    previous = 0.0
    for kE in (0.0, 5e3, 2e4, 8e4):
        kyy, kyp, kpp = kL + kR, lL * kL - lR * kR, lL**2 * kL + lR**2 * kR + kE
        b, c = kyy / ms + kpp / inertia, (kyy * kpp - kyp**2) / (ms * inertia)
        rigid = np.sqrt([b / 2 - np.sqrt(b**2 / 4 - c), b / 2 + np.sqrt(b**2 / 4 - c)])
        errors, scale = [], 1e4
        for tyre in (1e-2 * scale, scale):
            ktL, ktR = tyre * CAR[10], tyre * CAR[11]
            omega, shapes = rp.modes(*CAR[:6], *CAR[8:10], ktL, ktR, kE)
            errors.append(np.max(np.abs(omega[:2] / rigid - 1)))
        # the tyres in series soften heave and roll by the stiffness ratios, the frequencies by half
        # that: below the larger ratio; 100x stiffer tyres cut it 100x (within a factor 2); measured
        # 5e-6 to 2.4e-5 against bounds 2.1e-5 to 4.7e-5, ratio 100
        bound = max(kyy / (ktL + ktR), kpp / (ktL * lL**2 + ktR * lR**2))
        assert errors[1] < bound and 50 < errors[0] / errors[1] < 200
        roll_mode = np.argmax(np.abs(shapes[1, :2]) * np.sqrt(inertia))  # the mode that is mostly φ
        assert omega[roll_mode] > previous
        previous = omega[roll_mode]
    # symmetric car: the roll frequency is sqrt((2 k_s h² + k_E) / I) exactly in the limit
    h, ks, kE = 0.75, 2e4, 3e4
    omega, _ = rp.modes(600.0, 280.0, h, h, ks, ks, 40.0, 40.0, 1e12, 1e12, kE)
    closed = np.sort([np.sqrt(2 * ks / 600.0), np.sqrt((2 * ks * h**2 + kE) / 280.0)])
    # roll: K_φ / (2 k_t h²) ≈ 5e-8 of tyre compliance in series; measured 3.4e-8
    np.testing.assert_allclose(omega[:2], closed, rtol=1e-7)


def test_static_force_with_the_bar_is_the_closed_form():
    """A steady force F at the left: both stations' forces are fixed by the body's force and moment
    balance (F at the left, 0 at the right), so k_L s_L + k_b (s_L - s_R) = F and
    k_R s_R - k_b (s_L - s_R) = 0 with k_b = k_E / w²; no tyre load changes."""
    ms, inertia, lL, lR, kL, kR = CAR[:6]
    kb = CAR[12] / (lL + lR) ** 2
    det = kL * kR + kb * (kL + kR)
    A, B, C, D = rp.actuated_state_space(*CAR)
    x = -np.linalg.solve(A, B)
    y = C @ x + D
    # cond(A) ~ 1e5: κ·eps ≈ 2e-11 relative; measured 1e-16
    np.testing.assert_allclose(y[3:5, 2], [(kR + kb) / det, kb / det], rtol=1e-10)
    np.testing.assert_allclose(y[3:5, 3], [kb / det, (kL + kb) / det], rtol=1e-10)
    np.testing.assert_allclose(y[[0, 1, 2, 5, 6, 7, 8]][:, 2:], 0.0, atol=1e-12)
    # a steady road velocity moves the car rigidly: heave rate (l_R v_L + l_L v_R)/w, roll rate (v_L - v_R)/w
    w = lL + lR
    np.testing.assert_allclose(x[4:6, :2], [[lR / w, lL / w], [1 / w, -1 / w]], rtol=1e-10)
    np.testing.assert_allclose(y[:, :2], 0.0, atol=1e-9)


def test_time_simulation_of_a_ramp_and_a_force_step_settles_to_the_steady_state():
    A, B, C, D = rp.actuated_state_space(*CAR, seat=0.2)
    u = np.array([0.03, -0.04, 300.0, 150.0])  # road ramps (m/s) under both sides, force steps (N)
    dt, T = 0.01, 20.0
    n = int(T / dt)
    X = ride.lsim(A, B, np.eye(8), np.zeros((8, 4)), np.tile(u, (n, 1)), dt)
    Y = ride.lsim(A, B, C, D, np.tile(u, (n, 1)), dt)
    x_ss = -np.linalg.solve(A, B @ u)
    sigma = -np.max(np.linalg.eigvals(A).real)
    assert np.exp(-sigma * T) < 1e-9  # the slowest transient is gone to below 1e-9 of its start
    atol = 1e-9 * np.abs(x_ss).max()  # plus the rounding of 2000 exact ZOH steps; measured 2e-15 of it
    np.testing.assert_allclose(X[-1], x_ss, rtol=1e-7, atol=atol)
    y_ss = C @ x_ss + D @ u
    # an output row errs by at most |C| times the state error (the tyre loads by k_t δd)
    assert np.all(np.abs(Y[-1] - y_ss) <= 1e-7 * np.abs(y_ss) + np.abs(C) @ np.full(8, atol))


def test_white_road_velocity_splits_into_heave_and_roll_covariances():
    """Independent white road velocities left and right (intensity q each) = a symmetric and an
    antisymmetric white input of intensity q/2 each: the travel variance of a symmetric car is the sum
    of the heave and roll quarter cars' (finite with the bar: it acts on relative roll only)."""
    ms, inertia, h, ks, cs, mu, kt, kE = 600.0, 280.0, 0.75, 2.1e4, 1.55e3, 40.0, 1.95e5, 1.2e4
    A, B, C, _ = rp.state_space(ms, inertia, h, h, ks, ks, cs, cs, mu, mu, kt, kt, kE)
    q = 1.8e-4
    var = np.diag(C @ lyapunov.lyap(A, q * B @ B.T) @ C.T)
    parts = []
    for sub in (qc.state_space(ms / 2, mu, ks, cs, kt),
                qc.state_space(inertia / (2 * h**2), mu, ks + kE / (2 * h**2), cs, kt)):
        As, Bs, Cs, _ = sub
        parts.append(np.diag(Cs @ lyapunov.lyap(As, 0.5 * q * Bs @ Bs.T) @ Cs.T))
    # two solvers (8-state diagonalisation with a 1e-9 residual check, 4-state Kronecker): measured 2e-15
    np.testing.assert_allclose(var[3], parts[0][1] + parts[1][1], rtol=1e-8)
    np.testing.assert_allclose(var[5], parts[0][2] + parts[1][2], rtol=1e-8)


def test_numpy_batch_is_a_loop_of_scalars_and_casadi_gives_the_same_numbers(population):
    seat = np.linspace(-0.8, 0.8, population[0].size)
    batch = rp.actuated_state_space(*population, seat=seat)
    for i in range(population[0].size):
        one = rp.actuated_state_space(*(float(v[i]) for v in population), seat=float(seat[i]))
        for mb, m1 in zip(batch, one):
            np.testing.assert_array_equal(mb[i], m1)  # the same operations elementwise: bit for bit
    sym = ca.SX.sym("p", 14)
    mats = rp.actuated_state_space(*(sym[i] for i in range(13)), seat=sym[13])
    f = ca.Function("f", [sym], [ca.vertcat(*(ca.vec(m) for m in mats))])
    point = [*CAR, -0.2]
    ref = rp.actuated_state_space(*CAR, seat=-0.2)
    # the same formula evaluated twice (CasADi may reorder products): a few ulps; measured 2e-16
    flat = np.concatenate([m.ravel(order="F") for m in ref])
    np.testing.assert_allclose(np.asarray(f(point)).ravel(), flat, rtol=1e-13, atol=1e-13)
    args = (2, 3, 4, 5, 10, 11, 12)
    g = ca.Function("g", [sym], [rp.stiffness_matrix(*(sym[i] for i in args))])
    np.testing.assert_allclose(np.asarray(g(point)), rp.stiffness_matrix(*(CAR[i] for i in args)), rtol=1e-14)


@pytest.mark.parametrize(("index", "value", "name"), [
    (0, 0.0, "ms"), (1, -280.0, "ix"), (2, 0.0, "l_left"), (3, np.nan, "l_right"),
    (5, -1.0, "ks_right"), (6, -1.0, "cs_left"), (10, np.inf, "kt_left"), (12, -1.0, "k_antiroll"),
    (9, "light", "mu_right"),
])
def test_bad_parameters_name_the_argument(index, value, name):
    p = list(CAR)
    p[index] = value
    with pytest.raises(ValueError, match=f"^{name}"):
        rp.actuated_state_space(*p)


def test_zero_bar_and_zero_damping_are_allowed():
    p = list(CAR)
    p[6] = p[7] = p[12] = 0.0
    A = rp.state_space(*p)[0]
    assert np.allclose(np.linalg.eigvals(A).real, 0.0, atol=1e-6)  # undamped: ±jω only
