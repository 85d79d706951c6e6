"""Solver presets and the registry every solver adapter joins.

A preset (``solvers/*.toml``) names an algorithm and its options; an adapter is
a function ``run(problem, preset, seed) -> Result`` registered under the
algorithm's name with :func:`register`. :func:`solve` is the one entry point.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from workbench.problems.base import Problem
from workbench.result import Result


@dataclass(frozen=True)
class SolverPreset:
    """How to solve: an algorithm, its options and an evaluation budget."""

    name: str
    algorithm: str
    description: str = ""
    budget: int = 5000  # maximum model evaluations (points evaluated)
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def sha256(self) -> str:
        body = {"algorithm": self.algorithm, "budget": self.budget, "options": self.options}
        return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()

    def with_budget(self, budget: int | None) -> SolverPreset:
        return self if budget is None else replace(self, budget=int(budget))


Adapter = Callable[[Problem, SolverPreset, int], Result]
ALGORITHMS: dict[str, tuple[Adapter, str, bool]] = {}  # name -> (adapter, description, multi-objective)


def register(name: str, description: str, multi_objective: bool = False) -> Callable[[Adapter], Adapter]:
    """Decorator: make an adapter available as ``algorithm = name`` in presets."""

    def wrap(fn: Adapter) -> Adapter:
        ALGORITHMS[name] = (fn, description, multi_objective)
        return fn

    return wrap


def make_result(problem: Problem, preset: SolverPreset, seed: int, *, x: Any, status: str,
                n_evaluations: int, history: list[list[float]],
                certificate: dict[str, Any] | None = None, message: str = "",
                pareto_X: Any = None) -> Result:
    """Build a Result at ``x`` (array, length n_var), evaluating it once more for outputs.

    For multi-objective runs pass ``pareto_X`` (``(m, n_var)``); ``x`` may then
    be None. Every adapter finishes through here so results look alike.
    """
    import numpy as np

    from workbench import __version__

    res = Result(problem=problem.name, spec_sha256=problem.spec_sha256, solver=preset.name,
                 preset_sha256=preset.sha256, seed=int(seed), status=status,  # type: ignore[arg-type]
                 n_evaluations=int(n_evaluations), history=[[float(a), float(b)] for a, b in history],
                 certificate=dict(certificate or {}), message=message,
                 workbench_version=__version__)
    if x is not None:
        x = np.asarray(x, dtype=float).ravel()
        ev = problem.evaluate(x[None, :])
        res.x = problem.as_dict(x)
        res.objectives = {o.name: float(ev.F[0, j]) for j, o in enumerate(problem.objectives)}
        res.outputs = {k: float(v[0]) for k, v in ev.outputs.items()}
        res.constraints = problem.active(res.x)
        if ev.domain[0] > 0:
            res.status = "infeasible"
            res.message = (message + "; " if message else "") + (ev.reasons[0] or "outside domain")
    if pareto_X is not None:
        P = np.atleast_2d(np.asarray(pareto_X, dtype=float))
        ev = problem.evaluate(P)
        order = np.argsort(ev.F[:, 0])
        res.pareto = [{"x": problem.as_dict(P[i]),
                       "objectives": {o.name: float(ev.F[i, j]) for j, o in enumerate(problem.objectives)}}
                      for i in order]
    return res
