"""A family of surrogates standing in for a physics family's outputs (workbench.problems.surrogate_model):
the rigid wheel's tractive efficiency and drawbar pull replaced by MLPs trained on the physics, evaluated
as the surrogates' predict, CasADi values and gradients against NumPy and finite differences, an IPOPT
optimum verified on the physics, and the catalogue untouched."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from tests.conftest import REPO
from workbench.doe import scaled, unit_points
from workbench.problems import FAMILIES, Family, Objective, Output, Parameter, Problem, Variable
from workbench.problems.base import ControlFamily
from workbench.problems.rigid_wheel import RigidWheel
from workbench.problems.surrogate_model import SurrogateModel
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec
from workbench.surrogates.training import train

SPEC = REPO / "problems" / "tractive_efficiency_rigid_wheel.toml"
REPLACED = ("tractive_efficiency", "drawbar_pull")


@pytest.fixture(scope="module")
def physics() -> Problem:
    """The catalogue spec: maximise efficiency over load 2–5 kN and slip 0.02–0.4 with pull ≥ 600 N and
    sinkage ≤ 4 cm."""
    return load_spec(SPEC).build()


@pytest.fixture(scope="module")
def trained(physics):
    """MLPs (the default topology search) of efficiency and pull, trained on 128 Sobol' points of the
    physics family over the spec's box."""
    X = scaled(unit_points("sobol", 2, 128, seed=0), physics.lower, physics.upper)
    ev = physics.evaluate(X)
    assert np.all(ev.domain == 0)
    return {out: train(X, ev.outputs[out], ("load", "slip"), out, kinds=("mlp",), repeats=2).trained()
            for out in REPLACED}


@pytest.fixture(scope="module")
def problem(physics, trained) -> Problem:
    return dataclasses.replace(physics, family=SurrogateModel(physics.family, trained))


@pytest.fixture(scope="module")
def points(physics) -> np.ndarray:
    return scaled(unit_points("halton", 2, 50, seed=7), physics.lower, physics.upper)


def test_the_family_is_the_bases_in_name_parameters_and_outputs_and_not_in_the_catalogue(problem):
    family = problem.family
    assert (family.name, family.parameters, family.outputs) == ("rigid_wheel", RigidWheel.parameters,
                                                                RigidWheel.outputs)
    assert family.parameter("load") is RigidWheel.parameter("load")
    assert family.output("sinkage") is RigidWheel.output("sinkage")
    assert "tractive_efficiency by mlp" in family.description
    # the registry lists classes whose body defines `name`; this one sets it per instance
    assert "name" not in vars(SurrogateModel)
    assert SurrogateModel not in FAMILIES.values() and FAMILIES["rigid_wheel"] is RigidWheel


def test_evaluate_gives_the_surrogates_predictions_and_the_physics_for_the_rest(problem, physics, trained,
                                                                               points):
    """The replaced outputs are the surrogates' predict at the stacked variable columns: the same function at
    the same numbers, exact but for NumPy choosing another SIMD kernel (another summation order) for
    another memory layout of the rows, a few ulp, so 1e-14 of the output's scale. The other outputs, the
    domain and its reasons are the physics family's, exactly."""
    ev, ph = problem.evaluate(points), physics.evaluate(points)
    for out in REPLACED:
        expected = trained[out].model.predict(points)
        np.testing.assert_allclose(ev.outputs[out], expected, rtol=0, atol=1e-14 * np.abs(expected).max())
    np.testing.assert_array_equal(ev.F[:, 0], ev.outputs["tractive_efficiency"])
    for out in set(ph.outputs) - set(REPLACED):
        np.testing.assert_array_equal(ev.outputs[out], ph.outputs[out])
    # drawbar_pull >= 600 N is the first row, g = -(DP - 600)/600; sinkage <= 0.04 m the second
    np.testing.assert_allclose(ev.G[:, 0], -(ev.outputs["drawbar_pull"] - 600.0) / 600.0, rtol=1e-15)
    np.testing.assert_array_equal(ev.G[:, 1], ph.G[:, 1])
    outside = problem.evaluate(np.array([[3e5, 0.2]]))  # far beyond the wheel's load capacity
    assert outside.domain[0] > 0 and outside.reasons == physics.evaluate(np.array([[3e5, 0.2]])).reasons


