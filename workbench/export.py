"""A results store as one flat table: one row per run (per front point of a multi-objective run).

:func:`runs_table` turns the stored results into rows, :func:`column_units` gives each column its SI
unit, and :func:`write_csv` / :func:`write_parquet` write them; ``workbench export DIR`` is these four
calls (``docs/results.md``, "Export").

Columns: the run's identity (:data:`IDENTITY`), then ``x.NAME`` (decision variables),
``objective.NAME``, ``constraint.NAME`` (the constraint's value) and ``output.NAME`` (every model
output at ``x``). A multi-objective run has one row per point of its Pareto front, numbered by
``front_point`` (0, 1, ... in the stored order, by the first objective); those rows carry the point's
``x.`` and ``objective.`` values and leave ``constraint.`` and ``output.`` empty, since a front point
stores only those. A single-objective run, or a multi-objective run without a front, is one row with
an empty ``front_point``. A value that is undefined (``null`` in the store) is an empty CSV cell and a
parquet null.

Examples
--------
>>> from workbench.export import column_units, runs_table, write_csv  # doctest: +SKIP
>>> with Store("reports/damper_tuning/comparison/results.sqlite") as store:  # doctest: +SKIP
...     rows = runs_table(store)
>>> write_csv(rows, "runs.csv", column_units(rows, [load_spec("damper_tuning")]))  # doctest: +SKIP
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from workbench.problems import FAMILIES
from workbench.result import Result
from workbench.spec import Spec
from workbench.store import Sampling, Store

#: The identity columns, first in every table, in this order.
IDENTITY: tuple[str, ...] = ("problem", "spec_sha256", "solver", "preset_sha256", "seed", "status", "message",
                             "n_evaluations", "wall_time_s", "front_point")
_INTEGERS = ("seed", "n_evaluations", "front_point")
_TEXT = ("problem", "spec_sha256", "solver", "preset_sha256", "status", "message")
#: The value groups after the identity, in this order: column prefix.
GROUPS: tuple[str, ...] = ("x.", "objective.", "constraint.", "output.")

Row = dict[str, Any]


def _values(prefix: str, values: Mapping[str, float | None]) -> Row:
    return {f"{prefix}{name}": None if v is None else float(v) for name, v in values.items()}


def _rows(result: Result) -> list[Row]:
    """The rows of one run (see the module docstring)."""
    identity = {"problem": result.problem, "spec_sha256": result.spec_sha256, "solver": result.solver,
                "preset_sha256": result.preset_sha256, "seed": result.seed, "status": result.status,
                "message": result.message, "n_evaluations": result.n_evaluations,
                "wall_time_s": result.wall_time_s, "front_point": None}
    if result.pareto:
        return [identity | {"front_point": i} | _values("x.", p["x"]) | _values("objective.", p["objectives"])
                for i, p in enumerate(result.pareto)]
    return [identity | _values("x.", result.x) | _values("objective.", result.objectives)
            | _values("constraint.", {k: c["value"] for k, c in result.constraints.items()})
            | _values("output.", result.outputs)]


def runs_table(store: Store | Iterable[Result]) -> list[Row]:
    """Every run of ``store`` (or of the given results) as rows, ordered by solver then seed.

    Each row maps every column of :func:`columns` present in that run to its value (SI; None where
    undefined); :func:`columns` orders them.
    """
    results = store.results() if isinstance(store, Store) else list(store)
    return [row for result in results for row in _rows(result)]


def columns(rows: Sequence[Row]) -> list[str]:
    """The table's columns: :data:`IDENTITY`, then each of :data:`GROUPS` in the order first seen."""
    seen = dict.fromkeys(name for row in rows for name in row if name not in IDENTITY)
    return [*IDENTITY, *(name for prefix in GROUPS for name in seen if name.startswith(prefix))]


def column_units(rows: Sequence[Row], specs: Iterable[Spec] = ()) -> dict[str, str]:
    """Each column's SI unit (``""`` for a dimensionless, text or unknown one).

    Variables, objectives, constraints and outputs take the unit their family declares for the
    parameter or output of that name, found through the spec named by a row's ``problem`` among
    ``specs`` (a column of no given spec stays ``""``). ``wall_time_s`` is in s.
    """
    units = dict.fromkeys(columns(rows), "") | {"wall_time_s": "s"}
    problems = {row["problem"] for row in rows}
    for spec in specs:
        if spec.name not in problems:
            continue
        family = FAMILIES[spec.family]
        declared = {f"x.{p.name}": p.unit for p in family.parameters}
        for o in family.outputs:
            declared |= {f"{prefix}{o.name}": o.unit for prefix in ("objective.", "constraint.", "output.")}
        units |= {name: declared[name] for name in units if units[name] == "" and name in declared}
    return units


