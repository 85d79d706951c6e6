"""Distance of a front to the reference (ε-constraint) front: GD and IGD on fronts where both are known in
closed form, and in the report statistics, in the hypervolume's normalised space."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.problems.base import Family, Objective, Output, Parameter, Problem, Variable
from workbench.report.statistics import (
    comparison_table,
    generational_distance,
    inverted_generational_distance,
    run_front_distances,
    run_table,
)
from workbench.result import Result


class Unused(Family):
    """Statistics read results only; the model is never evaluated."""

    name = "unused"
    description = "no model"
    parameters = (Parameter("x", 0.0),)
    outputs = (Output("f"), Output("g"), Output("h"))


def problem(*senses: str) -> Problem:
    names = ["f", "g", "h"][:len(senses)]
    return Problem("p", Unused(), {"x": 0.0}, [Variable("x", 0.0, 1.0)],
                   [Objective(n, s) for n, s in zip(names, senses, strict=True)])


def front_run(solver: str, seed: int, points: np.ndarray, names: str = "fg") -> Result:
    """A run whose Pareto front has the raw objective values ``points``."""
    pareto = [{"x": {"x": 0.0}, "objectives": {n: float(v) for n, v in zip(names, p, strict=True)}}
              for p in points]
    return Result("p", "", solver, "", seed, "optimal" if len(points) else "failed", pareto=pareto)


def quarter_circle(radius: float, n: int = 7) -> np.ndarray:
    theta = np.linspace(0.0, np.pi / 2, n)
    return radius * np.column_stack([np.cos(theta), np.sin(theta)])


@pytest.mark.parametrize("radius", [0.9, 1.0, 1.25])
def test_a_concentric_front_is_its_radial_offset_away(radius):
    """Points at the reference's angles on a circle of radius ρ: the nearest reference point of each is the
    one at its own angle, ``|ρ u_θ − u_φ|² = ρ² + 1 − 2ρ cos(θ − φ)`` being least at ``φ = θ``; so GD = IGD
    = ``|ρ − 1|`` exactly, whatever the spacing (round-off only)."""
    R, A = quarter_circle(1.0), quarter_circle(radius)
    assert generational_distance(A, R) == pytest.approx(abs(radius - 1.0), abs=1e-15)
    assert inverted_generational_distance(A, R) == pytest.approx(abs(radius - 1.0), abs=1e-15)


def test_a_subset_has_no_gd_and_the_igd_of_the_points_it_leaves_out():
    """Every other point of five on the line f + g = 1 (spacing √2/4): GD = 0 (each point is a reference
    point), IGD = the two left-out points' distance √2/4 to a neighbour, averaged over five: √2/10; a
    single point at one end of the line: IGD = (0 + 1 + 2 + 3 + 4) (√2/4) / 5 = √2/2."""
    t = np.linspace(0.0, 1.0, 5)
    R = np.column_stack([t, 1.0 - t])
    assert generational_distance(R[::2], R) == 0.0
    assert inverted_generational_distance(R[::2], R) == pytest.approx(np.sqrt(2) / 10, rel=1e-15)
    assert inverted_generational_distance(R[:1], R) == pytest.approx(np.sqrt(2) / 2, rel=1e-15)
    assert generational_distance(R[:1], R) == 0.0


def test_a_front_on_a_sphere_of_another_radius_in_three_objectives():
    """The 3-D form of the concentric test: Das–Dennis points of the octant projected on spheres of radii 1
    and ρ (the same directions): GD = IGD = |ρ − 1|."""
    from workbench.solvers.pymoo_solvers import reference_directions

    d = reference_directions(28, 3)
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    assert generational_distance(1.1 * u, u) == pytest.approx(0.1, rel=1e-12)
    assert inverted_generational_distance(0.8 * u, u) == pytest.approx(0.2, rel=1e-12)


def test_empty_or_mismatched_fronts_are_refused():
    with pytest.raises(ValueError, match="allowed non-empty"):
        generational_distance(np.zeros((0, 2)), np.ones((3, 2)))
    with pytest.raises(ValueError, match="the same number of objectives"):
        inverted_generational_distance(np.ones((2, 3)), np.ones((3, 2)))


def test_report_distances_are_measured_in_the_hypervolumes_normalised_space():
    """f minimised, g maximised, written as raw values f = 10 m1 + 2, g = 3 − 4 m2 of minimisation points
    m. The reference (ipopt) front is the line m1 + m2 = 1 at five points, an NSGA-II front is the same
    points shifted by δ = 0.1 along (1, 1); together they span ideal (0, 0) and nadir (1.1, 1.1), so in the
    normalised space the shift is δ√2 / 1.1 for every point and GD = IGD = 0.1√2/1.1 (the nearest
    reference point of each shifted point is its own: the spacing is √2/4 > 2 δ√2). The reference's own
    distances are 0; a run without a front has none; without a reference run nothing is measured."""
    def raw(m: np.ndarray) -> np.ndarray:
        return np.column_stack([10 * m[:, 0] + 2, 3 - 4 * m[:, 1]])

    t = np.linspace(0.0, 1.0, 5)
    line = np.column_stack([t, 1.0 - t])
    p = problem("min", "max")
    results = [front_run("ipopt", 0, raw(line)), front_run("nsga2", 0, raw(line + 0.1)),
               front_run("nsga2", 1, np.zeros((0, 2)))]
    expected = 0.1 * np.sqrt(2) / 1.1
    d = run_front_distances(p, results)
    assert d[0] == {"igd": 0.0, "gd": 0.0} and d[2] == {"igd": None, "gd": None}
    # two coordinates scaled by 1.1 and subtracted: round-off
    assert d[1]["igd"] == pytest.approx(expected, rel=1e-12)
    assert d[1]["gd"] == pytest.approx(expected, rel=1e-12)
    rows = run_table(p, results)
    assert rows[1]["igd"] == d[1]["igd"] and rows[1]["gd"] == d[1]["gd"]
    ipopt, nsga2 = comparison_table(p, results)
    assert nsga2["igd_median"] == pytest.approx(expected) and nsga2["igd_best"] == pytest.approx(expected)
    assert nsga2["gd_median"] == pytest.approx(expected) and ipopt["igd_best"] == 0.0
    assert run_front_distances(p, results, reference_solver="slsqp")[1] == {"igd": None, "gd": None}


def test_the_reference_is_the_best_ipopt_run_by_hypervolume():
    """Two ipopt runs: the one dominating more is the reference, so its distances are 0 and the other's are
    not (a front shifted by (0.2, 0.2) in normalised units: nadir 1.2, shift 0.2√2/1.2 per point)."""
    t = np.linspace(0.0, 1.0, 3)
    line = np.column_stack([t, 1.0 - t])
    p = problem("min", "min")
    results = [front_run("ipopt", 0, line + 0.2), front_run("ipopt", 1, line)]
    d = run_front_distances(p, results)
    assert d[1] == {"igd": 0.0, "gd": 0.0}
    assert d[0]["gd"] == pytest.approx(0.2 * np.sqrt(2) / 1.2, rel=1e-12)
