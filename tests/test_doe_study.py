"""The design-of-experiments study: [doe] in the spec, chunked evaluation into the store (resumable,
any executor), the CLI, the export and the report.

References: the design points are the design's own definition (a full factorial's linspace grid, the
unit points of :func:`workbench.doe.unit_points` scaled to the bounds); every stored output is the
model's value at its point, evaluated directly with ``Problem.evaluate`` one point at a time; main
effects and interactions are checked against their closed forms on additive and product responses.
"""

from __future__ import annotations

import csv
import math
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, refused_line
from workbench import doe as designs
from workbench import sampling
from workbench.spec import load_spec
from workbench.store import Store
from workbench.study import ProcessExecutor

DAMPER = REPO / "problems" / "damper_tuning.toml"
WHEEL = REPO / "problems" / "tractive_efficiency_rigid_wheel.toml"
BALLAST = REPO / "problems" / "tractor_ballast_drawbar.toml"


def _spec_with(tmp_path: Path, base: Path, doe: str, name: str = "doe_case") -> Path:
    """``base``'s text with its [doe] table replaced by ``doe`` (and its [study] kept)."""
    text = base.read_text(encoding="utf-8")
    text = text[: text.index("\n[doe]")] if "\n[doe]" in text else text
    path = tmp_path / f"{name}.toml"
    path.write_text(text + "\n" + doe, encoding="utf-8")
    return path


# ------------------------------------------------------------------ the points and their values
def test_a_full_factorial_stores_every_grid_node_with_the_models_values(tmp_path: Path):
    spec = load_spec(WHEEL)
    out = sampling.doe(spec, tmp_path / "s.sqlite")
    load, slip = spec.variables
    grid = np.array([(a, b) for a in np.linspace(load.lower, load.upper, 21)
                     for b in np.linspace(slip.lower, slip.upper, 39)])
    X = np.column_stack([out.points["x.load"], out.points["x.slip"]])
    # the same linspace nodes, scaled from the unit grid: equal to a few ulps of the bounds
    np.testing.assert_allclose(X, grid, rtol=4e-16 * 8, atol=0)
    problem = spec.build()
    rows = np.random.default_rng(3).choice(len(X), 25, replace=False)
    for k in rows:  # one point at a time: no batch, no chunk
        ev = problem.evaluate(X[k:k + 1])
        for name in spec.doe.outputs:
            value = ev.outputs[name][0]
            assert out.points[f"output.{name}"][k] == pytest.approx(value, rel=1e-12, nan_ok=True)
        assert out.points["feasible"][k] == int(ev.feasible[0])
        assert out.points["violation"][k] == pytest.approx(ev.violation()[0], rel=1e-12, abs=0)


def test_a_sobol_design_is_the_scrambled_net_scaled_to_the_bounds(tmp_path: Path):
    spec = load_spec(DAMPER)
    out = sampling.doe(spec, tmp_path / "s.sqlite", points=256)
    unit = designs.unit_points("sobol", 2, 256, seed=0)
    lo, hi = spec.build().lower, spec.build().upper
    X = np.column_stack([out.points["x.damping"], out.points["x.spring_stiffness"]])
    np.testing.assert_array_equal(X, lo + unit * (hi - lo))
    # a (t, m, 2)-net: each of the 16 strata of each variable holds 256/16 points
    for j in range(2):
        counts = np.bincount(((X[:, j] - lo[j]) / (hi[j] - lo[j]) * 16).astype(int), minlength=16)
        assert set(counts) == {16}


def test_a_csv_design_reads_units_from_its_header(tmp_path: Path):
    (tmp_path / "points.csv").write_text("slip,load [kN]\n0.1,2.5\n0.2,3\n0.3,4.5\n", encoding="utf-8")
    path = _spec_with(tmp_path, WHEEL, '[doe]\ndesign = "file"\nfile = "points.csv"\n')
    out = sampling.doe(path, tmp_path / "s.sqlite")
    np.testing.assert_allclose(out.points["x.load"], [2500.0, 3000.0, 4500.0], rtol=1e-15)
    np.testing.assert_allclose(out.points["x.slip"], [0.1, 0.2, 0.3], rtol=0)


# ------------------------------------------------------------------ store, resume, executors
class _StopAfter:
    """A serial executor that stops (as Ctrl-C) after ``n`` chunks."""

    def __init__(self, n: int):
        self.n = n

    def map(self, fn, tasks):
        for k, task in enumerate(tasks):
            if k == self.n:
                raise KeyboardInterrupt
            yield fn(task)


