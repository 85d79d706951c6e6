"""Faults while a comparison runs: a killed worker, a store that is not one, a full disk.

Each fault is real: a worker process killed with SIGKILL, files that SQLite
refuses, and a file-size limit (RLIMIT_FSIZE) that makes SQLite's writes fail
as on a full disk. None may cost a stored run or print a traceback.
"""

from __future__ import annotations

import hashlib
import os
import resource
import signal
import sqlite3
import subprocess
from pathlib import Path

import psutil
import pytest

from tests.conftest import REPO, WORKBENCH
from tests.test_study import _rows, _small_spec, _wait_for_rows
from workbench import cli, study
from workbench.result import Result
from workbench.spec import load_preset, load_spec
from workbench.store import Store

RUNS = [(s, seed) for s in ("ga", "de") for seed in range(6)]


def test_a_worker_killed_with_sigkill_costs_no_run(tmp_path: Path):
    out = tmp_path / "out"
    db = out / "results.sqlite"
    proc = subprocess.Popen([WORKBENCH, "compare", str(_small_spec(tmp_path, budget=1500, repeats=6)),
                             "--workers", "2", "--out", str(out)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_rows(db, 2, proc, 120, "a worker could be killed")
        workers = [p for p in psutil.Process(proc.pid).children(recursive=True)
                   if "spawn_main" in " ".join(p.cmdline())]
        assert len(workers) == 2, workers
        workers[0].send_signal(signal.SIGKILL)
        killed_at = len(_rows(db))
        stdout, stderr = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not workers[0].is_running()
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    assert killed_at < len(RUNS)
    assert f"{len(RUNS)} runs (0 failed), {len(RUNS)} run now" in stdout, stdout
    rows = _rows(db)
    assert sorted(rows) == sorted(RUNS)  # nothing lost, nothing twice


def _kills_its_worker_on_seed_1(run: study.Run) -> Result:
    if run.seed == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return study.execute(run)


def test_a_run_that_keeps_killing_its_worker_is_stored_as_failed(tmp_path: Path):
    spec = load_spec(_small_spec(tmp_path, budget=200))
    runs = study.plan(spec, [load_preset("ga").with_budget(200)], range(3))
    executor = study.ProcessExecutor(2, allowed_failures=1)
    with Store(tmp_path / "r.sqlite") as store:
        for result in executor.map(_kills_its_worker_on_seed_1, runs):
            store.add(result)
        results = {r.seed: r for r in store.results()}
    assert sorted(results) == [0, 1, 2]
    assert results[1].status == "failed"
    assert results[1].message == ("BrokenProcessPool: the worker process running it died 2 times "
                                  "(killed, out of memory, or a crash in native code)")
    assert results[0].status != "failed" and results[2].status != "failed"


def _garbage(path: Path) -> None:
    path.write_bytes(hashlib.sha512(b"not a database").digest() * 64)


def _text(path: Path) -> None:
    path.write_text("seed,solver\n0,ga\n")


def _other_database(path: Path) -> None:
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE measurements (t REAL, v REAL)")
    db.close()


@pytest.mark.parametrize(("make", "what"), [
    (_garbage, "unreadable as a results store (file is not a database)"),
    (_text, "unreadable as a results store (file is not a database)"),
    (_other_database, "a SQLite database of something else (tables: measurements)"),
    (Path.mkdir, "is a directory"),
])
def test_a_store_that_is_not_one_is_one_line_exit_2_and_left_as_it_was(
        make, what: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    out = tmp_path / "out"
    out.mkdir()
    db = out / "results.sqlite"
    make(db)
    before = {p.name: p.is_dir() or p.read_bytes() for p in out.iterdir()}
    code = cli.main(["compare", str(_small_spec(tmp_path)), "--workers", "1", "--out", str(out)])
    assert code == 2
    assert capsys.readouterr().err.splitlines() == [
        f"error: {db}: {what}; a results store is a SQLite file written by workbench; this one is left "
        "as it is: move it away or choose another output directory"]
    assert {p.name: p.is_dir() or p.read_bytes() for p in out.iterdir()} == before


def _file_size_limit(size: int) -> None:
    """In the child: writes beyond ``size`` bytes fail (EFBIG) instead of killing it (SIGXFSZ)."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (size, resource.RLIM_INFINITY))


def test_a_full_disk_is_one_line_exit_1_and_the_same_command_finishes(tmp_path: Path):
    out = tmp_path / "out"
    db = out / "results.sqlite"
    args = [WORKBENCH, "compare", str(_small_spec(tmp_path, repeats=6)), "--workers", "2", "--out", str(out)]
    # 96 KiB: the empty store's 36 KiB of schema, its recipe and a few runs, not all six
    full = subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=240,
                          preexec_fn=lambda: _file_size_limit(96 * 1024))
    assert full.returncode == 1, full.stderr
    stored = len(_rows(db))
    assert 1 <= stored < len(RUNS)
    assert full.stderr.splitlines() == [
        f"error: {db}: cannot store a run (disk I/O error); {stored} of {len(RUNS)} runs stored in {db}; "
        "run the same command again to finish"]
    with Store(db) as store:  # what was stored is whole
        assert len(store.results()) == stored

    again = subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=240)
    assert again.returncode == 0, again.stderr
    assert f"{len(RUNS)} runs (0 failed), {len(RUNS) - stored} run now" in again.stdout, again.stdout
    assert sorted(_rows(db)) == sorted(RUNS)
