"""Comparisons: run plans (problem x solver x seed), the executors that carry them out, and
:func:`compare`, the library's entry point.

``compare(spec, solvers, seeds, store, executor)`` checks the presets against the
problem (:func:`check`), runs what the store is missing and returns a
:class:`Outcome` (every result, how many ran now); the ``workbench compare``
command is this call plus argument parsing, a progress bar and a report::

    from workbench.study import compare
    c = compare("damper_tuning", ["ipopt", "ga"], seeds=range(3), store="runs.sqlite")

``plan`` lists the runs of a study; ``run_study`` sends the ones the store does
not hold yet to an executor and stores each result as it comes back. An
executor is anything with ``map(fn, runs) -> iterator of results`` yielding in
completion order: :class:`SerialExecutor`, :class:`ProcessExecutor` (the
default for comparisons) and, for clusters, :class:`DaskExecutor`.
:func:`open_executor` picks one from the command line's options.

Faults. A run whose worker dies (``kill -9``, out of memory, a crash in native
code) is run again on a fresh worker; one that loses its worker more than
``allowed_failures`` times (3, as Dask's ``allowed-failures``) becomes a
``failed`` Result saying so, stored like any other, and the study goes on.
Faults that stop a study raise, every result stored before them kept:

- :class:`ClusterLost`: the connection to the Dask scheduler is gone;
- :class:`NoWorkers`: no Dask worker joined within ``worker_timeout`` seconds;
- :class:`workbench.store.StoreError`: the store cannot be written (a full
  disk); :class:`workbench.store.NotAStore`: the store file is not one.

Running the same study again finishes what is missing. Worker processes and
Dask tasks use one BLAS thread each, and so does the driver while they run (it
only stores results); a serial study keeps the default.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Hashable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from statistics import median
from typing import Any, Protocol, TypeVar

from threadpoolctl import threadpool_limits

from workbench import __version__
from workbench.result import Result, html_table
from workbench.solvers import ALGORITHMS, SolverPreset, resolve_options, solve
from workbench.solvers.base import check_seed
from workbench.spec import Roots, Spec, SpecError, check_preset, load_preset, load_spec, resolve
from workbench.store import Key, Store

DEFAULT_REPEATS = 30
"""Seeds per solver (0 … 29) when neither the caller nor the spec's ``[study]`` says."""


@dataclass(frozen=True)
class Run:
    """One unit of work: a spec, a preset and a seed."""

    spec: Spec
    preset: SolverPreset
    seed: int

    @property
    def key(self) -> Key:
        return (self.spec.sha256, self.preset.sha256, self.seed)

    @property
    def label(self) -> str:
        """Its Dask task key."""
        spec, preset, seed = self.key
        return f"run-{self.preset.name}-{seed}-{spec[:12]}-{preset[:12]}"

    def failed(self, message: str) -> Result:
        """The ``failed`` Result of this run when it could not be carried out (its worker died)."""
        return Result(problem=self.spec.name, spec_sha256=self.spec.sha256, solver=self.preset.name,
                      preset_sha256=self.preset.sha256, seed=self.seed, status="failed", message=message,
                      workbench_version=__version__)


def check_seeds(seeds: Iterable[int]) -> tuple[int, ...]:
    """The seeds as integers, or a :class:`SpecError` for the first outside 0 … 2^63-1."""
    try:
        return tuple(check_seed(s) for s in seeds)
    except ValueError as exc:
        raise SpecError("seeds", "", str(exc)) from None


def plan(spec: Spec, presets: Iterable[SolverPreset], seeds: Iterable[int]) -> list[Run]:
    """Every preset x every seed, presets outermost; a design (deterministic) runs on the first seed only."""
    seeds = check_seeds(seeds)
    return [Run(spec, p, s) for p in presets
            for s in (seeds[:1] if ALGORITHMS[p.algorithm].kind == "design" else seeds)]


def execute(run: Run) -> Result:
    """Build the problem and solve it (runs in a worker process)."""
    return solve(run.spec.build(), run.preset, run.seed)


class Task(Protocol):
    """What an executor carries out: a :class:`Run`, or a chunk of points
    (:class:`workbench.sampling.Chunk`). Its ``key`` is unique within a study, its ``label`` names it
    as a Dask task, and ``failed(message)`` is the result stored when it cannot be carried out."""

    @property
    def key(self) -> Hashable: ...

    @property
    def label(self) -> str: ...

    def failed(self, message: str) -> Any: ...


T = TypeVar("T", bound=Task)
R = TypeVar("R")


