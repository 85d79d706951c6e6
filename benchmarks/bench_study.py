"""Study wall time with 2 local worker processes vs 1, measured side by side in one run.

The comparison of problems/damper_tuning.toml's [study] (its 5 solvers × 30
seeds, budget from the spec) is run twice into fresh temporary stores: with
``ProcessExecutor(2)`` and with ``ProcessExecutor(1)`` (one spawned worker, so
both pay the same start-up and pickling costs). Prints both wall times and the
speed-up ratio. Run: ``python benchmarks/bench_study.py``.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from workbench import study
from workbench.spec import REPO_ROOT, load_preset, load_spec
from workbench.store import Store


def wall_time(runs: list[study.Run], workers: int, folder: Path) -> float:
    """Seconds to carry out every run of ``runs`` with ``workers`` processes into a new store."""
    with Store(folder / f"workers{workers}.sqlite") as store:
        t0 = time.perf_counter()
        done = study.run_study(runs, store, study.ProcessExecutor(workers))
        elapsed = time.perf_counter() - t0
        assert done == len(runs) == len(store)
    return elapsed


def main() -> None:
    spec = load_spec(REPO_ROOT / "problems" / "damper_tuning.toml")
    assert spec.study is not None
    presets = [load_preset(n).with_budget(spec.study.budget) for n in spec.study.solvers]
    runs = study.plan(spec, presets, spec.study.seeds)
    with tempfile.TemporaryDirectory() as tmp:
        one = wall_time(runs, 1, Path(tmp))
        two = wall_time(runs, 2, Path(tmp))
    print(f"damper_tuning study: {len(presets)} solvers x {len(spec.study.seeds)} seeds = {len(runs)} runs, "
          f"budget {spec.study.budget}, {os.cpu_count()} CPUs")
    print(f"  1 worker : {one:.1f} s")
    print(f"  2 workers: {two:.1f} s")
    print(f"  ratio 1/2 workers: {one / two:.2f}x (2.00x would be perfect scaling)")


if __name__ == "__main__":
    main()
