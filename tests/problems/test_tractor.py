"""The tractor_4wd family: load transfer solved consistently, 2WD vs 4WD, CasADi, the spec optimum."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import brentq

from tests.problems.conftest import assert_symbolic_matches
from workbench.models import traction
from workbench.problems.tractor import Tractor
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

SPEC = "problems/tractor_4wd_drawbar.toml"
FAMILY = Tractor()
DEFAULTS = {p.name: p.default for p in FAMILY.parameters}


def pull_by_hand(v, slip):
    """Solve the drawbar pull of Eq. 3.2 with the load transfer by root finding (a second method)."""
    w = v["mass"] * 9.80665
    L, a = v["wheelbase"], v["cog_to_front"]

    def axle(name, load, s):
        return traction.wes_traction("brixius", load / 2, s, v[f"{name}_width"], v[f"{name}_diameter"],
                                     v[f"{name}_section_height"], v[f"{name}_deflection"], v["cone_index"])

    def residual(pull):
        wf = (w * (L - a) - pull * v["drawbar_height"]) / L
        wr = w - wf
        f, r = axle("front", wf, slip), axle("rear", wr, slip)
        net = f["net_traction_coefficient"] * wf + r["net_traction_coefficient"] * wr
        aero = 0.5 * 1.225 * v["drag_coefficient"] * v["frontal_area"] * v["speed"] ** 2
        return net - aero - pull

    return brentq(residual, -w, w, xtol=1e-10)


@pytest.mark.parametrize("slip", [0.05, 0.15, 0.35])
def test_fixed_point_sweeps_match_a_root_solve(slip):
    out = FAMILY.model({**DEFAULTS, "slip": slip})
    assert out["drawbar_pull"] == pytest.approx(pull_by_hand(DEFAULTS, slip), rel=1e-9)
    # the reported loads carry the transfer of the reported pull
    w = DEFAULTS["mass"] * 9.80665
    wf = (w * (2.2 - 1.2) - out["drawbar_pull"] * 0.45) / 2.2
    assert out["front_axle_load"] == pytest.approx(wf, rel=1e-8)
    assert out["front_axle_load"] + out["rear_axle_load"] == pytest.approx(w, rel=1e-12)


def test_two_wheel_drive_pulls_less_than_four_wheel_drive():
    four = FAMILY.model({**DEFAULTS, "slip": 0.15})
    two = FAMILY.model({**DEFAULTS, "slip": 0.15, "drive": "2wd"})
    assert two["drawbar_pull"] < four["drawbar_pull"]
    # 2WD: only the rear tyres pull; the towed front resists with 1/B_n + 0.04 of its load
    assert two["gross_traction"] < four["gross_traction"]


def test_population_and_symbolic_forms_agree_with_exact_gradients():
    problem = load_spec(SPEC).build()
    X = problem.lower + np.random.default_rng(5).random((5, 2)) * (problem.upper - problem.lower)
    assert_symbolic_matches(problem, X, steps=np.array([1e-7, 1e-6]), rtol=1e-10, atol=1e-13)


def test_cog_outside_the_wheelbase_is_infeasible_with_a_reason():
    problem = load_spec(SPEC).build()
    wide = dataclasses.replace(problem, variables=[dataclasses.replace(v, upper=5.0)
                                                   for v in problem.variables])
    ev = wide.evaluate(np.array([[0.15, 2.5], [0.15, 1.2], [1.5, 1.2]]))
    assert ev.domain[0] > 0 and "an axle is unloaded" in ev.reasons[0]
    assert ev.domain[1] == 0
    assert ev.domain[2] > 0 and "slip must be in [0, 1)" in ev.reasons[2]
    assert np.isfinite(ev.F).all()


def test_ipopt_optimum_is_interior_in_the_split_with_the_pull_active():
    problem = load_spec(SPEC).build()
    result = solve(problem, load_preset("ipopt"), seed=0)
    assert result.status == "optimal"
    x = result.x
    v = {**problem.parameters, **x}
    assert pull_by_hand(v, x["slip"]) == pytest.approx(15000.0, rel=1e-6)
    assert 0.6 < x["cog_to_front"] < 1.8
    # stationarity along the active constraint: moving the CoG and re-solving the slip for 15 kN
    # cannot improve the efficiency
    def te_at(a):
        vv = {**v, "cog_to_front": a}
        s = brentq(lambda s: pull_by_hand(vv, s) - 15000.0, 0.02, 0.4, xtol=1e-12)
        return FAMILY.model({**vv, "slip": s})["tractive_efficiency"]
    best = te_at(x["cog_to_front"])
    assert best >= te_at(x["cog_to_front"] - 0.05) and best >= te_at(x["cog_to_front"] + 0.05)
    assert result.objectives["tractive_efficiency"] == pytest.approx(best, rel=1e-6)
