"""The half-car family: the RMS outputs (exact delay, adaptive quadrature) against Lyapunov on an order-16
Padé plant closed independently and against the ride views' seat PSD, the bump run against superposed
open-loop runs, bad input through the CLI, and the design study through compare."""

from __future__ import annotations

from dataclasses import astuple

import control
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import trapezoid

from tests.conftest import REPO, refused_line
from tests.problems.conftest import design_section_of
from workbench.models import iso2631, pitch_plane, ride, road
from workbench.problems.half_car_active import family
from workbench.spec import load_preset, load_spec

SPEC = REPO / "problems" / "half_car_active.toml"
RMS = tuple(o.name for o in family.HalfCarActive.outputs if o.name.endswith("_rms"))
FINE = np.logspace(-3, 3, 6001)  # Hz: the seat PSD's integration grid


def _setup(tmp_path=None, measurements: str | None = None):
    path = SPEC
    if measurements is not None:  # the spec with other measurements
        path = tmp_path / "measured.toml"
        path.write_text(SPEC.read_text().replace('road_class = "C"',
                                                 f'road_class = "C"\nmeasurements = "{measurements}"'))
    problem = load_spec(path).build()
    return problem.family.setup(problem)


def _lqg(setup):
    from workbench.control.lqg import lqg_design

    weights = load_preset(REPO / "solvers" / "halfcar_lqg.toml").options["output_weights"]
    return control.ss(lqg_design(setup.stochastic_plant(), weights).controller)


def _pade16_rms(setup, k) -> dict[str, float]:
    """The reference: the RMS of every family output by one Lyapunov equation on the order-16 Padé
    stochastic plant, the loop closed by control.interconnect (not closed_loop_matrices), the Wk filter
    in series with the seat acceleration, scipy's Lyapunov solver."""
    from workbench.problems.half_car_active.plant import stochastic_plant

    lp = stochastic_plant(setup.car, setup.speed, setup.weights, 16)
    nz, ny = len(lp.outputs), len(lp.measurements)
    ys = [f"y{i}" for i in range(ny)]
    open_loop = control.ss(lp.A, np.hstack([lp.Bw, lp.Bu]), np.vstack([lp.Cz, lp.Cy]),
                           np.vstack([np.hstack([np.zeros((nz, 1)), lp.Dzu]),
                                      np.hstack([np.zeros((ny, 1)), lp.Dyu])]),
                           inputs=["w", "u0", "u1"], outputs=[*lp.outputs, *ys])
    kk = control.ss(k.A, k.B, k.C, k.D, inputs=ys, outputs=["u0", "u1"])
    wk = control.ss(*iso2631.wk_state_space(), inputs=["seat_accel"], outputs=["seat_wk"])
    out = [*lp.outputs, "seat_wk"]
    loop = control.interconnect([open_loop, kk, wk], inplist=["w"], outlist=out, outputs=out)
    assert loop.poles().real.max() < 0
    P = scipy.linalg.solve_continuous_lyapunov(loop.A, -lp.disturbance_intensity * loop.B @ loop.B.T)
    rms = dict(zip(loop.output_labels, np.sqrt(np.diag(loop.C @ P @ loop.C.T)), strict=True))
    names = {"seat_wk_rms": "seat_wk", "force_front_rms": "effort_front", "force_rear_rms": "effort_rear"}
    return {o: float(rms[names.get(o, o[:-4])]) for o in RMS}


def _agrees(rms: dict[str, float], reference: dict[str, float]) -> bool:
    # the order-16 Padé is all-pass, so it changes only the front-rear cross term, and within 1e-6 of
    # e^{-jωτ} up to 19 Hz (asserted below); above it the cross term oscillates with period 2π/τ and
    # nearly cancels. Measured: at most 2.4e-7 (LQG seat Wk); the quadrature's own estimate is 1e-9 and
    # the Lyapunov rounding (κ ≲ 1e7 with the Kalman filter's fast poles) 1e-9: 1e-6 relative
    return all(rms[o] == pytest.approx(reference[o], rel=1e-6, abs=1e-12) for o in RMS)