class Executor(Protocol):
    def map(self, fn: Callable[[T], R], tasks: list[T]) -> Iterator[R]: ...


class SerialExecutor:
    """Runs in this process, one after another."""

    def map(self, fn: Callable[[T], R], tasks: list[T]) -> Iterator[R]:
        for task in tasks:
            yield fn(task)


class ProcessExecutor:
    """Runs in ``workers`` local processes (spawned, so no state leaks from the driver).

    Each worker is a pool of its own, given one run at a time, so a worker that
    dies takes only its own run with it: that run goes to a fresh worker, up
    to ``allowed_failures`` times, and then becomes a ``failed`` Result.
    """

    def __init__(self, workers: int, allowed_failures: int = 3):
        self.workers = max(1, int(workers))
        self.allowed_failures = allowed_failures

    def map(self, fn: Callable[[T], R], tasks: list[T]) -> Iterator[R]:
        todo = deque(tasks)
        idle = [_worker() for _ in range(min(self.workers, len(todo)))]
        busy: dict[Future[R], tuple[ProcessPoolExecutor, T]] = {}
        deaths: Counter[Hashable] = Counter()
        try:
            with threadpool_limits(1):  # the driver only stores results meanwhile
                while todo or busy:
                    while todo and idle:
                        pool, run = idle.pop(), todo.popleft()
                        try:
                            with _sigint_held():  # a worker process is spawned at its first run
                                busy[pool.submit(fn, run)] = (pool, run)
                        except BrokenProcessPool:  # its process died between two runs
                            pool.shutdown()
                            idle.append(_worker())
                            todo.appendleft(run)
                    done, _ = wait(busy, return_when=FIRST_COMPLETED)
                    for fut in done:
                        pool, run = busy.pop(fut)
                        try:
                            result = fut.result()
                        except BrokenProcessPool:  # its process died running it
                            pool.shutdown()
                            idle.append(_worker())
                            deaths[run.key] += 1
                            if deaths[run.key] <= self.allowed_failures:
                                todo.appendleft(run)
                                continue
                            result = run.failed(f"BrokenProcessPool: the worker process running it died "
                                                f"{deaths[run.key]} times (killed, out of memory, or a "
                                                f"crash in native code)")
                        else:
                            idle.append(pool)
                        yield result
        finally:  # done, Ctrl-C or an error: let the runs in flight end, start no more
            for pool in [*idle, *(pool for pool, _ in busy.values())]:
                pool.shutdown()


def _worker() -> ProcessPoolExecutor:
    """One spawned worker process."""
    return ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_init,
                               initargs=(os.getpid(),))


@contextmanager
def _sigint_held() -> Iterator[None]:
    """Hold SIGINT back while a worker process may be spawned; deliver it afterwards.

    A terminal's Ctrl-C reaches the whole process group, and a worker still importing
    (before :func:`_worker_init` ignores SIGINT) would die with a traceback. Blocked here,
    the signal stays blocked in the spawned worker (the mask is inherited), while the
    driver receives a Ctrl-C that came meanwhile as soon as the mask is restored: none is lost."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _worker_init(driver: int) -> None:
    """One BLAS thread; leave Ctrl-C to the driver, and exit when the driver (process ``driver``) is gone
    (``kill -9``).

    The driver stops the study on Ctrl-C and says how to resume it. A worker
    whose driver was killed would otherwise wait on its task queue for ever. The
    driver's pid comes from the driver: a worker still importing when the driver
    was killed would read its new parent (the reaper) as the driver and never leave.
    """
    threadpool_limits(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == driver:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="driver-watch", daemon=True).start()


class ClusterLost(RuntimeError):
    """The connection to the Dask scheduler was lost while a study ran."""


class NoWorkers(RuntimeError):
    """No Dask worker joined the scheduler within the executor's ``worker_timeout``."""