def test_an_interrupted_study_keeps_its_chunks_and_finishes_only_the_rest(tmp_path: Path):
    path = _spec_with(tmp_path, DAMPER, '[doe]\ndesign = "latin_hypercube"\npoints = 100\nchunk = 16\n')
    spec = load_spec(path)
    with pytest.raises(KeyboardInterrupt):
        sampling.doe(spec, tmp_path / "a.sqlite", _StopAfter(3))
    with Store(tmp_path / "a.sqlite") as store:
        record = store.samplings()[0]
        assert store.chunks(record.sha256) == {0: "ok", 1: "ok", 2: "ok"}
        assert store.points(record)["point"].tolist() == list(range(48))
    resumed = sampling.doe(spec, tmp_path / "a.sqlite")
    assert resumed.ran_now == 7 - 3  # ceil(100 / 16) chunks, three stored before
    fresh = sampling.doe(spec, tmp_path / "b.sqlite")
    for name, column in fresh.points.items():
        if name == "reason":
            assert list(column) == list(resumed.points[name])
        else:
            np.testing.assert_array_equal(column, resumed.points[name])


def test_a_resumed_study_keeps_its_chunk_size(tmp_path: Path):
    path = _spec_with(tmp_path, DAMPER, '[doe]\ndesign = "halton"\npoints = 50\nchunk = 20\n')
    with pytest.raises(KeyboardInterrupt):
        sampling.doe(path, tmp_path / "a.sqlite", _StopAfter(1))
    larger = _spec_with(tmp_path, DAMPER, '[doe]\ndesign = "halton"\npoints = 50\nchunk = 7\n')
    out = sampling.doe(larger, tmp_path / "a.sqlite")  # same points: the same study, its 20-point chunks
    assert out.sampling.chunk == 20 and out.ran_now == 2 and out.n_stored == 50


def test_worker_processes_store_what_a_serial_study_stores(tmp_path: Path):
    path = _spec_with(tmp_path, BALLAST, '[doe]\ndesign = "latin_hypercube"\npoints = 600\nchunk = 100\n')
    serial = sampling.doe(path, tmp_path / "a.sqlite")
    parallel = sampling.doe(path, tmp_path / "b.sqlite", ProcessExecutor(2))
    assert parallel.ran_now == 6
    for name in parallel.sampling.columns[:-1]:
        # the same points in chunks of the same rows; the model is elementwise over points, so
        # only the last bits of a BLAS reduction in another process could differ
        np.testing.assert_allclose(parallel.points[name], serial.points[name], rtol=1e-13, equal_nan=True)


def test_the_store_answers_plain_sql(tmp_path: Path):
    out = sampling.doe(DAMPER, tmp_path / "s.sqlite", points=512)
    with sqlite3.connect(tmp_path / "s.sqlite") as db:
        table = out.sampling.points_table
        (feasible,) = db.execute(f"SELECT COUNT(*) FROM {table} WHERE feasible = 1").fetchone()
        (best,) = db.execute(f'SELECT MIN("output.accel_wk_rms") FROM {table} WHERE feasible = 1').fetchone()
    ok = out.points["feasible"] == 1
    assert feasible == ok.sum()
    assert best == out.points["output.accel_wk_rms"][ok].min()


# ------------------------------------------------------------------ main effects and interactions
def test_main_effects_of_an_additive_response_on_a_factorial_are_its_terms():
    unit = designs.full_factorial([5, 4])
    a, b = np.sin(3 * unit[:, 0]), unit[:, 1] ** 2
    e1, e2 = designs.main_effects(unit, a + b)
    # y = a(x1) + b(x2): the mean over x2 at a level of x1 is a(level) + mean of b over its 4 levels
    np.testing.assert_allclose(e1.mean, np.sin(3 * np.linspace(0, 1, 5)) + np.mean(np.linspace(0, 1, 4) ** 2),
                               rtol=1e-14)
    np.testing.assert_allclose(e2.mean, np.linspace(0, 1, 4) ** 2 + np.mean(np.sin(3 * np.linspace(0, 1, 5))),
                               rtol=1e-14)
    assert e1.range == pytest.approx(np.ptp(np.sin(3 * np.linspace(0, 1, 5))), rel=1e-14)
    assert set(e1.count) == {4}


def test_an_interaction_shows_as_lines_of_different_slope_and_none_as_parallel_lines():
    unit = designs.full_factorial([3, 3])
    low, high = designs.interaction(unit, unit[:, 0] * unit[:, 1], 0, 1)
    # y = x1 x2: at x2 = 0 the effect of x1 is flat, at x2 = 1 it is x1 itself
    np.testing.assert_allclose(low.mean, [0, 0, 0], atol=0)
    np.testing.assert_allclose(high.mean, [0, 0.5, 1], rtol=1e-15)
    low, high = designs.interaction(unit, unit[:, 0] + unit[:, 1], 0, 1)
    np.testing.assert_allclose(high.mean - low.mean, [1, 1, 1], rtol=1e-15)  # additive: parallel


