"""The active-suspension family end to end: designs through the CLI, the report in a browser, and
the per-candidate (batched Lyapunov) and per-design (state-space) paths against each other."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import REPO
from tests.problems.conftest import design_section_of
from workbench.control.hinf import lower_lft
from workbench.control.norms import hinf_norm
from workbench.problems.active_suspension.interconnect import suspension_plant
from workbench.result import Result
from workbench.solvers import solve
from workbench.solvers.base import SolverPreset
from workbench.spec import load_preset, load_spec
from workbench.store import Store

PUBLISHED = {"hinf_comfort": (0.01, 0.94), "hinf_balanced": (0.5, 0.67), "hinf_handling": (0.99, 0.89)}


@pytest.fixture(scope="module")
def musyn_study(tmp_path_factory):
    from tests.conftest import run_cli

    out = tmp_path_factory.mktemp("musyn")
    proc = run_cli("compare", str(REPO / "problems" / "active_suspension_musyn.toml"), "--out", str(out),
                   "--workers", "2", timeout=900)
    assert proc.returncode == 0, proc.stderr
    with Store(out / "results.sqlite") as store:
        results = {r.solver: r for r in store.results()}
    return out, results


SWEEP = np.logspace(-2, 4, 20001)


def _dense_sweep_norm(system, omega=SWEEP) -> float:
    a, b, c, d = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    eye = np.eye(a.shape[0])
    return max(np.linalg.norm(c @ np.linalg.solve(1j * w * eye - a, b) + d, 2) for w in omega)


def test_hinf_designs_achieve_the_published_norms_verified_twice(musyn_study):
    _, results = musyn_study
    for solver, (beta, published) in PUBLISHED.items():
        r = results[solver]
        assert r.status == "feasible", r.message
        loop = lower_lft(suspension_plant(beta), r.design.controller.system(), 2, 1)
        achieved = hinf_norm(loop).norm
        assert achieved <= published * 1.01
        assert r.design.achieved.norm == "hinf"
        assert r.design.achieved.value == pytest.approx(achieved, rel=1e-9)
        assert _dense_sweep_norm(loop) == pytest.approx(achieved, rel=1e-4)  # a second method


def test_musyn_holds_robust_performance_and_beats_the_nominal_designs(musyn_study):
    _, results = musyn_study
    mu = results["musyn"]
    assert mu.status == "feasible", mu.message
    assert mu.objectives["mu_rp_peak"] < 1.0
    assert mu.design.reported["mu_rp_lower"] <= mu.objectives["mu_rp_peak"] * (1 + 1e-6)
    for solver in PUBLISHED:
        assert mu.objectives["mu_rp_peak"] < results[solver].objectives["mu_rp_peak"]
    best = [v for _, v in mu.history]
    assert best == sorted(best, reverse=True) and best[-1] == pytest.approx(mu.objectives["mu_rp_peak"],
                                                                            rel=1e-3)
    # the H2 bound is below every design's comfort, as a lower bound must be
    for r in results.values():
        assert r.outputs["h2_bound_accel_rms"] <= r.outputs["accel_rms"] * (1 + 1e-9)


def test_design_report_opens_in_a_browser(musyn_study, check_page):
    out, results = musyn_study
    page = check_page(out / "index.html")
    text = page["text"]
    assert "Designs compared" in text
    for solver in results:
        assert solver in text
    assert "Robust performance μ" in text and "bump r(t) = 0.025" in text
    assert page["nSvgs"] >= 8  # 3 Bode, 3 bump, σ, μ (a design page draws no optimiser figures)


def test_tuned_gains_per_candidate_equal_the_design_metrics():
    """Batched Lyapunov on the gains (what solvers see) = the state-space path of the report."""
    problem = load_spec(REPO / "problems" / "active_suspension_pid.toml").build()
    x = np.array([12000.0, -1000.0, 150.0, -90.0])
    ev = problem.evaluate(x[None, :])
    run = Result(problem=problem.name, spec_sha256=problem.spec_sha256, solver="by hand", preset_sha256="",
                 seed=0, status="feasible", x=problem.as_dict(x))
    res = problem.family.finish(problem, run)  # builds the controller from x, measures it as a design
    for key in ("accel_rms", "accel_wk_rms", "travel_rms", "tyre_load_rms", "force_rms"):
        assert res.outputs[key] == pytest.approx(float(ev.outputs[key][0]), rel=1e-9)
    assert res.outputs["spectral_abscissa"] == pytest.approx(float(ev.outputs["spectral_abscissa"][0]),
                                                             rel=1e-9)


def test_ipopt_tunes_the_pid_no_worse_than_a_metaheuristic():
    problem = load_spec(REPO / "problems" / "active_suspension_pid.toml").build()
    ip = solve(problem, load_preset("ipopt").with_budget(2000), 0)
    de = solve(problem, load_preset("de").with_budget(2000), 0)
    assert ip.status == "optimal", ip.message
    assert ip.certificate["kkt_residual"] < 1e-6
    assert ip.objectives["accel_rms"] <= de.objectives["accel_rms"] * (1 + 1e-6)
    assert ip.outputs["spectral_abscissa"] <= -0.3 * (1 - 1e-6)
    assert ip.outputs["accel_rms"] >= ip.outputs["h2_bound_accel_rms"]


def test_mpc_respects_its_force_limit_and_reports_simulated_rms():
    problem = load_spec(REPO / "problems" / "active_suspension_mpc.toml").build()
    problem.parameters["road_seconds"] = 4.0  # the family's simulated record (a spec parameter)
    options = {**load_preset("mpc").options,
               "constraints": {"fs": {"limit": 400.0}, "sd": {"limit": 0.04, "soft": True}}}
    preset = SolverPreset("mpc_short", "mpc", options=options)
    r = solve(problem, preset, 0)
    assert r.status == "feasible", r.message
    assert r.outputs["bump_force_peak"] <= 400.0 * (1 + 1e-3)
    simulated_force = r.design.time_response.signals["fs"]
    assert r.design.controller is None and np.max(np.abs(simulated_force)) <= 400.0 * (1 + 1e-3)
    assert r.outputs["hinf_norm"] is None and r.outputs["accel_rms"] > 0
    section = problem.family.design_section(problem, [r])
    assert [row.design for row in section.rows] == ["mpc_short"]
    assert section.rows[0].values["bump_force_peak"] == r.outputs["bump_force_peak"]
    bump_force = section.figures[5]  # Bode xb, sd, ab; bump sd, ab, fs
    assert bump_force.caption.startswith("Actuator force on the bump")
    assert list(bump_force.curves) == ["passive", "mpc_short"]  # drawn with the passive suspension
    # the curve drawn is the simulated one, in kN
    np.testing.assert_array_equal(bump_force.curves["mpc_short"].y, 1e-3 * simulated_force)


def test_a_synthesis_that_fails_numerically_is_a_failed_result_and_the_study_goes_on(tmp_path,
                                                                                   monkeypatch):
    import workbench.control.hinf as hinf
    from workbench import study

    def broken(*args, **kwargs):
        raise RuntimeError("no verified H∞ controller for γ up to 1.1e+18")

    monkeypatch.setattr(hinf, "hinf_synthesis", broken)
    spec = load_spec(REPO / "problems" / "active_suspension_hinf.toml")
    runs = study.plan(spec, [load_preset("hinf_balanced"), load_preset("passive")], [0, 1, 2])
    assert len(runs) == 2  # designs are deterministic: the first seed only
    with Store(tmp_path / "results.sqlite") as store:
        assert study.run_study(runs, store, study.SerialExecutor()) == 2
        results = {r.solver: r for r in store.results()}
    assert results["hinf_balanced"].status == "failed"
    assert "no verified H∞ controller" in results["hinf_balanced"].message
    assert results["passive"].status == "feasible"
    open_loop = suspension_plant(0.5)[:3, :3]  # d → e with u = 0
    assert results["passive"].objectives["hinf_norm"] == pytest.approx(hinf_norm(open_loop).norm, rel=1e-9)


# ------------------------------------------------------------ issue 12: the design page's figures
@pytest.fixture(scope="module")
def passive_and_hinf_section():
    """The design section of the passive suspension and the balanced H∞ design (two runs, no CLI)."""
    return design_section_of(REPO / "problems" / "active_suspension_hinf.toml", ("passive", "hinf_balanced"))


def test_the_bode_diagrams_are_the_passive_quarter_car_transfer_functions(passive_and_hinf_section):
    """Road → xb, sd, ab of the passive car by hand (Eq. 5.49 with u = 0): with Z = k_s + b_s s,
    xb / r = Z k_t / D, sd / r = −m_b s² k_t / D, ab / r = s² xb / r, D = (m_b s² + Z)(m_w s² + Z + k_t) − Z²;
    the figures' complex values and the phase the report draws (unwrapped) equal them."""
    from workbench.figures import BodePlot
    from workbench.problems.active_suspension.plant import QuarterCarParams
    from workbench.report.plots import bode_phase

    _, _, section = passive_and_hinf_section
    bodes = [f for f in section.figures if isinstance(f, BodePlot)]
    assert [b.caption.split(" of ")[0] for b in bodes] == ["Road r → body travel xb / r",
                                                          "Road r → suspension deflection sd / r",
                                                          "Road r → body acceleration ab / r"]
    p = QuarterCarParams.reference()
    s = 1j * bodes[0].omega
    z = p.ks + p.bs * s
    den = (p.mb * s ** 2 + z) * (p.mw * s ** 2 + z + p.kt) - z ** 2
    xb = z * p.kt / den
    for bode, h in zip(bodes, (xb, -p.mb * s ** 2 * p.kt / den, s ** 2 * xb), strict=True):
        assert list(bode.curves) == ["passive", "hinf_balanced"]
        # one linear solve per frequency of the 6-state loop (κ ≲ 1e5 over 0.1–300 rad/s): measured 1.5e-11
        np.testing.assert_allclose(bode.curves["passive"], h, rtol=1e-9)
        # the drawn phase is continuous (no ±360° jumps) and is the closed form's, unwrapped from its first
        # point (rounding of the angle: the relative error above, in radians)
        np.testing.assert_allclose(bode_phase(bode.curves["passive"]), np.unwrap(np.angle(h)), atol=1e-9)
        assert np.all(np.abs(np.diff(np.degrees(bode_phase(bode.curves["hinf_balanced"])))) < 90)
    # sd / r leaves 0° at low frequency and ends near −360° (the wheel hop above it): not wrapped to 0°
    assert np.degrees(bode_phase(bodes[1].curves["passive"]))[-1] < -300