class DaskExecutor:
    """Runs on a Dask cluster: the workers of the scheduler at ``address``.

    Each run is one task, keyed by its (spec, preset, seed), so the scheduler
    holds at most one result per run. A task whose worker dies (crash,
    ``kill -9``, lost connection) is rescheduled by Dask on another worker;
    after ``distributed.scheduler.allowed-failures`` such deaths (3 by
    default) Dask gives up on it with ``KilledWorker``, and ``map`` yields it
    as a ``failed`` Result. A finished task is released as soon as its result
    is back, so a worker lost later does not make Dask compute it again. Only
    the results travel back; the caller stores them. Tasks whose workers are
    all gone wait, as Dask's do, for new workers to join.

    Parameters
    ----------
    address
        The scheduler, ``tcp://HOST:PORT`` (what ``dask scheduler`` prints).
    timeout
        Seconds to wait for the scheduler before giving up.
    worker_timeout
        Seconds ``map`` waits for a first worker to join before giving up.

    Raises
    ------
    SpecError
        The address is malformed or no scheduler answers within ``timeout``.
    NoWorkers
        From ``map``: no worker joined within ``worker_timeout``.
    ClusterLost
        From ``map``: the connection to the scheduler was lost.
    """

    def __init__(self, address: str, timeout: float = 5.0, worker_timeout: float = 30.0):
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
        self.address, self.worker_timeout = address, worker_timeout
        _quiet_closed_comms()

    def map(self, fn: Callable[[T], R], tasks: list[T]) -> Iterator[R]:
        from distributed import KilledWorker
        from distributed import as_completed as completed

        if not tasks:
            return
        try:
            self.client.wait_for_workers(1, timeout=self.worker_timeout)
        except TimeoutError:
            raise NoWorkers(f"no Dask worker joined the scheduler at {self.address} within "
                            f"{self.worker_timeout:g} s; start one with `dask worker {self.address}`"
                            ) from None
        futures = [self.client.submit(_one_blas_thread, fn, task, key=task.label) for task in tasks]
        pending = {fut.key: (fut, task) for fut, task in zip(futures, tasks, strict=True)}
        done = completed(futures, loop=self.client.loop, with_results=True, raise_errors=False)
        del futures  # only ``pending`` and ``done`` hold a task until its result is back
        try:
            with threadpool_limits(1):  # the driver only stores results meanwhile
                for fut, result in done:  # each task once, from whichever worker finished it
                    if fut.cancelled():  # the client lost the scheduler and cancelled everything
                        break
                    _, task = pending.pop(fut.key)
                    if fut.status == "error":
                        _, exc, tb = result
                        if not isinstance(exc, KilledWorker):
                            raise exc.with_traceback(tb)
                        result = task.failed(f"KilledWorker: {exc}")
                    fut.release()  # its result is here: a worker lost later must not recompute it
                    yield result
                if pending:  # cancelled: yielded as such, or dropped from ``done`` without a word
                    raise ClusterLost(f"lost the connection to the Dask scheduler at {self.address}")
        finally:  # Ctrl-C or an error: drop what has not finished
            if self.client.status == "running":
                self.client.cancel([fut for fut, _ in pending.values()])

    def close(self) -> None:
        """Close the client; after a lost scheduler, without its log of the reconnection given up."""
        log = logging.getLogger("distributed.client")
        level = log.level
        if self.client.status != "running":
            log.setLevel(logging.CRITICAL)
        try:
            self.client.close()
        finally:
            log.setLevel(level)


class _ClosedComm(logging.Filter):
    """Drops tornado's log of a client callback that failed because the scheduler's connection closed:
    the executor reports a lost scheduler itself (:class:`ClusterLost`), in one line."""

    def filter(self, record: logging.LogRecord) -> bool:
        from distributed.comm.core import CommClosedError

        exc = record.exc_info[1] if record.exc_info else None
        return not isinstance(exc, (CommClosedError, ConnectionError))


def _quiet_closed_comms() -> None:
    log = logging.getLogger("tornado.application")
    if not any(isinstance(f, _ClosedComm) for f in log.filters):
        log.addFilter(_ClosedComm())


def _one_blas_thread(fn: Callable[[T], R], task: T) -> R:
    """``fn(task)`` with one BLAS thread in this (Dask worker) process."""
    threadpool_limits(1)
    return fn(task)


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


def run_study(runs: list[Run], store: Store | Mapping[str, Store], executor: Executor,
              on_result: Callable[[Result], None] | None = None) -> int:
    """Run what the store is missing of ``runs``, storing each result as it finishes.

    ``store`` is one store, or a store per spec (keyed by spec hash) when the
    runs of several studies share one executor (``workbench demo``), so its
    workers never wait between studies. Returns the number of runs carried out now.
    """
    stores = store if isinstance(store, Mapping) else {r.spec.sha256: store for r in runs}
    done = {sha: s.keys(sha) for sha, s in stores.items()}
    todo = [r for r in runs if r.key not in done[r.spec.sha256]]
    for result in executor.map(execute, todo):
        stores[result.spec_sha256].add(result)
        if on_result is not None:
            on_result(result)
    return len(todo)


# ------------------------------------------------------------------ comparisons
PresetLike = SolverPreset | str | Path
"""A preset object, or a preset's bare name (``"ga"``) or path (``"my/ga.toml"``)."""
StoreLike = Store | str | Path
"""An open :class:`~workbench.store.Store`, or the path of its SQLite file (opened and closed here)."""


