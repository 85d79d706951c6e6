"""Closed-loop μ analysis (active suspension, a generic MIMO plant) against closed forms and loop closures."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import control
import numpy as np
import pytest
import scipy.linalg

from benchmarks.bench_textbook import mimo_designs, mixed_sensitivity_plant
from tests.control.rounding import evaluation_bound
from workbench.control.hinf import hinf_synthesis, lower_lft
from workbench.control.mu import mu_upper_lmi
from workbench.control.norms import hinf_norm, is_stable
from workbench.control.robust import (
    allpass_interpolant,
    analyse_loop,
    frequency_response,
    loop_mu_upper,
    mu_upper_two_blocks,
)
from workbench.control.uncertainty import UncertainBlock, UncertainPlant, UncertaintyStructure, upper_lft
from workbench.problems.active_suspension.interconnect import actuator_nominal, suspension_plant
from workbench.problems.active_suspension.plant import QuarterCarParams
from workbench.problems.active_suspension.uncertain_plant import (
    uncertain_suspension_plant,
    uncertainty_weight,
)

OMEGA = np.logspace(-1, 3, 120)


@pytest.fixture(scope="module")
def k_balanced() -> control.StateSpace:
    return hinf_synthesis(suspension_plant(0.5), 2, 1).controller


@pytest.fixture(scope="module")
def analysis(k_balanced):
    return analyse_loop(k_balanced, uncertain_suspension_plant(0.5), OMEGA)


def test_frequency_response_matches_evalfr() -> None:
    sys = suspension_plant(0.5)
    w = np.array([0.2, 7.0, 300.0])
    g = frequency_response(sys, w)
    for i, wi in enumerate(w):
        ref = np.asarray(sys(1j * wi))  # python-control's evaluation: both round to evaluation_bound
        assert np.all(np.abs(g[i] - ref) <= 2 * evaluation_bound(sys, wi))


def test_two_block_scaling_equals_lmi() -> None:
    """With two full blocks the golden-section D-scaling meets the LMI optimum (= μ, Doyle 1982)."""
    rng = np.random.default_rng(7)
    for first, n in [(1, 4), (2, 5), (1, 2)]:
        M = rng.standard_normal((3, n, n)) + 1j * rng.standard_normal((3, n, n))
        bound, d = mu_upper_two_blocks(M, first)
        for k in range(3):
            lmi = mu_upper_lmi(M[k], [first, n - first])[0]
            assert bound[k] == pytest.approx(lmi, rel=2e-5)
            s = np.r_[np.full(first, d[k]), np.ones(n - first)]
            # the bound is this σ̄ of the scaled matrix (the same computation)
            assert bound[k] == pytest.approx(np.linalg.norm(s[:, None] * M[k] / s[None, :], 2), rel=1e-12)


@pytest.mark.parametrize("value", [0.8, -0.3, 0.5 + 0.5j, -0.2 + 0.7j, -0.6 - 0.1j, 0.3 - 0.9j, 1j])
def test_allpass_interpolant(value: complex) -> None:
    w0 = 7.3
    d = allpass_interpolant(value, w0)  # closed-form construction, |value| ≤ 1: rounding ~1e-16
    assert complex(d(1j * w0)) == pytest.approx(value, abs=1e-12)
    for w in (0.0, 1.0, 100.0):
        assert abs(d(1j * w)) == pytest.approx(abs(value), rel=1e-12)
    assert np.all(control.poles(d).real < 0)


def test_rs_mu_is_the_siso_closed_form(analysis, k_balanced) -> None:
    """One 1×1 block: μ_RS = |M11| = |Wunc L/(1 - L)|, L = K P_yu ActNom from the nominal plant."""
    p = suspension_plant(0.5)
    w = analysis.rs.omega
    g = frequency_response(p, w)[:, 3:, 3]  # u → (y1, y2)
    k = frequency_response(control.ss(k_balanced), w)[:, 0, :]
    loop = np.einsum("fi,fi->f", k, g)
    m11 = np.abs(frequency_response(control.ss(uncertainty_weight()), w)[:, 0, 0] * loop / (1 - loop))
    np.testing.assert_allclose(analysis.rs.upper, m11, rtol=1e-9)
    np.testing.assert_allclose(analysis.rs.lower, m11, rtol=1e-6)
    assert analysis.rs_peak.upper >= np.max(m11) * (1 - 1e-9)  # the grid values agree to 1e-9 (above)
    assert analysis.rs_margin == pytest.approx(1 / analysis.rs_peak.upper)


def test_loop_mu_upper_is_the_closed_form_and_the_analysis(analysis, k_balanced) -> None:
    """The per-design curves: μ_RS of one 1×1 block is |M11| (the closed form above, rounding 1e-9), and
    μ_RP is the balanced bound :func:`analyse_loop` computes on the same grid (the same bound)."""
    uncertain = uncertain_suspension_plant(0.5)
    rs, rp = loop_mu_upper(k_balanced, uncertain, OMEGA)
    balanced = analyse_loop(k_balanced, uncertain, OMEGA, upper="balanced")
    keep = np.isin(balanced.rs.omega, OMEGA)  # analyse_loop adds the nominal H∞ peak frequency
    np.testing.assert_allclose(rs, analysis.rs.upper[np.isin(analysis.rs.omega, OMEGA)], rtol=1e-9)
    np.testing.assert_allclose(rp, balanced.rp.upper[keep], rtol=1e-9)
    flipped = -control.ss(k_balanced)  # the feedback's sign reversed: the nominal loop is unstable
    assert not is_stable(lower_lft(uncertain.plant, flipped, 2, 1))
    assert loop_mu_upper(flipped, uncertain, OMEGA) is None


def test_rs_margin_predicts_destabilising_size(analysis, k_balanced) -> None:
    """Δ of size (1 ± 1 %)/μ_RS built at the peak: just above destabilises, just below is stable."""
    delta = analysis.destabilising
    assert hinf_norm(delta).norm == pytest.approx(1 / analysis.rs_peak.lower, rel=1e-9)
    for scale, stable in [(1.01, False), (0.99, True)]:
        act = actuator_nominal() * (1 + uncertainty_weight() * (scale * control.tf(delta)))
        loop = lower_lft(suspension_plant(0.5, act=act), control.ss(k_balanced), 2, 1)
        worst = np.max(np.linalg.eigvals(loop.A).real)
        assert bool(worst < 0) is stable, worst
    act = actuator_nominal() * (1 + uncertainty_weight() * control.tf(delta))
    at = lower_lft(suspension_plant(0.5, act=act), control.ss(k_balanced), 2, 1)
    eig = np.linalg.eigvals(at.A)
    w0 = analysis.rs_peak.lower_omega
    assert w0 == analysis.rs_peak.omega  # one 1×1 block: μ = |M11|, both bounds peak together
    closest = eig[np.argmin(np.abs(eig - 1j * w0))]
    assert abs(closest - 1j * w0) < 1e-6 * w0


def test_rp_dominates_nominal_and_rs(analysis) -> None:
    # σ̄(DMD⁻¹) ≥ |M11| for the same M at each frequency: exact up to the SVD's rounding
    assert np.all(analysis.rp.upper >= analysis.rs.upper * (1 - 1e-12))
    assert analysis.rp_peak.upper >= analysis.nominal.norm * (1 - 1e-9)
    assert analysis.rp_peak.upper >= analysis.rs_peak.upper
    assert analysis.rp_peak.lower <= analysis.rp_peak.upper * (1 + 1e-9)
    assert analysis.nominal.norm == pytest.approx(0.6722, abs=1e-3)  # docs/control.md
    assert analysis.rp_margin == pytest.approx(1 / analysis.rp_peak.upper)


def test_rs_failure_means_infinite_worst_case(analysis, k_balanced) -> None:
    """The nominal balanced design is not robustly stable (μ_RS > 1): the worst Δ destabilises."""
    assert analysis.rs_peak.lower > 1
    assert analysis.worst_case.lower == np.inf and analysis.worst_case.upper == np.inf
    delta = analysis.worst_case.delta
    assert hinf_norm(delta).norm <= 1
    loop = lower_lft(uncertain_suspension_plant(0.5).plant, control.ss(k_balanced), 2, 1)
    eig = np.linalg.eigvals(upper_lft(loop, delta, 1).A)
    w0 = analysis.worst_case.omega
    assert np.min(np.abs(eig - 1j * w0)) < 1e-6 * w0  # a closed-loop pole on the imaginary axis


def test_worst_case_gain_bracket(k_balanced) -> None:
    """Smaller uncertainty (0.3 Wunc): finite worst case, lower ≤ upper, tight for one complex block,
    and the explicit Δ, closed into the rebuilt plant, gives the claimed gain."""
    w_unc = 0.3 * uncertainty_weight()
    unc = uncertain_suspension_plant(0.5, w_unc=w_unc)
    res = analyse_loop(k_balanced, unc, OMEGA)
    wc = res.worst_case
    assert res.rs_peak.upper < 1
    assert res.nominal.norm * (1 - 1e-9) <= wc.lower <= wc.upper * (1 + 1e-9)
    assert wc.upper == pytest.approx(wc.lower, rel=5e-3)
    assert hinf_norm(wc.delta).norm == pytest.approx(1.0, rel=1e-9)
    act = actuator_nominal() * (1 + w_unc * control.tf(wc.delta))
    closed = lower_lft(suspension_plant(0.5, act=act), control.ss(k_balanced), 2, 1)
    assert is_stable(closed)
    assert hinf_norm(closed).norm == pytest.approx(wc.lower, rel=1e-6)
    # main-loop theorem: the performance of F_u(M, Δ) is below the robust-performance μ bound
    assert wc.upper <= res.rp_peak.upper * (1 + 1e-9) or res.rp_peak.upper >= 1


def test_worst_case_with_real_block(k_balanced) -> None:
    """A real (damper) block: the worst δ is a real constant in [-1, 1], verified on the rebuilt plant."""
    unc = uncertain_suspension_plant(0.5, blocks=("damper",), p_damper=0.5)
    res = analyse_loop(k_balanced, unc, OMEGA)
    wc = res.worst_case
    delta = float(np.real(np.asarray(wc.delta.D)[0, 0]))
    assert wc.delta.nstates == 0 and -1 <= delta <= 1
    assert wc.lower <= wc.upper * (1 + 1e-9)
    direct = upper_lft(unc.plant, delta, 1)
    closed = lower_lft(direct, control.ss(k_balanced), 2, 1)
    assert hinf_norm(closed).norm == pytest.approx(wc.lower, rel=1e-6)


@pytest.mark.slow  # 20 s: the mixed lower bound over 40 frequencies; the complex-block tests stay default
def test_real_blocks_count(k_balanced) -> None:
    """Actuator (complex) + mass + damper (real): the mixed lower bound is a certificate — its Δ, closed
    into the quarter car rebuilt with mb (1 + p_m δ_m), bs (1 + p_b δ_b), ActNom (1 + Wunc δ_act(s)), puts a
    pole at jω0 — and the RS bounds bracket it; real blocks can only add to the actuator-only μ."""
    p_m = p_b = 0.2
    unc = uncertain_suspension_plant(0.5, blocks=("actuator", "mass", "damper"), p_mass=p_m, p_damper=p_b)
    coarse = np.logspace(-1, 3, 40)  # the mixed lower bound is the slow part: ~0.1 s per frequency
    res = analyse_loop(k_balanced, unc, coarse)
    actuator_only = analyse_loop(k_balanced, uncertain_suspension_plant(0.5), coarse)
    assert 0 < res.rs_peak.lower <= res.rs_peak.upper * (1 + 1e-9)
    assert res.rs_peak.lower >= actuator_only.rs_peak.lower * (1 - 1e-9)  # Δ_m = Δ_b = 0 is admissible
    delta = res.destabilising
    assert hinf_norm(delta).norm == pytest.approx(1 / res.rs_peak.lower, rel=1e-9)
    d_act = control.tf(control.ss(delta.A, delta.B[:, :1], delta.C[:1], delta.D[:1, :1]))
    d_m, d_b = (float(np.real(np.asarray(delta.D)[i, i])) for i in (1, 2))
    assert np.allclose(np.asarray(delta.D)[1:, :], np.diag([d_m, d_b]) @ np.eye(3)[1:], atol=1e-12)
    assert np.allclose(delta.C[1:], 0) and np.allclose(delta.B[:, 1:], 0)  # real blocks: constants
    ref = QuarterCarParams.reference()
    car = dataclasses.replace(ref, mb=ref.mb * (1 + p_m * d_m), bs=ref.bs * (1 + p_b * d_b))
    act = actuator_nominal() * (1 + uncertainty_weight() * d_act)
    loop = lower_lft(suspension_plant(0.5, params=car, act=act), control.ss(k_balanced), 2, 1)
    w0 = res.rs_peak.lower_omega
    eig = np.linalg.eigvals(loop.A)
    assert np.min(np.abs(eig - 1j * w0)) < 1e-6 * w0


def test_unstable_loop_and_bad_controller_rejected() -> None:
    destabilising = control.ss([], [], [], [[100.0, 0.0]])  # positive sd feedback: negative stiffness
    unc = uncertain_suspension_plant(0.5)
    with pytest.raises(ValueError, match="nominal closed loop is unstable"):
        analyse_loop(destabilising, unc, OMEGA)
    with pytest.raises(ValueError, match="2 inputs"):
        analyse_loop(control.ss([], [], [], [[1.0]]), unc, OMEGA)


# ---------------------------------------- a generic MIMO plant: any nmeas/ncon, full and scalar blocks

_s = control.tf("s")
W_I = 0.3 * (_s + 1) / (0.1 * _s + 1)  # input uncertainty weight: 30 % at DC, 300 % at high frequency


def _g_mimo() -> control.StateSpace:
    """Skogestad & Postlethwaite's 2×2 plant with an RHP zero at 0.5 (Example 3.8, 1st ed.)."""
    return mimo_designs()[0][1]


