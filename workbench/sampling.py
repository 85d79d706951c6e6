"""Sampling studies: many points evaluated on a spec in vectorised chunks, spread over the executors,
every point kept in the store, resumable like runs.

A :class:`PointSet` is what to evaluate: a spec whose decision variables are the points' columns,
the points themselves (SI) and the outputs to keep. :func:`sample` cuts it into chunks of
:attr:`PointSet.chunk` points (:class:`Chunk`, one task each), sends the chunks the store does not
hold to an executor (:mod:`workbench.study`: serial, local processes or Dask), where
:func:`evaluate_chunk` evaluates each through ``Problem.evaluate`` in one batch, and stores each
chunk's points in one transaction the moment it is back (:meth:`workbench.store.Store.add_chunk`).
A killed study keeps every chunk stored; running it again evaluates only the rest.

The study kinds are point sets of a spec: the design of experiments (``[doe]``, :func:`doe`) and
global sensitivity (``[sensitivity]``, :func:`sensitivity`, analysed by :func:`indices`)::

    from workbench.sampling import doe, indices, sensitivity
    outcome = doe("damper_tuning", store="doe.sqlite")
    outcome.points["output.accel_wk_rms"]
    indices(spec, sensitivity(spec, store="sa.sqlite"))["accel_wk_rms"].total
"""

from __future__ import annotations

import hashlib
import json
import time
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from workbench.result import ChunkResult
from workbench.spec import Roots, Spec, SpecError, load_spec
from workbench.store import Sampling, Store

Progress = Callable[[int, int], None]
"""``progress(stored, total)``: points stored so far, of all; called at the start and after each chunk."""


@dataclass(frozen=True, eq=False)
class PointSet:
    """Points to evaluate for ``spec``: ``points`` is ``(n, n_var)`` in SI, its columns the decision
    variables, in order, of the spec they are evaluated on (``evaluated``, default ``spec`` itself;
    an uncertainty study evaluates its uncertain parameters as the variables of a spec derived from
    ``spec``); ``outputs`` the model outputs kept per point; ``kind`` and ``settings`` say what made the
    points (shown in the report, kept in the store)."""

    spec: Spec
    kind: str
    settings: Mapping[str, Any]
    points: np.ndarray
    outputs: tuple[str, ...]
    chunk: int = 8192
    evaluated: Spec | None = None

    @property
    def on(self) -> Spec:
        """The spec the points are evaluated on."""
        return self.evaluated or self.spec

    def __post_init__(self) -> None:
        points = np.ascontiguousarray(self.points, dtype=float)
        if points.ndim != 2 or points.shape[1] != len(self.on.variables) or not points.shape[0]:
            raise ValueError(f"points of shape {points.shape} do not match the {len(self.on.variables)} "
                             "decision variables of the spec")
        if not np.isfinite(points).all():
            raise ValueError("the points must be finite")
        points.setflags(write=False)
        object.__setattr__(self, "points", points)

    @cached_property
    def sha256(self) -> str:
        """The points, the outputs kept and the problem: the same study, the same hash (the chunk size
        does not count)."""
        h = hashlib.sha256(json.dumps({"spec": self.spec.sha256, "on": self.on.sha256, "kind": self.kind,
                                       "outputs": list(self.outputs)}).encode())
        h.update(self.points.tobytes())
        return h.hexdigest()

    def chunks(self, size: int) -> list[Chunk]:
        """The chunks of ``size`` points, in order."""
        n = self.points.shape[0]
        return [Chunk(self.on, self.sha256, i, start, self.points[start:start + size], self.outputs)
                for i, start in enumerate(range(0, n, size))]


@dataclass(frozen=True, eq=False)
class Chunk:
    """One task of a sampling study: ``points`` (rows ``start`` … of the study's points) on ``spec``."""

    spec: Spec
    sampling_sha256: str
    index: int
    start: int
    points: np.ndarray
    outputs: tuple[str, ...]

    @property
    def key(self) -> tuple[str, int]:
        return (self.sampling_sha256, self.index)

    @property
    def label(self) -> str:
        """Its Dask task key."""
        return f"chunk-{self.index}-{self.sampling_sha256[:16]}"

    def failed(self, message: str) -> ChunkResult:
        """The ``failed`` ChunkResult when it could not be evaluated (its worker died)."""
        n_var = self.points.shape[1]
        return ChunkResult(self.sampling_sha256, self.index, self.start, "failed", np.zeros((0, n_var)),
                           {}, np.zeros(0), [], message=message)


