"""Design pages: a comparison whose every run is a controller design reads as designs, and
certificates are structured (records as one table, long arrays summarised) on every page.

The synthetic designs below have outputs chosen by hand, so each pass/fail is known from the
criterion alone: μ RP peak < 1 (the family's ``Column.below``) and travel ≤ 0.05 m (a spec
constraint, judged as ``ControlFamily.judge_design`` judges it: within 10⁻⁸ relative).
"""

from __future__ import annotations

import html as htmllib
import re
from pathlib import Path

import numpy as np
import pytest

from tests.report.test_render import section
from workbench.figures import Column, Curve, DesignRow, DesignSection, LinePlot
from workbench.problems.base import Constraint, ControlFamily, Objective, Output, Problem
from workbench.report import render_comparison, render_run
from workbench.result import Design, Result

ITERATIONS = [{"iteration": k, "d_order": 4, "fit_error": 0.1 / (k + 1), "gamma": 1.2 - 0.1 * k,
               "mu_upper": 1.1 - 0.1 * k, "mu_lower": 1.05 - 0.1 * k, "controller_order": 9 + 4 * k}
              for k in range(4)]
SERIES = np.linspace(0.5, 2.0, 300)  # min 0.5 = first, max 2 = last, by construction
ROOT = Path(__file__).resolve().parents[2]
# a nested mapping whose long text squeezes its keys: with the cell's overflow-wrap: anywhere alone a
# key's min-content width is one letter, and at 800 px the keys wrapped letter by letter
FULL_ORDER = {"controller_order": 17, "mu_verified_by": "μ bounds of the unscaled uncertain loop "
              "(D-scaling upper bound, power-iteration lower bound) at every frequency of the grid " * 3}


class Loop(ControlFamily):
    """A stand-in control family: designs are measured by two outputs, μ RP peak and travel."""

    name = "toy_loop"
    description = "Toy loop judged by its robust-performance μ and its travel"
    equations = "none"
    parameters = ()
    outputs = (Output("mu_rp_peak", "", "peak μ upper bound, robust performance"),
               Output("travel", "m", "RMS travel"),
               Output("spectral_abscissa", "1/s", "largest pole real part"))

    draw = True  # the μ figure (a test of a run page's certificate needs none)

    def model(self, values):
        raise NotImplementedError  # designs are measured by their solvers; nothing to evaluate

    def design_section(self, problem, results):
        best = self.best_designs(problem, results)
        rows = [DesignRow(s, {"mu_rp_peak": r.outputs["mu_rp_peak"], "order": r.outputs["order"]})
                for s, r in best.items()]
        w = np.logspace(-1, 2, 20)
        plot = LinePlot("μ over frequency.", {s: Curve(w, np.full(20, r.outputs["mu_rp_peak"]))
                                               for s, r in best.items()},
                        xlabel="frequency (rad/s)", ylabel="μ (RP)", yscale="linear")
        return DesignSection("Toy designs side by side.",
                             (Column("mu_rp_peak", "μ RP peak", below=1.0), Column("order", "order")),
                             tuple(rows), (plot,) if self.draw else ())


class TableOnlyLoop(Loop):
    draw = False


def loop_problem(constraints: bool = True, draw: bool = True) -> Problem:
    return Problem(name="toy-loop", family=Loop() if draw else TableOnlyLoop(), parameters={}, variables=[],
                   objectives=[Objective("mu_rp_peak", "min")],
                   constraints=[Constraint("travel", upper=0.05, unit="m")] if constraints else [],
                   title="Toy loop", spec_sha256="cd" * 32)


def design_result(problem: Problem, solver: str, mu: float, travel: float, order: int,
                  reported: dict | None = None, history: tuple = ()) -> Result:
    """A measured design run, judged by the family's rule: status infeasible when it violates travel;
    its ``history`` (of a norm no output measures) moves to ``Design.own_history``."""
    r = Result(problem=problem.name, spec_sha256=problem.spec_sha256, solver=solver, preset_sha256="ef" * 32,
               seed=0, status="feasible", n_evaluations=max(len(history), 1), wall_time_s=0.1,
               outputs={"mu_rp_peak": mu, "travel": travel, "order": order, "spectral_abscissa": -1.0},
               history=[list(h) for h in history],
               design=Design("hinf", history_of=None, reported=reported or {}), workbench_version="0.1.0")
    problem.family.judge_design(problem, r)
    return r


