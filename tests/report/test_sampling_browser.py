"""The sensitivity and uncertainty pages of the catalogue in Chromium at 1400 and 800 px: nothing broken
or clipped, every plot's numeric axes labelled with units, and the page's headline numbers recomputed
here from the stored points, independently of the product's analysis code.

- Sensitivity (Sobol'): Saltelli's layout is read back from the stored variables (``A``, ``A_B^i``,
  ``B`` per block of ``d + 2`` rows, :func:`workbench.sensitivity.sobol_design`), and the first-order
  (Saltelli et al. 2010, Table 2 (b)) and total (Jansen 1999) indices are computed with plain NumPy;
  the page's top input must be the largest total index, its ``S_i`` and ``S_Ti`` those of the store.
- Sensitivity (Morris): the elementary effects ``Δy / Δu`` (``u`` the variable scaled to ``[0, 1]``)
  of the stored trajectories give ``μ*``, ``μ`` and ``σ`` of the top input.
- Uncertainty: the stored points read with plain ``sqlite3`` give the mean and standard deviation of
  the first output, the randomised-QMC interval of the mean (a t interval over the 8 scramblings'
  means, Owen 1997), and each constraint's violations counted against the spec's limit, with the
  Wilson interval of ``scipy.stats.binomtest``.

Each number is compared to the digits the page shows: half a unit of its last digit at the
significant digits the template asks for (the page rounds, the recomputation does not); the indices,
means and standard deviations also to every digit of the tables' ``data-value`` sort keys, within
round-off. The six catalogue studies run in-process with ``--workers 1`` at their own sizes (10–16 s
together), then each page opens at both widths (2–4 s each on a shared two-core machine).
"""

from __future__ import annotations

import json
import math
import re
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from tests.conftest import REPO, call_cli
from tests.report.test_family_reports_browser import _names_unit
from workbench.spec import Spec, load_spec

SENSITIVITY = ("damper_tuning", "tractive_efficiency_rigid_wheel", "tractor_ballast_drawbar")
UNCERTAINTY = ("damper_tuning", "tractive_efficiency_wes", "tractor_ballast_drawbar")
# a Sobol' and a Morris page and one uncertainty page in the default run, at 1400 and 800 px (where a wide
# table would be clipped); every catalogue page at 1400 px with `make test-slow`

# A number as workbench.report.formatting.format_number writes it: "15,141.3", "-0.503", "7.41×10⁻⁴"
NUM = r"-?\d[\d,]*(?:\.\d+)?(?:×10⁻?[⁰¹²³⁴⁵⁶⁷⁸⁹]+)?"
_SUPERSCRIPT = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")


def _number(text: str) -> float:
    """The value of a number as the page writes it."""
    mantissa, _, exponent = text.replace(",", "").partition("×10")
    return float(mantissa) * 10.0 ** int(exponent.translate(_SUPERSCRIPT) or "0")


def _assert_shown(mine: float, text: str, digits: int, what: str) -> None:
    """``mine`` rounds to the page's ``text``, written with ``digits`` significant digits: within half a
    unit of the last digit shown (positional between 10⁻³ and 10⁶, trailing zeros stripped, which does
    not change the unit of the last digit asked for)."""
    shown = _number(text)
    if shown == 0.0:  # format_number writes "0" for an exact zero only; 1e-12 absorbs round-off in
        # a recomputed zero (scipy's Wilson lower end at no count)
        assert abs(mine) <= 1e-12, f"{what}: the page shows 0, the store gives {mine!r}"
        return
    exponent = math.floor(math.log10(abs(shown)))
    decimals = digits - 1 - exponent
    if -3 <= exponent < 6:
        decimals = max(decimals, 0)
    # half a unit of the last digit; 1e-9 relative slack for a value on a rounding boundary, where the
    # page's arithmetic and this one differ by round-off
    half = 0.5 * 10.0 ** -decimals
    assert abs(mine - shown) <= half + 1e-9 * abs(shown), f"{what}: page {text}, store {mine!r} (± {half:g})"