def check(spec: Spec, presets: Iterable[PresetLike], roots: Roots = ()) -> list[SolverPreset]:
    """The presets of a comparison on ``spec``, ready to run, or why one cannot run.

    A name or path is loaded (a bare name from ``roots``' ``solvers/``, then the
    installation's; see :func:`workbench.spec.resolve`) and given the spec's
    ``[study]`` budget, as on the command line; a preset object is used as it is.

    Raises
    ------
    SpecError
        One line: a preset that does not load or does not accept the budget, a
        single-objective solver on a spec with several objectives, or a preset
        its algorithm's precheck refuses on this problem (an infeasible γ range).
    """
    roots = list(roots)
    budget = spec.study.budget if spec.study else None
    problem = None
    checked = []
    for given in presets:
        if isinstance(given, SolverPreset):
            preset, source = given, given.name
            check_preset(preset, source, "options")
        else:
            source = str(resolve(given, "solvers", roots))
            preset = load_preset(given, roots).with_budget(budget)
            check_preset(preset, spec.path, "study.budget")
        record = ALGORITHMS[preset.algorithm]
        if len(spec.objectives) > 1 and not record.multi_objective:
            raise SpecError(spec.path, "study.solvers", f"solver {preset.name!r} ({preset.algorithm}) is "
                            f"single-objective; this spec has {len(spec.objectives)} objectives")
        if record.precheck is not None:
            problem = problem or spec.build()
            try:
                record.precheck(problem, resolve_options(preset))
            except ValueError as exc:
                raise SpecError(source, "options", str(exc)) from None
        checked.append(preset)
    return checked


@dataclass(frozen=True)
class Comparison:
    """One study of a comparison: a spec, its presets (checked by :func:`check`) and its seeds."""

    spec: Spec
    presets: tuple[SolverPreset, ...]
    seeds: tuple[int, ...]

    def __post_init__(self) -> None:  # refuse a bad seed before any store is opened
        object.__setattr__(self, "presets", tuple(self.presets))
        object.__setattr__(self, "seeds", check_seeds(self.seeds))

    def plan(self) -> list[Run]:
        """The runs: every preset x every seed (a design on the first seed only)."""
        return plan(self.spec, self.presets, self.seeds)


@dataclass(frozen=True)
class Outcome:
    """What a comparison gave: the store's results for its presets x seeds, and where they came from.

    Attributes
    ----------
    comparison
        The study that was run.
    results
        Every stored result of its presets on its seeds (the ones run now and the
        ones found in the store).
    ran_now
        How many runs were carried out by this call.
    found
        How many of its runs the store held already when the call began.
    store
        The path of the store's SQLite file.
    """

    comparison: Comparison
    results: list[Result]
    ran_now: int
    found: int
    store: Path

    @property
    def failed(self) -> int:
        """How many of the results are ``failed`` runs."""
        return sum(r.status == "failed" for r in self.results)

    def _repr_html_(self) -> str:
        """The comparison as a compact HTML table in Jupyter: per solver, its runs by status, the best
        value of each objective its successful runs reached (over their fronts, for several
        objectives), and the median evaluations and wall time."""
        c = self.comparison
        rows = []
        for preset in c.presets:
            runs = [r for r in self.results if r.preset_sha256 == preset.sha256]
            ok = [r for r in runs if r.ok]
            best = []
            for o in c.spec.objectives:
                values = [v for r in ok for v in ([p["objectives"][o.name] for p in r.pareto] if r.pareto
                                                  else [r.objectives.get(o.name)]) if v is not None]
                best.append((min if o.sense == "min" else max)(values) if values else None)
            statuses = ", ".join(f"{s} {n}" for s, n in Counter(r.status for r in runs).most_common())
            rows.append((preset.name, len(runs), statuses, *best,
                         median([r.n_evaluations for r in runs]) if runs else None,
                         median([r.wall_time_s for r in runs]) if runs else None))
        header = ("solver", "runs", "status", *(f"best {o.name} ({o.sense})" for o in c.spec.objectives),
                  "median evaluations", "median wall time (s)")
        caption = (f"{c.spec.name}: {len(self.results)} runs ({self.failed} failed), {self.ran_now} run now; "
                   f"store {self.store}")
        return html_table(caption, header, rows)


Progress = Callable[[int, int], None]
"""``progress(stored, total)``: the plan's runs in the store so far, of all; called at the start
and after each stored result."""