@pytest.fixture(scope="module")
def loop() -> Problem:
    return loop_problem()


@pytest.fixture(scope="module")
def quiet() -> Problem:
    """The same problem without the family's figure, for run pages (a figure costs a second)."""
    return loop_problem(draw=False)


@pytest.fixture(scope="module")
def designs(loop: Problem) -> list[Result]:
    """a passes both criteria; b misses μ < 1; c misses the spec's travel; d sits on both limits: μ = 1
    misses the strict < 1, travel = 0.05 meets ≤ 0.05."""
    return [design_result(loop, "a", 0.8, 0.04, 6, {"iterations": ITERATIONS, "full_order": FULL_ORDER},
                          history=((1, 1.1), (2, 0.9), (3, 0.8))),
            design_result(loop, "b", 1.2, 0.03, 4, {"spectrum": SERIES.tolist()}),
            design_result(loop, "c", 0.7, 0.06, 8),
            design_result(loop, "d", 1.0, 0.05, 2)]


@pytest.fixture(scope="module")
def page(loop: Problem, designs: list[Result], tmp_path_factory: pytest.TempPathFactory) -> str:
    """The design page of the four designs, rendered once for the tests that read it."""
    return render_comparison(loop, designs, tmp_path_factory.mktemp("designs")).read_text()


def cells(row_html: str) -> list[tuple[str, str]]:
    """(class, text) of each design cell of one row of the transposed table."""
    return [(cls, re.sub(r"<[^>]+>", "", text).strip())
            for cls, text in re.findall(r'<td class="num([^"]*)">(.*?)</td>', row_html)]


def table_row(page: str, heading: str) -> str:
    return re.search(rf"<tr><th>{re.escape(heading)}(?: <span|</th>).*?</tr>", section(page, "designs"),
                     re.S).group(0)


def visible_numbers(fragment: str) -> list[str]:
    """Numbers a reader sees in ``fragment``: text outside folded ``<details>`` (their summaries kept)."""
    fragment = re.sub(r"<details[^>]*>\s*<summary>(.*?)</summary>.*?</details>", r"\1", fragment, flags=re.S)
    text = htmllib.unescape(re.sub(r"<[^>]+>", " ", fragment))
    return re.findall(r"\d+(?:\.\d+)?(?:×10[⁰¹²³⁴⁵⁶⁷⁸⁹⁻]+)?", text)


def test_a_design_study_gets_a_design_page(page: str):
    assert "Design comparison · 4 designs · 4 runs" in page
    for optimiser_only in ("Success", "p vs best median", "Targets reached by model evaluations",
                           "Evals to target", "vs model evaluations", "Where the optimum lies",
                           "best value a metaheuristic",
                           "Decision variables", "None besides the variable bounds"):
        assert optimiser_only not in page, optimiser_only
    assert page.index('id="verdict"') < page.index('id="problem"') < page.index('id="designs"') \
        < page.index('id="design-records"') < page.index('id="reproduction"')
    assert "Figure 1. μ over frequency.</figcaption>" in section(page, "designs")
    # one collapsible record per design, each with its certificate
    records = section(page, "design-records")
    assert records.count('<details class="design-record">') == 4
    assert records.count("<h3>Certificate</h3>") == 4


