"""Argument checks shared by the models: a number (or NumPy batch) within its domain, or one line.

Every model validates its own arguments where they are declared (``docs/extending.md``); these are
the checks they share, so a non-finite or non-physical value gives the same kind of message
everywhere: ``ValueError("<name> = <value> is not allowed (allowed: finite, <domain>)")``. CasADi
symbols pass unchecked (their values are known only at the solver's points, which the family's
domains bound).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from workbench.models import backend as bk

__all__ = ["broadcast_shape", "check", "check_parameters", "positive"]


def check(name: str, value: Any, *, lower: float = 0.0, strict: bool = True, upper: float | None = None,
          upper_strict: bool = False, allowed: str = "> 0") -> Any:
    """``value`` unchanged if symbolic, or finite and within the bounds; else ``ValueError`` (one line).

    ``lower`` is excluded when ``strict`` (the default: ``> 0``), ``upper`` when ``upper_strict``;
    ``allowed`` says the domain in the message.
    """
    if bk.is_symbolic(value):
        return value
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number (allowed: finite, {allowed})") from None
    bad = ~np.isfinite(arr) | ((arr <= lower) if strict else (arr < lower))
    if upper is not None:
        bad |= (arr >= upper) if upper_strict else (arr > upper)
    if np.any(bad):
        shown = arr if arr.ndim == 0 else arr[bad].ravel()[0]
        raise ValueError(f"{name} = {float(shown)!r} is not allowed (allowed: finite, {allowed})")
    return value


def positive(**values: Any) -> None:
    """:func:`check` each keyword argument for finite and > 0."""
    for name, value in values.items():
        check(name, value)


def broadcast_shape(**values: Any) -> tuple[int, ...]:
    """The common NumPy batch shape of the non-symbolic ``values``, or ``ValueError`` naming their shapes."""
    shapes = {name: np.shape(value) for name, value in values.items() if not bk.is_symbolic(value)}
    try:
        return np.broadcast_shapes(*shapes.values())
    except ValueError:
        listed = ", ".join(f"{name} {shape}" for name, shape in shapes.items())
        raise ValueError(f"shapes do not broadcast: {listed} (allowed: NumPy-broadcastable)") from None


def check_parameters(positive: Mapping[str, Any], non_negative: Mapping[str, Any] | None = None,
                     finite: Mapping[str, Any] | None = None) -> None:
    """:func:`check` every numeric value by its group — ``positive`` finite and > 0, ``non_negative``
    finite and >= 0, ``finite`` — and ``ValueError`` (one line) unless all of them broadcast together."""
    groups = ((positive, dict()), (non_negative or {}, dict(strict=False, allowed=">= 0")),
              (finite or {}, dict(lower=-np.inf, allowed="real")))
    shapes = {}
    for values, domain in groups:
        for name, value in values.items():
            check(name, value, **domain)
            shapes[name] = value
    try:
        broadcast_shape(**shapes)
    except ValueError:
        listed = ", ".join(f"{name} {np.shape(v)}" for name, v in shapes.items() if np.shape(v))
        raise ValueError(f"parameter arrays do not broadcast together: {listed}") from None
