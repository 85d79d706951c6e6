"""The full-car ride family: its quarter-car limit against the exact Lyapunov RMS, the fixed grid against
adaptive quadrature, NumPy against CasADi, the body modes and the figures against closed forms, bad input
through the CLI, and a short IPOPT-against-DE study."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import REPO, refused_line
from tests.problems.conftest import assert_symbolic_matches
from workbench.models import full_car, iso2631, quarter_car, ride, road, road_tracks, spectral
from workbench.problems import full_car_ride as fr
from workbench.problems import speed_sweep
from workbench.spec import load_spec

SPEC = REPO / "problems" / "full_car_tuning.toml"


def values(**changes):
    """The family's default parameters (list parameters parsed), with ``changes``."""
    v = {p.name: p.parse(p.default) if p.parse else p.default for p in fr.FullCarRide.parameters}
    v.update(changes)
    return v


def quarter_car_closed_form(ms, mu, ks, cs, kt, freq):
    """|a_s / z_r| of the quarter car, from its two equations of motion (Eq. 3.85) by hand, s = 2πj f."""
    s = 2j * np.pi * freq
    return np.abs(s ** 2 * kt * (cs * s + ks)
                  / ((ms * s ** 2 + cs * s + ks) * (mu * s ** 2 + cs * s + ks + kt) - (cs * s + ks) ** 2))


def eq_3_90(m2, m1, k2, k1):
    """Eq. 3.90 (book indices: 1 unsprung on the tyre k1, 2 sprung on the spring k2): (f_body, f_wheel)
    in Hz."""
    a = ((k1 + k2) * m2 + k2 * m1) / (m2 * m1)
    b = np.sqrt(a ** 2 - 4 * k1 * k2 / (m2 * m1))
    return np.sqrt((a - b) / 2) / (2 * np.pi), np.sqrt((a + b) / 2) / (2 * np.pi)


@pytest.fixture(scope="module")
def problem():
    return load_spec(SPEC).build()


@pytest.mark.parametrize("speed", [10.0, 25.0])
def test_identical_tracks_and_olley_inertia_make_each_axle_the_books_quarter_car(speed):
    """With I_y = m a b, I_x = m (b t_f² + a t_r²)/L, no bars and identical left/right tracks, the body is
    the corner masses m b/(2L) and m a/(2L) on a rigid frame and every input is in phase left/right: each
    corner is the quarter car of its corner mass (``ride.random_rms``, exact Lyapunov) driven by one
    track, and nothing rolls."""
    v = values(coherence="identical", speeds=f"{speed:g}", speed_weights="1")
    ms, a, b = v["sprung_mass"], v["cog_to_front_axle"], v["cog_to_rear_axle"]
    tf, tr = v["front_track"] / 2, v["rear_track"] / 2
    L = a + b
    v.update(pitch_inertia=ms * a * b, roll_inertia=ms * (b * tf ** 2 + a * tr ** 2) / L)
    var = np.asarray(fr.variances(v, speed))
    for axle, corner_mass in (("front", ms * b / (2 * L)), ("rear", ms * a / (2 * L))):
        mu, ks, cs, kt = (v[f"{k}_{axle}"] for k in ("unsprung_mass", "spring_stiffness", "damping",
                                                       "tyre_stiffness"))
        exact = ride.random_rms(corner_mass, mu, ks, cs, kt, road.iso8608_velocity_psd("C", speed))
        for side in "LR":
            c = axle[0].upper() + side
            # the grid: 7-point Gauss rules on 1/8-decade panels, 0.05 Hz - 1 kHz, plus the tail nodes
            # for PSDs rising like ω² below (travel ≈ m_c ω ṙ / k_s, tyre load ≈ (m_c + m_u) ω ṙ) and
            # falling like ω⁻² above (tyre load ≈ k_t ṙ / jω), exact to leading order: measured ≤ 6e-7
            travel, tyre = (var[fr.ROWS.index(f"{kind}_{c}")] for kind in ("travel", "tyre_load"))
            assert travel == pytest.approx(exact["travel_rms"] ** 2, rel=2e-6)
            assert tyre == pytest.approx(exact["tyre_load_rms"] ** 2, rel=2e-6)
    # zero in exact arithmetic; the left/right cancellation leaves round-off, measured ≤ 1e-16 of the
    # same row on the isotropic road
    isotropic = np.asarray(fr.variances({**v, "coherence": "isotropic"}, speed))
    for row in ("roll_to_axles", "seat_accel_y", "roll_accel"):
        i = fr.ROWS.index(row)
        assert abs(var[i]) <= 1e-14 * isotropic[i]


