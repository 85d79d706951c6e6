"""rigid_wheel and soil_thrust families: outputs, domain reasons, symbolic form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.problems.conftest import assert_symbolic_matches
from workbench.models import soils, terrain
from workbench.problems import Constraint, Objective, Problem, Variable
from workbench.problems.rigid_wheel import RigidWheel, SoilThrust


def _problem(**params) -> Problem:
    fam = RigidWheel()
    defaults = {p.name: p.default for p in fam.parameters if p.name not in ("load", "slip")}
    return Problem("wheel", fam, {**defaults, **params},
                   [Variable("load", 2e3, 5e3), Variable("slip", 0.02, 0.4)],
                   [Objective("tractive_efficiency", "max")],
                   [Constraint("drawbar_pull", lower=600.0), Constraint("sinkage", upper=0.04)])


def test_outputs_are_consistent_with_each_other():
    ev = _problem(soil="sandy_loam").evaluate(np.array([[3e3, 0.2], [4e3, 0.3]]))
    o = ev.outputs
    np.testing.assert_allclose(o["drawbar_pull"], o["gross_thrust"] - o["motion_resistance"])
    np.testing.assert_allclose(o["entry_angle"], np.arccos(1 - o["sinkage"] / 0.4))
    np.testing.assert_allclose(o["max_stress_angle"], (0.4 + 0.15 * np.array([0.2, 0.3])) *
                               o["entry_angle"])
    np.testing.assert_allclose(o["tractive_efficiency"],
                               o["drawbar_pull"] * 0.4 * (1 - np.array([0.2, 0.3])) / o["torque"])
    assert (ev.domain == 0).all()


def test_points_outside_the_domain_are_infeasible_with_a_reason_and_finite_values():
    p = _problem(soil="heavy_clay", width=0.05, radius=0.1)
    X = np.array([[-10.0, 0.2], [3e3, 1.2], [1e8, 0.2], [3e3, 0.2]])
    ev = p.evaluate(X)
    assert list(ev.domain > 0) == [True, True, True, False]
    assert "load" in ev.reasons[0] and "> 0" in ev.reasons[0]
    assert "slip" in ev.reasons[1]
    assert "sinks to its axle" in ev.reasons[2]
    assert ev.reasons[3] is None
    assert np.isfinite(ev.F).all() and np.isfinite(ev.G).all()
    assert not ev.feasible[:3].any()


def test_symbolic_problem_equals_the_numpy_evaluation():
    assert_symbolic_matches(_problem(soil="lete_sand"), np.array([[3.5e3, 0.25]]), rtol=1e-9)


def test_soil_thrust_level_ground_is_eq_1_8_and_the_slope_balance_holds():
    fam = SoilThrust()
    v = {p.name: p.default for p in fam.parameters}
    a = math.radians(10.0)
    out = fam.model({**v, "slope": a})
    W, A, c, phi = v["load"], v["contact_area"], v["cohesion"], v["friction_angle"]
    H = out["gross_traction"]
    # H cos a + W sin a = A c + (W cos a - H sin a) tan phi
    assert H * math.cos(a) + W * math.sin(a) == pytest.approx(
        A * c + (W * math.cos(a) - H * math.sin(a)) * math.tan(phi), rel=1e-12)
    level = fam.model({**v, "slope": 0.0})
    assert level["gross_traction"] == pytest.approx(terrain.maximum_thrust(A, W, c, phi))
    assert level["traction_coefficient"] == pytest.approx(level["gross_traction"] / W)


def test_every_catalogue_soil_is_a_choice_of_the_family():
    assert RigidWheel.parameter("soil").choices == tuple(soils.SOILS)
