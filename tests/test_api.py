"""The Python API gives what the command line gives: ``workbench.study.compare``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO
from workbench.solvers.base import MAX_SEED
from workbench.spec import SpecError, load_preset, load_spec
from workbench.store import Store
from workbench.study import SerialExecutor, compare

SOLVERS = ["ipopt", "ga"]
BUDGET = 600  # GA: 12 generations of 50; IPOPT needs fewer than 600 evaluations here


def _small_spec(tmp_path: Path, spec_text: str, study: str = f"budget = {BUDGET}") -> Path:
    """The damper-tuning spec with a small study budget (and whatever else ``study`` says)."""
    path = tmp_path / "damper_api.toml"
    path.write_text(spec_text.replace("budget = 5000", study))
    return path


def _grid_optimum(path: Path) -> float:
    """Best feasible objective of the spec on a 150 x 150 log grid (a second method)."""
    problem = load_spec(path).build()
    c, k = np.meshgrid(np.geomspace(100, 1e4, 150), np.geomspace(1e3, 1e5, 150))
    ev = problem.evaluate(np.column_stack([c.ravel(), k.ravel()]))
    return float(np.where(ev.feasible, ev.F[:, 0], np.inf).min())


def test_compare_from_python_stores_what_the_command_line_stores(tmp_path, cli, spec_text):
    path = _small_spec(tmp_path, spec_text)
    out = tmp_path / "cli"
    proc = cli("compare", str(path), "--solvers", ",".join(SOLVERS), "--repeats", "2", "--workers", "1",
               "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "4 runs (0 failed), 4 run now" in proc.stdout

    outcome = compare(str(path), SOLVERS, seeds=range(2), store=tmp_path / "api.sqlite")
    assert (outcome.ran_now, outcome.found, outcome.failed) == (4, 0, 0)
    assert outcome.store == tmp_path / "api.sqlite"
    assert [p.budget for p in outcome.comparison.presets] == [BUDGET, BUDGET]  # the study's budget
    with Store(out / "results.sqlite") as store:
        by_cli = {(r.solver, r.seed): r for r in store.results()}
    by_api = {(r.solver, r.seed): r for r in outcome.results}
    assert by_api.keys() == by_cli.keys() == {(s, seed) for s in SOLVERS for seed in (0, 1)}
    for key, r in by_api.items():
        c = by_cli[key]
        assert (r.spec_sha256, r.preset_sha256, r.status) == (c.spec_sha256, c.preset_sha256, c.status)
        # the same code on the same seed in one process: equal to the last bit
        assert r.x == c.x and r.objectives == c.objectives, key

    # a second method: IPOPT is no worse than the grid's best feasible point, and within the grid's
    # resolution of it (a grid point lies up to one 3 % cell inside the active tyre-load limit; over
    # 150 to 600 points per axis the grid's best stays within 1e-3 of the optimum)
    grid = _grid_optimum(path)
    for seed in (0, 1):
        value = by_api[("ipopt", seed)].objectives["accel_wk_rms"]
        assert value <= grid * (1 + 1e-9) and value == pytest.approx(grid, rel=2e-3)

    with Store(tmp_path / "api.sqlite") as store:  # an open store, and an explicit executor
        again = compare(load_spec(path), [load_preset(n).with_budget(BUDGET) for n in SOLVERS], [0, 1, 2],
                        store, SerialExecutor())
    assert (again.ran_now, again.found, len(again.results)) == (2, 4, 6)  # only seed 2 is new
    found = {(r.solver, r.seed): r.x for r in again.results if r.seed < 2}
    assert found == {key: r.x for key, r in by_api.items()}


def test_a_bad_solver_name_is_the_line_the_command_line_prints(tmp_path, cli):
    proc = cli("compare", "damper_tuning", "--solvers", "ipopt,gaa", "--repeats", "1",
               "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert proc.returncode == 2
    with pytest.raises(SpecError) as err:
        compare("damper_tuning", ["ipopt", "gaa"], [0], tmp_path / "api.sqlite")
    assert proc.stderr == f"error: {err.value}\n"
    assert str(err.value).startswith("gaa: no solver preset 'gaa'; did you mean 'ga'? allowed: de, ")
    assert ", ga, " in str(err.value)
    assert not (tmp_path / "api.sqlite").exists()


def test_a_bad_seed_is_the_line_the_command_line_prints(tmp_path, cli, spec_text):
    path = _small_spec(tmp_path, spec_text, f"budget = {BUDGET}\nfirst_seed = {MAX_SEED}")
    path.write_text(path.read_text().replace("repeats = 30", "repeats = 1"))
    proc = cli("compare", str(path), "--solvers", "ga", "--repeats", "2", "--out", str(tmp_path / "out"),
               cwd=tmp_path)  # seeds 2^63-1 and 2^63
    assert proc.returncode == 2
    with pytest.raises(SpecError) as err:
        compare(str(path), ["ga"], [MAX_SEED, MAX_SEED + 1], tmp_path / "api.sqlite")
    assert proc.stderr == f"error: {err.value}\n"
    assert str(err.value) == f"seeds: seed {2**63} is not allowed; allowed: integers 0 … 2^63-1"
    assert not (tmp_path / "api.sqlite").exists() and not (tmp_path / "out" / "results.sqlite").exists()


def test_compare_defaults_to_the_specs_study(tmp_path, spec_text):
    path = _small_spec(tmp_path, spec_text, f"budget = {BUDGET}\nfirst_seed = 5")
    path.write_text(path.read_text().replace('solvers = ["ipopt", "slsqp", "ga", "de", "pso"]',
                                             'solvers = ["slsqp"]').replace("repeats = 30", "repeats = 2"))
    outcome = compare(str(path), None, None, tmp_path / "api.sqlite")
    assert sorted((r.solver, r.seed) for r in outcome.results) == [("slsqp", 5), ("slsqp", 6)]
    # SLSQP and the grid agree to the grid's resolution (see above)
    grid = _grid_optimum(path)
    assert all(r.objectives["accel_wk_rms"] == pytest.approx(grid, rel=2e-3) for r in outcome.results)


def test_a_single_objective_solver_on_two_objectives_is_refused_before_a_store_exists(tmp_path):
    spec = load_spec(REPO / "problems" / "damper_tuning_pareto.toml")
    with pytest.raises(SpecError, match=r"study.solvers: solver 'ga' \(pymoo.ga\) is single-objective; "
                                        r"this spec has 2 objectives"):
        compare(spec, ["ga"], [0], tmp_path / "api.sqlite")
    assert not (tmp_path / "api.sqlite").exists()
