"""Studies: executors agree run for run; a killed compare resumes without loss or duplicates;
workers (and their driver) use one BLAS thread."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import psutil
from threadpoolctl import threadpool_info

from tests.conftest import REPO, WORKBENCH, call_cli
from workbench import study
from workbench.spec import load_preset, load_spec
from workbench.store import Store


def _small_spec(tmp_path: Path, budget: int = 600, repeats: int = 4) -> Path:
    text = (REPO / "problems" / "damper_tuning.toml").read_text()
    text = text.replace("repeats = 30", f"repeats = {repeats}").replace("budget = 5000", f"budget = {budget}")
    text = text.replace('solvers = ["ipopt", "slsqp", "ga", "de", "pso"]', 'solvers = ["ga", "de"]')
    path = tmp_path / "small.toml"
    path.write_text(text)
    return path


def _comparable(result) -> tuple:
    return (result.solver, result.seed, result.status, result.x, result.objectives,
            result.n_evaluations, result.history)


def test_process_executor_matches_serial_run_for_run(tmp_path):
    spec = load_spec(_small_spec(tmp_path, budget=300, repeats=2))
    presets = [load_preset(n).with_budget(300) for n in ("ga", "de")]
    runs = study.plan(spec, presets, [0, 1])
    with Store(tmp_path / "a.sqlite") as a, Store(tmp_path / "b.sqlite") as b:
        assert study.run_study(runs, a, study.SerialExecutor()) == 4
        assert study.run_study(runs, b, study.ProcessExecutor(2)) == 4
        assert study.run_study(runs, b, study.ProcessExecutor(2)) == 0  # nothing missing
        assert sorted(map(_comparable, a.results())) == sorted(map(_comparable, b.results()))


def _rows(db: Path) -> list[tuple]:
    if not db.exists():
        return []
    try:
        con = sqlite3.connect(db, timeout=5)
        return con.execute("SELECT solver, seed FROM runs").fetchall()
    except sqlite3.OperationalError:
        return []


def _wait_for_rows(db: Path, n: int, proc: subprocess.Popen, seconds: float, why: str) -> None:
    """Wait until the store at ``db`` holds ``n`` runs while ``proc`` still runs; fail saying ``why``."""
    deadline = time.monotonic() + seconds
    while len(_rows(db)) < n and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, f"the study finished before {why}; make it longer"


def test_compare_killed_with_sigkill_resumes_to_the_same_results(tmp_path):
    spec_path = _small_spec(tmp_path, budget=1500, repeats=6)
    out = tmp_path / "killed"
    db = out / "results.sqlite"
    args = [WORKBENCH, "compare", str(spec_path), "--workers", "2", "--out", str(out)]
    proc = subprocess.Popen(args, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for_rows(db, 3, proc, 240, "it could be killed")
    workers = psutil.Process(proc.pid).children(recursive=True)
    assert workers, "compare --workers 2 runs in worker processes"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    # a worker notices within 0.5 s once it runs; one still starting up (seconds on a loaded
    # machine) first finishes its imports
    _, alive = psutil.wait_procs(workers, timeout=60)
    assert not alive, f"workers outlived their killed driver: {alive}"
    stored = len(_rows(db))
    assert 3 <= stored < 12

    resumed = subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{12 - stored} run now" in resumed.stdout, resumed.stdout
    rows = _rows(db)
    assert len(rows) == 12 and len(set(rows)) == 12  # nothing lost, nothing twice
    assert sorted(rows) == sorted((s, seed) for s in ("ga", "de") for seed in range(6))

    clean = tmp_path / "clean"
    subprocess.run([*args[:-1], str(clean)], cwd=REPO, check=True, capture_output=True, timeout=300)
    with Store(db) as a, Store(clean / "results.sqlite") as b:
        assert sorted(map(_comparable, a.results())) == sorted(map(_comparable, b.results()))
    assert (out / "index.html").exists()


def test_ctrl_c_stops_a_compare_with_one_line_and_keeps_finished_runs(tmp_path):
    spec_path = _small_spec(tmp_path, budget=1500, repeats=10)
    out = tmp_path / "interrupted"
    proc = subprocess.Popen(  # a terminal's Ctrl-C: SIGINT to the whole foreground process group
        [WORKBENCH, "compare", str(spec_path), "--workers", "2", "--out", str(out)], cwd=REPO,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    _wait_for_rows(out / "results.sqlite", 2, proc, 240, "it could be interrupted")
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert "Traceback" not in err
    stored = len(_rows(out / "results.sqlite"))
    assert err.strip().splitlines() == [
        f"interrupted: {stored} of 20 runs stored in {out / 'results.sqlite'}; "
        "run the same command again to finish"]


def _blas_threads(run: study.Run | None = None) -> list[int]:
    """The thread counts of the BLAS libraries loaded in this process."""
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_workers_and_their_driver_use_one_blas_thread_and_serial_runs_the_default(tmp_path):
    runs = study.plan(load_spec(_small_spec(tmp_path)), [load_preset("ga")], [0, 1])
    default = _blas_threads()
    assert default  # NumPy's OpenBLAS at least; how many more depends on what this process loaded
    in_driver = []
    for threads in study.ProcessExecutor(2).map(_blas_threads, runs):
        assert threads and set(threads) == {1}
        in_driver.append(_blas_threads())
    assert all(t == [1] * len(default) for t in in_driver)  # while the workers run
    assert _blas_threads() == default
    assert list(study.SerialExecutor().map(_blas_threads, runs)) == [default, default]


def test_demo_runs_every_study_through_one_executor(tmp_path):
    """``workbench demo``: the runs of all studies share the workers; each study gets its own store
    with exactly its runs, and its own report."""
    import shutil

    folder = tmp_path / "problems"
    folder.mkdir()
    shutil.copy(_small_spec(tmp_path, budget=300, repeats=2), folder / "small_a.toml")
    text = (folder / "small_a.toml").read_text()
    (folder / "small_b.toml").write_text(text.replace('speed = "20 m/s"', 'speed = "10 m/s"'))
    assert (folder / "small_b.toml").read_text() != text
    (folder / "no_study.toml").write_text(text.split("[study]")[0])
    proc = call_cli("demo", "--problems", str(folder), "--workers", "2", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("small_a", "small_b"):
        out = tmp_path / "reports" / name / "comparison"
        with Store(out / "results.sqlite") as store:
            results = store.results()
        assert sorted((r.solver, r.seed) for r in results) == [("de", 0), ("de", 1), ("ga", 0), ("ga", 1)]
        assert {r.spec_sha256 for r in results} == {load_spec(folder / f"{name}.toml").sha256}
        assert (out / "index.html").exists()
    assert not (tmp_path / "reports" / "no_study").exists()


def test_a_worker_whose_driver_is_already_gone_exits():
    """A worker still importing when its driver is killed has a new parent by the time it initialises;
    it must compare with the driver's pid it was given, not adopt the new parent as its driver."""
    code = ("import time; from workbench.study import _worker_init; _worker_init(driver=-1); "
            "time.sleep(30)")  # -1 is never a parent: the driver is 'gone' from the start
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, timeout=60, capture_output=True)
    assert proc.returncode == 1  # os._exit(1) from the watch thread within 0.5 s, not after 30 s
