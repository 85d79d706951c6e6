"""The Dask executor on a real local cluster: a killed worker loses no run and duplicates none;
a lost scheduler or a cluster without workers is one line and exit 1; tasks use one BLAS thread.

The cluster is started the way users start one: ``dask scheduler`` and two
``dask worker`` processes on 127.0.0.1. Workers run without a nanny, so a
SIGKILL removes a worker for good (a nanny would restart it) and its run must
be rescheduled on the other one.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, run_cli
from tests.test_faults import _kills_its_worker_on_seed_1
from tests.test_study import _blas_threads, _comparable, _rows, _small_spec, _wait_for_rows
from workbench import cli, study
from workbench.spec import load_preset, load_spec
from workbench.store import Store

DASK = str(Path(sys.executable).parent / "dask")
BUDGET, REPEATS = 2000, 6
IMPORTABLE = os.pathsep.join(sys.path)  # the cluster imports what this test does, its own functions too


@dataclass
class Cluster:
    address: str
    scheduler: subprocess.Popen
    workers: list[subprocess.Popen] = field(default_factory=list)


def _start(args: list[str], log: Path, **env: str) -> subprocess.Popen:
    with log.open("w") as out:
        return subprocess.Popen([DASK, *args], cwd=log.parent, stdout=out, stderr=subprocess.STDOUT,
                                env={**os.environ, "PYTHONPATH": IMPORTABLE, **env}, start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)


@contextmanager
def _cluster(tmp_path: Path, workers: int = 2, **scheduler_env: str) -> Iterator[Cluster]:
    """A scheduler and ``workers`` single-threaded workers (no nanny), all stopped afterwards.

    The cluster has this process's ``sys.path``, so tests may send it functions
    of their own.
    """
    from distributed import Client

    started: list[subprocess.Popen] = []
    try:
        file = tmp_path / "scheduler.json"
        file.unlink(missing_ok=True)  # the address comes from a scheduler started now
        started.append(_start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(file)], tmp_path / "scheduler.log", **scheduler_env))
        deadline = time.monotonic() + 30
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.1)  # the file is written whole, but give the writer its close
        address = json.loads(file.read_text())["address"]
        for k in range(workers):
            started.append(_start(["worker", address, "--nworkers", "1", "--nthreads", "1",
                                   "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
                                   "--local-directory", str(tmp_path / "dask")],
                                  tmp_path / f"worker{k}.log"))
        if workers:
            with Client(address, timeout=10, set_as_default=False) as client:
                client.wait_for_workers(workers, timeout=30)
        yield Cluster(address, started[0], started[1:])
    finally:
        for proc in reversed(started):
            _stop(proc)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    with _cluster(tmp_path) as running:
        yield running


def test_compare_on_dask_survives_a_killed_worker(cluster: Cluster, tmp_path: Path):
    spec_path = _small_spec(tmp_path, budget=BUDGET, repeats=REPEATS)
    out = tmp_path / "dask"
    db = out / "results.sqlite"
    total = 2 * REPEATS
    proc = subprocess.Popen(
        [str(Path(sys.executable).parent / "workbench"), "compare", str(spec_path),
         "--scheduler", cluster.address, "--out", str(out)],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_rows(db, 2, proc, 60, "a worker could be killed")
        os.kill(cluster.workers[0].pid, signal.SIGKILL)
        killed_at = len(_rows(db))
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    assert killed_at < total
    assert cluster.workers[0].wait(timeout=10) == -signal.SIGKILL
    assert f"{total} runs (0 failed), {total} run now" in stdout, stdout
    log = (tmp_path / "scheduler.log").read_text()
    # finished runs were released: at most the one task the killed worker (one thread) had finished
    # but not yet handed to the client is computed again
    lost = re.findall(r"recomputed elsewhere: \{([^}]*)\}", log)
    assert "Remove worker" in log and sum(keys.count("'run-") for keys in lost) <= 1, lost
    rows = _rows(db)
    assert sorted(rows) == sorted((s, seed) for s in ("ga", "de") for seed in range(REPEATS))

    spec = load_spec(spec_path)
    runs = study.plan(spec, [load_preset(n).with_budget(BUDGET) for n in ("ga", "de")], range(REPEATS))
    with Store(db) as dask, Store(tmp_path / "serial.sqlite") as serial:
        study.run_study(runs, serial, study.SerialExecutor())
        assert sorted(map(_comparable, dask.results())) == sorted(map(_comparable, serial.results()))


def test_dask_map_yields_each_run_once(cluster: Cluster, tmp_path: Path):
    spec = load_spec(_small_spec(tmp_path, budget=200, repeats=3))
    runs = study.plan(spec, [load_preset(n).with_budget(200) for n in ("ga", "de")], range(3))
    with study.open_executor(scheduler=cluster.address) as executor:
        keys = [(r.spec_sha256, r.preset_sha256, r.seed) for r in executor.map(study.execute, runs)]
    assert sorted(keys) == sorted(r.key for r in runs)


@pytest.mark.parametrize("address", ["localhost", "udp://127.0.0.1:8786", "tcp://127.0.0.1:{port}"])
def test_a_bad_scheduler_address_is_one_line_and_exit_2(address: str, tmp_path: Path):
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = address.format(port=port)
    res = run_cli("compare", str(_small_spec(tmp_path)), "--scheduler", address,
                  "--out", str(tmp_path / "out"), timeout=60)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --scheduler: {address}: "), res.stderr
    assert not (tmp_path / "out" / "results.sqlite").exists()


def test_a_lost_scheduler_is_one_line_and_exit_1_and_keeps_what_is_stored(cluster: Cluster, tmp_path: Path):
    spec_path = _small_spec(tmp_path, budget=BUDGET, repeats=REPEATS)
    out = tmp_path / "lost"
    db = out / "results.sqlite"
    args = [str(Path(sys.executable).parent / "workbench"), "compare", str(spec_path), "--out", str(out)]
    proc = subprocess.Popen([*args, "--scheduler", cluster.address], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_rows(db, 2, proc, 60, "its scheduler could be killed")
        _stop(cluster.scheduler)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    stored = len(_rows(db))
    assert proc.returncode == 1, stderr
    assert stderr.strip().splitlines() == [
        f"error: lost the connection to the Dask scheduler at {cluster.address}; {stored} of {2 * REPEATS} "
        f"runs stored in {db}; run the same command again to finish"]
    assert 2 <= stored < 2 * REPEATS
    with Store(db) as store:  # what was stored is whole
        assert len(store.results()) == stored


def test_a_cluster_without_workers_is_one_line_and_exit_1_after_the_worker_timeout(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]):
    monkeypatch.setattr(study, "DaskExecutor", functools.partial(study.DaskExecutor, worker_timeout=1))
    out = tmp_path / "idle"
    with _cluster(tmp_path, workers=0) as idle:
        t0 = time.monotonic()
        code = cli.main(["compare", str(_small_spec(tmp_path)), "--scheduler", idle.address,
                         "--out", str(out)])
        waited = time.monotonic() - t0
    assert code == 1
    assert capsys.readouterr().err.strip().splitlines() == [
        f"error: no Dask worker joined the scheduler at {idle.address} within 1 s; start one with "
        f"`dask worker {idle.address}`; 0 of 8 runs stored in {out / 'results.sqlite'}; "
        "run the same command again to finish"]
    assert waited < 20


def test_a_dask_task_uses_one_blas_thread(cluster: Cluster, tmp_path: Path):
    spec = load_spec(_small_spec(tmp_path))
    runs = study.plan(spec, [load_preset("ga")], range(2))
    with study.open_executor(scheduler=cluster.address) as executor:
        threads = list(executor.map(_blas_threads, runs))
    # every BLAS the task's process has loaded (NumPy's OpenBLAS at least; SciPy's once imported)
    assert len(threads) == 2 and all(t and set(t) == {1} for t in threads), threads


def test_a_run_that_kills_its_dask_workers_is_a_failed_result(tmp_path: Path):
    spec = load_spec(_small_spec(tmp_path, budget=200))
    runs = study.plan(spec, [load_preset("ga").with_budget(200)], range(3))
    with _cluster(tmp_path, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0") as two, \
            study.open_executor(scheduler=two.address) as executor:
        results = {r.seed: r for r in executor.map(_kills_its_worker_on_seed_1, runs)}
    assert sorted(results) == [0, 1, 2]
    assert results[1].status == "failed" and results[1].message.startswith("KilledWorker: "), results[1]
    assert results[0].status != "failed" and results[2].status != "failed"


def test_a_doe_on_dask_stores_what_a_serial_doe_stores(cluster: Cluster, tmp_path: Path):
    from workbench import sampling

    spec = load_spec(REPO / "problems" / "tractor_ballast_drawbar.toml")
    points = dataclasses.replace(sampling.doe_points(spec, 1000), chunk=128)
    executor = study.DaskExecutor(cluster.address)
    try:
        on_dask = sampling.sample(points, tmp_path / "dask.sqlite", executor)
    finally:
        executor.close()
    serial = sampling.sample(points, tmp_path / "serial.sqlite")
    assert on_dask.ran_now == 8 and on_dask.n_stored == 1000
    for name in serial.sampling.columns[:-1]:
        # the same rows in the same chunks on another process: elementwise model, round-off at most
        np.testing.assert_allclose(on_dask.points[name], serial.points[name], rtol=1e-13, equal_nan=True)
