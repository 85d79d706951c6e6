"""NSGA-III (``pymoo.nsga3``): the points stock pymoo's NSGA3 evaluates, DTLZ2's unit-sphere front, the
Das–Dennis directions it is sized by, and the refusal of a single objective."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga3 import NSGA3
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM

from tests.solvers.pymoo_checks import evaluated_batches, one_round
from workbench.models import backend as bk
from workbench.problems.base import Family, Objective, Output, Parameter, Problem, Variable
from workbench.solvers import SolverPreset, solve
from workbench.solvers.pymoo_solvers import ArrayNSGA3, reference_directions

N_VAR = 7  # DTLZ2 with three objectives and k = 5 distance variables (Deb et al. 2005 use k = 10)


class DTLZ2(Family):
    """DTLZ2 (Deb, Thiele, Laumanns & Zitzler 2005, "Scalable test problems for evolutionary multiobjective
    optimization"), three objectives: ``f = (1 + g) (cos θ1 cos θ2, cos θ1 sin θ2, sin θ1)`` with
    ``θ_i = x_i π/2`` and ``g = Σ_{i>2} (x_i − 1/2)²``; every point has ``|f| = 1 + g``, so the front
    (``g = 0``) is the unit sphere's positive octant."""

    name = "test_dtlz2"
    description = "DTLZ2, three objectives"
    parameters = tuple(Parameter(f"x{i}", 0.5) for i in range(N_VAR))
    outputs = (Output("f1"), Output("f2"), Output("f3"), Output("g"))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        x = [values[f"x{i}"] for i in range(N_VAR)]
        g = sum((xi - 0.5) ** 2 for xi in x[2:])
        t1, t2 = x[0] * np.pi / 2, x[1] * np.pi / 2
        return {"f1": (1 + g) * bk.cos(t1) * bk.cos(t2), "f2": (1 + g) * bk.cos(t1) * bk.sin(t2),
                "f3": (1 + g) * bk.sin(t1), "g": g}


@pytest.fixture
def dtlz2() -> Problem:
    return Problem("dtlz2", DTLZ2(), {}, [Variable(f"x{i}", 0.0, 1.0) for i in range(N_VAR)],
                   [Objective("f1"), Objective("f2"), Objective("f3")])


def preset(budget: int, **options: Any) -> SolverPreset:
    return SolverPreset("nsga3", "pymoo.nsga3", budget=budget, options=options)


@pytest.mark.parametrize(("pop_size", "n_obj", "partitions"), [(100, 3, 12), (91, 3, 12), (90, 3, 11),
                                                               (100, 2, 99), (3, 3, 1), (50, 4, 4)])
def test_reference_directions_are_the_largest_das_dennis_set_that_fits(pop_size, n_obj, partitions):
    """``C(p + M − 1, M − 1)`` directions for ``p`` partitions, the largest ``p`` that fits in ``pop_size``
    (at least one): each row on the simplex, on the lattice of step ``1/p``."""
    dirs = reference_directions(pop_size, n_obj)
    assert dirs.shape == (math.comb(partitions + n_obj - 1, n_obj - 1), n_obj)
    assert len(dirs) <= pop_size or partitions == 1
    assert math.comb(partitions + n_obj, n_obj - 1) > pop_size
    np.testing.assert_allclose(dirs.sum(axis=1), 1.0, atol=1e-12)  # on the simplex: round-off only
    np.testing.assert_allclose(dirs * partitions, np.round(dirs * partitions), atol=1e-9)


def test_the_array_algorithm_evaluates_the_points_stock_pymoo_nsga3_does(dtlz2):
    """Stock ``NSGA3`` with one mating round (duplicates dropped, not refilled: see the module docstring of
    ``pymoo_solvers``) and ours: the same operators and random numbers in the same order, so the same points,
    bit for bit, generation after generation (the survival's niching draws random numbers too)."""
    dirs = reference_directions(24, 3)

    def variation() -> dict[str, Any]:
        return {"crossover": SBX(prob=1.0, eta=30.0), "mutation": PM(eta=20.0)}

    for seed in (0, 1):
        expected = evaluated_batches(dtlz2, one_round(NSGA3(dirs, pop_size=24, **variation())), seed, 600)
        got = evaluated_batches(dtlz2, ArrayNSGA3(24, dirs, **variation()), seed, 600)
        assert len(got) == len(expected) > 5
        for a, b in zip(expected, got, strict=True):
            np.testing.assert_array_equal(b, a)


@pytest.mark.parametrize("seed", [0, 1])
def test_nsga3_finds_dtlz2s_unit_sphere(dtlz2, seed):
    """After 100 generations of 92 points (91 directions) every front point lies on the unit sphere,
    ``|f| − 1 = g >= 0``, and the front covers the octant: each Das–Dennis direction, projected on the sphere,
    has a front point near it (a front clustered in part of the octant fails)."""
    r = solve(dtlz2, preset(9200, pop_size=92), seed=seed)
    assert r.status == "feasible"
    F = np.array([[p["objectives"][f"f{i}"] for i in (1, 2, 3)] for p in r.pareto])
    excess = np.linalg.norm(F, axis=1) - 1.0
    # measured (seeds 0, 1): median g 6e-4 and 1e-3, largest 5e-3 and 1.6e-2. A uniform random point has
    # E[g] = 5/12 = 0.42: a median of 5e-3 and a largest of 0.05 are 80 and 8 times below it, and fail a run
    # that has not converged onto the sphere
    assert len(F) >= 80 and np.all(excess >= -1e-12)  # |f| = 1 + g, g >= 0: round-off only below 1
    assert np.median(excess) <= 5e-3 and excess.max() <= 0.05, (np.median(excess), excess.max())
    targets = reference_directions(92, 3)
    targets = targets / np.linalg.norm(targets, axis=1, keepdims=True)
    nearest = np.linalg.norm(targets[:, None, :] - F[None, :, :], axis=2).min(axis=1)
    # measured 0.024 and 0.026; neighbouring directions are 0.09-0.20 apart on the sphere, so 0.06 (under
    # the spacing's smallest two-thirds) leaves no direction without a point of its own nearby
    assert nearest.max() <= 0.06, nearest.max()


def test_nsga3_refuses_a_single_objective(dtlz2):
    """Before a study runs (the algorithm's precheck), and as a failed run through ``solve``."""
    from workbench.solvers import ALGORITHMS

    single = dtlz2.with_objectives([Objective("f1")])
    with pytest.raises(ValueError, match="NSGA-III needs two or more objectives"):
        ALGORITHMS["pymoo.nsga3"].precheck(single, {"pop_size": 100})
    r = solve(single, preset(500), seed=0)
    assert r.status == "failed" and "NSGA-III needs two or more objectives" in r.message
