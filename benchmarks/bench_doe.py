"""Design-of-experiments throughput: the chunked, stored study against the per-point loop a user would
write, and a 2^20-point Sobol' study on two worker processes.

Run as ``python benchmarks/bench_doe.py [--largest 1048576]``. For each size n (1e3 … 1e6 points of
a Latin hypercube on ``tractor_ballast_drawbar``, a cheap closed-form family, and 1e3 … 1e4 on
``damper_tuning``, an exact spectral ride model):

- **study**: ``workbench.sampling.doe`` into a fresh store, serially in this process: every point
  evaluated in vectorised chunks of 8192 through ``Problem.evaluate`` and written to SQLite;
- **loop**: ``Problem.evaluate`` called on one point at a time, nothing stored (the naive way), timed
  on the first ``min(n, 2000)`` points of the same design, its rate taken as the loop's;

side by side in one run, and prints both rates in points/s with their ratio, the rate of the
vectorised evaluation alone (the same chunks, nothing stored: what SQLite's insert of every point
costs shows as the difference), the store's bytes per point and the in-memory bytes per point read
back. The smallest study includes the fixed cost of a study's start (its recorded environment).
Then the ``--largest`` Sobol' study (a power of two) runs on two local worker processes
(``ProcessExecutor(2)``) and a plain-SQL query of its store (the feasible count and the best
feasible drawbar pull) is timed.

Goal (issue 13): the stored study at least 10x the loop's rate at 1e5 points on the cheap family (the
study writes every point to SQLite, about 10 µs a point, which bounds it: the evaluation alone is
hundreds of times the loop), and the 2^20-point study done on 2 cores with its store queryable in
under a second.
"""

from __future__ import annotations

import argparse
import sqlite3
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from workbench import sampling
from workbench.spec import load_spec
from workbench.study import ProcessExecutor

GOAL_RATIO = 10.0
LOOP_POINTS = 2000


def _spec(name: str, n: int, design: str = "latin_hypercube"):
    spec = load_spec(name)
    doe = replace(spec.doe, design=design, points=n, levels=(), file=None, seed=0)
    return replace(spec, doe=doe)


def _loop_rate(spec, points: np.ndarray) -> float:
    problem = spec.build()
    rows = points[:LOOP_POINTS]
    started = time.perf_counter()
    for row in rows:
        problem.evaluate(row[None, :])
    return len(rows) / (time.perf_counter() - started)


def _evaluate_rate(spec, n: int) -> float:
    """Points/s of the vectorised evaluation alone: the study's chunks, nothing stored."""
    points = sampling.doe_points(spec)
    started = time.perf_counter()
    for chunk in points.chunks(points.chunk):
        sampling.evaluate_chunk(chunk)
    return n / (time.perf_counter() - started)


def _study(spec, folder: Path, executor=None) -> tuple[float, sampling.Sampled, Path]:
    store = folder / f"{spec.name}-{spec.doe.points}-{spec.doe.design}.sqlite"
    started = time.perf_counter()
    out = sampling.doe(spec, store, executor)
    return time.perf_counter() - started, out, store


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--largest", type=int, default=2 ** 20,
                    help="points of the Sobol' study (a power of two)")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cases = [("tractor_ballast_drawbar", n) for n in (1_000, 10_000, 100_000, 1_000_000)]
        cases += [("damper_tuning", n) for n in (1_000, 10_000)]
        for name, n in cases:
            spec = _spec(name, n)
            seconds, out, store = _study(spec, folder)
            X = np.column_stack([out.points[f"x.{v.name}"] for v in spec.variables])
            loop = _loop_rate(spec, X)
            alone = _evaluate_rate(spec, n)
            memory = sum(a.nbytes for k, a in out.points.items() if k != "reason") + 8 * n  # + reason refs
            rows.append((name, n, n / seconds, loop, alone, store.stat().st_size / n, memory / n))
        print(f"{'family':<26}{'points':>10}{'study (pt/s)':>15}{'loop (pt/s)':>14}{'ratio':>8}"
              f"{'evaluate only':>15}{'ratio':>8}{'store B/pt':>12}{'memory B/pt':>13}")
        for name, n, study, loop, alone, disk, memory in rows:
            print(f"{name:<26}{n:>10,}{study:>15,.0f}{loop:>14,.0f}{study / loop:>7.0f}x{alone:>15,.0f}"
                  f"{alone / loop:>7.0f}x{disk:>12.0f}{memory:>13.0f}")
        at_1e5 = next(r for r in rows if r[0] == "tractor_ballast_drawbar" and r[1] == 100_000)
        ratio = at_1e5[2] / at_1e5[3]
        print(f"goal: study >= {GOAL_RATIO:g}x the loop at 1e5 points (tractor_ballast_drawbar): "
              f"{ratio:.0f}x {'met' if ratio >= GOAL_RATIO else 'NOT met'}")

        spec = _spec("tractor_ballast_drawbar", args.largest, design="sobol")
        seconds, out, store = _study(spec, folder, ProcessExecutor(2))
        started = time.perf_counter()
        with sqlite3.connect(store) as db:
            table = out.sampling.points_table
            feasible, best = db.execute(f'SELECT COUNT(*), MAX("output.drawbar_pull") FROM {table} '
                                        "WHERE feasible = 1").fetchone()
        query = time.perf_counter() - started
        print(f"Sobol' study of {args.largest:,} points on 2 worker processes: {seconds:.1f} s "
              f"({args.largest / seconds:,.0f} points/s), store {store.stat().st_size / 2**20:.0f} MiB, "
              f"{out.sampling.n_chunks} chunks; SQL query (feasible count {feasible:,}, best pull "
              f"{best:,.1f} N) in {query:.2f} s: {'met' if query < 1.0 else 'NOT met'}")
    return 0 if ratio >= GOAL_RATIO else 1


if __name__ == "__main__":
    raise SystemExit(main())
