"""The full car's regenerative dampers (``full_car_ride``, spec ``full_car_pareto``): the harvested power
against the circuit solved by hand from the corner damper-velocity variances, CasADi against NumPy, the
damper-power speed sweep, the harvester's domain and bad input through the CLI, and a short NSGA-II
against IPOPT ε-constraint study."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import REPO, refused_line
from tests.problems.conftest import assert_symbolic_matches
from workbench.problems import full_car_ride as fr
from workbench.problems import speed_sweep
from workbench.spec import load_spec

SPEC = REPO / "problems" / "full_car_pareto.toml"


@pytest.fixture(scope="module")
def problem():
    return load_spec(SPEC).build()


def by_hand(values, speed):
    """Per axle at ``speed``: (Σ c E[v²], load power, R_L) from the circuit written out: the emf ``k_e r v``
    drives ``i = k_e r v / (R_c + R_L)``; the screw needs the force ``F = r k_e i / η_m`` for the torque
    ``k_e i``, so the harvester damps ``c_h = (k_e r)² / (η_m (R_c + R_L))``. Setting ``c_h = c − c_p``
    gives ``R_L``, and the load receives ``R_L E[i²] = R_L (k_e r)² E[v²] / (R_c + R_L)²`` per corner."""
    var = np.asarray(fr.variances(values, speed), dtype=float).ravel()
    k_e, r_c, eta = values["motor_constant"], values["coil_resistance"], values["mechanical_efficiency"]
    kr = k_e * 2 * np.pi / values["screw_lead"]
    out = {}
    for axle, corners in (("front", ("FL", "FR")), ("rear", ("RL", "RR"))):
        c, c_p = values[f"damping_{axle}"], values[f"passive_damping_{axle}"]
        r_l = kr ** 2 / (eta * (c - c_p)) - r_c
        v2 = sum(var[fr.ROWS.index(f"damper_velocity_{k}")] for k in corners)
        out[axle] = (c * v2, r_l * kr ** 2 * v2 / (r_c + r_l) ** 2, r_l)
    return out


@pytest.mark.parametrize("passive", [(0.0, 0.0), (300.0, 150.0)])
def test_harvested_power_is_the_circuit_solved_by_hand(problem, passive):
    """At the baseline and two other designs, with and without a passive part beside the harvester: every
    harvesting output against :func:`by_hand` (one sum of the same variances in another order: 1e-12) and
    the identity ``P = η_m c_h E[v²] (1 − c_h / c_sc)``, ``c_sc = (k_e r)²/(η_m R_c)``."""
    base = {**problem.parameters, "passive_damping_front": passive[0], "passive_damping_rear": passive[1]}
    designs = [problem.baseline(), {**problem.baseline(), "damping_front": 2500.0, "damping_rear": 800.0},
               {**problem.baseline(), "spring_stiffness_front": 40e3, "damping_rear": 4000.0}]
    speeds, shares = speed_sweep.speeds(base), speed_sweep.weights(base)
    for x in designs:
        values = {**base, **x}
        out = problem.family.model(values)
        hand = [by_hand(values, v) for v in speeds]
        load = {a: sum(w * h[a][1] for w, h in zip(shares, hand, strict=True)) for a in ("front", "rear")}
        damper = sum(w * (h["front"][0] + h["rear"][0]) for w, h in zip(shares, hand, strict=True))
        assert out["harvested_power_front"] == pytest.approx(load["front"], rel=1e-12)
        assert out["harvested_power_rear"] == pytest.approx(load["rear"], rel=1e-12)
        assert out["harvested_power"] == pytest.approx(load["front"] + load["rear"], rel=1e-12)
        assert out["suspension_power"] == pytest.approx(damper, rel=1e-12)
        assert out["harvest_ratio"] == pytest.approx((load["front"] + load["rear"]) / damper, rel=1e-12)
        for axle in ("front", "rear"):
            assert out[f"load_resistance_{axle}"] == pytest.approx(hand[0][axle][2], rel=1e-12)
            kr = values["motor_constant"] * 2 * np.pi / values["screw_lead"]
            c_sc = kr ** 2 / (values["mechanical_efficiency"] * values["coil_resistance"])
            c_h = values[f"damping_{axle}"] - values[f"passive_damping_{axle}"]
            v2 = hand[0][axle][0] / values[f"damping_{axle}"]
            eta = values["mechanical_efficiency"]
            assert hand[0][axle][1] == pytest.approx(eta * c_h * v2 * (1 - c_h / c_sc), rel=1e-12)
        # the first speed's damper power is the existing output, now split per axle
        assert out["damper_power"] == pytest.approx(hand[0]["front"][0] + hand[0]["rear"][0], rel=1e-12)


def test_rotor_speed_is_three_sigma_of_the_fastest_corner_of_each_axle(problem):
    values = {**problem.parameters, **problem.baseline()}
    out = problem.family.model(values)
    ratio = 2 * np.pi / values["screw_lead"]
    for axle, corners in (("front", ("FL", "FR")), ("rear", ("RL", "RR"))):
        worst = max(np.asarray(fr.variances(values, v)).ravel()[fr.ROWS.index(f"damper_velocity_{k}")]
                    for v in speed_sweep.speeds(values) for k in corners)
        assert out[f"rotor_speed_3sigma_{axle}"] == pytest.approx(3 * ratio * np.sqrt(worst), rel=1e-12)


def test_population_and_symbolic_forms_agree(problem):
    """CasADi against the NumPy population for the three objectives, the constraints and the harvesting
    outputs (the same grid in real arithmetic: round-off, 1e-9 as in test_full_car_ride); the exact
    gradient of the harvested power against central differences."""
    import casadi as ca

    rng = np.random.default_rng(5)
    X = np.vstack([[problem.baseline()[n] for n in problem.variable_names],
                   problem.lower + rng.random((3, problem.n_var)) * (problem.upper - problem.lower)])
    assert_symbolic_matches(problem, X, rtol=1e-9, atol=1e-12)
    ev = problem.evaluate(X)
    sym = problem.symbolic()
    names = ("harvested_power", "load_resistance_front", "load_resistance_rear", "rotor_speed_3sigma_rear",
             "suspension_power")
    fn = ca.Function("h", [sym.x], [ca.vertcat(*[sym.outputs[n] for n in names]),
                                    ca.jacobian(sym.outputs["harvested_power"], sym.x)])
    for i, x in enumerate(X):
        values, jac = (np.asarray(v).ravel() for v in fn(x))
        np.testing.assert_allclose(values, [ev.outputs[n][i] for n in names], rtol=1e-9)
        # steps of 1e-5 of each variable: a central difference's truncation (h/x)² ~ 1e-10 and round-off
        # 1e-16/1e-5 of the power, against derivatives of the power's own scale
        steps = 1e-5 * x
        fd = [(problem.evaluate(x + e).outputs["harvested_power"][0]
               - problem.evaluate(x - e).outputs["harvested_power"][0]) / (2 * e.sum())
              for e in np.diag(steps)]
        np.testing.assert_allclose(jac * x, np.array(fd) * x, rtol=1e-6, atol=1e-6 * values[0])


def test_the_damper_power_sweep_is_the_model_at_each_speed(problem):
    """The figure's sweep (5–60 m/s) at two speeds equals the model run at that speed alone; the damper
    power rises with speed (an ISO 8608 road's velocity PSD grows like V)."""
    values = {**problem.parameters, **problem.baseline()}
    sweep = fr.power_speed_sweep(values, (5.0, 60.0))
    for k, v in enumerate((5.0, 60.0)):
        one = problem.family.model({**values, "speeds": f"{v}", "speed_weights": "1"})
        assert sweep["damper_front"][k] + sweep["damper_rear"][k] == pytest.approx(one["suspension_power"],
                                                                                     rel=1e-12)
        assert sweep["load_front"][k] == pytest.approx(one["harvested_power_front"], rel=1e-12)
    plots = problem.family.figures(problem, {**problem.baseline(), "damping_front": 900.0})
    damper, harvested = plots[-2:]
    assert list(damper.curves)[:3] == ["baseline, total", "baseline, front axle", "baseline, rear axle"]
    total = damper.curves["optimised, total"]
    assert total.x[0] == 5.0 and total.x[-1] == 60.0 and np.all(np.diff(total.y) > 0)
    np.testing.assert_allclose(harvested.curves["baseline, total"].y,
                               harvested.curves["baseline, front axle"].y
                               + harvested.curves["baseline, rear axle"].y, rtol=1e-14)


def test_a_corner_beyond_the_harvester_is_outside_the_domain_with_the_reason(problem):
    """``c > c_p + c_sc`` needs ``R_L < 0``; ``c <= c_p`` leaves the harvester nothing: both infeasible with
    their reason, the objectives kept away from solvers (never NaN)."""
    c_sc = float(fr.short_circuit_damping(problem.parameters))
    ev = problem.evaluate_point({**problem.baseline(), "damping_rear": c_sc + 10.0})
    assert ev.domain[0] > 0 and "needs a load resistance R_L < 0" in ev.reasons[0]
    assert f"{c_sc:.6g}" in ev.reasons[0] and np.all(np.isfinite(ev.F))
    shifted = problem.with_objectives(problem.objectives)
    shifted.parameters = {**problem.parameters, "passive_damping_front": 2000.0}
    ev = shifted.evaluate_point(problem.baseline())
    assert ev.domain[0] > 0 and "must exceed passive_damping_front" in ev.reasons[0]


@pytest.mark.parametrize(("old", "new", "where", "says"), [
    ('motor_constant = "60.3 mN*m/A"', 'motor_constant = "-60.3 mN*m/A"', "parameters.motor_constant",
     "must be > 0"),
    ("mechanical_efficiency = 0.9", "mechanical_efficiency = 1.5", "parameters.mechanical_efficiency",
     "must be in (0, 1]"),
    ('screw_lead = "5 mm"', 'screw_lead = "0 mm"', "parameters.screw_lead", "must be > 0"),
    ('coil_resistance = "1.16 ohm"', 'coil_resistance = "1.16 ohm"\npassive_damping_rear = "-5 N*s/m"',
     "parameters.passive_damping_rear", "must be >= 0"),
    # a fixed damper beyond the short-circuit damping (5499 N s/m at a 5 mm lead): refused at load
    ('[variables.damping_front]\nlower = "500 N*s/m"\nupper = "5 kN*s/m"\nbaseline = "1290 N*s/m"',
     '[parameters.damping_front]', "variables", "damping_front = 6000 N*s/m needs a load resistance R_L < 0"),
    ('[variables.damping_front]\nlower = "500 N*s/m"\nupper = "5 kN*s/m"\nbaseline = "1290 N*s/m"',
     '[parameters.passive_damping_front]', "variables", "must exceed passive_damping_front"),
])
def test_bad_harvester_input_is_one_line_and_exit_2(cli, tmp_path, old, new, where, says):
    text = SPEC.read_text()
    assert old in text
    if new == "[parameters.damping_front]":  # the front damper fixed at 6 kN s/m instead of tuned
        text = text.replace(old, "").replace('screw_lead = "5 mm"', 'screw_lead = "5 mm"\n'
                                             'damping_front = "6 kN*s/m"')
    elif new == "[parameters.passive_damping_front]":  # fixed at 1290 N s/m with a 1500 N s/m passive part
        text = text.replace(old, "").replace('screw_lead = "5 mm"', 'screw_lead = "5 mm"\n'
                                             'damping_front = "1290 N*s/m"\n'
                                             'passive_damping_front = "1500 N*s/m"')
    else:
        text = text.replace(old, new)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    line = refused_line(cli("validate", str(path)))
    assert line.startswith(f"error: {path}: {where}") and says in line, line


def test_evaluate_reports_a_point_beyond_the_harvester_and_the_feasible_baseline(cli):
    proc = cli("evaluate", str(SPEC), "--set", "damping_rear=5.6 kN*s/m", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert not out["in_domain"] and "needs a load resistance R_L < 0" in out["reason"]
    assert out["objectives"] == {"seat_vtv": None, "tyre_load_ratio_worst": None, "harvested_power": None}
    base = json.loads(cli("evaluate", str(SPEC), "--json").stdout)
    assert base["feasible"] and base["outputs"]["load_resistance_rear"] > 0


@pytest.mark.slow
def test_nsga2s_front_lies_near_the_epsilon_constraint_front(cli, tmp_path):
    """``workbench compare full_car_pareto --solvers nsga2,ipopt_pareto --repeats 1``: the sweep's points
    are proved (KKT) optima of their subproblems, so NSGA-II's front, in the normalised space of the
    report, must cover them: IGD (the mean distance from each ε-front point to NSGA-II's nearest) below
    0.05 of the objectives' spans, and no NSGA-II point dominates an ε-front point by more than the
    feasibility tolerance's effect (1e-6 relative)."""
    from workbench.report import statistics
    from workbench.store import Store

    proc = cli("compare", str(SPEC), "--solvers", "nsga2,ipopt_pareto", "--repeats", "1", "--out",
               str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    with Store(tmp_path / "results.sqlite") as store:
        results = list(store.results())
    problem = load_spec(SPEC).build()
    runs = {r.solver: r for r in results}
    assert runs["ipopt_pareto"].status == "optimal" and runs["nsga2"].ok
    d = dict(zip([r.solver for r in results],
                 statistics.run_front_distances(problem, results, "ipopt_pareto"), strict=True))
    # measured 0.017 for seed 0 (0.016-0.035 over seeds 0-2); the closest ε-points are 0.26 apart, so a
    # front missing one of the five by that spacing alone has an IGD of 0.052
    assert d["nsga2"]["igd"] <= 0.05, d
    eps = statistics.front(problem, runs["ipopt_pareto"]) * problem.sign
    ga = statistics.front(problem, runs["nsga2"]) * problem.sign
    tol = 1e-6 * np.abs(eps).max(axis=0)
    dominated = [(ga <= e - tol).all(axis=1).any() for e in eps]
    assert not any(dominated)
