"""SQLite store: one row per (spec, preset, seed), durable across connections."""

from __future__ import annotations

import sqlite3

import pytest

from workbench.export import runs_table
from workbench.result import Result
from workbench.spec import SpecError
from workbench.store import NotAStore, Store


def _result(seed: int, solver: str = "ga", value: float = 1.0) -> Result:
    return Result(problem="p", spec_sha256="s" * 64, solver=solver, preset_sha256=solver * 8, seed=seed,
                  status="feasible", x={"a": value}, objectives={"f": value}, history=[[1.0, value]])


def test_add_is_idempotent_per_key_and_survives_reopening(tmp_path):
    path = tmp_path / "r.sqlite"
    with Store(path) as store:
        assert store.add(_result(0))
        assert store.add(_result(1))
        assert not store.add(_result(0, value=99.0))  # same key: kept once, first wins
        assert store.add(_result(0, solver="de"))
    with Store(path) as store:
        assert len(store) == 3
        assert store.keys() == {("s" * 64, "ga" * 8, 0), ("s" * 64, "ga" * 8, 1), ("s" * 64, "de" * 8, 0)}
        got = store.results("s" * 64, ["ga" * 8])
        assert [(r.seed, r.objectives["f"]) for r in got] == [(0, 1.0), (1, 1.0)]
        assert got[0] == _result(0)  # the JSON round trip loses nothing


def test_store_uses_write_ahead_logging(tmp_path):
    path = tmp_path / "r.sqlite"
    Store(path).close()
    mode = sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0]
    assert mode == "wal"


def test_a_damaged_store_is_refused_and_left_byte_for_byte(tmp_path):
    path = tmp_path / "r.sqlite"
    with Store(path) as store:
        for seed in range(40):
            store.add(_result(seed))
    damaged = bytearray(path.read_bytes())
    damaged[3 * 4096:4 * 4096] = b"\xff" * 4096  # one page of the table overwritten
    path.write_bytes(damaged)
    with pytest.raises(NotAStore) as refused:
        Store(path)
    assert isinstance(refused.value, SpecError)  # bad input: exit 2 in the CLI
    assert str(refused.value).startswith(f"{path}: unreadable as a results store (database disk image is "
                                         "malformed); ")
    assert path.read_bytes() == damaged
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.sqlite"]


def test_a_design_record_round_trips_through_the_store_as_strict_json(tmp_path):
    import json

    import numpy as np

    from workbench.result import ControllerRecord, Design, MuCurve, SampledResponse, VerifiedNorm

    controller = ControllerRecord(A=[[-2.0, 0.0], [1.0, -3.0]], B=[[1.0, 0.0], [0.0, 2.0]], C=[[0.5, -1.0]],
                                  D=[[0.0, 0.25]], inputs=("sd", "ab"), outputs=("u",))
    design = Design("hinf", controller, history_of="hinf_norm", achieved=VerifiedNorm("hinf", 0.67, "norm"),
                    time_response=SampledResponse([0.0, 0.1], {"fs": [0.0, -12.5]}),
                    mu=MuCurve([1.0, 10.0], rs_upper=[0.5, np.inf], rp_upper=[0.9, 1.1]),
                    reported={"gamma_claimed": 0.66, "unbounded": float("nan")}, own_history=((1, 0.67),))
    run = _result(0, solver="hinf")
    run.design = design
    with Store(tmp_path / "r.sqlite") as store:
        store.add(run)
        (text,) = store._db.execute("SELECT result_json FROM runs").fetchone()
        (back,) = store.results()

    def refuse(constant: str) -> None:
        raise AssertionError(f"{constant} in strict JSON")

    data = json.loads(text, parse_constant=refuse)  # no NaN or Infinity anywhere
    assert data["design"]["mu"]["rs_upper"] == [0.5, None] and data["design"]["reported"]["unbounded"] is None
    assert back.design.controller == controller and back.design.controller.order == 2
    np.testing.assert_array_equal(back.design.controller.system().C, [[0.5, -1.0]])
    assert back.design.achieved == design.achieved and back.design.time_response == design.time_response
    assert np.isnan(back.design.mu.rs_upper[1]) and back.design.mu.rp_upper.tolist() == [0.9, 1.1]
    assert back.design.own_history == ((1.0, 0.67),) and back.design.history_of == "hinf_norm"
    # a static gain (order 0) keeps its shape through the empty A, B, C of the JSON
    static = ControllerRecord([], [], [], [[1.5, 0.0]], inputs=("sd", "ab"), outputs=("u",))
    passive = _result(1, solver="passive")
    passive.design = Design("passive", static)
    again = Result.from_json(passive.to_json())
    assert again == passive and again.design.controller.B.shape == (0, 2)
    np.testing.assert_array_equal(again.design.controller.system().D, [[1.5, 0.0]])


@pytest.mark.parametrize("version, age", [(0, "an older"), (1, "an older"), (3, "a newer")])
def test_a_store_of_another_result_format_is_refused_and_left_byte_for_byte(tmp_path, version, age):
    path = tmp_path / "r.sqlite"
    with Store(path) as store:
        store.add(_result(0))
    db = sqlite3.connect(path)
    db.execute(f"PRAGMA user_version = {version}")  # 0: a store written before formats were recorded
    db.commit()
    db.close()
    before = path.read_bytes()
    with pytest.raises(NotAStore) as refused:
        Store(path)
    assert str(refused.value).startswith(f"{path}: holds runs in result format {max(version, 1)}, written "
                                         f"by {age} workbench (this version reads format 2); ")
    assert path.read_bytes() == before


def test_an_empty_store_of_any_format_is_taken_over(tmp_path):
    path = tmp_path / "r.sqlite"
    sqlite3.connect(path).close()
    with Store(path) as store:
        store.add(_result(0))
    assert sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0] == 2


@pytest.mark.parametrize(("stored", "return_status", "read"), [
    ("optimal", "Solved_To_Acceptable_Level", "acceptable"),  # written before the status existed
    ("optimal", "Solve_Succeeded", "optimal"),
    ("acceptable", "Solved_To_Acceptable_Level", "acceptable"),
    ("budget", "Solved_To_Acceptable_Level", "budget"),  # only an "optimal" claim is re-read
])
def test_an_old_optimal_acceptable_level_exit_reads_back_as_acceptable(tmp_path, stored, return_status,
                                                                      read):
    run = Result(problem="p", spec_sha256="s" * 64, solver="ipopt", preset_sha256="i" * 64, seed=0,
                 status=stored, x={"a": 1.0}, objectives={"f": 1.0},
                 certificate={"kkt_residual": 2e-9, "ipopt": {"return_status": return_status}})
    with Store(tmp_path / "r.sqlite") as store:
        store.add(run)
    with Store(tmp_path / "r.sqlite") as store:
        (got,) = store.results()
        (row,) = runs_table(store)
    assert got.status == read and got.ok
    assert row["status"] == read  # and so the export
    column = sqlite3.connect(tmp_path / "r.sqlite").execute("SELECT status FROM runs").fetchone()
    assert column == (stored,)  # the file is read, never rewritten
