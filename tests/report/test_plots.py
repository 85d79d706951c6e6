"""Report figures: step curves and bands by hand, SVG that inlines cleanly."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections import Counter

import numpy as np
import pytest

from workbench.figures import LINESTYLES, PALETTE, Curve, LinePlot, curves_of, series_style, series_styles
from workbench.report import plots
from workbench.report.plots import (
    MAX_POINTS,
    convergence_svg,
    ecdf_svg,
    line_plot_svg,
    median_band,
    pareto_svg,
    step_curve,
)

NAN = np.nan


def test_step_curve_holds_the_best_so_far():
    history = [[10, 5.0], [20, 7.0], [30, 3.0]]
    grid = np.array([5, 10, 15, 25, 30, 100])
    np.testing.assert_array_equal(step_curve(history, grid, "min"), [NAN, 5, 5, 5, 3, 3])
    np.testing.assert_array_equal(step_curve(history, grid, "max"), [NAN, 5, 5, 7, 7, 7])
    assert np.isnan(step_curve([], grid, "min")).all()
    # missing and non-finite entries (a run without a feasible point yet) are skipped
    np.testing.assert_array_equal(step_curve([[5, None], [10, np.inf], [20, 2.0]], grid, "min"),
                                  [NAN, NAN, NAN, 2, 2, 2])


def test_median_band_across_runs():
    runs = [[[1, 4.0], [10, 1.0]], [[1, 6.0], [5, 2.0]], [[2, 5.0]]]
    q25, med, q75 = median_band(runs, np.array([0.5, 1, 2, 5, 10, 20]), "min")
    # at 1: runs 1, 2 -> {4, 6}; at 2: {4, 6, 5}; at 5: {4, 2, 5}; at 10: {1, 2, 5}; 20 is past the end
    np.testing.assert_allclose(med, [NAN, 5, 5, 4, 2, NAN])
    np.testing.assert_allclose(q25, [NAN, 4.5, 4.5, 3, 1.5, NAN])
    np.testing.assert_allclose(q75, [NAN, 5.5, 5.5, 4.5, 3.5, NAN])


def _transmissibility(n: int, curves: dict[str, np.ndarray]) -> LinePlot:
    return LinePlot("transmissibility", curves_of(np.logspace(-1, 2, n), curves), xlabel="frequency (Hz)",
                    ylabel="|H|")


FIGURES = {
    "transmissibility": lambda: line_plot_svg(
        _transmissibility(5000, {"baseline": np.ones(5000), "optimised": np.linspace(1, 2, 5000)})),
    "every-style": lambda: line_plot_svg(LinePlot(
        "styles", {"ellipse": Curve(np.cos(np.linspace(0, 6.3, 50)), np.sin(np.linspace(0, 6.3, 50))),
                   "readings": Curve([0.1, 0.5, 0.9], [0.2, -0.4, 0.3], "markers"),
                   "ground": Curve([-1, 1], [0, 0], "reference"),
                   "estimate": Curve([0.0], [0.0], "highlight")},
        xlabel="x (m)", ylabel="z (m)", xscale="linear", yscale="linear", equal_aspect=True)),
    "convergence": lambda: convergence_svg(
        {"ga": [[[1, 3.0], [100, 1.0]], [[1, 2.0], [50, 1.5]]], "ipopt": [[[4, 1.0]]]}, target=1.0),
    "convergence-empty": lambda: convergence_svg({}),
    "pareto": lambda: pareto_svg(
        {"nsga2": [np.array([[1.0, 3.0], [2.0, 2.0]])], "ipopt": [np.array([[1, 2.5]])]},
        xlabel="f", ylabel="g", reference="ipopt"),
    "pareto-empty": lambda: pareto_svg({}, xlabel="f", ylabel="g"),
}


@pytest.mark.parametrize("name", FIGURES)
def test_svg_is_inline_text_and_small(name):
    svg = FIGURES[name]()
    assert svg.startswith("<svg") and svg.endswith("</svg>")
    assert "<?xml" not in svg and "<!DOCTYPE" not in svg and "<image" not in svg
    assert "<text" in svg  # svg.fonttype = "none": labels stay text, no glyph paths
    assert len(svg) < 60_000


def test_lines_are_subsampled():
    svg = line_plot_svg(_transmissibility(20_000, {"a": np.ones(20_000)}))
    longest = max(len(chunk) for chunk in svg.split('d="')[1:])
    assert longest < 30 * MAX_POINTS  # a path of ~MAX_POINTS vertices, not 20 000


def test_svg_is_deterministic():
    args = ({"ga": [[[1, 3.0], [100, 1.0]]]},)
    assert convergence_svg(*args) == convergence_svg(*args)


def _savefig_svg(fig) -> str:
    """matplotlib's own serialisation: ``savefig`` with its layout pass, our tick labels and point
    titles."""
    plots._format_ticks(fig)
    return plots._svg_text(fig)


@pytest.mark.parametrize("name", FIGURES)
def test_laying_out_once_gives_the_svg_savefig_gives(monkeypatch, name):
    ours = FIGURES[name]()
    monkeypatch.setattr(plots, "_to_svg", _savefig_svg)
    assert FIGURES[name]() == ours


def _drawn_axes(monkeypatch, plot: LinePlot):
    """The matplotlib axes :func:`line_plot_svg` draws ``plot`` on (serialisation skipped)."""
    figures = []
    monkeypatch.setattr(plots, "_to_svg", lambda fig: figures.append(fig) or "")
    line_plot_svg(plot)
    return figures[0].axes[0]


def test_each_curve_is_drawn_in_its_declared_style(monkeypatch):
    ax = _drawn_axes(monkeypatch, LinePlot(
        "styles", {"ellipse": Curve([1.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
                   "readings": Curve([0.1, 0.5, 0.9], [0.2, -0.4, 0.3], "markers"),
                   "ground": Curve([-1, 1], [0, 0], "reference"),
                   "estimate": Curve([0.0], [0.0], "highlight"), "wheels": Curve([1.0], [1.0], "highlight")},
        xlabel="x (m)", ylabel="z (m)", xscale="linear", yscale="log", colors={"readings": "#123456"},
        equal_aspect=True))
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert lines["ellipse"].get_linestyle() == "-" and lines["ellipse"].get_marker() == "None"
    assert lines["ellipse"].get_color() == "C0"  # the first cycle colour: readings has its own
    # independent readings: markers, no line joining them, in the colour asked for
    assert lines["readings"].get_linestyle() == "None" and lines["readings"].get_marker() == "o"
    assert lines["readings"].get_color() == "#123456"
    np.testing.assert_array_equal(lines["readings"].get_xydata(), [[0.1, 0.2], [0.5, -0.4], [0.9, 0.3]])
    assert lines["ground"].get_linestyle() == "--"
    assert [lines[k].get_marker() for k in ("estimate", "wheels")] == ["o", "s"]  # a shape each
    assert {lines[k].get_color() for k in ("estimate", "wheels")} == {"black"}
    assert ax.get_aspect() == 1.0 and (ax.get_xscale(), ax.get_yscale()) == ("linear", "log")
    assert _legend_texts(ax.get_figure()) == list(lines)


@pytest.mark.parametrize(("build", "message"), [
    (lambda: Curve([1.0, 2.0], [1.0]), "same length, got 2 and 1"),
    (lambda: Curve([[1.0]], [[1.0]]), "one-dimensional"),
    (lambda: Curve([1.0], [1.0], "dotted"), "curve style 'dotted' is not one of line, markers"),
    (lambda: LinePlot("c", {}, xlabel="x", ylabel="y", xscale="symlog"), "xscale 'symlog' is not one of"),
    (lambda: LinePlot("c", {"a": ([1.0], [1.0])}, xlabel="x", ylabel="y"), "curve 'a' is a tuple"),
])
def test_malformed_figure_data_is_refused(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_curve_data_is_a_frozen_copy():
    x = np.array([1.0, 2.0])
    curve = Curve(x, x ** 2)
    x[0] = 5.0
    assert curve.x[0] == 1.0 and not curve.x.flags.writeable


# ------------------------------------------------------------ issue 12: plot defects
def _drawn_figure(monkeypatch, build):
    """The matplotlib figure ``build()`` draws, as serialised (laid out and drawn once)."""
    figures = []
    serialise = plots._to_svg
    monkeypatch.setattr(plots, "_to_svg", lambda fig: figures.append(fig) or serialise(fig))
    build()
    return figures[0]


def _legend_texts(fig) -> list[str]:
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    return [t.get_text() for legend in legends for t in legend.get_texts()]


@pytest.mark.parametrize("name", [n for n in FIGURES if not n.endswith("-empty")] + ["ecdf"])
def test_legend_is_outside_the_data_area(monkeypatch, name):
    build = FIGURES.get(name, lambda: ecdf_svg({"ipopt": [(16, 1.0)], "ga": []}, n_runs={"ga": 3}, xmax=2000))
    fig = _drawn_figure(monkeypatch, build)
    renderer = fig.canvas.get_renderer() if hasattr(fig.canvas, "get_renderer") else fig._get_renderer()
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    assert legends
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            if ax.axison:  # the legend cell of a scatter matrix has no axes drawn
                data = ax.get_window_extent(renderer)
                # disjoint boxes: no pixel of the legend on the axes' data area
                assert box.x0 >= data.x1 or box.x1 <= data.x0 or box.y0 >= data.y1 or box.y1 <= data.y0


def test_equal_aspect_draws_one_millimetre_as_long_on_both_axes(monkeypatch):
    t = np.linspace(0, 2 * np.pi, 200)  # the CoG close-up of the issue: a 6.69 × 2.28 mm ellipse
    plot = LinePlot("close-up", {"95 % confidence ellipse": Curve(6.69 * np.cos(t), 2.28 * np.sin(t)),
                                 "estimate": Curve([0.0], [0.0], "highlight")},
                    xlabel="x (mm)", ylabel="z (mm)", xscale="linear", yscale="linear", equal_aspect=True)
    ax = _drawn_figure(monkeypatch, lambda: line_plot_svg(plot)).axes[0]
    (x0, y0), (x1, y1) = ax.transData.transform([[0.0, 0.0], [1.0, 1.0]])
    # matplotlib's adjustable="datalim" leaves a mismatch below 0.5 % (Axes.apply_aspect)
    assert (x1 - x0) / (y1 - y0) == pytest.approx(1.0, rel=5e-3)


def test_a_flat_single_run_has_no_offset_notation_and_no_magnified_noise(monkeypatch):
    # the single-run plot: a converged value with 1e-13 noise in its last digits
    history = [[1, 0.5306], *([k, 0.5306 + 1e-13 * (-1) ** k] for k in range(2, 40))]
    ax = _drawn_figure(monkeypatch, lambda: convergence_svg({"ipopt": [history]})).axes[0]
    assert ax.yaxis.get_offset_text().get_text() == "" and ax.xaxis.get_offset_text().get_text() == ""
    lo, hi = ax.get_ylim()
    assert hi - lo >= plots.RTOL / 100 * 0.5306  # differences below RTOL/100 are rounding, not progress
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text() and lo <= t.get_position()[1] <= hi]
    # plain numbers near the value itself (0.5305996 … 0.5306004), not "+5.306e-1" beside the axis
    assert labels and all(abs(float(label) - 0.5306) <= hi - lo for label in labels)


def test_the_gap_to_the_best_known_value_is_on_a_log_axis(monkeypatch):
    gaps = [[1, 3e-4], [10, 2e-4], [20, 1e-4]]  # a factor 3: matplotlib's linear default before
    ax = _drawn_figure(monkeypatch, lambda: convergence_svg({"slsqp": [gaps]}, target=1e-4)).axes[0]
    assert ax.get_yscale() == "log" and ax.yaxis.get_offset_text().get_text() == ""


@pytest.mark.parametrize("span", [(1e-4, 1e-2), (1e-7, 3e-6), (0.002, 50.0), (2e-5, 9e-5)])
def test_tick_labels_use_one_notation_per_axis(monkeypatch, span):
    gaps = [[1, span[1]], [100, span[0]]]
    ax = _drawn_figure(monkeypatch, lambda: convergence_svg({"ga": [gaps]}, target=span[0])).axes[0]
    lo, hi = ax.get_ylim()
    ticks = [*ax.get_yticklabels(), *ax.get_yticklabels(minor=True)]
    labels = [t.get_text() for t in ticks if t.get_text() and lo <= t.get_position()[1] <= hi]
    assert labels
    assert len({"×10" in label for label in labels}) == 1, labels


def _line_styles(monkeypatch, build) -> dict[str, tuple[str, str]]:
    fig = _drawn_figure(monkeypatch, build)
    return {line.get_label().split(" (")[0]: (line.get_color(), line.get_linestyle())
            for line in fig.axes[0].get_lines() if not line.get_label().startswith("_")}


def test_a_solver_keeps_its_colour_and_line_style_in_every_report(monkeypatch):
    run = [[1, 3.0], [16, 1.0]]
    one = _line_styles(monkeypatch, lambda: convergence_svg({"ga": [run], "ipopt": [run]}))
    other = _line_styles(monkeypatch, lambda: convergence_svg({"ipopt": [run], "de": [run], "pso": [run]}))
    assert one["ipopt"] == other["ipopt"]
    ecdf = _line_styles(monkeypatch, lambda: ecdf_svg({"ipopt": [(16, 1.0)]}, n_runs={}, xmax=100))
    assert ecdf["ipopt"] == one["ipopt"]
    assert one["ipopt"][0] == series_style("ipopt").color in PALETTE


@pytest.mark.parametrize("names", [
    ["ipopt", "slsqp", "ga", "pso", "gapso", "ica", "de"],  # the 7-solver comparisons
    ["ipopt", "ica", "ga", "pso", "de", "hinf_balanced", "musyn", "lqg", "passive"],
    [f"s{i}" for i in range(20)],  # any names, as long as no colour has more than 4 of them
])
def test_solvers_of_one_figure_differ_in_colour_or_line_style(names):
    # IPOPT and SLSQP reach the same optimum in as many evaluations: one must not hide the other
    styles = series_styles(names)
    per_colour = max(sum(s.color == c for s in styles.values()) for c in PALETTE)
    assert per_colour <= len(LINESTYLES)
    assert len({(s.color, s.linestyle) for s in styles.values()}) == len(names)
    assert {k: v.color for k, v in styles.items()} == {k: series_style(k).color for k in names}


def test_a_solver_never_on_target_stays_in_the_legend(monkeypatch):
    fig = _drawn_figure(monkeypatch, lambda: ecdf_svg({"ipopt": [(16, 1.0)], "ga": []},
                                                      n_runs={"ipopt": 3, "ga": 3}, xmax=2000))
    assert _legend_texts(fig) == ["ipopt (3 runs)", "ga (3 runs, none on target)"]
    fig = _drawn_figure(monkeypatch, lambda: convergence_svg({"ipopt": [[[4, 1.0]]], "ga": [[[1, None]]]}))
    assert "ga (no feasible point)" in _legend_texts(fig)


def test_a_matrix_table_is_drawn_as_an_html_table_with_every_value_and_blanks():
    from workbench.figures import MatrixTable
    from workbench.report.plots import figure_markup

    table = MatrixTable("Correlation", ("x", "y"), ("x", "y"), ((1.0, -0.25), (None, 1.0)))
    html = figure_markup(table)
    assert html.count("<tr>") == 3 and "-0.25" in html and "—" in html
    with pytest.raises(ValueError, match="2 rows and 2 columns"):
        MatrixTable("bad", ("x", "y"), ("x", "y"), ((1.0,), (0.0, 1.0)))


def _disc_contour(**kwargs):
    """z = x + y on [0, 1]², feasible inside the disc x² + y² <= 0.5 (its g = x² + y² - 0.5 a
    boundary), an optimum on the circle and a boundary that never reaches zero on the plane."""
    from workbench.figures import ContourPlot

    x, y = np.linspace(0, 1, 41), np.linspace(0, 1, 31)
    X, Y = np.meshgrid(x, y)
    g = X ** 2 + Y ** 2 - 0.5
    return ContourPlot("disc", x, y, X + Y, g <= 0, "load (kN)", "slip (%)", "efficiency (%)",
                       boundaries={"disc": g, "never active": g + 10}, points={"optimum": (0.5, 0.5)},
                       **kwargs)


def test_a_contour_plot_has_a_colour_bar_label_a_hatched_grey_infeasible_region_and_its_legend(monkeypatch):
    from matplotlib.contour import ContourSet

    from workbench.report.plots import contour_svg, figure_markup

    plot = _disc_contour()
    svg = figure_markup(plot)
    assert svg.startswith("<svg") and "<image" not in svg
    assert ">efficiency (%)<" in svg  # the colour bar's label, as text
    assert "<pattern" in svg and "#c8c8c8" in svg  # the hatch pattern and the grey fill
    fig = _drawn_figure(monkeypatch, lambda: contour_svg(plot))
    assert _legend_texts(fig) == ["infeasible", "disc", "optimum"]  # "never active" does not cross
    ax, colour_bar = fig.axes
    assert colour_bar.get_ylabel() == "efficiency (%)"
    hatched = [c for c in ax.collections if isinstance(c, ContourSet) and c.hatches[0]]
    assert len(hatched) == 1
    region = hatched[0].get_paths()[0]
    # the mask is drawn at its 0.5 level, so the hatched edge lies within one grid cell (0.033) of
    # the circle r = 0.707: points 0.05 or more from it are on their side
    assert region.contains_point((0.9, 0.9)) and region.contains_point((0.3, 0.7))
    assert not region.contains_point((0.2, 0.2)) and not region.contains_point((0.45, 0.45))
    renderer = fig._get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    for axes in fig.axes:  # the legend beside the axes and the colour bar, never on them
        box = axes.get_window_extent(renderer)
        assert legend.x0 >= box.x1 or legend.x1 <= box.x0 or legend.y0 >= box.y1 or legend.y1 <= box.y0


def test_a_contour_plot_refuses_grids_of_the_wrong_shape_and_undefined_feasible_values():
    from workbench.figures import ContourPlot

    x, y = np.linspace(0, 1, 4), np.linspace(0, 1, 3)
    with pytest.raises(ValueError, match=r"shape \(3, 4\)"):
        ContourPlot("bad", x, y, np.zeros((4, 3)), np.ones((3, 4), bool), "x", "y", "z")
    z = np.zeros((3, 4))
    z[0, 0] = np.nan
    with pytest.raises(ValueError, match="finite wherever the point is feasible"):
        ContourPlot("bad", x, y, z, np.ones((3, 4), bool), "x", "y", "z")
    with pytest.raises(ValueError, match="strictly increasing"):
        ContourPlot("bad", x[::-1], y, np.zeros((3, 4)), np.ones((3, 4), bool), "x", "y", "z")


# ------------------------------------------------------------ hover titles on marker points
_SVG_NS = {"svg": "http://www.w3.org/2000/svg"}


def _point_titles(svg: str) -> list[list[str]]:
    """Each titled ``<use>`` marker's title split into its lines (the SVG parsed as XML, so it is
    well formed and the titles unescaped)."""
    return [t.text.split("\n") for t in ET.fromstring(svg).iterfind(".//svg:use/svg:title", _SVG_NS)]


def _reads(line: str, label: str) -> float:
    """The coordinate of a title line ``label = value``, the value read back from the report's
    notation (``2.5×10⁻⁷``, ``1,500``)."""
    name, value = line.rsplit(" = ", 1)
    assert name == label, line
    value = value.replace(",", "").translate(str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-"))
    mantissa, _, exponent = value.partition("×10")
    return float(mantissa) * 10.0 ** int(exponent or 0)


def test_every_marker_point_has_a_title_with_its_series_and_coordinates():
    x = np.array([0.1, 0.5, NAN, 0.9, 1234.5])
    y = np.array([0.2, -0.4, 0.3, 2.5e-7, 8.0])
    svg = line_plot_svg(LinePlot("styles", {
        "fit": Curve(np.linspace(0, 1, 50), np.linspace(0, 1, 50)),  # a line: no markers, no titles
        "readings <raw & unfiltered>": Curve(x, y, "markers"),
        "estimate": Curve([0.25], [0.75], "highlight")},
        xlabel="x (m)", ylabel="z (m)", xscale="linear", yscale="linear"))
    titles = _point_titles(svg)
    finite = np.isfinite(x) & np.isfinite(y)  # the NaN point is not drawn, so it has no title
    expected = [("readings <raw & unfiltered>", a, b) for a, b in zip(x[finite], y[finite])]
    expected.append(("estimate", 0.25, 0.75))
    assert [t[0] for t in titles] == [e[0] for e in expected]
    for (_, xt, yt), (_, a, b) in zip(titles, expected, strict=True):
        # 4 significant digits: a relative rounding error of at most 5×10⁻⁴
        assert _reads(xt, "x (m)") == pytest.approx(a, rel=5e-4)
        assert _reads(yt, "z (m)") == pytest.approx(b, rel=5e-4)


def test_convergence_end_markers_and_ecdf_steps_are_titled_with_their_values():
    # ga's runs end at 100 (1.0) and 50 (1.5, kept after its end): median 1.25 at 100; ipopt's one run
    # ends at 4 with 1.0 — worked out by hand from the step histories
    svg = convergence_svg({"ga": [[[1, 3.0], [100, 1.0]], [[1, 2.0], [50, 1.5]]], "ipopt": [[[4, 1.0]]]},
                          ylabel="f (m)")
    assert _point_titles(svg) == [["ga (median of 2)", "model evaluations = 100", "f (m) = 1.25"],
                                  ["ipopt", "model evaluations = 4", "f (m) = 1"]]
    svg = ecdf_svg({"slsqp": [(24, 0.5), (30, 1.0)], "ga": []}, n_runs={"slsqp": 2, "ga": 3}, xmax=2000)
    assert _point_titles(svg) == [
        ["slsqp (2 runs)", "model evaluations = 24", "fraction of runs on target = 0.5"],
        ["slsqp (2 runs)", "model evaluations = 30", "fraction of runs on target = 1"]]


def test_point_titles_are_capped_and_deterministic_legend_entries_first():
    n = 3 * plots.MAX_TITLED_POINTS
    faint = [np.column_stack([np.linspace(1, 2, n), np.linspace(2, 1, n) + k]) for k in (1, 2)]
    bold = np.array([[1.0, 2.0], [2.0, 1.0]])
    svg = pareto_svg({"nsga2": [bold, *faint]}, xlabel="f (m)", ylabel="g (m)", best={"nsga2": 0})
    titles = _point_titles(svg)
    # the bold front's points first, then the faint runs' until the cap (each subsampled to MAX_POINTS)
    assert Counter(t[0] for t in titles) == {"nsga2 (best of 3)": 2,
                                             "nsga2 (run 2 of 3)": plots.MAX_TITLED_POINTS - 2}
    groups = [g for g in ET.fromstring(svg).iterfind(".//svg:g", _SVG_NS)
              if g.get("id", "").startswith("points-")]
    drawn = sum(len(g.findall(".//svg:use", _SVG_NS)) for g in groups)
    assert drawn == 2 + 2 * MAX_POINTS  # every point still drawn (the faint fronts subsampled)
    assert pareto_svg({"nsga2": [bold, *faint]}, xlabel="f (m)", ylabel="g (m)", best={"nsga2": 0}) == svg


@pytest.mark.parametrize("span", [(-10.0, 10.0), (-5.0, 12.5), (-0.1, 0.1), (-1e-4, 1e-4), (-5e-4, 1.25e-3)])
def test_every_linear_tick_label_reads_back_as_its_tick(monkeypatch, span):
    """Ticks 2.5 or 0.25 apart need one digit more than their decade (7.5, not 8; 1.25, not 1.2)."""
    x = np.linspace(*span, 20)
    plot = LinePlot("ramp", {"y": Curve(x, x)}, xlabel="x (m)", ylabel="y (m)", xscale="linear",
                    yscale="linear")
    ax = _drawn_figure(monkeypatch, lambda: line_plot_svg(plot)).axes[0]
    lo, hi = ax.get_ylim()
    for tick in ax.get_yticklabels():
        value = tick.get_position()[1]
        if not tick.get_text() or not lo <= value <= hi:
            continue
        text = tick.get_text().replace("−", "-").replace(",", "")
        if "×10" in text:
            mantissa, exponent = text.split("×10")
            power = int(exponent.translate(str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")))
            read = float(mantissa) * 10.0 ** power
        else:
            read = float(text)
        assert read == pytest.approx(value, rel=1e-9, abs=1e-12 * (hi - lo)), (text, value)


# ------------------------------------------------------------ issue 12: Bode diagrams
def _fourth_order(omega: np.ndarray, zeta: float = 0.2, wn: float = 10.0) -> np.ndarray:
    """Two identical second-order sections: the phase falls through −360°, where np.angle wraps."""
    s = 1j * omega
    return (wn ** 2 / (s ** 2 + 2 * zeta * wn * s + wn ** 2)) ** 2


def test_a_bode_diagram_draws_magnitude_in_db_and_the_unwrapped_phase(monkeypatch):
    """Against the closed form of (ω_n² / (s² + 2ζω_n s + ω_n²))²: magnitude 20 log10 |H| (dB; at ω_n it is
    −40 log10 2ζ), phase −2 atan2(2ζ ω ω_n, ω_n² − ω²) falling continuously from 0° to −360°; a second curve
    starting near −180° as +180° is drawn on the first one's branch; labels with units, legend outside."""
    from workbench.figures import BodePlot
    from workbench.report.plots import bode_svg, figure_markup

    omega = np.logspace(-1, 3, 300)
    zeta, wn = 0.2, 10.0
    h = _fourth_order(omega, zeta, wn)
    flipped = -np.conj(_fourth_order(omega, zeta, wn))  # phase 180° + 2 atan2(...): starts at +180°
    plot = BodePlot("fourth order", omega, {"design": h, "other": flipped}, unit="m/m")
    fig = _drawn_figure(monkeypatch, lambda: bode_svg(plot))
    top, bottom = fig.axes
    assert top.get_ylabel() == "magnitude (dB re 1 m/m)" and bottom.get_ylabel() == "phase (°)"
    assert bottom.get_xlabel() == "frequency (rad/s)" and top.get_xscale() == bottom.get_xscale() == "log"
    (mag, mag2), (phase, phase2) = top.get_lines(), bottom.get_lines()
    np.testing.assert_allclose(mag.get_xdata(), omega)  # 300 points: not subsampled
    # the closed form evaluated the same way twice: rounding only, 1e-9 dB / degrees
    expected_db = 40 * np.log10(wn ** 2 / np.abs(wn ** 2 - omega ** 2 + 2j * zeta * wn * omega))
    np.testing.assert_allclose(mag.get_ydata(), expected_db, atol=1e-9)
    expected_phase = -2 * np.degrees(np.arctan2(2 * zeta * wn * omega, wn ** 2 - omega ** 2))
    np.testing.assert_allclose(phase.get_ydata(), expected_phase, atol=1e-9)
    assert phase.get_ydata()[-1] < -350  # not wrapped back to 0°
    # the second curve: −H̄ has phase 180° − ∠H; drawn from −180° (the first curve's branch at ω[0] is 0°)
    np.testing.assert_allclose(phase2.get_ydata(), -180 - expected_phase, atol=1e-9)
    assert mag.get_color() != mag2.get_color() and phase.get_color() == mag.get_color()
    own = series_styles(["design", "other"])  # each label's own colour and line style, in every report
    assert [(ln.get_color(), ln.get_linestyle()) for ln in (mag, mag2)] == [
        (own[k].color, own[k].linestyle) for k in ("design", "other")]
    assert _legend_texts(fig) == ["design", "other"]
    renderer = fig._get_renderer()
    box = fig.legends[0].get_window_extent(renderer)
    for ax in fig.axes:  # the legend beside the axes, on no data
        assert box.x0 >= ax.get_window_extent(renderer).x1
    assert figure_markup(plot).startswith("<svg")
    with pytest.raises(ValueError, match="positive and increasing"):
        BodePlot("bad", omega[::-1], {"design": h[::-1]})
    with pytest.raises(ValueError, match="has shape"):
        BodePlot("bad", omega, {"design": h[:-1]})


