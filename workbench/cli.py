"""``workbench``: list, validate, evaluate, run and compare problem specs.

The commands parse arguments, call the library (:func:`workbench.study.compare`,
:func:`workbench.study.check`, :func:`workbench.spec.load_spec`) and print. A bare
spec or preset name is looked up in ``./problems/`` or ``./solvers/`` of the working
directory first, then in the installation's catalogue: the command line passes the
working directory to the library, which otherwise does not look there.

Exit codes: 0 success, 2 bad input (one line on stderr: file, key path, what is
wrong, what is allowed), 1 a failure of the run itself, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from workbench import __version__
from workbench.spec import (
    MAX_SEED,
    REPO_ROOT,
    Spec,
    SpecError,
    check_domain,
    did_you_mean,
    load_preset,
    load_spec,
    search_path,
    to_si,
)

if TYPE_CHECKING:
    from workbench.sampling import PointSet, Sampled
    from workbench.solvers import SolverPreset
    from workbench.store import Recipe
    from workbench.study import Comparison, Outcome

DEFAULT_SOLVER = "ipopt"
NAMES_HELP = ("a bare NAME is ./problems/NAME.toml (presets: ./solvers/NAME.toml) in the working directory "
              "if that exists, else the installation's catalogue; a path is read as given")


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage mistake in one line and exits 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: {message} (see '{self.prog} --help')\n")


# ------------------------------------------------------------------ helpers
UNDEFINED = "—"


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}" if np.isfinite(value) else UNDEFINED
    return "" if value is None else str(value)


def _exact(value: float) -> str:
    """A float with the digits that read back to the same number (to paste into ``--set``)."""
    return repr(float(value)) if np.isfinite(value) else UNDEFINED


def _integer(low: int, high: int, what: str) -> Any:
    """An argparse type: an integer in ``low … high``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer; {what}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is out of range; {what}")
        return value

    return parse


SEED = _integer(0, MAX_SEED, "allowed: 0 … 2^63-1")
REPEATS = _integer(1, 10_000, "allowed: 1 … 10000")
WORKERS = _integer(1, 256, "allowed: 1 … 256")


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
    """Where a command writes (``--out``, else ``reports/NAME/...``), checked before anything runs:
    an existing non-directory, or a place that cannot be created, is refused (exit 2)."""
    path = Path(out) if out else Path("reports", spec.name, *sub)
    where = "--out" if out else "reports"
    if path.exists() and not path.is_dir():
        raise SpecError(where, str(path), "exists and is not a directory; give a directory to write into")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise SpecError(where, str(path), f"cannot be created: {parent} is not a writable directory")
    return path


def _roots() -> list[Path]:
    """Where bare spec and preset names are looked up before the catalogue: the working directory."""
    return [Path.cwd()]


def _load(name_or_path: str) -> Spec:
    """The spec a command names (see :data:`NAMES_HELP`)."""
    return load_spec(name_or_path, _roots())


def _presets(spec: Spec, names: list[str]) -> list[SolverPreset]:
    """The named presets with the study's budget, checked against the problem (:func:`study.check`)."""
    from workbench import study

    return study.check(spec, names, _roots())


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
    for base in search_path(_roots()):
        for path in _specs_in(base / "problems"):
            spec = load_spec(path, _roots())
            rows.append(("spec", spec.name, spec.title or spec.description,
                         "study" if spec.study else ""))
        for path in _specs_in(base / "solvers"):
            p = load_preset(path, _roots())
            rows.append(("solver", p.name, p.description, p.algorithm))
    rows += [("family", f.name, f.description, f.equations) for f in FAMILIES.values()]
    rows += [("algorithm", name, a.description, a.kind + (", multi-objective" if a.multi_objective else ""))
             for name, a in ALGORITHMS.items()]
    unique = list(dict.fromkeys(rows))
    for kind, name, desc, extra in unique:
        print(f"{kind:<10} {name:<28} {desc}" + (f"  [{extra}]" if extra else ""))
    return 0