def _uncertain_mimo(kind: str) -> UncertainPlant:
    """Inputs (w, d, u), outputs (z, e, y): z = W_I u, e = W_P (G (u + w) + d), y = -(G (u + w) + d).

    Closing ``w = Δ z`` gives the plant ``G (I + W_I Δ)``: one 2×2 block of ``kind``.
    """
    g = _g_mimo()
    wp = control.ss(0.5 * (10 * _s + 1) / (10 * _s + 0.1))
    z2, i2 = np.zeros((2, 2)), np.eye(2)
    gin = g * control.ss([], [], [], np.hstack([i2, z2, i2]))  # G (w + u)
    y = gin + control.ss([], [], [], np.hstack([z2, i2, z2]))
    u_only = control.ss([], [], [], np.hstack([z2, z2, i2]))
    rows = [control.append(control.ss(W_I), control.ss(W_I)) * u_only, control.append(wp, wp) * y, -1 * y]
    p = control.ss(scipy.linalg.block_diag(*[r.A for r in rows]), np.vstack([r.B for r in rows]),
                   scipy.linalg.block_diag(*[r.C for r in rows]), np.vstack([r.D for r in rows]))
    return UncertainPlant(p, UncertaintyStructure((UncertainBlock("input", 2, kind),), 2), nmeas=2, ncon=2)


