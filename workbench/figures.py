"""Figures as data: what a family wants drawn, not how.

Families (``workbench/problems/``) describe their report figures with these
frozen records; only ``workbench/report/`` draws them
(:func:`workbench.report.plots.line_plot_svg`). This module imports neither the
report nor matplotlib, so a model or a family never depends on a plotting
library.

Examples
--------
>>> import numpy as np
>>> f = np.logspace(-1, 1, 50)
>>> plot = LinePlot("Transmissibility", {"baseline": Curve(f, 1 / np.abs(1 - f ** 2 + 0.4j * f))},
...                 xlabel="frequency (Hz)", ylabel="|H| (1)")
>>> plot.curves["baseline"].y.shape
(50,)
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike

Scale = Literal["log", "linear"]
CurveStyle = Literal["line", "markers", "reference", "highlight", "dashed"]
"""How a curve is drawn:

``"line"``
    Points joined by a line (a response over frequency or time, a boundary).
``"markers"``
    Markers only: independent readings, which a line must not join.
``"reference"``
    A thin dashed grey line: a threshold, a limit, the ground.
``"highlight"``
    Black markers on top of everything, a different shape per highlighted
    curve: the optimum, an estimate, the wheel centres.
``"dashed"``
    A dashed line in the curve's own colour: a second curve of the same design (a lower bound beside
    its upper bound, σ_min beside σ_max).