def _describe_family(family: type) -> int:
    """A family's parameters (the spec's [parameters] / [variables] keys) and outputs."""
    print(f"{family.name}: {family.description}\n{family.equations}")
    _table("parameters ([parameters] values or [variables] names)",
           ["name", "default", "unit", "allowed", "description"],
           [(p.name, p.default, p.unit,
             f"one of {', '.join(p.choices)}" if p.choices else "text" if p.parse else p.domain.describe(),
             p.description) for p in family.parameters])
    _table("outputs ([objectives] and [constraints] names)", ["name", "unit", "description"],
           [(o.name, o.unit, o.description) for o in family.outputs])
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    spec = _load(args.spec)
    problem = spec.build()
    if spec.study:
        _presets(spec, spec.study.solvers)
    print(f"{spec.path}: ok — {spec.family}, {problem.n_var} variables, {problem.n_obj} objective(s), "
          f"{len(spec.constraints)} constraint(s); spec sha256 {spec.sha256[:12]}")
    return 0


def _point(spec: Spec, settings: list[str]) -> dict[str, float]:
    """The decision variables' values from ``--set NAME=VALUE`` (SI, in their domains), else baselines."""
    from workbench.problems import FAMILIES

    if not spec.variables:
        raise SpecError(spec.path, "variables", "this spec has no decision variables to evaluate: its "
                                                "designs are synthesised by its solvers; use "
                                                "'workbench run' or 'workbench compare'")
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
        parameter = FAMILIES[spec.family].parameter(name)
        given[name] = check_domain(parameter, to_si(raw, names[name].unit, "--set", name), "--set", name)
    for name, v in names.items():
        if name not in given:
            if v.baseline is None:
                raise SpecError("--set", name, "no value given and the spec has no baseline for it")
            given[name] = v.baseline
    return given


def _constraint_rows(problem: Any, outputs: dict[str, float | None]) -> dict[str, dict[str, Any]]:
    """Each constraint at a point: value, limits, active, and its normalised violation ``g``
    (``(value - limit) / |limit|`` beyond the limit, the number :data:`FEASIBILITY_TOL` bounds)."""
    from workbench.problems.base import FEASIBILITY_TOL

    values = {k: np.nan if v is None else v for k, v in outputs.items()}
    report = problem.constraint_report(values)
    ineq, eq = problem.normalised_rows(values)
    for c, g in [*ineq, *((c, abs(h)) for c, h in eq)]:
        row = report[c.name]
        row["violation"] = max(row.get("violation", -np.inf), float(g)) if np.isfinite(g) else np.nan
    for row in report.values():
        row["satisfied"] = bool(row["violation"] <= FEASIBILITY_TOL)
    return report


def _constraint_line(name: str, c: dict[str, Any], undefined: str) -> tuple[Any, ...]:
    """One row of evaluate's constraint table: enough digits to see a violation of 1e-8."""
    value, violation, equal = c["value"], c["violation"], c["equal"]
    lower, upper = (c["lower"], c["upper"]) if equal is None else (equal, equal)
    return (name, f"{value:.10g}" if np.isfinite(value) else undefined,
            "" if lower is None else f"{lower:.10g}", "" if upper is None else f"{upper:.10g}",
            f"{violation:.2e}" if np.isfinite(violation) else UNDEFINED,
            ("active" if c["active"] else "ok") if c["satisfied"] else "VIOLATED", c["unit"])