@pytest.fixture(scope="module")
def k_mimo() -> control.StateSpace:
    """Mixed-sensitivity H∞ controller for the nominal plant (u = K y, y = r − G u)."""
    wp = control.ss(0.5 * (10 * _s + 1) / (10 * _s + 0.1))
    wu = control.ss([], [], [], 0.1 * np.eye(2))
    plant = mixed_sensitivity_plant(_g_mimo(), control.append(wp, wp), wu)
    return hinf_synthesis(plant, 2, 2).controller


def test_full_block_rs_is_sigma_max_of_m11(k_mimo) -> None:
    """One 2×2 full block: μ_RS = σ̄(M11), M11 = −W_I (I + K G)⁻¹ K G, evaluated from G and K directly."""
    res = analyse_loop(k_mimo, _uncertain_mimo("complex"), OMEGA)
    w = res.rs.omega
    g = frequency_response(_g_mimo(), w)
    k = frequency_response(control.ss(k_mimo), w)
    kg = k @ g
    wi = frequency_response(control.ss(W_I), w)[:, 0, 0]
    m11 = -wi[:, None, None] * np.linalg.solve(np.eye(2) + kg, kg)
    # two evaluations of the same rational functions: rounding of the 10-state loop, ~1e-13 measured
    np.testing.assert_allclose(res.rs.upper, np.linalg.norm(m11, 2, axis=(-2, -1)), rtol=1e-8)
    np.testing.assert_allclose(res.rs.lower, res.rs.upper, rtol=1e-6)  # one full block: μ = σ̄, power = σ̄