def evaluate_chunk(chunk: Chunk) -> ChunkResult:
    """Evaluate a chunk's points in one ``Problem.evaluate`` batch (runs in a worker)."""
    started = time.perf_counter()
    evaluation = chunk.spec.build().evaluate(chunk.points)
    return ChunkResult(chunk.sampling_sha256, chunk.index, chunk.start, "ok", np.asarray(chunk.points),
                       {o: evaluation.outputs[o] for o in chunk.outputs}, evaluation.violation(),
                       list(evaluation.reasons), wall_time_s=time.perf_counter() - started)


@dataclass(frozen=True, eq=False)
class Sampled:
    """What a sampling study gave: its record in the store, every stored point (columns as
    :meth:`workbench.store.Store.points` reads them), how many chunks ran now, and the failed chunks'
    messages (a failed chunk's points are missing; running the study again retries it)."""

    sampling: Sampling
    points: dict[str, np.ndarray]
    ran_now: int
    failed: dict[int, str] = field(default_factory=dict)

    @property
    def n_stored(self) -> int:
        return int(self.points["point"].size)


def sample(points: PointSet, store: Store | str | Path, executor: Any = None, *,
           command: str | None = None, progress: Progress | None = None) -> Sampled:
    """Evaluate every chunk of ``points`` that ``store`` does not hold yet and store it; return them all.

    Parameters
    ----------
    points
        What to evaluate.
    store
        A :class:`~workbench.store.Store` or the path of one. A study stored before with other chunk
        sizes keeps its own, so resuming it evaluates exactly the points it is missing.
    executor
        An executor of :mod:`workbench.study` (default serial, in this process).
    command
        The command that asked for the study, kept with it for its report.
    progress
        ``progress(stored, total)`` in points.
    """
    from workbench.report import provenance
    from workbench.study import SerialExecutor

    executor = executor or SerialExecutor()
    own = not isinstance(store, Store)
    opened = Store(store) if own else store
    try:
        spec = points.spec
        recipe = provenance.recipe(spec, [], command or f"workbench.sampling.sample(...)  # {points.kind}")
        record = opened.begin_sampling(Sampling(
            sha256=points.sha256, spec_sha256=spec.sha256, problem=spec.name, kind=points.kind,
            settings=dict(points.settings), n_points=points.points.shape[0], chunk=points.chunk,
            variables=tuple(v.name for v in points.on.variables), outputs=points.outputs, recipe=recipe))
        done = {i for i, status in opened.chunks(record.sha256).items() if status == "ok"}
        chunks = points.chunks(record.chunk)
        todo = [c for c in chunks if c.index not in done]
        stored = sum(c.points.shape[0] for c in chunks if c.index in done)
        if progress is not None:
            progress(stored, record.n_points)
        for result in executor.map(evaluate_chunk, todo):
            opened.add_chunk(result)
            stored += result.n
            if progress is not None:
                progress(stored, record.n_points)
        return Sampled(record, opened.points(record), ran_now=len(todo),
                       failed=opened.chunk_messages(record.sha256))
    finally:
        if own:
            opened.close()


# ------------------------------------------------------------------ the DOE study
def doe_points(spec: Spec, points: int | None = None) -> PointSet:
    """The design of experiments of ``spec``'s ``[doe]`` table as a :class:`PointSet`; ``points``
    replaces its number of points (a sampling design only; a power of two for Sobol').

    Raises
    ------
    SpecError
        The spec has no ``[doe]`` table, or ``points`` does not suit its design.
    """
    design = spec.doe
    if design is None:
        raise SpecError(spec.path, "doe", "no [doe] table; add one, e.g. [doe] design = \"sobol\", "
                                          "points = 1024 (docs/doe.md)")
    if points is not None:
        design = _resized(spec, points)
    settings: dict[str, Any] = {"design": design.design, "points": design.points, "seed": design.seed}
    if design.levels:
        settings["levels"] = dict(zip((v.name for v in spec.variables), design.levels))
    if design.file is not None:
        settings["file"] = design.file
        settings["sha256"] = hashlib.sha256(Path(design.file).read_bytes()).hexdigest()
    return PointSet(spec, "doe", settings, design.table(spec.variables), design.outputs, design.chunk)


