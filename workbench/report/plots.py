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
from collections.abc import Mapping, Sequence
from functools import lru_cache

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_svg import FigureCanvasSVG
from matplotlib.figure import Figure
from matplotlib.ticker import Formatter

from workbench.figures import LinePlot
from workbench.report.formatting import format_number
from workbench.report.statistics import best_so_far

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


class _LogTickFormatter(Formatter):
    """Log-axis tick labels written like the report's numbers (``0.1``, ``10``, ``1×10⁻⁶``).

    Minor ticks are labelled (at 2, 3 and 5 × 10ⁿ) only when the axis spans
    less than about one decade, so it never goes unlabelled. Faster than
    matplotlib's mathtext labels, and no TeX-style glyph paths in the SVG.
    """

    def __init__(self, minor: bool = False):
        self.minor = minor

    def __call__(self, x: float, pos: int | None = None) -> str:
        if self.minor:
            lo, hi = sorted(self.axis.get_view_interval())
            if x <= 0 or lo <= 0 or hi / lo > 10 ** 1.2:
                return ""
            if round(x / 10 ** math.floor(math.log10(x) + 1e-9), 6) not in (2, 3, 5):
                return ""
        return _tick_label(x)


@lru_cache(maxsize=4096)
def _tick_label(x: float) -> str:
    """:func:`format_number` to 3 digits; matplotlib formats each tick many times per figure."""
    return format_number(x, 3)


def _figure() -> tuple[Figure, Axes]:
    fig = Figure(figsize=_SIZE, layout="constrained")
    return fig, fig.add_subplot()


def _to_svg(fig: Figure) -> str:
    """Serialise ``fig`` to the text of its ``<svg>`` element.

    The constrained layout is computed once, with the SVG renderer, and then
    frozen: ``savefig`` would otherwise first draw the whole figure invisibly
    to lay it out (the same SVG, about a fifth less time).
    """
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() == "log":
                axis.set_major_formatter(_LogTickFormatter())
                axis.set_minor_formatter(_LogTickFormatter(minor=True))
    FigureCanvasSVG(fig)
    fig.get_layout_engine().execute(fig)
    fig.set_layout_engine(None)
    buf = io.StringIO()
    fig.savefig(buf, format="svg", metadata={"Date": None})
    text = buf.getvalue()
    return text[text.index("<svg"):].strip()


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


_HIGHLIGHT_MARKERS = "osD^v"  # one shape per highlighted curve, in order
_REFERENCE_COLOR = "#555555"


