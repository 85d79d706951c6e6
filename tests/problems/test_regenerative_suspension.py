"""The regenerative-suspension family: harvested powers against the closed form derived here, the ride
outputs against frequency-domain quadrature, the matched load resistance against IPOPT, CasADi against
NumPy, bad input, and a short IPOPT/DE comparison of the catalogue spec."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import integrate

from tests.conftest import REPO, refused_line
from tests.problems.conftest import assert_symbolic_matches
from workbench.models import iso2631
from workbench.problems.regenerative_suspension import RegenerativeSuspension
from workbench.spec import load_preset, load_spec
from workbench.study import compare

SPEC = REPO / "problems" / "harvesting_damper.toml"
G = 9.80665
GD_C, N0 = 256e-6, 0.1  # ISO 8608 class C: G_d(n0) = 256e-6 m³ at n0 = 0.1 cycle/m (geometric mean)
SPEEDS, WEIGHTS = np.array([10.0, 20.0, 30.0]), np.array([0.25, 0.5, 0.25])


def velocity_psd(speed: float) -> float:
    """One-sided road-velocity PSD (m²/s² per Hz) of ISO 8608 class C, waviness 2: the elevation PSD
    G_d(n0) (n/n0)^-2 in m³/cycle over n = f/V, times (2π f)², gives 4π² G_d(n0) n0² V."""
    return 4 * np.pi**2 * GD_C * N0**2 * speed


@pytest.fixture(scope="module")
def problem():
    return load_spec(SPEC).build()


def _population(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    def u(lo: float, hi: float) -> np.ndarray:
        return rng.uniform(lo, hi, n)

    return {"sprung_mass": u(200, 600), "unsprung_mass": u(30, 70), "spring_stiffness": u(10e3, 40e3),
            "tyre_stiffness": u(150e3, 300e3), "motor_constant": u(0.02, 0.2), "screw_lead": u(4e-3, 20e-3),
            "coil_resistance": u(0.2, 5.0), "load_resistance": u(0.1, 50.0),
            "mechanical_efficiency": u(0.6, 1.0), "passive_damping": u(0.0, 1000.0)}


def test_powers_are_the_closed_form_split_of_kt_sv_over_4():
    """Derivation. On white road velocity of one-sided PSD S_v the quarter car's damper velocity has
    E[v²] = kt S_v / (4 c) for any masses and spring (Zuo & Zhang 2013), so the total damper power
    c E[v²] = kt S_v / 4. The motor circuit: emf = k_e r v, i = emf / (R_c + R_L), and with a screw of
    efficiency η the force is F = r k_e i / η, so c_eq = (k_e r)² / (η (R_c + R_L)) and c = c_eq + c_p.
    Load power E[i²] R_L = (k_e r)² R_L / (R_c + R_L)² E[v²] = η R_L/(R_c + R_L) · c_eq/c · kt S_v/4, coil
    loss the same with R_c, screw loss (1 - η) c_eq E[v²]. The travel is E[(y2 - y1)²] = S_v (ms + mu)/(4c),
    the rotor speed r v, the current k_e r v / (R_c + R_L). Each speed's S_v is 4π² G_d n0² V."""
    p = _population(200, np.random.default_rng(3))
    values = {**p, "road_class": "C", "speeds": "10, 20, 30", "speed_weights": "0.25, 0.5, 0.25"}
    out = RegenerativeSuspension().model(values)
    r = 2 * np.pi / p["screw_lead"]
    rc, rl, eta = p["coil_resistance"], p["load_resistance"], p["mechanical_efficiency"]
    kt, ker2 = p["tyre_stiffness"], (p["motor_constant"] * r) ** 2
    c_eq = ker2 / (eta * (rc + rl))
    c = c_eq + p["passive_damping"]
    s_mean, s_top = WEIGHTS @ [velocity_psd(v) for v in SPEEDS], velocity_psd(30.0)

    def v2(s: float) -> np.ndarray:
        return kt * s / (4 * c)

    def load(s: float) -> np.ndarray:
        return ker2 * rl / (rc + rl) ** 2 * v2(s)

    expected = {
        "equivalent_damping": c_eq, "total_damping": c,
        "suspension_power": kt * s_mean / 4,
        "load_power": load(s_mean), "load_power_worst": load(velocity_psd(10.0)),
        "load_power_best": load(s_top),
        "absorbed_power": c_eq * v2(s_mean),
        "coil_loss": ker2 * rc / (rc + rl) ** 2 * v2(s_mean),
        "transmission_loss": (1 - eta) * c_eq * v2(s_mean),
        "electrical_efficiency": rl / (rc + rl),
        "harvest_ratio": eta * rl / (rc + rl) * c_eq / c,
        "travel_3sigma_worst": 3 * np.sqrt(s_top * (p["sprung_mass"] + p["unsprung_mass"]) / (4 * c)),
        "rotor_speed_3sigma_worst": 3 * r * np.sqrt(v2(s_top)),
        "current_rms_worst": np.sqrt(ker2 * v2(s_top)) / (rc + rl),
    }
    for name, value in expected.items():
        # Lyapunov solves (4 and 12 states) against closed forms: round-off only, growing with the
        # conditioning of A (wheel hop up to ~25 times the body frequency here); measured 1e-14
        np.testing.assert_allclose(out[name], value, rtol=1e-11, err_msg=name)


