"""Ride views of the active families' designs (``workbench.problems.ride_views``): the passive half car
against the pitch-plane car solved directly, the passive full car against ``full_car_ride``, an LQG
design's seat PSD integrated against its Wk RMS, the low-frequency limits of the transmissibilities
(which also fix the patterns' signs), and the design section's figures."""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.integrate import trapezoid

from tests.conftest import REPO
from workbench.control.stationary import closed_loop_matrices
from workbench.models import iso2631
from workbench.problems import full_car_ride
from workbench.problems import ride_views as rv
from workbench.problems.full_car_active import family as full
from workbench.problems.full_car_active import plant as full_plant
from workbench.problems.half_car_active import family as half
from workbench.problems.half_car_active import plant as half_plant
from workbench.spec import load_preset, load_spec

GD_C = 256e-6  # m³: ISO 8608 class C, geometric mean of G_d(n0) at n0 = 0.1 cycle/m
N0 = 0.1


def _problem(name: str):
    return load_spec(REPO / "problems" / f"{name}.toml").build()


def _lqg(setup, preset: str):
    from workbench.control.lqg import lqg_design

    weights = load_preset(REPO / "solvers" / f"{preset}.toml").options["output_weights"]
    return setup.controller_record(control.ss(lqg_design(setup.stochastic_plant(), weights).controller))


def _pitch_plane(v, freq: np.ndarray) -> np.ndarray:
    """``(n_f, 3, 2)``: seat, heave and pitch acceleration per metre of front and rear road elevation of
    the pitch-plane car (Eq. 3.92–3.95), ``(s² M + Σ (k + s c) g gᵀ + K_t) q = K_t r`` solved at each
    frequency, ``g`` the travel of each axle in ``q = (z, θ, w_f, w_r)`` (pitch nose-down)."""
    g = {"f": np.array([1.0, -v["a"], -1.0, 0.0]), "r": np.array([1.0, v["b"], 0.0, -1.0])}
    M = np.diag([v["ms"], v["iy"], v["muf"], v["mur"]])
    Kt = np.diag([0.0, 0.0, v["ktf"], v["ktr"]])
    out = []
    for s in 2j * np.pi * freq:
        Z = s**2 * M + Kt + sum((v[f"ks{x}"] + s * v[f"cs{x}"]) * np.outer(g[x], g[x]) for x in "fr")
        q = np.linalg.solve(Z, Kt[:, 2:])
        out.append(s**2 * np.vstack([q[0] - v["seat"] * q[1], q[0], q[1]]))
    return np.array(out)


def test_passive_half_car_views_are_the_pitch_plane_solved_directly():
    """u = 0 closed on the family's road plant: the heave and pitch transmissibilities are |h r| for the
    patterns (1, 1) and (−L/2, L/2), and the seat PSD per Hz is 2π S_z |h_f + h_r e^{−jωτ}|² with the ISO
    8608 class C elevation PSD S_z = G_d n0² 2πV / ω² (the rear wheel on the front's road τ = L/V later)."""
    problem = _problem("half_car_active")
    v, setup = problem.parameters, problem.family.setup(problem)
    views = half.ride_views(v, setup.controller_record(setup.zero_controller()))
    f = views.freq
    H = _pitch_plane(v, f)
    L, V = v["a"] + v["b"], v["speed"]
    w = 2 * np.pi * f
    # a 16-state velocity-form loop against a 4-DOF solve: round-off, the resolvent's condition ≲ 1e4
    np.testing.assert_allclose(views.transmissibility["heave"], np.abs(H[:, 1] @ [1.0, 1.0]), rtol=1e-9)
    np.testing.assert_allclose(views.transmissibility["pitch"], np.abs(H[:, 2] @ [-L / 2, L / 2]), rtol=1e-9)
    s_z = GD_C * N0**2 * 2 * np.pi * V / w**2  # m² per rad/s
    seat = 2 * np.pi * s_z * np.abs(H[:, 0, 0] + H[:, 0, 1] * np.exp(-1j * w * L / V)) ** 2
    np.testing.assert_allclose(views.seat, seat, rtol=1e-9)
    wk = np.abs(iso2631.frequency_weighting("Wk", f)) ** 2
    np.testing.assert_allclose(views.seat_wk, seat * wk, rtol=1e-9)


def test_passive_full_car_views_equal_the_passive_family():
    """u = 0 on the active family's (unreduced) road plant, velocity form: full_car_ride's transmissibilities
    and its seat PSD (elevation form, ``displacement_system``) for the same car, road and speed."""
    problem = _problem("full_car_active")
    v, setup = dict(problem.parameters), problem.family.setup(problem)
    views = full.ride_views(v, setup.controller_record(setup.zero_controller()))
    passive = full_car_ride.transmissibility(v, views.freq)
    for name, ref in zip(("heave", "pitch", "roll"), passive, strict=True):
        np.testing.assert_allclose(views.transmissibility[name], ref, rtol=1e-9)  # same car: round-off
    # two realisations (velocity form with the warp integrator, elevation form): round-off, measured 2.5e-13
    np.testing.assert_allclose(views.seat, full_car_ride.seat_psd(v, v["speed"], views.freq, None), rtol=1e-9)
    np.testing.assert_allclose(views.seat_wk, full_car_ride.seat_psd(v, v["speed"], views.freq), rtol=1e-9)


# 1000 points per decade over 1e-3–1e3 Hz: the trapezoid's error on the log-spaced grid is below 1e-6 of the
# variance (measured against 20 001 points); the Wk PSD is below 1e-12 of its peak outside the range
FINE = np.logspace(-3, 3, 6001)


