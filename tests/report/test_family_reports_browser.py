"""Every family's comparison report, opened in headless Chromium at 1400 px and at 800 px.

One catalogue spec per family that has a ``[study]`` (the cheapest), run through ``workbench
compare`` in-process once per session with tiny budgets, and each page checked by ``check_page``
(no console error, no request off the machine, no empty SVG, no sideways overflow) and for:

- no table wider than its container unless an ancestor scrolls sideways (``overflow-x`` auto/scroll);
- every matplotlib plot has an x and a y axis label, and each label names a unit pint reads in its
  last parentheses, or is a stated dimensionless quantity (:data:`DIMENSIONLESS`);
- the verdict names a stored feasible run (the one *Best solution* shows) and, for one objective,
  that run is the store's best: its objective within the page's own success tolerance (10⁻⁴) of the
  best feasible objective of every stored run, and "KKT-certified" exactly when a run tied with the
  best is a certified point (``optimal``, KKT residual ≤ 10⁻⁶), so a metaheuristic tying the optimum
  inside the tolerance never hides the proof;
- a design study is a design page, without the optimiser-only sections.

Four cases run in the default selection (one comparison, one estimator, one front, one tractor:
~16 s of CPU); the other families are ``slow`` (``make test-slow``), the controller designs because
they are synthesised and judged by simulation (3–25 s each). All 14 take ~85 s of CPU.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, call_cli
from workbench.figures import LinePlot, curves_of
from workbench.report.formatting import display_unit, format_number
from workbench.report.plots import line_plot_svg
from workbench.spec import load_spec
from workbench.store import Store
from workbench.units import registry

WIDTHS = (1400, 800)  # the desktop and narrow widths the review read the reports at
RTOL = 1e-4  # the page's own success tolerance ("within 10⁻⁴ of the best known value")
KKT_TOL = 1e-6  # a KKT residual at or below this certifies a first-order point (solvers/certificate.py)

# Tiny presets under the catalogue's names (so each solver keeps its fixed colour): a report
# check, not a study. A spec's [study] budget, where it sets one, replaces a preset's budget (as
# `workbench compare` does): that is why the full car's spec is copied with a smaller one.
PRESETS = {
    "pso": 'algorithm = "pymoo.pso"\nbudget = 100\n\n[options]\npop_size = 10\n',
    "de": 'algorithm = "pymoo.de"\nbudget = 100\n\n[options]\npop_size = 10\n',
    "nsga2": 'algorithm = "pymoo.nsga2"\nbudget = 200\n\n[options]\npop_size = 20\n',
    "ipopt": 'algorithm = "casadi.ipopt"\nbudget = 2000\n\n[options]\nstarts = 2\nsampling = "lhs"\n'
             'tol = 1e-10\nmax_iter = 300\npoints = 5\n',
    "slsqp": 'algorithm = "scipy.slsqp"\nbudget = 2000\n\n[options]\nstarts = 2\nsampling = "lhs"\n'
             'ftol = 1e-10\nmaxiter = 100\n',
}


@dataclass(frozen=True)
class Case:
    """One family's report: its cheapest ``[study]`` spec and the solvers it runs."""

    family: str
    spec: str
    solvers: tuple[str, ...]  # a key of PRESETS (written under the tmp dir) or a catalogue preset
    repeats: int = 1
    study_budget: int | None = None  # rewrite the spec's [study] budget (the spec is copied under tmp)
    slow: bool = False

    @property
    def design(self) -> bool:
        """Every solver is a controller design: the page is a design page."""
        return not any(s in PRESETS for s in self.solvers)


CASES = (
    Case("quarter_car_ride", "damper_tuning", ("ipopt", "slsqp", "de", "pso"), repeats=2),
    Case("cog_identification", "cog_identification", ("wls", "ipopt", "pso")),
    Case("handling_balance", "handling_balance", ("nsga2", "ipopt")),
    Case("tractor_ballast", "tractor_ballast_drawbar", ("ipopt", "pso")),
    Case("tractor_overturn", "tractor_overturn_speed", ("ipopt", "pso")),
    Case("tractor_4wd", "tractor_4wd_drawbar", ("ipopt", "pso")),
    Case("wes_traction", "tractive_efficiency_wes", ("ipopt", "pso")),
    Case("rigid_wheel", "tractive_efficiency_rigid_wheel", ("ipopt", "pso")),
    Case("regenerative_suspension", "harvesting_damper", ("ipopt", "pso")),
    # IPOPT on the full car spends ~40 s building its CasADi graph: PSO alone, at 200 evaluations
    Case("full_car_ride", "full_car_tuning", ("pso",), study_budget=200, slow=True),
    Case("active_suspension", "active_suspension_hinf", ("hinf_balanced", "passive")),
    Case("half_car_active", "half_car_active", ("halfcar_lqg", "passive"), slow=True),
    Case("full_car_active", "full_car_active", ("fullcar_lqg", "passive"), slow=True),
    Case("yaw_moment_control", "yaw_moment_control_designs", ("yaw_lqg", "passive"), slow=True),
)

