"""Structured certificates: what a solver proves about its point, laid out for reading.

A run's certificate (``Result.certificate`` and ``Design.summary()``) is plain JSON data: numbers,
strings, lists and mappings at any depth. :func:`structure` turns each value into one node the
templates' ``value`` macro draws by its ``kind``:

``"scalar"``
    A number, string, boolean or None, written as the report writes numbers.
``"list"``
    A short list (at most :data:`SHORT_LIST` values, or one of mixed things), written inline.
``"mapping"``
    A mapping: a key/value table.
``"records"``
    A list of mappings with the same keys (the per-iteration rows of a D–K iteration): one table,
    its keys as the header row; longer than :data:`RECORD_ROWS` rows, folded.
``"numbers"``
    A numeric list longer than :data:`SHORT_LIST` or a 2-D numeric array: a small matrix table, or,
    with more than :data:`SHOWN_NUMBERS` values, a summary (length or shape, min, max, first, last)
    above the folded table, so a page never shows a wall of hundreds of numbers.

Examples
--------
>>> structure([0.1, 0.2]).kind, structure(list(range(300))).kind, structure([{"a": 1}, {"a": 2}]).kind
('list', 'numbers', 'records')
>>> n = structure([float(i) for i in range(300)]); n.folded, n.shape, n.minimum, n.last
(True, (300,), 0.0, 299.0)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any, ClassVar

import numpy as np

from workbench.result import Result

SHORT_LIST = 8  # a numeric list of at most this many values is written inline
SHOWN_NUMBERS = 64  # a numeric table of more values than this is summarised, its table folded
ROW_LENGTH = 10  # values per row of a long 1-D list's table
RECORD_ROWS = 12  # a table of records with more rows than this is folded under its summary line


@dataclass(frozen=True)
class Scalar:
    """A number, string, boolean or None."""

    kind: ClassVar[str] = "scalar"
    value: Any


@dataclass(frozen=True)
class Items:
    """A short list of nodes, written inline."""

    kind: ClassVar[str] = "list"
    elements: tuple[Node, ...]


@dataclass(frozen=True)
class Entries:
    """A mapping: (key, node) pairs in the mapping's order."""

    kind: ClassVar[str] = "mapping"
    entries: tuple[tuple[str, Node], ...]


@dataclass(frozen=True)
class Records:
    """Mappings with the same keys: ``header`` (the keys) and one row of nodes per mapping."""

    kind: ClassVar[str] = "records"
    header: tuple[str, ...]
    rows: tuple[tuple[Node, ...], ...]

    @property
    def folded(self) -> bool:
        return len(self.rows) > RECORD_ROWS


@dataclass(frozen=True)
class Numbers:
    """A numeric list or 2-D array as a table: ``cells[i][j]`` in row ``row_labels[i]``, column
    ``column_labels[j]`` (a 1-D list is laid out :data:`ROW_LENGTH` values a row, the row labelled by
    its first index); ``shape`` is the data's own, ``minimum``/``maximum`` over its finite values and
    ``first``/``last`` its first and last values (in reading order)."""

    kind: ClassVar[str] = "numbers"
    shape: tuple[int, ...]
    row_labels: tuple[str, ...]
    column_labels: tuple[str, ...]
    cells: tuple[tuple[float | None, ...], ...]
    minimum: float | None
    maximum: float | None
    first: float | None
    last: float | None

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def folded(self) -> bool:
        """Whether the page shows the summary and folds the table (more than :data:`SHOWN_NUMBERS`)."""
        return self.size > SHOWN_NUMBERS


Node = Scalar | Items | Entries | Records | Numbers


def entries(result: Result) -> list[dict[str, Any]]:
    """A run's certificate table: ``{"name", "value"}`` per entry of its certificate and, for a
    controller design, of :meth:`Design.summary`, each value a :func:`structure` node."""
    summary = result.design.summary() if result.design is not None else {}
    return [{"name": k, "value": structure(v)} for k, v in (result.certificate | summary).items()]


def structure(value: Any) -> Node:
    """The node that shows ``value`` (see the module docstring); NumPy arrays count as lists."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, Mapping):
        return Entries(tuple((str(k), structure(v)) for k, v in value.items()))
    if isinstance(value, str) or not isinstance(value, Sequence):
        return Scalar(value.item() if isinstance(value, np.generic) else value)
    values = list(value)
    if values and all(_numeric(v) for v in values) and len(values) > SHORT_LIST:
        return _series(values)
    if values and all(isinstance(v, Sequence) and not isinstance(v, str) for v in values):
        rows = [list(v) for v in values]
        width = len(rows[0])
        if width and all(len(r) == width and all(_numeric(x) for x in r) for r in rows):
            return _matrix(rows)
    if len(values) > 1 and all(isinstance(v, Mapping) for v in values):
        header = tuple(str(k) for k in values[0])
        if all(tuple(str(k) for k in v) == header for v in values):
            return Records(header, tuple(tuple(structure(x) for x in v.values()) for v in values))
    return Items(tuple(structure(v) for v in values))


# ------------------------------------------------------------------- helpers
def _numeric(value: Any) -> bool:
    """A number (booleans are not) or None (an undefined entry of a numeric array)."""
    return value is None or (isinstance(value, Real) and not isinstance(value, bool))


def _float(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _summary(flat: Sequence[float | None]) -> tuple[float | None, ...]:
    finite = [float(v) for v in flat if v is not None and math.isfinite(v)]
    return (min(finite, default=None), max(finite, default=None), _float(flat[0]), _float(flat[-1]))


def _series(values: Sequence[float | None]) -> Numbers:
    """A 1-D list: :data:`ROW_LENGTH` values a row (fewer: one row), rows labelled by first index."""
    width = min(ROW_LENGTH, len(values))
    starts = range(0, len(values), width)
    cells = tuple(tuple(_float(v) for v in values[i:i + width]) for i in starts)  # the last row may be short
    return Numbers((len(values),), tuple(str(i) for i in starts), tuple(f"+{j}" for j in range(width)),
                   cells, *_summary(values))


def _matrix(rows: Sequence[Sequence[float | None]]) -> Numbers:
    """A 2-D array: one table row per row, rows and columns labelled by index."""
    flat = [v for r in rows for v in r]
    return Numbers((len(rows), len(rows[0])), tuple(str(i) for i in range(len(rows))),
                   tuple(str(j) for j in range(len(rows[0]))),
                   tuple(tuple(_float(v) for v in r) for r in rows), *_summary(flat))