def test_the_transposed_table_judges_each_design(page: str):
    head = re.search(r"<thead><tr><th>Metric</th><th>Unit</th><th>Criterion</th>(.*?)</tr>",
                     section(page, "designs")).group(1)
    assert re.findall(r'<th class="num">(\w+)</th>', head) == ["a", "b", "c", "d"]  # one column per design
    mu = table_row(page, "μ RP peak")
    assert '<td class="criterion">&lt; 1</td>' in mu
    # a 0.8 < 1, b 1.2, c 0.7 < 1, d exactly 1 (not < 1); a is the best usable design (c is infeasible)
    assert cells(mu) == [(" pass best", "0.8 ✓"), (" fail", "1.2 ✗"), (" pass", "0.7 ✓"), (" fail", "1 ✗")]
    travel = table_row(page, "travel")
    assert '<td class="criterion">≤ 0.05 (spec)</td>' in travel and "<td>m</td>" in travel
    # 0.05 sits on the bound: ≤ holds (judge_design allows 10⁻⁸ relative beyond it)
    assert cells(travel) == [(" pass", "0.04 ✓"), (" pass", "0.03 ✓"), (" fail", "0.06 ✗"),
                             (" pass", "0.05 ✓")]
    assert cells(table_row(page, "order")) == [("", "6"), ("", "4"), ("", "8"), ("", "2")]  # no criterion
    verdict = section(page, "verdict")
    assert "Best <code>mu_rp_peak</code>: <strong>0.8</strong>" in verdict and "<strong>a</strong>" in verdict
    assert "<strong>1 of 4</strong> designs pass every criterion (a)" in verdict
    fails = re.findall(r'<li class="flag" data-kind="design-fails"><strong>(\w)</strong> fails (.*?)\.</li>',
                       verdict)
    assert fails == [("b", "μ RP peak 1.2 (&lt; 1)"), ("c", "travel 0.06 (≤ 0.05 (spec))"),
                     ("d", "μ RP peak 1 (&lt; 1)")]
    assert "<strong>c</strong> (seed 0) is infeasible: violates travel" in verdict


def test_own_history_is_a_table_not_a_convergence_plot(page: str):
    records = section(page, "design-records")
    history = re.search(r'<table class="compact history">.*?</table>', records, re.S).group(0)
    number = r'<td class="num">([\d.]+)</td>'
    rows = re.findall(rf"<tr>{number}{number}{number}</tr>", history)
    assert rows == [("1", "1", "1.1"), ("2", "2", "0.9"), ("3", "3", "0.8")]
    assert page.count("<svg") == 1  # the family's μ figure only


def test_iteration_records_are_one_table_with_their_keys_as_header(page, quiet, designs, tmp_path: Path):
    for html in (page, render_run(quiet, designs[0], tmp_path).read_text()):
        cell = re.search(r"<th>iterations</th><td class=\"cert\">(.*?)</td></tr>\n", html, re.S).group(1)
        assert cell.count("<table") == 1
        header = re.search(r"<thead><tr>(.*?)</tr></thead>", cell).group(1)
        assert re.findall(r"<th>(\w+)</th>", header) == list(ITERATIONS[0])
        body = re.findall(r"<tr>(.*?)</tr>", cell.split("</thead>")[1])
        assert len(body) == 4 and all(r.count("<td") == 7 for r in body)
        # the second iteration's fit error 0.1 / 2 and γ 1.2 - 0.1, written to 4 digits
        expected = ["1", "4", "0.05", "1.1", "1", "0.95", "13"]
        assert re.findall(r'<td class="num">([^<]*)</td>', body[1]) == expected


def test_a_long_array_is_summarised_not_listed(quiet, designs, tmp_path: Path):
    page = render_run(quiet, designs[1], tmp_path).read_text()
    cert = re.search(r'<table class="compact certificate">.*?</table></div>\n', page, re.S).group(0)
    shown = visible_numbers(cert)
    assert len(shown) <= 20, shown  # not the 300 values
    assert "300 values: min 0.5, max 2, first 0.5, last 2" in cert
    folded = re.search(r'<details class="cert-fold">.*?</details>', cert, re.S).group(0)
    values = [float(v) for v in re.findall(r'<td class="num">([\d.]+)</td>', folded)]
    assert len(values) == 300 and values == pytest.approx(SERIES, rel=5e-4)  # 4 significant digits


def test_matrices_and_short_lists(quiet, tmp_path: Path):
    small = np.arange(9.0).reshape(3, 3) / 8  # 0 … 1 in eighths
    r = design_result(quiet, "m", 0.5, 0.01, 1, {"gain": small.tolist(), "poles": [-1.0, -2.0],
                                                "big": np.ones((12, 12)).tolist(), "stats": {"iters": 7}})
    page = render_run(quiet, r, tmp_path).read_text()
    gain = re.search(r"<th>gain</th><td class=\"cert\">(.*?)</td></tr>\n", page, re.S).group(1)
    assert "<details" not in gain and gain.count("<tr>") == 4  # header + 3 rows, shown
    eighths = ["0", "0.125", "0.25", "0.375", "0.5", "0.625", "0.75", "0.875", "1"]
    assert re.findall(r'<td class="num">([^<]*)</td>', gain) == eighths
    assert re.search(r'<th>poles</th><td class="cert">-1, -2</td>', page)
    big = re.search(r"<th>big</th><td class=\"cert\">(.*?)</td></tr>\n", page, re.S).group(1)
    assert "12 × 12 values: min 1, max 1" in big and len(visible_numbers(big)) <= 20
    assert re.search(r'<table class="nested"><tbody><tr><th>iters</th><td>7</td></tr>', page)


