"""How reports write numbers and units.

Examples
--------
>>> format_number(1500.0), format_number(0.0123456), format_number(2.5e-7), format_number(12000)
('1500', '0.01235', '2.5×10⁻⁷', '12,000')
>>> format_number(2000), format_number(123456.7)
('2000', '123,457')
>>> format_unit("N*s/m"), format_unit("m/s^2"), format_unit(""), format_unit("deg")
('N·s/m', 'm/s²', '', '°')
>>> display_unit("rad"), display_unit("rad/s")
(('deg', 57.29577951308232), ('rad/s', 1.0))
>>> data_value(0.1), data_value(2.5e-7), data_value(12), data_value(float("nan")), data_value(None)
('0.1', '2.5e-07', '12', '', '')
"""

from __future__ import annotations

import math
import re
from numbers import Integral, Real
from typing import Any

DIGITS = 4  # significant digits
MISSING = "—"
_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def format_number(value: Any, digits: int = DIGITS) -> str:
    """A number to ``digits`` significant digits, for people.

    Numbers between 1e-3 and 1e6 are written positionally without trailing
    zeros (thousands separated from 1e4 on), others as ``m×10ⁿ``; integers
    keep every digit. ``None`` and
    non-finite values become an em dash; booleans ``yes``/``no``; anything
    else (a categorical parameter such as a road class) its ``str``.
    """
    if value is None:
        return MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, Integral):
        return f"{int(value):,}" if abs(int(value)) >= 10_000 else str(int(value))
    if not isinstance(value, Real):
        return str(value)
    x = float(value)
    if not math.isfinite(x):
        return MISSING
    if x == 0:
        return "0"
    exponent = math.floor(math.log10(abs(float(f"{x:.{digits - 1}e}"))))
    if -3 <= exponent < 6:
        group = "," if exponent >= 4 else ""
        return _strip(f"{x:{group}.{max(digits - 1 - exponent, 0)}f}")
    mantissa, exp = f"{x:.{digits - 1}e}".split("e")
    return f"{_strip(mantissa)}×10{str(int(exp)).translate(_SUPERSCRIPT)}"


def data_value(value: Any) -> str:
    """A number as a page's scripts read it (a sortable table's ``data-value``): the shortest text
    that reads back to the same float, a strict JSON number; ``""`` for ``None``, non-finite and
    non-numeric values (a sort puts them last).
    """
    if isinstance(value, Integral):
        return str(int(value))
    if not isinstance(value, Real) or not math.isfinite(float(value)):
        return ""
    return repr(float(value))


def _strip(text: str) -> str:
    return text.rstrip("0").rstrip(".") if "." in text else text


def format_unit(unit: str) -> str:
    """A pint unit string for display: ``*`` → ``·``, ``^2``/``**2`` → superscripts, ``deg`` → ``°``."""
    if unit == "deg":
        return "°"
    text = unit.replace("**", "^").replace("*", "·")
    return re.sub(r"\^(-?\d+)", lambda m: m.group(1).translate(_SUPERSCRIPT), text)


#: The unit a report shows a quantity in instead of its declared SI unit, and the factor from SI to
#: it: plain angles in degrees, as specs and the book write slopes, friction and body angles. The
#: models, results, the store and exports stay in SI; only the page converts (``docs/reports.md``).
DISPLAY_UNITS: dict[str, tuple[str, float]] = {"rad": ("deg", 180.0 / math.pi)}


def display_unit(unit: str) -> tuple[str, float]:
    """The unit a report shows a quantity of declared unit ``unit`` in, and the factor from ``unit`` to
    it (:data:`DISPLAY_UNITS`; any other unit is shown as declared, factor 1)."""
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def scaled(value: Any, factor: float) -> Any:
    """``value * factor`` for a real number; None, booleans and text unchanged."""
    if factor == 1.0 or value is None or isinstance(value, bool) or not isinstance(value, Real):
        return value
    return float(value) * factor
