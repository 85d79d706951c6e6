"""Global sensitivity analysis of a model's output to its inputs: a generic tool that knows no vehicle.

The work is split in two so that a caller can evaluate the points in chunks through its own machinery
and store them in between: a *design* gives points in the unit cube ``[0, 1]^d`` (the caller maps them
to its bounds, e.g. with :func:`workbench.doe.scaled`, and evaluates them), and an *analysis* turns the
evaluated outputs ``Y`` into indices. The inputs are taken as independent and uniform on their ranges.

Variance-based indices (:func:`sobol_design`, :func:`sobol_indices`)
    Sobol' (2001), "Global sensitivity indices for nonlinear mathematical models and their Monte Carlo
    estimates", *Math. Comput. Simul.* 55, 271–280: the first-order index ``S_i = V[E(Y|x_i)]/V(Y)``
    (the share of the variance that ``x_i`` explains alone) and the total index
    ``S_Ti = E[V(Y|x_~i)]/V(Y)`` (its share with all its interactions). Estimated on Saltelli's design
    (Saltelli 2002, *Comput. Phys. Commun.* 145, 280–297): two independent ``(N, d)`` matrices ``A``
    and ``B`` (the two halves of a scrambled Sobol' sequence in ``2d`` dimensions) and, for each
    input ``i``, ``A_B^i``, which is ``A`` with column ``i`` taken from ``B``; ``N (d + 2)`` runs.
    With ``f`` the output centred and divided by its standard deviation and ``V`` the variance of
    ``f`` over the rows of ``A`` and ``B``,

    ``S_i  = (1/N) Σ_j f(B)_j (f(A_B^i)_j − f(A)_j) / V``   (Saltelli et al. 2010, Table 2 (b)),
    ``S_Ti = (1/2N) Σ_j (f(A)_j − f(A_B^i)_j)² / V``         (Jansen 1999, Saltelli et al. 2010 Table 2 (f)),

    where Saltelli, Annoni, Azzini, Campolongo, Ratto & Tarantola (2010), "Variance based sensitivity
    analysis of model output. Design and estimator for the total sensitivity index", *Comput. Phys.
    Commun.* 181, 259–270, and Jansen (1999), "Analysis of variance designs for model output",
    *Comput. Phys. Commun.* 117, 35–43. The estimates are SALib's (``SALib.analyze.sobol``).

Elementary effects (:func:`morris_design`, :func:`morris_effects`)
    Morris (1991), "Factorial sampling plans for preliminary computational experiments",
    *Technometrics* 33, 161–174: ``r`` random one-at-a-time trajectories on a grid of ``p`` levels,
    each moving every input once by ``Δ = p / (2 (p − 1))``; the elementary effect of input ``i`` is
    ``EE_i = (y(x + Δ e_i) − y(x)) / Δ`` in unit-cube units (multiply by an input's range for the
    caller's units). ``μ`` and ``σ`` are the mean and standard deviation of the ``r`` effects
    (``σ > 0``: the input interacts or acts non-linearly) and ``μ*`` the mean of their absolute
    values (Campolongo, Cariboni & Saltelli 2007, "An effective screening design for sensitivity
    analysis of large models", *Environ. Model. Softw.* 22, 1509–1518), which ranks inputs by
    importance even when effects of both signs cancel in ``μ``. The trajectories are SALib's
    (``SALib.sample.morris``, without the optimised selection).

Confidence intervals are percentile bootstrap intervals (Efron & Tibshirani 1993, *An Introduction to
the Bootstrap*, Sec. 13.3; for Sobol' indices Archer, Saltelli & Sobol' 1997, *J. Stat. Comput. Simul.*
58, 99–120): the base points (Sobol') or the trajectories (Morris) are resampled with replacement,
the estimate is recomputed on each resample, and the interval is the ``(1 ∓ confidence)/2`` quantiles
of those estimates. SALib itself reports ``z · sd`` of the same replicates (a normal approximation);
the percentile interval follows a skewed replicate distribution and is not forced to be symmetric.
The bootstrap treats the points as independent: on a scrambled Sobol' base, whose error is smaller
than that of independent points for a smooth model, the interval is on the safe (wide) side.

Everything is deterministic in ``seed`` and independent of NumPy's global random state. SALib (and
the pandas it loads, about 0.3 s) is imported when a function that needs it runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from workbench.doe import unit_points

__all__ = ["MorrisEffects", "SobolIndices", "morris_design", "morris_effects", "sobol_design",
           "sobol_indices"]


@dataclass(frozen=True)
class SobolIndices:
    """First-order and total Sobol' indices with percentile bootstrap intervals (:func:`sobol_indices`)."""

    names: tuple[str, ...]   #: input names
    first: np.ndarray        #: first-order indices ``S_i``, ``(d,)``
    first_ci: np.ndarray     #: ``(d, 2)``: lower and upper ends of the interval of ``S_i``
    total: np.ndarray        #: total indices ``S_Ti``, ``(d,)``
    total_ci: np.ndarray     #: ``(d, 2)``: lower and upper ends of the interval of ``S_Ti``
    n: int                   #: base sample size ``N`` (the design has ``N (d + 2)`` rows)
    confidence: float        #: confidence level of the intervals
    variance: float          #: estimated output variance ``V(Y)`` in the units of ``Y`` squared

    def ranked(self) -> list[int]:
        """Input indices by total index, largest first (ties keep the input order)."""
        return [int(i) for i in np.argsort(-self.total, kind="stable")]


