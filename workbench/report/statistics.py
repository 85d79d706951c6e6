"""Comparison statistics over many runs (every solver × seeds) of one problem.

Single objective
    A run is *feasible* when it produced a feasible point (:attr:`Result.ok`)
    with a finite objective. The *best known* value is the best feasible
    objective over all runs. A run *succeeds* when it is feasible and within
    ``rtol`` (relative) of the best known value. Its *evaluations to target* is
    the first evaluation count in its history at which the best-so-far value is
    within ``rtol`` of the best known value; the *ECDF* of a solver is the
    fraction of its runs that reached the target by each evaluation count.
    Each solver's final values are tested against those of the *reference*
    solver (two-sided Wilcoxon rank-sum, :func:`rank_sum_p`) as relative gaps
    to the best known value with gaps within ``rtol`` set to 0, so that no
    difference inside the success tolerance is tested or picks the reference
    (:func:`tolerance_gaps`); the reference has the best median gap, ties
    within ``rtol`` going to the higher success rate, then the fewer
    evaluations to target. Samples too small for any outcome to reach
    ``p <= ALPHA`` (3 against 3: at best 0.1) get no test
    (:func:`smallest_p`). The
    *location* of the optimum is the spread of each solver's final ``x``; the
    *certificate* of the best known value is the KKT residual of the best
    gradient run and its gap to the best metaheuristic run.

Several objectives
    Each feasible run's Pareto front is turned to minimisation (``sign * F``)
    and normalised with the ideal and nadir points of all fronts together;
    the hypervolume is measured in that space against one reference point,
    1.1 in every coordinate (10 % beyond the worst value of all fronts). The
    *hypervolume gap* of a run is ``(HV_ref - HV_run) / HV_ref`` where
    ``HV_ref`` is the hypervolume of the *exact* front found by the reference
    solver (the gradient ε-constraint sweep, ``"ipopt"`` by default). With two
    objectives the exact front is the continuous curve through the sweep's
    points (monotone cubic interpolation, :func:`continuous_hypervolume`), so
    any finite set of points, the sweep's own included, has a gap >= 0; with
    more objectives it is the sweep's points themselves. The *distance* of a
    run's front to the reference front is measured in the same normalised
    space: the inverted generational distance ``IGD`` (the mean distance from
    each reference point to the nearest point of the run's front: how well the
    run covers the exact front) and the generational distance ``GD`` (the mean
    distance from each of the run's points to the nearest reference point: how
    close the run lies to it), :func:`inverted_generational_distance`.

``docs/reports.md`` defines every statistic in the same words.

Examples
--------
>>> import numpy as np
>>> hypervolume(np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0]]), np.array([4.0, 4.0]))
6.0
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from pymoo.indicators.hv import HV

from workbench.result import STATUSES, Result

if TYPE_CHECKING:
    from workbench.problems.base import Problem

RTOL = 1e-4  # relative distance to the best known value that counts as success
REFERENCE_SOLVER = "ipopt"  # the gradient ε-constraint sweep whose front is the HV reference
REFERENCE_MARGIN = 1.1  # HV reference point, in ideal/nadir-normalised coordinates
ALPHA = 0.05  # a rank-sum test is run only when some outcome of its sample sizes reaches this p
TARGET_RTOLS = tuple(10.0 ** (-k / 5) for k in range(21))
"""COCO's multi-target runtime ECDF targets (Hansen et al. 2021, *COCO: a platform for comparing continuous
optimizers in a black-box setting*, Optim. Methods Softw. 36, sec. 5.2: 51 targets, five per decade), here as
relative gaps to the best known value, five per decade from 1 down to the success tolerance :data:`RTOL`."""


# ------------------------------------------------------------ single objective
def objective_value(problem: Problem, result: Result) -> float | None:
    """The run's (first) objective value if the run is feasible, else None."""
    if not result.ok or not problem.objectives:
        return None
    value = result.objectives.get(problem.objectives[0].name)
    if value is None or not np.isfinite(value):
        return None
    return float(value)