@pytest.mark.parametrize("design", ["passive", "lqg"])
def test_rms_with_the_exact_delay_equals_lyapunov_on_an_order_16_pade_plant(monkeypatch, design) -> None:
    """The family's RMS outputs (adaptive quadrature on the road plant, the rear road exactly L / V behind)
    against the order-16 Padé Lyapunov reference (_pade16_rms). LQG: its seat Wk also against ∫ S_Wk df
    of the ride views' PSD, and the order-8 value it replaced is 1.0 % lower (the loop's Kalman filter
    models the rear road through that Padé). A rear road without delay fails the comparison."""
    from workbench.control.stationary import closed_loop_matrices, closed_loop_rms, controller_matrices
    from workbench.models.spectral import pade_delay

    problem = load_spec(SPEC).build()
    setup = problem.family.setup(problem)
    tau = setup.delay
    A, B, C, D = pade_delay(tau, 16)
    omega = 2 * np.pi * np.linspace(0.01, 19.0, 4000)
    R = np.array([(C @ np.linalg.solve(1j * w * np.eye(16) - A, B) + D)[0, 0] for w in omega])
    assert np.abs(R - np.exp(-1j * omega * tau)).max() < 1e-6  # the reference's delay (2.1e-6 at 20 Hz)

    k = setup.zero_controller() if design == "passive" else _lqg(setup)
    matrices = controller_matrices(control.ss(k), setup.nmeas, setup.ncon)
    abscissa, rms = family.stationary_rms(setup, matrices)
    reference = _pade16_rms(setup, control.ss(k))
    assert abscissa < 0 and _agrees(rms, reference), {o: rms[o] / reference[o] - 1 for o in RMS if rms[o]}
    # the requested variance tolerance, halved for the RMS (measured 1e-9)
    assert 0 < rms["rms_error"] <= family.RMS_RTOL / 2

    lp8 = setup.stochastic_plant()
    old = closed_loop_rms(lp8, *closed_loop_matrices(lp8, *matrices))
    if design == "passive":
        # the order-8 Padé plant of the design: within its delay error (7.4e-4 up to 10 Hz, test_plant;
        # measured 1.6e-4 on the seat Wk)
        for o in ("heave_accel", "pitch_accel", "travel_front", "tyre_load_rear"):
            assert float(old[o]) == pytest.approx(rms[f"{o}_rms"], rel=3e-4), o
    else:
        views = family.ride_views(problem.parameters, setup.controller_record(k), FINE)
        variance = trapezoid(views.seat_wk, FINE)
        # 6001 log-spaced points over 1e-3–1e3 Hz: the trapezoid's error 1e-6 (test_ride_views), Wk
        # removes what lies outside; measured 8.8e-7
        assert variance == pytest.approx(rms["seat_wk_rms"] ** 2, rel=1e-5)
        # the order-8 Padé loop's heave RMS is 3 % lower: the exact delay is what the output now reports
        assert float(old["heave_accel"]) < (1 - 1e-2) * rms["heave_accel_rms"]

    # mutation: the rear wheel on the front's road at the same instant (the CSD's cross terms real)
    exact = family.road_velocity_csd
    monkeypatch.setattr(family, "road_velocity_csd",
                        lambda s: (lambda w: np.abs(exact(s)(w)).astype(complex)))
    _, mutant = family.stationary_rms(setup, matrices)
    assert not _agrees(mutant, reference)


def test_passive_bump_run_is_the_front_run_plus_the_rear_run_lagged_by_the_wheelbase() -> None:
    """u = 0: linearity and time invariance; the pitch-plane model run once per input by ride.lsim, the
    rear run shifted by L/V (an integer number of steps), summed: the family's run to rounding."""
    setup = _setup()
    response = family.bump_response(setup, (np.zeros((0, 0)), np.zeros((0, setup.nmeas)),
                                            np.zeros((2, 0)), np.zeros((2, setup.nmeas))))
    A, B, C, D = (np.asarray(m, float) for m in pitch_plane.actuated_state_space(*astuple(setup.car)))
    t = response.t
    dt = t[1] - t[0]
    tau = setup.car.wheelbase / setup.speed
    lag = round(tau / dt)
    assert lag * dt == pytest.approx(tau, rel=1e-12)
    grid = dt * np.arange(t.size + 1)
    velocity = np.diff(np.asarray(road.bump(setup.speed * grid, setup.bump_height, setup.bump_length))) / dt
    front = ride.lsim(A, B[:, :1], C, D[:, :1], velocity, dt)
    rear = ride.lsim(A, B[:, 1:2], C, D[:, 1:2], velocity, dt)
    rear = np.vstack([np.zeros((lag, C.shape[0])), rear[:-lag]])
    for name in ("heave_accel", "pitch_accel", "travel_front", "travel_rear", "tyre_load_front",
                 "tyre_load_rear"):
        want = front[:, pitch_plane.OUTPUTS.index(name)] + rear[:, pitch_plane.OUTPUTS.index(name)]
        # the same exact-ZOH propagations in another order: 1e-9 of the peak
        np.testing.assert_allclose(response.signals[name], want, atol=1e-9 * np.abs(want).max())
    # the run settles: its last 100 steps (0.05 s) are a hundred times below the peak (3 s after the bump,
    # the slowest mode decays as e^{-1.2 t})
    assert np.abs(response.signals["travel_front"][-100:]).max() < 1e-2 * np.abs(want).max()


