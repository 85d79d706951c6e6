"""Generic sprung body on k corners (book Sec. 3.3, Eq. 3.85–3.106 as special cases): the quarter-car
limit, energy Hessians of an asymmetric three-corner body, the state space against the second-order
form, the warp integrators, DOF reduction, NumPy batches, CasADi and bad input.

Signs ISO 8855 as the module: the body point above (x, y) moves by z - x θ + y φ."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tests.models.linear_checks import quadratic_hessian, response
from workbench.models import quarter_car as qc
from workbench.models import sprung_body as sb

FULL = ("heave", "pitch", "roll")
# a three-wheeled body with pitch and roll, no symmetry, two anti-roll couplings (one diagonal):
# a layout none of pitch_plane, roll_plane, full_car covers
TRIKE = dict(ms=780.0, iy=950.0, ix=310.0, x=[1.25, -0.85, -1.40], y=[0.15, 0.80, -0.65],
             ks=[3.1e4, 2.2e4, 2.6e4], cs=[2.1e3, 1.4e3, 1.7e3], mu=[48.0, 36.0, 41.0],
             kt=[2.4e5, 1.8e5, 2.0e5], bars=[(0, 2, 6.0e3), (1, 2, 1.1e4)])
SEAT = (0.45, -0.30, 0.62)
FREQS_HZ = (0.3, 1.2, 4.0, 11.0, 40.0)




# --------------------------------------- the test's own kinematics and energies (q = z, θ, φ, w)
def _motion(q, point):
    """Displacement of a body point: heave plus the small rotation (roll φ about x, pitch θ about y)."""
    return np.array([0.0, 0.0, q[0]]) + np.cross([q[2], q[1], 0.0], point)


def _travels(body, q):
    return np.array([_motion(q, [x, y, 0.0])[2] for x, y in zip(body["x"], body["y"])]) - q[3:]


def _potential(body, q, r):
    s = _travels(body, q)
    v = 0.5 * np.sum(np.multiply(body["ks"], s**2)) + 0.5 * np.sum(np.multiply(body["kt"], (q[3:] - r) ** 2))
    return v + sum(0.5 * kc * (s[i] - s[j]) ** 2 for i, j, kc in body["bars"])


def _kinetic(body, v):
    return 0.5 * (body["ms"] * v[0] ** 2 + body["iy"] * v[1] ** 2 + body["ix"] * v[2] ** 2
                  + np.sum(np.multiply(body["mu"], v[3:] ** 2)))


def _dissipation(body, v):
    return 0.5 * np.sum(np.multiply(body["cs"], _travels(body, v) ** 2))


def _second_order(body):
    """M, C, K, K_r, K_u from the energies and the virtual work F_i δs_i."""
    k = len(body["x"])
    n = 3 + k
    V = quadratic_hessian(lambda u: _potential(body, u[:n], u[n:]), n + k)
    Ku = np.column_stack([_travels(body, e) - _travels(body, 0 * e) for e in np.eye(n)]).T
    return (quadratic_hessian(lambda v: _kinetic(body, v), n),
            quadratic_hessian(lambda v: _dissipation(body, v), n), V[:n, :n], -V[:n, n:], Ku)


def _random_trike(rng):
    return dict(ms=rng.uniform(300, 1500), iy=rng.uniform(200, 2500), ix=rng.uniform(80, 700),
                x=list(np.array(TRIKE["x"]) + rng.uniform(-0.2, 0.2, 3)),
                y=list(np.array(TRIKE["y"]) + rng.uniform(-0.1, 0.1, 3)),
                ks=list(rng.uniform(1e4, 5e4, 3)), cs=list(rng.uniform(0.0, 3e3, 3)),
                mu=list(rng.uniform(25, 80, 3)), kt=list(rng.uniform(1.2e5, 3.5e5, 3)),
                bars=[(0, 2, rng.uniform(0.0, 2e4)), (1, 2, rng.uniform(0.0, 2e4))])


def _matrices(body):
    geo = dict(x=body["x"], y=body["y"])
    return (sb.mass_matrix(FULL, ms=body["ms"], iy=body["iy"], ix=body["ix"], mu=body["mu"]),
            sb.damping_matrix(FULL, **geo, cs=body["cs"]),
            sb.stiffness_matrix(FULL, **geo, ks=body["ks"], kt=body["kt"], bars=body["bars"]),
            sb.road_input_matrix(FULL, kt=body["kt"]), sb.actuator_input_matrix(FULL, **geo))


# ----------------------------------------------------------------------- tests
def test_one_corner_heave_body_is_the_quarter_car():
    """k = 1, heave only: quarter_car.actuated_state_space with the velocities (ẏ1, ẏ2) swapped to the
    body-first order (ż, ẇ); the corner position is irrelevant without pitch and roll."""
    rng = np.random.default_rng(5)
    perm = np.eye(4)[[0, 1, 3, 2]]  # (d, s, ẇ, ż) → (d, s, ż, ẇ)
    for _ in range(20):
        ms, mu, ks, cs, kt = (rng.uniform(200, 600), rng.uniform(25, 80), rng.uniform(5e3, 1e5),
                              rng.uniform(0.0, 4e3), rng.uniform(1e5, 4e5))
        args = dict(ms=ms, x=[rng.normal()], y=[rng.normal()], ks=[ks], cs=[cs], mu=[mu], kt=[kt],
                    outputs=["heave_accel", "travel_0", "tyre_load_0"])
        A, B, C, D = sb.actuated_state_space(("heave",), **args)
        Aq, Bq, Cq, Dq = qc.actuated_state_space(ms, mu, ks, cs, kt)
        # the same quotients of the same entries (k/m, c/m, 1/m): measured bit-identical; 2 ulp allowed
        for ours, ref in ((A, perm @ Aq @ perm.T), (B, perm @ Bq), (C, Cq @ perm.T), (D, Dq)):
            np.testing.assert_allclose(ours, ref, rtol=4e-16, atol=0.0)
        passive = sb.state_space(("heave",), **args)
        np.testing.assert_allclose(passive[1], perm @ qc.state_space(ms, mu, ks, cs, kt)[1], rtol=4e-16)
        swap = np.eye(2)[::-1]  # quarter-car coordinates (y1, y2) = (wheel, body)
        for ours, ref in ((sb.mass_matrix(("heave",), ms=ms, mu=[mu]), qc.mass_matrix(ms, mu)),
                          (sb.damping_matrix(("heave",), x=[0.0], y=[0.0], cs=[cs]), qc.damping_matrix(cs)),
                          (sb.stiffness_matrix(("heave",), x=[0.0], y=[0.0], ks=[ks], kt=[kt]),
                           qc.stiffness_matrix(ks, kt))):
            np.testing.assert_array_equal(ours, swap @ ref @ swap)  # sums of at most two terms: exact


def test_matrices_are_the_hessians_of_the_energies_of_an_asymmetric_three_corner_body():
    rng = np.random.default_rng(7)
    for body in [TRIKE] + [_random_trike(rng) for _ in range(4)]:
        expected = _second_order(body)
        # V, T and D are quadratic: the h = 1 central difference has no truncation error; rounding
        # eps·|V| ≈ 2e-16 · 1e6 ≈ 2e-10 on entries of 1e1–1e5; measured 6e-11 absolute
        for ours, ref in zip(_matrices(body), expected):
            np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-8)
        M, C, K = _matrices(body)[:3]
        for X in (M, C, K):
            np.testing.assert_array_equal(X, X.T)  # congruences mirrored: symmetric exactly
        assert np.all(np.linalg.eigvalsh(K) > 0)


def test_state_space_is_the_second_order_form_with_every_output():
    """Road velocity e_j/s and force columns against (M s² + C s + K) q = K_r r + K_u F solved with the
    test's own matrices; every output written from q with the test's kinematics."""
    M, Cd, K, Kr, Ku = _second_order(TRIKE)
    A, B, C, D = sb.actuated_state_space(FULL, **TRIKE, seat=SEAT)
    names = sb.names(FULL, 3)
    assert (A.shape, B.shape, C.shape, D.shape) == ((12, 12), (12, 6), (18, 12), (18, 6))
    assert len(names.outputs) == 18
    for f in FREQS_HZ:
        s = 2j * np.pi * f
        H = response(A, B, C, D, s)
        Z = M * s**2 + Cd * s + K
        for col in range(6):
            r = np.eye(3)[col] / s if col < 3 else np.zeros(3)
            q = np.linalg.solve(Z, Kr @ r if col < 3 else Ku[:, col - 3])
            travel = _travels(TRIKE, q)
            seat = _motion(q, SEAT)
            expected = np.concatenate([s**2 * q[:3], s**2 * seat[[2, 0, 1]], travel,
                                       np.multiply(TRIKE["kt"], r - q[3:]), s * travel, travel + q[3:] - r])
            # two LAPACK solves with cond(sI - A) <= 2e4 here: κ·eps ≈ 4e-12; measured 2e-14
            np.testing.assert_allclose(H[:, col], expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    passive = sb.state_space(FULL, **TRIKE, seat=SEAT)
    np.testing.assert_array_equal(passive[1], B[:, :3])
    np.testing.assert_array_equal(passive[3], 0.0)


@pytest.mark.parametrize(("dofs", "k"), [(("heave",), 1), (("heave",), 3), (("heave", "pitch"), 2),
                                         (("heave", "pitch"), 4), (("heave", "roll"), 3), (FULL, 3),
                                         (FULL, 4), (FULL, 6)])
def test_a_body_has_one_integrator_per_road_pattern_it_cannot_follow(dofs, k):
    """k corners, n_body DOFs: k - n_body road patterns are not rigid-body motions (the warp of a
    four-wheel car), so A has that many zero eigenvalues, and the forces never excite them."""
    rng = np.random.default_rng(k)
    iy = 900.0 if "pitch" in dofs else None
    ix = 300.0 if "roll" in dofs else None
    A, B, _, _ = sb.actuated_state_space(dofs, ms=800.0, iy=iy, ix=ix, x=list(rng.uniform(-1.5, 1.5, k)),
                                         y=list(rng.uniform(-0.8, 0.8, k)), ks=list(rng.uniform(1e4, 4e4, k)),
                                         cs=list(rng.uniform(1e3, 3e3, k)), mu=list(rng.uniform(30, 60, k)),
                                         kt=list(rng.uniform(1.5e5, 3e5, k)))
    lam = np.linalg.eigvals(A)
    # exact zeros to rounding (measured <= 1.3e-16 of max |λ|); the smallest other one is >= 4e-3 of it
    zero = np.abs(lam) < 1e-9 * np.abs(lam).max()
    assert zero.sum() == k - len(dofs) and np.all(lam[~zero].real < 0)
    if k > len(dofs):
        U, sv, _ = np.linalg.svd(A)
        left = U[:, -(k - len(dofs)):]  # left null space of A
        # orthonormal basis against B entries <= 1/m_u: rounding ≈ eps·‖A‖/σ_gap; measured 1e-17
        np.testing.assert_allclose(left.T @ B[:, k:], 0.0, atol=1e-12)
        assert np.linalg.matrix_rank(left.T @ B[:, :k]) == k - len(dofs)  # the road excites each one


def test_fewer_dofs_are_the_symmetric_body_under_in_phase_inputs():
    """A left/right symmetric four-corner body with heave, pitch and roll, driven equally at the left and
    right of each axle, is the heave-pitch body on two corners with the axle's doubled rates; the bars
    carry nothing and the roll rows vanish."""
    a, b, t, tr = 1.2, 1.5, 0.78, 0.72
    front, rear = dict(ks=2.6e4, cs=1.9e3, mu=42.0, kt=2.1e5), dict(ks=2.1e4, cs=1.5e3, mu=37.0, kt=1.9e5)
    four = dict(ms=1250.0, iy=1900.0, ix=520.0, x=[a, a, -b, -b], y=[t, -t, tr, -tr],
                **{n: [front[n], front[n], rear[n], rear[n]] for n in front},
                bars=[(0, 1, 1.5e4), (2, 3, 8e3)], seat=(0.4, 0.3, 0.5))
    two = dict(ms=1250.0, iy=1900.0, x=[a, -b], y=[0.0, 0.0],
               **{n: [2 * front[n], 2 * rear[n]] for n in front}, seat=(0.4, 0.0, 0.5))
    H4, H2 = sb.actuated_state_space(FULL, **four), sb.actuated_state_space(("heave", "pitch"), **two)
    rows4 = {n: i for i, n in enumerate(sb.names(FULL, 4).outputs)}
    rows2 = {n: i for i, n in enumerate(sb.names(("heave", "pitch"), 2).outputs)}
    pair = np.zeros((8, 4))
    for axle in range(2):
        pair[[2 * axle, 2 * axle + 1], axle] = 1.0          # road velocity under both wheels
        pair[[4 + 2 * axle, 5 + 2 * axle], 2 + axle] = 0.5  # the axle's force shared by its corners
    for f in FREQS_HZ:
        s = 2j * np.pi * f
        Y4, Y2 = response(*H4, s) @ pair, response(*H2, s)
        scale = np.abs(Y2).max(axis=0)
        # two solves with κ(sI - A) <= ~1e4 each: ≈ 2e-12 of the scale; measured 1.7e-15 (zeros 2.5e-18)
        for name, twin, factor in (("heave_accel", "heave_accel", 1), ("pitch_accel", "pitch_accel", 1),
                                   ("seat_accel_z", "seat_accel_z", 1), ("seat_accel_x", "seat_accel_x", 1),
                                   ("travel_0", "travel_0", 1), ("travel_3", "travel_1", 1),
                                   ("tyre_load_1", "tyre_load_0", 0.5),
                                   ("damper_velocity_2", "damper_velocity_1", 1)):
            np.testing.assert_allclose(Y4[rows4[name]] / scale, factor * Y2[rows2[twin]] / scale, rtol=1e-10,
                                       atol=1e-10)
        for name in ("roll_accel", "seat_accel_y"):
            assert np.all(np.abs(Y4[rows4[name]]) <= 1e-10 * scale)


def test_outputs_pick_names_and_combine_rows():
    A, B, C, D = sb.actuated_state_space(FULL, **TRIKE, seat=SEAT, corners=("nose", "left", "right"))
    names = sb.names(FULL, ("nose", "left", "right")).outputs
    assert len(names) == C.shape[0] == 3 + 3 + 4 * 3
    row = {n: i for i, n in enumerate(names)}
    w = {"ride_height_left": 0.7, "travel_nose": -1.3, "pitch_accel": 2.0}
    picked = sb.actuated_state_space(FULL, **TRIKE, seat=SEAT, corners=("nose", "left", "right"),
                                     outputs=["tyre_load_right", w])
    np.testing.assert_array_equal(picked[2][0], C[row["tyre_load_right"]])
    # a weighted sum of three rows, possibly summed in another order: a few ulps; measured exact
    for M, P in ((C, picked[2]), (D, picked[3])):
        np.testing.assert_allclose(P[1], sum(v * M[row[n]] for n, v in w.items()), rtol=1e-14, atol=1e-18)
    # ride height = travel + tyre deflection, from the state rows
    np.testing.assert_array_equal(C[row["ride_height_left"]], np.eye(12)[1] + np.eye(12)[4])


def test_the_full_car_names_are_the_generic_names():
    """full_car is this body with corners (FL, FR, RL, RR): its coordinate, state, input and output names
    (but the two road-relative attitude rows it adds) are the generic ones, in the same order."""
    from workbench.models import full_car as fc

    names = sb.names(FULL, fc.CORNERS)
    assert (names.coordinates, names.states, names.actuated_inputs) == (fc.COORDINATES, fc.STATES,
                                                                        fc.ACTUATED_INPUTS)
    assert names.outputs[:len(fc.OUTPUTS) - 2] == fc.OUTPUTS[:-2]


def test_numpy_batch_is_a_loop_of_scalars_and_casadi_gives_the_same_numbers():
    rng = np.random.default_rng(13)
    n = 8
    X = np.array(TRIKE["x"]) * rng.uniform(0.8, 1.2, (n, 3))  # per-corner data as an (n, k) array
    batch = dict(ms=rng.uniform(500, 1200, n), iy=rng.uniform(600, 1500, n), ix=TRIKE["ix"], x=X,
                 y=[v * rng.uniform(0.8, 1.2, n) for v in TRIKE["y"]], ks=rng.uniform(1e4, 5e4, (n, 3)),
                 cs=TRIKE["cs"], mu=rng.uniform(25, 80, (n, 3)), kt=TRIKE["kt"],
                 bars=[(0, 2, rng.uniform(0, 2e4, n)), (1, 2, 9e3)], seat=(rng.uniform(-1, 1, n), 0.2, 0.5))
    mats = sb.actuated_state_space(FULL, **batch)
    omega, shapes = sb.modes(FULL, **{k: v for k, v in batch.items() if k not in ("cs", "seat")})

    def one(value, i):
        if isinstance(value, np.ndarray):
            return [float(v) for v in value[i]] if value.ndim == 2 else float(value[i])
        if isinstance(value, list) and value and isinstance(value[0], tuple):
            return [(a, b, one(r, i)) for a, b, r in value]
        return [one(v, i) for v in value] if isinstance(value, (list, tuple)) else value

    for i in range(n):
        single = {k: one(v, i) for k, v in batch.items()}
        single["seat"] = tuple(single["seat"])
        for mb, m1 in zip(mats, sb.actuated_state_space(FULL, **single)):
            np.testing.assert_array_equal(mb[i], m1)  # the same IEEE operations elementwise: bit for bit
        w1, _ = sb.modes(FULL, **{k: v for k, v in single.items() if k not in ("cs", "seat")})
        np.testing.assert_allclose(omega[i], w1, rtol=1e-13)  # batched and single eigh: a few ulps
    # CasADi: every scalar and the per-corner data as symbolic vectors
    sym = {k: ca.SX.sym(k, len(TRIKE[k])) for k in ("x", "y", "ks", "cs", "mu", "kt")}
    scal = {k: ca.SX.sym(k) for k in ("ms", "iy", "ix", "bar0", "bar1", "sx", "sy", "h")}
    mats = sb.actuated_state_space(FULL, ms=scal["ms"], iy=scal["iy"], ix=scal["ix"], **sym,
                                   bars=[(0, 2, scal["bar0"]), (1, 2, scal["bar1"])],
                                   seat=(scal["sx"], scal["sy"], scal["h"]))
    args = [*sym.values(), *scal.values()]
    f = ca.Function("f", args, [ca.vertcat(*(ca.vec(m) for m in mats))])
    point = [TRIKE[k] for k in sym] + [TRIKE["ms"], TRIKE["iy"], TRIKE["ix"], 6.0e3, 1.1e4, *SEAT]
    ref = np.concatenate([m.ravel(order="F") for m in sb.actuated_state_space(FULL, **TRIKE, seat=SEAT)])
    # one formula evaluated twice; CasADi may reorder a sum: a few ulps; measured exact
    np.testing.assert_allclose(np.asarray(f(*point)).ravel(), ref, rtol=1e-13, atol=1e-13)
    # A is affine in a bar rate: its CasADi derivative equals the NumPy central difference
    g = ca.Function("g", args, [ca.jacobian(ca.vec(mats[0]), scal["bar1"])])
    h = 100.0
    up, down = ({**TRIKE, "bars": [TRIKE["bars"][0], (1, 2, 1.1e4 + d)]} for d in (h, -h))
    diff = (sb.state_space(FULL, **up)[0] - sb.state_space(FULL, **down)[0]) / (2 * h)
    # rounding eps·max|A|/h ≈ 2e-16 · 6e3 / 100 ≈ 1e-14; measured 6e-16
    np.testing.assert_allclose(np.asarray(g(*point)).ravel(), diff.ravel(order="F"), atol=1e-12)
    with pytest.raises(ValueError, match="CasADi"):
        sb.modes(FULL, **{**{k: v for k, v in TRIKE.items() if k != "cs"}, "ms": scal["ms"]})


def _with(**changes):
    return {**TRIKE, **changes}


@pytest.mark.parametrize(("dofs", "changes", "match"), [
    (FULL, dict(ks=[3e4, 2e4]), r"^ks has 2 entries but x has 3"),
    (FULL, dict(ms=0.0), r"^ms = 0.0 is not allowed \(allowed: finite, > 0\)"),
    (FULL, dict(mu=[48.0, -1.0, 41.0]), r"^mu\[1\] = -1.0 is not allowed \(allowed: finite, > 0\)"),
    (FULL, dict(kt=np.array([2e5, np.nan, 2e5])), r"^kt\[1\] = nan is not allowed"),
    (FULL, dict(cs=["soft", 1e3, 1e3]), r"^cs\[0\] = 'soft' is not a number"),
    (FULL, dict(ks=3e4), r"^ks = 30000.0 must have one entry per corner"),
    (FULL, dict(x=[]), r"^x is empty"),
    (("pitch", "roll"), {}, r"^dofs = \('pitch', 'roll'\) must be"),
    (("heave", "roll", "pitch"), {}, r"^dofs = .* in that order"),
    ("heave", {}, r"^dofs = 'heave' must be a tuple"),
    (("heave", "yaw"), {}, r"^dofs"),
    (FULL, dict(iy=None), r"^iy is required: 'pitch' is in dofs"),
    (("heave", "pitch"), {}, r"^ix is given but 'roll' is not in dofs"),
    (FULL, dict(bars=[(1, 1, 1e3)]), r"^bars\[0\] joins corners \(1, 1\)"),
    (FULL, dict(bars=[(0, 3, 1e3)]), r"^bars\[0\] joins corners \(0, 3\)"),
    (FULL, dict(bars=[(0, 1)]), r"^bars\[0\] = \(0, 1\) must be \(i, j, k_c\)"),
    (FULL, dict(bars=[(0, 1, -5.0)]), r"^bars\[0\] rate = -5.0 is not allowed \(allowed: finite, >= 0\)"),
    (FULL, dict(seat=(0.1, 0.2)), r"^seat = "),
    (FULL, dict(seat=(0.1, 0.2, np.inf)), r"^seat\[2\] = inf is not allowed \(allowed: finite, real\)"),
    (FULL, dict(y=[0.1, 0.2, 0.3], x=[1.0, 0.0, -1.0]), r"^x, y: pitch and roll need three corners"),
    (("heave", "pitch"), dict(ix=None, x=[0.5, 0.5, 0.5]), r"^x: pitch needs corners at two different x"),
    (FULL, dict(ms=np.full(3, 800.0), iy=np.full(2, 900.0)), r"^parameter arrays do not broadcast"),
    (FULL, dict(outputs=["yaw_accel"]), r"^outputs\[0\]: 'yaw_accel' is not an output"),
    (FULL, dict(outputs="heave_accel"), r"^outputs = 'heave_accel' must be a list"),
    (FULL, dict(corners=("a", "a", "b")), r"^corners = .* 3 different names"),
])
def test_bad_input_is_one_line_naming_the_argument(dofs, changes, match):
    with pytest.raises(ValueError, match=match) as err:
        sb.actuated_state_space(dofs, **_with(**changes))
    assert "\n" not in str(err.value)


def test_names_and_the_matrix_functions_refuse_bad_input_too():
    with pytest.raises(ValueError, match=r"^mu\[0\]"):
        sb.mass_matrix(FULL, ms=1.0, iy=1.0, ix=1.0, mu=[0.0])
    with pytest.raises(ValueError, match=r"^cs has 2 entries but x has 3"):
        sb.damping_matrix(FULL, x=TRIKE["x"], y=TRIKE["y"], cs=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"^y: roll needs corners at two different y"):
        sb.stiffness_matrix(("heave", "roll"), x=[0.0, 0.0], y=[0.4, 0.4], ks=[1.0, 1.0], kt=[1.0, 1.0])
    with pytest.raises(ValueError, match=r"^corners = 0"):
        sb.names(FULL, 0)
    # zero damping and zero bars are allowed: undamped, ±jω only
    A = sb.state_space(FULL, **_with(cs=[0.0, 0.0, 0.0], bars=[(0, 1, 0.0)]))[0]
    assert np.allclose(np.linalg.eigvals(A).real, 0.0, atol=1e-6)