def test_a_dashed_curve_is_a_line_in_its_own_colour(monkeypatch):
    ax = _drawn_axes(monkeypatch, LinePlot(
        "bounds", {"upper": Curve([1.0, 2.0], [2.0, 3.0]), "lower": Curve([1.0, 2.0], [1.0, 2.0], "dashed")},
        xlabel="ω (rad/s)", ylabel="μ", colors={"upper": "#332288", "lower": "#332288"}))
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert lines["lower"].get_linestyle() == "--" and lines["lower"].get_color() == "#332288"
    assert lines["upper"].get_linestyle() == "-"


def test_two_designs_of_one_colour_differ_in_line_style(monkeypatch):
    """Designs keep their own colour (series_style), and two names may share one (passive and yaw_lqg do):
    the second line of a colour is dash-dotted, never the dashed style a lower bound has."""
    shared = series_style("passive").color
    assert series_style("yaw_lqg").color == shared  # the collision this guards against
    ax = _drawn_axes(monkeypatch, LinePlot(
        "designs", {"passive": Curve([0.0, 1.0], [0.0, 1.0]), "yaw_lqg": Curve([0.0, 1.0], [1.0, 0.0]),
                    "yaw_hinf": Curve([0.0, 1.0], [0.5, 0.5])},
        xlabel="t (s)", ylabel="r (rad/s)", xscale="linear", yscale="linear",
        colors={s: series_style(s).color for s in ("passive", "yaw_lqg", "yaw_hinf")}))
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert lines["passive"].get_color() == lines["yaw_lqg"].get_color() == shared
    assert [lines[k].get_linestyle() for k in ("passive", "yaw_lqg", "yaw_hinf")] == ["-", "-.", "-"]