def best_known(problem: Problem, results: Sequence[Result]) -> float | None:
    """Best feasible (first) objective over all runs, respecting the sense."""
    values = [v for r in results if (v := objective_value(problem, r)) is not None]
    if not values:
        return None
    return min(values) if problem.objectives[0].sense == "min" else max(values)


def within(value: float, target: float, rtol: float = RTOL) -> bool:
    """``|value - target| <= rtol * |target|`` (``<= rtol`` when the target is 0)."""
    scale = abs(target) if target != 0 else 1.0
    return abs(value - target) <= rtol * scale


def best_so_far(history: Sequence[Sequence[float | None]], sense: str) -> np.ndarray:
    """A history as ``(k, 2)`` rows of evaluations and best-so-far value.

    Rows with a missing or non-finite entry are dropped, the rest sorted by
    evaluations; the value becomes the running minimum (``sense="min"``) or
    maximum.
    """
    h = np.array(history, dtype=float).reshape(-1, 2)
    h = h[np.isfinite(h).all(axis=1)]
    h = h[np.argsort(h[:, 0], kind="stable")]
    h[:, 1] = (np.minimum if sense == "min" else np.maximum).accumulate(h[:, 1])
    return h


def evaluations_to_target(result: Result, target: float, sense: str,
                          rtol: float = RTOL) -> float | None:
    """First evaluation count at which the best-so-far value is within ``rtol`` of ``target``.

    The best-so-far value is that of :func:`best_so_far`; None when the
    history never gets there.
    """
    hits = [e for e, b in best_so_far(result.history, sense) if within(b, target, rtol)]
    return float(hits[0]) if hits else None


def ecdf(evaluations: Sequence[float | None]) -> list[tuple[float, float]]:
    """Empirical cumulative distribution of evaluations to target (COCO's runtime ECDF).

    Parameters
    ----------
    evaluations
        Evaluations to target of every run of one solver; None for a run
        that never reached it (it counts in the denominator only).

    Returns
    -------
    list of (float, float)
        ``(n, fraction)`` at each distinct evaluation count ``n`` reached:
        the fraction of all runs with evaluations to target ``<= n``. Empty
        when no run reached the target.
    """
    reached = np.sort([e for e in evaluations if e is not None])
    return [(float(n), float(np.searchsorted(reached, n, side="right") / len(evaluations)))
            for n in np.unique(reached)]


def multi_target_ecdf(results: Sequence[Result], target: float, sense: str,
                      rtols: Sequence[float] = TARGET_RTOLS) -> list[tuple[float, float]]:
    """COCO's runtime ECDF over several targets: the fraction of (run, target) pairs reached by each
    evaluation count.

    Parameters
    ----------
    results
        Every run of one solver; a run without a history reaches no target (it counts in the
        denominator only).
    target
        The best known value.
    sense
        ``"min"`` or ``"max"``.
    rtols
        The targets, as relative gaps to ``target`` (:func:`within`).

    Returns
    -------
    list of (float, float)
        ``(n, fraction)`` at each evaluation count at which some pair is first reached; empty when no
        run reached any target.
    """
    firsts = []
    for r in results:
        h = best_so_far(r.history, sense)
        for rtol in rtols:
            hits = [e for e, b in h if within(b, target, rtol)]
            firsts.append(hits[0] if hits else None)
    return ecdf(firsts)


def rank_sum_p(values: Sequence[float], reference: Sequence[float]) -> float | None:
    """Two-sided Wilcoxon rank-sum (Mann–Whitney U) p-value of two samples.

    ``scipy.stats.mannwhitneyu`` rather than ``ranksums``: it corrects for
    ties (common when solvers converge to the same optimum) and is exact
    for small samples without ties, where ``ranksums``' normal
    approximation overstates the evidence (3 vs 3 separated values: exact
    0.1, normal 0.0495). None when either sample is empty.
    """
    from scipy.stats import mannwhitneyu

    if not len(values) or not len(reference):
        return None
    return float(mannwhitneyu(values, reference, alternative="two-sided").pvalue)