@dataclass(frozen=True)
class MorrisEffects:
    """Morris elementary-effect statistics in unit-cube units (:func:`morris_effects`)."""

    names: tuple[str, ...]   #: input names
    mu: np.ndarray           #: mean elementary effect ``μ``, ``(d,)``
    mu_star: np.ndarray      #: mean absolute elementary effect ``μ*``, ``(d,)``
    mu_star_ci: np.ndarray   #: ``(d, 2)``: lower and upper ends of the interval of ``μ*``
    sigma: np.ndarray        #: standard deviation of the elementary effects ``σ`` (``ddof = 1``), ``(d,)``
    trajectories: int        #: number of trajectories ``r``
    levels: int              #: number of grid levels ``p``
    confidence: float        #: confidence level of ``mu_star_ci``

    def ranked(self) -> list[int]:
        """Input indices by ``μ*``, largest first (ties keep the input order)."""
        return [int(i) for i in np.argsort(-self.mu_star, kind="stable")]


def _inputs(d: int) -> int:
    if isinstance(d, bool) or int(d) != d or d < 1:
        raise ValueError(f"a sensitivity analysis needs at least one input, got d = {d!r}")
    return int(d)


def _seed(seed: int) -> int:
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"a sensitivity analysis's seed must be an integer ≥ 0, got {seed!r}")
    return int(seed)


def _names(names: Sequence[str] | None, d: int) -> tuple[str, ...]:
    names = tuple(f"x{i}" for i in range(d)) if names is None else tuple(str(s) for s in names)
    if len(names) != d or len(set(names)) != d:
        raise ValueError(f"names {names} must be {d} distinct names, one per input")
    return names


def _bootstrap_options(confidence: float, resamples: int) -> None:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} is not allowed (allowed: in (0, 1))")
    if isinstance(resamples, bool) or int(resamples) != resamples or resamples < 2:
        raise ValueError(f"resamples = {resamples!r} is not allowed (allowed: an integer ≥ 2)")


def _outputs(Y: np.ndarray) -> np.ndarray:
    """``Y`` as a finite 1-D float array, or a one-line refusal naming the first non-finite row."""
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 1:
        raise ValueError(f"Y has shape {Y.shape}: allowed a 1-D array, one output per design row")
    bad = np.flatnonzero(~np.isfinite(Y))
    if bad.size:
        raise ValueError(f"Y has {bad.size} non-finite value(s), the first at row {bad[0]} "
                         f"(Y = {Y[bad[0]]}): allowed finite outputs only")
    return Y


def _percentile_interval(replicates: np.ndarray, confidence: float) -> np.ndarray:
    """``(d, 2)`` percentile interval of bootstrap ``replicates`` of shape ``(resamples, d)``."""
    tail = (1.0 - confidence) / 2.0
    return np.quantile(replicates, [tail, 1.0 - tail], axis=0).T


def sobol_design(d: int, n: int, seed: int = 0) -> np.ndarray:
    """Saltelli's design for first-order and total indices, in the unit cube.

    Parameters
    ----------
    d
        Number of inputs, ≥ 1.
    n
        Base sample size ``N``, a power of two ≥ 2 (the scrambled Sobol' base keeps its balance).
    seed
        Seed of the Owen scrambling, ≥ 0.

    Returns
    -------
    numpy.ndarray
        ``(N (d + 2), d)`` points in ``[0, 1)^d``, in blocks of ``d + 2`` rows per base point ``j``:
        ``A_j``, then ``A_B^1_j … A_B^d_j`` (row ``A_j`` with input ``i`` from ``B_j``), then ``B_j``,
        where ``[A | B]`` is a scrambled Sobol' sequence in ``2d`` dimensions
        (:func:`workbench.doe.unit_points`). Row for row the layout of SALib's
        ``SALib.sample.sobol.sample(..., calc_second_order=False)``, which :func:`sobol_indices` reads.
    """
    d = _inputs(d)
    if isinstance(n, bool) or int(n) != n or n < 2:
        raise ValueError(f"a Sobol' sensitivity design needs a base size n ≥ 2 (a power of two), got {n!r}")
    base = unit_points("sobol", 2 * d, int(n), seed=_seed(seed))
    a, b = base[:, :d], base[:, d:]
    blocks = np.repeat(a[:, None, :], d + 2, axis=1)     # (N, d + 2, d), every row A_j
    inputs = np.arange(d)
    blocks[:, 1 + inputs, inputs] = b                     # A_B^i: column i from B
    blocks[:, -1, :] = b
    return blocks.reshape(-1, d)


