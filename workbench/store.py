"""SQLite results store: one row per finished run, keyed by (spec, preset, seed).

The store is a single file in WAL mode, written only by the process that drives
a study, the moment each run finishes; a killed study loses at most the runs in
flight, and re-running it finishes only what is missing.
"""

from __future__ import annotations

import sqlite3
from datetime import UTC, datetime
from pathlib import Path

from workbench.result import Result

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


class Store:
    """Finished runs in ``path`` (created on first use)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.execute(_SCHEMA)

    def add(self, result: Result) -> bool:
        """Store ``result``; False (and nothing written) if its key is already stored."""
        cur = self._db.execute(
            "INSERT OR IGNORE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (result.spec_sha256, result.preset_sha256, result.seed, result.problem, result.solver,
             result.status, datetime.now(UTC).isoformat(timespec="seconds"), result.to_json(None)))
        return cur.rowcount == 1

    def keys(self, spec_sha256: str | None = None) -> set[Key]:
        sql, args = "SELECT spec_sha256, preset_sha256, seed FROM runs", ()
        if spec_sha256:
            sql, args = sql + " WHERE spec_sha256 = ?", (spec_sha256,)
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
        rows = self._db.execute(sql + " ORDER BY solver, seed", args)
        return [Result.from_json(r[0]) for r in rows]

    def __len__(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