def _quadrature_rms(ms: float, mu: float, ks: float, c: float, kt: float, s_v: float) -> dict[str, float]:
    """RMS Wk acceleration, travel and tyre load by adaptive quadrature of |H(j2πf)|² S_v over f, H the
    response to road velocity of the two equations of motion (Eq. 3.85) solved here by hand."""
    def responses(f: float) -> tuple[complex, complex, complex]:
        s = 2j * np.pi * f
        a11, a12 = ms * s**2 + c * s + ks, -(c * s + ks)
        a22 = mu * s**2 + c * s + ks + kt
        det = a11 * a22 - a12 * a12
        y2, y1 = -a12 * kt / det, a11 * kt / det  # per metre of road elevation
        wk = iso2631.frequency_weighting("Wk", f)
        return wk * s**2 * y2 / s, (y2 - y1) / s, kt * (1 - y1) / s  # per m/s of road velocity

    pieces = (0.0, 0.3, 1.0, 3.0, 8.0, 15.0, 30.0, 100.0, np.inf)
    def rms(k: int) -> float:
        var = sum(integrate.quad(lambda f: abs(responses(f)[k]) ** 2, a, b, epsabs=0, epsrel=1e-12,
                                 limit=400)[0] for a, b in zip(pieces[:-1], pieces[1:], strict=True))
        return float(np.sqrt(var * s_v))

    return {name: rms(k) for k, name in enumerate(("accel_wk", "travel", "tyre_load"))}


@pytest.mark.parametrize("x", [None, {"load_resistance": 20.0, "screw_lead": 0.005}])
def test_ride_outputs_at_the_fastest_speed_match_frequency_quadrature(problem, x):
    """Comfort, travel and tyre load at 30 m/s (the fastest speed: every variance is linear in V) from
    adaptive quadrature of the frequency responses, at the baseline and at a soft design."""
    x = x or problem.baseline()
    out = {k: float(v[0]) for k, v in problem.evaluate_point(x).outputs.items()}
    q = _quadrature_rms(400.0, 50.0, 20e3, out["total_damping"], 200e3, velocity_psd(30.0))
    # quadrature to epsrel 1e-12 per piece against an exact Lyapunov solve: measured 6e-15
    assert out["accel_wk_rms_worst"] == pytest.approx(q["accel_wk"], rel=1e-10)
    assert out["travel_3sigma_worst"] == pytest.approx(3 * q["travel"], rel=1e-10)
    assert out["tyre_load_ratio_worst"] == pytest.approx(q["tyre_load"] / (450.0 * G), rel=1e-10)


def _matched_spec(tmp_path) -> str:
    """The catalogue spec with the lead fixed at 10 mm, the load resistance the only variable, and only
    the comfort and travel limits (the tyre and rotor-speed limits removed)."""
    text = SPEC.read_text()
    lead = '[variables.screw_lead]\nlower = "4 mm"\nupper = "20 mm"\nbaseline = "10 mm"\n'
    tyre = text[text.index("[constraints.tyre_load_ratio_worst]"):text.index("[study]")]
    assert lead in text
    text = text.replace(lead, "").replace(tyre, "")
    text = text.replace('road_class = "C"', 'road_class = "C"\nscrew_lead = "10 mm"')
    path = tmp_path / "matched.toml"
    path.write_text(text)
    return str(path)