# Axis labels without a unit that name a dimensionless quantity, and why each is one.
DIMENSIONLESS = (
    (r"\bevaluations\b", "a count of model evaluations"),
    (r"\bfraction of\b", "a fraction of runs"),
    (r"^relative gap\b", "a gap divided by the best value"),
    (r"\) / σ$", "a residual in standard deviations"),
    (r"^μ\b", "the structured singular value"),
    (r" / total$", "a share of a total"),
    (r"\(row of the\b", "a row number"),
    (r"\(normali[sz]ed\)$", "divided by a reference of the same unit"),
)
_DIMENSIONLESS_UNITS = {"1", "–", "-", "—"}  # "(1)", "(–)": stated as dimensionless


@pytest.fixture(scope="session")
def family_report(tmp_path_factory: pytest.TempPathFactory):
    """``report(case) -> index.html``: the case's comparison, run once per session under a tmp dir."""
    root = tmp_path_factory.mktemp("family_reports")
    presets = root / "presets"
    presets.mkdir()
    for name, text in PRESETS.items():
        (presets / f"{name}.toml").write_text(f'name = "{name}"\ndescription = "{name}, tiny (a report '
                                              f'check)"\n{text}')
    made: dict[str, Path] = {}

    def report(case: Case) -> Path:
        if case.family not in made:
            spec = REPO / "problems" / f"{case.spec}.toml"
            if case.study_budget is not None:
                spec = _with_study_budget(spec, case.study_budget, root)
            solvers = ",".join(str(presets / f"{s}.toml") if s in PRESETS else s for s in case.solvers)
            out = root / case.family
            proc = call_cli("compare", str(spec), "--solvers", solvers, "--repeats", str(case.repeats),
                            "--workers", "1", "--out", str(out))
            assert proc.returncode == 0, (proc.stdout, proc.stderr)
            made[case.family] = out / "index.html"
        return made[case.family]

    return report


def _with_study_budget(spec: Path, budget: int, folder: Path) -> Path:
    """A copy of ``spec`` in ``folder`` whose ``[study]`` budget is ``budget``."""
    head, study = spec.read_text().split("\n[study]\n")
    study, n = re.subn(r"^budget = \d+$", f"budget = {budget}", study, flags=re.M)
    assert n == 1, f"{spec.name}: no [study] budget to shrink"
    copy = folder / spec.name
    copy.write_text(f"{head}\n[study]\n{study}")
    return copy


def _names_unit(label: str) -> bool:
    """Whether an axis label ends in a unit pint reads, ``(1)``/``(–)``, or names a dimensionless
    quantity of :data:`DIMENSIONLESS`."""
    if any(re.search(pattern, label) for pattern, _ in DIMENSIONLESS):
        return True
    unit = _last_parenthesised(label)
    if unit is None:
        return False
    if unit in _DIMENSIONLESS_UNITS:
        return True
    level = re.fullmatch(r"dB(?: re (.+))?", unit)  # a level and its reference: "dB re 1 s⁻²"
    return _is_quantity(level.group(1) or "1" if level else unit)


_SUPERSCRIPT = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")


def _is_quantity(text: str) -> bool:
    """Whether pint reads ``text`` (a unit, or a number and a unit) as written in the reports:
    superscript powers, ``·`` products, ``per`` quotients, ``μ`` prefixes."""
    text = re.sub("[⁰¹²³⁴⁵⁶⁷⁸⁹⁻]+", lambda m: "**" + m.group(0).translate(_SUPERSCRIPT), text)
    try:
        registry().Quantity(text.replace("·", "*").replace(" per ", "/").replace("μ", "u"))
    except Exception:  # noqa: BLE001 - pint raises many types on text that is not a unit
        return False
    return True