def sobol_indices(Y: np.ndarray, d: int, names: Sequence[str] | None = None, *, confidence: float = 0.95,
                  resamples: int = 1000, seed: int = 0) -> SobolIndices:
    """First-order (Saltelli et al. 2010) and total (Jansen 1999) Sobol' indices from the outputs of
    :func:`sobol_design`.

    Parameters
    ----------
    Y
        ``(N (d + 2),)`` outputs, row for row those of ``sobol_design(d, N, ...)``; finite.
    d
        Number of inputs of the design.
    names
        ``d`` distinct input names (default ``x0 … x{d-1}``).
    confidence
        Level of the percentile bootstrap intervals, in (0, 1).
    resamples
        Number of bootstrap resamples of the ``N`` base points (SALib holds about
        ``8 N resamples`` floats at once: 0.5 GB at ``N = 2^13`` and 1000 resamples).
    seed
        Seed of the bootstrap resampling, ≥ 0.

    Returns
    -------
    SobolIndices
        The estimates of the module docstring with their percentile intervals, and
        ``variance`` = the variance of ``Y`` over the ``A`` and ``B`` rows (the estimate of ``V(Y)``).

    Raises
    ------
    ValueError
        Non-finite ``Y`` (how many, and the first row), a length that is not ``N (d + 2)`` with
        ``N ≥ 2``, an output that does not vary, or a bad option; one line each.
    """
    d = _inputs(d)
    names = _names(names, d)
    _bootstrap_options(confidence, resamples)
    seed = _seed(seed)
    Y = _outputs(Y)
    if Y.size % (d + 2) or Y.size < 2 * (d + 2):
        raise ValueError(f"Y has {Y.size} values: a Sobol' design of {d} inputs has N·(d + 2) = N·{d + 2} "
                         f"rows with N ≥ 2")
    n = Y.size // (d + 2)
    ends = Y.reshape(n, d + 2)[:, [0, -1]]                 # the A and B rows
    scale = float(np.abs(Y).max())
    if not ends.std() > 1e-12 * scale:                     # constant to round-off: indices undefined
        raise ValueError(f"Y does not vary (standard deviation {ends.std():.3g} against magnitude "
                         f"{scale:.3g}): Sobol' indices need an output with non-zero variance")

    from SALib.analyze import sobol as salib_sobol

    problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}
    # A Generator, never an int: SALib 1.6 falls back to the global np.random.randint for a falsy seed.
    rng = np.random.default_rng(seed)
    S = salib_sobol.analyze(problem, Y, calc_second_order=False, num_resamples=int(resamples),
                            conf_level=confidence, keep_resamples=True, seed=rng)
    return SobolIndices(
        names=names,
        first=np.asarray(S["S1"], dtype=float),
        first_ci=_percentile_interval(S["S1_conf_all"], confidence),
        total=np.asarray(S["ST"], dtype=float),
        total_ci=_percentile_interval(S["ST_conf_all"], confidence),
        n=n, confidence=float(confidence), variance=float(ends.var()))


def _levels(levels: int) -> int:
    if isinstance(levels, bool) or int(levels) != levels or levels < 2 or levels % 2:
        raise ValueError(f"a Morris grid needs an even number of levels ≥ 2, got {levels!r}")
    return int(levels)


def morris_design(d: int, trajectories: int, levels: int = 4, seed: int = 0) -> np.ndarray:
    """Morris (1991) one-at-a-time trajectories on a grid of ``levels`` values in the unit cube.

    Parameters
    ----------
    d
        Number of inputs, ≥ 1.
    trajectories
        Number of trajectories ``r``, ≥ 2.
    levels
        Number of grid levels ``p``, even (so that the step ``Δ = p / (2 (p − 1))`` pairs the levels
        and every level is visited with equal probability), ≥ 2.
    seed
        Seed of the random base points, orders and directions, ≥ 0.

    Returns
    -------
    numpy.ndarray
        ``(r (d + 1), d)`` points on the grid ``{0, 1/(p−1), …, 1}^d``, ``d + 1`` rows per trajectory,
        consecutive rows differing in one input by ``±Δ`` (``SALib.sample.morris.sample``).
    """
    d = _inputs(d)
    if isinstance(trajectories, bool) or int(trajectories) != trajectories or trajectories < 2:
        raise ValueError(f"a Morris design needs at least 2 trajectories, got {trajectories!r}")
    levels, seed = _levels(levels), _seed(seed)

    from SALib.sample import morris as salib_morris

    problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}
    return salib_morris.sample(problem, int(trajectories), num_levels=levels, seed=seed)


