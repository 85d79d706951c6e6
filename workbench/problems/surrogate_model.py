"""A family whose outputs are, in part or in whole, fitted surrogates of another family's.

:class:`SurrogateModel` wraps an instance ``base`` of a family and a mapping of output names to
:class:`~workbench.surrogates.io.TrainedSurrogate`: a problem over it has the base's parameters and
outputs, so the base family's spec (variables, objectives, constraints) reads the same, but each output
the mapping names is the surrogate's prediction at the surrogate's inputs — NumPy ``predict`` on the
input columns stacked side by side (a fixed parameter broadcast over the batch) when the problem is
evaluated, the CasADi ``expression`` of the input scalars when a gradient solver asks for the symbolic
form — and every other output is the base model's. The domain check is the base's: a surrogate adds
none (outside the ranges it was trained on it extrapolates). An optimum found on the surrogates is
verified by evaluating the same point on a problem over ``base``.

Data-driven models standing in for a physics model in an optimisation, and checking their optimum on
the physics, is the book's Sec. 5.3 approach (a neural model of tractive efficiency optimised by
metaheuristics); here any family and any of the surrogate kinds can be combined.

This is not a catalogue family: it is built around a base instance, never from a spec by name. Its
``name`` (the base's), ``parameters`` and ``outputs`` are instance attributes, so the registry of
:mod:`workbench.problems`, which lists the ``Family`` subclasses whose class body defines ``name``,
does not list it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.figures import ContourPlot, Figure, MatrixTable
from workbench.models import backend as bk
from workbench.problems.base import ControlFamily, EstimatorFamily, Family, Output, Parameter, Problem

# the surrogate models (OSQP, SciPy's optimisers) are imported when one is wrapped, not with the catalogue
if TYPE_CHECKING:
    from workbench.surrogates.io import TrainedSurrogate

__all__ = ["SurrogateModel"]


class SurrogateModel(Family):
    """``base`` with the outputs named in ``surrogates`` replaced by their surrogates' predictions.

    Parameters
    ----------
    base
        The family the surrogates were trained on (a plain family: the designs of a control family and
        the estimates of an estimation family are measured on its physics, not per candidate).
    surrogates
        Output name to the :class:`~workbench.surrogates.io.TrainedSurrogate` of that output; one or
        more, each output computed once per candidate (not ``per_design``), each surrogate input a
        numeric parameter of ``base``.

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    """

    def __init__(self, base: Family, surrogates: Mapping[str, TrainedSurrogate]):
        from workbench.surrogates.io import TrainedSurrogate

        if not isinstance(base, Family) or isinstance(base, ControlFamily | EstimatorFamily):
            raise ValueError(f"base {getattr(base, 'name', base)!r}: allowed a plain family instance, not a "
                             f"control or estimation family")
        if not surrogates:
            raise ValueError(f"no surrogates for {base.name}: allowed one or more, output name to its "
                             f"TrainedSurrogate")
        outputs = {o.name: o for o in base.outputs}
        numeric = [p.name for p in base.parameters if not (p.choices or p.parse or p.file)]
        for name, trained in surrogates.items():
            if not isinstance(trained, TrainedSurrogate) or trained.output != name:
                raise ValueError(f"surrogates[{name!r}]: allowed the TrainedSurrogate of output {name!r}")
            if name not in outputs or outputs[name].per_design:
                allowed = ", ".join(o.name for o in base.outputs if not o.per_design)
                raise ValueError(f"{name!r} is not an output of {base.name} computed per candidate; "
                                 f"allowed: {allowed}")
            for p in trained.inputs:
                if p not in numeric:
                    raise ValueError(f"input {p!r} of the surrogate of {name!r} is not a numeric parameter "
                                     f"of {base.name}; allowed: {', '.join(numeric)}")
        self.base = base
        self.surrogates: dict[str, TrainedSurrogate] = dict(surrogates)
        self.name = base.name
        self.description = (f"{base.description} (surrogates: "
                            + ", ".join(f"{o} by {t.kind}" for o, t in self.surrogates.items()) + ")")
        self.equations = base.equations
        self.variables_optional = base.variables_optional
        self.parameters = base.parameters
        self.outputs = base.outputs

    def model(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """The base model's outputs with the surrogates' in their place (the base model is not run when
        the surrogates replace every output)."""
        replaced = {name: _prediction(t, [values[p] for p in t.inputs])
                    for name, t in self.surrogates.items()}
        out = replaced if len(replaced) == len(self.outputs) else dict(self.base.model(values)) | replaced
        return {o.name: out[o.name] for o in self.outputs if o.name in out}

    def domain(self, values: Mapping[str, Any], n: int,
               outputs: Mapping[str, np.ndarray]) -> tuple[np.ndarray, list[str | None]]:
        """The base family's domain check."""
        return self.base.domain(values, n, outputs)

    def validate(self, parameters: Mapping[str, Any], variables: Sequence[str]) -> None:
        """The base family's check of parameters and decision variables."""
        self.base.validate(parameters, variables)

    def figures(self, problem: Problem, x_best: Mapping[str, float]) -> list[Figure]:
        """The optimum found on the surrogates verified on the physics (:func:`verify`)."""
        return verify(problem, x_best)

    # Family.parameter and Family.output are class methods over class attributes; these are the base's
    def parameter(self, name: str) -> Parameter:
        return self.base.parameter(name)

    def output(self, name: str) -> Output:
        return self.base.output(name)