def test_the_mu_plot_has_lower_bounds_below_the_upper_and_the_line_mu_1(passive_and_hinf_section):
    """μ_RP lower bounds (the analysis's power iteration) never exceed the upper bounds at any frequency;
    with one complex actuator block and the full performance block the two-block D-scaling bound is μ
    (Doyle 1982), so the lower bound meets it; the line μ = 1 is drawn; the μ peaks pass below 1."""
    _, results, section = passive_and_hinf_section
    mu = next(f for f in section.figures if getattr(f, "ylabel", "") == "μ (RP)")
    assert mu.curves["μ = 1"].style == "reference" and set(mu.curves["μ = 1"].y) == {1.0}
    for r in results:
        curve = r.design.mu
        assert curve.rp_lower is not None and curve.rs_lower is not None
        # a lower bound is ρ(QM) of a certificate Q: μ ≥ it up to the rounding of ρ and σ̄ (1e-12 relative);
        # 1e-9 leaves the eigenvalue's conditioning room
        assert np.all(curve.rp_lower <= curve.rp_upper * (1 + 1e-9))
        assert np.all(curve.rs_lower <= curve.rs_upper * (1 + 1e-9) + 1e-300)
        # both equal μ here: the power iteration converges to it (tolerance 1e-10); measured gap 1.5e-12
        np.testing.assert_allclose(curve.rp_lower, curve.rp_upper, rtol=1e-6)
        assert mu.curves[f"{r.solver} lower"].style == "dashed"
        np.testing.assert_array_equal(mu.curves[f"{r.solver} upper"].y, curve.rp_upper)
    below = {c.key: c.below for c in section.columns}
    assert below["mu_rs_peak"] == below["mu_rp_peak"] == 1.0 and below["hinf_norm"] is None