@pytest.mark.parametrize("kind", ["complex", "scalar"])
def test_destabilising_delta_of_a_2x2_block(k_mimo, kind: str) -> None:
    """Δ from the RS certificate: ‖Δ‖∞ = 1/μ_lower, a closed-loop pole at jω_RS, stable at 0.99 Δ."""
    unc = _uncertain_mimo(kind)
    res = analyse_loop(k_mimo, unc, OMEGA)
    delta = res.destabilising
    assert hinf_norm(delta).norm == pytest.approx(1 / res.rs_peak.lower, rel=1e-9)
    if kind == "scalar":  # δ(s) I: the two diagonal entries are one all-pass function
        w0 = np.array([0.7, 3.0])
        dv = frequency_response(delta, w0)
        np.testing.assert_allclose(dv, dv[:, :1, :1] * np.eye(2), atol=1e-12)
    loop = lower_lft(unc.plant, control.ss(k_mimo), 2, 2)
    w0 = res.rs_peak.lower_omega
    eig = np.linalg.eigvals(upper_lft(loop, delta, 2).A)
    assert np.min(np.abs(eig - 1j * w0)) < 1e-6 * max(w0, 1.0)
    assert is_stable(upper_lft(loop, 0.99 * delta, 2)) or res.rs_peak.upper > res.rs_peak.lower * 1.01