def smallest_p(n1: int, n2: int) -> float:
    """The smallest two-sided rank-sum p-value samples of ``n1`` and ``n2`` can give.

    Complete separation without ties, exact: ``2 / C(n1 + n2, n1)`` (capped at
    1); 3 against 3 give at best 0.1, 4 against 4 0.029 (Mann & Whitney 1947,
    "On a test of whether one of two random variables is stochastically larger
    than the other").

    Examples
    --------
    >>> smallest_p(3, 3), round(smallest_p(4, 4), 4)
    (0.1, 0.0286)
    """
    from math import comb

    return min(1.0, 2.0 / comb(n1 + n2, n1))


def tolerance_gaps(values: Sequence[float], target: float, sign: float,
                   rtol: float = RTOL) -> list[float]:
    """Relative gaps ``sign (value - target) / |target|`` (``/ 1`` for a zero target), those ``<= rtol``
    set to 0: values inside the success tolerance of the best known value count as equal."""
    scale = abs(target) if target != 0 else 1.0
    gaps = [sign * (v - target) / scale for v in values]
    return [0.0 if g <= rtol else g for g in gaps]


def gap_history(history: Sequence[Sequence[float]], target: float,
                floor: float = RTOL / 100) -> list[list[float]]:
    """A history as relative gaps ``|value - target| / |target|`` (``/ 1`` for a zero target).

    Gaps below ``floor`` are raised to it so that they stay visible on a log axis.
    """
    scale = abs(target) if target != 0 else 1.0
    return [[e, max(abs(v - target) / scale, floor)] for e, v in history]


# ---------------------------------------------------------- several objectives
def front(problem: Problem, result: Result) -> np.ndarray:
    """The run's Pareto front as ``(m, n_obj)`` raw objective values (finite rows only).

    Empty (``(0, n_obj)``) for a run without a feasible front.
    """
    names = [o.name for o in problem.objectives]
    if not result.ok:
        return np.zeros((0, len(names)))
    F = np.array([[p["objectives"][n] for n in names] for p in result.pareto],
                 dtype=float).reshape(-1, len(names))
    return F[np.isfinite(F).all(axis=1)]


def hypervolume(points: np.ndarray, reference: np.ndarray) -> float:
    """Exact hypervolume dominated by ``points`` (minimisation) up to ``reference``.

    Points that do not strictly dominate the reference contribute nothing.
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    reference = np.asarray(reference, dtype=float)
    inside = points[(points < reference).all(axis=1)] if points.size else points
    if not len(inside):
        return 0.0
    return float(HV(ref_point=reference)(inside))


def continuous_hypervolume(points: np.ndarray, reference: np.ndarray) -> float:
    """Hypervolume under the continuous 2-D front through ``points`` (minimisation).

    The front is the monotone cubic (PCHIP) curve through the non-dominated
    points sorted by the first objective; the area between it and the reference
    is integrated exactly. It is the limit of :func:`hypervolume` as the points
    fill the curve, so it bounds the hypervolume of any set on the curve.
    """
    from scipy.interpolate import PchipInterpolator

    P = np.atleast_2d(np.asarray(points, dtype=float))
    P = P[(P < reference).all(axis=1)]
    P = P[np.argsort(P[:, 0], kind="stable")]
    P = P[np.r_[True, np.diff(P[:, 0]) > 0]]  # one point per first-objective value
    P = P[np.r_[True, np.diff(np.minimum.accumulate(P[:, 1])) < 0]]  # strictly improving
    if len(P) < 2:
        return hypervolume(P, reference)
    curve = PchipInterpolator(P[:, 0], P[:, 1])
    area = (reference[1] * (P[-1, 0] - P[0, 0])) - float(curve.integrate(P[0, 0], P[-1, 0]))
    return float(area + (reference[0] - P[-1, 0]) * (reference[1] - P[-1, 1]))


def normalised_fronts(problem: Problem, results: Sequence[Result]) -> list[np.ndarray]:
    """Each run's front in minimisation sense, scaled by the common ideal and nadir points.

    After scaling the ideal point of all fronts is 0 and the nadir point 1 in
    every coordinate (a coordinate with no spread is only shifted).
    """
    fronts = [front(problem, r) * problem.sign for r in results]
    stacked = np.vstack([F for F in fronts if len(F)] or [np.zeros((0, problem.n_obj))])
    if not len(stacked):
        return fronts
    ideal, nadir = stacked.min(axis=0), stacked.max(axis=0)
    span = np.where(nadir > ideal, nadir - ideal, 1.0)
    return [(F - ideal) / span for F in fronts]


def run_hypervolumes(problem: Problem, results: Sequence[Result]) -> list[float | None]:
    """Normalised hypervolume of each run's front (None for runs without a front)."""
    reference = np.full(problem.n_obj, REFERENCE_MARGIN)
    return [hypervolume(F, reference) if len(F) else None
            for F in normalised_fronts(problem, results)]