def compare(spec: Spec | str | Path, solvers: Iterable[PresetLike] | None, seeds: Iterable[int] | None,
            store: StoreLike, executor: Executor | None = None, *, roots: Roots = (),
            progress: Progress | None = None, command: str | None = None) -> Outcome:
    """Run every solver x every seed on ``spec`` that ``store`` does not hold yet; return them all.

    Parameters
    ----------
    spec
        A :class:`~workbench.spec.Spec`, or a spec's bare name or path.
    solvers
        Presets, or their names or paths (see :func:`check`); None: the spec's ``[study]`` solvers.
    seeds
        The seeds, each 0 … 2^63-1; None: the spec's ``[study]`` seeds, else 0 … 29.
    store
        A :class:`~workbench.store.Store` or the path of one; results are stored as they finish,
        so calling again with the same arguments finishes what is missing.
    executor
        Where the runs go (:class:`SerialExecutor`, :class:`ProcessExecutor`,
        :class:`DaskExecutor`); default serial, in this process.
    roots
        Folders searched for bare spec and preset names before the installation's catalogue.
    progress
        Called as ``progress(stored, total)`` at the start and after each stored result.
    command
        The command line that asked for the study, kept in the store's provenance (its report's
        reproduction block); None: this call, as :func:`workbench.report.provenance.python_call`.

    Raises
    ------
    SpecError
        A spec, preset or seed that cannot run (one line, as the command line prints it);
        :class:`~workbench.store.NotAStore` for a store file that is not one.
    workbench.store.StoreError, ClusterLost, NoWorkers
        A fault that stops the study; every result stored before it is kept.

    Examples
    --------
    >>> from workbench.study import compare
    >>> c = compare("damper_tuning", ["ipopt", "ga"], seeds=range(3), store="runs.sqlite")  # doctest: +SKIP
    >>> c.ran_now, c.failed, [r.objectives for r in c.results]  # doctest: +SKIP
    """
    roots = list(roots)
    if not isinstance(spec, Spec):
        spec = load_spec(spec, roots)
    if solvers is None:
        if spec.study is None:
            raise SpecError(spec.path, "study.solvers", "no [study] table; name the solvers to compare")
        solvers = spec.study.solvers
    if seeds is None:
        seeds = spec.study.seeds if spec.study else range(DEFAULT_REPEATS)
    comparison = Comparison(spec, tuple(check(spec, solvers, roots)), check_seeds(seeds))
    return compare_all([comparison], [store], executor, progress=progress, command=command)[0]


def compare_all(studies: Sequence[Comparison], stores: Sequence[StoreLike], executor: Executor | None = None,
                *, progress: Progress | None = None, command: str | None = None) -> list[Outcome]:
    """Run several studies through one executor (its workers never wait between studies), each into
    its own store (``stores[i]`` for ``studies[i]``); one :class:`Outcome` per study.

    Before anything runs, each store records its study's :class:`~workbench.store.Recipe` (spec and
    preset texts, ``command``, versions; see :func:`compare`).

    Raises what :func:`compare` raises.
    """
    from workbench.report import provenance  # the report package draws; workers need none of it

    executor = executor or SerialExecutor()
    plans = [c.plan() for c in studies]
    runs = [r for runs_of in plans for r in runs_of]
    with ExitStack() as stack:
        opened = [s if isinstance(s, Store) else stack.enter_context(Store(s)) for s in stores]
        by_spec = {c.spec.sha256: s for c, s in zip(studies, opened, strict=True)}
        for c, s in zip(studies, opened, strict=True):
            s.record(provenance.recipe(c.spec, c.presets, command or provenance.python_call(
                c.spec, c.presets, c.seeds, s.path)))
        todo = [missing(runs_of, by_spec[c.spec.sha256]) for runs_of, c in zip(plans, studies)]
        now = {r.key for runs_of in todo for r in runs_of}
        stored = len(runs) - sum(map(len, todo))

        def advance(_: Result) -> None:
            nonlocal stored
            stored += 1
            if progress is not None:
                progress(stored, len(runs))

        if progress is not None:
            progress(stored, len(runs))
        run_study(runs, by_spec, executor, on_result=advance)
        outcomes = []
        for c, runs_of, left in zip(studies, plans, todo):
            store = by_spec[c.spec.sha256]
            wanted = set(c.seeds)
            results = [r for r in store.results(c.spec.sha256, [p.sha256 for p in c.presets])
                       if r.seed in wanted]
            outcomes.append(Outcome(c, results, ran_now=sum(r.key in now for r in runs_of),
                                    found=len(runs_of) - len(left), store=Path(store.path)))
    return outcomes