def _prediction(trained: TrainedSurrogate, x: list[Any]) -> Any:
    """The surrogate at input values ``x`` (one per input): its CasADi expression when any is symbolic;
    else its predictions at the inputs broadcast together, in their shape (NaN where an input is not
    finite, which the problem then reports as outside the domain)."""
    if bk.is_symbolic(*x):
        return trained.model.expression(list(x))
    columns = np.broadcast_arrays(*[np.asarray(v, dtype=float) for v in x])
    X = np.stack([c.ravel() for c in columns], axis=1)
    finite = np.all(np.isfinite(X), axis=1)
    y = np.full(X.shape[0], np.nan)
    if finite.any():
        y[finite] = trained.model.predict(X[finite])
    return y.reshape(columns[0].shape)[()]


def verify(problem: Problem, x_best: Mapping[str, float]) -> list[Figure]:
    """The surrogate optimum ``x_best`` of ``problem`` (over a :class:`SurrogateModel`) on the physics:
    a table of each surrogate output predicted and computed by the base model, the error in units of
    the surrogate's own test RMSE, and the same at the optimum of the physics problem (IPOPT, its
    seeded starts), with what optimising the surrogate cost on the physics; then where the first
    objective's surrogate misleads: its error over the plane of the first two variables."""
    from dataclasses import replace

    from workbench.solvers import solve
    from workbench.spec import load_preset

    family: SurrogateModel = problem.family  # type: ignore[assignment]
    physics = replace(problem, family=family.base)
    found = solve(physics, load_preset("ipopt"), 0)
    designs = {"surrogate optimum": dict(x_best)}
    if found.ok:
        designs["physics optimum"] = dict(found.x)
    rows, labels = [], []
    for label, x in designs.items():
        on_surrogate = problem.evaluate_point(x).outputs
        on_physics = physics.evaluate_point(x).outputs
        for name, trained in family.surrogates.items():
            s, p = float(on_surrogate[name][0]), float(on_physics[name][0])
            rows.append((s, p, s - p, (s - p) / trained.scores.test.rmse))
            labels.append(f"{name} at the {label}")
    objective = problem.objectives[0]
    caption = ("The optimum found on the surrogates, on the physics: each surrogate output as predicted and "
               "as the model computes it, the error, and the error in units of the surrogate's test RMSE")
    if "physics optimum" in designs:
        at_s = float(physics.evaluate_point(designs["surrogate optimum"]).outputs[objective.name][0])
        at_p = float(physics.evaluate_point(designs["physics optimum"]).outputs[objective.name][0])
        loss = -objective.sign * (at_p - at_s) / abs(at_p) * 100.0
        caption += (f"; beside it, the physics problem's own optimum (IPOPT): the surrogate optimum gives "
                    f"{loss:.3g} % of {objective.name} away on the physics")
    table = MatrixTable(caption + ".", tuple(labels), ("surrogate", "physics", "error", "error / test RMSE"),
                        tuple(rows))
    figures: list[Figure] = [table]
    if objective.name in family.surrogates and problem.n_var >= 2:
        figures.append(_misleads(problem, physics, x_best, designs.get("physics optimum")))
    return figures


def _misleads(problem: Problem, physics: Problem, x_best: Mapping[str, float],
              x_physics: Mapping[str, float] | None, points: int = 60) -> ContourPlot:
    """The first objective's surrogate error over the first two variables, the others at ``x_best``."""
    vi, vj = problem.variables[0], problem.variables[1]
    gx, gy = np.linspace(vi.lower, vi.upper, points), np.linspace(vj.lower, vj.upper, points)
    X = np.tile([x_best[v.name] for v in problem.variables], (points * points, 1))
    X[:, 0], X[:, 1] = np.tile(gx, points), np.repeat(gy, points)
    name = problem.objectives[0].name
    surrogate, truth = problem.evaluate(X), physics.evaluate(X)
    inside = (truth.domain <= 0).reshape(points, points)
    error = np.where(inside, (surrogate.outputs[name] - truth.outputs[name]).reshape(points, points), np.nan)
    marks = {"surrogate optimum": (x_best[vi.name], x_best[vj.name])}
    if x_physics is not None:
        marks["physics optimum"] = (x_physics[vi.name], x_physics[vj.name])
    unit = problem.family.output(name).unit or "1"
    return ContourPlot(f"Where the surrogate of {name} misleads: its prediction minus the physics over "
                       f"{vi.name} and {vj.name}, the other variables at the surrogate optimum; grey hatched "
                       "where the physics is infeasible.", gx, gy, error,
                       truth.feasible.reshape(points, points),
                       xlabel=f"{vi.name} ({vi.unit or '1'})", ylabel=f"{vj.name} ({vj.unit or '1'})",
                       zlabel=f"error in {name} ({unit})", points=marks)