def test_ipopt_finds_the_matched_load_resistance(tmp_path):
    """With the lead fixed the load power is P = η R_L/(R_c + R_L) · K/(K + c_p (R_c + R_L)) · kt S_v/4
    with K = (k_e r)²/η, i.e. (K/c_p) R_L / ((a + R_L)(b + R_L)) · η kt S_v/4 with a = R_c and
    b = R_c + K/c_p; its derivative vanishes where ab = R_L², so R_L* = √(R_c (R_c + K/c_p)) and
    P* = η (K/c_p) / (√a + √b)² · kt S_v/4. Comfort (0.978 m/s² there) and travel stay inactive."""
    outcome = compare(load_spec(_matched_spec(tmp_path)), [load_preset("ipopt")], [0], tmp_path / "s.sqlite")
    (run,) = outcome.results
    assert run.status == "optimal" and run.certificate["active"] == []
    k_e, r, rc, eta, cp = 0.0603, 2 * np.pi / 0.01, 1.16, 0.9, 200.0
    K = (k_e * r) ** 2 / eta
    a, b = rc, rc + K / cp
    s_mean = WEIGHTS @ [velocity_psd(v) for v in SPEEDS]
    # IPOPT stops at a dual infeasibility of 1e-10 (tol); on this smooth 1-D maximum that leaves R_L
    # within ~1e-9 and P (flat at the peak: error ∝ ΔR²) within round-off; measured 1e-12 and 2e-16
    assert run.x["load_resistance"] == pytest.approx(np.sqrt(a * b), rel=1e-8)
    assert run.objectives["load_power"] == pytest.approx(eta * K / cp / (np.sqrt(a) + np.sqrt(b)) ** 2
                                                          * 200e3 * s_mean / 4, rel=1e-10)


def test_load_power_figure_peaks_at_the_matched_resistance(problem):
    """The figure's curves (load power over 200 log-spaced R_L) peak at the grid point nearest R_L*."""
    plot, _ = problem.family.figures(problem, {"load_resistance": 5.0, "screw_lead": 0.008})
    for label, lead in (("baseline", 0.01), ("optimised", 0.008)):
        curve = plot.curves[label]
        K = (0.0603 * 2 * np.pi / lead) ** 2 / 0.9
        best = np.sqrt(1.16 * (1.16 + K / 200.0))
        # the grid's spacing is 10^(3/199) = 3.5 %: the peak is one of the two points around R_L*
        assert abs(np.log(curve.x[np.argmax(curve.y)] / best)) <= np.log(10) * 3 / 199


def test_power_against_speed_is_the_road_input_and_its_harvested_share(problem):
    """The speed figure (5–60 m/s, the book's Fig. 4.10 range) against closed forms derived here.

    Suspension power: the stationary car dissipates what the road puts in, ``k_t S_v / 4`` with
    ``S_v = 4π² G_d(n0) n0² V`` (class C: ``G_d = 256e-6 m³``, ``n0 = 0.1``), whatever the design
    (Zuo & Zhang 2013). Load power: its share ``η_m R_L/(R_c + R_L) · c_eq/(c_eq + c_p)``.
    """
    _, plot = problem.family.figures(problem, {"load_resistance": 5.0, "screw_lead": 0.008})
    assert plot.curves["baseline: suspension (dampers)"].x[[0, -1]].tolist() == [5.0, 60.0]
    for label, r_l, lead in (("baseline", 2.0, 0.01), ("optimised", 5.0, 0.008)):
        V = plot.curves[f"{label}: suspension (dampers)"].x
        road_input = 200e3 * 4 * np.pi**2 * 256e-6 * 0.01 * V / 4
        c_eq = (0.0603 * 2 * np.pi / lead) ** 2 / (0.9 * (1.16 + r_l))
        share = 0.9 * r_l / (1.16 + r_l) * c_eq / (c_eq + 200.0)
        # the family's Lyapunov solution against the closed form: rounding of a 4-state solve, 1e-12
        np.testing.assert_allclose(plot.curves[f"{label}: suspension (dampers)"].y, road_input, rtol=1e-10)
        np.testing.assert_allclose(plot.curves[f"{label}: load (harvested)"].y, share * road_input,
                                   rtol=1e-10)