def _resized(spec: Spec, points: int) -> Any:
    design = spec.doe
    assert design is not None
    if design.design in ("full_factorial", "file"):
        raise SpecError("--points", str(points), f"the spec's design {design.design!r} sets its own points; "
                                                 "--points resizes a latin_hypercube, sobol or halton design")
    if points < 1 or (design.design == "sobol" and points & (points - 1)):
        raise SpecError("--points", str(points), "a Sobol' design needs a power of two of points"
                        if points >= 1 else "needs at least one point")
    return replace(design, points=points)


def doe(spec: Spec | str | Path, store: Store | str | Path, executor: Any = None, *,
        points: int | None = None, roots: Roots = (), command: str | None = None,
        progress: Progress | None = None) -> Sampled:
    """Run the design of experiments of ``spec``'s ``[doe]`` table into ``store`` (see :func:`sample`).

    ``spec`` is a :class:`~workbench.spec.Spec` or a spec's name or path (looked up in ``roots``
    first), ``points`` replaces the design's number of points.

    Examples
    --------
    >>> from workbench.sampling import doe
    >>> out = doe("damper_tuning", "doe.sqlite", points=256)  # doctest: +SKIP
    >>> out.points["x.damping"].shape, out.points["feasible"].mean()  # doctest: +SKIP
    """
    if not isinstance(spec, Spec):
        spec = load_spec(spec, list(roots))
    return sample(doe_points(spec, points), store, executor, command=command, progress=progress)



# ------------------------------------------------------------------ global sensitivity
def sensitivity_points(spec: Spec) -> PointSet:
    """The design of ``spec``'s ``[sensitivity]`` table (Saltelli's for Sobol' indices, Morris
    trajectories) scaled to the variables' bounds, as a :class:`PointSet`.

    Raises
    ------
    SpecError
        The spec has no ``[sensitivity]`` table.
    """
    from workbench import doe

    table = spec.sensitivity
    if table is None:
        raise SpecError(spec.path, "sensitivity", "no [sensitivity] table; add one, e.g. [sensitivity] "
                                                  "method = \"sobol\", points = 1024 (docs/sensitivity.md)")
    settings: dict[str, Any] = {"method": table.method, "seed": table.seed}
    settings |= ({"points": table.points} if table.method == "sobol"
                 else {"trajectories": table.trajectories, "levels": table.levels})
    unit = table.unit_points(len(spec.variables))
    points = doe.scaled(unit, [v.lower for v in spec.variables], [v.upper for v in spec.variables])
    return PointSet(spec, "sensitivity", settings, points, table.outputs, table.chunk)


def sensitivity(spec: Spec | str | Path, store: Store | str | Path, executor: Any = None, *,
                roots: Roots = (), command: str | None = None, progress: Progress | None = None) -> Sampled:
    """Evaluate the design of ``spec``'s ``[sensitivity]`` table into ``store`` (see :func:`sample`);
    :func:`indices` turns the result into Sobol' indices or Morris effects."""
    if not isinstance(spec, Spec):
        spec = load_spec(spec, list(roots))
    return sample(sensitivity_points(spec), store, executor, command=command, progress=progress)


@dataclass(frozen=True)
class NotAnalysed:
    """Why an output's indices could not be computed (its design has points outside the model's domain,
    or it does not vary)."""

    reason: str