def _last_parenthesised(label: str) -> str | None:
    """The text of the label's last balanced ``( … )`` that closes the label, or None."""
    if not label.endswith(")"):
        return None
    depth = 0
    for k in range(len(label) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(label[k], 0)
        if depth == 0:
            return label[k + 1:-1].strip()
    return None


def test_every_family_with_a_study_has_a_case():
    studied: dict[str, set[str]] = {}
    for path in sorted((REPO / "problems").glob("*.toml")):
        spec = load_spec(path)
        if spec.study is not None:
            studied.setdefault(spec.family, set()).add(path.stem)
    assert set(studied) == {c.family for c in CASES}, set(studied) ^ {c.family for c in CASES}
    assert all(c.spec in studied[c.family] for c in CASES)  # each case runs one of its family's studies


def test_unit_reader_tells_units_from_words():
    # the unit check must fail on the labels the issue saw (no unit, a remark in parentheses)
    for good in ("frequency (Hz)", "PSD ((m/s²)²/Hz)", "|ab / r| (m/s² per m)", "|H| (1)",
                 "usage (–)", "x_G − 0.9811 m (mm)", "model evaluations", "μ (RP)",
                 "front-axle load / total", "reading (row of the readings CSV)", "hypervolume (normalised)",
                 "magnitude (dB re 1 s⁻²)", "magnitude (dB)", "phase (°)", "K (rad·s²/m)"):
        assert _names_unit(good), good
    for bad in ("understeer_error", "reading", "hypervolume (as recorded)", "seat_vtv", "β",
                "energy margin", "drawbar pull (as recorded)", "magnitude (dB re ground)"):
        assert not _names_unit(bad), bad


def test_verdict_check_fails_on_a_metaheuristic_named_over_the_certified_run(family_report, check_page):
    # the defect: DE, tied with IPOPT inside the tolerance, named the best and no certificate
    case = CASES[0]
    page = family_report(case)
    text = check_page(page)["text"]
    _check_verdict(case, page, text)  # the page as rendered passes
    named = re.search(r"found by (\S+) \(seed (\d+)\)", text)
    assert named.group(1) != "de"
    shown = f"{named.group(1)}, seed {named.group(2)}"
    wrong = (text.replace(named.group(0), "found by de (seed 0)").replace(shown, "de, seed 0")
             .replace("KKT-certified", "metaheuristic only"))
    with pytest.raises(AssertionError, match="KKT-certified|named run's value"):
        _check_verdict(case, page, wrong)


def test_probe_finds_clipped_tables_and_missing_axis_labels(check_page, tmp_path: Path):
    # a 600 px table in a 300 px box: clipped when the box hides it, fine when the box scrolls
    table = '<table><tr><th>wide</th><td style="white-space:nowrap">' + "x" * 100 + "</td></tr></table>"
    plot = line_plot_svg(LinePlot("one label", curves_of(np.arange(1.0, 4.0), {"y": np.ones(3)}),
                                  xlabel="frequency (Hz)", ylabel="", xscale="linear", yscale="linear"))
    page = tmp_path / "probe" / "index.html"
    page.parent.mkdir()
    page.write_text(f'<!doctype html><meta charset="utf-8"><section id="hidden"><div style="width:300px;'
                    f'overflow:hidden">{table}</div></section><section id="scrolled"><div style="width:'
                    f'300px;overflow-x:auto">{table}</div></section><figure>{plot}<figcaption>Figure 1.'
                    f"</figcaption></figure>")
    probe = check_page(page, width=800)
    (clipped,) = probe["clippedTables"]
    assert clipped.startswith('#hidden table "wide": ') and clipped.endswith(" px in 300 px"), clipped
    (drawn,) = probe["plots"]
    assert drawn["axes"] == [{"x": "frequency (Hz)", "y": ""}] and drawn["caption"] == "Figure 1."
    with pytest.raises(AssertionError, match="x labels"):
        _check_plots(probe["plots"])
    # a page wider than the viewport fails and names the element past the edge (8 px body margin)
    wide = tmp_path / "wide" / "index.html"
    wide.parent.mkdir()
    wide.write_text('<!doctype html><section id="s"><div id="big" style="width:1200px">x</div></section>')
    with pytest.raises(AssertionError, match=r"widest elements: \['div#big in #s to 1208 px'\]"):
        check_page(wide, width=800)


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("case", [pytest.param(c, id=c.family, marks=[pytest.mark.slow] if c.slow else [])
                                  for c in CASES])
def test_family_report_in_browser(case: Case, width: int, family_report, check_page):
    page = family_report(case)
    probe = check_page(page, width=width)
    assert not probe["clippedTables"], probe["clippedTables"]
    _check_kind(case, probe)
    _check_verdict(case, page, probe["text"])
    _check_plots(probe["plots"])


# Sections of an optimiser comparison that mean nothing for controller designs (issue 12)
OPTIMISER_ONLY = ("Solvers to the target", "Where the optimum lies", "Decision variables")


def _check_kind(case: Case, probe: dict) -> None:
    """A design study is a design page, without the optimiser-only sections and plots; an
    optimisation study a solver comparison."""
    text = probe["text"]
    if not case.design:
        assert "Solver comparison" in text
        return
    assert "Design comparison" in text and "Designs compared" in text
    assert not [s for s in OPTIMISER_ONLY if f"\n{s}\n" in text], OPTIMISER_ONLY
    labels = {a["y"] for plot in probe["plots"] for a in plot["axes"]}
    assert "fraction of runs on target" not in labels  # no ECDF of one-evaluation designs


def _check_plots(plots: list[dict]) -> None:
    """Every inline SVG has text; every matplotlib plot an x and a y label, each naming a unit."""
    assert plots, "no plot on the page"
    faults = []
    for plot in plots:
        where = plot["caption"][:60] or "an SVG without a caption"
        if not plot["hasText"]:
            faults.append(f"{where}: no text at all")
        if not plot["axes"]:
            continue  # not a matplotlib figure (an icon, a drawing): its text is all we ask
        xs = [a["x"] for a in plot["axes"] if a["x"]]
        ys = [a["y"] for a in plot["axes"] if a["y"]]
        if not (xs and ys):
            faults.append(f"{where}: x labels {xs}, y labels {ys}")
        if bad := [label for label in xs + ys if not _names_unit(label)]:
            faults.append(f"{where}: axis labels without a unit {bad}")
    assert not faults, "\n".join(faults)


def _check_verdict(case: Case, page: Path, text: str) -> None:
    """The verdict is on the page; a best run it names is the store's best, certified when it says so."""
    assert "\nVerdict\n" in f"\n{text}", "no verdict heading"
    verdict = f"\n{text}".split("\nVerdict\n", 1)[1].split("\nProblem\n", 1)[0]
    named = re.search(r"(?:found by|by the design of) (\S+) \(seed (\d+)\)", verdict)
    assert named is not None, f"the verdict names no best run: {verdict[:300]!r}"
    solver, seed = named.group(1), int(named.group(2))
    if not case.design:  # the verdict's run is the one the "Best solution" section shows
        solution = text.split("\nBest solution\n", 1)[1][:300]
        assert re.search(rf"\b{re.escape(solver)}, seed {seed}\b", solution), (solver, seed, solution)
    spec = load_spec(page.parent.parent / f"{case.spec}.toml") if case.study_budget else \
        load_spec(REPO / "problems" / f"{case.spec}.toml")
    problem = spec.build()
    with Store(page.parent / "results.sqlite") as store:
        results = store.results()
    run = next((r for r in results if r.solver == solver and r.seed == seed), None)
    assert run is not None and run.ok, f"the verdict names {solver} seed {seed}, not a feasible stored run"
    if problem.n_obj > 1:  # the reference is the ε-constraint front (IPOPT) whenever it has one
        assert solver == "ipopt" or not any(r.ok for r in results if r.solver == "ipopt"), solver
        return  # which of its runs (the largest hypervolume) is not checked here
    o = problem.objectives[0]
    values = {(r.solver, r.seed): r.objectives[o.name] for r in results if r.ok and o.name in r.objectives}
    best = (min if o.sense == "min" else max)(values.values())
    value = values[solver, seed]
    assert abs(value - best) <= RTOL * abs(best), f"{solver} seed {seed}: {value}, the best is {best}"
    outputs = {x.name: x for x in problem.family.outputs}
    _, k = display_unit(o.unit or getattr(outputs.get(o.name), "unit", ""))  # angles read in degrees
    assert format_number(value * k, 6) in verdict, f"the verdict does not show the named run's value {value}"

    def certified(r) -> bool:
        kkt = r.certificate.get("kkt_residual")
        return r.status == "optimal" and isinstance(kkt, int | float) and kkt <= KKT_TOL

    tied = [key for key, v in values.items() if abs(v - best) <= RTOL * abs(best)]
    any_certified = any(certified(r) for r in results if (r.solver, r.seed) in tied)
    assert ("KKT-certified" in verdict) == any_certified, \
        f"says KKT-certified: {'KKT-certified' in verdict}; a run tied with the best is: {any_certified}"
    if any_certified:
        assert certified(run), f"the verdict calls {solver} seed {seed} KKT-certified; it is not"
