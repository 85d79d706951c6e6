"""``workbench``: list, validate, evaluate, run and compare problem specs.

Exit codes: 0 success, 2 bad input (one line on stderr: file, key path, what is
wrong, what is allowed), 1 a failure of the run itself, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from workbench import __version__
from workbench.solvers import SolverPreset
from workbench.spec import (
    REPO_ROOT,
    Spec,
    SpecError,
    check_preset,
    did_you_mean,
    load_preset,
    load_spec,
    resolve,
    to_si,
)

DEFAULT_SOLVER = "ipopt"


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage mistake in one line and exits 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: {message} (see '{self.prog} --help')\n")


# ------------------------------------------------------------------ helpers
def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return "" if value is None else str(value)


def _table(title: str, header: Sequence[str], rows: list[Sequence[Any]]) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    table = Table(title=escape(title), title_justify="left")
    for h in header:
        table.add_column(escape(h))
    for row in rows:
        table.add_row(*(escape(_fmt(v)) for v in row))
    Console(width=120).print(table)


def _specs_in(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.toml"))


def _report_dir(spec: Spec, out: str | None, *sub: str) -> Path:
    return Path(out) if out else Path("reports", spec.name, *sub)


def _presets(spec: Spec, names: list[str]) -> list[SolverPreset]:
    """The named presets with the study's budget, checked against the problem's objectives."""
    from workbench.solvers import ALGORITHMS, resolve_options
    from workbench.solvers.base import PRECHECKS

    budget = spec.study.budget if spec.study else None
    presets = [load_preset(n).with_budget(budget) for n in names]
    for p in presets:
        check_preset(p, spec.path, "study.budget")
        if len(spec.objectives) > 1 and not ALGORITHMS[p.algorithm][2]:
            raise SpecError(spec.path, "study.solvers", f"solver {p.name!r} ({p.algorithm}) is "
                            f"single-objective; this spec has {len(spec.objectives)} objectives")
        if p.algorithm in PRECHECKS:
            try:
                PRECHECKS[p.algorithm](spec.build(), resolve_options(p))
            except ValueError as exc:
                raise SpecError(resolve(p.name, "solvers"), "options", str(exc)) from None
    return presets


# ------------------------------------------------------------------ commands
def cmd_list(args: argparse.Namespace) -> int:
    from workbench.problems import FAMILIES
    from workbench.solvers import ALGORITHMS

    if args.family:
        if args.family not in FAMILIES:
            raise SpecError("list", args.family, f"no problem family of that name; "
                                                 f"{did_you_mean(args.family, FAMILIES)}")
        return _describe_family(FAMILIES[args.family])
    rows = []
    for base in dict.fromkeys((Path.cwd(), REPO_ROOT)):
        for path in _specs_in(base / "problems"):
            spec = load_spec(path)
            rows.append(("spec", spec.name, spec.title or spec.description,
                         "study" if spec.study else ""))
        for path in _specs_in(base / "solvers"):
            p = load_preset(path)
            rows.append(("solver", p.name, p.description, p.algorithm))
    rows += [("family", f.name, f.description, f.equations) for f in FAMILIES.values()]
    rows += [("algorithm", name, desc, "multi-objective" if multi else "")
             for name, (_, desc, multi) in ALGORITHMS.items()]
    unique = list(dict.fromkeys(rows))
    for kind, name, desc, extra in unique:
        print(f"{kind:<10} {name:<28} {desc}" + (f"  [{extra}]" if extra else ""))
    return 0


def _describe_family(family: type) -> int:
    """A family's parameters (the spec's [parameters] / [variables] keys) and outputs."""
    print(f"{family.name}: {family.description}\n{family.equations}")
    _table("parameters ([parameters] values or [variables] names)",
           ["name", "default", "unit", "description"],
           [(p.name, p.default, p.unit, p.description + (f" (one of {', '.join(p.choices)})"
                                                         if p.choices else ""))
            for p in family.parameters])
    _table("outputs ([objectives] and [constraints] names)", ["name", "unit", "description"],
           [(o.name, o.unit, o.description) for o in family.outputs])
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    spec = load_spec(args.spec)
    problem = spec.build()
    if spec.study:
        _presets(spec, spec.study.solvers)
    print(f"{spec.path}: ok — {spec.family}, {problem.n_var} variables, {problem.n_obj} objective(s), "
          f"{len(spec.constraints)} constraint(s); spec sha256 {spec.sha256[:12]}")
    return 0


def _point(spec: Spec, settings: list[str]) -> dict[str, float]:
    given: dict[str, float] = {}
    names = {v.name: v for v in spec.variables}
    for item in settings:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise SpecError("--set", item, "expected NAME=VALUE, e.g. --set damping='2000 N*s/m'")
        if name not in names:
            raise SpecError("--set", name, f"not a decision variable of {spec.name}; "
                                           f"{did_you_mean(name, names)}")
        raw: Any = value.strip()
        try:
            raw = float(raw)
        except ValueError:
            pass
        given[name] = to_si(raw, names[name].unit, "--set", name)
    for name, v in names.items():
        if name not in given:
            if v.baseline is None:
                raise SpecError("--set", name, "no value given and the spec has no baseline for it")
            given[name] = v.baseline
    return given


def cmd_evaluate(args: argparse.Namespace) -> int:
    spec = load_spec(args.spec)
    problem = spec.build()
    x = _point(spec, args.set or [])
    ev = problem.evaluate_point(x)
    out = {
        "problem": spec.name, "spec_sha256": spec.sha256, "x": x,
        "in_domain": bool(ev.domain[0] <= 0), "reason": ev.reasons[0],
        "objectives": {o.name: float(ev.F[0, j]) for j, o in enumerate(problem.objectives)},
        "constraints": problem.active(x),
        "feasible": bool(ev.feasible[0]),
        "outputs": {k: float(v[0]) if np.isfinite(v[0]) else None for k, v in ev.outputs.items()},
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    fam = problem.family
    _table(f"{spec.name} at the given point", ["variable", "value", "unit"],
           [(v.name, x[v.name], v.unit) for v in spec.variables])
    if not out["in_domain"]:
        print(f"outside the model's domain: {out['reason']}")
    _table("objectives", ["name", "sense", "value", "unit"],
           [(o.name, o.sense, out["objectives"][o.name], o.unit) for o in problem.objectives])
    if problem.constraints:
        _table("constraints", ["name", "value", "min", "max", "active", "unit"],
               [(k, c["value"], c["lower"], c["upper"], "yes" if c["active"] else "", c["unit"])
                for k, c in out["constraints"].items()])
    _table("outputs", ["name", "value", "unit", "description"],
           [(o.name, out["outputs"][o.name], o.unit, o.description) for o in fam.outputs])
    print(f"feasible: {'yes' if out['feasible'] else 'no'}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from workbench.report import render_run
    from workbench.solvers import solve

    spec = load_spec(args.spec)
    name = args.solver or (spec.study.solvers[0] if spec.study else DEFAULT_SOLVER)
    (preset,) = _presets(spec, [name])
    problem = spec.build()
    result = solve(problem, preset, args.seed)
    out = _report_dir(spec, args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "result.json").write_text(result.to_json() + "\n")
    page = render_run(problem, result, out, preset)
    _table(f"{spec.name} — {preset.name}, seed {args.seed}: {result.status}", ["quantity", "value", "unit"],
           [(k, v, problem.family.parameter(k).unit) for k, v in result.x.items()]
           + [(k, v, problem.family.output(k).unit) for k, v in result.objectives.items()]
           + [(f"{k} (active)" if c["active"] else k, c["value"], c["unit"])
              for k, c in result.constraints.items()]
           + [(f"{o.name} on the front (min … max)",
               f"{_fmt(min(v))} … {_fmt(max(v))} ({len(v)} points)", o.unit)
              for o in problem.objectives if result.pareto
              for v in [[p["objectives"][o.name] for p in result.pareto]]]
           + [("evaluations", result.n_evaluations, ""), ("wall time", result.wall_time_s, "s")])
    if result.message:
        print(result.message)
    print(f"result: {out / 'result.json'}\nreport: {page}")
    return 1 if result.status == "failed" else 0


def cmd_compare(args: argparse.Namespace) -> int:
    spec = load_spec(args.spec)
    names = args.solvers.split(",") if args.solvers else (spec.study.solvers if spec.study else None)
    if not names:
        raise SpecError(spec.path, "study.solvers", "no [study] table; pass --solvers A,B,...")
    repeats = args.repeats or (spec.study.repeats if spec.study else 30)
    first = spec.study.first_seed if spec.study else 0
    return compare(spec, _presets(spec, [n.strip() for n in names]), list(range(first, first + repeats)),
                   _report_dir(spec, args.out, "comparison"), args.workers, args.scheduler)


def compare(spec: Spec, presets: list[SolverPreset], seeds: list[int], out: Path, workers: int,
            scheduler: str | None = None) -> int:
    """Run every preset x seed into ``out/results.sqlite`` and write ``out/index.html``.

    The runs go to ``workers`` local processes, or to the Dask cluster whose
    scheduler is at ``scheduler`` (``tcp://HOST:PORT``) when one is given.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from workbench import study
    from workbench.report import render_comparison
    from workbench.store import Store

    runs = study.plan(spec, presets, seeds)
    out.mkdir(parents=True, exist_ok=True)
    with study.open_executor(workers, scheduler) as executor, Store(out / "results.sqlite") as store:
        todo = study.missing(runs, store)
        columns = (TextColumn(f"{spec.name}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
        with Progress(*columns, transient=False) as bar:
            task = bar.add_task("runs", total=len(runs), completed=len(runs) - len(todo))
            try:
                study.run_study(todo, store, executor, on_result=lambda _r: bar.advance(task))
            except KeyboardInterrupt:
                bar.stop()
                print(f"interrupted: {len(store.keys(spec.sha256))} of {len(runs)} runs stored in "
                      f"{store.path}; run the same command again to finish", file=sys.stderr)
                return 130
        results = store.results(spec.sha256, [p.sha256 for p in presets])
    wanted = set(seeds)
    results = [r for r in results if r.seed in wanted]
    page = render_comparison(spec.build(), results, out, {p.name: p for p in presets})
    failed = sum(r.status == "failed" for r in results)
    print(f"{spec.name}: {len(results)} runs ({failed} failed), {len(todo)} run now; "
          f"store: {out / 'results.sqlite'}\nreport: {page}")
    return 1 if results and failed == len(results) else 0


def cmd_demo(args: argparse.Namespace) -> int:
    status = 0
    for path in _specs_in(Path(args.problems)):
        spec = load_spec(path)
        if spec.study is None:
            continue
        seeds = spec.study.seeds[: args.repeats] if args.repeats else spec.study.seeds
        code = compare(spec, _presets(spec, spec.study.solvers), seeds,
                       _report_dir(spec, None, "comparison"), args.workers)
        status = max(status, code)
    return status


# ------------------------------------------------------------------ parser
def parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="workbench", description="Optimisation workbench for off-road vehicle dynamics.")
    ap.add_argument("--version", action="version", version=f"workbench {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("list", help="problem specs, solver presets and problem families available")
    p.add_argument("family", nargs="?", help="a family name: list its parameters and outputs")
    p.set_defaults(fn=cmd_list)

    p = sub.add_parser("validate", help="check a spec and say what is wrong")
    p.add_argument("spec", help="path to a problem spec, or its name in problems/")
    p.set_defaults(fn=cmd_validate)

    p = sub.add_parser("evaluate", help="objectives, constraints and outputs at one point, no optimisation")
    p.add_argument("spec")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="a decision variable's value, with units if you like ('damping=2 kN*s/m'); "
                        "unset variables take their baseline")
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    p.set_defaults(fn=cmd_evaluate)

    p = sub.add_parser("run", help="solve once; write DIR/result.json and DIR/index.html")
    p.add_argument("spec")
    p.add_argument("--solver",
                   help=f"preset name or path (default: first study solver, else {DEFAULT_SOLVER})")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="output directory (default reports/<spec name>/)")
    p.set_defaults(fn=cmd_run)

    p = sub.add_parser("compare", help="every solver x every seed into a SQLite store, then a report")
    p.add_argument("spec")
    p.add_argument("--solvers", help="comma-separated preset names (default: the spec's [study])")
    p.add_argument("--repeats", type=int, help="seeds per solver (default: the spec's [study], else 30)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local worker processes")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on the Dask cluster of this scheduler instead of local processes")
    p.add_argument("--out", help="output directory (default reports/<spec name>/comparison/)")
    p.set_defaults(fn=cmd_compare)

    p = sub.add_parser("demo", help="compare every spec in problems/ that has a [study] table")
    p.add_argument("--problems", default=str(REPO_ROOT / "problems"))
    p.add_argument("--repeats", type=int, help="cap the seeds per solver")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.set_defaults(fn=cmd_demo)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return int(args.fn(args))
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
