"""Shared checks for problem families."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from workbench.problems.base import Problem


def assert_symbolic_matches(problem: Problem, X: np.ndarray, steps: np.ndarray | None = None,
                            rtol: float = 1e-9, atol: float = 1e-12, grad_rtol: float = 1e-5) -> None:
    """The CasADi form equals the NumPy evaluation at every row of ``X``, and (given
    finite-difference ``steps`` per variable) its exact gradient matches central differences."""
    import casadi as ca

    ev = problem.evaluate(X)
    sym = problem.symbolic()
    fn = ca.Function("p", [sym.x], [sym.f, sym.g, ca.jacobian(sym.f[0], sym.x)])
    for i, x in enumerate(np.atleast_2d(X)):
        f, g, jac = (np.asarray(v).ravel() for v in fn(x))
        np.testing.assert_allclose(f, ev.F[i], rtol=rtol)
        np.testing.assert_allclose(g, ev.G[i], rtol=rtol, atol=atol)
        if steps is not None:
            fd = [(problem.evaluate(x + e).F[0, 0] - problem.evaluate(x - e).F[0, 0]) / (2 * e.sum())
                  for e in np.diag(steps)]
            np.testing.assert_allclose(jac, fd, rtol=grad_rtol)


def design_section_of(spec: Path, presets: Sequence[str]) -> tuple[Problem, list[Any], Any]:
    """The problem of ``spec``, one seed-0 run of each catalogue preset (``solvers/NAME.toml``, no CLI) and
    the family's design section of those runs."""
    from workbench.solvers import solve
    from workbench.spec import load_preset, load_spec

    problem = load_spec(spec).build()
    catalogue = Path(__file__).resolve().parents[2] / "solvers"
    results = [solve(problem, load_preset(catalogue / f"{name}.toml"), 0) for name in presets]
    return problem, results, problem.family.design_section(problem, results)
