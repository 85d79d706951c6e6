"""The Dask executor on a real local cluster: a killed worker loses no run and duplicates none.

The cluster is started the way users start one: ``dask scheduler`` and two
``dask worker`` processes on 127.0.0.1. Workers run without a nanny, so a
SIGKILL removes a worker for good (a nanny would restart it) and its run must
be rescheduled on the other one.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from tests.conftest import REPO, run_cli
from tests.test_study import _comparable, _rows, _small_spec
from workbench import study
from workbench.spec import load_preset, load_spec
from workbench.store import Store

DASK = str(Path(sys.executable).parent / "dask")
BUDGET, REPEATS = 2000, 6


@dataclass
class Cluster:
    address: str
    scheduler: subprocess.Popen
    workers: list[subprocess.Popen] = field(default_factory=list)


def _start(args: list[str], log: Path) -> subprocess.Popen:
    with log.open("w") as out:
        return subprocess.Popen([DASK, *args], cwd=log.parent, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    """A scheduler and two single-threaded workers (no nanny), all stopped afterwards."""
    from distributed import Client

    started: list[subprocess.Popen] = []
    try:
        file = tmp_path / "scheduler.json"
        started.append(_start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(file)], tmp_path / "scheduler.log"))
        deadline = time.monotonic() + 30
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.1)  # the file is written whole, but give the writer its close
        address = json.loads(file.read_text())["address"]
        for k in range(2):
            started.append(_start(["worker", address, "--nworkers", "1", "--nthreads", "1",
                                   "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
                                   "--local-directory", str(tmp_path / "dask")],
                                  tmp_path / f"worker{k}.log"))
        with Client(address, timeout=10, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=30)
        yield Cluster(address, started[0], started[1:])
    finally:
        for proc in reversed(started):
            _stop(proc)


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
        deadline = time.monotonic() + 60
        while len(_rows(db)) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, "the study finished before a worker could be killed"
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
    assert "Remove worker" in log and "recomputed elsewhere" not in log  # finished runs were released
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