@_styled
def line_plot_svg(plot: LinePlot) -> str:
    """Draw a :class:`~workbench.figures.LinePlot` (its caption is the page's, not drawn).

    Each curve is drawn by its style: ``"line"`` joined (subsampled to
    :data:`MAX_POINTS`), ``"markers"`` as coloured markers only, ``"reference"``
    as a thin dashed grey line, ``"highlight"`` as black markers of a different
    shape each, on top. Lines and markers take ``plot.colors``, else the colour
    cycle in order.

    Returns
    -------
    str
        The ``<svg>`` element.
    """
    fig, ax = _figure()
    cmap = _colors({k: c for k, c in plot.curves.items() if c.style in ("line", "markers")}, plot.colors)
    shapes = itertools.cycle(_HIGHLIGHT_MARKERS)
    for label, curve in plot.curves.items():
        if curve.style == "line":
            ax.plot(*_subsample(curve.x, curve.y), label=label, linewidth=1.4, color=cmap[label])
        elif curve.style == "markers":
            ax.plot(curve.x, curve.y, "o", label=label, markersize=4, color=cmap[label], linestyle="none")
        elif curve.style == "reference":
            ax.plot(*_subsample(curve.x, curve.y), "--", label=label, linewidth=0.9, color=_REFERENCE_COLOR)
        else:
            ax.plot(curve.x, curve.y, next(shapes), color="black", markersize=6, label=label, zorder=5,
                    linestyle="none")
    ax.set_xscale(plot.xscale)
    ax.set_yscale(plot.yscale)
    if plot.equal_aspect:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(plot.xlabel)
    ax.set_ylabel(plot.ylabel)
    if plot.curves:
        ax.legend(frameon=False)
    return _to_svg(fig)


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
    (:func:`median_band`); a solver's curve ends, with a dot, at the last
    evaluation any of its runs recorded.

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
        Solver name to matplotlib colour, to keep solvers alike across figures
        (default: the colour cycle in the order of ``histories``).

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
        colors = _colors(histories, colors)
        for solver, runs in histories.items():
            q25, med, q75 = median_band(runs, grid, sense)
            seen = np.isfinite(med)
            if not seen.any():
                continue
            label = f"{solver} (median of {len(runs)})" if len(runs) > 1 else solver
            ax.step(grid[seen], med[seen], where="post", linewidth=1.5, label=label,
                    color=colors[solver])
            ax.plot(grid[seen][-1], med[seen][-1], "o", markersize=3.5, color=colors[solver])
            if len(runs) > 1:
                ax.fill_between(grid[seen], q25[seen], q75[seen], step="post", alpha=0.2,
                                color=colors[solver], linewidth=0)
        ax.set_xscale("log")
        values = [*points[:, 1], *([target] if target is not None else [])]
        if min(values) > 0 and max(values) / min(values) > 20:
            ax.set_yscale("log")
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
    colors = _colors(fronts, colors)
    for ax, (i, j) in zip(axes, pairs, strict=True):
        _draw_fronts(ax, fronts, i, j, best, reference, colors, joined=zlabel is None)
        if baseline is not None:
            ax.plot(baseline[i], baseline[j], _BASELINE_MARKER, color="black", markersize=9, zorder=6,
                    label="baseline", linestyle="none")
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
                 best: Mapping[str, int], reference: str | None, colors: Mapping[str, str],
                 joined: bool) -> None:
    """Every run's front in the plane of objectives ``i`` and ``j`` (see :func:`pareto_svg`)."""
    for solver in fronts:
        color = colors[solver]
        runs = [np.atleast_2d(np.asarray(F, dtype=float)) for F in fronts[solver]]
        runs = [F[np.argsort(F[:, i])] for F in runs if F.size]
        if not runs:
            continue
        pick = min(best.get(solver, 0), len(runs) - 1)
        for k, F in enumerate(runs):
            x, y = _subsample(F[:, i], F[:, j])
            if solver == reference and k == pick:
                ax.plot(x, y, "--o" if joined else "o", color=color, markersize=4.5, linewidth=0.9,
                        markerfacecolor="none", label=f"{solver} (reference)", zorder=2)
            elif k == pick:
                ax.plot(x, y, "o", color=color, markersize=3.0, zorder=4,
                        label=f"{solver} (best of {len(runs)})" if len(runs) > 1 else solver)
            else:
                ax.plot(x, y, ".", color=color, markersize=2.5, alpha=0.4, zorder=3)


@_styled
def ecdf_svg(curves: Mapping[str, Sequence[tuple[float, float]]], *, n_runs: Mapping[str, int],
             xmax: float, colors: Mapping[str, str] | None = None) -> str:
    """Runtime ECDFs: fraction of each solver's runs on target by N evaluations (log x).

    Parameters
    ----------
    curves
        Solver name to its ECDF steps ``[(evaluations, fraction), ...]``
        (:func:`workbench.report.statistics.ecdf`); a solver with no step
        draws nothing.
    n_runs
        Solver name to its number of runs, for the legend.
    xmax
        Where the curves end: the largest evaluation count of the comparison.
    colors
        Solver name to matplotlib colour (as in :func:`convergence_svg`).

    Returns
    -------
    str
        The ``<svg>`` element.
    """
    fig, ax = _figure()
    colors = _colors(curves, colors)
    starts = [steps[0][0] for steps in curves.values() if steps]
    lo = max(min(starts, default=1.0) / 2, 1.0)  # every curve starts at 0 left of its first step
    for solver, steps in curves.items():
        if not steps:
            continue
        n, frac = np.array(steps, dtype=float).T
        x = np.r_[lo, n, max(xmax, n[-1])]
        y = np.r_[0.0, frac, frac[-1]]
        ax.step(x, y, where="post", linewidth=1.5, color=colors[solver],
                label=f"{solver} ({n_runs.get(solver, len(steps))} runs)")
    if starts:
        ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("model evaluations")
    ax.set_ylabel("fraction of runs on target")
    _legend_or_note(ax, "no run reached the target", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return _to_svg(fig)


def _legend_or_note(ax: Axes, note: str, **placement: object) -> None:
    """A legend (placed by matplotlib's ``loc`` etc. in ``placement``) when something was
    drawn, else ``note`` in the middle of the axes."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(frameon=False, fontsize=8, **placement)
    else:
        ax.text(0.5, 0.5, note, transform=ax.transAxes, ha="center", va="center", color="#777777")