def generational_distance(points: np.ndarray, reference: np.ndarray) -> float:
    """``GD``: the mean over ``points`` of the Euclidean distance to the nearest ``reference`` point.

    Van Veldhuizen & Lamont (1998), "Multiobjective evolutionary algorithm research: a history and
    analysis", with the power ``p = 1`` (the plain mean, as pymoo's ``GD``): 0 when every point lies on a
    reference point, whatever part of the reference it covers. Both ``(m, n_obj)``, non-empty.

    Examples
    --------
    >>> generational_distance(np.array([[0.0, 1.0], [1.0, 1.0]]), np.array([[0.0, 0.0], [1.0, 0.0]]))
    1.0
    """
    from scipy.spatial.distance import cdist

    A, R = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (points, reference))
    if not (len(A) and len(R)) or A.shape[1] != R.shape[1]:
        raise ValueError(f"fronts of shape {A.shape} and {R.shape}: allowed non-empty, the same number of "
                         "objectives")
    return float(cdist(A, R).min(axis=1).mean())


def inverted_generational_distance(points: np.ndarray, reference: np.ndarray) -> float:
    """``IGD``: the mean over the ``reference`` points of the distance to the nearest of ``points``.

    Coello Coello & Reyes Sierra (2004), "A study of the parallelization of a coevolutionary multi-objective
    evolutionary algorithm" (MICAI 2004), ``p = 1``: :func:`generational_distance` with the roles swapped.
    0 only when every reference point is one of ``points``; it grows both when the points lie off the
    reference front and when they leave part of it uncovered.
    """
    return generational_distance(reference, points)


def _reference_run(results: Sequence[Result], hvs: Sequence[float | None],
                   reference_solver: str) -> int | None:
    """The index of the reference solver's best run by hypervolume (None without one)."""
    ref = [(hv, i) for i, (r, hv) in enumerate(zip(results, hvs)) if r.solver == reference_solver
           and hv is not None]
    return max(ref)[1] if ref else None


def run_front_distances(problem: Problem, results: Sequence[Result],
                        reference_solver: str = REFERENCE_SOLVER) -> list[dict[str, float | None]]:
    """``{"igd", "gd"}`` of each run's normalised front to the reference front (the reference solver's best
    run by hypervolume), in the space of :func:`normalised_fronts`; None for a run without a front or a
    comparison without a reference run."""
    fronts = normalised_fronts(problem, results)
    best = _reference_run(results, run_hypervolumes(problem, results), reference_solver)
    if best is None:
        return [{"igd": None, "gd": None} for _ in results]
    R = fronts[best]
    return [{"igd": inverted_generational_distance(F, R), "gd": generational_distance(F, R)} if len(F)
            else {"igd": None, "gd": None} for F in fronts]


