"""The book's Sec. 5.3 flagship on the project's physics: tractive power efficiency over load, speed and
slip (WES tyre with the soil-bin rolling resistance of Eq. 3.35), directly and on its MLP surrogate.

References: the efficiency falls with load and rises with speed everywhere in the box (checked on a
grid), so the optimum has the lightest load and the highest speed, and the slip there is the maximum of
a one-variable function, found independently by SciPy's bounded Brent search on the physics.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from tests.conftest import REPO
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

PHYSICS = REPO / "problems" / "tractive_efficiency_soil_bin.toml"
SURROGATE = REPO / "problems" / "tractive_efficiency_soil_bin_surrogate.toml"
TE = "tractive_efficiency_soil_bin"


def test_the_physics_optimum_is_the_lightest_fastest_corner_at_brents_slip():
    problem = load_spec(PHYSICS).build()
    grid = np.array([(w, v, s) for w in np.linspace(2e3, 5e3, 7) for v in np.linspace(0.3, 1.0, 6)
                     for s in np.linspace(0.02, 0.3, 8)])
    te = problem.evaluate(grid).outputs[TE].reshape(7, 6, 8)
    assert (np.diff(te, axis=0) < 0).all() and (np.diff(te, axis=1) > 0).all()
    brent = minimize_scalar(lambda s: -problem.evaluate(np.array([[2e3, 1.0, s]])).outputs[TE][0],
                            bounds=(0.02, 0.3), method="bounded", options={"xatol": 1e-10})
    ipopt = solve(problem, load_preset("ipopt"), 0)
    assert ipopt.status == "optimal"
    assert ipopt.x["wheel_load"] == pytest.approx(2e3, abs=1e-3)  # bounds met to IPOPT's 1e-8 scaled
    assert ipopt.x["speed"] == pytest.approx(1.0, abs=1e-6)
    # the slip optimum is flat (second order): 1e-4 in slip is 1e-8 in efficiency
    assert ipopt.x["slip"] == pytest.approx(brent.x, abs=1e-4)
    assert ipopt.objectives[TE] == pytest.approx(-brent.fun, rel=1e-9)


@pytest.mark.parametrize("solver", ["ica", "gapso"])
def test_the_books_metaheuristics_on_the_surrogate_reach_the_physics_optimum(solver: str):
    spec = load_spec(SURROGATE)
    problem = spec.build()
    found = solve(problem, load_preset(solver).with_budget(1500), 0)
    physics = load_spec(PHYSICS).build()
    truth = physics.evaluate_point(found.x).outputs[TE][0]
    best = solve(physics, load_preset("ipopt"), 0).objectives[TE]
    rmse = problem.family.surrogates[TE].scores.test.rmse
    # on the physics, the surrogate optimum is within a few of the surrogate's test errors of the true one
    assert best - truth <= 4 * rmse
    assert abs(found.objectives[TE] - truth) <= 4 * rmse