def _symbolic_functions(problem: Problem) -> ca.Function:
    sym = problem.symbolic()
    return ca.Function("p", [sym.x], [sym.f, sym.g, ca.jacobian(sym.f, sym.x), ca.jacobian(sym.g, sym.x)])


def test_the_symbolic_form_equals_numpy_and_its_gradients_central_differences(problem, points):
    """Values: the MLP's CasADi expression is its NumPy forward pass in another order (rtol 1e-12, about
    1e4 ulp, the sum of a few tanh terms); the sinkage row is the physics' symbolic sinkage against its
    NumPy secant solve (rtol 1e-9, as the rigid-wheel family's own test). Gradients: central differences
    with steps h of 1e-4 of each variable's range; their truncation error is of order (1e-4)² relative
    (measured ≤ 2.1e-7), so rtol 1e-5; their round-off, with the secant's 1e-13 stopping test, is about
    1e-13 |f| / h, and the absolute floor 1e-9 |f| / h (|f| ~ 1 for the normalised constraint rows) only
    matters for a derivative near zero."""
    fn = _symbolic_functions(problem)
    steps = 1e-4 * (problem.upper - problem.lower)
    ev = problem.evaluate(points)
    for i, x in enumerate(points[::10]):
        f, g, df, dg = (np.array(v) for v in fn(x))
        np.testing.assert_allclose(f.ravel(), ev.F[10 * i], rtol=1e-12)
        np.testing.assert_allclose(g.ravel(), ev.G[10 * i], rtol=1e-9)
        for j, e in enumerate(np.diag(steps)):
            both = problem.evaluate(np.array([x + e, x - e]))
            fd_f = (both.F[0] - both.F[1]) / (2 * steps[j])
            fd_g = (both.G[0] - both.G[1]) / (2 * steps[j])
            np.testing.assert_allclose(df[:, j], fd_f, rtol=1e-5, atol=1e-9 * np.abs(f).max() / steps[j])
            np.testing.assert_allclose(dg[:, j], fd_g, rtol=1e-5, atol=1e-9 / steps[j])


def test_ipopt_solves_the_surrogate_problem_and_the_physics_confirms_its_optimum(problem, physics, trained):
    """IPOPT (exact CasADi derivatives of the MLPs) finds the surrogate optimum; evaluated on the physics,
    efficiency and pull differ from the surrogates' by at most 4 test RMSEs each. The test RMSE is the
    surrogate's root-mean-square error over new points of the box; 4 of them is the band a Gaussian error
    of that spread leaves with probability 6e-5, leaving room for the optimiser's pull toward points where
    the surrogate errs high (measured: 0.01 and 0.96 RMSE). The sinkage is the physics' in both."""
    result = solve(problem, load_preset("ipopt"), 0)
    assert result.status == "optimal"
    x = np.array([[result.x["load"], result.x["slip"]]])
    on_surrogate, on_physics = problem.evaluate(x), physics.evaluate(x)
    assert result.objectives["tractive_efficiency"] == pytest.approx(on_surrogate.F[0, 0], rel=1e-12)
    for out in REPLACED:
        tolerance = 4 * trained[out].scores.test.rmse
        assert abs(on_physics.outputs[out][0] - on_surrogate.outputs[out][0]) <= tolerance, out
    assert on_physics.outputs["drawbar_pull"][0] >= 600.0 - 4 * trained["drawbar_pull"].scores.test.rmse
    assert on_physics.outputs["sinkage"][0] <= 0.04 * (1 + 1e-8)


def test_a_fixed_parameter_input_is_broadcast_and_a_float_in_the_symbolic_form(physics):
    """A surrogate over load, slip and width, in a problem whose width is fixed (0.3 m): NumPy predicts on
    the width broadcast over the batch (a few ulp: another memory layout of the rows than the test's, so
    another SIMD summation order; measured 4e-16, tolerance 1e-14 of the scale); CasADi takes the width
    as a number (rtol 1e-12: ANFIS's CasADi expression against its NumPy forward pass)."""
    wide = Problem("te3", RigidWheel(), {k: v for k, v in physics.parameters.items() if k != "width"},
                   [*physics.variables, Variable("width", 0.25, 0.35)], physics.objectives)
    X = scaled(unit_points("sobol", 3, 64, seed=1), wide.lower, wide.upper)
    te = train(X, wide.evaluate(X).outputs["tractive_efficiency"], ("load", "slip", "width"),
               "tractive_efficiency", kinds=("anfis",), repeats=2).trained()
    problem = dataclasses.replace(physics, family=SurrogateModel(RigidWheel(), {"tractive_efficiency": te}))
    points = scaled(unit_points("halton", 2, 20, seed=2), physics.lower, physics.upper)
    expected = te.model.predict(np.column_stack([points, np.full(20, physics.parameters["width"])]))
    np.testing.assert_allclose(problem.evaluate(points).F[:, 0], expected, rtol=0,
                               atol=1e-14 * np.abs(expected).max())
    f = ca.Function("f", [problem.symbolic().x], [problem.symbolic().f])
    np.testing.assert_allclose(np.array(f(points.T)).ravel(), expected, rtol=1e-12)