# -------------------------------------------------------------------- tables
def run_table(problem: Problem, results: Sequence[Result], rtol: float = RTOL,
              reference_solver: str = REFERENCE_SOLVER) -> list[dict[str, Any]]:
    """One row per run with the statistics the comparison table aggregates.

    Every row has ``solver``, ``seed``, ``status``, ``feasible``,
    ``n_evaluations``, ``wall_time_s`` and ``message``. Single objective rows
    add ``objective``, ``success`` and ``evaluations_to_target``; several
    objective rows add ``hypervolume``, ``hv_gap``, ``igd``, ``gd`` (:func:`run_front_distances`) and
    ``front_size``.
    """
    rows = [{"solver": r.solver, "seed": r.seed, "status": r.status,
             "n_evaluations": r.n_evaluations, "wall_time_s": r.wall_time_s,
             "message": r.message} for r in results]
    if problem.n_obj > 1:
        hvs = run_hypervolumes(problem, results)
        hv_ref = _reference_hypervolume(problem, results, hvs, reference_solver)
        distances = run_front_distances(problem, results, reference_solver)
        for row, r, hv, d in zip(rows, results, hvs, distances):
            gap = (hv_ref - hv) / hv_ref if hv is not None and hv_ref else None
            row.update(feasible=hv is not None, hypervolume=hv, hv_gap=gap, **d,
                       front_size=len(front(problem, r)))
        return rows
    target = best_known(problem, results)
    sense = problem.objectives[0].sense if problem.objectives else "min"
    for row, r in zip(rows, results):
        value = objective_value(problem, r)
        success = value is not None and target is not None and within(value, target, rtol)
        row.update(feasible=value is not None, objective=value, success=success,
                   evaluations_to_target=evaluations_to_target(r, target, sense, rtol)
                   if success else None)
    return rows


def _reference_hypervolume(problem: Problem, results: Sequence[Result], hvs: list[float | None],
                           reference_solver: str) -> float | None:
    """HV of the exact front: the reference solver's best front, made continuous in 2-D."""
    best = _reference_run(results, hvs, reference_solver)
    if best is None:
        return None
    if problem.n_obj != 2:
        return hvs[best]
    F = normalised_fronts(problem, results)[best]
    return continuous_hypervolume(F, np.full(2, REFERENCE_MARGIN))