def test_the_singular_values_peak_at_the_verified_hinf_norm(passive_and_hinf_section):
    """σ_max of the weighted closed loop over the figure's grid: never above the nominal H∞ norm the family
    reports (a supremum), within 1 % of it on the 400-point grid, and equal to python-control's
    singular_values_response; σ_min is the smallest singular value not zero to rounding."""
    import control

    from workbench.problems.design_section import SIGMA_FLOOR, SIGMA_OMEGA

    problem, results, section = passive_and_hinf_section
    sigma = next(f for f in section.figures if getattr(f, "ylabel", "") == "singular value (dB)")
    setup = problem.family.setup(problem)
    for r in results:
        top = sigma.curves[f"{r.solver} σ_max"].y
        peak = 10 ** (top.max() / 20)
        # the reported norm is the Boyd–Balakrishnan bisection's (relative 1e-9); the grid's maximum is below
        # the supremum and, 400 log-spaced points over 4 decades (2.3 % apart), within 1 % of it
        assert peak <= r.outputs["hinf_norm"] * (1 + 1e-9) and peak >= 0.99 * r.outputs["hinf_norm"]
        loop = lower_lft(setup.plant, r.design.controller.system(), setup.nmeas, setup.ncon)
        reference = np.asarray(control.singular_values_response(loop, np.asarray(SIGMA_OMEGA)).magnitude)
        reference = reference.reshape(-1, SIGMA_OMEGA.size)  # (k, n_ω), largest first
        # both are the SVD of the same frequency response (different evaluations): rounding, 1e-9 relative
        np.testing.assert_allclose(10 ** (top / 20), reference[0], rtol=1e-9)
        # σ_min drawn is the smallest singular value not zero to rounding (python-control's evaluation leaves
        # up to 3e-13 σ_max of a zero one, SIGMA_FLOOR is 1e-10): the weighted loop of three disturbances and
        # three outputs has rank 2 (H∞) or 1 (passive: the sensor noises reach nothing), so σ_3 is never drawn
        rank = np.count_nonzero(reference > SIGMA_FLOOR * reference[0], axis=0)
        assert set(rank) == ({1} if r.solver == "passive" else {2})
        assert (f"{r.solver} σ_min" in sigma.curves) == (r.solver != "passive")
        if r.solver != "passive":
            bottom = 10 ** (sigma.curves[f"{r.solver} σ_min"].y / 20)
            np.testing.assert_allclose(bottom, reference[1], rtol=1e-9)
