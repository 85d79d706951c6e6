"""Run plans (problem x solver x seed) and the executors that carry them out.

``plan`` lists the runs of a study; ``run_study`` sends the ones the store does
not hold yet to an executor and stores each result as it comes back. An
executor is anything with ``map(fn, runs) -> iterator of results`` yielding in
completion order: :class:`SerialExecutor`, :class:`ProcessExecutor` (the
default for comparisons) and, for clusters, :class:`DaskExecutor`.
:func:`open_executor` picks one from the command line's options.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Protocol

from workbench.result import Result
from workbench.solvers import SolverPreset, solve
from workbench.solvers.base import DESIGNS
from workbench.spec import Spec, SpecError
from workbench.store import Key, Store


@dataclass(frozen=True)
class Run:
    """One unit of work: a spec, a preset and a seed."""

    spec: Spec
    preset: SolverPreset
    seed: int

    @property
    def key(self) -> Key:
        return (self.spec.sha256, self.preset.sha256, self.seed)


def plan(spec: Spec, presets: Iterable[SolverPreset], seeds: Iterable[int]) -> list[Run]:
    """Every preset x every seed, presets outermost; a design (deterministic) runs on the first seed only."""
    seeds = list(seeds)
    return [Run(spec, p, s) for p in presets for s in (seeds[:1] if p.algorithm in DESIGNS else seeds)]


def execute(run: Run) -> Result:
    """Build the problem and solve it (runs in a worker process)."""
    return solve(run.spec.build(), run.preset, run.seed)


class Executor(Protocol):
    def map(self, fn: Callable[[Run], Result], runs: list[Run]) -> Iterator[Result]: ...


class SerialExecutor:
    """Runs in this process, one after another."""

    def map(self, fn: Callable[[Run], Result], runs: list[Run]) -> Iterator[Result]:
        for run in runs:
            yield fn(run)


class ProcessExecutor:
    """Runs in ``workers`` local processes (spawned, so no state leaks between runs)."""

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))

    def map(self, fn: Callable[[Run], Result], runs: list[Run]) -> Iterator[Result]:
        if not runs:
            return
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_worker_init) as pool:
            futures = [pool.submit(fn, run) for run in runs]
            try:
                for fut in as_completed(futures):
                    yield fut.result()
            finally:  # Ctrl-C or an error: drop what has not started
                for fut in futures:
                    fut.cancel()


def _worker_init() -> None:
    """Leave Ctrl-C to the driver, and exit when the driver is gone (``kill -9``).

    The driver stops the study on Ctrl-C and says how to resume it. A worker
    whose driver was killed would otherwise wait on its task queue for ever.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    driver = os.getppid()

    def watch() -> None:
        while os.getppid() == driver:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="driver-watch", daemon=True).start()


class DaskExecutor:
    """Runs on a Dask cluster: the workers of the scheduler at ``address``.

    Each run is one task, keyed by its (spec, preset, seed), so the scheduler
    holds at most one result per run. A task whose worker dies (crash,
    ``kill -9``, lost connection) is rescheduled by Dask on another worker;
    after ``distributed.scheduler.allowed-failures`` such deaths (3 by
    default) it fails with ``KilledWorker``, which ``map`` raises like any
    failed run. A finished task is released as soon as its result is back, so
    a worker lost later does not make Dask compute it again. Only the results
    travel back; the caller stores them.

    Parameters
    ----------
    address
        The scheduler, ``tcp://HOST:PORT`` (what ``dask scheduler`` prints).
    timeout
        Seconds to wait for the scheduler before giving up.

    Raises
    ------
    SpecError
        The address is malformed or no scheduler answers within ``timeout``.
    """

    def __init__(self, address: str, timeout: float = 5.0):
        from distributed import Client
        from distributed.comm.addressing import parse_address, parse_host_port

        hint = "start one with `dask scheduler` and pass the tcp://HOST:PORT it prints"
        try:  # a malformed address would leave a half-made client hanging on exit
            protocol, location = parse_address(address)
            host, _ = parse_host_port(location)
        except ValueError as exc:
            raise SpecError("--scheduler", address, f"not a scheduler address ({exc}); {hint}") from None
        if protocol != "tcp" or not host:
            raise SpecError("--scheduler", address, f"expected tcp://HOST:PORT; {hint}")
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except OSError as exc:
            raise SpecError("--scheduler", address, f"no Dask scheduler answered ({exc}); {hint}") from None

    def map(self, fn: Callable[[Run], Result], runs: list[Run]) -> Iterator[Result]:
        from distributed import as_completed as completed

        if not runs:
            return
        futures = [self.client.submit(fn, run, key=_task_key(run)) for run in runs]
        pending = {fut.key: fut for fut in futures}
        done = completed(futures, loop=self.client.loop, with_results=True)
        del futures  # only ``pending`` and ``done`` hold a task until its result is back
        try:
            for fut, result in done:  # each task once, from whichever worker finished it
                del pending[fut.key]
                fut.release()  # its result is here: a worker lost later must not recompute it
                yield result
        finally:  # Ctrl-C or an error: drop what has not finished
            self.client.cancel(list(pending.values()))

    def close(self) -> None:
        self.client.close()


def _task_key(run: Run) -> str:
    spec, preset, seed = run.key
    return f"run-{run.preset.name}-{seed}-{spec[:12]}-{preset[:12]}"


@contextmanager
def open_executor(workers: int = 1, scheduler: str | None = None) -> Iterator[Executor]:
    """The executor for ``workers`` local processes, or for the Dask ``scheduler`` if given.

    One worker runs serially in this process; a Dask client is closed on exit.
    """
    if scheduler is None:
        yield ProcessExecutor(workers) if workers > 1 else SerialExecutor()
        return
    dask = DaskExecutor(scheduler)
    try:
        yield dask
    finally:
        dask.close()


def missing(runs: list[Run], store: Store) -> list[Run]:
    """The runs of a plan whose results the store does not hold."""
    done = store.keys()
    return [r for r in runs if r.key not in done]


def run_study(runs: list[Run], store: Store, executor: Executor,
              on_result: Callable[[Result], None] | None = None) -> int:
    """Run what ``store`` is missing of ``runs``, storing each result as it finishes.

    Returns the number of runs carried out now.
    """
    todo = missing(runs, store)
    for result in executor.map(execute, todo):
        store.add(result)
        if on_result is not None:
            on_result(result)
    return len(todo)