def test_no_variables_no_variable_table(page, quiet, designs, tmp_path: Path):
    assert "Decision variables" not in section(page, "problem")
    assert '<p class="muted">None besides the variable bounds.</p>' not in page
    bare = loop_problem(constraints=False, draw=False)
    problem = section(render_run(bare, designs[1], tmp_path).read_text(), "problem")
    assert "Decision variables" not in problem and '<p class="muted">None.</p>' in problem


@pytest.mark.slow
def test_a_real_design_study(tmp_path: Path):
    """The cheap H∞ design study (balanced H∞ and passive): a design page whose every criterion the
    family states is judged from the stored outputs."""
    from workbench.cli import main
    from workbench.spec import load_spec
    from workbench.store import Store

    out, spec = tmp_path / "hinf", ROOT / "problems" / "active_suspension_hinf.toml"
    assert main(["compare", str(spec), "--solvers", "hinf_balanced,passive",
                 "--repeats", "1", "--out", str(out), "--workers", "1"]) == 0
    page = (out / "index.html").read_text()
    assert "Design comparison · 2 designs · 2 runs" in page and "Success" not in page
    with Store(out / "results.sqlite") as store:
        results = {r.solver: r for r in store.results()}
    problem = load_spec(spec).build()
    for column in problem.family.design_section(problem, list(results.values())).columns:
        row = table_row(page, column.heading)
        expected = [None if (v := results[d].outputs.get(column.key)) is None or column.below is None
                    else "pass" if v < column.below else "fail" for d in ("hinf_balanced", "passive")]
        got = [next((j for j in ("pass", "fail") if j in cls.split()), None) for cls, _ in cells(row)]
        assert got == expected, column.heading


def test_in_a_browser_certificate_keys_stay_on_one_line(page, quiet, designs, browser, check_page,
                                                        tmp_path: Path):
    """At 800 px nothing clips, and no certificate key wraps (each key's text is one line box)."""
    paths = [tmp_path / "designs" / "index.html", render_run(quiet, designs[0], tmp_path / "run")]
    paths[0].parent.mkdir()
    paths[0].write_text(page)
    for path in paths:
        probe = check_page(path, width=800)
        assert not probe["clippedTables"], probe["clippedTables"]
        tab = browser.new_page(viewport={"width": 800, "height": 900})
        tab.goto(path.as_uri())
        tab.evaluate("document.querySelectorAll('details').forEach(d => { d.open = true; })")
        lines = tab.evaluate("""[...document.querySelectorAll(
              'td.cert th, table.certificate > tbody > tr > th')]
            .map(th => { const r = document.createRange(); r.selectNodeContents(th);
                         const tops = new Set([...r.getClientRects()].map(b => Math.round(b.top)));
                         return [th.textContent, tops.size]; })""")
        tab.close()
        keys = [(k, n) for k, n in lines if k.strip()]  # a matrix's corner cell is empty
        assert keys and all(n == 1 for _, n in keys), [k for k, n in keys if n != 1]


def test_an_angle_metric_is_shown_and_judged_in_degrees(loop: Problem, designs: list[Result]):
    """A metric declared in rad reads in degrees like every angle on the page; its criterion is judged
    in SI and stated in degrees (0.1 rad = 5.73°)."""
    from workbench.report.designs import design_table

    section = DesignSection("", (Column("mu_rp_peak", "peak sideslip", "rad", below=0.1),), ())
    row, = (m for m in design_table(loop, designs, section).metrics if m.heading == "peak sideslip")
    assert row.unit == "deg" and row.criterion == "< 5.73"  # format_number: 3 significant digits
    mu = {"a": 0.8, "b": 1.2, "c": 0.7, "d": 1.0}  # the designs' values, read here as radians
    assert [c.value for c in row.cells] == pytest.approx([np.degrees(mu[d]) for d in "abcd"], rel=1e-15)
    assert [c.judgement for c in row.cells] == ["fail"] * 4  # every value is above 0.1 rad
