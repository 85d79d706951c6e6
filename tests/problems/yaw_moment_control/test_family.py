"""The yaw-moment family: per-candidate RMS against an independent closed loop and quadrature, NumPy
against CasADi, bad input through the CLI, and a small design study that runs and renders."""

from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
import pytest
from scipy.integrate import quad

from tests.conftest import REPO, refused_line
from tests.problems.conftest import assert_symbolic_matches
from workbench.models import bicycle
from workbench.problems.yaw_moment_control import plant
from workbench.problems.yaw_moment_control.family import YawMomentControl, vehicle, weights
from workbench.spec import load_spec

PI_SPEC = REPO / "problems" / "yaw_moment_control_pi.toml"
DESIGNS_SPEC = REPO / "problems" / "yaw_moment_control_designs.toml"
GAINS = np.array([[3.0e4, 1.0e5, 1.8e5], [6.0e4, 8.0e5, -2.0e4], [1.5e4, 2.0e5, 5.0e4]])


def _quadrature_rms(kp: float, ki: float, kb: float, params: bicycle.BicycleParams) -> dict[str, float]:
    """RMS for unit-intensity white steer, the loop closed by python-control and E[z²] by quadrature."""
    values = YawMomentControl.parameters
    defaults = {p.name: p.default for p in values}
    lp = plant.stochastic_plant(params, defaults["speed"], weights(defaults))
    n = lp.n_states
    open_loop = control.ss(lp.A, np.hstack([lp.Bw, lp.Bu]), np.vstack([lp.Cz, lp.Cy]),
                           np.vstack([np.hstack([np.zeros((3, 1)), lp.Dzu]),
                                      np.hstack([np.zeros((2, 1)), lp.Dyu])]),
                           inputs=["w", "u"], outputs=["e", "b", "m", "y1", "y2"], states=n)
    pi = control.ss(control.tf([kp, ki], [1.0, 0.0]))
    k = control.ss(pi.A, np.hstack([pi.B, np.zeros((1, 1))]), pi.C, np.hstack([pi.D, [[kb]]]),
                   inputs=["y1", "y2"], outputs=["u"])
    loop = control.interconnect([open_loop, k], inplist=["w"], outlist=["e", "b", "m"])
    out = {}
    for row, name in enumerate(("tracking_error", "sideslip", "yaw_moment")):
        def power(w: float, row: int = row) -> float:
            return float(abs(loop(1j * w)[row, 0]) ** 2)

        # |H|² falls as ω⁻² at least (the steer weight is strictly proper): quad on [0, ∞) converges
        out[name] = np.sqrt(quad(power, 0, np.inf, epsabs=0, epsrel=1e-9, limit=500)[0] / np.pi)
    return out


def test_per_candidate_rms_matches_an_independent_loop_by_quadrature() -> None:
    problem = load_spec(PI_SPEC).build()
    ev = problem.evaluate(GAINS)
    nominal = vehicle({p.name: p.default for p in YawMomentControl.parameters})
    corners = plant.stiffness_vertices(nominal, 0.3)
    for i, (kp, ki, kb) in enumerate(GAINS):
        expected = [_quadrature_rms(kp, ki, kb, p) for p in (nominal, *corners)]
        # Lyapunov (exact) against adaptive quadrature at rtol 1e-9: agreement to 1e-6
        for output, signal in (("tracking_rms", "tracking_error"), ("sideslip_rms", "sideslip"),
                               ("yaw_moment_rms", "yaw_moment")):
            assert ev.outputs[output][i] == pytest.approx(expected[0][signal], rel=1e-6)
            worst = max(e[signal] for e in expected)
            assert ev.outputs[f"{output}_worst"][i] == pytest.approx(worst, rel=1e-6)


def test_spectral_abscissa_is_the_worst_corner_pole() -> None:
    problem = load_spec(PI_SPEC).build()
    ev = problem.evaluate(GAINS)
    nominal = vehicle({p.name: p.default for p in YawMomentControl.parameters})
    speed = 80 / 3.6
    for i, (kp, ki, kb) in enumerate(GAINS):
        worst = -np.inf
        for p in (nominal, *plant.stiffness_vertices(nominal, 0.3)):
            # the bicycle with u = kp e + ki ∫e + kb β, e = V δ/L − r (δ = 0 for the poles), by hand
            A, B, _, _ = (np.asarray(m, float) for m in bicycle.state_space(*p.astuple(), speed))
            b = B[:, 1]
            acl = np.zeros((3, 3))  # states β, r, ∫e
            acl[:2, :2] = A + np.outer(b, [kb, -kp])
            acl[:2, 2] = b * ki
            acl[2, 1] = -1.0
            worst = max(worst, np.linalg.eigvals(acl).real.max())
        # the steer-weight pole (−10 rad/s) is in the loop too
        assert ev.outputs["spectral_abscissa"][i] == pytest.approx(max(worst, -10.0), rel=1e-9)