def _cell(value: Any) -> str:
    """A CSV cell: a float with the 17 significant digits that read back to the same number."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def write_csv(rows: Sequence[Row], path: str | Path, units: Mapping[str, str] | None = None) -> Path:
    """Write ``rows`` to ``path`` as CSV: a header row of column names, a second of SI units
    (``units``; empty where none), then one line per row. Floats are written with ``repr`` (the
    shortest string that reads back to the same double), undefined values as empty cells."""
    names = columns(rows)
    units = units or {}
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        writer.writerow([units.get(name, "") for name in names])
        writer.writerows([_cell(row.get(name)) for name in names] for row in rows)
    return path


def write_parquet(rows: Sequence[Row], path: str | Path, units: Mapping[str, str] | None = None) -> Path:
    """Write ``rows`` to ``path`` as Parquet (pyarrow): text columns as strings, ``seed``,
    ``n_evaluations`` and ``front_point`` as int64, every other column float64; null where
    undefined. Each field's metadata holds its SI unit under ``b"unit"``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    units = units or {}
    fields, arrays = [], []
    for name in columns(rows):
        kind = pa.string() if name in _TEXT else pa.int64() if name in _INTEGERS else pa.float64()
        values = [row.get(name) for row in rows]
        if kind == pa.float64():
            values = [None if v is None or not math.isfinite(v) else v for v in values]
        fields.append(pa.field(name, kind, metadata={"unit": units.get(name, "")}))
        arrays.append(pa.array(values, type=kind))
    path = Path(path)
    pq.write_table(pa.Table.from_arrays(arrays, schema=pa.schema(fields)), path)
    return path


FORMATS = {"csv": write_csv, "parquet": write_parquet}


# ------------------------------------------------------------------ sampling studies
def point_units(sampling: Sampling, spec: Spec | None) -> dict[str, str]:
    """Each column of a sampling study's points (:attr:`workbench.store.Sampling.columns`) with its SI
    unit from ``spec``'s family (``""`` when dimensionless, text, or no spec is given)."""
    units = dict.fromkeys(["point", *sampling.columns], "")
    if spec is not None:
        family = FAMILIES[spec.family]
        units |= {f"x.{p.name}": p.unit for p in family.parameters if f"x.{p.name}" in units}
        units |= {f"output.{o.name}": o.unit for o in family.outputs if f"output.{o.name}" in units}
    return units


def write_points_csv(points: Mapping[str, Any], path: str | Path, units: Mapping[str, str]) -> Path:
    """Write a sampling study's points (column name to array, as :meth:`~workbench.store.Store.points`
    reads them) as CSV: the header, a row of SI units, one line per point; floats as ``repr``, NaN and
    None as empty cells."""
    names = list(points)
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        writer.writerow([units.get(name, "") for name in names])
        writer.writerows(map(lambda row: [_cell(v) for v in row], zip(*(points[n].tolist() for n in names))))
    return path


def write_points_parquet(points: Mapping[str, Any], path: str | Path, units: Mapping[str, str]) -> Path:
    """Write a sampling study's points as Parquet: ``point`` and ``feasible`` int64, ``reason`` a string,
    the rest float64 with null for NaN; each field's metadata holds its SI unit under ``b"unit"``."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields, arrays = [], []
    for name, values in points.items():
        if name == "reason":
            array = pa.array(values.tolist(), type=pa.string())
        elif name in ("point", "feasible"):
            array = pa.array(values, type=pa.int64())
        else:
            array = pa.array(values, type=pa.float64(), mask=~np.isfinite(values))
        fields.append(pa.field(name, array.type, metadata={"unit": units.get(name, "")}))
        arrays.append(array)
    path = Path(path)
    pq.write_table(pa.Table.from_arrays(arrays, schema=pa.schema(fields)), path)
    return path


POINT_FORMATS = {"csv": write_points_csv, "parquet": write_points_parquet}