def test_symbolic_form_and_gradients_match_numpy(problem):
    X = problem.lower + np.random.default_rng(7).random((8, problem.n_var)) * (problem.upper - problem.lower)
    assert_symbolic_matches(problem, X)
    # central differences with steps 1e-6 of each variable on smooth functions: truncation ~1e-12,
    # round-off ~1e-10 relative
    x = np.array([[3.0, 0.008]])
    assert_symbolic_matches(problem, x, steps=1e-6 * x[0], grad_rtol=1e-6)


def test_a_point_outside_the_domain_is_infeasible_with_a_reason(problem):
    ev = problem.evaluate(np.array([[-1.0, 0.01], [2.0, 0.01]]))
    assert ev.domain[0] > 0 and ev.domain[1] == 0
    assert ev.reasons[0] == "load_resistance = -1 ohm must be > 0 ohm" and ev.reasons[1] is None
    assert np.isnan(ev.outputs["load_power"][0]) and np.isfinite(ev.outputs["load_power"][1])
    assert np.all(np.isfinite(ev.F)) and not ev.feasible[0]


@pytest.mark.parametrize(("old", "new", "where", "says"), [
    ('lower = "0.1 ohm"', 'lower = "0 ohm"', "variables.load_resistance.lower", "must be > 0 ohm"),
    ("mechanical_efficiency = 0.9", "mechanical_efficiency = 1.2", "parameters.mechanical_efficiency",
     "must be in (0, 1]"),
    ('passive_damping = "200 N*s/m"', 'passive_damping = "-5 N*s/m"', "parameters.passive_damping",
     "must be >= 0 N*s/m"),
    ('speed_weights = "0.25, 0.5, 0.25"', 'speed_weights = "0.5, 0.5"', "variables",  # validate()'s key
     "parameters.speed_weights has 2 weights for the 3 speeds"),
    ('speeds = "10, 20, 30 m/s"', 'speeds = "10, -20, 30 m/s"', "parameters.speeds",
     "must be finite and > 0"),
])
def test_bad_input_is_one_line_and_exit_2(cli, tmp_path, old, new, where, says):
    text = SPEC.read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new))
    line = refused_line(cli("validate", str(path)))
    assert line.startswith(f"error: {path}: {where}") and says in line, line


def test_evaluate_cli_refuses_a_negative_resistance_and_reports_the_baseline(cli):
    line = refused_line(cli("evaluate", str(SPEC), "--set", "load_resistance=-1 ohm"))
    assert "load_resistance = -1 ohm must be > 0 ohm" in line
    proc = cli("evaluate", str(SPEC), "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["feasible"] and out["x"] == {"load_resistance": 2.0, "screw_lead": 0.01}


def test_ipopt_is_not_beaten_by_de_in_a_short_comparison(cli, tmp_path):
    """``workbench compare harvesting_damper --solvers ipopt,de --repeats 1``: IPOPT converges with the
    comfort and rotor-speed limits active, DE (2000 evaluations) finds a feasible design within 1e-2 of
    IPOPT's power (measured 5e-4 with seed 0) and none better than IPOPT's by more than 1e-8 (the
    feasibility tolerance 1e-8 on the active limits moves the optimum by about that)."""
    from workbench.store import Store

    proc = cli("compare", "harvesting_damper", "--solvers", "ipopt,de", "--repeats", "1",
               "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    with Store(tmp_path / "results.sqlite") as store:
        runs = {r.solver: r for r in store.results()}
    assert runs["ipopt"].status == "optimal" and runs["de"].status in ("feasible", "budget", "optimal")
    assert set(runs["ipopt"].certificate["active"]) == {"accel_wk_rms_worst <= 1",
                                                        "rotor_speed_3sigma_worst <= 1256.64"}
    best = {s: r.objectives["load_power"] for s, r in runs.items()}
    assert best["de"] <= best["ipopt"] * (1 + 1e-8), best
    assert best["de"] >= best["ipopt"] * (1 - 1e-2), best