def morris_effects(X: np.ndarray, Y: np.ndarray, levels: int = 4, names: Sequence[str] | None = None, *,
                   confidence: float = 0.95, resamples: int = 1000, seed: int = 0) -> MorrisEffects:
    """Morris (1991) ``μ``, ``σ`` and Campolongo et al. (2007) ``μ*`` from a :func:`morris_design`.

    Parameters
    ----------
    X
        The unit-cube design ``(r (d + 1), d)`` as :func:`morris_design` returned it (not scaled to
        the caller's bounds): every trajectory moves each input once by ``±Δ``.
    Y
        ``(r (d + 1),)`` outputs at the rows of ``X``; finite.
    levels
        The number of grid levels ``p`` the design was drawn with.
    names
        ``d`` distinct input names (default ``x0 … x{d-1}``).
    confidence
        Level of the percentile bootstrap interval of ``μ*``, in (0, 1).
    resamples
        Number of bootstrap resamples of the ``r`` trajectories.
    seed
        Seed of the bootstrap resampling, ≥ 0.

    Returns
    -------
    MorrisEffects
        Statistics of the elementary effects ``EE_i = Δy / Δx_i`` (unit-cube units): ``μ``, ``μ*``,
        ``σ`` with ``ddof = 1`` (as Morris 1991 and SALib), and the percentile interval of ``μ*``.

    Raises
    ------
    ValueError
        ``X`` that is not a Morris design of ``levels`` levels, ``Y`` of the wrong length or not
        finite, or a bad option; one line each.
    """
    levels = _levels(levels)
    _bootstrap_options(confidence, resamples)
    seed = _seed(seed)
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] < 1 or X.shape[0] % (X.shape[1] + 1) or X.shape[0] < 2 * (X.shape[1] + 1):
        raise ValueError(f"X has shape {X.shape}: allowed a Morris design (r·(d + 1), d) with r ≥ 2")
    if not (np.isfinite(X).all() and (X >= 0.0).all() and (X <= 1.0).all()):
        raise ValueError("X has values outside [0, 1]: allowed the unit-cube design of morris_design, "
                         "before scaling to bounds")
    d = X.shape[1]
    r = X.shape[0] // (d + 1)
    names = _names(names, d)
    Y = _outputs(Y)
    if Y.size != X.shape[0]:
        raise ValueError(f"Y has {Y.size} values: allowed {X.shape[0]}, one per row of X")
    steps = np.diff(X.reshape(r, d + 1, d), axis=1)           # (r, d, d): step k of trajectory t
    moved = np.abs(steps) > 1e-9                               # a grid step is ≥ 1/(p − 1)
    inputs = np.argmax(np.abs(steps), axis=2)                  # (r, d): the input each step moves
    if not ((moved.sum(axis=2) == 1).all() and (np.sort(inputs, axis=1) == np.arange(d)).all()):
        raise ValueError("X is not a Morris design: allowed trajectories of d + 1 rows in which each "
                         "step moves one input and every input moves once")
    delta = levels / (2.0 * (levels - 1))
    dx = np.take_along_axis(steps, inputs[:, :, None], axis=2)[:, :, 0]   # (r, d), ±Δ
    if not np.allclose(np.abs(dx), delta, rtol=0.0, atol=1e-9):
        raise ValueError(f"X steps by {np.abs(dx).min():.6g} … {np.abs(dx).max():.6g}: a Morris design of "
                         f"{levels} levels steps by Δ = {delta:.6g} (pass the levels it was drawn with)")
    effects = np.empty((r, d))
    np.put_along_axis(effects, inputs, np.diff(Y.reshape(r, d + 1), axis=1) / dx, axis=1)
    magnitude = np.abs(effects)
    picks = np.random.default_rng(seed).integers(r, size=(int(resamples), r))
    return MorrisEffects(
        names=names,
        mu=effects.mean(axis=0),
        mu_star=magnitude.mean(axis=0),
        mu_star_ci=_percentile_interval(magnitude[picks].mean(axis=1), confidence),
        sigma=effects.std(axis=0, ddof=1),
        trajectories=r, levels=levels, confidence=float(confidence))
