"""Small test families with closed-form answers, written for NumPy and CasADi alike.

Each fixture is a Problem whose optimum (or Pareto front) is known in closed
form, so the solver tests compare numbers with an independent reference.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

from workbench.problems.base import (
    Constraint,
    Family,
    Objective,
    Output,
    Parameter,
    Problem,
    Variable,
)


class Quadratic(Family):
    """``x² + y²`` and ``(x - 2)² + y²``, their sum of coordinates ``x + y``."""

    name = "test_quadratic"
    description = "two paraboloids and a linear function"
    parameters = (Parameter("x", 0.0), Parameter("y", 0.0))
    outputs = (Output("f1"), Output("f2"), Output("s"), Output("r2"))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        x, y = values["x"], values["y"]
        return {"f1": x**2 + y**2, "f2": (x - 2) ** 2 + y**2, "s": x + y, "r2": x**2 + y**2}


class Rosenbrock(Family):
    """``100 (y - x²)² + (1 - x)²`` and the squared radius."""

    name = "test_rosenbrock"
    description = "Rosenbrock's banana"
    parameters = (Parameter("x", 0.0), Parameter("y", 0.0))
    outputs = (Output("f"), Output("r2"))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        x, y = values["x"], values["y"]
        return {"f": 100 * (y - x**2) ** 2 + (1 - x) ** 2, "r2": x**2 + y**2}


class SquareRoot(Family):
    """``(√x - 1)² + y²``: NaN for ``x < 0`` (outside its domain) in both back ends."""

    name = "test_sqrt"
    description = "a model that is not defined for x < 0"
    parameters = (Parameter("x", 0.0), Parameter("y", 0.0))
    outputs = (Output("f"), Output("c"))

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        x, y = values["x"], values["y"]
        return {"f": (x**0.5 - 1) ** 2 + y**2, "c": x**0.5 + y}


class NumpyOnly(Quadratic):
    """The quadratic family without a CasADi form."""

    name = "test_numpy_only"

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        if not isinstance(values["x"], np.ndarray):
            raise NotImplementedError("this family is NumPy only")
        return super().model(values)


def _box(lo: float, hi: float, lo_y: float | None = None, hi_y: float | None = None):
    return [Variable("x", lo, hi), Variable("y", lo if lo_y is None else lo_y,
                                             hi if hi_y is None else hi_y)]


@pytest.fixture
def circle() -> Problem:
    """min x² + y² s.t. x + y >= 1 on [-2, 2]²: (0.5, 0.5), f = 0.5, multiplier 1."""
    return Problem("circle", Quadratic(), {}, _box(-2, 2), [Objective("f1")],
                   [Constraint("s", lower=1.0)])


@pytest.fixture
def maximise_on_disk() -> Problem:
    """max x + y s.t. x² + y² <= 1 on [-2, 2]²: (1/√2, 1/√2), value √2."""
    return Problem("disk", Quadratic(), {}, _box(-2, 2), [Objective("s", sense="max")],
                   [Constraint("r2", upper=1.0)])


@pytest.fixture
def on_circle() -> Problem:
    """min x + y s.t. x² + y² == 2 on [-2, 2]²: (-1, -1), f = -2, multiplier 1."""
    return Problem("on_circle", Quadratic(), {}, _box(-2, 2), [Objective("s")],
                   [Constraint("r2", equal=2.0)])


@pytest.fixture
def rosenbrock() -> Problem:
    """Unconstrained Rosenbrock on [-2, 2] x [-1, 3]: (1, 1), f = 0."""
    return Problem("rosenbrock", Rosenbrock(), {}, _box(-2, 2, -1, 3), [Objective("f")])


@pytest.fixture
def rosenbrock_bound() -> Problem:
    """Rosenbrock with x <= 0.5: (0.5, 0.25), f = 0.25, bound multiplier 1 (x units)."""
    return Problem("rosenbrock_bound", Rosenbrock(), {}, _box(-2, 0.5, -1, 3), [Objective("f")])


@pytest.fixture
def rosenbrock_disk() -> Problem:
    """Rosenbrock in the unit disk: no closed form; IPOPT and SLSQP must agree."""
    return Problem("rosenbrock_disk", Rosenbrock(), {}, _box(-1.5, 1.5),
                   [Objective("f")], [Constraint("r2", upper=1.0)])


@pytest.fixture
def biobjective() -> Problem:
    """min (x² + y², (x-2)² + y²) on [-1, 3] x [-1, 1]: front f2 = (2 - √f1)², 0 <= f1 <= 4."""
    return Problem("biobjective", Quadratic(), {}, _box(-1, 3, -1, 1),
                   [Objective("f1"), Objective("f2")])


@pytest.fixture
def sqrt_problem() -> Problem:
    """min (√x - 1)² + y² s.t. √x + y <= 2 on [-1, 2] x [-1, 1]: (1, 0); NaN for x < 0."""
    return Problem("sqrt", SquareRoot(), {}, _box(-1, 2, -1, 1), [Objective("f")],
                   [Constraint("c", upper=2.0)])


@pytest.fixture
def numpy_only() -> Problem:
    """The circle problem over a family without a CasADi form."""
    return Problem("numpy_only", NumpyOnly(), {}, _box(-2, 2), [Objective("f1")],
                   [Constraint("s", lower=1.0)])


@pytest.fixture
def impossible() -> Problem:
    """x + y >= 10 on [-2, 2]²: infeasible; the least infeasible point is (2, 2)."""
    return Problem("impossible", Quadratic(), {}, _box(-2, 2), [Objective("f1")],
                   [Constraint("s", lower=10.0)])


def _front_hypervolume(F: np.ndarray, reference: np.ndarray) -> float:
    """Exact 2-D hypervolume of a minimisation front (independent of pymoo)."""
    F = np.asarray(F, dtype=float)
    F = F[(F < reference).all(axis=1)]
    F = F[np.argsort(F[:, 0])]
    volume, y = 0.0, reference[1]
    for f1, f2 in F:
        if f2 < y:
            volume += (reference[0] - f1) * (y - f2)
            y = f2
    return volume


@pytest.fixture
def analytic_hv() -> float:
    """Hypervolume of the continuous front f2 = (2 - √f1)², 0 <= f1 <= 4, up to (4.4, 4.4).

    ``4.4² - ∫₀⁴ (2 - √a)² da = 19.36 - 8/3``.
    """
    return 4.4**2 - 8.0 / 3.0


@pytest.fixture
def hypervolume_2d():
    """``hv(F, reference)``: exact 2-D hypervolume by sweeping the sorted front."""
    return _front_hypervolume