def test_stratum_means_of_a_space_filling_design_carry_their_normal_interval():
    rng = np.random.default_rng(5)
    unit = rng.random((4000, 1))
    y = 2.0 * unit[:, 0] + rng.normal(0.0, 0.5, 4000)
    (e,) = designs.main_effects(unit, y, bins=10)
    # each stratum mean estimates 2 x centre with sd 0.5 (+ the slope within the stratum, 0.058) / sqrt(400)
    sd = math.sqrt(0.25 + (2 * 0.1) ** 2 / 12)
    np.testing.assert_allclose(e.half_width, 1.96 * sd / np.sqrt(e.count), rtol=0.1)
    assert np.all(np.abs(e.mean - 2 * e.centre) < 4 * sd / np.sqrt(e.count))


# ------------------------------------------------------------------ the command line
def test_the_doe_command_writes_store_report_and_export(cli, tmp_path: Path):
    out = tmp_path / "doe"
    proc = cli("doe", str(BALLAST), "--points", "300", "--workers", "1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "300 of 300 points" in proc.stdout
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "What the design says" in page and "Main effects" in page
    with Store(out / "results.sqlite") as store:
        record = store.samplings()[0]
        stored = store.points(record)
    n_ok = int(stored["feasible"].sum())
    assert f"<strong>{n_ok:,} of 300</strong>".replace(",", ",") in page
    assert cli("report", str(out)).returncode == 0
    assert cli("export", str(out)).returncode == 0
    with (out / "points.csv").open(encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, units, body = rows[0], rows[1], rows[2:]
    assert units[header.index("x.ballast_mass")] == "kg"
    column = header.index("output.drawbar_pull")
    read = np.array([float(r[column]) if r[column] else np.nan for r in body])
    np.testing.assert_array_equal(read, stored["output.drawbar_pull"])  # repr round-trips every double
    assert cli("export", str(out), "--format", "parquet").returncode == 0
    import pyarrow.parquet as pq

    table = pq.read_table(out / "points.parquet")
    np.testing.assert_array_equal(table.column("x.hitch_height").to_numpy(), stored["x.hitch_height"])
    assert table.schema.field("output.drawbar_pull").metadata[b"unit"] == b"N"


def test_ctrl_c_in_the_doe_command_says_how_many_points_are_stored(cli, tmp_path: Path, monkeypatch):
    path = _spec_with(tmp_path, DAMPER, '[doe]\ndesign = "sobol"\npoints = 64\nchunk = 16\n')
    real = sampling.evaluate_chunk

    def stop_at_third(chunk):
        if chunk.index == 2:
            raise KeyboardInterrupt
        return real(chunk)

    monkeypatch.setattr(sampling, "evaluate_chunk", stop_at_third)
    proc = cli("doe", str(path), "--workers", "1", "--out", str(tmp_path / "d"))
    assert proc.returncode == 130
    assert "interrupted: 32 of 64 points stored" in proc.stderr
    assert "run the same command again" in proc.stderr
    monkeypatch.setattr(sampling, "evaluate_chunk", real)
    proc = cli("doe", str(path), "--workers", "1", "--out", str(tmp_path / "d"))
    assert proc.returncode == 0
    assert "64 of 64 points" in proc.stdout and "2 chunks evaluated now" in proc.stdout


@pytest.mark.parametrize(("doe", "key", "says"), [
    ('design = "sobol"\npoints = 1000', "doe.points", "power of two"),
    ('design = "full_factorial"\nlevels = { load = 3 }', "doe.levels", "no level count for slip"),
    ('design = "full_factorial"\nlevels = 3\npoints = 9', "doe.points", "does not take 'points'"),
    ('design = "latin_hypercube"', "doe.points", "needs 'points'"),
    ('design = "halton"\npoints = 8\noutputs = ["sinkage", "traction"]', "doe.outputs[1]", "traction"),
    ('design = "grid"\npoints = 8', "doe.design", "full_factorial"),
    ('design = "file"\nfile = "p.csv"', "doe.file", "row 2, column load"),
    ('design = "halton"\npoints = 0', "doe.points", ""),
])
def test_a_bad_doe_table_is_one_line_and_writes_nothing(cli, tmp_path: Path, doe: str, key: str, says: str):
    (tmp_path / "p.csv").write_text("load [kN],slip\n9,0.1\n", encoding="utf-8")  # 9 kN > 5 kN
    path = _spec_with(tmp_path, WHEEL, f"[doe]\n{doe}\n")
    line = refused_line(cli("doe", str(path), "--out", str(tmp_path / "out")))
    assert key in line and says in line, line
    assert not (tmp_path / "out").exists()


def test_points_that_do_not_suit_the_design_are_refused(cli, tmp_path: Path):
    line = refused_line(cli("doe", str(WHEEL), "--points", "100", "--out", str(tmp_path / "o")))
    assert "--points" in line and "full_factorial" in line
    line = refused_line(cli("doe", str(DAMPER), "--points", "100", "--out", str(tmp_path / "o")))
    assert "power of two" in line
    line = refused_line(cli("doe", "ch6_problem1", "--out", str(tmp_path / "o")))
    assert "no [doe] table" in line
    assert not (tmp_path / "o").exists()