def indices(spec: Spec, sampled: Sampled) -> dict[str, Any]:
    """Per kept output of a sensitivity study, its :class:`~workbench.sensitivity.SobolIndices` or
    :class:`~workbench.sensitivity.MorrisEffects` (in unit-cube units of each variable), or
    :class:`NotAnalysed` saying why not. Every point of the design must be stored."""
    from workbench import sensitivity as gsa

    table = spec.sensitivity
    assert table is not None
    names = [v.name for v in spec.variables]
    if sampled.n_stored != sampled.sampling.n_points:
        missing = sampled.sampling.n_points - sampled.n_stored
        return {o: NotAnalysed(f"{missing:,} of the design's points are not evaluated; run the study "
                               "again to finish it") for o in sampled.sampling.outputs}
    out: dict[str, Any] = {}
    for o in sampled.sampling.outputs:
        y = sampled.points[f"output.{o}"]
        bad = ~np.isfinite(y)
        if bad.any():
            first = int(np.argmax(bad))
            why = sampled.points["reason"][first] or "not finite"
            out[o] = NotAnalysed(f"{int(bad.sum()):,} of {y.size:,} points give no value (outside the "
                                 f"model's domain: {why}); narrow the variables' bounds to where the model "
                                 "is defined")
            continue
        if np.ptp(y) == 0.0:
            out[o] = NotAnalysed("it does not vary over the design")
            continue
        if table.method == "sobol":
            out[o] = gsa.sobol_indices(y, len(names), names, confidence=table.confidence,
                                       resamples=table.resamples, seed=table.seed)
        else:
            out[o] = gsa.morris_effects(table.unit_points(len(names)), y, table.levels, names,
                                        confidence=table.confidence, resamples=table.resamples,
                                        seed=table.seed)
    return out


# ------------------------------------------------------------------ uncertainty propagation
def uncertainty_points(spec: Spec) -> PointSet:
    """The sample of ``spec``'s uncertain parameters (``[uncertain.NAME]``, ``[uncertainty]``) at its
    design (``[uncertainty] at``, else the baselines), as a :class:`PointSet` evaluated on a spec derived
    from ``spec``: the variables fixed at the design and the uncertain parameters made its variables.

    Raises
    ------
    SpecError
        The spec has no ``[uncertain.NAME]`` table.
    """
    from workbench.problems.base import Variable

    u = spec.uncertainty
    if u is None:
        raise SpecError(spec.path, "uncertain", "no [uncertain.NAME] table; give each uncertain parameter a "
                                                "distribution, e.g. [uncertain.cohesion] distribution = "
                                                "\"normal\", mean = \"15 kPa\", sd = \"3 kPa\" "
                                                "(docs/uncertainty.md)")
    missing = [v.name for v in spec.variables if v.name not in u.at]
    if missing:
        raise SpecError(spec.path, f"uncertainty.at.{missing[0]}", "the uncertainty is propagated at one "
                                   "design: give each decision variable a value here or a baseline")
    X = u.table()
    family = spec.build().family
    parameters = {k: v for k, v in spec.parameters.items() if k not in u.joint.names}
    parameters |= u.at
    variables = [Variable(name, float(X[:, j].min()), float(X[:, j].max()), family.parameter(name).unit,
                          m.describe()) for j, (name, m) in enumerate(zip(u.joint.names, u.joint.marginals))]
    evaluated = replace(spec, parameters=parameters, variables=variables, constraints=spec.constraints)
    settings: dict[str, Any] = {"method": u.method, "points": u.points, "seed": u.seed,
                                "replicates": u.replicates,
                                "distributions": {n: m.describe() for n, m in zip(u.joint.names,
                                                                                  u.joint.marginals)},
                                "at": dict(u.at)}
    if u.joint.correlation is not None:
        settings["correlation"] = u.joint.correlation.tolist()
    return PointSet(spec, "uncertainty", settings, X, u.outputs, u.chunk, evaluated=evaluated)


def uncertainty(spec: Spec | str | Path, store: Store | str | Path, executor: Any = None, *,
                roots: Roots = (), command: str | None = None, progress: Progress | None = None) -> Sampled:
    """Evaluate the sample of ``spec``'s uncertain parameters into ``store`` (see :func:`sample`);
    :func:`propagate` turns the result into estimates with intervals."""
    if not isinstance(spec, Spec):
        spec = load_spec(spec, list(roots))
    return sample(uncertainty_points(spec), store, executor, command=command, progress=progress)


@dataclass(frozen=True, eq=False)
class OutputUncertainty:
    """One output's distribution at the design: its mean, standard deviation and quantiles with
    intervals, their convergence over the sample, the sorted values (an empirical CDF) and, when asked
    for, its polynomial chaos expansion (or why it could not be fitted)."""

    output: str
    n: int
    mean: Any  # workbench.uncertainty.Estimate
    sd: Any
    quantiles: dict[float, Any]
    convergence: list[Any]
    sorted_values: np.ndarray
    chaos: Any = None  # workbench.chaos.PolynomialChaos
    chaos_note: str | None = None


