"""SQLite results store: one row per finished run, keyed by (spec, preset, seed).

The store is a single file in WAL mode, written only by the process that drives
a study, the moment each run finishes; a killed study loses at most the runs in
flight, and re-running it finishes only what is missing.

Faults are typed. :class:`NotAStore` (a :class:`~workbench.spec.SpecError`,
exit code 2 in the CLI): the path is a directory, not SQLite, corrupt, or
another program's database; it is refused before anything is written to it,
so the file stays byte for byte as it was. :class:`StoreError`: SQLite could
not read or write the store (a full disk, an I/O error); each run is one
transaction, so every run stored before the fault is intact.

Beside the runs, table ``provenance`` keeps a :class:`Recipe` per (spec, preset):
the spec's and the preset's TOML texts, the command that ran them, the data files'
hashes and the library versions, so a report can be rebuilt (``workbench report
DIR``) and its runs reproduced. Stores written before it get the (empty) table
when opened; their runs still read and report.

Runs stored before the status ``acceptable`` existed, ``optimal`` with IPOPT's
``Solved_To_Acceptable_Level`` in their certificate, read back as ``acceptable``
(:meth:`workbench.result.Result.from_dict`); the file itself is never rewritten.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from workbench.result import RESULT_FORMAT, ChunkResult, Result
from workbench.spec import SpecError

Key = tuple[str, str, int]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    spec_sha256   TEXT    NOT NULL,
    preset_sha256 TEXT    NOT NULL,
    seed          INTEGER NOT NULL,
    problem       TEXT    NOT NULL,
    solver        TEXT    NOT NULL,
    status        TEXT    NOT NULL,
    finished_at   TEXT    NOT NULL,
    result_json   TEXT    NOT NULL,
    PRIMARY KEY (spec_sha256, preset_sha256, seed)
)
"""
_PROVENANCE = """
CREATE TABLE IF NOT EXISTS provenance (
    spec_sha256      TEXT NOT NULL,
    preset_sha256    TEXT NOT NULL,
    preset_toml      TEXT NOT NULL,
    spec_path        TEXT NOT NULL,
    spec_folder      TEXT NOT NULL,
    spec_toml        TEXT NOT NULL,
    command          TEXT NOT NULL,
    cwd              TEXT NOT NULL,
    environment_json TEXT NOT NULL,
    data_files_json  TEXT NOT NULL,
    recorded_at      TEXT NOT NULL,
    PRIMARY KEY (spec_sha256, preset_sha256)
)
"""
_SAMPLINGS = """
CREATE TABLE IF NOT EXISTS samplings (
    sampling_sha256 TEXT    PRIMARY KEY,
    spec_sha256     TEXT    NOT NULL,
    problem         TEXT    NOT NULL,
    kind            TEXT    NOT NULL,
    settings_json   TEXT    NOT NULL,
    n_points        INTEGER NOT NULL,
    chunk           INTEGER NOT NULL,
    variables_json  TEXT    NOT NULL,
    outputs_json    TEXT    NOT NULL,
    points_table    TEXT    NOT NULL,
    recipe_json     TEXT    NOT NULL,
    recorded_at     TEXT    NOT NULL
)
"""
_CHUNKS = """
CREATE TABLE IF NOT EXISTS sampling_chunks (
    sampling_sha256 TEXT    NOT NULL,
    chunk           INTEGER NOT NULL,
    status          TEXT    NOT NULL,
    n_points        INTEGER NOT NULL,
    wall_time_s     REAL    NOT NULL,
    message         TEXT    NOT NULL,
    finished_at     TEXT    NOT NULL,
    PRIMARY KEY (sampling_sha256, chunk)
)
"""
_COLUMNS = ["spec_sha256", "preset_sha256", "seed", "problem", "solver", "status", "finished_at",
            "result_json"]
_LEFT_ALONE = ("a results store is a SQLite file written by workbench; this one is left as it is: "
               "move it away or choose another output directory")


@dataclass(frozen=True)
class DataFile:
    """A data file a spec names: its parameter, its path (relative when possible) and content hash."""

    parameter: str
    path: str
    sha256: str


@dataclass(frozen=True)
class Recipe:
    """What rebuilds a study's report and reproduces its runs (one per spec in a store).

    Attributes
    ----------
    spec_sha256
        The spec's hash, as it keys the runs.
    spec_path
        The spec file as named then: relative to ``cwd`` when it lay below it, else absolute.
    spec_folder
        The absolute folder the spec was read from; its data-file parameters resolve there.
    spec_toml
        The spec file's text.
    presets
        Preset sha256 to the preset's TOML text (budget and options as run), in the study's order.
    command
        The command line (``workbench compare ...``) or the Python call that ran the study.
    cwd
        The working directory it ran in.
    environment
        Library name to version (Python, NumPy, ..., platform), as
        :func:`workbench.report.provenance.environment` gives them.
    data_files
        The spec's data files with their sha256.
    """

    spec_sha256: str
    spec_path: str
    spec_folder: str
    spec_toml: str
    presets: dict[str, str]
    command: str
    cwd: str
    environment: dict[str, str] = field(default_factory=dict)
    data_files: tuple[DataFile, ...] = ()


