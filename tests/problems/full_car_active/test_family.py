"""The full-car family: the passive car against the passive family, the exact RMS on the grid against
adaptive quadrature and against a Lyapunov solution, the bump run against superposed open-loop runs, the
MPC model against the car, bad input through the CLI, and the design study through compare."""

from __future__ import annotations

import control
import numpy as np
import pytest

from tests.conftest import REPO, refused_line
from tests.problems.conftest import design_section_of
from workbench.models import full_car, ride, road_tracks, spectral
from workbench.problems import full_car_ride
from workbench.problems.full_car_active import family
from workbench.problems.full_car_active import plant as P
from workbench.spec import load_preset, load_spec

SPEC = REPO / "problems" / "full_car_active.toml"
NO_CONTROLLER = (np.zeros((0, 0)), np.zeros((0, 7)), np.zeros((4, 0)), np.zeros((4, 7)))


def _setup() -> family.FullCarSetup:
    problem = load_spec(SPEC).build()
    return problem.family.setup(problem)


def _lqg_matrices(setup: family.FullCarSetup) -> tuple[np.ndarray, ...]:
    from workbench.control.lqg import lqg_design
    from workbench.control.stationary import controller_matrices

    weights = load_preset(REPO / "solvers" / "fullcar_lqg.toml").options["output_weights"]
    k = control.ss(lqg_design(setup.stochastic_plant(), weights).controller)
    return controller_matrices(k, setup.nmeas, setup.ncon)