def test_numpy_and_casadi_agree() -> None:
    problem = load_spec(PI_SPEC).build()
    assert_symbolic_matches(problem, GAINS, steps=np.array([10.0, 100.0, 10.0]), rtol=1e-8, grad_rtol=1e-4)


DESIGNS = DESIGNS_SPEC.read_text()
CASES = [
    ("unstable weight", 'tracking_weight = "10/(s - 2)"', "tracking_weight is not stable (pole at 2)"),
    ("improper steer weight", 'steer_weight = "0.02"', "steer_weight must be strictly proper"),
    ("unknown surface", 'surfaces = "dry_road, sand"', "unknown surface 'sand'; allowed: dry_road"),
    ("unknown manoeuvre", 'manoeuvres = "j_turn"', "unknown manoeuvre 'j_turn'"),
    ("unknown measurement", 'measurements = "yaw_rate_error, lateral_acceleration"',
     "'lateral_acceleration' is not a measurement of the loop; allowed: yaw_rate_error, sideslip"),
    ("negative stiffness", "cf = -160000.0", "cf = -160000 N/rad must be > 0 N/rad"),
    ("lf zero", "lf = 0.0", "lf = 0 m must be > 0 m"),
    ("friction above 2", "friction = 2.5", "friction = 2.5 must be in (0, 2]"),
    ("non-finite", "yaw_inertia = nan", "yaw_inertia"),
    ("moment beyond braking", "max_yaw_moment = 20000.0", "exceeds μ m g w / 2"),
    ("speed outside its range", 'speed = "40 m/s"', "must lie in [speed_min, speed_max]"),
]


