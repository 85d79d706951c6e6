"""Report figures: matplotlib figures rendered to inline SVG strings.

Every function returns the text of one ``<svg>`` element, ready to be placed in
an HTML page: no XML prologue, no external files, no fonts to fetch. Text stays
text (``svg.fonttype = "none"``), lines are subsampled to a few hundred vertices
and the output is deterministic (fixed hash salt, no date), so reports are small
and diffable.

Families describe their figures as data (:mod:`workbench.figures`);
:func:`line_plot_svg` draws them.

Examples
--------
>>> import numpy as np
>>> from workbench.figures import Curve, LinePlot
>>> f = np.logspace(-1, 1, 50)
>>> svg = line_plot_svg(LinePlot("Flat", {"baseline": Curve(f, np.ones(50))}, xlabel="f (Hz)", ylabel="|H|"))
>>> svg.startswith("<svg")
True
"""

from __future__ import annotations

import io
import itertools
import math
import re
from collections.abc import Mapping, Sequence
from functools import lru_cache

import matplotlib
import numpy as np
from markupsafe import escape
from matplotlib.axes import Axes
from matplotlib.backends.backend_svg import FigureCanvasSVG
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import Formatter, LogFormatter, MaxNLocator, ScalarFormatter

from workbench.figures import (
    BarChart,
    BodePlot,
    ContourPlot,
    LinePlot,
    MatrixTable,
    ScatterMatrix,
    SeriesStyle,
    series_styles,
)
from workbench.figures import Figure as FigureData
from workbench.report.formatting import _SUPERSCRIPT, format_number
from workbench.report.statistics import RTOL, best_so_far

MAX_POINTS = 400  # vertices per drawn line, after subsampling
GRID_POINTS = 200  # evaluation-grid points for convergence curves

