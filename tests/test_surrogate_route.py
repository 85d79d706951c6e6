"""The surrogate route end to end: fit surrogates of a family's outputs (from its design of experiments
and from a CSV of measurements), write them, pose the spec on them with [surrogate], optimise, and
verify on the physics.

References: the physics model itself (the Wong–Reece wheel, evaluated at the surrogate optimum) and the
physics problem's own optimum found by IPOPT with exact derivatives; the agreement is judged in units
of each surrogate's test RMSE, the error it showed on points it never saw.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, refused_line
from workbench import fitting
from workbench.figures import MatrixTable
from workbench.solvers import solve
from workbench.spec import load_preset, load_spec

WHEEL = REPO / "problems" / "tractive_efficiency_rigid_wheel.toml"
SURROGATE = REPO / "problems" / "tractive_efficiency_rigid_wheel_surrogate.toml"


def _surrogate_spec(tmp_path: Path, file: Path) -> Path:
    text = WHEEL.read_text(encoding="utf-8").split("\n[doe]")[0]
    path = tmp_path / "on_surrogates.toml"
    path.write_text(f'{text}\n[surrogate]\nfile = "{file}"\n', encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def fitted(tmp_path_factory: pytest.TempPathFactory) -> fitting.Fitted:
    out = tmp_path_factory.mktemp("fit")
    return fitting.fit(WHEEL, out, kinds=["mlp"], repeats=2, max_points=200)


def test_the_surrogate_optimum_holds_on_the_physics(fitted: fitting.Fitted, tmp_path: Path):
    spec = load_spec(_surrogate_spec(tmp_path, fitted.file))
    problem = spec.build()
    result = solve(problem, load_preset("ipopt"), 0)
    assert result.status == "optimal", result.message
    physics = load_spec(WHEEL).build()
    truth = physics.evaluate_point(result.x)
    for name, t in fitted.trainings.items():
        rmse = t.result("mlp").final.test.rmse
        # the surrogate's error at its own optimum, in units of its test RMSE: an optimiser seeks out
        # where a surrogate is optimistic, so allow 4 RMSE (a 4-sigma error of an unbiased fit)
        assert abs(result.outputs[name] - truth.outputs[name][0]) <= 4 * rmse, name
    best = solve(physics, load_preset("ipopt"), 0)
    te = fitted.trainings["tractive_efficiency"].result("mlp").final.test.rmse
    assert truth.outputs["tractive_efficiency"][0] >= best.objectives["tractive_efficiency"] - 8 * te
    assert truth.violation(tol=1e-3)[0] == 0.0  # feasible on the physics to the limits' 0.1 %


def test_the_report_verifies_the_optimum_on_the_physics(fitted: fitting.Fitted, tmp_path: Path):
    spec = load_spec(_surrogate_spec(tmp_path, fitted.file))
    problem = spec.build()
    result = solve(problem, load_preset("ipopt"), 0)
    table, contour = problem.family.figures(problem, result.x)
    assert isinstance(table, MatrixTable) and "physics optimum" in " ".join(table.row_labels)
    physics = load_spec(WHEEL).build()
    row = table.row_labels.index("tractive_efficiency at the surrogate optimum")
    surrogate, truth, error, _ = table.values[row]
    computed = physics.evaluate_point(result.x).outputs["tractive_efficiency"][0]
    assert truth == pytest.approx(computed, rel=1e-12)
    assert error == pytest.approx(surrogate - truth, abs=1e-15)
    assert np.isfinite(contour.z).any()


def test_a_csv_of_measurements_trains_the_same_way(tmp_path: Path):
    physics = load_spec(WHEEL).build()
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.uniform(2e3, 5e3, 120), rng.uniform(0.02, 0.4, 120)])
    out = physics.evaluate(X).outputs
    rows = ["load [kN],slip,tractive_efficiency,drawbar_pull [kN],sinkage [cm]"]
    rows += [f"{a / 1e3:.17g},{b:.17g},{c:.17g},{d / 1e3:.17g},{e * 100:.17g}" for a, b, c, d, e in
             zip(X[:, 0], X[:, 1], out["tractive_efficiency"], out["drawbar_pull"], out["sinkage"])]
    (tmp_path / "bin.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    fitted = fitting.fit(WHEEL, tmp_path / "fit", data=tmp_path / "bin.csv", kinds=["svr"], repeats=2)
    np.testing.assert_allclose(fitted.X, X, rtol=2e-16 * 4)  # kN read back in SI: a few ulps of scaling
    np.testing.assert_allclose(fitted.Y["sinkage"], out["sinkage"], rtol=1e-14)
    assert fitted.trainings["tractive_efficiency"].result("svr").final.test.r2 > 0.95
    family = load_spec(_surrogate_spec(tmp_path, fitted.file)).build().family
    assert family.surrogates["sinkage"].kind == "svr"


def test_the_spec_hash_follows_the_surrogates_content(fitted: fitting.Fitted, tmp_path: Path):
    a = load_spec(_surrogate_spec(tmp_path, fitted.file)).sha256
    copy = tmp_path / "same.json"
    copy.write_bytes(fitted.file.read_bytes())
    assert load_spec(_surrogate_spec(tmp_path, copy)).sha256 == a  # content, not place
    data = json.loads(copy.read_text())
    copy.write_text(json.dumps(data, sort_keys=True, indent=1))  # the same models, other bytes
    assert load_spec(_surrogate_spec(tmp_path, copy)).sha256 != a
    assert load_spec(WHEEL).sha256 != a


def test_the_catalogue_surrogate_spec_runs_and_reports(cli, tmp_path: Path):
    proc = cli("compare", str(SURROGATE), "--solvers", "ipopt,ica", "--repeats", "1", "--workers", "1",
               "--out", str(tmp_path / "c"))
    assert proc.returncode == 0, proc.stderr
    page = (tmp_path / "c" / "index.html").read_text(encoding="utf-8")
    assert "on the physics" in page and "misleads" in page


def test_the_surrogate_command_writes_the_file_and_the_report(cli, tmp_path: Path):
    proc = cli("surrogate", str(WHEEL), "--kinds", "mlp", "--repeats", "2", "--max-points", "100",
               "--workers", "1", "--out", str(tmp_path / "s"))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "s" / "surrogates.json").is_file()
    page = (tmp_path / "s" / "index.html").read_text(encoding="utf-8")
    assert "Which model to trust" in page and "Every kind on every output" in page


@pytest.mark.parametrize(("args", "says"), [
    (["--kinds", "mlp,tree"], "unknown kind 'tree'"),
    (["--data", "nowhere.csv"], "is not a file"),
])
def test_a_bad_surrogate_command_is_one_line(cli, tmp_path: Path, args: list[str], says: str):
    line = refused_line(cli("surrogate", str(WHEEL), *args, "--out", str(tmp_path / "o")))
    assert says in line, line


def test_a_bad_surrogate_table_is_one_line(cli, tmp_path: Path):
    (tmp_path / "bad.json").write_text("{", encoding="utf-8")
    line = refused_line(cli("validate", str(_surrogate_spec(tmp_path, tmp_path / "bad.json"))))
    assert "surrogate.file" in line
    line = refused_line(cli("surrogate", "ch6_problem1", "--out", str(tmp_path / "o")))
    assert "no [doe] table" in line