def test_pitch_against_the_axles_is_two_quarter_cars_on_one_delayed_track():
    """In the same limit the body pitch against the axles is (Δ_rear − Δ_front)/L of two quarter cars,
    the rear one driven by the front one's road τ = L/V later: a second route, the delay as a Padé
    approximant of order 16 and the white road velocity through one Lyapunov equation
    (``spectral.with_delayed_inputs``, ``white_noise_covariance``). At 30 m/s, ωτ ≤ 9 up to the wheel hop,
    far below the order's 2n = 32, so the Padé phase error is negligible."""
    speed = 30.0
    v = values(coherence="identical", speeds=f"{speed:g}", speed_weights="1")
    ms, a, b = v["sprung_mass"], v["cog_to_front_axle"], v["cog_to_rear_axle"]
    L = a + b
    tf, tr = v["front_track"] / 2, v["rear_track"] / 2
    v.update(pitch_inertia=ms * a * b, roll_inertia=ms * (b * tf ** 2 + a * tr ** 2) / L)
    grid = np.asarray(fr.variances(v, speed))[fr.ROWS.index("pitch_to_axles")]
    front = quarter_car.state_space(ms * b / (2 * L), v["unsprung_mass_front"], v["spring_stiffness_front"],
                                    v["damping_front"], v["tyre_stiffness_front"])
    rear = quarter_car.state_space(ms * a / (2 * L), v["unsprung_mass_rear"], v["spring_stiffness_rear"],
                                   v["damping_rear"], v["tyre_stiffness_rear"])
    A = np.block([[front[0], np.zeros((4, 4))], [np.zeros((4, 4)), rear[0]]])
    B = np.block([[front[1], np.zeros((4, 1))], [np.zeros((4, 1)), rear[1]]])
    travel = quarter_car.OUTPUTS.index("travel")
    C = np.hstack([-front[2][travel:travel + 1], rear[2][travel:travel + 1]]) / L
    Ad, Bd, Cd, Dd = spectral.with_delayed_inputs(A, B, C, np.zeros((1, 2)), (0, 0), (0.0, L / speed), 16)
    s_v = road.iso8608_velocity_psd("C", speed) / (2 * np.pi)
    lyap = spectral.white_noise_covariance(Ad, Bd, Cd, Dd, np.array([[s_v]]))[0, 0]
    # the grid's Gauss rules and the Padé phase error: measured 8e-8
    assert grid == pytest.approx(lyap, rel=1e-5)


def test_the_grid_matches_adaptive_quadrature_at_the_baseline(problem):
    """Every row at every speed of the spec against ``spectral.output_variances`` over 0 < ω < ∞ (rtol
    1e-9 by its own error estimate; on the elevation-driven Hurwitz realisation, the ISO weightings as
    their filters in series), and the per-design ``grid_error`` output says the same."""
    v = {**problem.parameters, **problem.baseline()}
    for speed in speed_sweep.speeds(v):
        grid = np.asarray(fr.variances(v, speed))
        ref = fr.reference_variances(v, speed, rtol=1e-9)
        assert np.all(ref.error <= 1e-8 * ref.value)
        # the Gauss rules on the resonances (damping ratios 0.2-0.4 here) and the tail nodes' next
        # terms: measured ≤ 3e-6
        np.testing.assert_allclose(grid, ref.value, rtol=1e-5)
    err = fr.grid_error(v)  # relative error of the RMS values: half the variances'
    assert err.shape == (3, len(fr.ROWS)) and np.abs(err).max() < 5e-6


