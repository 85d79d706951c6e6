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

from workbench.models import backend as bk
from workbench.problems.base import ControlFamily, EstimatorFamily, Family, Output, Parameter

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