def _loop(setup: family.FullCarSetup, matrices: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    from workbench.control.stationary import closed_loop_matrices

    return closed_loop_matrices(P.road_plant(setup.car, setup.measurements), *matrices)


def test_passive_car_equals_the_passive_family() -> None:
    """u = 0: the family's grid RMS and vibration total value equal ``full_car_ride.variances`` of the same
    car at one speed (another realisation of the car; the family's grid reaches down to 0.005 Hz where
    the passive family's stops at 0.05 Hz with an ω² tail, measured 1e-8 apart: 1e-6 relative)."""
    setup = _setup()
    rms = family.grid_rms(setup, *_loop(setup, NO_CONTROLLER))
    out = family.summarise(setup, rms)
    values = dict(setup.values)
    var = np.asarray(full_car_ride.variances(values, setup.speed), dtype=float)
    row = {name: k for k, name in enumerate(full_car_ride.ROWS)}
    for name in ("travel_FL", "travel_RR", "tyre_load_FR", "tyre_load_RL"):
        assert rms[name] == pytest.approx(np.sqrt(var[row[name]]), rel=1e-6), name
    k2 = {"seat_z": 1.0, "seat_x": 1.0, "seat_y": 1.0, "seat_rx": 0.63**2, "seat_ry": 0.40**2}  # Clause 8.2
    iso_rows = ("seat_accel_z", "seat_accel_x", "seat_accel_y", "roll_accel", "pitch_accel")
    vtv = np.sqrt(sum(k2[a] * var[row[r]] for (a, _), r in zip(family.SEAT_AXES, iso_rows, strict=True)))
    assert out["seat_vtv"] == pytest.approx(vtv, rel=1e-6)
    assert out["force_front_rms"] == 0.0


def test_lqg_grid_rms_equals_adaptive_quadrature_with_the_exact_road() -> None:
    """LQG loop: the fixed grid (exact isotropic coherency, exact delay e^{-jωτ}) against
    ``spectral.output_variances`` (adaptive Gauss–Kronrod to rtol 1e-8 over 0 < ω < ∞, the warp
    integrator allowed). The grid's own error bounds the agreement: 1e-4 relative in the RMS."""
    setup = _setup()
    Acl, Bcl, Ccl = _loop(setup, _lqg_matrices(setup))
    rms = family.grid_rms(setup, Acl, Bcl, Ccl)
    v = setup.values
    track = 0.5 * (v["front_track"] + v["rear_track"])
    spectrum = road_tracks.iso8608_road("C")

    def csd(w: np.ndarray) -> np.ndarray:
        return road_tracks.velocity_csd(w, setup.speed, spectrum, "full", track_width=track,
                                        wheelbase=setup.road.delay * setup.speed)

    names = ("heave_accel", "roll_accel", "travel_FL", "tyre_load_RR", "effort_RL")
    rows = [P.STOCHASTIC_OUTPUTS.index(n) for n in names]
    ref = spectral.output_variances(Acl, Bcl, Ccl[rows], np.zeros((len(rows), 4)), csd, rtol=1e-8,
                                    breakpoints=(1.0 / setup.road.delay,))
    for name, value in zip(names, ref.value, strict=True):
        assert rms[name] == pytest.approx(np.sqrt(value), rel=1e-4), name


def test_lqg_grid_rms_equals_lyapunov_with_the_design_road() -> None:
    """The limit where both apply: the grid driven by the design plant's own road (the road model's
    rational CSD, Padé delay and first-order coherency) against the Lyapunov RMS of the LQG loop on the
    reduced stochastic plant (``closed_loop_rms``). It checks the warp split and the road model in closed
    loop; the grid's error bounds it: 1e-4 relative."""
    from workbench.control.stationary import closed_loop_matrices, closed_loop_rms

    setup = _setup()
    matrices = _lqg_matrices(setup)
    lp = setup.stochastic_plant()
    exact = closed_loop_rms(lp, *closed_loop_matrices(lp, *matrices))
    model = P.road_model(setup.road, P.warp_split(setup.car))
    omega, _ = family._grid()
    G = np.array([model(1j * w)[:4] for w in omega])
    S = G @ np.conj(np.swapaxes(G, 1, 2)) / np.pi  # unit two-sided white → one-sided per rad/s
    rms = family.grid_rms(setup, *_loop(setup, matrices), csd=S)
    for name in ("heave_accel", "pitch_accel", "roll_accel", "travel_RL", "tyre_load_FL", "effort_FR"):
        assert rms[name] == pytest.approx(exact[name], rel=1e-4), name


def test_passive_bump_run_is_the_superposition_of_the_front_and_rear_runs() -> None:
    """u = 0: the unreduced car run once for the front-left input by ``ride.lsim``, the rear-left run that
    input shifted by L/V (a whole number of steps), summed: the family's run to 1e-9 of the peak (the same
    exact-ZOH propagations in another order); the right wheels see nothing, yet roll is excited."""
    setup = _setup()
    response = family.bump_response(setup, NO_CONTROLLER)
    A, B, C, D = (np.asarray(m, dtype=float) for m in full_car.state_space(setup.car))
    t = response.t
    dt = t[1] - t[0]
    lag = round(setup.road.delay / dt)
    assert lag * dt == pytest.approx(setup.road.delay, rel=1e-12)
    velocity = family.bump_road(setup, dt, t.size)[:, 0]
    front = ride.lsim(A, B[:, :1], C, D[:, :1], velocity, dt)
    rear = ride.lsim(A, B[:, 2:3], C, D[:, 2:3], velocity, dt)
    rear = np.vstack([np.zeros((lag, C.shape[0])), rear[:-lag]])
    for name in ("heave_accel", "pitch_accel", "roll_accel", "travel_FR", "tyre_load_RL"):
        want = front[:, full_car.OUTPUTS.index(name)] + rear[:, full_car.OUTPUTS.index(name)]
        np.testing.assert_allclose(response.signals[name], want, atol=1e-9 * np.abs(want).max())
    assert np.abs(response.signals["roll_accel"]).max() > 1.0


def test_mpc_model_predicts_the_car() -> None:
    """One step of the prediction model from a state of the unreduced car (a warp ξ included) equals the
    car's exact ZOH step and outputs (1e-9 relative): the reduced coordinates, the held force and the warp
    column ``C p``."""
    setup = _setup()
    dt = 0.01
    model = setup.mpc_model(dt)
    lp = P.road_plant(setup.car, setup.measurements)
    split = P.warp_split(setup.car)
    rng = np.random.default_rng(3)
    x = rng.normal(size=15) * 1e-2
    u_prev, u = rng.normal(size=4) * 500, rng.normal(size=4) * 500
    phi, gamma = ride.discretise(lp.A, lp.Bu, dt)
    x1 = phi @ x + gamma @ u
    rows = [lp.output_index(n) for n in P.PERFORMANCE]
    want = lp.Cz[rows] @ x1 + lp.Dzu[rows] @ u
    xi = split.left @ x
    assert split.left @ x1 == pytest.approx(xi, abs=1e-15)  # the forces do not move the warp
    state = model.A @ np.r_[split.R @ x, u_prev] + model.B @ u
    got = model.C @ state + model.F[:, 0] * xi
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_bad_input_is_refused_in_one_line(tmp_path, cli) -> None:
    text = SPEC.read_text()
    anchor = 'road_class = "C"'
    cases = [(anchor, f'{anchor}\nmeasurements = "travel_FL, yaw_rate"', "unknown measurement 'yaw_rate'"),
             (anchor, f'{anchor}\nroll_weight = "1/(s - 2)"', "roll_weight"),
             (anchor, f'{anchor}\nsprung_mass = "-1460 kg"', "sprung_mass"),
             ('coherence = "isotropic"', 'coherence = "independent"', "coherence"),
             ("spread_roll_inertia = 0.2", "spread_roll_inertia = 1.0", "spread_roll_inertia"),
             (anchor, f'{anchor}\npade_order = 0', "pade_order")]
    for k, (old, new, message) in enumerate(cases):
        path = tmp_path / f"bad{k}.toml"
        path.write_text(text.replace(old, new))
        line = refused_line(cli("validate", str(path)))
        assert message in line, line


@pytest.mark.slow
def test_the_design_study_runs_through_compare(tmp_path, cli) -> None:
    from workbench.store import Store

    out = tmp_path / "out"
    # the spec's study without its μ-synthesis (several minutes; D–K is checked by the tests of control/)
    proc = cli("compare", str(SPEC), "--solvers", "fullcar_hinf,fullcar_lqg,fullcar_mpc,passive",
               "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    html = (out / "index.html").read_text()
    assert "over the bump" in html and "Robust performance μ" in html
    with Store(out / "results.sqlite") as store:
        results = {r.solver: r for r in store.results()}
    hinf, lqg, mpc, passive = (results[s] for s in ("fullcar_hinf", "fullcar_lqg", "fullcar_mpc", "passive"))
    assert all(r.ok for r in (hinf, lqg, mpc, passive))
    # the verified γ and the family's own norm of the same loop: the norm's relative accuracy is 1e-6
    assert hinf.design.achieved.value == pytest.approx(hinf.outputs["hinf_norm"], rel=1e-6)
    assert hinf.outputs["mu_rp_peak"] >= hinf.outputs["mu_rs_peak"] * (1 - 1e-9)
    # every active design lowers the seat's vibration total value against the passive car
    assert max(r.outputs["seat_vtv"] for r in (hinf, lqg, mpc)) < passive.outputs["seat_vtv"]
    # the MPC's hard force limit holds over the bump (OSQP's tolerance 1e-6 relative)
    assert mpc.outputs["bump_force_peak"] <= 2000.0 * (1 + 1e-5)


@pytest.mark.slow
def test_the_mpc_runs_on_the_road_warp_not_on_a_load_left_from_rest() -> None:
    """The road warp (front minus rear road roll) is an integrator no force reaches, so a simulation
    started at rest carries −(warp at t = 0) as a constant spring load for the whole run. Started on the
    road's static warp (``road_start``) the travels have no such offset. Seeded road (seed 3, 10 s, the
    first 2 s dropped; about 45 s of MPC steps): from rest the mean travel is 8–13 % of its RMS here; on
    the static warp the mean left is the 8 s record's low-frequency content (measured ≤ 1.5 %): bound
    4 %."""
    from workbench.solvers import solve

    fam = family
    problem = load_spec(SPEC).build()
    design = solve(problem, load_preset("fullcar_mpc"), 0).design.mpc
    setup = problem.family.setup(problem)
    dt = design.dt / max(1, int(np.ceil(design.dt / fam.BUMP_STEP)))
    velocity, start = fam.mpc_road(setup, dt, 10.0, 3)
    travels = [P.STOCHASTIC_OUTPUTS.index(f"travel_{c}") for c in ("FL", "FR", "RL", "RR")]

    def offsets(road_start):
        y = fam.simulate_mpc(setup, design, velocity, dt, road_start).y[int(round(2.0 / dt)):, travels]
        return np.abs(y.mean(axis=0)) / np.sqrt((y**2).mean(axis=0))

    assert np.all(offsets(start) < 0.04)
    assert np.max(offsets(None)) > 0.05  # the start at rest shows the load the test guards against


# ------------------------------------------------------------ issue 12: the design page's figures
@pytest.fixture(scope="module")
def lqg_section():
    """The design section of the passive car and the LQG design (two runs, no CLI)."""
    return design_section_of(SPEC, ("passive", "fullcar_lqg"))


def test_the_bode_diagrams_of_the_passive_car_are_the_passive_familys(lqg_section) -> None:
    """u = 0: the heave, pitch and roll transmissibilities drawn as Bode diagrams equal, in magnitude and
    unwrapped phase, the complex responses of the passive family's car (``full_car.state_space``, another
    realisation of the car); every design's phase is continuous."""
    from workbench.figures import BodePlot
    from workbench.problems import ride_views as rv
    from workbench.report.plots import bode_phase

    problem, _, section = lqg_section
    bodes = {f.caption.split(" transmissibility")[0]: f for f in section.figures if isinstance(f, BodePlot)}
    assert set(bodes) == {"Heave", "Pitch", "Roll"}
    values = dict(problem.parameters)
    reference = rv.pattern_responses(full_car_ride.velocity_loop(values), full_car_ride.BODY_ROWS,
                                     full_car_ride.road_patterns(values), rv.FREQ)
    for name, bode in bodes.items():
        h, ref = bode.curves["passive"], reference[name.lower()]
        np.testing.assert_allclose(bode.omega, 2 * np.pi * rv.FREQ, rtol=1e-15)
        # the loop closed with u = 0 (closed_loop_matrices on the family's road plant) against the passive
        # family's car: measured equal to the last bit; 1e-6 would still admit a realisation's rounding
        np.testing.assert_allclose(h, ref, rtol=1e-6)
        np.testing.assert_allclose(bode_phase(h), bode_phase(ref), atol=1e-6)
        for label, g in bode.curves.items():
            assert np.all(np.abs(np.diff(np.degrees(bode_phase(g)))) < 90), label


def test_the_mu_bounds_and_singular_values_of_the_full_car(lqg_section) -> None:
    """Mixed μ with three real blocks: the power-iteration lower bound ≤ the balanced upper bound at every
    frequency (certified Δ; re-verification 1e-10 relative); σ_max of the weighted loop against
    python-control and at most the reported H∞ norm, within 1 % of it on the grid."""
    from workbench.control.hinf import lower_lft
    from workbench.problems.design_section import SIGMA_OMEGA

    problem, results, section = lqg_section
    setup = problem.family.setup(problem)
    sigma = next(f for f in section.figures if getattr(f, "ylabel", "") == "singular value (dB)")
    for r in results:
        curve = r.design.mu
        assert np.all(curve.rp_lower <= curve.rp_upper * (1 + 1e-9)) and np.all(curve.rp_lower > 0)
        loop = lower_lft(setup.plant, r.design.controller.system(), setup.nmeas, setup.ncon)
        reference = np.asarray(control.singular_values_response(loop, np.asarray(SIGMA_OMEGA)).magnitude)
        top = 10 ** (sigma.curves[f"{r.solver} σ_max"].y / 20)
        # the SVD of one frequency response evaluated twice: rounding, 1e-9
        np.testing.assert_allclose(top, reference.reshape(-1, SIGMA_OMEGA.size)[0], rtol=1e-9)
        assert 0.99 * r.outputs["hinf_norm"] <= top.max() <= r.outputs["hinf_norm"] * (1 + 1e-9)
    assert {c.key: c.below for c in section.columns}["mu_rs_peak"] == 1.0