def _median(values: Sequence[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.median(kept)) if kept else None


def _median_iqr(values: Sequence[float]) -> dict[str, float | None]:
    """Median and IQR (75th - 25th percentile, linear interpolation); None when empty."""
    if not len(values):
        return {"median": None, "iqr": None}
    q25, med, q75 = np.percentile(values, [25, 50, 75])
    return {"median": float(med), "iqr": float(q75 - q25)}


def _spread(values: Sequence[float], sense: str) -> dict[str, float | None]:
    """Best, median, IQR and worst."""
    if not values:
        return {"best": None, **_median_iqr(values), "worst": None}
    best, worst = (min(values), max(values)) if sense == "min" else (max(values), min(values))
    return {"best": float(best), **_median_iqr(values), "worst": float(worst)}


def certification(problem: Problem, results: Sequence[Result], gradient: Collection[str],
                  rtol: float = RTOL) -> dict[str, Any] | None:
    """How the best known value is backed: a KKT certificate and metaheuristic agreement.

    A *gradient run* is a feasible run of a solver named in ``gradient``
    (IPOPT, SLSQP presets); every other feasible run is a *metaheuristic run*.
    The KKT residual is the one the run's certificate reports, None if none.

    Returns
    -------
    dict or None
        None without a feasible run (or with several objectives). Else
        ``best_known`` and ``gradient`` / ``metaheuristic``: the best run of
        each kind as ``{"solver", "seed", "value", "kkt_residual"}`` (None
        when there is no run of that kind; for gradient runs, of those within
        ``rtol`` of the best gradient value one of status ``optimal`` before
        an ``acceptable`` or other one, then the one with the smallest
        residual, as the report's best run is chosen), and ``gap``:
        ``sign * (f_meta - f_grad) / |f_grad|``, the relative gap of the best
        metaheuristic value to the best gradient value (positive: the
        metaheuristic is worse; None without both), and
        ``certified``: the best gradient run is within ``rtol`` of the best
        known value.
    """
    target = best_known(problem, results) if problem.n_obj == 1 else None
    if target is None:
        return None
    sign = problem.objectives[0].sign
    entries: dict[str, list[dict[str, Any]]] = {"gradient": [], "metaheuristic": []}
    proven = {(r.solver, r.seed) for r in results if r.status == "optimal"}
    for r in results:
        value = objective_value(problem, r)
        if value is None:
            continue
        kkt = r.certificate.get("kkt_residual")
        kkt = float(kkt) if isinstance(kkt, int | float) and np.isfinite(kkt) else None
        entries["gradient" if r.solver in gradient else "metaheuristic"].append(
            {"solver": r.solver, "seed": r.seed, "value": value, "kkt_residual": kkt})
    best: dict[str, dict[str, Any] | None] = {
        kind: min(found, key=lambda e: sign * e["value"]) if found else None
        for kind, found in entries.items()}
    if best["gradient"] is not None:  # of the gradient runs as good, the best certified
        top = best["gradient"]["value"]
        best["gradient"] = min((e for e in entries["gradient"] if within(e["value"], top, rtol)),
                               key=lambda e: ((e["solver"], e["seed"]) not in proven,
                                              e["kkt_residual"] is None, e["kkt_residual"] or 0.0))
    grad, meta = best["gradient"], best["metaheuristic"]
    gap = None
    if grad is not None and meta is not None:
        gap = sign * (meta["value"] - grad["value"]) / (abs(grad["value"]) or 1.0)
    certified = grad is not None and within(grad["value"], target, rtol)
    return {"best_known": target, **best, "gap": gap, "certified": certified}



def comparison_table(problem: Problem, results: Sequence[Result], rtol: float = RTOL,
                     reference_solver: str = REFERENCE_SOLVER) -> list[dict[str, Any]]:
    """Per-solver statistics, solvers in order of first appearance.

    Parameters
    ----------
    problem
        The problem every result solved.
    results
        All runs (every solver × seeds), failed ones included.
    rtol
        Relative distance to the best known value that counts as success.
    reference_solver
        Solver (preset name) whose best front is the hypervolume reference.

    Returns
    -------
    list of dict
        Every row has ``solver``, ``n_runs``, ``n_feasible``, ``statuses``
        (status to count, non-zero only), ``seeds`` and ``median_wall_time_s``.
        Single objective rows add ``best``, ``median``, ``iqr``, ``worst`` (raw
        objective over feasible runs), ``success_rate`` (successes / runs) and
        ``median_evaluations_to_target`` (over successful runs), ``ecdf``
        (:func:`ecdf` of evaluations to target over all runs), ``ecdf_targets``
        (:func:`multi_target_ecdf` over all runs), ``x`` (variable
        to ``{"median", "iqr"}`` of the final ``x`` of feasible runs),
        ``p_reference`` (the reference solver: the best median of
        :func:`tolerance_gaps`, ties within ``rtol`` to the higher success
        rate, then the fewer median evaluations to target), ``p_value``
        (:func:`rank_sum_p` of the feasible runs' :func:`tolerance_gaps`
        against ``p_reference``'s) and ``p_status``: ``"reference"``,
        ``"tested"`` (``p_value`` set), ``"tied"`` (its median gap within
        ``rtol`` of the reference's), ``"too few runs"`` (:func:`smallest_p`
        of the two sample sizes above ``ALPHA``) or ``"no feasible run"``;
        ``p_value`` is None unless ``"tested"``. Several
        objective rows add ``hv_best``, ``hv_median``, ``hv_iqr``, ``hv_worst``
        and ``hv_gap_median`` (over runs with a front), ``hv_gap_best``, ``igd_median``, ``igd_best``
        and ``gd_median``.
    """
    rows = run_table(problem, results, rtol, reference_solver)
    target = best_known(problem, results) if problem.n_obj == 1 else None
    table = []
    for solver in dict.fromkeys(r["solver"] for r in rows):
        mine = [r for r in rows if r["solver"] == solver]
        counts = {s: sum(r["status"] == s for r in mine) for s in STATUSES}
        entry: dict[str, Any] = {
            "solver": solver, "n_runs": len(mine), "n_feasible": sum(r["feasible"] for r in mine),
            "statuses": {s: n for s, n in counts.items() if n},
            "seeds": sorted(r["seed"] for r in mine),
            "median_wall_time_s": _median([r["wall_time_s"] for r in mine]),
        }
        if problem.n_obj > 1:
            hv = _spread([r["hypervolume"] for r in mine if r["hypervolume"] is not None], "max")
            gaps = [r["hv_gap"] for r in mine if r["hv_gap"] is not None]
            igd = [r["igd"] for r in mine if r["igd"] is not None]
            entry.update({f"hv_{k}": v for k, v in hv.items()},
                         hv_gap_median=_median(gaps), hv_gap_best=min(gaps) if gaps else None,
                         igd_median=_median(igd), igd_best=min(igd) if igd else None,
                         gd_median=_median([r["gd"] for r in mine]))
        else:
            sense = problem.objectives[0].sense if problem.objectives else "min"
            finals = [r for r, row in zip(results, rows) if row["solver"] == solver and row["feasible"]]
            entry.update(_spread([r["objective"] for r in mine if r["feasible"]], sense),
                         success_rate=sum(r["success"] for r in mine) / len(mine),
                         median_evaluations_to_target=_median(
                             [r["evaluations_to_target"] for r in mine]),
                         ecdf=ecdf([r["evaluations_to_target"] for r in mine]),
                         ecdf_targets=multi_target_ecdf(
                             [r for r, row in zip(results, rows) if row["solver"] == solver], target, sense)
                         if target is not None else [],
                         x={v: _median_iqr([r.x[v] for r in finals if v in r.x])
                            for v in problem.variable_names})
        table.append(entry)
    if problem.n_obj == 1:
        _add_rank_sum(problem, rows, table, rtol)
    return table


def _add_rank_sum(problem: Problem, rows: Sequence[dict[str, Any]], table: list[dict[str, Any]],
                  rtol: float) -> None:
    """Each row's ``p_reference``, ``p_value`` and ``p_status`` (see :func:`comparison_table`)."""
    values = [r["objective"] for r in rows if r["feasible"]]
    if not values:
        for t in table:
            t.update(p_value=None, p_reference=None, p_status="no feasible run")
        return
    sign = problem.objectives[0].sign
    target = min(values, key=lambda v: sign * v)
    gaps = {t["solver"]: tolerance_gaps([r["objective"] for r in rows
                                         if r["solver"] == t["solver"] and r["feasible"]],
                                        target, sign, rtol) for t in table}
    median = {s: float(np.median(g)) for s, g in gaps.items() if g}
    lowest = min(median.values())
    tied = [t for t in table if t["solver"] in median and median[t["solver"]] - lowest <= rtol]
    ref = min(tied, key=lambda t: (-t["success_rate"], t["median_evaluations_to_target"] is None,
                                   t["median_evaluations_to_target"] or 0.0))["solver"]
    for t in table:
        s = t["solver"]
        p, status = None, "tested"
        if s == ref:
            status = "reference"
        elif s not in median:
            status = "no feasible run"
        elif abs(median[s] - median[ref]) <= rtol:
            status = "tied"
        elif smallest_p(len(gaps[s]), len(gaps[ref])) > ALPHA:
            status = "too few runs"
        else:
            p = rank_sum_p(gaps[s], gaps[ref])
        t.update(p_value=p, p_reference=ref, p_status=status)