_STYLE = {
    "svg.fonttype": "none",
    "svg.hashsalt": "workbench",
    "font.family": "sans-serif",
    "font.size": 9.0,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.color": "#d9d9d9",
    "grid.linewidth": 0.6,
    "axes.prop_cycle": matplotlib.cycler(color=[
        "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    ]),
}
_SIZE = (6.4, 3.6)  # inches; scaled to the page width by CSS


_styled = matplotlib.rc_context(_STYLE)  # decorator: the report style, no global state


_PLAIN = (1e-3, 1e6)  # |tick| range :func:`format_number` writes positionally


class _TickFormatter(Formatter):
    """Tick labels written like the report's numbers, in one notation per axis: positional
    (``0.001``, ``10``) when every visible major tick is in :data:`_PLAIN` (or zero), else
    ``m×10ⁿ`` for all. Never an offset or a multiplier beside the axis.

    On a log axis minor ticks are labelled (at 2, 3 and 5 × 10ⁿ) only when the
    axis spans less than about one decade, so it never goes unlabelled; on a
    linear axis labels carry the digits the tick step needs. Faster than
    matplotlib's mathtext labels, and no TeX-style glyph paths in the SVG.
    """

    def __init__(self, minor: bool = False):
        self.minor = minor

    def _layout(self) -> tuple[bool, int | None]:
        """(scientific, decimals): the notation of the whole axis; decimals None on a log axis."""
        lo, hi = sorted(self.axis.get_view_interval())
        ticks = np.asarray(self.axis.get_majorticklocs(), dtype=float)
        ticks = ticks[(ticks >= lo - 1e-9 * abs(lo)) & (ticks <= hi + 1e-9 * abs(hi))]
        nonzero = np.abs(ticks[ticks != 0])
        scientific = bool(nonzero.size) and not ((nonzero >= _PLAIN[0]) & (nonzero < _PLAIN[1])).all()
        if self.axis.get_scale() == "log" or ticks.size < 2:
            return scientific, None
        step = float(np.min(np.diff(ticks)))
        scale = 10.0 ** math.floor(math.log10(nonzero.max())) if scientific else 1.0
        scaled = ticks / scale
        decimals = max(0, -math.floor(math.log10(step / scale) + 1e-9))
        while decimals < 12 and not np.allclose(np.round(scaled, decimals), scaled, rtol=0,
                                                atol=1e-9 * step / scale):
            decimals += 1  # a step of 2.5 or 0.25 needs one digit more than its decade: 7.5, not 8
        return scientific, decimals

    def __call__(self, x: float, pos: int | None = None) -> str:
        if self.minor:
            lo, hi = sorted(self.axis.get_view_interval())
            if x <= 0 or lo <= 0 or hi / lo > 10 ** 1.2:
                return ""
            if round(x / 10 ** math.floor(math.log10(x) + 1e-9), 6) not in (2, 3, 5):
                return ""
        return _tick_label(float(x), *self._layout())


@lru_cache(maxsize=4096)
def _tick_label(x: float, scientific: bool, decimals: int | None) -> str:
    """One tick label (see :class:`_TickFormatter`); matplotlib formats each tick many times per figure."""
    if x == 0:
        return "0"
    if not scientific:
        if decimals is None:
            return format_number(x, 3)
        return f"{x + 0.0:{',' if abs(x) >= 1e4 else ''}.{decimals}f}"
    exponent = math.floor(math.log10(abs(x)) + 1e-9)
    mantissa = x / 10.0 ** exponent
    digits = f"{mantissa:.2f}".rstrip("0").rstrip(".") if decimals is None else f"{mantissa:.{decimals}f}"
    return f"{digits}×10{str(exponent).translate(_SUPERSCRIPT)}"


def _figure() -> tuple[Figure, Axes]:
    fig = Figure(figsize=_SIZE, layout="constrained")
    return fig, fig.add_subplot()


def _to_svg(fig: Figure) -> str:
    """Serialise ``fig`` to the text of its ``<svg>`` element.

    The constrained layout is computed once, with the SVG renderer, and then
    frozen: ``savefig`` would otherwise first draw the whole figure invisibly
    to lay it out (the same SVG, about a fifth less time).
    """
    _format_ticks(fig)
    FigureCanvasSVG(fig)
    fig.get_layout_engine().execute(fig)
    fig.set_layout_engine(None)
    return _svg_text(fig)


def _svg_text(fig: Figure) -> str:
    """``savefig`` to SVG text from ``<svg`` on, each marker point of a :func:`_titled` artist given
    its ``<title>`` (at most :data:`MAX_TITLED_POINTS` per figure)."""
    titles = _point_titles(fig)
    buf = io.StringIO()
    fig.savefig(buf, format="svg", metadata={"Date": None})
    text = buf.getvalue()
    return _insert_titles(text[text.index("<svg"):].strip(), titles)


MAX_TITLED_POINTS = 400  # hover titles per figure: about 80 bytes each
_TITLED = "workbench-points:"  # gid prefix of an artist whose marker points get hover titles
_G_TAG = re.compile(r"<g\b[^>]*>|</g>")
_USE = re.compile(r"<use\b[^>]*/>")


def _titled(lines: Sequence[Line2D], series: str) -> None:
    """Give every marker point of ``lines`` (what ``Axes.plot`` returns) a hover title in the SVG:
    ``series``, then each axis label with the point's coordinate, written like the report's numbers."""
    for line in lines:
        line.set_gid(_TITLED + series)


def _point_titles(fig: Figure) -> dict[str, list[str]]:
    """The titles of the marker points of ``fig``'s :func:`_titled` artists, by the group id each
    artist is given for the SVG (renamed to ``points-<n>``): one per finite point, in data order, as
    matplotlib writes the markers; legend entries first, then unlabelled artists (faint runs), until
    :data:`MAX_TITLED_POINTS` are titled."""
    lines = [line for ax in fig.axes for line in ax.get_lines()
             if (line.get_gid() or "").startswith(_TITLED)]
    lines.sort(key=lambda line: line.get_label().startswith("_"))  # stable: drawing order within
    titles: dict[str, list[str]] = {}
    room = MAX_TITLED_POINTS
    for k, line in enumerate(lines):
        series = line.get_gid().removeprefix(_TITLED)
        x, y = (np.asarray(v, dtype=float) for v in (line.get_xdata(), line.get_ydata()))
        finite = np.isfinite(x) & np.isfinite(y)
        xlabel, ylabel = line.axes.get_xlabel(), line.axes.get_ylabel()
        line.set_gid(f"points-{k}")
        titles[f"points-{k}"] = [f"{series}\n{_coordinate(xlabel, a)}\n{_coordinate(ylabel, b)}"
                                 for a, b in zip(x[finite][:room], y[finite][:room])]
        room -= len(titles[f"points-{k}"])
    return titles


def _coordinate(label: str, value: float) -> str:
    return f"{label} = {format_number(value)}" if label else format_number(value)


def _insert_titles(svg: str, titles: Mapping[str, Sequence[str]]) -> str:
    """``svg`` with the ``k``-th ``<use>`` marker inside the group ``<g id="gid">`` given the
    ``<title>`` ``titles[gid][k]`` (markers beyond the list keep none)."""
    for gid, texts in titles.items():
        start = svg.index(f'<g id="{gid}">')
        depth = 0
        for tag in _G_TAG.finditer(svg, start):
            depth += 0 if tag.group().endswith("/>") else -1 if tag.group() == "</g>" else 1
            if depth == 0:
                break
        svg = svg[:start] + _title_uses(svg[start:tag.end()], texts) + svg[tag.end():]
    return svg


def _title_uses(group: str, texts: Sequence[str]) -> str:
    """``group`` with its first ``len(texts)`` ``<use .../>`` markers given those titles, in order."""
    pieces, last = [], 0
    for use, text in zip(_USE.finditer(group), texts):
        pieces += [group[last:use.start()], f"{use.group()[:-2]}><title>{escape(text)}</title></use>"]
        last = use.end()
    return "".join(pieces) + group[last:]


def _format_ticks(fig: Figure) -> None:
    """Every numeric axis of ``fig`` labelled by :class:`_TickFormatter` (minor ticks too on a log axis);
    an axis of named ticks (a bar chart's categories) keeps its names."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if not isinstance(axis.get_major_formatter(), (ScalarFormatter, LogFormatter)):
                continue  # named ticks (FixedFormatter, FuncFormatter), not matplotlib's numeric default
            axis.set_major_formatter(_TickFormatter())
            if axis.get_scale() == "log":
                axis.set_minor_formatter(_TickFormatter(minor=True))


def _subsample(*arrays: np.ndarray, n: int = MAX_POINTS) -> tuple[np.ndarray, ...]:
    """Keep at most ``n`` evenly spaced points (always the first and last)."""
    size = len(arrays[0])
    if size <= n:
        return arrays
    idx = np.unique(np.linspace(0, size - 1, n).round().astype(int))
    return tuple(a[idx] for a in arrays)


def _colors(keys: Mapping[str, object], colors: Mapping[str, str] | None) -> dict[str, str]:
    """``colors`` completed with the colour cycle for keys it does not name."""
    return {k: (colors or {}).get(k, f"C{i % 8}") for i, k in enumerate(keys)}


def _solver_styles(solvers: Mapping[str, object], colors: Mapping[str, str] | None) -> dict[str, SeriesStyle]:
    """Each solver's fixed style (:func:`workbench.figures.series_styles`), its colour replaced
    where ``colors`` names one."""
    return {s: SeriesStyle((colors or {}).get(s, st.color), st.linestyle, st.marker)
            for s, st in series_styles(solvers).items()}


_HIGHLIGHT_MARKERS = "osD^v"  # one shape per highlighted curve, in order
_REFERENCE_COLOR = "#555555"


_SHARED_COLOUR_LINES = ("-", "-.", ":", (0, (5, 1, 1, 1, 1, 1)))  # never "--": the dashed style's


def _line_styles(curves: Mapping[str, object], cmap: Mapping[str, str]) -> dict[str, object]:
    """A line style per label of ``curves`` (those of style ``"line"``): solid, except that the second,
    third, … line of one colour (two designs whose own colours coincide) is dash-dotted, dotted, …"""
    seen: dict[str, int] = {}
    styles = {}
    for label in curves:
        k = seen[cmap[label]] = seen.get(cmap[label], -1) + 1
        styles[label] = _SHARED_COLOUR_LINES[k % len(_SHARED_COLOUR_LINES)]
    return styles


@_styled
def line_plot_svg(plot: LinePlot) -> str:
    """Draw a :class:`~workbench.figures.LinePlot` (its caption is the page's, not drawn).

    Each curve is drawn by its style: ``"line"`` joined (subsampled to
    :data:`MAX_POINTS`), ``"dashed"`` joined by a dashed line of its colour,
    ``"markers"`` as coloured markers only, ``"reference"``
    as a thin dashed grey line, ``"highlight"`` as black markers of a different
    shape each, on top. Lines and markers take ``plot.colors``, else the colour
    cycle in order; lines of one colour differ in line style (:func:`_line_styles`).

    Returns
    -------
    str
        The ``<svg>`` element.
    """
    fig, ax = _figure()
    cmap = _colors({k: c for k, c in plot.curves.items() if c.style in ("line", "dashed", "markers")},
                   plot.colors)
    shapes = itertools.cycle(_HIGHLIGHT_MARKERS)
    lines = _line_styles({k: c for k, c in plot.curves.items() if c.style == "line"}, cmap)
    for label, curve in plot.curves.items():
        if curve.style == "line":
            ax.plot(*_subsample(curve.x, curve.y), label=label, linewidth=1.4, color=cmap[label],
                    linestyle=lines[label])
        elif curve.style == "dashed":
            ax.plot(*_subsample(curve.x, curve.y), "--", label=label, linewidth=1.2, color=cmap[label])
        elif curve.style == "markers":
            _titled(ax.plot(curve.x, curve.y, "o", label=label, markersize=4, color=cmap[label],
                            linestyle="none"), label)
        elif curve.style == "reference":
            ax.plot(*_subsample(curve.x, curve.y), "--", label=label, linewidth=0.9, color=_REFERENCE_COLOR)
        else:
            _titled(ax.plot(curve.x, curve.y, next(shapes), color="black", markersize=6, label=label,
                            zorder=5, linestyle="none"), label)
    ax.set_xscale(plot.xscale)
    ax.set_yscale(plot.yscale)
    if plot.equal_aspect:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(plot.xlabel)
    ax.set_ylabel(plot.ylabel)
    _legend_or_note(ax, "nothing to draw")
    return _to_svg(fig)


def matrix_table_html(table: MatrixTable) -> str:
    """A :class:`~workbench.figures.MatrixTable` as an HTML ``<table>`` in a scroll container (its
    caption is the page's)."""
    unit = f" ({escape(table.unit)})" if table.unit else ""
    head = "".join(f'<th class="num">{escape(c)}{unit}</th>' for c in table.column_labels)
    body = "".join(
        f"<tr><th>{escape(label)}</th>"
        + "".join(f'<td class="num">{"—" if v is None else escape(format_number(v))}</td>' for v in row)
        + "</tr>" for label, row in zip(table.row_labels, table.values))
    return (f'<div class="scroll"><table class="matrix"><thead><tr><th></th>{head}</tr></thead>'
            f"<tbody>{body}</tbody></table></div>")


_INFEASIBLE = {"facecolor": "#c8c8c8", "hatch": "//", "alpha": 0.85}  # grey, hatched: no colour map has it
_CONTOUR_LEVELS = 14
_PATH = re.compile(r' d="[^"]*"')
_DECIMALS = re.compile(r"(\d\.\d\d)\d+")
_BOUNDARY_STYLES = ("-", "--", "-.", ":")


@_styled
def contour_svg(plot: ContourPlot) -> str:
    """Draw a :class:`~workbench.figures.ContourPlot` (its caption is the page's, not drawn).

    Filled contours of ``z`` with a colour bar labelled ``zlabel``, the levels spanning the feasible
    values (values beyond them take the end colours); the points outside ``feasible``
    grey and hatched on top of them; each boundary's zero level a black line (a different line style
    each, listed in the legend only where it crosses the plane); the marked points black with a white
    edge, a different shape each. The legend sits outside the axes.

    Returns
    -------
    str
        The ``<svg>`` element.
    """
    fig, ax = _figure()
    z = np.ma.masked_invalid(plot.z)
    if z.count():
        # the levels span the feasible values; values beyond them take the end colours (extend)
        shown = z[plot.feasible] if plot.feasible.any() else z.compressed()
        lo, hi = float(shown.min()), float(shown.max())
        hi = hi if hi > lo else lo + max(abs(lo), 1.0) * 1e-9  # a flat z still needs two levels
        levels = MaxNLocator(_CONTOUR_LEVELS).tick_values(lo, hi)
        filled = ax.contourf(plot.x, plot.y, z, levels=levels, cmap="viridis", extend="both")
        fig.colorbar(filled, ax=ax).set_label(plot.zlabel)
    infeasible = ~plot.feasible
    if infeasible.any():
        with matplotlib.rc_context({"hatch.color": "#555555", "hatch.linewidth": 0.6}):
            ax.contourf(plot.x, plot.y, infeasible.astype(float), levels=[0.5, 1.5],
                        colors=[_INFEASIBLE["facecolor"]], hatches=[_INFEASIBLE["hatch"]],
                        alpha=_INFEASIBLE["alpha"])
            ax.fill([], [], **_INFEASIBLE, edgecolor="#555555", linewidth=0.0, label="infeasible")
    for style, (label, g) in zip(itertools.cycle(_BOUNDARY_STYLES), plot.boundaries.items()):
        g = np.ma.masked_invalid(g)
        if g.count() and g.min() < 0 < g.max():
            ax.contour(plot.x, plot.y, g, levels=[0.0], colors="black", linewidths=1.2, linestyles=style)
            ax.plot([], [], color="black", linewidth=1.2, linestyle=style, label=label)
    for shape, (label, (px, py)) in zip(itertools.cycle(_HIGHLIGHT_MARKERS), plot.points.items()):
        _titled(ax.plot(px, py, shape, color="black", markeredgecolor="white", markersize=7, zorder=5,
                        label=label, linestyle="none"), label)
    ax.set_xlim(plot.x[0], plot.x[-1])
    ax.set_ylim(plot.y[0], plot.y[-1])
    ax.set_xlabel(plot.xlabel)
    ax.set_ylabel(plot.ylabel)
    ax.grid(False)
    _legend_or_note(ax, "nothing to draw")
    # contour paths follow every grid cell: 1/100 pt in their coordinates halves the SVG
    return _PATH.sub(lambda m: _DECIMALS.sub(r"\1", m.group()), _to_svg(fig))


def bode_phase(h: np.ndarray, start: float | None = None) -> np.ndarray:
    """The phase of ``h`` (rad), unwrapped over its finite points (NaN elsewhere), on the branch whose first
    finite value lies within π of ``start`` (default: in ``(-π, π]``)."""
    phase = np.full(h.shape, np.nan)
    finite = np.isfinite(h) & (h != 0)
    if finite.any():
        phase[finite] = np.unwrap(np.angle(h[finite]))
        if start is not None:
            first = phase[finite][0]
            phase -= 2 * np.pi * np.round((first - start) / (2 * np.pi))
    return phase


_PHASE_STEPS = [1, 1.5, 3, 4.5, 9, 10]  # phase ticks at multiples of 15°, 45°, 90°, 180° …


@_styled
def bode_svg(plot: BodePlot) -> str:
    """Draw a :class:`~workbench.figures.BodePlot` (its caption is the page's, not drawn): magnitude
    ``20 log10 |H|`` (dB) above, phase (°) below (:func:`bode_phase`; every curve on the branch of the
    first one at the lowest frequency, so equal phases are drawn equal), sharing a log frequency axis,
    the legend outside. Each curve takes its label's own line style (:func:`workbench.figures.series_styles`,
    so two designs of one colour differ in line style) and ``plot.colors``, else its own colour.

    Returns
    -------
    str
        The ``<svg>`` element.
    """
    fig = Figure(figsize=(_SIZE[0], 4.8), layout="constrained")
    ax_mag, ax_phase = fig.subplots(2, 1, sharex=True)
    styles = _solver_styles(plot.curves, plot.colors)
    start = None
    for label, h in plot.curves.items():
        with np.errstate(divide="ignore"):
            db = 20 * np.log10(np.abs(h))
        db[~np.isfinite(db)] = np.nan
        phase = bode_phase(h, start)
        if start is None and np.isfinite(phase).any():
            start = float(phase[np.isfinite(phase)][0])
        line = {"linewidth": 1.4, "color": styles[label].color, "linestyle": styles[label].linestyle}
        ax_mag.plot(*_subsample(plot.omega, db), label=label, **line)
        ax_phase.plot(*_subsample(plot.omega, np.degrees(phase)), **line)
    ax_mag.set_xscale("log")
    ax_phase.yaxis.set_major_locator(MaxNLocator(nbins=6, steps=_PHASE_STEPS))
    ax_mag.tick_params(labelbottom=False)
    ax_mag.set_ylabel(f"magnitude (dB re 1 {plot.unit})" if plot.unit else "magnitude (dB)")
    ax_phase.set_ylabel("phase (°)")
    ax_phase.set_xlabel("frequency (rad/s)")
    _legend_or_note(ax_mag, "nothing to draw")
    return _to_svg(fig)


SCATTER_POINTS = 1500
"""Points a scatter matrix draws at most (a seeded random subset; the store keeps them all)."""


@_styled
def scatter_matrix_svg(plot: ScatterMatrix) -> str:
    """Draw a :class:`~workbench.figures.ScatterMatrix`: a grid of small scatters sharing each row's
    and each column's axis, feasible points in the cycle's first colour over grey infeasible ones,
    markers rasterised inside the SVG (thousands of points stay a small file)."""
    m, d = plot.y.shape[1], plot.x.shape[1]
    fig = Figure(figsize=(min(1.2 + 2.1 * d, 11.0), 0.8 + 1.8 * m), layout="constrained")
    axes = fig.subplots(m, d, sharex="col", sharey="row", squeeze=False)
    n = plot.x.shape[0]
    keep = (np.sort(np.random.default_rng(0).choice(n, SCATTER_POINTS, replace=False))
            if n > SCATTER_POINTS else np.arange(n))
    x, y, ok = plot.x[keep], plot.y[keep], plot.feasible[keep]
    for i in range(m):
        for j in range(d):
            ax = axes[i, j]
            for part, color, label in ((~ok, "#bbbbbb", "infeasible"), (ok, "C0", "feasible")):
                ax.plot(x[part, j], y[part, i], ".", markersize=2.5, color=color, rasterized=True,
                        label=label, linestyle="none")
            if i == m - 1:
                ax.set_xlabel(plot.xlabels[j])
            if j == 0:
                ax.set_ylabel(plot.ylabels[i])
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles[::-1], labels[::-1], loc="outside upper right", ncols=2, markerscale=3, frameon=False)
    return _to_svg(fig)


@_styled
def bar_chart_svg(plot: BarChart) -> str:
    """Draw a :class:`~workbench.figures.BarChart`: per category (top down) one horizontal bar per
    series in the colour cycle, its interval as an error bar, the legend outside the data."""
    k, m = len(plot.categories), len(plot.values)
    fig = Figure(figsize=(_SIZE[0], 0.9 + 0.28 * k * max(m, 1) + 0.2 * k), layout="constrained")
    ax = fig.add_subplot()
    height = 0.8 / max(m, 1)
    rows = np.arange(k)[::-1]  # the first category on top
    for s, (label, values) in enumerate(plot.values.items()):
        y = rows + 0.4 - height * (s + 0.5)
        ci = plot.intervals[label]
        err = np.vstack([values - ci[:, 0], ci[:, 1] - values])
        ax.barh(y, values, height=height * 0.92, color=f"C{s}", label=label)
        ok = np.isfinite(err).all(axis=0)
        if ok.any():
            ax.errorbar(values[ok], y[ok], xerr=np.abs(err[:, ok]), fmt="none", ecolor="#333333",
                        elinewidth=1, capsize=2.5)
    ax.set_yticks(rows, plot.categories)
    ax.grid(axis="y", visible=False)
    ax.axvline(0.0, color="#555555", linewidth=0.8)
    ax.set_xlabel(plot.xlabel)
    ax.set_ylabel("input")
    _legend_or_note(ax, "nothing to draw")
    return _to_svg(fig)


_DRAW = {LinePlot: line_plot_svg, MatrixTable: matrix_table_html, ContourPlot: contour_svg,
         BodePlot: bode_svg, ScatterMatrix: scatter_matrix_svg, BarChart: bar_chart_svg}


def figure_markup(figure: FigureData) -> str:
    """Draw any :data:`~workbench.figures.Figure` kind: the ``<svg>`` of a plot, the ``<table>`` of a
    table (its caption is the page's)."""
    return _DRAW[type(figure)](figure)


def step_curve(history: Sequence[Sequence[float]], grid: np.ndarray, sense: str) -> np.ndarray:
    """Best-so-far value of a step history on an evaluation grid.

    Parameters
    ----------
    history
        ``[[evaluations, value], ...]``; missing and non-finite values are ignored.
    grid
        Evaluation counts at which to read the curve.
    sense
        ``"min"`` or ``"max"``: which way is better.

    Returns
    -------
    numpy.ndarray
        Same shape as ``grid``; NaN before the first recorded evaluation, the
        last best-so-far value after the final one.
    """
    h = best_so_far(history, sense)
    out = np.full(np.shape(grid), np.nan)
    idx = np.searchsorted(h[:, 0], grid, side="right") - 1
    seen = idx >= 0
    out[seen] = h[idx[seen], 1]
    return out


def _last_evaluation(runs: Sequence[Sequence[Sequence[float]]]) -> float | None:
    """The largest evaluation count with a finite value in any of ``runs``."""
    ends = [h[-1, 0] for h in (best_so_far(r, "min") for r in runs) if len(h)]
    return float(max(ends)) if ends else None


def median_band(runs: Sequence[Sequence[Sequence[float]]], grid: np.ndarray,
                sense: str) -> np.ndarray:
    """25th percentile, median and 75th percentile of runs' best-so-far curves.

    Parameters
    ----------
    runs
        Run histories (``[[evaluations, value], ...]``), e.g. one per seed.
    grid
        Evaluation counts at which to read the curves (:func:`step_curve`).
    sense
        ``"min"`` or ``"max"``.

    Returns
    -------
    numpy.ndarray
        ``(3, len(grid))``: the percentiles over the runs that have a value at
        each grid point; NaN where none has, and beyond the last evaluation
        any run recorded.
    """
    grid = np.asarray(grid, dtype=float)
    band = np.full((3, grid.size), np.nan)
    last = _last_evaluation(runs)
    curves = np.array([step_curve(h, grid, sense) for h in runs]).reshape(-1, grid.size)
    count = np.isfinite(curves).sum(axis=0)
    seen = (count > 0) & (grid <= (last if last is not None else -np.inf))
    ordered = np.sort(curves, axis=0)  # NaN last: the first count[j] rows of column j are its values
    for k in np.unique(count[seen]):  # np.nanpercentile, a column at a time, is much slower
        columns = seen & (count == k)
        band[:, columns] = np.percentile(ordered[:k, columns], [25, 50, 75], axis=0)
    return band


@_styled
def convergence_svg(histories: Mapping[str, Sequence[Sequence[Sequence[float]]]], *,
                    sense: str = "min", ylabel: str = "best feasible objective",
                    target: float | None = None, target_label: str = "best known",
                    colors: Mapping[str, str] | None = None) -> str:
    """Median best-so-far vs evaluations per solver, with the IQR across seeds.

    Each run's step history is read on a common, log-spaced evaluation grid
    (:func:`median_band`); a solver's curve ends, with its marker, at the last
    evaluation any of its runs recorded; a solver without a feasible point is
    still in the legend. Solvers keep their colour, line style and marker in
    every report (:func:`workbench.figures.series_style`). The y axis is
    logarithmic when every value is positive and a target is drawn (a gap to
    the best known value and its success threshold) or the values span more
    than a factor 20; a linear axis spans at least :data:`RTOL` / 100 of the
    largest value, so rounding noise is not magnified into a curve.

    Parameters
    ----------
    histories
        Solver name to a list of run histories (``[[evaluations, value], ...]``).
    sense
        ``"min"`` or ``"max"``.
    ylabel
        Y-axis label, with units.
    target
        A value to draw as a dashed line (the best known value, a threshold).
    target_label
        Its legend entry.
    colors
        Solver name to a colour replacing its own (default: the solver's own,
        :func:`workbench.figures.series_style`).

    Returns
    -------
    str
        The ``<svg>`` element.
    """
    fig, ax = _figure()
    histories = {s: [best_so_far(h, sense) for h in runs] for s, runs in histories.items()}
    points = np.vstack([h for runs in histories.values() for h in runs] or [np.zeros((0, 2))])
    if len(points):
        ends = [e for runs in histories.values() if (e := _last_evaluation(runs)) is not None]
        lo = max(points[:, 0].min(), 1.0)
        hi = max(max(ends), lo * 1.0001)
        grid = np.unique([*np.geomspace(lo, hi, GRID_POINTS), *ends])
        ax.set_xscale("log")
        values = [*points[:, 1], *([target] if target is not None else [])]
        if min(values) > 0 and (target is not None or max(values) / min(values) > 20):
            ax.set_yscale("log")
        else:
            _widen_to_noise(ax, np.asarray(values, dtype=float))
    styles = _solver_styles(histories, colors)
    for solver, runs in histories.items():
        style = styles[solver]
        q25, med, q75 = median_band(runs, grid, sense) if len(points) else np.full((3, 0), np.nan)
        seen = np.isfinite(med)
        if not seen.any():  # still in the legend: a solver that never found a feasible point
            ax.plot([], [], linestyle=style.linestyle, color=style.color, marker=style.marker,
                    label=f"{solver} (no feasible point)")
            continue
        label = f"{solver} (median of {len(runs)})" if len(runs) > 1 else solver
        ax.step(grid[seen], med[seen], where="post", linewidth=1.5, label=label, color=style.color,
                linestyle=style.linestyle)
        _titled(ax.plot(grid[seen][-1], med[seen][-1], style.marker, markersize=4, color=style.color),
                label)
        if len(runs) > 1:
            ax.fill_between(grid[seen], q25[seen], q75[seen], step="post", alpha=0.2,
                            color=style.color, linewidth=0)
    if target is not None:
        ax.axhline(target, color="#555555", linestyle="--", linewidth=0.9, label=target_label)
    ax.set_xlabel("model evaluations")
    ax.set_ylabel(ylabel)
    _legend_or_note(ax, "no feasible history recorded")
    return _to_svg(fig)


_BASELINE_MARKER = "*"  # the baseline design in objective space: a black star


@_styled
def pareto_svg(fronts: Mapping[str, Sequence[np.ndarray]], *, xlabel: str, ylabel: str,
               zlabel: str | None = None, best: Mapping[str, int] | None = None,
               reference: str | None = None, colors: Mapping[str, str] | None = None,
               baseline: Sequence[float] | None = None) -> str:
    """Pareto fronts in the plane of the first two objectives, or, with ``zlabel``, the three pairwise
    projections of the first three (a lower-triangle scatter matrix: objective 2 over 1, 3 over 1, 3
    over 2; the legend in the fourth cell).

    Parameters
    ----------
    fronts
        Solver name to a list of fronts, one per run, each ``(m, >= 2)`` raw
        objective values (``(m, >= 3)`` with ``zlabel``).
    xlabel, ylabel, zlabel
        Axis labels for the first, second and third objective, with units.
    best
        Solver name to the index of its best run (by hypervolume): drawn bold,
        the other runs thin, showing the spread across seeds.
    reference
        The solver whose front is the reference (the gradient ε-constraint
        sweep): a dashed line with open markers (open markers only in a projection of three, where a line
        through the sweep's order means nothing), beneath the others.
    colors
        Solver name to matplotlib colour (as in :func:`convergence_svg`).
    baseline
        Raw objective values of the baseline design: a black star on top.

    Returns
    -------
    str
        The ``<svg>`` element.
    """
    pairs = [(0, 1)] if zlabel is None else [(0, 1), (0, 2), (1, 2)]
    labels = [xlabel, ylabel, zlabel]
    if zlabel is None:
        fig, ax = _figure()
        axes = [ax]
    else:
        fig = Figure(figsize=(_SIZE[0], 5.6), layout="constrained")
        grid = fig.subplots(2, 2)
        axes, legend_cell = [grid[0, 0], grid[1, 0], grid[1, 1]], grid[0, 1]
    best = dict(best or {})
    styles = _solver_styles(fronts, colors)
    for ax, (i, j) in zip(axes, pairs, strict=True):
        _draw_fronts(ax, fronts, i, j, best, reference, styles, joined=zlabel is None)
        if baseline is not None:
            _titled(ax.plot(baseline[i], baseline[j], _BASELINE_MARKER, color="black", markersize=9,
                            zorder=6, label="baseline", linestyle="none"), "baseline")
        ax.set_xlabel(labels[i])
        ax.set_ylabel(labels[j])
    if zlabel is None:
        _legend_or_note(axes[0], "no Pareto front recorded")
    else:
        legend_cell.axis("off")
        handles, names = axes[0].get_legend_handles_labels()
        if handles:
            legend_cell.legend(handles, names, frameon=False, fontsize=8, loc="center")
        else:
            legend_cell.text(0.5, 0.5, "no Pareto front recorded", ha="center", va="center", color="#777777")
    return _to_svg(fig)


def _draw_fronts(ax: Axes, fronts: Mapping[str, Sequence[np.ndarray]], i: int, j: int,
                 best: Mapping[str, int], reference: str | None, styles: Mapping[str, SeriesStyle],
                 joined: bool) -> None:
    """Every run's front in the plane of objectives ``i`` and ``j`` (see :func:`pareto_svg`)."""
    for solver in fronts:
        color, marker = styles[solver].color, styles[solver].marker
        runs = [np.atleast_2d(np.asarray(F, dtype=float)) for F in fronts[solver]]
        runs = [F[np.argsort(F[:, i])] for F in runs if F.size]
        if not runs:
            continue
        pick = min(best.get(solver, 0), len(runs) - 1)
        for k, F in enumerate(runs):
            x, y = _subsample(F[:, i], F[:, j])
            if solver == reference and k == pick:
                label = f"{solver} (reference)"
                _titled(ax.plot(x, y, marker, linestyle="--" if joined else "none", color=color,
                                markersize=4.5, linewidth=0.9, markerfacecolor="none", label=label,
                                zorder=2), label)
            elif k == pick:
                label = f"{solver} (best of {len(runs)})" if len(runs) > 1 else solver
                _titled(ax.plot(x, y, marker, linestyle="none", color=color, markersize=3.0, zorder=4,
                                label=label), label)
            else:
                _titled(ax.plot(x, y, ".", color=color, markersize=2.5, alpha=0.4, zorder=3),
                        f"{solver} (run {k + 1} of {len(runs)})")


@_styled
def ecdf_svg(curves: Mapping[str, Sequence[tuple[float, float]]], *, n_runs: Mapping[str, int],
             xmax: float, colors: Mapping[str, str] | None = None,
             ylabel: str = "fraction of runs on target") -> str:
    """Runtime ECDFs: fraction of each solver's runs (or (run, target) pairs) on target by N
    evaluations (log x).

    Parameters
    ----------
    curves
        Solver name to its ECDF steps ``[(evaluations, fraction), ...]``
        (:func:`workbench.report.statistics.ecdf`); a solver with no step
        (never on target) is a line at 0, still in the legend.
    n_runs
        Solver name to its number of runs, for the legend.
    xmax
        Where the curves end: the largest evaluation count of the comparison.
    colors
        Solver name to matplotlib colour (as in :func:`convergence_svg`).
    ylabel
        What the fraction counts.

    Returns
    -------
    str
        The ``<svg>`` element.
    """
    fig, ax = _figure()
    styles = _solver_styles(curves, colors)
    starts = [steps[0][0] for steps in curves.values() if steps]
    lo = max(min(starts, default=1.0) / 2, 1.0)  # every curve starts at 0 left of its first step
    for solver, steps in curves.items():
        style, runs = styles[solver], n_runs.get(solver, len(steps))
        if not steps:  # never on target: a line at 0, and in the legend
            ax.plot([lo, max(xmax, lo)], [0.0, 0.0], linewidth=1.5, color=style.color,
                    linestyle=style.linestyle, label=f"{solver} ({runs} runs, none on target)")
            continue
        n, frac = np.array(steps, dtype=float).T
        x = np.r_[lo, n, max(xmax, n[-1])]
        y = np.r_[0.0, frac, frac[-1]]
        ax.step(x, y, where="post", linewidth=1.5, color=style.color, linestyle=style.linestyle,
                label=f"{solver} ({runs} runs)")
        _titled(ax.plot(n, frac, style.marker, color=style.color, markersize=4, markerfacecolor="none",
                        linestyle="none"), f"{solver} ({runs} runs)")
    if curves:
        ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("model evaluations")
    ax.set_ylabel(ylabel)
    _legend_or_note(ax, "no run reached the target")
    return _to_svg(fig)


def _legend_or_note(ax: Axes, note: str) -> None:
    """A legend outside the data area, to the right of the axes (the constrained layout makes
    room for it), when something was drawn; else ``note`` in the middle of the axes."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.get_figure().legend(handles, labels, frameon=False, fontsize=8, loc="outside right upper")
    else:
        ax.text(0.5, 0.5, note, transform=ax.transAxes, ha="center", va="center", color="#777777")


def _widen_to_noise(ax: Axes, values: np.ndarray) -> None:
    """Let a linear y axis span at least :data:`RTOL` / 100 of the largest ``|values|``, centred on
    them: differences below that (rounding, a solver's last digits) are not drawn as a curve."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return
    lo, hi = float(finite.min()), float(finite.max())
    floor = RTOL / 100 * float(np.abs(finite).max())
    if floor > 0 and hi - lo < floor:
        middle = (lo + hi) / 2
        ax.set_ylim(middle - floor, middle + floor)