"""


def _frozen_array(values: ArrayLike, what: str) -> np.ndarray:
    array = np.array(values, dtype=float)
    if array.ndim != 1:
        raise ValueError(f"{what} must be one-dimensional, got shape {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Curve:
    """One curve of a :class:`LinePlot`: abscissae ``x``, ordinates ``y`` (same length, 1-D;
    NaN leaves a gap) and how it is drawn (:data:`CurveStyle`)."""

    x: np.ndarray
    y: np.ndarray
    style: CurveStyle = "line"

    def __post_init__(self) -> None:
        x, y = _frozen_array(self.x, "a curve's x"), _frozen_array(self.y, "a curve's y")
        if x.shape != y.shape:
            raise ValueError(f"a curve's x and y must have the same length, got {x.size} and {y.size}")
        if self.style not in get_args(CurveStyle):
            raise ValueError(f"curve style {self.style!r} is not one of {', '.join(get_args(CurveStyle))}")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)


@dataclass(frozen=True, eq=False)
class LinePlot:
    """Curves on one pair of axes, with the caption the report prints under it.

    Parameters
    ----------
    caption
        The figure's caption (a sentence).
    curves
        Legend label to :class:`Curve`, in legend order.
    xlabel, ylabel
        Axis labels, with units.
    xscale, yscale
        ``"log"`` or ``"linear"``.
    colors
        Legend label to a colour (``"#rrggbb"``, or ``"C0"``, ``"C1"``, …: the report's colour cycle),
        to keep one design the same colour across figures; curves it does not name take
        the cycle in order. Reference and highlight curves have their own colours.
    equal_aspect
        One unit on the x axis as long as one on the y axis (a plan or side view, an ellipse).
    """

    caption: str
    curves: Mapping[str, Curve]
    xlabel: str
    ylabel: str
    xscale: Scale = "log"
    yscale: Scale = "log"
    colors: Mapping[str, str] | None = None
    equal_aspect: bool = False

    def __post_init__(self) -> None:
        for axis, scale in (("xscale", self.xscale), ("yscale", self.yscale)):
            if scale not in get_args(Scale):
                raise ValueError(f"{axis} {scale!r} is not one of {', '.join(get_args(Scale))}")
        for label, curve in self.curves.items():
            if not isinstance(curve, Curve):
                raise ValueError(f"curve {label!r} is a {type(curve).__name__}, expected a Curve")
        object.__setattr__(self, "curves", dict(self.curves))
        if self.colors is not None:
            object.__setattr__(self, "colors", dict(self.colors))


@dataclass(frozen=True)
class Column:
    """A metric of a :class:`DesignSection` table: the key of its value in each row, its heading,
    the unit of its values (pint spelling, ``""`` for none) and the criterion a design passes when
    its value is below ``below`` (``μ_RP peak < 1``; None: no criterion of the family's own)."""

    key: str
    heading: str
    unit: str = ""
    below: float | None = None


@dataclass(frozen=True, eq=False)
class DesignRow:
    """One design of a :class:`DesignSection` table: its name (the solver that made it, or
    ``"passive"``) and its value per column key (None: not measured)."""

    design: str
    values: Mapping[str, float | int | None]

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", dict(self.values))


@dataclass(frozen=True, eq=False)
class DesignSection:
    """A report section putting a family's designs side by side: an introduction, a table
    (one :class:`DesignRow` per design, one :class:`Column` per metric), figures, and the
    section's heading (an estimator's section is not a comparison of designs). The table is drawn with
    one column per :class:`DesignRow` and one row per metric (``transpose``), or as given (one row per
    unknown of an estimate, ``row_heading`` over the names)."""

    intro: str
    columns: tuple[Column, ...]
    rows: tuple[DesignRow, ...]
    figures: tuple[Figure, ...] = ()
    title: str = "Designs compared"
    row_heading: str = "Design"
    transpose: bool = True  # one column per row (design) and one row per metric: a design reads down

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", tuple(self.columns))
        object.__setattr__(self, "rows", tuple(self.rows))
        object.__setattr__(self, "figures", tuple(self.figures))
        keys = {c.key for c in self.columns}
        for row in self.rows:
            unknown = sorted(set(row.values) - keys)
            if unknown:
                raise ValueError(f"design {row.design!r} has values for {', '.join(unknown)}, "
                                 f"which are not columns ({', '.join(sorted(keys))})")


def curves_of(x: ArrayLike, ys: Mapping[str, ArrayLike], style: CurveStyle = "line") -> dict[str, Curve]:
    """Curves sharing one abscissa: label to ``Curve(x, y, style)`` for each ``y`` of ``ys``."""
    return {label: Curve(x, y, style) for label, y in ys.items()}



@dataclass(frozen=True, eq=False)
class MatrixTable:
    """A small table of numbers a family shows among its figures (a correlation matrix, per-iteration
    bounds): ``values[i][j]`` under ``column_labels[j]`` in the row ``row_labels[i]`` (None: blank),
    with the caption the report prints under it and the unit of every value (``""``: none)."""

    caption: str
    row_labels: tuple[str, ...]
    column_labels: tuple[str, ...]
    values: tuple[tuple[float | None, ...], ...]
    unit: str = ""

    def __post_init__(self) -> None:
        rows = tuple(tuple(None if v is None else float(v) for v in row) for row in self.values)
        object.__setattr__(self, "row_labels", tuple(self.row_labels))
        object.__setattr__(self, "column_labels", tuple(self.column_labels))
        object.__setattr__(self, "values", rows)
        if len(rows) != len(self.row_labels) or any(len(r) != len(self.column_labels) for r in rows):
            raise ValueError(f"a table of {len(self.row_labels)} rows and {len(self.column_labels)} columns "
                             f"got values of shape {[len(r) for r in rows]}")


@dataclass(frozen=True, eq=False)
class ContourPlot:
    """A quantity over a plane of two variables, with the feasible region: filled contours of ``z``, the
    points outside ``feasible`` shaded, constraint boundaries as lines, marked points on top.

    Parameters
    ----------
    caption
        The figure's caption (a sentence).
    x, y
        The grid's abscissae ``(n_x,)`` and ordinates ``(n_y,)``, finite and strictly increasing.
    z
        ``(n_y, n_x)``: ``z[j, i]`` is the value at ``(x[i], y[j])``; NaN where it is undefined (outside
        the model's domain), which must then be outside ``feasible``.
    feasible
        ``(n_y, n_x)`` booleans: where every constraint holds and the model accepts the point.
    xlabel, ylabel, zlabel
        Axis labels and the colour bar's label, with units.
    boundaries
        Legend label to an ``(n_y, n_x)`` array whose zero level is drawn as a line (a constraint's
        normalised ``g = 0``), in legend order.
    points
        Legend label to ``(x, y)``: the optimum, the baseline; black markers, a different shape each.
    """

    caption: str
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    feasible: np.ndarray
    xlabel: str
    ylabel: str
    zlabel: str
    boundaries: Mapping[str, np.ndarray] = field(default_factory=dict)
    points: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        x, y = _frozen_array(self.x, "a contour plot's x"), _frozen_array(self.y, "a contour plot's y")
        for axis, grid in (("x", x), ("y", y)):
            if grid.size < 2 or not np.isfinite(grid).all() or (np.diff(grid) <= 0).any():
                raise ValueError(f"a contour plot's {axis} must be two or more finite, strictly increasing "
                                 "values")
        shape = (y.size, x.size)
        z = _frozen_grid(self.z, shape, "z", float)
        feasible = _frozen_grid(self.feasible, shape, "feasible", bool)
        if (feasible & ~np.isfinite(z)).any():
            raise ValueError("a contour plot's z must be finite wherever the point is feasible")
        boundaries = {label: _frozen_grid(g, shape, f"boundary {label!r}", float)
                      for label, g in self.boundaries.items()}
        points = {label: (float(px), float(py)) for label, (px, py) in self.points.items()}
        for name, value in (("x", x), ("y", y), ("z", z), ("feasible", feasible),
                            ("boundaries", boundaries), ("points", points)):
            object.__setattr__(self, name, value)


def _frozen_grid(values: ArrayLike, shape: tuple[int, int], what: str, dtype: type) -> np.ndarray:
    array = np.array(values, dtype=dtype)
    if array.shape != shape:
        raise ValueError(f"a contour plot's {what} must have shape {shape} (len(y), len(x)), "
                         f"got {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class BodePlot:
    """Complex frequency responses as a Bode diagram: magnitude in dB (``20 log10 |H|``) above, phase in
    degrees (unwrapped) below, on one log frequency axis (rad/s), with the caption the report prints under it.

    Parameters
    ----------
    caption
        The figure's caption (a sentence).
    omega
        Frequencies (rad/s, positive, increasing), shared by every curve.
    curves
        Legend label to the complex response ``H(jω)`` on ``omega`` (NaN leaves a gap), in legend order.
    unit
        The unit of ``H`` (``"m/m"``, ``"1/s²"``): 0 dB is 1 of it (``""``: dimensionless).
    colors
        Legend label to a colour, as for :class:`LinePlot` (default: the label's own,
        :func:`series_style`).
    """

    caption: str
    omega: np.ndarray
    curves: Mapping[str, np.ndarray]
    unit: str = ""
    colors: Mapping[str, str] | None = None

    def __post_init__(self) -> None:
        omega = _frozen_array(self.omega, "a Bode plot's omega")
        if not (np.all(omega > 0) and np.all(np.diff(omega) > 0)):
            raise ValueError("a Bode plot's omega must be positive and increasing (rad/s)")
        curves = {}
        for label, h in self.curves.items():
            h = np.array(h, dtype=complex)
            if h.shape != omega.shape:
                raise ValueError(f"Bode curve {label!r} has shape {h.shape}; omega has {omega.shape}")
            h.setflags(write=False)
            curves[label] = h
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "curves", curves)
        if self.colors is not None:
            object.__setattr__(self, "colors", dict(self.colors))


@dataclass(frozen=True, eq=False)
class ScatterMatrix:
    """Responses against variables, one small scatter per (response, variable): row ``i`` draws
    ``y[:, i]`` over ``x[:, j]`` in column ``j``, the ``feasible`` points in colour and the others grey
    (a design of experiments at a glance).

    ``xlabels`` (one per column of ``x``) and ``ylabels`` (one per column of ``y``) carry units."""

    caption: str
    xlabels: tuple[str, ...]
    ylabels: tuple[str, ...]
    x: np.ndarray
    y: np.ndarray
    feasible: np.ndarray

    def __post_init__(self) -> None:
        x, y = np.array(self.x, dtype=float), np.array(self.y, dtype=float)
        feasible = np.array(self.feasible, dtype=bool)
        if x.ndim != 2 or y.ndim != 2 or x.shape[0] != y.shape[0] or feasible.shape != (x.shape[0],):
            raise ValueError(f"a scatter matrix needs x (n, d), y (n, m) and feasible (n,), got {x.shape}, "
                             f"{y.shape} and {feasible.shape}")
        if len(self.xlabels) != x.shape[1] or len(self.ylabels) != y.shape[1]:
            raise ValueError(f"a scatter matrix of {x.shape[1]} variables and {y.shape[1]} responses got "
                             f"{len(self.xlabels)} and {len(self.ylabels)} labels")
        for name, a in (("x", x), ("y", y), ("feasible", feasible)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "xlabels", tuple(self.xlabels))
        object.__setattr__(self, "ylabels", tuple(self.ylabels))


@dataclass(frozen=True, eq=False)
class BarChart:
    """Horizontal bars, one group per category (an input), one bar per series (first-order and total
    index), each with its interval: ``values[label][k]`` for ``categories[k]``, ``intervals[label]`` a
    ``(len(categories), 2)`` array of lower and upper ends (NaN: none). Categories are drawn top down in
    the order given (ranked)."""

    caption: str
    categories: tuple[str, ...]
    values: Mapping[str, np.ndarray]
    intervals: Mapping[str, np.ndarray]
    xlabel: str

    def __post_init__(self) -> None:
        k = len(self.categories)
        values = {label: _frozen_array(v, f"bar series {label!r}") for label, v in self.values.items()}
        intervals = {}
        for label, v in values.items():
            if v.shape != (k,):
                raise ValueError(f"bar series {label!r} has {v.size} values for {k} categories")
            ci = np.array(self.intervals.get(label, np.full((k, 2), np.nan)), dtype=float)
            if ci.shape != (k, 2):
                raise ValueError(f"bar series {label!r} needs a ({k}, 2) interval array, got {ci.shape}")
            ci.setflags(write=False)
            intervals[label] = ci
        object.__setattr__(self, "categories", tuple(self.categories))
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "intervals", intervals)


Figure = LinePlot | MatrixTable | ContourPlot | BodePlot | ScatterMatrix | BarChart
"""Anything a family returns to be shown among its figures; ``workbench.report.plots.figure_markup``
draws each kind."""


PALETTE = ("#332288", "#88CCEE", "#44AA99", "#117733", "#999933", "#DDCC77", "#CC6677", "#882255", "#AA4499")
"""Solver colours: Paul Tol's colour-blind-safe qualitative scheme "muted" (Tol 2021, *Colour
Schemes*, SRON/EPS/TN/09-002)."""
LINESTYLES = ("-", "--", "-.", ":")
MARKERS = "os^Dv"
_SALT = "93:"  # of the first 3000 salts, the one that shares a colour between at most two solvers of a
#                catalogue study (problems/*.toml), six such pairs in all; a pair differs in line style


@dataclass(frozen=True)
class SeriesStyle:
    """How one solver (or design) is drawn in every report: a colour of :data:`PALETTE`, a
    matplotlib line style and marker."""

    color: str
    linestyle: str
    marker: str


def series_style(name: str) -> SeriesStyle:
    """The style of the solver or preset ``name``: a function of the name alone (a salted SHA-256),
    so a solver looks the same in every report, whoever else is on the page.

    >>> series_style("ipopt") == series_style("ipopt"), series_style("ipopt").color in PALETTE
    (True, True)
    """
    h = int.from_bytes(hashlib.sha256(f"{_SALT}{name}".encode()).digest()[:8], "big")
    n_colors, n_lines = len(PALETTE), len(LINESTYLES)
    return SeriesStyle(PALETTE[h % n_colors], LINESTYLES[h // n_colors % n_lines],
                       MARKERS[h // (n_colors * n_lines) % len(MARKERS)])


def series_styles(names: Iterable[str]) -> dict[str, SeriesStyle]:
    """:func:`series_style` of each name, with the line style and marker of a name whose colour and
    line style another name of the same figure already has moved on (in sorted-name order, so
    independent of the order given): the colour is always the name's own.

    >>> a, b = series_styles(["ipopt", "slsqp"]).values()
    >>> (a.color, a.linestyle) != (b.color, b.linestyle)
    True
    """
    taken: set[tuple[str, str]] = set()
    styles = {}
    for name in sorted(set(names)):
        style = series_style(name)
        k = LINESTYLES.index(style.linestyle)
        for step in range(len(LINESTYLES)):
            linestyle = LINESTYLES[(k + step) % len(LINESTYLES)]
            if (style.color, linestyle) not in taken:
                break
        marker = MARKERS[(MARKERS.index(style.marker) + step) % len(MARKERS)]
        styles[name] = replace(style, linestyle=linestyle, marker=marker)
        taken.add((style.color, linestyle))
    return {name: styles[name] for name in names}
