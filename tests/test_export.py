"""``workbench export`` and the notebook views: the exported table against the store it came from.

The reference is the store itself: every CSV cell, parsed back with the csv module, is compared with
the stored :class:`~workbench.result.Result` field it names (floats exactly: they are written with
``repr``, which reads back to the same double), and the Parquet file with the CSV.
"""

from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from tests.conftest import REPO, refused_line
from workbench.result import Result
from workbench.spec import load_preset, load_spec
from workbench.store import Store
from workbench.study import compare


def _results(folder: Path) -> list[Result]:
    with Store(folder / "results.sqlite") as store:
        return store.results()


@pytest.fixture(scope="module")
def single(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A damper-tuning store: IPOPT and SLSQP (small budgets), two seeds each."""
    folder = tmp_path_factory.mktemp("single")
    presets = [load_preset("ipopt").with_budget(300), load_preset("slsqp").with_budget(300)]
    compare("damper_tuning", presets, [0, 1], folder / "results.sqlite")
    return folder


@pytest.fixture(scope="module")
def pareto(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny NSGA-II run of the two-objective damper spec (population 12, 120 evaluations)."""
    folder = tmp_path_factory.mktemp("pareto")
    nsga2 = load_preset("nsga2")
    preset = replace(nsga2, budget=120, options={**nsga2.options, "pop_size": 12})
    compare("damper_tuning_pareto", [preset], [0], folder / "results.sqlite")
    return folder


def _read_csv(path: Path) -> tuple[list[str], dict[str, str], list[dict[str, str]]]:
    with path.open(newline="", encoding="utf-8") as f:
        header, units, *lines = list(csv.reader(f))
    return header, dict(zip(header, units, strict=True)), [dict(zip(header, line, strict=True))
                                                           for line in lines]


def _number(cell: str) -> float | None:
    return None if cell == "" else float(cell)


def test_csv_equals_the_store_column_for_column(single: Path, cli) -> None:
    proc = cli("export", str(single), "--format", "csv")
    assert proc.returncode == 0, proc.stderr
    header, units, rows = _read_csv(single / "runs.csv")
    results = _results(single)
    assert len(rows) == len(results) == 4
    expected = {"problem", "spec_sha256", "solver", "preset_sha256", "seed", "status", "message",
                "n_evaluations", "wall_time_s", "front_point"}
    for r in results:
        expected |= {f"x.{k}" for k in r.x} | {f"objective.{k}" for k in r.objectives}
        expected |= {f"constraint.{k}" for k in r.constraints} | {f"output.{k}" for k in r.outputs}
    assert set(header) == expected and len(header) == len(expected)
    by_key = {(row["solver"], int(row["seed"])): row for row in rows}
    for r in results:
        row = by_key[(r.solver, r.seed)]
        assert (row["problem"], row["spec_sha256"], row["preset_sha256"], row["status"], row["message"]) == \
            (r.problem, r.spec_sha256, r.preset_sha256, r.status, r.message)
        assert int(row["n_evaluations"]) == r.n_evaluations and row["front_point"] == ""
        # exact: repr writes the shortest decimal string that reads back to the same double
        assert float(row["wall_time_s"]) == r.wall_time_s
        assert {k: _number(row[f"x.{k}"]) for k in r.x} == r.x
        assert {k: _number(row[f"objective.{k}"]) for k in r.objectives} == r.objectives
        assert {k: _number(row[f"constraint.{k}"]) for k in r.constraints} == \
            {k: c["value"] for k, c in r.constraints.items()}
        assert {k: _number(row[f"output.{k}"]) for k in r.outputs} == r.outputs
    spec = load_spec("damper_tuning")
    assert {v.name: units[f"x.{v.name}"] for v in spec.variables} == {v.name: v.unit for v in spec.variables}
    assert {k: units[f"constraint.{k}"] for k in results[0].constraints} == \
        {k: c["unit"] for k, c in results[0].constraints.items()}  # the unit the run recorded
    assert units["wall_time_s"] == "s" and units["x.damping"] == "N*s/m"


def test_parquet_equals_the_csv(single: Path, cli) -> None:
    assert cli("export", str(single), "--out", str(single / "t.csv")).returncode == 0
    proc = cli("export", str(single), "--format", "parquet", "--out", str(single / "t.parquet"))
    assert proc.returncode == 0, proc.stderr
    header, units, rows = _read_csv(single / "t.csv")
    table = pq.read_table(single / "t.parquet")
    assert table.column_names == header
    assert {f.name: f.metadata[b"unit"].decode() for f in table.schema} == units
    for field in table.schema:
        read = {pa.string(): str, pa.int64(): int, pa.float64(): float}[field.type]
        cells = [None if row[field.name] == "" else read(row[field.name]) for row in rows]
        values = table.column(field.name).to_pylist()
        if field.type == pa.string():  # an empty message is an empty CSV cell
            values = [v or None for v in values]
        assert values == cells, field.name  # exact: both hold the same double


def test_a_front_is_one_row_per_point(pareto: Path, cli) -> None:
    assert cli("export", str(pareto)).returncode == 0
    header, _, rows = _read_csv(pareto / "runs.csv")
    (result,) = _results(pareto)
    assert len(result.pareto) >= 2 and len(rows) == len(result.pareto)
    assert [int(row["front_point"]) for row in rows] == list(range(len(result.pareto)))
    for row, point in zip(rows, result.pareto):
        assert {k: float(row[f"x.{k}"]) for k in point["x"]} == point["x"]
        assert {k: float(row[f"objective.{k}"]) for k in point["objectives"]} == point["objectives"]
    assert not [h for h in header if h.startswith(("constraint.", "output."))]  # a front point stores neither


class _Cells(HTMLParser):
    """The text of every table cell, row by row, checking that every tag opened is closed in order."""

    def __init__(self) -> None:
        super().__init__()
        self.open: list[str] = []
        self.rows: list[list[str]] = []
        self.tags: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list) -> None:
        self.open.append(tag)
        self.tags.add(tag)
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self.rows[-1].append("")

    def handle_endtag(self, tag: str) -> None:
        assert self.open and self.open.pop() == tag, (tag, self.open)

    def handle_data(self, data: str) -> None:
        if self.open and self.open[-1] in ("td", "th"):
            self.rows[-1][-1] += data