@pytest.mark.parametrize(("label", "edit", "expected"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_and_exit_2(tmp_path, cli, label: str, edit: str, expected: str) -> None:
    path = tmp_path / "bad.toml"
    key = edit.split(" = ")[0]
    text = "\n".join(line for line in DESIGNS.splitlines() if not line.startswith(f"{key} = "))
    path.write_text(text.replace("[parameters]\n", f"[parameters]\n{edit}\n", 1))
    proc = cli("validate", str(path))
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert expected in lines[0], lines[0]


def test_a_gain_that_is_not_a_gain_cannot_be_a_variable(tmp_path, cli) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(PI_SPEC.read_text().replace("[variables.kb]", '[variables.mass]\nlower = "1000 kg"\n'
                                                'upper = "2000 kg"\n\n[variables.kb]'))
    proc = cli("validate", str(path))
    assert proc.returncode == 2 and "mass cannot be a decision variable" in proc.stderr, proc.stderr


@pytest.mark.slow
def test_a_small_design_study_runs_and_renders(tmp_path, cli) -> None:
    from workbench.store import Store

    spec = tmp_path / "yaw_small.toml"
    spec.write_text(DESIGNS.replace("speed_points = 5", 'speed_points = 1\nsurfaces = "wet_grass"\n'
                                    'manoeuvres = "sine_with_dwell"'))
    proc = cli("compare", str(spec), "--solvers", "yaw_hinf,passive", "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    html = (tmp_path / "out" / "index.html").read_text()
    assert "Yaw rate in the sine with dwell on wet_grass" in html and "Robust performance μ" in html
    with Store(tmp_path / "out" / "results.sqlite") as store:
        results = {r.solver: r for r in store.results()}
    hinf, passive = results["yaw_hinf"], results["passive"]
    assert hinf.design.achieved.value == pytest.approx(hinf.outputs["hinf_norm"], rel=1e-6)
    # the controller improves the nominal weighted norm against the uncontrolled car
    assert hinf.outputs["hinf_norm"] < passive.outputs["hinf_norm"]
    assert replace(hinf.design, time_response=None).mu is not None


# ------------------------------------------------------------------ LQG and MPC through the generic solvers
def _designs_setup():
    problem = load_spec(DESIGNS_SPEC).build()
    return problem, problem.family.setup(problem)


def test_the_lqg_cost_is_the_h2_norm_squared_of_its_closed_loop() -> None:
    from workbench.control.lqg import lqg_design
    from workbench.control.norms import h2_norm
    from workbench.spec import load_preset

    _, setup = _designs_setup()
    lp = setup.stochastic_plant()
    weights_ = load_preset(REPO / "solvers" / "yaw_lqg.toml").options["output_weights"]
    design = lqg_design(lp, weights_)
    k = control.ss(design.controller)
    assert not np.any(lp.Dyu) and not np.any(k.D)  # y = Cy x + v, u = Ck xk: the loop below is exact
    # closed loop by hand: ẋ = A x + Bw w + Bu Ck xk, ẋk = Ak xk + Bk (Cy x + v), z = Cz x + Dzu Ck xk
    acl = np.block([[lp.A, lp.Bu @ k.C], [k.B @ lp.Cy, k.A]])
    w_half, v_half = np.linalg.cholesky(lp.disturbance_intensity), np.linalg.cholesky(lp.sensor_noise)
    bcl = np.block([[lp.Bw @ w_half, np.zeros((lp.A.shape[0], 2))],
                    [np.zeros((k.A.shape[0], 1)), k.B @ v_half]])
    m_half = np.diag([np.sqrt(weights_.get(name, 0.0)) for name in lp.outputs])
    ccl = m_half @ np.hstack([lp.Cz, lp.Dzu @ k.C])
    loop = control.ss(acl, bcl, ccl, np.zeros((ccl.shape[0], bcl.shape[1])))
    # two Riccati equations (design) against one Lyapunov equation of the assembled loop: the weights span
    # 1e-9 … 4e4, so agreement to 1e-6 relative, not rounding
    assert design.cost == pytest.approx(h2_norm(loop) ** 2, rel=1e-6)


def test_the_mpc_model_is_the_bicycle_sampled_with_a_zero_order_hold() -> None:
    import scipy.signal

    _, setup = _designs_setup()
    dt = 0.02
    model = setup.mpc_model(dt)
    A, B, C, D = (np.asarray(m, float) for m in bicycle.state_space(*setup.vehicle.astuple(), setup.speed))
    i, o = bicycle.INPUTS.index, bicycle.OUTPUTS.index
    ad, bd, _, _, _ = scipy.signal.cont2discrete((A, B[:, [i("yaw_moment"), i("steer")]], C, D[:, :2]), dt,
                                                 method="zoh")
    # SciPy's own matrix exponential of the same augmented matrix: rounding-level agreement
    np.testing.assert_allclose(model.A, ad, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(model.B[:, 0], bd[:, 0], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(model.E0[:, 0], bd[:, 1], rtol=1e-12, atol=1e-15)
    assert not np.any(model.E0[:, 1]) and not np.any(model.E1)  # the reference does not drive the car
    # outputs: r_ref − r from the disturbance r_ref, β, and a_y with the steer feedthrough
    np.testing.assert_array_equal(model.C[0], [0.0, -1.0])
    np.testing.assert_array_equal(model.F[0], [0.0, 1.0])
    np.testing.assert_array_equal(model.C[1:], C[[o("sideslip"), o("lateral_acceleration")]])
    np.testing.assert_array_equal(model.F[1:, 0], D[[o("sideslip"), o("lateral_acceleration")], i("steer")])
    assert D[o("lateral_acceleration"), i("yaw_moment")] == 0  # what lets a_y be an output without u


def _mpc_controller(setup, horizon: int, limit: float = np.inf):
    from workbench.control.mpc import MpcDesign, MpcOptions
    from workbench.problems.yaw_moment_control.mpc import MpcYawController

    options = MpcOptions(horizon=horizon, output_weights={"yaw_rate_error": 400.0, "sideslip": 4e4},
                         input_weight=8.64e-9, u_min=-limit, u_max=limit, eps_abs=1e-10, eps_rel=1e-10,
                         polish=True)
    design = MpcDesign(0.02, options)
    return MpcYawController(design, setup.mpc_model(design.dt)), design


@pytest.mark.parametrize("horizon", [1, 5, 15])
def test_the_unconstrained_mpc_is_the_discrete_lqr(horizon: int) -> None:
    _, setup = _designs_setup()
    controller, design = _mpc_controller(setup, horizon)
    model = controller.model
    q = model.C.T @ np.diag([400.0, 4e4, 0.0]) @ model.C
    gain, _, _ = control.dlqr(model.A, model.B, q, np.array([[8.64e-9]]))
    rng = np.random.default_rng(3)
    for _ in range(5):
        beta, r = rng.normal(scale=[0.02, 0.2])
        controller.reset()
        # no steer, zero reference: the LQR cost-to-go terminal makes every horizon the LQR (Rawlings,
        # Mayne & Diehl 2017, Sec. 2.5); the measurement is (r_ref − r, β) = (−r, β)
        u = controller.step(np.array([-r, beta]), np.zeros(2))
        # OSQP at 1e-10 with polishing against slycot's DARE: 1e-6 relative
        assert u == pytest.approx(float(-(gain @ [beta, r])[0]), rel=1e-6)


def test_a_constrained_mpc_never_exceeds_its_brake_limit_in_the_judged_runs() -> None:
    from workbench.problems.yaw_moment_control import judge

    _, setup = _designs_setup()
    limit = 3000.0  # well below the judge's own saturation (10.76 kN m): the MPC must hold it itself
    controller, _ = _mpc_controller(setup, 15, limit)
    swd = [m for m in judge.standard_manoeuvres(setup.nonlinear, setup.speed) if m.kind == "sine_with_dwell"]
    run, = judge.judge(controller, setup.nonlinear, swd, ["dry_road"], max_yaw_moment=setup.max_yaw_moment)
    peak = np.max(np.abs(run.yaw_moment))
    # the limit is active (the sine with dwell asks for more) and held to OSQP's tolerance (1e-9 relative)
    assert limit * (1 - 1e-3) < peak <= limit * (1 + 1e-9)
    assert controller.statistics.failures == 0 and controller.statistics.steps > 0


def test_an_mpc_preset_naming_an_unknown_output_is_one_line_and_exit_2(tmp_path, cli) -> None:
    solvers = tmp_path / "solvers"
    solvers.mkdir()
    preset = (REPO / "solvers" / "yaw_mpc.toml").read_text()
    preset = preset.replace("[options.output_weights]\n", "[options.output_weights]\nyaw = 1.0\n")
    (solvers / "yaw_mpc_typo.toml").write_text(preset.replace('name = "yaw_mpc"', 'name = "yaw_mpc_typo"'))
    spec = tmp_path / "typo.toml"
    spec.write_text(DESIGNS.replace(DESIGNS[DESIGNS.index("solvers = "):].splitlines()[0],
                                    'solvers = ["yaw_mpc_typo"]'))
    out = tmp_path / "out"
    proc = cli("compare", str(spec), "--out", str(out), cwd=tmp_path)
    line = refused_line(proc)
    assert ("mpc option 'output_weights.yaw': 'yaw' is not an output of yaw_moment_control's prediction "
            "model; allowed: yaw_rate_error, sideslip, lateral_acceleration") in line, line
    assert not (out / "results.sqlite").exists()


def test_an_mpc_with_preview_fails_with_its_reason() -> None:
    from workbench.solvers import solve
    from workbench.spec import load_preset

    problem, _ = _designs_setup()
    preset = load_preset(REPO / "solvers" / "yaw_mpc.toml")
    preset = replace(preset, options={**preset.options, "preview": True})
    result = solve(problem, preset, 0)
    assert result.status == "failed" and "no steer preview" in result.message, result.message
    # a study refuses it before it runs: the setup declares that this family measures no preview
    from workbench.solvers.base import resolve_options
    from workbench.solvers.control_designs import check_mpc

    with pytest.raises(ValueError, match="mpc option 'preview' = true: yaw_moment_control measures its MPC "
                                         "designs without preview; allowed: false"):
        check_mpc(problem, resolve_options(preset))


# ------------------------------------------------------------ issue 12: the design page's μ curve
def test_the_mu_curve_over_speeds_has_a_lower_bound_below_its_upper_bound() -> None:
    """The reported curve is, at each frequency, the largest balanced upper bound over the speed grid and the
    mixed power-iteration lower bound at the speed that has it: a lower bound of that speed's μ (certified
    by an explicit Δ), hence of the largest μ over the speeds; never above the upper bound. Against each
    speed's own sweep (:func:`loop_mu`): the upper curve is their pointwise maximum."""
    from workbench.control.robust import loop_mu
    from workbench.problems.yaw_moment_control import family

    problem = load_spec(DESIGNS_SPEC).build()
    setup = problem.family.setup(problem)
    k = control.ss(setup.zero_controller())
    omega = np.logspace(-1, 3, 60)
    peaks, curve = family._mu_over_speeds(setup, k, omega)
    sweeps = [loop_mu(k, setup.uncertain_plant(v), omega, family.MU_UPPER) for v in setup.speeds]
    # the same bound evaluated again per speed: equal to rounding
    np.testing.assert_allclose(curve.rp_upper, np.max([c.rp_upper for c in sweeps], axis=0), rtol=1e-12)
    assert peaks["mu_rp_peak"] == pytest.approx(curve.rp_upper.max(), rel=1e-12)
    # certified lower bounds (re-verified to a backward error 1e-10 in M): at most μ ≤ the upper bound, 1e-9
    assert np.all(curve.rp_lower <= curve.rp_upper * (1 + 1e-9)) and np.all(curve.rp_lower > 0)
    # at each frequency the speed with the largest upper bound: its own lower bound there (one start, seed 0)
    worst = np.argmax([c.rp_upper for c in sweeps], axis=0)
    own = np.array([sweeps[j].rp_lower[i] for i, j in enumerate(worst)])
    np.testing.assert_allclose(curve.rp_lower, own, rtol=1e-9)