def test_scalar_block_mu_lies_between_rho_and_full_block(k_mimo) -> None:
    """δ I ⊂ full 2×2: ρ(M11) ≤ μ_scalar ≤ μ_full = σ̄(M11) pointwise (upper bounds: same grid)."""
    full = analyse_loop(k_mimo, _uncertain_mimo("complex"), OMEGA)
    scalar = analyse_loop(k_mimo, _uncertain_mimo("scalar"), OMEGA)
    loop = lower_lft(_uncertain_mimo("scalar").plant, control.ss(k_mimo), 2, 2)
    m11 = frequency_response(loop, scalar.rs.omega)[:, :2, :2]
    rho = np.max(np.abs(np.linalg.eigvals(m11)), axis=-1)
    assert np.all(scalar.rs.lower >= rho * (1 - 1e-9))  # a scalar-block lower bound is at least ρ
    assert np.all(scalar.rs.upper <= full.rs.upper * (1 + 1e-9))
    assert np.all(scalar.rs.lower <= scalar.rs.upper * (1 + 1e-9))


def test_worst_case_of_a_full_block_rebuilds(k_mimo) -> None:
    """The explicit worst Δ (2×2, ‖Δ‖∞ = 1) in G (I + W_I Δ), closed with K from scratch, gives the claim."""
    unc = _uncertain_mimo("complex")
    small = UncertainPlant(unc.plant * control.ss([], [], [], scipy.linalg.block_diag(0.2 * np.eye(2),
                                                                                      np.eye(4))),
                           unc.structure, 2, 2)  # 0.2 W_I (the 2 w inputs scaled): robustly stable
    res = analyse_loop(k_mimo, small, OMEGA)
    wc = res.worst_case
    assert res.rs_peak.upper < 1
    assert res.nominal.norm * (1 - 1e-9) <= wc.lower <= wc.upper * (1 + 1e-9)
    assert hinf_norm(wc.delta).norm <= 1 + 1e-9
    closed = lower_lft(upper_lft(small.plant, wc.delta, 2), control.ss(k_mimo), 2, 2)
    assert hinf_norm(closed).norm == pytest.approx(wc.lower, rel=1e-6)


def test_controller_size_follows_the_plant(k_mimo) -> None:
    with pytest.raises(ValueError, match="2 inputs .* and 2 outputs"):
        analyse_loop(control.ss([], [], [], [[1.0, 0.0]]), _uncertain_mimo("complex"), OMEGA)