def test_outputs_are_the_variances_combined_as_documented(problem):
    """seat_vtv is the speed-weighted mean of ISO 2631-1 Eq. 9 (``iso2631.vibration_total_value`` of the
    weighted RMS values); the worst values are maxima over speeds and corners; tyre loads are relative to
    the static corner loads from a, b and the masses."""
    x = problem.baseline()
    v = {**problem.parameters, **x}
    out = {k: float(o[0]) for k, o in problem.evaluate_point(x).outputs.items()}
    speeds, weights = speed_sweep.speeds(v), speed_sweep.weights(v)
    per_speed = [dict(zip(fr.ROWS, np.asarray(fr.variances(v, s)), strict=True)) for s in speeds]
    axes = {"seat_z": "seat_accel_z", "seat_x": "seat_accel_x", "seat_y": "seat_accel_y",
            "seat_rx": "roll_accel", "seat_ry": "pitch_accel"}
    vtv = [iso2631.vibration_total_value({axis: np.sqrt(p[row]) for axis, row in axes.items()})
           for p in per_speed]
    g, L = 9.80665, v["cog_to_front_axle"] + v["cog_to_rear_axle"]
    sprung = {"F": g * v["sprung_mass"] * v["cog_to_rear_axle"] / (2 * L),
              "R": g * v["sprung_mass"] * v["cog_to_front_axle"] / (2 * L)}
    static = {"F": sprung["F"] + g * v["unsprung_mass_front"], "R": sprung["R"] + g * v["unsprung_mass_rear"]}
    damping = {"F": v["damping_front"], "R": v["damping_rear"]}
    corners = full_car.CORNERS
    expected = {
        "seat_vtv": np.dot(weights, vtv), "seat_vtv_worst": max(vtv),
        "seat_az_wk_rms": np.dot(weights, [np.sqrt(p["seat_accel_z"]) for p in per_speed]),
        "tyre_load_ratio_worst": max(np.sqrt(p[f"tyre_load_{c}"]) / static[c[0]]
                                     for p in per_speed for c in corners),
        "travel_3sigma_worst": 3 * max(np.sqrt(p[f"travel_{c}"]) for p in per_speed for c in corners),
        "pitch_rms_worst": max(np.sqrt(p["pitch_to_axles"]) for p in per_speed),
        "roll_rms_worst": max(np.sqrt(p["roll_to_axles"]) for p in per_speed),
        "damper_power": sum(damping[c[0]] * per_speed[0][f"damper_velocity_{c}"] for c in corners),
        "static_deflection_worst": max(sprung["F"] / v["spring_stiffness_front"],
                                       sprung["R"] / v["spring_stiffness_rear"]),
    }
    for name, value in expected.items():
        assert out[name] == pytest.approx(value, rel=1e-12), name  # the same sums in another order
    # the baseline car on class C: 'uncomfortable' by Annex C (0.8-1.6) at 30 m/s, less at 10 m/s
    assert vtv[0] < vtv[1] < vtv[2] and 0.8 < vtv[2] < 1.6


def test_population_and_symbolic_forms_agree(problem):
    """CasADi (``problem.symbolic()``, the same grid in real arithmetic) against the NumPy population, at
    the baseline and random designs; its exact gradient against central differences."""
    rng = np.random.default_rng(3)
    X = np.vstack([[problem.baseline()[n] for n in problem.variable_names],
                   problem.lower + rng.random((3, problem.n_var)) * (problem.upper - problem.lower)])
    # sums of ~250 positive terms in another order and real for complex arithmetic: round-off, 1e-9
    assert_symbolic_matches(problem, X, rtol=1e-9, atol=1e-12)
    # steps 1e-5 of each variable (the bars from 0: 1 N m/rad): the truncation error of a central
    # difference of a smooth function, (h/x)² ~ 1e-10, and round-off 1e-16/1e-5 of the objective
    steps = np.maximum(1e-5 * X[0], 1.0)
    x = X[:1].copy()
    x[0, 4:] = 5e3  # away from the bars' lower bound 0 so that x - step stays inside the domain
    assert_symbolic_matches(problem, x, steps=steps, grad_rtol=1e-6)


