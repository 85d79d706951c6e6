"""The whole path, as a user runs it: spec → CLI → solver → result.json → HTML in a real browser."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import REPO
from workbench.spec import load_spec


@pytest.fixture(scope="module")
def grid_optimum():
    """Best feasible point of the damper-tuning spec on a dense log grid: a second method."""
    problem = load_spec(REPO / "problems" / "damper_tuning.toml").build()
    c, k = np.meshgrid(np.geomspace(100, 1e4, 600), np.geomspace(1e3, 1e5, 600))
    X = np.column_stack([c.ravel(), k.ravel()])
    ev = problem.evaluate(X)
    f = np.where(ev.feasible, ev.F[:, 0], np.inf)
    return float(f.min()), X[np.argmin(f)]


def test_run_writes_a_result_and_a_report_that_a_browser_opens(cli, check_page, tmp_path, grid_optimum):
    out = tmp_path / "run"
    proc = cli("run", "problems/damper_tuning.toml", "--solver", "ipopt", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    result = json.loads((out / "result.json").read_text())
    for key in ("problem", "spec_sha256", "solver", "seed", "status", "x", "objectives", "constraints",
                "outputs", "n_evaluations", "wall_time_s", "history", "certificate"):
        assert key in result, key
    assert result["status"] == "optimal"
    assert set(result["outputs"]) >= {"accel_rms", "accel_wk_rms", "travel_rms", "tyre_load_rms"}
    best_grid, x_grid = grid_optimum
    value = result["objectives"]["accel_wk_rms"]
    # IPOPT is no worse than the grid's best feasible point and lands in its cell
    assert value <= best_grid * (1 + 1e-9)
    assert value == pytest.approx(best_grid, rel=2e-3)
    np.testing.assert_allclose(list(result["x"].values()), x_grid, rtol=0.05)  # flat along the limit
    assert result["constraints"]["tyre_load_ratio"]["active"] is True
    assert result["certificate"]["kkt_residual"] < 1e-6
    text = check_page(out / "index.html")["text"]
    assert f"{value:.4g}" in text and result["spec_sha256"] in text and "active" in text


def test_pareto_comparison_report_shows_both_fronts_and_the_gap(cli, check_page, tmp_path):
    out = tmp_path / "pareto"
    proc = cli("compare", "problems/damper_tuning_pareto.toml", "--repeats", "2", "--workers", "2",
               "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "4 runs (0 failed)" in proc.stdout
    probe = check_page(out / "index.html")
    text = probe["text"]
    assert "HV gap" in text and "nsga2" in text and "ipopt" in text
    assert probe["nSvgs"] >= 2  # convergence and the Pareto fronts
    from workbench.report.statistics import comparison_table
    from workbench.store import Store

    problem = load_spec(REPO / "problems" / "damper_tuning_pareto.toml").build()
    with Store(out / "results.sqlite") as store:
        rows = {r["solver"]: r for r in comparison_table(problem, store.results())}
    # against the continuous exact front every finite front has a gap >= 0, and NSGA-II's
    # 100 points at 10 000 evaluations sit within a few per cent of it
    assert 0 <= rows["nsga2"]["hv_gap_median"] < 0.03
    assert 0 <= rows["ipopt"]["hv_gap_median"] < 0.05
