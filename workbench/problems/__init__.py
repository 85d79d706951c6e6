"""Problem families and the registry that ``spec`` resolves ``family = ...`` against."""

from __future__ import annotations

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
from workbench.problems.quarter_car import QuarterCarRide

FAMILIES: dict[str, type[Family]] = {f.name: f for f in (QuarterCarRide,)}

__all__ = ["FAMILIES", "Constraint", "Evaluation", "Family", "Objective", "Output", "Parameter",
           "Problem", "Variable"]