@dataclass(frozen=True)
class Sampling:
    """A sampling study in a store: ``n_points`` points over ``variables`` evaluated on a spec in chunks
    of ``chunk``, each point's ``outputs`` kept in the SQL table ``points_table`` (one row per point:
    ``point``, ``x.NAME`` per variable, ``output.NAME`` per output, ``violation``, ``feasible``,
    ``reason``), so it can be queried with plain SQL.

    ``kind`` names the study (``"doe"``), ``settings`` how its points were made (the design, its size
    and seed), ``recipe`` the spec text and command that ran it (no presets)."""

    sha256: str
    spec_sha256: str
    problem: str
    kind: str
    settings: dict[str, Any]
    n_points: int
    chunk: int
    variables: tuple[str, ...]
    outputs: tuple[str, ...]
    recipe: Recipe

    @property
    def points_table(self) -> str:
        return f"points_{self.sha256[:16]}"

    @property
    def n_chunks(self) -> int:
        return -(-self.n_points // self.chunk)

    @property
    def columns(self) -> list[str]:
        """The points table's value columns, in order."""
        return [*(f"x.{v}" for v in self.variables), *(f"output.{o}" for o in self.outputs),
                "violation", "feasible", "reason"]


def _quoted(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


class NotAStore(SpecError):
    """The path holds something other than a results store; nothing was written to it."""

    def __init__(self, path: Path, what: str):
        super().__init__(path, "", f"{what}; {_LEFT_ALONE}")


class StoreError(RuntimeError):
    """SQLite could not read or write the store (a full disk, an I/O error)."""


class Store:
    """Finished runs in ``path`` (created on first use).

    Raises
    ------
    NotAStore
        ``path`` is a directory, not SQLite, corrupt, or another program's database.
    StoreError
        From any method: SQLite could not read or write the file.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if self.path.is_dir():
            raise NotAStore(self.path, "is a directory")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._faults("open the results store"):
            self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            try:
                self._refuse_strangers()
                self._refuse_other_formats()
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=NORMAL")
                self._db.execute(_SCHEMA)
                self._db.execute(_PROVENANCE)
                self._db.execute(_SAMPLINGS)
                self._db.execute(_CHUNKS)
            except BaseException:
                self._db.close()
                raise

    def _refuse_strangers(self) -> None:
        """Raise NotAStore unless the file is empty or a sound store; reads only."""
        check = self._db.execute("PRAGMA quick_check").fetchall()
        if check != [("ok",)]:
            raise NotAStore(self.path, f"corrupt ({check[0][0]})")
        tables = [name for (name,) in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")]
        columns = [row[1] for row in self._db.execute("PRAGMA table_info(runs)")]
        if tables and columns != _COLUMNS:
            raise NotAStore(self.path, f"a SQLite database of something else (tables: {', '.join(tables)})")

    def _refuse_other_formats(self) -> None:
        """Raise NotAStore if the stored results are in another format than this version reads; mark a new
        (empty) store with :data:`~workbench.result.RESULT_FORMAT`. Reads only, except for an empty store."""
        version = int(self._db.execute("PRAGMA user_version").fetchone()[0])
        stored = bool(self._db.execute("SELECT name FROM sqlite_master WHERE name = 'runs'").fetchall()) and \
            bool(self._db.execute("SELECT 1 FROM runs LIMIT 1").fetchall())
        if not stored:
            self._db.execute(f"PRAGMA user_version = {RESULT_FORMAT}")
            return
        found = version or 1  # stores written before the format was recorded hold format 1
        if found != RESULT_FORMAT:
            age = "an older" if found < RESULT_FORMAT else "a newer"
            raise NotAStore(self.path, f"holds runs in result format {found}, written by {age} workbench "
                                       f"(this version reads format {RESULT_FORMAT}); its runs are kept as "
                                       "they are")

    @contextmanager
    def _faults(self, doing: str) -> Iterator[None]:
        """SQLite's errors as ours: a damaged file is NotAStore, anything else StoreError."""
        try:
            yield
        except sqlite3.DatabaseError as exc:
            if (exc.sqlite_errorname or "").startswith(("SQLITE_NOTADB", "SQLITE_CORRUPT")):
                raise NotAStore(self.path, f"unreadable as a results store ({exc})") from exc
            raise StoreError(f"{self.path}: cannot {doing} ({exc})") from exc

    def add(self, result: Result) -> bool:
        """Store ``result``; False (and nothing written) if its key is already stored."""
        with self._faults("store a run"):
            cur = self._db.execute(
                "INSERT OR IGNORE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (result.spec_sha256, result.preset_sha256, result.seed, result.problem, result.solver,
                 result.status, datetime.now(UTC).isoformat(timespec="seconds"), result.to_json(None)))
        return cur.rowcount == 1

    def record(self, recipe: Recipe) -> None:
        """Store ``recipe`` for each of its presets (one transaction), replacing what the same spec and
        preset had: the latest command that ran them is the one shown."""
        now = datetime.now(UTC).isoformat(timespec="seconds")
        spec = (recipe.spec_path, recipe.spec_folder, recipe.spec_toml, recipe.command, recipe.cwd,
                json.dumps(recipe.environment), json.dumps([vars(f) for f in recipe.data_files]), now)
        with self._faults("store the study's provenance"):
            self._db.execute("BEGIN")
            try:
                self._db.executemany(f"INSERT OR REPLACE INTO provenance VALUES ({', '.join('?' * 11)})",
                                     [(recipe.spec_sha256, sha, toml, *spec)
                                      for sha, toml in recipe.presets.items()])
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")
            self._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")  # into the main file: the runs get the log

    def recipe(self, spec_sha256: str | None = None) -> Recipe | None:
        """The recipe of ``spec_sha256`` (default: the spec recorded last), its presets those recorded
        for it; the command, versions and data files of the latest record. None: nothing recorded
        (a store written before provenance was kept)."""
        with self._faults("read the results store"):
            if spec_sha256 is None:
                row = self._db.execute("SELECT spec_sha256 FROM provenance ORDER BY rowid DESC "
                                       "LIMIT 1").fetchone()
                if row is None:
                    return None
                spec_sha256 = row[0]
            rows = self._db.execute("SELECT * FROM provenance WHERE spec_sha256 = ? ORDER BY rowid",
                                    (spec_sha256,)).fetchall()
        if not rows:
            return None
        latest = rows[-1]  # INSERT OR REPLACE gives a replaced row a new rowid
        return Recipe(spec_sha256=spec_sha256, spec_path=latest[3], spec_folder=latest[4],
                      spec_toml=latest[5], presets={r[1]: r[2] for r in rows}, command=latest[6],
                      cwd=latest[7], environment=json.loads(latest[8]),
                      data_files=tuple(DataFile(**f) for f in json.loads(latest[9])))

    # ----------------------------------------------------------- samplings
    def begin_sampling(self, sampling: Sampling) -> Sampling:
        """Record ``sampling`` and create its points table, unless it is stored already; the stored
        record (its chunk size, so a resumed study keeps the chunks it had)."""
        declared = ", ".join([*(f"{_quoted(c)} REAL" for c in sampling.columns[:-2]),
                              '"feasible" INTEGER NOT NULL', '"reason" TEXT'])
        recipe = json.dumps({**vars(sampling.recipe),
                             "data_files": [vars(f) for f in sampling.recipe.data_files]})
        with self._faults("record a sampling study"):
            self._db.execute("BEGIN")
            try:
                self._db.execute(
                    f"INSERT OR IGNORE INTO samplings VALUES ({', '.join('?' * 12)})",
                    (sampling.sha256, sampling.spec_sha256, sampling.problem, sampling.kind,
                     json.dumps(sampling.settings), sampling.n_points, sampling.chunk,
                     json.dumps(sampling.variables), json.dumps(sampling.outputs), sampling.points_table,
                     recipe, datetime.now(UTC).isoformat(timespec="seconds")))
                self._db.execute(f"CREATE TABLE IF NOT EXISTS {sampling.points_table} "
                                 f"(point INTEGER PRIMARY KEY, {declared})")
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")
        stored = self.sampling(sampling.sha256)
        assert stored is not None
        return stored

    def add_chunk(self, chunk: ChunkResult) -> None:
        """Store a chunk's points and its status in one transaction (a failed chunk: its status only;
        a chunk that failed before and succeeds now replaces its status)."""
        sampling = self.sampling(chunk.sampling_sha256)
        if sampling is None:
            raise ValueError(f"no sampling study {chunk.sampling_sha256[:12]} in {self.path}")
        rows: list[tuple[Any, ...]] = []
        if chunk.status == "ok":
            values = [np.arange(chunk.start, chunk.start + chunk.n), *chunk.points.T,
                      *(chunk.outputs[o] for o in sampling.outputs), chunk.violation, chunk.violation <= 0]
            columns = [v.tolist() for v in values]
            columns[-1] = [int(b) for b in columns[-1]]
            rows = list(zip(*columns, chunk.reasons))
        now = datetime.now(UTC).isoformat(timespec="seconds")
        with self._faults("store a chunk of points"):
            self._db.execute("BEGIN")
            try:
                if rows:
                    self._db.executemany(f"INSERT OR REPLACE INTO {sampling.points_table} VALUES "
                                         f"({', '.join('?' * len(rows[0]))})", rows)
                self._db.execute("INSERT OR REPLACE INTO sampling_chunks VALUES (?, ?, ?, ?, ?, ?, ?)",
                                 (chunk.sampling_sha256, chunk.index, chunk.status, chunk.n,
                                  chunk.wall_time_s, chunk.message, now))
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    def sampling(self, sha256: str) -> Sampling | None:
        """The sampling study stored under ``sha256``, or None."""
        found = [s for s in self.samplings() if s.sha256 == sha256]
        return found[0] if found else None

    def samplings(self, spec_sha256: str | None = None) -> list[Sampling]:
        """The sampling studies stored, oldest first, optionally of one spec."""
        sql, args = "SELECT * FROM samplings", ()
        if spec_sha256:
            sql, args = sql + " WHERE spec_sha256 = ?", (spec_sha256,)
        with self._faults("read the results store"):
            rows = self._db.execute(sql + " ORDER BY rowid", args).fetchall()
        out = []
        for r in rows:
            recipe = json.loads(r[10])
            recipe["data_files"] = tuple(DataFile(**f) for f in recipe["data_files"])
            out.append(Sampling(sha256=r[0], spec_sha256=r[1], problem=r[2], kind=r[3],
                                settings=json.loads(r[4]), n_points=int(r[5]), chunk=int(r[6]),
                                variables=tuple(json.loads(r[7])), outputs=tuple(json.loads(r[8])),
                                recipe=Recipe(**recipe)))
        return out

    def chunks(self, sha256: str) -> dict[int, str]:
        """Chunk index to its status (``ok``, ``failed``) for the chunks of a sampling study stored so far."""
        with self._faults("read the results store"):
            rows = self._db.execute("SELECT chunk, status FROM sampling_chunks WHERE sampling_sha256 = ?",
                                    (sha256,)).fetchall()
        return {int(c): s for c, s in rows}

    def chunk_messages(self, sha256: str) -> dict[int, str]:
        """Chunk index to the message of each failed chunk of a sampling study."""
        with self._faults("read the results store"):
            rows = self._db.execute("SELECT chunk, message FROM sampling_chunks WHERE sampling_sha256 = ? "
                                    "AND status = 'failed'", (sha256,)).fetchall()
        return {int(c): m for c, m in rows}

    def points(self, sampling: Sampling, columns: list[str] | None = None) -> dict[str, np.ndarray]:
        """The stored points of a sampling study, ordered by point: ``point`` and each of ``columns``
        (default all, :attr:`Sampling.columns`) as an array (NaN for a missing value; ``reason`` as an
        object array of strings and None)."""
        wanted = ["point", *(columns if columns is not None else sampling.columns)]
        unknown = sorted(set(wanted) - {"point", *sampling.columns})
        if unknown:
            raise ValueError(f"no column {', '.join(unknown)} in sampling {sampling.sha256[:12]}; "
                             f"allowed: {', '.join(sampling.columns)}")
        with self._faults("read the results store"):
            rows = self._db.execute(f"SELECT {', '.join(map(_quoted, wanted))} FROM {sampling.points_table} "
                                    "ORDER BY point").fetchall()
        out: dict[str, np.ndarray] = {}
        for j, name in enumerate(wanted):
            column = [r[j] for r in rows]
            if name == "reason":
                out[name] = np.array(column, dtype=object)
            elif name in ("point", "feasible"):
                out[name] = np.array(column, dtype=np.int64)
            else:
                out[name] = np.array(column, dtype=float)
        return out

    def keys(self, spec_sha256: str | None = None) -> set[Key]:
        sql, args = "SELECT spec_sha256, preset_sha256, seed FROM runs", ()
        if spec_sha256:
            sql, args = sql + " WHERE spec_sha256 = ?", (spec_sha256,)
        with self._faults("read the results store"):
            return {(a, b, int(c)) for a, b, c in self._db.execute(sql, args)}

    def results(self, spec_sha256: str | None = None,
                preset_sha256s: list[str] | None = None) -> list[Result]:
        """Stored results, ordered by solver then seed, optionally filtered."""
        sql, args = "SELECT result_json FROM runs WHERE 1=1", []
        if spec_sha256:
            sql += " AND spec_sha256 = ?"
            args.append(spec_sha256)
        if preset_sha256s is not None:
            sql += f" AND preset_sha256 IN ({','.join('?' * len(preset_sha256s))})"
            args.extend(preset_sha256s)
        with self._faults("read the results store"):
            rows = self._db.execute(sql + " ORDER BY solver, seed", args).fetchall()
        return [Result.from_json(r[0]) for r in rows]

    def __len__(self) -> int:
        with self._faults("read the results store"):
            return int(self._db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