class _Plane(Family):
    """A test family whose model must not run: every output has a surrogate."""

    name = "plane"
    description = "f = 2 a + 3 b + 1, g = a - b"
    parameters = (Parameter("a", 0.0), Parameter("b", 0.0))
    outputs = (Output("f"), Output("g"))

    def model(self, values):
        raise AssertionError("the base model ran although every output has a surrogate")


def test_with_every_output_replaced_the_base_model_does_not_run():
    """ANFIS reproduces a plane exactly (one plane per rule, Eq. 5.6), so the values are the plane's to
    round-off of the least squares (atol 1e-9 on values of order 10)."""
    X = scaled(unit_points("sobol", 2, 64, seed=3), [0.0, 0.0], [1.0, 2.0])
    planes = {"f": 2 * X[:, 0] + 3 * X[:, 1] + 1, "g": X[:, 0] - X[:, 1]}
    surrogates = {out: train(X, y, ("a", "b"), out, kinds=("anfis",), repeats=2).trained()
                  for out, y in planes.items()}
    problem = Problem("plane", SurrogateModel(_Plane(), surrogates), {},
                      [Variable("a", 0.0, 1.0), Variable("b", 0.0, 2.0)], [Objective("f"), Objective("g")])
    points = scaled(unit_points("halton", 2, 10, seed=4), [0.0, 0.0], [1.0, 2.0])
    ev = problem.evaluate(points)
    np.testing.assert_allclose(ev.F, np.column_stack([2 * points[:, 0] + 3 * points[:, 1] + 1,
                                                      points[:, 0] - points[:, 1]]), atol=1e-9)
    assert problem.symbolic().f.shape == (2, 1)


def test_a_non_finite_input_is_outside_the_domain_not_a_crash(problem):
    ev = problem.evaluate(np.array([[np.nan, 0.2], [3000.0, 0.2]]))
    assert ev.domain[0] > 0 and ev.domain[1] == 0
    assert np.isfinite(ev.outputs["tractive_efficiency"][1])


@pytest.mark.parametrize(("make", "message"), [
    (lambda t: {"efficiency": dataclasses.replace(t, output="efficiency")},
     "'efficiency' is not an output of rigid_wheel computed per candidate; allowed: drawbar_pull, torque"),
    (lambda t: {"tractive_efficiency": dataclasses.replace(t, inputs=("load", "speed"))},
     "input 'speed' of the surrogate of 'tractive_efficiency' is not a numeric parameter of rigid_wheel; "
     "allowed: radius, width, load"),
    (lambda t: {"tractive_efficiency": dataclasses.replace(t, inputs=("soil", "slip"))},
     "input 'soil' .* is not a numeric parameter"),
    (lambda t: {"torque": t}, r"surrogates\['torque'\]: allowed the TrainedSurrogate of output 'torque'"),
    (lambda t: {}, "no surrogates for rigid_wheel: allowed one or more"),
])
def test_bad_surrogates_are_refused_with_one_line(make, message, trained):
    with pytest.raises(ValueError, match=message) as exc:
        SurrogateModel(RigidWheel(), make(trained["tractive_efficiency"]))
    assert "\n" not in str(exc.value)


def test_a_per_design_output_and_a_control_family_are_refused(trained):
    te = trained["tractive_efficiency"]
    with pytest.raises(ValueError, match="'heave_frequency' is not an output of full_car_ride computed per"):
        SurrogateModel(FAMILIES["full_car_ride"](), {"heave_frequency": dataclasses.replace(
            te, output="heave_frequency")})
    control = next(cls for cls in FAMILIES.values() if issubclass(cls, ControlFamily))
    with pytest.raises(ValueError, match="allowed a plain family instance, not a control or estimation"):
        SurrogateModel(control(), {"tractive_efficiency": te})
