"""Problem families and the registry that ``spec`` resolves ``family = ...`` against.

Every :class:`Family` subclass with a ``name`` defined in a module of this
package is registered: a new book topic adds a module here and nothing else.
"""

from __future__ import annotations

import importlib
import pkgutil

from workbench.problems.base import (
    Constraint,
    Evaluation,
    Family,
    Objective,
    Output,
    Parameter,
    Problem,
    Variable,
)


def _discover() -> dict[str, type[Family]]:
    for info in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{info.name}")
    found: dict[str, type[Family]] = {}
    stack = list(Family.__subclasses__())
    while stack:
        cls = stack.pop()
        stack.extend(cls.__subclasses__())
        if cls.__module__.startswith(f"{__name__}.") and "name" in vars(cls):
            if cls.name in found and found[cls.name] is not cls:
                raise RuntimeError(f"two problem families are named {cls.name!r}")
            found[cls.name] = cls
    return dict(sorted(found.items()))


FAMILIES: dict[str, type[Family]] = _discover()

__all__ = ["FAMILIES", "Constraint", "Evaluation", "Family", "Objective", "Output", "Parameter",
           "Problem", "Variable"]