def test_control_package_knows_no_vehicle() -> None:
    """Nothing in workbench.control imports workbench.problems (checked in a fresh interpreter)."""
    code = ("import sys, workbench.control.robust, workbench.control.dk, workbench.control.uncertainty; "
            "print(sorted(m for m in sys.modules if m.startswith('workbench.problems')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# ------------------------------------------------------------ issue 12: μ lower bounds, singular values
def test_loop_mu_lower_bound_meets_mu_with_two_full_blocks(k_balanced) -> None:
    """One complex actuator block and the full performance block: the two-block D-scaling bound is μ
    (Doyle 1982), and the power iteration's certified lower bound meets it at every frequency; it never
    exceeds it. Without ``lower`` the curve is loop_mu_upper's."""
    from workbench.control.robust import loop_mu

    uncertain = uncertain_suspension_plant(0.5)
    curves = loop_mu(k_balanced, uncertain, OMEGA, "auto")
    # ρ(QM) of a certificate and σ̄(DMD⁻¹) of the optimal scaling, both μ: they differ by rounding (measured
    # 1.8e-15 above, 1.5e-12 below); 1e-9 leaves the eigenvalue's conditioning room
    assert np.all(curves.rp_lower <= curves.rp_upper * (1 + 1e-9))
    np.testing.assert_allclose(curves.rp_lower, curves.rp_upper, rtol=1e-9)
    upper_only = loop_mu(k_balanced, uncertain, OMEGA, "auto", lower=False)
    assert upper_only.rp_lower is None
    np.testing.assert_array_equal(upper_only.rp_upper, curves.rp_upper)
    rs, rp = loop_mu_upper(k_balanced, uncertain, OMEGA, "auto")
    np.testing.assert_array_equal(rp, curves.rp_upper)
    assert loop_mu(-control.ss(k_balanced), uncertain, OMEGA) is None  # the nominal loop unstable


def test_a_mu_curve_keeps_its_lower_bounds_and_old_records_still_load(k_balanced) -> None:
    """A design's μ curve through the stored JSON form: the lower bounds come back; a record stored before
    they existed (no ``rs_lower``, ``rp_lower``) loads with None; a bound of another length is refused."""
    from workbench.control.robust import loop_mu
    from workbench.result import Design, MuCurve

    curves = loop_mu(k_balanced, uncertain_suspension_plant(0.5), OMEGA)
    mu = MuCurve(OMEGA, rs_upper=curves.rs_upper, rp_upper=curves.rp_upper, rp_lower=curves.rp_lower)
    stored = dataclasses.asdict(Design("hinf", mu=mu))
    assert Design.from_dict(stored).mu == mu
    old = {**stored, "mu": {k: v for k, v in stored["mu"].items() if k not in ("rs_lower", "rp_lower")}}
    loaded = Design.from_dict(old).mu
    assert loaded.rp_lower is None and loaded.rs_lower is None and loaded != mu
    np.testing.assert_array_equal(loaded.rp_upper, mu.rp_upper)
    with pytest.raises(ValueError, match="same length"):
        MuCurve(OMEGA, curves.rs_upper, curves.rp_upper, rp_lower=curves.rp_lower[:-1])


def test_singular_values_are_python_controls_and_peak_at_the_hinf_norm(k_balanced) -> None:
    """σ of the weighted closed loop on a grid against python-control's singular_values_response, and the
    largest over a dense grid around the H∞ norm's frequency equal to the norm (Boyd–Balakrishnan)."""
    from workbench.control.robust import singular_values

    loop = lower_lft(suspension_plant(0.5), control.ss(k_balanced), 2, 1)
    sv = singular_values(loop, OMEGA)
    reference = np.asarray(control.singular_values_response(loop, OMEGA).magnitude).reshape(-1, OMEGA.size)
    # one frequency response evaluated two ways: rounding of σ_max, 1e-9 relative (σ_min is zero to
    # rounding here, the loop has rank 2: compared absolutely against σ_max)
    np.testing.assert_allclose(sv[:, 0], reference[0], rtol=1e-9)
    np.testing.assert_allclose(sv[:, -1], reference[-1], atol=1e-9 * sv[:, 0].max())
    norm = hinf_norm(loop)
    around = norm.frequency * np.linspace(0.999, 1.001, 201)
    # the norm's bisection is relative 1e-9 and the peak is flat to second order: 1e-7 on this grid
    assert singular_values(loop, around)[:, 0].max() == pytest.approx(norm.norm, rel=1e-7)
