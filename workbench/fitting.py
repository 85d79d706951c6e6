"""The surrogate study: data-driven models of a spec's outputs, fitted, compared and written to a file
that a ``[surrogate]`` spec optimises (book Sec. 5.2–5.3; ``docs/surrogates.md``).

:func:`fit` takes training data from the spec's own design of experiments (``[doe]``, evaluated on the
physics into a store, resumable, or read from it) or from a CSV of measurements whose header names
each variable and output with its unit, trains every kind of :mod:`workbench.surrogates.training` on
each objective and constraint of the spec with repeated shuffled splits, and writes the best kind of
each output (lowest mean validation RMSE) to ``surrogates.json``::

    from workbench.fitting import fit
    fitted = fit("tractive_efficiency_rigid_wheel", "reports/wheel/surrogate")
    fitted.file        # reports/wheel/surrogate/surrogates.json, for [surrogate] file = ...
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from workbench.spec import Roots, Spec, SpecError, load_spec
from workbench.units import to_si

FILE = "surrogates.json"
"""The file :func:`fit` writes into its folder."""


@dataclass(frozen=True, eq=False)
class Fitted:
    """What :func:`fit` gave: the training data's source and size, each output's
    :class:`~workbench.surrogates.training.Training`, the data (for the report's parity plots) and the
    file of the best surrogates."""

    spec: Spec
    source: str
    X: np.ndarray
    Y: dict[str, np.ndarray]
    trainings: dict[str, Any]
    file: Path


def read_measurements(path: Path, units: Mapping[str, str]) -> dict[str, np.ndarray]:
    """The columns of a CSV of measurements, in SI: a header naming each of ``units``' names once, with
    its unit in brackets (``load [kN]``; none: the name's own unit), then one row per measurement of
    finite numbers.

    Raises
    ------
    ValueError
        One line naming the file, the row or column, what is wrong and what is allowed.
    """
    from workbench.doe import parse_header

    try:
        with Path(path).open(newline="", encoding="utf-8") as f:
            rows = [r for r in csv.reader(f) if any(c.strip() for c in r)]
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot be read as a UTF-8 CSV file ({exc.__class__.__name__})") from None
    if len(rows) < 2:
        raise ValueError(f"{path}: needs a header naming {', '.join(units)} and at least one row")
    columns = parse_header(path, rows[0])
    heads = [name for name, _ in columns]
    missing = [n for n in units if n not in heads]
    if missing:
        raise ValueError(f"{path}: the header has no column {missing[0]}; it needs {', '.join(units)}")
    out = {}
    for j, (name, unit) in enumerate(columns):
        if name not in units:
            continue
        try:
            factor = to_si(f"1 {unit}", units[name]) if unit else 1.0
        except ValueError as exc:
            raise ValueError(f"{path}: column {name}: {exc}") from None
        values = []
        for i, row in enumerate(rows[1:], start=2):
            try:
                value = float(row[j]) * factor
            except (ValueError, IndexError):
                raise ValueError(f"{path}: row {i}, column {name}: not a number") from None
            if not np.isfinite(value):
                raise ValueError(f"{path}: row {i}, column {name}: {row[j]!r} is not finite")
            values.append(value)
        out[name] = np.array(values)
    return out


def _data(spec: Spec, out_dir: Path, data: Path | None, executor: Any, points: int | None,
          outputs: Sequence[str]) -> tuple[str, np.ndarray, dict[str, np.ndarray]]:
    names = [v.name for v in spec.variables]
    if data is not None:
        family = spec.build().family
        units = {v.name: v.unit for v in spec.variables} | {o: family.output(o).unit for o in outputs}
        try:
            columns = read_measurements(data, units)
        except ValueError as exc:
            raise SpecError("--data", "", str(exc)) from None
        return (f"{len(columns[names[0]]):,} measurements from {data}",
                np.column_stack([columns[n] for n in names]), {o: columns[o] for o in outputs})
    from workbench import sampling

    sampled = sampling.doe(spec, out_dir / "results.sqlite", executor, points=points)
    inside = np.array([r is None for r in sampled.points["reason"]], dtype=bool)
    for o in outputs:
        inside &= np.isfinite(sampled.points[f"output.{o}"])
    X = np.column_stack([sampled.points[f"x.{n}"] for n in names])[inside]
    design = sampled.sampling.settings["design"].replace("_", " ")
    return (f"{int(inside.sum()):,} points of the spec's {design} design of experiments inside the model's "
            "domain", X,
            {o: sampled.points[f"output.{o}"][inside] for o in outputs})


def fit(spec: Spec | str | Path, out_dir: str | Path, executor: Any = None, *,
        data: str | Path | None = None, kinds: Sequence[str] | None = None, repeats: int = 5, seed: int = 0,
        points: int | None = None, max_points: int = 400, roots: Roots = ()) -> Fitted:
    """Train surrogates of ``spec``'s objectives and constraints and write the best of each to
    ``out_dir/surrogates.json`` (see the module docstring).

    Parameters
    ----------
    spec
        A spec, or its name or path; its variables are the surrogates' inputs.
    out_dir
        Where the design's store (without ``data``) and the surrogate file go.
    executor
        Where the design's points are evaluated (default serial).
    data
        A CSV of measurements instead of the design of experiments.
    kinds
        The kinds to train (default all of :data:`workbench.surrogates.io.KINDS`).
    repeats, seed
        The repeated shuffled splits of the cross-validation.
    points
        Resizes the spec's design (as ``workbench doe --points``).
    max_points
        Train on at most this many of the data's points (a random subset drawn with ``seed``): every
        kind's cost grows with the points (the GP's as their cube).

    Raises
    ------
    SpecError
        One line: no ``[doe]`` table and no data, bad data, a kind the training refuses.
    """
    from workbench.surrogates import io, training

    if not isinstance(spec, Spec):
        spec = load_spec(spec, list(roots))
    if spec.surrogate is not None:
        raise SpecError(spec.path, "surrogate", "this spec already takes outputs from surrogates; fit them "
                                                "from the spec of the physics (without [surrogate])")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    outputs = [*dict.fromkeys([*(o.name for o in spec.objectives), *(c.name for c in spec.constraints)])]
    source, X, Y = _data(spec, out_dir, None if data is None else Path(data), executor, points, outputs)
    if X.shape[0] > max_points:
        keep = np.sort(np.random.default_rng(seed).choice(X.shape[0], max_points, replace=False))
        X, Y = X[keep], {o: y[keep] for o, y in Y.items()}
        source += f", {max_points:,} of them drawn at random to train on"
    inputs = tuple(v.name for v in spec.variables)
    trainings = {}
    for o in outputs:
        try:
            trainings[o] = training.train(X, Y[o], inputs, o, kinds=kinds or io.KINDS, repeats=repeats,
                                          seed=seed)
        except ValueError as exc:
            raise SpecError(spec.path, "surrogate", f"{o}: {exc}") from None
    file = io.save(out_dir / FILE, {o: t.trained() for o, t in trainings.items()})
    return Fitted(spec, source, X, Y, trainings, file)
