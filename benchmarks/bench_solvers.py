"""Gradient NLP vs metaheuristics on each spec's study, measured side by side in one run.

For every spec given (default: every ``problems/tractive_efficiency_*.toml``,
``problems/tractor_*.toml`` and ``problems/damper_tuning.toml``), runs each
solver of its ``[study]`` over 30 seeds at the study's budget (2 local worker
processes), then prints per solver: the best and median objective, the median
evaluations and wall time to reach the best known value (within 1e-6 and 1e-4
relative, or the fraction that never did), IPOPT's gap to the best of all runs,
and for each other solver its evaluation ratio to IPOPT and the relative gap of
its best run to IPOPT's best.
Goal (traction issue): IPOPT within 1e-6 of the best of all runs using at most
1/20 of the evaluations. Run: ``python benchmarks/bench_solvers.py [SPEC ...]``.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
from pathlib import Path

from workbench import study
from workbench.report.statistics import best_known, evaluations_to_target, objective_value
from workbench.spec import load_preset, load_spec
from workbench.store import Store

ROOT = Path(__file__).resolve().parent.parent
SEEDS = range(30)


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _fmt(v: float | None, spec: str = ".4g") -> str:
    return "never" if v is None else format(v, spec)


def bench(path: Path) -> None:
    spec = load_spec(path)
    if spec.study is None or len(spec.objectives) != 1:
        return
    problem = spec.build()
    presets = [load_preset(n).with_budget(spec.study.budget) for n in spec.study.solvers]
    with tempfile.TemporaryDirectory() as tmp, Store(Path(tmp) / "r.sqlite") as store:
        study.run_study(study.plan(spec, presets, SEEDS), store, study.ProcessExecutor(2))
        results = store.results(spec.sha256)
    best = best_known(problem, results)
    sense = problem.objectives[0].sense
    print(f"{spec.name}: {problem.objectives[0].name} ({sense}), best known {best:.10g}, "
          f"{len(SEEDS)} seeds, budget {spec.study.budget}")
    print(f"  {'solver':<8}{'ok':>6}{'best':>16}{'median':>16}{'evals→1e-6':>12}{'evals→1e-4':>12}"
          f"{'evals used':>12}{'time (s)':>10}")
    medians, bests = {}, {}
    for preset in presets:
        runs = [r for r in results if r.solver == preset.name]
        values = [v for r in runs if (v := objective_value(problem, r)) is not None]
        hit6 = [e for r in runs if (e := evaluations_to_target(r, best, sense, 1e-6)) is not None]
        hit4 = [e for r in runs if (e := evaluations_to_target(r, best, sense, 1e-4)) is not None]
        used = _median([r.n_evaluations for r in runs])
        medians[preset.name] = (used, _median(values))
        ok = f"{len(values)}/{len(runs)}"
        best_v = (min if sense == "min" else max)(values) if values else None
        bests[preset.name] = best_v
        print(f"  {preset.name:<8}{ok:>6}{_fmt(best_v, '.10g'):>16}{_fmt(_median(values), '.10g'):>16}"
              f"{_fmt(_median(hit6), '.0f'):>12}{_fmt(_median(hit4), '.0f'):>12}{_fmt(used, '.0f'):>12}"
              f"{_fmt(_median([r.wall_time_s for r in runs]), '.3f'):>10}"
              + (f"   ({len(hit6)}/{len(runs)} reached 1e-6)" if len(hit6) < len(runs) else ""))
    gradient = [p.name for p in presets if p.algorithm == "casadi.ipopt"]
    for name in gradient:
        runs = [r for r in results if r.solver == name]
        values = [v for r in runs if (v := objective_value(problem, r)) is not None]
        if not values:
            print(f"  {name}: no feasible run")
            continue
        own = (min if sense == "min" else max)(values)
        gap = abs(own - best) / max(abs(best), 1e-300)
        for other, (used, _) in medians.items():
            if other != name and used and bests[other] is not None:
                rel = (bests[other] - own) / max(abs(own), 1e-300) * (1 if sense == "min" else -1)
                print(f"  {name} vs {other}: median evaluations {medians[name][0]:.0f} / {used:.0f} = "
                      f"1/{used / medians[name][0]:.1f}; best of {len(SEEDS)} {other} runs is "
                      f"{rel:+.2e} relative to {name}'s best (positive: worse)")
        print(f"  {name} gap to the best of all runs: {gap:.2e} (goal <= 1e-6, evaluations <= 1/20)")
    print()


def main(argv: list[str]) -> None:
    paths = [Path(a) for a in argv] or sorted(
        [*ROOT.glob("problems/tractive_efficiency_*.toml"), *ROOT.glob("problems/tractor_*.toml"),
         ROOT / "problems" / "damper_tuning.toml"])
    for path in paths:
        bench(path)


if __name__ == "__main__":
    main(sys.argv[1:])