def cmd_evaluate(args: argparse.Namespace) -> int:
    from workbench.problems.base import FEASIBILITY_TOL
    from workbench.result import strict

    spec = _load(args.spec)
    problem = spec.build()
    x = _point(spec, args.set or [])
    ev = problem.evaluate_point(x)
    outputs = {k: float(v[0]) if np.isfinite(v[0]) else None for k, v in ev.outputs.items()}
    out = {
        "problem": spec.name, "spec_sha256": spec.sha256, "x": x,
        "in_domain": bool(ev.domain[0] <= 0), "reason": ev.reasons[0],
        "objectives": {o.name: outputs[o.name] if ev.domain[0] <= 0 else None for o in problem.objectives},
        "constraints": _constraint_rows(problem, outputs),
        "feasibility_tolerance": FEASIBILITY_TOL,
        "feasible": bool(ev.feasible[0]),
        "outputs": outputs,
    }
    if args.json:
        print(json.dumps(strict(out), indent=2, allow_nan=False))
        return 0
    fam = problem.family
    undefined = f"{UNDEFINED} ({out['reason']})" if out["reason"] else UNDEFINED
    shown = {k: undefined if v is None else v for k, v in outputs.items()}
    _table(f"{spec.name} at the given point", ["variable", "value", "unit"],
           [(v.name, _exact(x[v.name]), v.unit) for v in spec.variables])
    if not out["in_domain"]:
        print(f"outside the model's domain: {out['reason']}")
    _table("objectives", ["name", "sense", "value", "unit"],
           [(o.name, o.sense, undefined if out["objectives"][o.name] is None else out["objectives"][o.name],
             o.unit) for o in problem.objectives])
    if problem.constraints:
        _table(f"constraints (violation: beyond the limit, relative to it; feasible <= {FEASIBILITY_TOL:g})",
               ["name", "value", "min", "max", "violation", "", "unit"],
               [_constraint_line(k, c, undefined) for k, c in out["constraints"].items()])
    _table("outputs", ["name", "value", "unit", "description"],
           [(o.name, shown[o.name], o.unit, o.description) for o in fam.outputs if o.name in shown])
    broken = [f"{k} by {c['violation']:.3g}" for k, c in out["constraints"].items() if not c["satisfied"]]
    why = "; ".join(([out["reason"]] if not out["in_domain"] else [])
                    + ([f"violated (relative, tolerance {FEASIBILITY_TOL:g}): {', '.join(broken)}"]
                       if broken else []))
    print(f"feasible: {'yes' if out['feasible'] else 'no'}" + (f" — {why}" if why else ""))
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from workbench.report import provenance, render_run
    from workbench.solvers import solve
    from workbench.store import Store, StoreError

    spec = _load(args.spec)
    name = args.solver or (spec.study.solvers[0] if spec.study else DEFAULT_SOLVER)
    (preset,) = _presets(spec, [name])
    out = _report_dir(spec, args.out)
    problem = spec.build()
    result = solve(problem, preset, args.seed)
    out.mkdir(parents=True, exist_ok=True)
    (out / "result.json").write_text(result.to_json() + "\n")
    recipe = provenance.recipe(spec, [preset], args.command_line)
    try:
        with Store(out / "results.sqlite") as store:  # what `workbench report DIR` re-renders
            store.record(recipe)
            store.add(result)
    except StoreError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    page = render_run(problem, result, out, preset, recipe)
    _table(f"{spec.name} — {preset.name}, seed {args.seed}: {result.status}", ["quantity", "value", "unit"],
           [(k, _exact(v), problem.family.parameter(k).unit) for k, v in result.x.items()]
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
    from workbench import study

    spec = _load(args.spec)
    names = args.solvers.split(",") if args.solvers is not None else (spec.study.solvers if spec.study
                                                                       else None)
    if not names:
        raise SpecError(spec.path, "study.solvers", "no [study] table; pass --solvers A,B,...")
    if any(not n.strip() for n in names):
        raise SpecError("--solvers", args.solvers, "an empty solver name; expected comma-separated "
                                                   "preset names, e.g. --solvers ipopt,ga,de")
    repeats = args.repeats or (spec.study.repeats if spec.study else study.DEFAULT_REPEATS)
    first = spec.study.first_seed if spec.study else 0
    comparison = study.Comparison(spec, tuple(_presets(spec, [n.strip() for n in names])),
                                  tuple(range(first, first + repeats)))
    return _compare([comparison], [_report_dir(spec, args.out, "comparison")], args.workers, args.scheduler,
                    args.command_line)


def _compare(studies: list[Comparison], outs: list[Path], workers: int, scheduler: str | None = None,
             command: str | None = None) -> int:
    """Run the studies through one executor (:func:`study.compare_all`), study ``i`` into
    ``outs[i]/results.sqlite`` with a progress bar, then write each report into ``outs[i]``.
    ``command`` is the command line the stores record for their reports' reproduction blocks.

    The runs go to ``workers`` local processes, or to the Dask cluster whose
    scheduler is at ``scheduler`` (``tcp://HOST:PORT``) when one is given.
    """
    from contextlib import ExitStack

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from workbench import study
    from workbench.store import Store, StoreError

    for out in outs:
        out.mkdir(parents=True, exist_ok=True)
    label = studies[0].spec.name if len(studies) == 1 else f"{len(studies)} studies"
    try:
        with study.open_executor(workers, scheduler) as executor, ExitStack() as stack:
            stores = [stack.enter_context(Store(out / "results.sqlite")) for out in outs]
            columns = (TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
            with Progress(*columns, transient=False) as bar:
                task = bar.add_task("runs", total=None)
                counts = [0, 0]  # the plans' runs stored so far, of all

                def show(stored: int, total: int) -> None:
                    counts[:] = [stored, total]
                    bar.update(task, completed=stored, total=total)

                try:
                    outcomes = study.compare_all(studies, stores, executor, progress=show, command=command)
                except (KeyboardInterrupt, StoreError, study.ClusterLost, study.NoWorkers) as exc:
                    bar.stop()
                    where = (stores[0].path if len(studies) == 1
                             else f"the {len(studies)} studies' results.sqlite")
                    return _stopped(exc, f"{counts[0]} of {counts[1]} runs stored in {where}")
            recipes = [s.recipe(c.spec.sha256) for s, c in zip(stores, studies, strict=True)]
    except StoreError as exc:  # a store could not be opened or read
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return max(_report(outcome, out, recipe)
               for outcome, out, recipe in zip(outcomes, outs, recipes, strict=True))


def _stopped(exc: BaseException, stored: str) -> int:
    """Say why a study stopped (Ctrl-C: exit 130; a store, cluster or worker fault: exit 1) and how much
    of it is ``stored``; running the same command again finishes it."""
    stored += "; run the same command again to finish"
    if isinstance(exc, KeyboardInterrupt):
        print(f"interrupted: {stored}", file=sys.stderr)
        return 130
    print(f"error: {exc}; {stored}", file=sys.stderr)
    return 1


def _report(outcome: Outcome, out: Path, recipe: Recipe | None) -> int:
    """Write one study's report into ``out``; 1 if every run of it failed."""
    from workbench.report import render_comparison

    c = outcome.comparison
    page = render_comparison(c.spec.build(), outcome.results, out, {p.name: p for p in c.presets}, recipe)
    print(f"{c.spec.name}: {len(outcome.results)} runs ({outcome.failed} failed), {outcome.ran_now} run now; "
          f"store: {out / 'results.sqlite'}\nreport: {page}")
    return 1 if outcome.results and outcome.failed == len(outcome.results) else 0


def cmd_doe(args: argparse.Namespace) -> int:
    """Evaluate the spec's design of experiments into DIR/results.sqlite, then write DIR/index.html."""
    from workbench import sampling

    spec = _load(args.spec)
    return _sample(args, spec, sampling.doe_points(spec, args.points))  # a bad --points: exit 2


def cmd_sensitivity(args: argparse.Namespace) -> int:
    """Evaluate the spec's sensitivity design into DIR/results.sqlite, then write DIR/index.html."""
    from workbench import sampling

    spec = _load(args.spec)
    return _sample(args, spec, sampling.sensitivity_points(spec))


def cmd_uncertainty(args: argparse.Namespace) -> int:
    """Evaluate the spec's uncertain-parameter sample into DIR/results.sqlite, then write DIR/index.html."""
    from workbench import sampling

    spec = _load(args.spec)
    return _sample(args, spec, sampling.uncertainty_points(spec))


def cmd_surrogate(args: argparse.Namespace) -> int:
    """Fit surrogates of the spec's objectives and constraints, write DIR/surrogates.json and the
    training report DIR/index.html."""
    from workbench import fitting, study
    from workbench.report import render_fitting

    spec = _load(args.spec)
    kinds = None
    if args.kinds:
        from workbench.surrogates.io import KINDS

        kinds = [k.strip() for k in args.kinds.split(",")]
        unknown = [k for k in kinds if k not in KINDS]
        if unknown:
            raise SpecError("--kinds", args.kinds, f"unknown kind {unknown[0]!r}; allowed: "
                                                   f"{', '.join(KINDS)}")
    if args.data is not None and not Path(args.data).is_file():
        raise SpecError("--data", args.data, "is not a file; give a CSV of measurements")
    out = _report_dir(spec, args.out, "surrogate")
    with study.open_executor(args.workers, args.scheduler) as executor:
        fitted = fitting.fit(spec, out, executor, data=args.data, kinds=kinds, repeats=args.repeats,
                             points=args.points, max_points=args.max_points)
    page = render_fitting(fitted, out)
    for name, t in fitted.trainings.items():
        best = t.result(t.best)
        print(f"{name}: best {t.best}, test R² {best.final.test.r2:.4f}, RMSE {best.final.test.rmse:.4g}")
    print(f"{spec.name}: {fitted.source}; surrogates: {fitted.file}\nreport: {page}")
    return 0


def _sample(args: argparse.Namespace, spec: Spec, points: PointSet) -> int:
    """Run a sampling study (:func:`workbench.sampling.sample`) into ``--out``/results.sqlite with a
    progress bar in points, then write its report; nothing is written before the points are made."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from workbench import sampling, study
    from workbench.store import Store, StoreError

    out = _report_dir(spec, args.out, points.kind)
    out.mkdir(parents=True, exist_ok=True)
    counts = [0, points.points.shape[0]]
    try:
        with (study.open_executor(args.workers, args.scheduler) as executor,
              Store(out / "results.sqlite") as store):
            columns = (TextColumn(f"{spec.name} {points.kind}"), BarColumn(), MofNCompleteColumn(),
                       TimeElapsedColumn())
            with Progress(*columns, transient=False) as bar:
                task = bar.add_task("points", total=None)

                def show(stored: int, total: int) -> None:
                    counts[:] = [stored, total]
                    bar.update(task, completed=stored, total=total)

                try:
                    outcome = sampling.sample(points, store, executor, command=args.command_line,
                                              progress=show)
                except (KeyboardInterrupt, StoreError, study.ClusterLost, study.NoWorkers) as exc:
                    bar.stop()
                    return _stopped(exc, f"{counts[0]:,} of {counts[1]:,} points stored in {store.path}")
    except StoreError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return _sampling_report(spec, outcome, out, ran_now=outcome.ran_now)


def _sampling_report(spec: Spec, sampled: Sampled, out: Path, ran_now: int | None = None) -> int:
    """Write a sampling study's report into ``out``; 1 if any chunk failed."""
    from workbench.report import render_sampling

    page = render_sampling(spec, sampled, out)
    record, points = sampled.sampling, sampled.points
    now = (f", {ran_now} chunk{'s' if ran_now != 1 else ''} evaluated now" if ran_now is not None
           else ", not re-run")
    print(f"{spec.name}: {points['point'].size:,} of {record.n_points:,} points "
          f"({int(points['feasible'].sum()):,} feasible){now}; store: {out / 'results.sqlite'}\n"
          f"report: {page}")
    if sampled.failed:
        first = next(iter(sampled.failed.values()))
        print(f"error: {len(sampled.failed)} chunk(s) failed, the first: {first}; run the same command "
              "again to retry them", file=sys.stderr)
    return 1 if sampled.failed else 0


def cmd_report(args: argparse.Namespace) -> int:
    """Re-render DIR/index.html from DIR/results.sqlite and the spec and preset texts it keeps."""
    from workbench.report import provenance, render_comparison
    from workbench.store import Store, StoreError

    folder = Path(args.dir)
    path = folder / "results.sqlite"
    if not path.is_file():
        raise SpecError(args.dir, "", "holds no results store (results.sqlite); give a directory that "
                                      "'workbench compare' or 'workbench run' wrote")
    try:
        with Store(path) as store:
            recipe = store.recipe()
            samplings = store.samplings()
            if recipe is None and samplings:  # a sampling study's directory (doe, sensitivity)
                from workbench.sampling import Sampled

                record = samplings[-1]
                spec, _ = provenance.rebuild(record.recipe)
                return _sampling_report(spec, Sampled(record, store.points(record), ran_now=0,
                                                      failed=store.chunk_messages(record.sha256)),
                                       folder)
            if recipe is None:
                raise SpecError(path, "provenance", "keeps no spec and preset texts (stored by a workbench "
                                                    "that did not record them); run its compare command "
                                                    "again, which records them, or render from the spec")
            spec, presets = provenance.rebuild(recipe)
            results = store.results(recipe.spec_sha256, list(recipe.presets))
    except StoreError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    page = render_comparison(spec.build(), results, folder, {p.name: p for p in presets}, recipe)
    print(f"{spec.name}: {len(results)} runs from {path}, not re-run\nreport: {page}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    folder = Path(args.problems)
    if not folder.is_dir() or not _specs_in(folder):
        raise SpecError("--problems", args.problems, "is not a directory of problem specs (*.toml)")
    from workbench import study

    studies, outs = [], []
    for path in _specs_in(folder):
        spec = load_spec(path, _roots())
        if spec.study is None:
            continue
        seeds = spec.study.seeds[: args.repeats] if args.repeats else spec.study.seeds
        studies.append(study.Comparison(spec, tuple(_presets(spec, spec.study.solvers)), tuple(seeds)))
        outs.append(_report_dir(spec, None, "comparison"))
    return _compare(studies, outs, args.workers) if studies else 0


def cmd_export(args: argparse.Namespace) -> int:
    from workbench import export
    from workbench.store import Store

    folder = Path(args.dir)
    path = folder / "results.sqlite"
    if not path.is_file():
        raise SpecError("export", args.dir, "has no results store (results.sqlite); give a directory that "
                                            "'workbench compare' wrote (reports/NAME/comparison)")
    out = Path(args.out) if args.out else folder / f"runs.{args.format}"
    if out.is_dir() or not out.parent.is_dir():
        raise SpecError("--out", str(out), "is a directory" if out.is_dir() else
                        f"cannot be written: {out.parent} is not a directory; give a file path")
    with Store(path) as store:
        results = store.results()
        samplings = store.samplings()
        if not results and samplings:  # a sampling study's points
            record = samplings[-1]
            points = store.points(record)
            try:
                spec = _load(record.problem)
            except SpecError:
                spec = None
                print(f"note: no spec named {record.problem!r} found; the columns have no units",
                      file=sys.stderr)
            out = Path(args.out) if args.out else folder / f"points.{args.format}"
            export.POINT_FORMATS[args.format](points, out, export.point_units(record, spec))
            print(f"{points['point'].size:,} points x {len(points)} columns: {out}")
            return 0
    if not results:
        raise SpecError("export", str(path), "holds no runs; nothing to export")
    rows = export.runs_table(results)
    specs = []
    for name in sorted({r.problem for r in results}):
        try:
            specs.append(_load(name))
        except SpecError:
            print(f"note: no spec named {name!r} found; its variable and output columns have no units",
                  file=sys.stderr)
    export.FORMATS[args.format](rows, out, export.column_units(rows, specs))
    print(f"{len(results)} runs, {len(rows)} rows x {len(export.columns(rows))} columns: {out}")
    return 0


# ------------------------------------------------------------------ parser
def _points_parser(sub: Any, name: str, help: str, needs: str, fn: Any) -> argparse.ArgumentParser:
    """The subcommand of a study that evaluates points of a spec: the spec, where the points go
    (``--workers``, ``--scheduler``) and ``--out``."""
    p = sub.add_parser(name, help=help)
    p.add_argument("spec", help=f"a problem spec with {needs}, as for validate")
    p.add_argument("--workers", type=WORKERS, default=os.cpu_count() or 1, help="local worker processes")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="evaluate on the Dask cluster of this scheduler instead of local processes")
    p.add_argument("--out", help=f"output directory (default reports/<spec name>/{name}/)")
    p.set_defaults(fn=fn)
    return p


def parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="workbench", description="Optimisation workbench for off-road vehicle dynamics.",
                 epilog=f"Specs and presets: {NAMES_HELP}.")
    ap.add_argument("--version", action="version", version=f"workbench {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("list", help="problem specs, solver presets and problem families available")
    p.add_argument("family", nargs="?", help="a family name: list its parameters and outputs")
    p.set_defaults(fn=cmd_list)

    p = sub.add_parser("validate", help="check a spec and say what is wrong")
    p.add_argument("spec", help=f"path to a problem spec, or its name; {NAMES_HELP}")
    p.set_defaults(fn=cmd_validate)

    p = sub.add_parser("evaluate", help="objectives, constraints and outputs at one point, no optimisation")
    p.add_argument("spec", help="a problem spec, as for validate")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="a decision variable's value, with units if you like ('damping=2 kN*s/m'); "
                        "unset variables take their baseline")
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    p.set_defaults(fn=cmd_evaluate)

    p = sub.add_parser("run", help="solve once; write DIR/result.json, DIR/results.sqlite and DIR/index.html")
    p.add_argument("spec", help="a problem spec, as for validate")
    p.add_argument("--solver",
                   help=f"preset name or path (default: first study solver, else {DEFAULT_SOLVER})")
    p.add_argument("--seed", type=SEED, default=0, help="random seed, 0 … 2^63-1")
    p.add_argument("--out", help="output directory (default reports/<spec name>/)")
    p.set_defaults(fn=cmd_run)

    p = sub.add_parser("compare", help="every solver x every seed into a SQLite store, then a report")
    p.add_argument("spec", help="a problem spec, as for validate")
    p.add_argument("--solvers", help="comma-separated preset names or paths (default: the spec's [study]); "
                                     "a name is ./solvers/NAME.toml if that exists, else the catalogue's")
    p.add_argument("--repeats", type=REPEATS, help="seeds per solver (default: the spec's [study], else 30)")
    p.add_argument("--workers", type=WORKERS, default=os.cpu_count() or 1, help="local worker processes")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on the Dask cluster of this scheduler instead of local processes")
    p.add_argument("--out", help="output directory (default reports/<spec name>/comparison/)")
    p.set_defaults(fn=cmd_compare)

    p = _points_parser(sub, "doe", "evaluate the spec's design of experiments ([doe]) into a SQLite "
                                   "store, then a report", "a [doe] table", cmd_doe)
    p.add_argument("--points", type=_integer(1, 100_000_000, "points"),
                   help="number of points of a latin_hypercube, sobol (a power of two) or halton design "
                        "(default: the spec's)")
    _points_parser(sub, "sensitivity", "Sobol' indices or Morris effects of the spec's outputs to its "
                                       "variables ([sensitivity]) into a SQLite store, then a report",
                   "a [sensitivity] table", cmd_sensitivity)
    _points_parser(sub, "uncertainty", "propagate the spec's uncertain parameters ([uncertain.NAME]) to "
                                       "its outputs at one design, into a SQLite store, then a report",
                   "[uncertain.NAME] tables", cmd_uncertainty)
    p = _points_parser(sub, "surrogate", "fit surrogates (MLP, SVR, ANFIS, TS fuzzy, GP) of the spec's "
                                         "objectives and constraints to its design of experiments or to "
                                         "measurements; write DIR/surrogates.json and a report",
                       "a [doe] table (or give --data)", cmd_surrogate)
    p.add_argument("--data", help="a CSV of measurements, header 'name [unit]' per variable and output")
    p.add_argument("--kinds", help="comma-separated kinds to train (default: mlp,svr,anfis,ts_fuzzy,gp)")
    p.add_argument("--repeats", type=_integer(2, 100, "allowed: 2 … 100"), default=5,
                   help="repeated shuffled train/validation/test splits (default 5)")
    p.add_argument("--points", type=_integer(1, 100_000_000, "points"),
                   help="resize the spec's design of experiments (as for doe)")
    p.add_argument("--max-points", type=_integer(20, 1_000_000, "allowed: 20 … 1000000"), default=400,
                   help="train on at most this many points, a seeded random subset (default 400)")

    p = sub.add_parser("report", help="re-render DIR/index.html from DIR/results.sqlite without re-running")
    p.add_argument("dir", metavar="DIR", help="a directory 'workbench compare' or 'workbench run' wrote")
    p.set_defaults(fn=cmd_report)

    p = sub.add_parser("demo", help="compare every spec in problems/ that has a [study] table")
    p.add_argument("--problems", default=str(REPO_ROOT / "problems"))
    p.add_argument("--repeats", type=REPEATS, help="cap the seeds per solver")
    p.add_argument("--workers", type=WORKERS, default=os.cpu_count() or 1)
    p.set_defaults(fn=cmd_demo)

    p = sub.add_parser("export", help="a store's runs as one table (CSV or Parquet), one row per run")
    p.add_argument("dir", help="a directory holding results.sqlite (as 'compare' writes)")
    p.add_argument("--format", choices=("csv", "parquet"), default="csv", help="file format (default csv)")
    p.add_argument("--out", help="file to write (default DIR/runs.csv or DIR/runs.parquet)")
    p.set_defaults(fn=cmd_export)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage mistake (already printed)
        return int(exc.code or 0)
    args.command_line = shlex.join(["workbench", *(sys.argv[1:] if argv is None else argv)])
    try:
        return int(args.fn(args))
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `workbench ... | head`: the reader left; say nothing more
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
