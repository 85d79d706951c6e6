"""Designs of experiments: where to evaluate a model in a box, a generic tool that knows no vehicle.

Every design is drawn in the unit cube ``[0, 1]^d`` (:func:`unit_points`) and mapped to the bounds of
the variables (:func:`scaled`):

``full_factorial``
    Every combination of evenly spaced levels per variable, both ends included.
``latin_hypercube``
    McKay, Beckman & Conover (1979), *Technometrics* 21, 239–245: each of the ``n`` equal strata of
    every variable holds exactly one point (``scipy.stats.qmc.LatinHypercube``).
``sobol``
    Sobol' (1967) with Owen's scrambling (Owen 1998, *J. Complexity* 14, 466–489;
    ``scipy.stats.qmc.Sobol``): a power of two of points is a (t, m, d)-net, so every elementary
    dyadic interval of each variable holds the same number of points. Other sizes lose that balance
    and are refused.
``halton``
    Halton (1960) with scrambled digits (``scipy.stats.qmc.Halton``): variable ``j`` is the van der
    Corput sequence in the ``j``-th prime base.

The designs are deterministic given ``seed``. :func:`read_points` reads a design someone else chose
from a CSV file whose header names each variable with its unit.

Evaluated designs are read by their main effects (:func:`main_effects`: the mean response per level,
or per stratum of a space-filling design; Montgomery, *Design and Analysis of Experiments*, Ch. 5–6)
and their two-factor interactions (:func:`interaction`: the main effect of one variable at the low
and at the high end of another; parallel lines, no interaction).
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np
from scipy.stats import qmc

from workbench.units import to_si

if TYPE_CHECKING:
    from workbench.problems.base import Variable

__all__ = ["KINDS", "Effect", "Kind", "full_factorial", "interaction", "main_effects", "parse_header",
           "read_points", "scaled", "unit_points"]

Kind = Literal["full_factorial", "latin_hypercube", "sobol", "halton"]
KINDS: tuple[str, ...] = get_args(Kind)


def full_factorial(levels: Sequence[int]) -> np.ndarray:
    """Every combination of ``levels[j]`` evenly spaced values of variable ``j`` in ``[0, 1]``, ends
    included (one level: the centre), the last variable varying fastest; shape ``(∏ levels, d)``."""
    levels = [int(k) for k in levels]
    if not levels or any(k < 1 for k in levels):
        raise ValueError(f"a full factorial needs at least one level per variable, got {levels}")
    axes = [np.linspace(0.0, 1.0, k) if k > 1 else np.array([0.5]) for k in levels]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=1)


def unit_points(kind: str, d: int, n: int | None = None, seed: int = 0,
                levels: Sequence[int] | None = None) -> np.ndarray:
    """The points of a design of ``kind`` (:data:`KINDS`) in ``[0, 1]^d``, shape ``(n, d)``.

    Parameters
    ----------
    kind
        ``"full_factorial"`` (takes ``levels``, one count per variable) or a sampling design
        (``"latin_hypercube"``, ``"sobol"``, ``"halton"``: take ``n`` and ``seed``).
    d
        Number of variables, ≥ 1.
    n
        Number of points of a sampling design; for ``"sobol"`` a power of two.
    seed
        Seed of the randomisation (scrambling, stratum positions), ≥ 0.
    levels
        Levels per variable of a full factorial (``len(levels) == d``).

    Raises
    ------
    ValueError
        One line saying what is wrong and what is allowed.
    """
    if kind not in KINDS:
        raise ValueError(f"design kind {kind!r} is not one of {', '.join(KINDS)}")
    if int(d) != d or d < 1:
        raise ValueError(f"a design needs at least one variable, got {d}")
    if kind == "full_factorial":
        if levels is None or len(levels) != d:
            raise ValueError(f"a full factorial needs one level count per variable ({d}), got {levels}")
        return full_factorial(levels)
    if n is None or int(n) != n or n < 1:
        raise ValueError(f"a {kind} design needs a number of points n ≥ 1, got {n}")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"a design's seed must be an integer ≥ 0, got {seed}")
    n, seed = int(n), int(seed)
    if kind == "latin_hypercube":
        return qmc.LatinHypercube(d=d, seed=seed).random(n)
    if kind == "sobol":
        m = math.log2(n)
        if m != int(m):
            low, high = 2 ** math.floor(m), 2 ** math.ceil(m)
            raise ValueError(f"a Sobol' design keeps its balance only with a power of two of points: "
                             f"got {n}, use {low} or {high}")
        return qmc.Sobol(d=d, scramble=True, seed=seed).random_base2(int(m))
    return qmc.Halton(d=d, scramble=True, seed=seed).random(n)


def scaled(points: np.ndarray, lower: Sequence[float], upper: Sequence[float]) -> np.ndarray:
    """Unit-cube ``points`` (shape ``(n, d)``) mapped to the box ``lower ≤ x ≤ upper``: 0 to
    ``lower``, 1 to ``upper``, linear in between."""
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or lo.shape != hi.shape or lo.shape != (points.shape[1],):
        raise ValueError(f"points of shape {points.shape} need one lower and upper bound per column, "
                         f"got {lo.shape} and {hi.shape}")
    if not (np.isfinite(lo).all() and np.isfinite(hi).all() and (lo < hi).all()):
        raise ValueError(f"a design's bounds must be finite with lower < upper, got {lo} … {hi}")
    return lo + points * (hi - lo)


_HEADER = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*")  # name [unit]


def parse_header(path: Path, cells: Sequence[str]) -> list[tuple[str, str]]:
    """(name, unit) of each cell of a CSV header ``name [unit]`` (``""``: no bracket).

    Raises
    ------
    ValueError
        One line naming the file and the cell that is neither ``name`` nor ``name [unit]``.
    """
    columns = []
    for cell in cells:
        match = _HEADER.fullmatch(cell)
        if match is None:
            raise ValueError(f"{path}: header cell {cell!r} is not 'name' or 'name [unit]'")
        columns.append((match.group(1), (match.group(2) or "").strip()))
    return columns


def read_points(path: Path, variables: Sequence[Variable]) -> np.ndarray:
    """The points of a CSV file, one row per point, in SI and in the order of ``variables``.

    The header names every variable once, with its unit in brackets (``load [kN], slip``: no bracket,
    the variable's own unit); columns may come in any order. Every value is converted to the
    variable's unit (pint, :func:`workbench.units.to_si`) and must be finite and within the
    variable's bounds.

    Raises
    ------
    ValueError
        One line naming the file, the row or column, what is wrong and what is allowed.
    """
    path = Path(path)
    names = [v.name for v in variables]
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = [r for r in csv.reader(f) if any(c.strip() for c in r)]
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot be read as a UTF-8 CSV file ({exc.__class__.__name__})") from None
    if not rows:
        raise ValueError(f"{path}: empty; expected a header naming {', '.join(names)} and one row per point")
    columns = parse_header(path, rows[0])
    heads = [c for c, _ in columns]
    if sorted(heads) != sorted(names):
        raise ValueError(f"{path}: the header names {', '.join(heads)}; expected each of "
                         f"{', '.join(names)} once")
    by_name = {v.name: v for v in variables}
    factors = []
    for name, unit in columns:
        v = by_name[name]
        try:
            factors.append(to_si(f"1 {unit}", v.unit) if unit else 1.0)
        except ValueError as exc:
            raise ValueError(f"{path}: column {name}: {exc}") from None
    out = np.empty((len(rows) - 1, len(names)))
    order = [names.index(name) for name, _ in columns]
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(columns):
            raise ValueError(f"{path}: row {i} has {len(row)} values; the header has {len(columns)}")
        for j, (cell, k, (name, _)) in enumerate(zip(row, factors, columns)):
            try:
                value = float(cell) * k
            except ValueError:
                raise ValueError(f"{path}: row {i}, column {name}: {cell.strip()!r} is not a number") \
                    from None
            v = by_name[name]
            if not math.isfinite(value) or not v.lower <= value <= v.upper:
                raise ValueError(f"{path}: row {i}, column {name}: {value:g} {v.unit} is not a finite value "
                                 f"within the variable's bounds {v.lower:g} … {v.upper:g} {v.unit}".rstrip())
            out[i - 2, order[j]] = value
    return out


@dataclass(frozen=True, eq=False)
class Effect:
    """The main effect of one variable on one response: the mean response ``mean[k]`` (``count[k]``
    points, half-width ``half_width[k]`` of its 95 % normal interval, NaN for fewer than two) over the
    points whose variable lies in stratum ``k``, centred at ``centre[k]`` (unit-cube coordinates)."""

    centre: np.ndarray
    mean: np.ndarray
    half_width: np.ndarray
    count: np.ndarray

    @property
    def range(self) -> float:
        """max − min of the stratum means: the size of the effect in the response's unit."""
        finite = self.mean[np.isfinite(self.mean)]
        return float(finite.max() - finite.min()) if finite.size else math.nan


def _strata(u: np.ndarray, bins: int | None) -> tuple[np.ndarray, np.ndarray]:
    """(centre of each stratum, stratum of each point) of the unit coordinates ``u``: the distinct
    values when there are at most 25 (a factorial's levels), else ``bins`` equal strata of [0, 1]
    (default 10, at most one per 20 points)."""
    levels = np.unique(u)
    if levels.size <= 25 and bins is None:
        return levels, np.searchsorted(levels, u)
    k = bins or int(np.clip(u.size // 20, 2, 10))
    which = np.minimum((u * k).astype(int), k - 1)
    return (np.arange(k) + 0.5) / k, which


def _binned(y: np.ndarray, which: np.ndarray, k: int) -> Effect:
    ok = np.isfinite(y)
    count = np.bincount(which[ok], minlength=k).astype(float)
    total = np.bincount(which[ok], weights=y[ok], minlength=k)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = total / count
        squares = np.bincount(which[ok], weights=(y[ok] - mean[which[ok]]) ** 2, minlength=k)
        sd = np.sqrt(squares / (count - 1))
        half = np.where(count > 1, 1.959963984540054 * sd / np.sqrt(count), np.nan)
    return Effect(np.zeros(k), np.where(count > 0, mean, np.nan), half, count.astype(int))


def main_effects(unit: np.ndarray, y: np.ndarray, bins: int | None = None) -> list[Effect]:
    """The main effect of each column of the unit-cube design ``unit`` (``(n, d)``) on the response ``y``
    (``(n,)``; NaN points are left out): the mean of ``y`` per level of a factorial, or per stratum of
    a space-filling design (``bins`` equal strata)."""
    unit, y = np.asarray(unit, dtype=float), np.asarray(y, dtype=float)
    if unit.ndim != 2 or y.shape != (unit.shape[0],):
        raise ValueError(f"a design of shape {unit.shape} needs one response per point, got {y.shape}")
    out = []
    for j in range(unit.shape[1]):
        centre, which = _strata(unit[:, j], bins)
        e = _binned(y, which, centre.size)
        out.append(Effect(centre, e.mean, e.half_width, e.count))
    return out


def interaction(unit: np.ndarray, y: np.ndarray, i: int, j: int,
                bins: int | None = None) -> tuple[Effect, Effect]:
    """The main effect of variable ``i`` on ``y`` over the points with variable ``j`` in the lower
    half of its range, and over those in the upper half (a factorial's lowest and highest levels of
    ``j`` when it has more than two)."""
    unit, y = np.asarray(unit, dtype=float), np.asarray(y, dtype=float)
    uj = unit[:, j]
    levels = np.unique(uj)
    low, high = ((uj == levels[0]), (uj == levels[-1])) if levels.size <= 25 else (uj < 0.5, uj >= 0.5)
    centre, which = _strata(unit[:, i], bins)
    effects = []
    for part in (low, high):
        e = _binned(np.where(part, y, np.nan), which, centre.size)
        effects.append(Effect(centre, e.mean, e.half_width, e.count))
    return effects[0], effects[1]
