"""The wes_traction family and its spec: NumPy vs CasADi, gradients, domain, the optimum by hand."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy.optimize import brentq

from tests.problems.conftest import assert_symbolic_matches
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

SPEC = "problems/tractive_efficiency_wes.toml"


@pytest.fixture(scope="module")
def problem():
    return load_spec(SPEC).build()


def brixius_by_hand(load, slip, ci=600e3, b=0.22, d=0.82, h=0.143, delta=0.02):
    bn = ci * b * d / load * np.sqrt(delta / h) * (1 + 5 * delta / h) / (1 + 3 * b / d)
    gt = 0.88 * (1 - np.exp(-0.1 * bn)) * (1 - np.exp(-7.5 * slip)) + 0.04
    mr = 1 / bn + 0.04 + 0.5 * slip / np.sqrt(bn)
    return bn, gt, mr, (gt - mr) / gt * (1 - slip)


def test_outputs_match_brixius_written_out(problem):
    X = np.array([[3000.0, 0.1], [3800.0, 0.25]])
    ev = problem.evaluate(X)
    for i, (load, slip) in enumerate(X):
        bn, gt, mr, te = brixius_by_hand(load, slip)
        assert ev.outputs["mobility_number"][i] == pytest.approx(bn, rel=1e-12)
        assert ev.outputs["drawbar_pull"][i] == pytest.approx((gt - mr) * load, rel=1e-12)
        assert ev.F[i, 0] == pytest.approx(te, rel=1e-12)


def test_population_and_symbolic_forms_agree_and_gradient_is_exact(problem):
    X = problem.lower + np.random.default_rng(3).random((6, 2)) * (problem.upper - problem.lower)
    assert_symbolic_matches(problem, X, steps=np.array([1e-2, 1e-7]), rtol=1e-10, atol=1e-14,
                            grad_rtol=1e-6)


def test_domain_failures_are_infeasible_with_reasons():
    spec = load_spec(SPEC)
    problem = spec.build()
    ev = problem.evaluate(np.array([[-5.0, 0.1], [3000.0, 1.2], [3000.0, 0.1]]))
    assert ev.domain[0] > 0 and "wheel_load = -5 must be > 0" in ev.reasons[0]
    assert ev.domain[1] > 0 and "slip must be in [0, 1)" in ev.reasons[1]
    assert ev.domain[2] == 0 and ev.reasons[2] is None
    assert np.all(np.isfinite(ev.F)) and not ev.feasible[:2].any()


def test_dwyer_below_its_mobility_range_is_infeasible(problem):
    weak = dataclasses.replace(problem, parameters={**problem.parameters, "model": "dwyer",
                                                    "cone_index": 50e3})
    ev = weak.evaluate(np.array([[3000.0, 0.1]]))
    # N_CI = 0.99 < 0.92/0.796 = 1.156: Dwyer's thrust coefficient is negative
    assert ev.domain[0] > 0 and "mobility number is too low" in ev.reasons[0]
    assert np.isfinite(ev.F).all() and not ev.feasible[0]


def test_evaluate_cli_reports_the_hand_values(cli):
    proc = cli("evaluate", SPEC, "--set", "wheel_load=3.2 kN", "--set", "slip=0.12", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)["outputs"]
    bn, gt, mr, te = brixius_by_hand(3200.0, 0.12)
    assert out["tractive_efficiency"] == pytest.approx(te, rel=1e-12)
    assert out["motion_resistance"] == pytest.approx(mr * 3200.0, rel=1e-12)
    # Eq. 3.35 at 3.2 kN, 131 kPa, 0.5 m/s (1.8 km/h), book units
    assert out["rolling_resistance_regression"] == pytest.approx(
        10 * 3.2**2 + 3.2 * 3.2 - 0.37 * 131 - 25 * 0.5 + 103.56, rel=1e-12)


def test_ipopt_reaches_the_hand_optimum(problem):
    """TE falls with load, so the optimum is the lightest load at the slip giving exactly 1.1 kN."""
    s_star = brentq(lambda s: (brixius_by_hand(3000.0, s)[1] - brixius_by_hand(3000.0, s)[2]) * 3000 - 1100,
                    0.01, 0.4)
    result = solve(problem, load_preset("ipopt"), seed=0)
    assert result.status == "optimal"
    assert result.x["wheel_load"] == pytest.approx(3000.0, rel=1e-6)
    assert result.x["slip"] == pytest.approx(s_star, rel=1e-6)
    assert result.objectives["tractive_efficiency"] == pytest.approx(brixius_by_hand(3000.0, s_star)[3],
                                                                     rel=1e-6)