def test_bad_input_is_refused_in_one_line(tmp_path, cli) -> None:
    text = SPEC.read_text()
    cases = [('road_class = "C"', 'road_class = "C"\nmeasurements = "travel_front, roll_rate"',
              "unknown measurement 'roll_rate'"),
             ('road_class = "C"', 'road_class = "C"\nheave_weight = "1/(s - 2)"', "heave_weight"),
             ('road_class = "C"', 'road_class = "C"\nms = "-690 kg"', "ms"),
             ('road_class = "C"', 'road_class = "Z"', "road_class"),
             ("spread_mass = 0.2", "spread_mass = 1.5", "spread_mass")]
    for k, (old, new, message) in enumerate(cases):
        path = tmp_path / f"bad{k}.toml"
        path.write_text(text.replace(old, new))
        line = refused_line(cli("validate", str(path)))
        assert message in line, line


@pytest.mark.slow
def test_the_design_study_runs_through_compare(tmp_path, cli) -> None:
    from workbench.store import Store

    out = tmp_path / "out"
    # the spec's study without its μ-synthesis (3.5 min; its μ is checked by the D–K tests of control/)
    proc = cli("compare", str(SPEC), "--solvers", "halfcar_hinf,halfcar_lqg,passive", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    html = (out / "index.html").read_text()
    assert "over the bump" in html and "Robust performance μ" in html
    with Store(out / "results.sqlite") as store:
        results = {r.solver: r for r in store.results()}
    hinf, lqg, passive = results["halfcar_hinf"], results["halfcar_lqg"], results["passive"]
    assert all(r.ok for r in (hinf, lqg, passive))
    # the verified γ (bisection, Bruinsma–Steinbuch) and the family's own norm of the same loop: the norm's
    # relative accuracy is 1e-6 or better
    assert hinf.design.achieved.value == pytest.approx(hinf.outputs["hinf_norm"], rel=1e-6)
    assert hinf.outputs["hinf_norm"] < passive.outputs["hinf_norm"]
    # both active designs lower the seat's Wk acceleration against the passive car
    assert max(hinf.outputs["seat_wk_rms"], lqg.outputs["seat_wk_rms"]) < passive.outputs["seat_wk_rms"]
    assert passive.outputs["force_front_rms"] == 0.0


@pytest.mark.parametrize("measurements", [None, "heave_accel, pitch_accel, travel_front, travel_rear"])
def test_the_hinf_design_achieves_its_verified_gamma_and_is_measured_by_the_family(tmp_path,
                                                                                   measurements) -> None:
    """The generic H∞ synthesis on the family's plant: the family's own closed-loop norm (design_metrics) is
    the verified γ; the passive car's norm is larger, and the RMS of the design is finite. With
    accelerometers the force reaches the measurements directly (D22 ≠ 0)."""
    from workbench.control.hinf import hinf_synthesis

    setup = _setup(tmp_path, measurements)
    res = hinf_synthesis(setup.plant, setup.nmeas, setup.ncon)
    metrics, mu, response = family.design_metrics(setup, res.controller)
    # two evaluations of one norm (bisection to 1e-3 brackets the claim; the verified value is a norm): 1e-6
    assert metrics["hinf_norm"] == pytest.approx(res.achieved, rel=1e-6)
    passive, _, _ = family.design_metrics(setup, setup.zero_controller())
    assert metrics["hinf_norm"] < passive["hinf_norm"]
    assert metrics["spectral_abscissa"] < 0 and mu is not None and response is not None
    assert np.isfinite(metrics["seat_wk_rms"]) and metrics["mu_rp_peak"] >= metrics["mu_rs_peak"] * (1 - 1e-9)


def test_the_pade_order_domain_is_what_the_spectral_model_builds():
    from workbench.models.spectral import PADE_MAX_ORDER
    from workbench.problems.base import PADE_ORDERS

    assert (PADE_ORDERS.lower, PADE_ORDERS.upper) == (1.0, float(PADE_MAX_ORDER)) and PADE_ORDERS.integer


# ------------------------------------------------------------ issue 12: the design page's figures
@pytest.fixture(scope="module")
def hinf_section():
    """The design section of the passive car and the H∞ design (two runs, no CLI)."""
    return design_section_of(SPEC, ("passive", "halfcar_hinf"))


def test_the_mu_lower_bound_never_exceeds_the_upper_bound(hinf_section) -> None:
    """Mixed μ (real m_s, I_y, complex performance block): the power-iteration lower bound is certified by an
    explicit Δ (re-verified: σ_min(I − MΔ) ≤ 1e-10 (1 + σ̄(M) σ̄(Δ))), so at every frequency it is at most
    μ, hence at most the balanced upper bound; the plot draws both and the line μ = 1."""
    _, results, section = hinf_section
    for r in results:
        curve = r.design.mu
        assert curve.rp_lower is not None and curve.rp_lower.shape == curve.omega.shape
        # the certificate's backward error 1e-10 in M moves μ by at most about that much, relative: 1e-9
        assert np.all(curve.rp_lower <= curve.rp_upper * (1 + 1e-9))
        # not a trivial bound, though the two need not meet: the balanced upper bound covers the real blocks
        # as complex scalars (the complex power iteration reaches it within 0.5 % at the H∞ design's peak)
        # and real μ may lie well below; the peaks measured: lower / upper = 0.85 (passive), 0.83 (H∞)
        assert np.all(curve.rp_lower > 0) and curve.rp_lower.max() >= 0.5 * curve.rp_upper.max()
    mu = next(f for f in section.figures if getattr(f, "ylabel", "") == "μ (RP)")
    assert {mu.curves[k].style for k in mu.curves} == {"line", "dashed", "reference"}
    assert "μ = 1" in mu.curves and mu.colors["passive upper"] == mu.colors["passive lower"]
    assert {c.key: c.below for c in section.columns}["mu_rp_peak"] == 1.0


def test_the_singular_values_are_python_controls_and_peak_at_the_hinf_norm(hinf_section) -> None:
    """σ_max and σ_min of the weighted closed loop (disturbances → performance outputs) against
    python-control's singular_values_response; the σ_max peak of the H∞ design is its verified norm."""
    from workbench.control.hinf import lower_lft
    from workbench.problems.design_section import SIGMA_FLOOR, SIGMA_OMEGA

    problem, results, section = hinf_section
    setup = problem.family.setup(problem)
    sigma = next(f for f in section.figures if getattr(f, "ylabel", "") == "singular value (dB)")
    for r in results:
        loop = lower_lft(setup.plant, r.design.controller.system(), setup.nmeas, setup.ncon)
        reference = np.asarray(control.singular_values_response(loop, np.asarray(SIGMA_OMEGA)).magnitude)
        reference = reference.reshape(-1, SIGMA_OMEGA.size)
        top = 10 ** (sigma.curves[f"{r.solver} σ_max"].y / 20)
        # two evaluations of the SVD of one frequency response: rounding (κ ≲ 1e6 of the pencil), 1e-9
        np.testing.assert_allclose(top, reference[0], rtol=1e-9)
        # σ_min drawn: the smallest singular value not zero to rounding (python-control leaves ≲ 1e-14 σ_max
        # of a zero one; SIGMA_FLOOR is 1e-10); the H∞ loop's rank is 3 of 5 disturbances, the passive one's 1
        rank = np.count_nonzero(reference > SIGMA_FLOOR * reference[0], axis=0)
        assert set(rank) == ({1} if r.solver == "passive" else {3})
        if r.solver != "passive":
            bottom = 10 ** (sigma.curves[f"{r.solver} σ_min"].y / 20)
            np.testing.assert_allclose(bottom, reference[2], rtol=1e-9)
        # a supremum the grid approaches from below (points 2.3 % apart): within 1 %
        assert 0.99 * r.outputs["hinf_norm"] <= top.max() <= r.outputs["hinf_norm"] * (1 + 1e-9)


def test_the_transmissibilities_are_bode_diagrams_with_the_low_frequency_asymptote(hinf_section) -> None:
    """Heave and pitch transmissibilities as complex responses: on a slow road the passive body follows it,
    so the heave acceleration per metre of elevation tends to −ω² (|H| / ω² → 1, phase ±180°) and the pitch
    one per radian of road pitch to −ω²; every design's phase drawn is continuous."""
    from workbench.figures import BodePlot
    from workbench.report.plots import bode_phase

    _, _, section = hinf_section
    bodes = {f.caption.split(" transmissibility")[0]: f for f in section.figures if isinstance(f, BodePlot)}
    assert set(bodes) == {"Heave", "Pitch"}
    for bode in bodes.values():
        w0 = bode.omega[0]  # 0.1 Hz: |H| / ω² − 1 is second order in ω / ω_body ≈ 0.1, measured < 3 %
        h = bode.curves["passive"]
        assert abs(h[0]) / w0 ** 2 == pytest.approx(1.0, rel=0.03)
        # the phase leaves ±180° at first order in ω (the damping, 2ζ ω / ω_n): measured 3° at 0.1 Hz
        assert abs(abs(np.degrees(bode_phase(h))[0]) - 180) < 6
        for label, h in bode.curves.items():
            assert np.all(np.abs(np.diff(np.degrees(bode_phase(h)))) < 90), label