class _Pages(dict):
    """(kind, spec name) to the folder of its report, each study run the first time it is asked for."""

    def __init__(self, root: Path):
        super().__init__()
        self.root = root

    def __missing__(self, key: tuple[str, str]) -> Path:
        kind, name = key
        folder = self.root / f"{name}-{kind}"
        proc = call_cli(kind, name, "--workers", "1", "--out", str(folder), cwd=REPO)
        assert proc.returncode == 0, proc.stderr
        self[key] = folder
        return folder


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], Path]:
    return _Pages(tmp_path_factory.mktemp("sampling"))


def _stored(folder: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """The study's record and its points, every column, in point order, with plain sqlite3."""
    with sqlite3.connect(folder / "results.sqlite") as db:
        (table, settings, variables, outputs, n_points) = db.execute(
            "SELECT points_table, settings_json, variables_json, outputs_json, n_points FROM samplings"
        ).fetchone()
        cursor = db.execute(f"SELECT * FROM {table} ORDER BY point")
        names = [c[0] for c in cursor.description]
        rows = cursor.fetchall()
    columns = {n: np.array([r[k] for r in rows], dtype=object if n == "reason" else float)
               for k, n in enumerate(names)}
    record = {"table": table, "settings": json.loads(settings), "variables": json.loads(variables),
              "outputs": json.loads(outputs), "n_points": n_points}
    return record, columns


# ------------------------------------------------------------------ plots
BAR_CHART = re.compile(r"\b(?:Sobol' indices|Morris μ\*) of ")  # the captions of workbench.figures.BarChart


def _check_plots(plots: list[dict]) -> None:
    """Every inline SVG has text; every matplotlib plot an x and a y label naming a unit, except a bar
    chart's categorical y axis, labelled ``input``; a Morris "X per range" is X's unit (the change over
    an input's whole range)."""
    assert plots, "no plot on the page"
    faults = []
    for plot in plots:
        where = plot["caption"][:60] or "an SVG without a caption"
        if not plot["hasText"]:
            faults.append(f"{where}: no text at all")
        for axes in plot["axes"]:
            if not (axes["x"] and axes["y"]):
                faults.append(f"{where}: x label {axes['x']!r}, y label {axes['y']!r}")
            numeric = [axes["x"]] if BAR_CHART.search(plot["caption"]) and axes["y"] == "input" else \
                [axes["x"], axes["y"]]
            if bad := [a for a in numeric if not _names_unit(a.replace(" per range)", ")"))]:
                faults.append(f"{where}: axis labels without a unit {bad}")
    assert not faults, "\n".join(faults)


# ------------------------------------------------------------------ sensitivity
def _saltelli(y: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray]:
    """First-order (Saltelli et al. 2010, Table 2 (b)) and total (Jansen 1999) indices from outputs in
    Saltelli's layout, centred on the mean of every output as SALib centres them (the first-order
    numerator is not shift invariant at finite N; the scale cancels)."""
    f = (y - y.mean()).reshape(-1, d + 2)
    a, ab, b = f[:, 0], f[:, 1:-1], f[:, -1]
    variance = np.concatenate([a, b]).var()
    first = np.mean(b[:, None] * (ab - a[:, None]), axis=0) / variance
    total = 0.5 * np.mean((a[:, None] - ab) ** 2, axis=0) / variance
    return first, total


def _saltelli_layout(x: np.ndarray) -> None:
    """The stored variables are Saltelli's blocks: row ``1 + i`` is row ``A`` with column ``i`` of ``B``."""
    d = x.shape[1]
    blocks = x.reshape(-1, d + 2, d)
    expected = np.repeat(blocks[:, :1, :], d, axis=1)
    expected[:, np.arange(d), np.arange(d)] = blocks[:, -1, :]
    assert np.array_equal(blocks[:, 1:-1, :], expected)  # the same unit points, scaled: bit for bit


def _section(text: str, heading: str, output: str) -> str:
    """The text of ``output``'s table in the section under ``heading``."""
    body = text.split(f"\n{heading}\n", 1)[1]
    start = re.search(rf"\n{re.escape(output)}(?: \(|\n)", body)
    assert start is not None, f"no table of {output} under {heading}"
    return body[start.start():]


def _data_values(html: str, section: str, after: str, name: str) -> list[float]:
    """The full-precision ``data-value`` sort keys of ``name``'s row in the first table after ``after``
    in the page's ``section``."""
    body = html.split(f'<section id="{section}">', 1)[1]
    row = re.search(rf"<tr><td><code>{name}</code></td>(.*?)</tr>", body[body.index(after):], re.S)
    assert row is not None, f"no row of {name} after {after!r} in #{section}"
    return [float(v) for v in re.findall(r'data-value="([^"]+)"', row.group(1))]


def _check_sobol(text: str, html: str, record: dict, points: dict[str, np.ndarray]) -> None:
    names = record["variables"]
    x = np.column_stack([points[f"x.{n}"] for n in names])
    _saltelli_layout(x)
    assert x.shape[0] == record["settings"]["points"] * (len(names) + 2)
    for output in record["outputs"]:
        first, total = _saltelli(points[f"output.{output}"], len(names))
        top = int(np.argmax(total))
        verdict = re.search(rf"{output} depends most on (\w+): total index ({NUM}) \[{NUM}, {NUM}\], ({NUM}) "
                            "of its variance alone", text)
        assert verdict is not None, f"no verdict for {output}"
        assert verdict.group(1) == names[top], (output, verdict.group(1), dict(zip(names, total)))
        _assert_shown(total[top], verdict.group(2), 2, f"{output}: S_T of {names[top]} (verdict)")
        _assert_shown(first[top], verdict.group(3), 2, f"{output}: S_1 of {names[top]} (verdict)")
        row = re.search(rf"\n{names[top]}\t({NUM})\t\[{NUM}, {NUM}\]\t({NUM})\t",
                        _section(text, "Sobol' indices", output))
        assert row is not None, f"no row of {names[top]} in the table of {output}"
        _assert_shown(first[top], row.group(1), 3, f"{output}: S_1 of {names[top]} (table)")
        _assert_shown(total[top], row.group(2), 3, f"{output}: S_T of {names[top]} (table)")
        # the sort keys hold every digit: the same estimator on the same doubles, summed in another
        # order (round-off ~1e-13 on indices of order one, normalised outputs)
        s1, st = _data_values(html, "indices", f"<h3><code>{output}</code>", names[top])
        assert (s1, st) == pytest.approx((first[top], total[top]), rel=0, abs=1e-9), output


def _check_morris(text: str, html: str, record: dict, points: dict[str, np.ndarray], spec_name: str) -> None:
    names = record["variables"]
    spec = load_spec(REPO / "problems" / f"{spec_name}.toml")
    bounds = {v.name: (v.lower, v.upper) for v in spec.variables}
    d, levels = len(names), record["settings"]["levels"]
    u = np.column_stack([(points[f"x.{n}"] - bounds[n][0]) / (bounds[n][1] - bounds[n][0]) for n in names])
    steps = np.diff(u.reshape(-1, d + 1, d), axis=1)                       # (r, d, d)
    moved = np.argmax(np.abs(steps), axis=2)                               # the input each step moves
    delta = levels / (2 * (levels - 1))                                    # Morris's step on p levels
    np.testing.assert_allclose(np.abs(steps).max(axis=2), delta, atol=1e-12)  # round-off of (x − lo)/range
    assert (np.sort(moved, axis=1) == np.arange(d)).all()                 # each input once per trajectory
    for output in record["outputs"]:
        dy = np.diff(points[f"output.{output}"].reshape(-1, d + 1), axis=1)   # (r, d)
        du = np.take_along_axis(steps, moved[:, :, None], axis=2)[:, :, 0]
        effects = np.empty_like(dy)
        np.put_along_axis(effects, moved, dy / du, axis=1)                 # EE per input, per trajectory
        mu_star = np.abs(effects).mean(axis=0)
        top = int(np.argmax(mu_star))
        verdict = re.search(rf"{output} moves most with (\w+): μ\* = ({NUM})", text)
        assert verdict is not None and verdict.group(1) == names[top], (output, dict(zip(names, mu_star)))
        _assert_shown(mu_star[top], verdict.group(2), 3, f"{output}: μ* of {names[top]} (verdict)")
        row = re.search(rf"\n{names[top]}\t({NUM})\t\[{NUM}, {NUM}\]\t({NUM})\t({NUM})",
                        _section(text, "Elementary effects", output))
        assert row is not None, f"no row of {names[top]} in the table of {output}"
        mine = (mu_star[top], effects[:, top].mean(), effects[:, top].std(ddof=1))
        for value, shown, what in zip(mine, row.groups(), ("μ*", "μ", "σ")):
            _assert_shown(value, shown, 3, f"{output}: {what} of {names[top]} (table)")
        # every digit: the product divides by the design's exact step, this by the step read back from
        # the stored SI values, (x − lower)/(upper − lower), good to ~1e-15 relative
        stored = _data_values(html, "indices", f"<h3><code>{output}</code>", names[top])
        assert stored == pytest.approx(mine, rel=1e-9), output


@pytest.mark.parametrize(("name", "width"), [("tractor_ballast_drawbar", 1400), ("damper_tuning", 800),
                                             pytest.param("tractive_efficiency_rigid_wheel", 1400,
                                                          marks=pytest.mark.slow)])
def test_a_sensitivity_page_in_the_browser(name: str, width: int, pages, check_page):
    folder = pages["sensitivity", name]
    probe = check_page(folder / "index.html", width=width)
    assert not probe["clippedTables"], probe["clippedTables"]
    _check_plots(probe["plots"])
    record, points = _stored(folder)
    assert points["point"].size == record["n_points"]
    assert sum(bool(BAR_CHART.search(p["caption"])) for p in probe["plots"]) == len(record["outputs"])
    text, html = probe["text"], (folder / "index.html").read_text(encoding="utf-8")
    assert not [o for o in record["outputs"] if f"{o}: no indices" in text]  # every output analysed
    if record["settings"]["method"] == "sobol":
        _check_sobol(text, html, record, points)
    else:
        _check_morris(text, html, record, points, name)


# ------------------------------------------------------------------ uncertainty
REPLICATES = 8  # scramblings of a Sobol' uncertainty sample (docs/uncertainty.md)


def _check_estimates(text: str, html: str, output: str, values: np.ndarray, replicates: int,
                     level: float) -> None:
    """The mean and standard deviation of ``output`` and the mean's ``level`` interval, in the verdict
    and the table; the interval over ``replicates`` scramblings' means when there are several
    (randomised QMC)."""
    mean, sd = values.mean(), values.std(ddof=1)
    t = stats.t.ppf((1.0 + level) / 2.0, (replicates if replicates > 1 else values.size) - 1)
    if replicates > 1:
        half = t * values.reshape(replicates, -1).mean(axis=1).std(ddof=1) / math.sqrt(replicates)
    else:
        half = t * sd / math.sqrt(values.size)
    verdict = re.search(rf"\n{output}: mean ({NUM}) ± ({NUM})[^,]*, standard deviation ({NUM})", text)
    assert verdict is not None, f"no verdict for {output}"
    _assert_shown(mean, verdict.group(1), 5, f"{output}: mean (verdict)")
    _assert_shown(half, verdict.group(2), 2, f"{output}: the mean's half-width (verdict)")
    _assert_shown(sd, verdict.group(3), 3, f"{output}: sd (verdict)")
    table = text.split("\nEstimates\n", 1)[1].split("\nPolynomial chaos against the sample\n", 1)[0]
    row = re.search(rf"\n{output}\t[^\t]*\t([\d,]+)\t({NUM})\t\[({NUM}), ({NUM})\]\t({NUM})\t", table)
    assert row is not None, f"no row of {output} in the estimates"
    assert int(row.group(1).replace(",", "")) == values.size
    for value, shown, digits, what in ((mean, row.group(2), 6, "mean"), (mean - half, row.group(3), 6, "low"),
                                       (mean + half, row.group(4), 6, "high"), (sd, row.group(5), 4, "sd")):
        _assert_shown(value, shown, digits, f"{output}: {what} (table)")
    # every digit: the mean of the replicates' means is the grand mean of equal replicates, and the sd
    # the same sum of squares (round-off ~1e-15 relative)
    assert _data_values(html, "estimates", "<table", output) == pytest.approx([mean, sd], rel=1e-12), output


def _check_violations(text: str, spec: Spec, points: dict[str, np.ndarray], inside: np.ndarray) -> None:
    """Each constraint's count of violating points, the probability and its Wilson interval."""
    assert spec.uncertainty is not None
    n = int(inside.sum())
    for c in spec.constraints:
        y = points[f"output.{c.name}"][inside]
        # strict comparisons: the page allows 1e-8 relative at the limit, and a continuous output lands
        # that close to it rarely: n × density × 2e-8 |limit| < 1e-3 points expected in these samples
        assert c.equal is None, f"{c.name}: an equality constraint is not among the catalogue's"
        for relation, limit in [(r, lim) for r, lim in (("≥", c.lower), ("≤", c.upper)) if lim is not None]:
            count = int(np.sum(y < limit if relation == "≥" else y > limit))
            line = re.search(rf"\n{c.name} {relation} ({NUM})[^\n]* is violated with probability ({NUM}) % "
                             rf"\[({NUM}), ({NUM})\] \(({NUM}) of ({NUM}) points\)", text)
            assert line is not None, f"no probability of violating {c.name} {relation}"
            _assert_shown(limit, line.group(1), 4, f"{c.name}: limit")
            assert (_number(line.group(5)), _number(line.group(6))) == (count, n), (c.name, line.group(0))
            wilson = stats.binomtest(count, n).proportion_ci(spec.uncertainty.confidence, method="wilson")
            for value, shown, what in ((count / n, line.group(2), "P"), (wilson.low, line.group(3), "P low"),
                                       (wilson.high, line.group(4), "P high")):
                _assert_shown(100.0 * value, shown, 3, f"{c.name}: {what} in %")


@pytest.mark.parametrize(("name", "width"), [("tractor_ballast_drawbar", 800),
                                             *(pytest.param(n, 1400, marks=pytest.mark.slow)
                                               for n in UNCERTAINTY)])
def test_an_uncertainty_page_in_the_browser(name: str, width: int, pages, check_page):
    folder = pages["uncertainty", name]
    probe = check_page(folder / "index.html", width=width)
    assert not probe["clippedTables"], probe["clippedTables"]
    _check_plots(probe["plots"])
    record, points = _stored(folder)
    assert points["point"].size == record["n_points"]
    captions = [p["caption"] for p in probe["plots"]]
    for output in record["outputs"]:  # the empirical CDF and the convergence of every output
        assert any(f"Distribution of {output} at the design" in c for c in captions), output
        assert any(f"Convergence of the mean of {output} with" in c for c in captions), output
    text = probe["text"]
    inside = np.array([r is None for r in points["reason"]])
    assert ("lie outside the model's domain" in text) == (not inside.all())
    first = record["outputs"][0]
    values = points[f"output.{first}"][inside]
    replicates = record["settings"]["replicates"]
    assert replicates == (REPLICATES if record["settings"]["method"] in ("sobol", "halton") else 1)
    html = (folder / "index.html").read_text(encoding="utf-8")
    spec = load_spec(REPO / "problems" / f"{name}.toml")
    assert spec.uncertainty is not None
    _check_estimates(text, html, first, values, replicates if inside.all() else 1,
                     spec.uncertainty.confidence)
    _check_violations(text, spec, points, inside)