def test_body_modes_of_a_symmetric_car_are_quarter_cars_of_the_equivalent_masses():
    """a = b, t_f = t_r, identical corners, no bars: heave, pitch and roll decouple, and each is the
    two-mass system of Eq. 3.90 with the corner's share of the body: m/4, I_y/(4 a²), I_x/(4 t²) (inertias
    chosen apart so the three frequencies differ)."""
    m, a, t = 1200.0, 1.3, 0.75
    v = values(sprung_mass=m, cog_to_front_axle=a, cog_to_rear_axle=a, front_track=2 * t, rear_track=2 * t,
               pitch_inertia=0.7 * m * a ** 2, roll_inertia=1.4 * m * t ** 2, spring_stiffness_rear=19960.0,
               damping_rear=1290.0, unsprung_mass_rear=40.0)
    freq = fr.natural_frequencies(v)
    ks, mu, kt = 19960.0, 40.0, 175500.0
    for dof, equivalent in (("heave", m / 4), ("pitch", 0.7 * m / 4), ("roll", 1.4 * m / 4)):
        # an eigenvalue problem of a 7x7 matrix against the closed form: round-off (measured 1e-15)
        assert freq[f"{dof}_frequency"] == pytest.approx(eq_3_90(equivalent, mu, ks, kt)[0], rel=1e-10), dof


def test_figures_are_the_quarter_car_response_and_the_velocity_form_psd(problem):
    """A symmetric car (a = b, identical corners, I_y = m a², I_x = m t²) is four quarter cars of m/4 for
    each pattern: the three transmissibilities are the quarter-car closed form. The seat PSD (elevation
    form through ``spectral.psd``) equals 2π |Wk|² H S_v Hᴴ from the velocity form by a direct solve."""
    m, a, t = 1200.0, 1.3, 0.75
    sym = dict(sprung_mass=m, cog_to_front_axle=a, cog_to_rear_axle=a, front_track=2 * t, rear_track=2 * t,
               pitch_inertia=m * a ** 2, roll_inertia=m * t ** 2, spring_stiffness_rear=19960.0,
               damping_rear=1290.0, unsprung_mass_rear=40.0)
    freq = np.logspace(-1, np.log10(50.0), 60)
    closed = quarter_car_closed_form(m / 4, 40.0, 19960.0, 1290.0, 175500.0, freq)
    for curve in fr.transmissibility(values(**sym), freq):
        # a 15-state solve against a polynomial ratio: round-off, amplified by the resolvent's condition
        np.testing.assert_allclose(curve, closed, rtol=1e-9)

    v = {**problem.parameters, **problem.baseline()}
    psd = fr.seat_psd(v, 10.0, freq)
    A, B, C, _ = (np.asarray(x) for x in full_car.state_space(fr.car(v)))
    s = 2j * np.pi * freq
    H = (C[full_car.OUTPUTS.index("seat_accel_z")] @ np.linalg.solve(s[:, None, None] * np.eye(15) - A, B))
    S = road_tracks.velocity_csd(2 * np.pi * freq, 10.0, road_tracks.iso8608_road("C"), "full",
                                 track_width=(v["front_track"] + v["rear_track"]) / 2,
                                 wheelbase=v["cog_to_front_axle"] + v["cog_to_rear_axle"])
    direct = (2 * np.pi * np.einsum("wi,wij,wj->w", H, S, H.conj()).real
              * np.abs(iso2631.wk_weighting(freq)) ** 2)
    np.testing.assert_allclose(psd, direct, rtol=1e-9)  # two realisations, same H: round-off

    plots = problem.family.figures(problem, {**problem.baseline(), "damping_front": 1800.0})
    assert [list(p.curves) for p in plots[:4]] == [["baseline", "optimised"]] * 4  # then the power sweeps
    first = plots[0].curves["baseline"]
    np.testing.assert_allclose(first.y, fr.seat_psd(v, 10.0, first.x))