def _parse(page: str) -> _Cells:
    cells = _Cells()
    cells.feed(page)
    cells.close()
    assert not cells.open and "script" not in cells.tags and "table" in cells.tags
    return cells


# 6 significant digits are shown: the shown value is within half a unit of the 6th digit
SHOWN = 5e-6


def test_result_and_comparison_render_as_html(single: Path, pareto: Path) -> None:
    results = _results(single)
    for r in results:
        rows = _parse(r._repr_html_()).rows
        shown = {row[1]: float(row[2]) for row in rows if row and row[0] in ("variable", "objective")}
        for k, v in {**r.x, **r.objectives}.items():
            assert math.isclose(shown[k], v, rel_tol=SHOWN), (k, shown[k], v)
    (front,) = _results(pareto)
    rows = _parse(front._repr_html_()).rows
    points = [row for row in rows[1:] if row and row[0].isdigit()]
    assert 1 <= len(points) <= 10
    for row, point in zip(points, front.pareto):
        for value, expected in zip(row[1:], [*point["x"].values(), *point["objectives"].values()]):
            assert math.isclose(float(value), expected, rel_tol=SHOWN)

    outcome = compare("damper_tuning", [load_preset("ipopt").with_budget(300),
                                        load_preset("slsqp").with_budget(300)], [0, 1],
                      single / "results.sqlite")
    assert outcome.ran_now == 0
    header, *rows = _parse(outcome._repr_html_()).rows
    best = header.index("best accel_wk_rms (min)")
    for row in rows:
        mine = [r.objectives["accel_wk_rms"] for r in results if r.solver == row[0]]
        assert int(row[1]) == len(mine) == 2
        assert math.isclose(float(row[best]), min(mine), rel_tol=SHOWN)


def test_bad_input_is_one_line_and_writes_nothing(tmp_path: Path, single: Path, cli) -> None:
    assert "no results store" in refused_line(cli("export", str(tmp_path)))
    assert "invalid choice: 'xlsx'" in refused_line(cli("export", str(single), "--format", "xlsx"))
    assert "is a directory" in refused_line(cli("export", str(single), "--out", str(tmp_path)))
    missing = str(tmp_path / "no" / "x.csv")
    assert "not a directory" in refused_line(cli("export", str(single), "--out", missing))
    (tmp_path / "results.sqlite").write_text("not a database\n")
    assert "results store" in refused_line(cli("export", str(tmp_path)))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.sqlite"]
    assert (tmp_path / "results.sqlite").read_text() == "not a database\n"


def test_python_api_doc_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The first code block of docs/python-api.md, as a reader would paste it (budgets of 400)."""
    block = re.search(r"```python\n(.*?)```", (REPO / "docs" / "python-api.md").read_text(), re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(block, "docs/python-api.md", "exec"), {})
    folder = tmp_path / "damper_study"
    results = _results(folder)
    _, _, rows = _read_csv(folder / "runs.csv")
    assert len(rows) == len(results) == 6 and (folder / "index.html").stat().st_size > 0
    assert pq.read_table(folder / "runs.parquet").num_rows == len(rows)
    assert os.path.getsize(folder / "runs.parquet") > 0