@dataclass(frozen=True)
class Violation:
    """The probability (with its interval) that a constraint row is violated at the design."""

    constraint: str
    relation: str
    limit: float
    count: int
    probability: Any  # workbench.uncertainty.Estimate


@dataclass(frozen=True, eq=False)
class Propagation:
    """What the uncertain parameters do to the outputs at the design (:func:`propagate`)."""

    n_points: int
    n_outside: int
    outside_reason: str | None
    outside: Any  # Estimate of P(outside the model's domain)
    outputs: dict[str, OutputUncertainty]
    violations: list[Violation]
    mean_method: dict[str, str]


def _sizes(n: int) -> list[int]:
    """Sample sizes of a convergence plot: powers of two from 16 up, and ``n``."""
    if n < 16:
        return []
    return sorted({*(1 << k for k in range(4, n.bit_length()) if (1 << k) <= n), n})


def propagate(spec: Spec, sampled: Sampled) -> Propagation:
    """Estimates with intervals of each kept output, the probability of violating each constraint and of
    leaving the model's domain, and the polynomial chaos check, from a stored uncertainty study.

    Points outside the model's domain are counted apart and left out of the estimates. An output's mean
    interval (``mean_method``) is randomised QMC's (the spread of the replicates' means,
    :func:`workbench.uncertainty.replicated_mean_estimate`) for a Sobol' or Halton sample where it has
    a value at every point, else the t interval; the other intervals assume independent points (exact
    for ``mc``, conservative for Latin hypercube, approximate for a scrambled sequence)."""
    from workbench import chaos as pce
    from workbench import uncertainty as uq

    u = spec.uncertainty
    assert u is not None
    X = np.column_stack([sampled.points[f"x.{n}"] for n in u.joint.names])
    inside = np.array([r is None for r in sampled.points["reason"]], dtype=bool)
    n, n_in = X.shape[0], int(inside.sum())
    reasons = [r for r in sampled.points["reason"] if r]
    whole = n == sampled.sampling.n_points and u.replicates > 1
    outputs, methods = {}, {}
    for o in sampled.sampling.outputs:
        y = sampled.points[f"output.{o}"]
        ok = inside & np.isfinite(y)
        values = y[ok]
        if values.size < 4:
            continue
        replicated = whole and values.size == n  # every point of every scrambling has a value
        mean = (uq.replicated_mean_estimate(values.reshape(u.replicates, -1), u.confidence) if replicated
                else uq.mean_estimate(values, u.confidence))
        methods[o] = "replicated" if replicated else "t"
        fit, note = None, None
        if u.chaos_order is not None:
            try:
                fit = pce.fit_chaos(u.joint, X[ok], values, u.chaos_order)
            except ValueError as exc:
                note = str(exc)
        outputs[o] = OutputUncertainty(
            o, int(values.size), mean, uq.sd_estimate(values, u.confidence),
            {q: uq.quantile_estimate(values, q, u.confidence) for q in u.quantiles},
            uq.convergence(values, _sizes(values.size), u.quantiles, u.confidence) if _sizes(values.size)
            else [],
            np.sort(values), fit, note)
    violations = []
    problem = spec.build()
    ineq, eq = problem.constraint_rows()
    for c, relation, limit, _ in [*ineq, *eq]:
        y = sampled.points[f"output.{c.name}"][inside]
        tol = 1e-8 * max(abs(limit), 1e-12)
        bad = (y > limit + tol) if relation == "<=" else (y < limit - tol) if relation == ">=" else \
            (np.abs(y - limit) > tol)
        count = int(bad.sum())
        if n_in:
            violations.append(Violation(c.name, relation, limit, count, uq.probability_estimate(count, n_in,
                                                                                                 u.confidence)))
    why = Counter(reasons).most_common(1)
    return Propagation(n, n - n_in, why[0][0] if why else None,
                       uq.probability_estimate(n - n_in, n, u.confidence), outputs, violations, methods)