@pytest.mark.parametrize(("old", "new", "where", "says"), [
    ('speeds = "10, 20, 30 m/s"', 'speeds = "-10, 20, 30 m/s"', "parameters.speeds",
     "'-10 m/s' must be finite and > 0"),
    ('speeds = "10, 20, 30 m/s"', 'speeds = "10, 20, 30 kg"', "parameters.speeds",
     "is not a number or a quantity in m/s"),
    ('speeds = "10, 20, 30 m/s"', 'speeds = "10, 20, 20 m/s"', "parameters.speeds", "repeats a speed"),
    ('road_class = "C"', 'road_class = "Z"', "parameters.road_class", "'Z' is not allowed; allowed: A, B, C"),
    ('speed_weights = "0.25, 0.5, 0.25"', 'speed_weights = "0.5, 0.5, 0.5"', "parameters.speed_weights",
     "sum to 1.5"),
    ('speed_weights = "0.25, 0.5, 0.25"', 'speed_weights = "1.5, -0.25, -0.25"', "parameters.speed_weights",
     "'-0.25' must be finite and > 0"),
    # the loader files a combination refused by the family under the spec's variables
    ('speed_weights = "0.25, 0.5, 0.25"', 'speed_weights = "0.5, 0.5"', "variables",
     "parameters.speed_weights has 2 weights for the 3 speeds"),
    ('coherence = "isotropic"', 'coherence = "perfect"', "parameters.coherence",
     "allowed: isotropic, independent"),
    ('rear_track = "1.510 m"', 'rear_track = "-1.5 m"', "parameters.rear_track", "must be > 0 m"),
    ("[variables.spring_stiffness_front]", '[variables.front_track]\nlower = "1.4 m"\nupper = "1.6 m"\n'
     "[variables.spring_stiffness_front]", "variables", "front_track sets the road input"),
])
def test_bad_input_is_one_line_and_exit_2(cli, tmp_path, old, new, where, says):
    text = SPEC.read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    text = text.replace(old, new)
    if "variables.front_track" in new:  # a decision variable may not also be a fixed parameter
        text = text.replace('front_track = "1.522 m"\n', "")
    path.write_text(text)
    line = refused_line(cli("validate", str(path)))
    assert line.startswith(f"error: {path}: {where}") and says in line, line


def test_evaluate_cli_refuses_a_negative_damper_and_reports_the_feasible_baseline(cli):
    line = refused_line(cli("evaluate", str(SPEC), "--set", "damping_front=-5 N*s/m"))
    assert "damping_front = -5 N*s/m must be > 0 N*s/m" in line
    proc = cli("evaluate", str(SPEC), "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["feasible"] and set(out["constraints"]) == {"tyre_load_ratio_worst", "travel_3sigma_worst",
                                                          "pitch_rms_worst"}
    # the front corner sags most: m_s g b / (2 L k_sf), the same arithmetic in another order
    front = 1460.0 * 9.80665 * 1.803 / (2 * 2.814 * 19960.0)
    assert out["outputs"]["static_deflection_worst"] == pytest.approx(front, rel=1e-12)


@pytest.mark.slow
def test_ipopt_is_not_beaten_by_de_in_a_short_comparison(cli, tmp_path):
    """``workbench compare full_car_tuning --solvers ipopt,de --repeats 1``: both find feasible designs,
    IPOPT converges (KKT), and DE's best is not better than IPOPT's by more than 1e-6 relative (the
    feasibility tolerance 1e-8 on the active constraints moves the optimum by less). Both results carry
    the body-mode frequencies and the grid's error at the design."""
    from workbench.store import Store

    proc = cli("compare", "full_car_tuning", "--solvers", "ipopt,de", "--repeats", "1", "--out",
               str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    with Store(tmp_path / "results.sqlite") as store:
        runs = {r.solver: r for r in store.results()}
    assert runs["ipopt"].status == "optimal" and runs["ipopt"].certificate["kkt_residual"] < 1e-6
    assert runs["de"].status in ("feasible", "budget", "optimal")
    best = {s: r.objectives["seat_vtv"] for s, r in runs.items()}
    assert best["ipopt"] <= best["de"] * (1 + 1e-6), best
    for r in runs.values():
        # (the grid's error near the optimum: measured 1.6e-5)
        assert 0.3 < r.outputs["heave_frequency"] < 2.0 and r.outputs["grid_error"] < 1e-4