def test_full_car_lqg_seat_psd_integrates_to_its_wk_rms():
    """∫ S_Wk df of the LQG design equals the family's seat_wk_rms² (``grid_rms``: the same exact road on
    the fixed grid). The grid is within 1e-4 of adaptive quadrature in the RMS (test_family), 2e-4 in the
    variance; measured 8.5e-6."""
    problem = _problem("full_car_active")
    v, setup = dict(problem.parameters), problem.family.setup(problem)
    k = _lqg(setup, "fullcar_lqg")
    rms = full.grid_rms(setup, *closed_loop_matrices(full_plant.road_plant(setup.car, k.inputs), k.A, k.B,
                                                     k.C, k.D))
    variance = trapezoid(full.ride_views(v, k, FINE).seat_wk, FINE)
    assert variance == pytest.approx(rms["iso_seat_z"] ** 2, rel=2e-4)
    assert full.summarise(setup, rms)["seat_wk_rms"] == rms["iso_seat_z"]


def _low_frequency(loop: rv.RoadLoop, body: dict[str, str], patterns: dict[str, np.ndarray]) -> dict:
    f = np.array([1e-4])
    H = loop.elevation_response(list(body.values()), f)
    return {name: complex(H[0, i] @ patterns[name]) / -(2 * np.pi * f[0]) ** 2 for i, name in enumerate(body)}


def test_a_slow_road_pattern_is_followed_by_the_body():
    """At 1e-4 Hz every stable loop without integral action follows the road statically: z = r, θ = θ_r,
    φ = φ_r, so z̈/r, θ̈/θ_r, φ̈/φ_r → −ω² (heave like ω², and the signs: pitch nose-down, roll left up; a
    wrong sign gives −1). The patterns are built here from their definitions: road planes r = −θ_r (x −
    x_mid) over the wheelbase and r = φ_r y over the track. A passive car's error is O((ω/ω_body)²),
    measured 9e-9: 1e-7. An LQG loop lags the slow road by ωτ, τ the time constant of its slowest
    dynamics (measured 0.24 s heave, 0.78 s roll: 1.5e-4 and 4.9e-4 at 6.3e-4 rad/s): 2e-3, τ < 3 s."""
    fc = _problem("full_car_active")
    v, setup = dict(fc.parameters), fc.family.setup(fc)
    a, b = v["cog_to_front_axle"], v["cog_to_rear_axle"]
    x = np.array([a, a, -b, -b])
    y = 0.5 * np.array([v["front_track"], -v["front_track"], v["rear_track"], -v["rear_track"]])
    built = {"heave": np.ones(4), "pitch": -(x - (a - b) / 2), "roll": y}
    patterns = full_car_ride.road_patterns(v)
    for name, p in built.items():
        np.testing.assert_allclose(patterns[name], p, rtol=1e-15, atol=1e-15)
    hc = _problem("half_car_active")
    hv, hs = hc.parameters, hc.family.setup(hc)
    x_half = np.array([hv["a"], -hv["b"]])
    half_patterns = rv.road_patterns(hv["a"] + hv["b"])
    np.testing.assert_allclose(half_patterns["pitch"], -(x_half - (hv["a"] - hv["b"]) / 2))
    cases = [(full_car_ride.velocity_loop(v), full_car_ride.BODY_ROWS, patterns, 1e-7)]
    for s, road_plant, body, pats, lqg in ((setup, full_plant.road_plant, full_car_ride.BODY_ROWS, patterns,
                                            "fullcar_lqg"),
                                           (hs, half_plant.road_plant, half.BODY_ROWS, half_patterns,
                                            "halfcar_lqg")):
        for k, tol in ((s.controller_record(s.zero_controller()), 1e-7), (_lqg(s, lqg), 2e-3)):
            cases.append((rv.closed_loop(road_plant(s.car, k.inputs), k), body, pats, tol))
    for loop, body, pats, tol in cases:
        for name, ratio in _low_frequency(loop, body, pats).items():
            assert abs(ratio - 1) < tol, (name, ratio)


def test_the_design_section_draws_the_lti_designs_and_names_the_others():
    """passive, LQG and skyhook through the solvers: the PSD and transmissibility figures carry the two LTI
    designs in their own colours (:func:`series_style`), the passive heave transmissibility (a Bode diagram:
    complex, so magnitude and phase) is the pitch-plane car solved directly, and every caption names the
    semi-active design as not LTI."""
    from workbench.figures import series_style
    from workbench.report.plots import bode_phase
    from workbench.solvers import solve

    problem = _problem("half_car_active")
    results = [solve(problem, load_preset(name), 0) for name in ("passive", "halfcar_lqg", "halfcar_skyhook")]
    section = problem.family.design_section(problem, results)
    views = [f for f in section.figures if "PSD" in f.caption or "transmissibility" in f.caption]
    assert [f.caption.split(" ")[0] for f in views] == ["Wk-weighted", "Unweighted", "Heave", "Pitch"]
    for figure in views:
        assert list(figure.curves) == ["passive", "halfcar_lqg"]
        assert figure.colors == {s: series_style(s).color
                                 for s in ("passive", "halfcar_lqg", "halfcar_skyhook")}
        assert "not drawn: halfcar_skyhook (semi-active dampers, not LTI)" in figure.caption
    heave = views[2]
    passive, freq = heave.curves["passive"], heave.omega / (2 * np.pi)
    v = problem.parameters
    direct = _pitch_plane(v, freq)[:, 1] @ [1.0, 1.0]
    np.testing.assert_allclose(passive, direct, rtol=1e-9)  # complex: the magnitude and the phase
    np.testing.assert_allclose(bode_phase(passive), np.unwrap(np.angle(direct)), atol=1e-9)
    lqg = results[1].design.controller
    np.testing.assert_allclose(views[0].curves["halfcar_lqg"].y, half.ride_views(v, lqg).seat_wk)
