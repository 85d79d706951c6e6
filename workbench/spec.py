"""Problem specs and solver presets: TOML files → validated, SI-valued objects.

``load_spec(path)`` reads a ``problems/*.toml`` file, checks its shape with
pydantic, checks every name against the problem family (with a "did you mean"),
converts every quantity to SI once with pint, and returns a :class:`Spec`.
``load_preset(name_or_path)`` does the same for ``solvers/*.toml``. Every
mistake raises :class:`SpecError`, whose text is one line: file, key path, what
is wrong and what is allowed. The format is documented in ``docs/spec.md``.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import re
import tomllib
import types
import typing
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from workbench import units
from workbench.messages import one_line, shown
from workbench.problems import FAMILIES
from workbench.problems.base import Constraint, Family, Objective, Parameter, Problem, Variable
from workbench.solvers import ALGORITHMS, SolverPreset, resolve_options
from workbench.solvers.base import MAX_SEED

REPO_ROOT = Path(__file__).resolve().parent.parent
"""The installation: its ``problems/`` and ``solvers/`` are the catalogue a bare name is looked up in."""

Roots = Iterable[str | Path]
"""Folders, each holding ``problems/`` and ``solvers/``, searched for a bare name before the catalogue."""

_WHAT = {"problems": "problem spec", "solvers": "solver preset"}


class SpecError(ValueError):
    """A user mistake in a spec or preset file: one line, file and key path first."""

    def __init__(self, file: str | Path, key: str, message: str):
        self.file, self.key, self.message = str(file), str(key), str(message)
        text = f"{self.file}: {self.key}: {self.message}" if key else f"{self.file}: {self.message}"
        super().__init__(one_line(text))


NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")
"""A spec name: letters, digits, ``_`` and ``-``, at most 64; ``reports/NAME/`` stays in ``reports/``."""


# --------------------------------------------------------------- file shape
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


Text = Annotated[str, Field(max_length=10_000)]
MAX_DOE_POINTS = 100_000_000
"""The most points a design of experiments may have (``[doe] points``, a factorial's product of levels)."""
Name = Annotated[str, Field(min_length=1, max_length=200)]


class VariableSpec(_Strict):
    lower: Any  # numbers and quantity strings are checked by to_si, with the parameter's unit
    upper: Any
    baseline: Any = None
    description: Text = ""


class ObjectiveSpec(_Strict):
    sense: Literal["min", "max"] = "min"
    description: Text = ""


class ConstraintSpec(_Strict):
    max: Any = None
    min: Any = None
    equal: Any = None
    description: Text = ""


class StudySpec(_Strict):
    solvers: list[Name] = Field(min_length=1, max_length=100)
    repeats: int = Field(30, ge=1, le=10000)
    budget: int | None = Field(None, ge=1, le=10**9)
    first_seed: int = Field(0, ge=0, le=MAX_SEED)


class DoeSpec(_Strict):
    design: Literal["full_factorial", "latin_hypercube", "sobol", "halton", "file"]
    points: int | None = Field(None, ge=1, le=MAX_DOE_POINTS)
    levels: int | dict[str, int] | None = None
    seed: int = Field(0, ge=0, le=MAX_SEED)
    file: Annotated[str, Field(min_length=1, max_length=4096)] | None = None
    outputs: list[Name] | None = Field(None, min_length=1, max_length=1000)
    chunk: int = Field(8192, ge=1, le=1_048_576)


class SensitivitySpec(_Strict):
    method: Literal["sobol", "morris"]
    points: int | None = Field(None, ge=2, le=MAX_DOE_POINTS)
    trajectories: int | None = Field(None, ge=2, le=1_000_000)
    levels: int = Field(4, ge=2, le=1000)
    seed: int = Field(0, ge=0, le=MAX_SEED)
    outputs: list[Name] | None = Field(None, min_length=1, max_length=1000)
    resamples: int = Field(1000, ge=10, le=100_000)
    confidence: float = Field(0.95, gt=0.5, lt=1.0)
    chunk: int = Field(8192, ge=1, le=1_048_576)


class UncertainSpec(_Strict):
    distribution: Literal["normal", "lognormal", "uniform"]
    mean: Any = None  # quantities in the parameter's unit, checked by to_si
    sd: Any = None
    median: Any = None
    log_sd: Any = None  # dimensionless
    cv: Any = None  # dimensionless
    lower: Any = None
    upper: Any = None
    description: Text = ""


class UncertaintySpec(_Strict):
    method: Literal["mc", "sobol", "halton", "latin_hypercube"] = "sobol"
    points: int = Field(4096, ge=16, le=MAX_DOE_POINTS)
    seed: int = Field(0, ge=0, le=MAX_SEED)
    correlation: list[list[float | int]] | None = Field(None, max_length=100)
    chaos_order: int | None = Field(None, ge=1, le=12)
    quantiles: list[float] = Field([0.05, 0.5, 0.95], min_length=1, max_length=20)
    confidence: float = Field(0.95, gt=0.5, lt=1.0)
    outputs: list[Name] | None = Field(None, min_length=1, max_length=1000)
    chunk: int = Field(8192, ge=1, le=1_048_576)
    at: dict[str, Any] = Field({}, max_length=1000)  # variable -> value (a quantity); default its baseline


class StatisticSpec(_Strict):
    statistic: Literal["mean", "sd", "mean_plus_k_sd", "mean_minus_k_sd", "quantile"] = "mean"
    k: float | None = Field(None, ge=0.0, le=10.0)
    q: float | None = Field(None, gt=0.0, lt=1.0)


class ChanceSpec(_Strict):
    probability: float = Field(gt=0.0, lt=0.5)


class RobustSpec(_Strict):
    samples: int = Field(64, ge=4, le=4096)
    method: Literal["mc", "sobol", "halton", "latin_hypercube"] = "sobol"
    seed: int = Field(0, ge=0, le=MAX_SEED)
    objectives: dict[str, StatisticSpec] = Field({}, max_length=100)
    chance: dict[str, ChanceSpec] = Field({}, max_length=100)
    check_points: int = Field(4096, ge=64, le=10_000_000)


class SurrogateSpec(_Strict):
    file: Annotated[str, Field(min_length=1, max_length=4096)]
    outputs: list[Name] | None = Field(None, min_length=1, max_length=1000)


class SpecFile(_Strict):
    family: Name
    name: Name | None = None
    title: Text = ""
    description: Text = ""
    parameters: dict[str, Any] = {}  # checked against the family's Parameter declarations
    variables: dict[str, VariableSpec] = {}
    objectives: dict[str, ObjectiveSpec] = Field(min_length=1)
    constraints: dict[str, ConstraintSpec] = {}
    study: StudySpec | None = None
    doe: DoeSpec | None = None
    sensitivity: SensitivitySpec | None = None
    uncertain: dict[str, UncertainSpec] = Field({}, max_length=100)
    uncertainty: UncertaintySpec | None = None
    robust: RobustSpec | None = None
    surrogate: SurrogateSpec | None = None


class PresetFile(_Strict):
    name: Name
    algorithm: Name
    description: Text = ""
    budget: int = Field(5000, ge=1, le=10**9)
    options: dict[str, Any] = {}


# --------------------------------------------------------------- validated
@dataclass(frozen=True)
class Study:
    solvers: list[str]
    repeats: int = 30
    budget: int | None = None
    first_seed: int = 0

    @property
    def seeds(self) -> list[int]:
        return list(range(self.first_seed, self.first_seed + self.repeats))


@dataclass(frozen=True)
class Doe:
    """A validated ``[doe]`` table: a design of experiments over the spec's variables (``docs/doe.md``).

    ``levels`` has one count per variable (full factorial only), ``file`` is the absolute path of a
    CSV design (``design = "file"``), ``points`` the number of points the design has, ``outputs``
    the model outputs kept per point, and ``chunk`` the points per task sent to a worker."""

    design: str
    points: int
    outputs: tuple[str, ...]
    levels: tuple[int, ...] = ()
    seed: int = 0
    file: str | None = None
    chunk: int = 8192

    def table(self, variables: typing.Sequence[Variable]) -> np.ndarray:
        """The design's points in SI, shape ``(points, len(variables))``, columns in the variables' order."""
        from workbench import doe

        if self.file is not None:
            return doe.read_points(Path(self.file), variables)
        unit = doe.unit_points(self.design, len(variables), self.points, self.seed, self.levels or None)
        return doe.scaled(unit, [v.lower for v in variables], [v.upper for v in variables])


@dataclass(frozen=True)
class Sensitivity:
    """A validated ``[sensitivity]`` table: global sensitivity of ``outputs`` to the spec's variables,
    each uniform over its bounds (``docs/sensitivity.md``). ``method`` is ``"sobol"`` (``points`` base
    points, a power of two: ``points (d + 2)`` evaluations) or ``"morris"`` (``trajectories`` on a grid
    of ``levels``: ``trajectories (d + 1)`` evaluations)."""

    method: str
    outputs: tuple[str, ...]
    points: int = 0
    trajectories: int = 0
    levels: int = 4
    seed: int = 0
    resamples: int = 1000
    confidence: float = 0.95
    chunk: int = 8192

    def unit_points(self, d: int) -> np.ndarray:
        """The design in the unit cube of ``d`` variables (:mod:`workbench.sensitivity`)."""
        from workbench import sensitivity

        if self.method == "sobol":
            return sensitivity.sobol_design(d, self.points, self.seed)
        return sensitivity.morris_design(d, self.trajectories, self.levels, self.seed)


REPLICATES = 8
"""Independent scramblings of a Sobol' or Halton uncertainty sample: the mean's interval comes from the
spread of their means (randomised QMC, Owen 1998), as one QMC sequence has no valid CLT interval."""


@dataclass(frozen=True, eq=False)
class Uncertainty:
    """The validated ``[uncertain.NAME]`` and ``[uncertainty]`` tables: the uncertain parameters' joint
    distribution (SI) and how it is sampled, at the design ``at`` (each variable's value, SI: the
    table's ``at``, else the variable's baseline; ``docs/uncertainty.md``).

    ``replicates`` independent scramblings (seeds ``seed``, ``seed + 1``, …) of ``points /
    replicates`` points each make a randomised-QMC sample (1 for ``mc`` and ``latin_hypercube``)."""

    joint: Any  # workbench.uncertainty.JointDistribution
    method: str
    points: int
    outputs: tuple[str, ...]
    at: dict[str, float] = field(default_factory=dict)
    seed: int = 0
    replicates: int = 1
    chaos_order: int | None = None
    quantiles: tuple[float, ...] = (0.05, 0.5, 0.95)
    confidence: float = 0.95
    chunk: int = 8192

    def table(self) -> np.ndarray:
        """The sample, ``(points, d)`` in SI, replicate after replicate."""
        each = self.points // self.replicates
        return np.vstack([self.joint.sample(each, self.method, self.seed + r)
                          for r in range(self.replicates)])


@dataclass(frozen=True, eq=False)
class Robust:
    """A validated ``[robust]`` table: the problem is posed on statistics of the outputs over a fixed
    sample (common random numbers) of the ``[uncertain.NAME]`` parameters (``docs/robust.md``).

    ``statistics`` maps an output to its :class:`~workbench.problems.robust_model.Statistic` (the
    objectives' as the table gives them, a chance-constrained output's the quantile its probability
    sets); ``sample`` is ``(samples, d)`` in SI; ``settings`` what made it (for the hash)."""

    statistics: dict[str, Any]
    sample: np.ndarray
    joint: Any
    settings: dict[str, Any]
    check_points: int = 4096
    seed: int = 0


@dataclass(frozen=True)
class Surrogates:
    """A validated ``[surrogate]`` table: the outputs the problem takes from the fitted surrogates in
    ``file`` (absolute; its content, ``sha256``, is part of the spec hash) instead of the family's model
    (``docs/surrogates.md``)."""

    file: str
    sha256: str
    outputs: tuple[str, ...]

    def load(self) -> dict[str, Any]:
        """Output name to its :class:`~workbench.surrogates.io.TrainedSurrogate`."""
        from workbench.surrogates import io

        found = io.load(self.file)
        return {o: found[o] for o in self.outputs}


@dataclass(frozen=True)
class Spec:
    """A validated problem spec, every quantity in SI."""

    path: str
    name: str
    family: str
    title: str
    description: str
    parameters: dict[str, float | str]
    variables: list[Variable]
    objectives: list[Objective]
    constraints: list[Constraint] = field(default_factory=list)
    study: Study | None = None
    doe: Doe | None = None
    sensitivity: Sensitivity | None = None
    uncertainty: Uncertainty | None = None
    robust: Robust | None = None
    surrogate: Surrogates | None = None

    @cached_property
    def sha256(self) -> str:
        """Hash of what defines the problem (not the study): same problem, same hash.

        A data-file parameter counts by its content, not by where the file lies. Computed once
        per Spec: every run of a study is keyed by it."""
        files = {p.name for p in FAMILIES[self.family].parameters if p.file}
        parameters = {k: ("sha256:" + hashlib.sha256(Path(str(v)).read_bytes()).hexdigest()
                          if k in files else v) for k, v in self.parameters.items()}
        body = {"family": self.family, "parameters": parameters,
                "variables": [vars(v) for v in self.variables],
                "objectives": [vars(o) for o in self.objectives],
                "constraints": [vars(c) for c in self.constraints]}
        if self.robust is not None:  # a robust problem: its statistics and its sample define it
            body["robust"] = self.robust.settings
        if self.surrogate is not None:  # the surrogates' content, not their file's place
            body["surrogate"] = {"sha256": self.surrogate.sha256, "outputs": list(self.surrogate.outputs)}
        return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()

    def build(self) -> Problem:
        """The Problem this spec states: on its family's model, or with a ``[robust]`` table on the
        statistics of its outputs over the uncertain parameters' sample
        (:class:`~workbench.problems.robust_model.RobustModel`)."""
        family = FAMILIES[self.family]()
        if self.surrogate is not None:
            from workbench.problems.surrogate_model import SurrogateModel

            family = SurrogateModel(family, self.surrogate.load())
        if self.robust is not None:
            from workbench.problems.robust_model import RobustModel

            r = self.robust
            family = RobustModel(family, r.joint.names, r.sample, r.statistics, r.joint, r.check_points,
                                 r.seed)
        return Problem(name=self.name, family=family, parameters=dict(self.parameters),
                       variables=list(self.variables), objectives=list(self.objectives),
                       constraints=list(self.constraints), title=self.title,
                       spec_sha256=self.sha256)


# --------------------------------------------------------------- units
def to_si(value: Any, unit: str, file: str | Path, key: str) -> float:
    """Convert ``value`` (a number in ``unit``'s SI form, or a string with units) to a finite SI float."""
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise SpecError(file, key, f"{shown(value)} is not a number; expected a number or a quantity "
                                   f"string in {unit or 'no units'}")
    if isinstance(value, str):
        try:
            number = units.to_si(value, unit)
        except units.UnitError as exc:
            raise SpecError(file, key, str(exc)) from None
    else:
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
    return _finite(number, value, file, key)


def _finite(number: float, value: Any, file: str | Path, key: str) -> float:
    if not math.isfinite(number):
        raise SpecError(file, key, f"{shown(value)} is not a finite number")
    return number


def check_domain(parameter: Parameter, value: float, file: str | Path, key: str) -> float:
    """``value`` (SI) if it lies in the parameter's declared domain, else a SpecError saying the rule."""
    if not parameter.domain.contains(value):
        raise SpecError(file, key, parameter.outside(value))
    return value


# --------------------------------------------------------------- helpers
def did_you_mean(name: str, allowed: typing.Iterable[str]) -> str:
    """'did you mean X? allowed: ...' for an unknown ``name``."""
    allowed = sorted(allowed)
    close = difflib.get_close_matches(name, allowed, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f"{hint}allowed: {', '.join(allowed)}"


def _unwrap_optional(tp: Any) -> Any:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return next(a for a in typing.get_args(tp) if a is not type(None))
    return tp


def _model_at(model: type[BaseModel], loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model class reached by following ``loc`` from ``model``."""
    current: Any = model
    for part in loc:
        current = _unwrap_optional(current)
        if isinstance(current, type) and issubclass(current, BaseModel):
            current = current.model_fields[part].annotation if part in current.model_fields else None
        elif typing.get_origin(current) in (dict, list):
            current = typing.get_args(current)[-1]
        else:
            return None
    current = _unwrap_optional(current)
    return current if isinstance(current, type) and issubclass(current, BaseModel) else None


def _pydantic_error(file: str | Path, exc: ValidationError, root: type[BaseModel]) -> SpecError:
    # an unknown key usually explains a missing one ("lowr" for "lower"): report it first
    err = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")[0]
    loc = tuple(err["loc"])
    key = ".".join(str(p) for p in loc)
    if err["type"] == "extra_forbidden":
        parent = _model_at(root, loc[:-1])
        allowed = parent.model_fields if parent else []
        return SpecError(file, key, f"unknown key; {did_you_mean(str(loc[-1]), allowed)}")
    if err["type"] == "missing":
        return SpecError(file, key, "missing; this key is required")
    return SpecError(file, key, f"{err['msg']} (got {shown(err.get('input'))})")


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(path, "", "no such file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise SpecError(path, "", f"cannot read: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(path, "", f"TOML syntax error: {exc}") from None


Shape = typing.TypeVar("Shape", bound=BaseModel)


def _read_shaped(path: Path, model: type[Shape]) -> Shape:
    """Read a TOML file and check its shape against a pydantic model."""
    try:
        return model.model_validate(_read_toml(path))
    except ValidationError as exc:
        raise _pydantic_error(path, exc, model) from None


def search_path(roots: Roots = ()) -> tuple[Path, ...]:
    """The folders a bare name is looked up in: ``roots`` in their order, then the installation."""
    return tuple(dict.fromkeys([*(Path(r) for r in roots), REPO_ROOT]))


def _is_name(name_or_path: str | Path) -> bool:
    """A bare name (``damper_tuning``), not a path (``x.toml``, ``problems/x``, ``/tmp/x``)."""
    p = Path(name_or_path)
    return p.suffix != ".toml" and len(p.parts) == 1


def _find(name: str, folder: str, roots: Roots) -> Path | None:
    """``ROOT/folder/NAME.toml`` in the first folder of :func:`search_path` that has it."""
    return next((c for base in search_path(roots) if (c := base / folder / f"{name}.toml").is_file()), None)


def names_in(folder: str, roots: Roots = ()) -> list[str]:
    """The bare names ``folder`` (``"problems"`` or ``"solvers"``) offers under :func:`search_path`."""
    return sorted({p.stem for base in search_path(roots) for p in (base / folder).glob("*.toml")})


def resolve(name_or_path: str | Path, folder: str, roots: Roots = ()) -> Path:
    """The file a spec or preset argument names.

    A path (it ends in ``.toml`` or has a folder part) is taken as given, a
    relative one relative to the working directory. A bare name ``NAME`` is
    ``ROOT/folder/NAME.toml`` for the first ``ROOT`` of ``roots`` that has it,
    else the installation's catalogue: the working directory counts only when
    the caller passes it (the command line does). An unknown name raises
    :class:`SpecError` with the names there are.
    """
    if not _is_name(name_or_path):
        return Path(name_or_path)
    name, roots = str(name_or_path), list(roots)
    found = _find(name, folder, roots)
    if found is None:
        raise SpecError(name, "", f"no {_WHAT[folder]} {name!r}; "
                                  f"{did_you_mean(name, names_in(folder, roots))}")
    return found


# --------------------------------------------------------------- loaders
def load_spec(path: str | Path, roots: Roots = ()) -> Spec:
    """Read and validate a problem spec, a path or a bare name (see :func:`resolve`, ``docs/spec.md``).

    ``roots`` are the folders searched for a bare name, and for the presets the
    spec's ``[study]`` names, before the installation's catalogue.
    """
    roots = list(roots)
    path = resolve(path, "problems", roots)
    shape = _read_shaped(path, SpecFile)
    if shape.family not in FAMILIES:
        raise SpecError(path, "family", f"unknown problem family {shape.family!r}; "
                                        f"{did_you_mean(shape.family, FAMILIES)}")
    family = FAMILIES[shape.family]
    parameters = _parameters(path, family, shape)
    try:
        family().validate(parameters, list(shape.variables))
    except ValueError as exc:
        raise SpecError(path, "variables" if shape.variables else "parameters", str(exc)) from None
    if not shape.variables and not family.variables_optional:
        raise SpecError(path, "variables", f"{family.name} needs at least one decision variable")
    if shape.variables:
        per_candidate = [o.name for o in family.outputs if not o.per_design]
        for table, names in (("objectives", shape.objectives), ("constraints", shape.constraints)):
            for name in names:
                if name in {o.name for o in family.outputs if o.per_design}:
                    raise SpecError(path, f"{table}.{name}", "is computed once per finished design, not "
                                    "per candidate, so it cannot steer decision variables; allowed: "
                                    + ", ".join(per_candidate))
    return Spec(path=str(path), name=_name(path, shape), family=shape.family,
                title=shape.title, description=shape.description,
                parameters=parameters,
                variables=_variables(path, family, shape),
                objectives=_objectives(path, family, shape),
                constraints=_constraints(path, family, shape),
                study=_study(path, shape, tunes=bool(shape.variables), roots=roots),
                doe=_doe(path, family, shape), sensitivity=_sensitivity(path, family, shape),
                uncertainty=_uncertainty(path, family, shape), robust=_robust(path, family, shape),
                surrogate=_surrogate(path, family, shape))


def _name(path: Path, shape: SpecFile) -> str:
    """The spec's name (its ``name``, else the file's stem): a plain name, as it names ``reports/NAME/``."""
    name = shape.name if shape.name is not None else path.stem
    if not NAME_PATTERN.fullmatch(name):
        where = "is" if shape.name is not None else f"(the file name {path.name!r}, as no name is given) is"
        raise SpecError(path, "name", f"{shown(name)} {where} not a plain name; allowed: letters, digits, "
                                      "'_' and '-', starting with a letter or digit, at most 64 characters")
    return name


def _parameters(path: Path, family: type[Family], shape: SpecFile) -> dict[str, float | str]:
    known = {p.name: p for p in family.parameters}
    for name in [*shape.parameters, *shape.variables]:
        if name not in known:
            where = "parameters" if name in shape.parameters else "variables"
            raise SpecError(path, f"{where}.{name}", f"unknown parameter of {family.name}; "
                                                     f"{did_you_mean(name, known)}")
    values: dict[str, float | str] = {}
    for p in family.parameters:
        if p.name in shape.variables:
            continue
        raw = shape.parameters.get(p.name, p.default)
        key = f"parameters.{p.name}"
        if p.choices:
            if not isinstance(raw, str) or raw not in p.choices:
                raise SpecError(path, key, f"{shown(raw)} is not allowed; allowed: {', '.join(p.choices)}")
            values[p.name] = str(raw)
        elif p.parse is not None:
            if p.file and isinstance(raw, str):
                raw = str((path.parent / raw).resolve())
            try:
                values[p.name] = p.parse(raw)
            except (ValueError, TypeError) as exc:
                raise SpecError(path, key, str(exc)) from None
        else:
            values[p.name] = check_domain(p, to_si(raw, p.unit, path, key), path, key)
    clash = set(shape.parameters) & set(shape.variables)
    if clash:
        name = sorted(clash)[0]
        raise SpecError(path, f"parameters.{name}", "is also a decision variable; give it "
                                                    "either a fixed value or bounds, not both")
    return values


def _variables(path: Path, family: type[Family], shape: SpecFile) -> list[Variable]:
    out = []
    for name, v in shape.variables.items():
        p = family.parameter(name)
        key = f"variables.{name}"
        if p.choices:
            raise SpecError(path, key, f"is categorical ({', '.join(p.choices)}) and cannot be a "
                                       "continuous decision variable")
        lo = check_domain(p, to_si(v.lower, p.unit, path, f"{key}.lower"), path, f"{key}.lower")
        hi = check_domain(p, to_si(v.upper, p.unit, path, f"{key}.upper"), path, f"{key}.upper")
        if not lo < hi:
            raise SpecError(path, key, f"lower ({lo:g}) must be < upper ({hi:g}) [{p.unit}]")
        base = None if v.baseline is None else to_si(v.baseline, p.unit, path, f"{key}.baseline")
        if base is not None and not lo <= base <= hi:
            raise SpecError(path, f"{key}.baseline", f"{base:g} is outside [{lo:g}, {hi:g}] {p.unit}")
        out.append(Variable(name, lo, hi, p.unit, v.description or p.description, base))
    return out


def _output(path: Path, family: type[Family], key: str, name: str):
    known = {o.name: o for o in family.outputs}
    if name not in known:
        raise SpecError(path, key, f"unknown output of {family.name}; {did_you_mean(name, known)}")
    return known[name]


def _objectives(path: Path, family: type[Family], shape: SpecFile) -> list[Objective]:
    out = []
    for name, o in shape.objectives.items():
        spec_out = _output(path, family, f"objectives.{name}", name)
        out.append(Objective(name, o.sense, spec_out.unit, o.description or spec_out.description))
    return out


def _constraints(path: Path, family: type[Family], shape: SpecFile) -> list[Constraint]:
    out = []
    for name, c in shape.constraints.items():
        key = f"constraints.{name}"
        o = _output(path, family, key, name)
        lim = {k: None if getattr(c, k) is None else to_si(getattr(c, k), o.unit, path, f"{key}.{k}")
               for k in ("max", "min", "equal")}
        if all(v is None for v in lim.values()):
            raise SpecError(path, key, "needs a limit: one of max, min, equal")
        if lim["equal"] is not None and (lim["max"] is not None or lim["min"] is not None):
            raise SpecError(path, key, "'equal' cannot be combined with 'max' or 'min'")
        if lim["max"] is not None and lim["min"] is not None and not lim["min"] < lim["max"]:
            raise SpecError(path, key, f"min ({lim['min']:g}) must be < max ({lim['max']:g})")
        out.append(Constraint(name, upper=lim["max"], lower=lim["min"], equal=lim["equal"],
                              unit=o.unit, description=c.description or o.description))
    return out


def _study(path: Path, shape: SpecFile, tunes: bool, roots: list[str | Path]) -> Study | None:
    if shape.study is None:
        return None
    for i, name in enumerate(shape.study.solvers):
        if _is_name(name) and _find(name, "solvers", roots) is None:
            raise SpecError(path, f"study.solvers[{i}]", f"no solver preset {name!r}; "
                                                         f"{did_you_mean(name, names_in('solvers', roots))}")
        algorithm = load_preset(name, roots).algorithm
        if not tunes and ALGORITHMS[algorithm].kind != "design":
            designs = sorted(n for n, a in ALGORITHMS.items() if a.kind == "design")
            raise SpecError(path, f"study.solvers[{i}]", f"{name!r} ({algorithm}) tunes decision "
                                                         "variables and this spec has none; give "
                                                         "[variables] or use a design: "
                                                         + ", ".join(designs))
    s = shape.study
    if s.first_seed + s.repeats - 1 > MAX_SEED:
        raise SpecError(path, "study.first_seed", f"seeds {s.first_seed} … {s.first_seed + s.repeats - 1} "
                                                  f"exceed {MAX_SEED}; allowed seeds: 0 … 2^63-1")
    return Study(solvers=list(s.solvers), repeats=s.repeats, budget=s.budget, first_seed=s.first_seed)


def _varies_variables(path: Path, shape: SpecFile, table: str, what: str) -> None:
    """Refuse a study table (``table``, ``what`` it is) on a spec without decision variables."""
    if not shape.variables:
        raise SpecError(path, table, f"{what} varies decision variables and this spec has none; give "
                                     "[variables] with bounds")


def _power_of_two(path: Path, key: str, n: int, what: str) -> None:
    """Refuse ``n`` unless it is a power of two (a Sobol' net keeps its balance only then)."""
    if n & (n - 1):
        low = 1 << (n.bit_length() - 1)
        raise SpecError(path, key, f"{what} keeps its balance only with a power of two of points: got {n}, "
                                   f"use {low} or {2 * low}")


def _doe(path: Path, family: type[Family], shape: SpecFile) -> Doe | None:
    """The ``[doe]`` table checked against the variables: the settings its design takes, a power of two
    of Sobol' points, a readable CSV design inside the bounds, known outputs."""
    d = shape.doe
    if d is None:
        return None
    _varies_variables(path, shape, "doe", "a design of experiments")
    names = list(shape.variables)
    takes = {"full_factorial": {"levels"}, "file": {"file"}}.get(d.design, {"points"})
    for key in ("points", "levels", "file"):
        given = getattr(d, key) is not None
        if given != (key in takes):
            what = "needs" if key in takes else "does not take"
            takes_what = {"full_factorial": "a full factorial takes levels (a count, or one per variable)",
                          "file": "a CSV design takes file"}.get(d.design, f"{d.design} takes points")
            raise SpecError(path, f"doe.{key}", f"design {d.design!r} {what} {key!r}; {takes_what}")
    levels: tuple[int, ...] = ()
    if d.design == "full_factorial":
        given = d.levels if isinstance(d.levels, dict) else dict.fromkeys(names, d.levels)
        for name in given:
            if name not in shape.variables:
                raise SpecError(path, f"doe.levels.{name}",
                                f"not a decision variable; {did_you_mean(name, names)}")
        missing = [n for n in names if n not in given]
        if missing:
            raise SpecError(path, "doe.levels", f"no level count for {', '.join(missing)}; give one per "
                                                "variable, or one count for all")
        for name, k in given.items():
            if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= 10_000:
                raise SpecError(path, f"doe.levels.{name}" if isinstance(d.levels, dict) else "doe.levels",
                                f"{shown(k)} is not a level count; allowed: an integer 1 … 10000")
        levels = tuple(given[n] for n in names)
        n = math.prod(levels)
        if n > MAX_DOE_POINTS:
            raise SpecError(path, "doe.levels", f"{' x '.join(map(str, levels))} = {n:,} points; at most "
                                                f"{MAX_DOE_POINTS:,}")
    elif d.design == "sobol":
        n = int(d.points)
        _power_of_two(path, "doe.points", n, "a Sobol' design")
    elif d.design == "file":
        file = (path.parent / str(d.file)).resolve()
        try:
            from workbench.doe import read_points

            n = len(read_points(file, _variables(path, family, shape)))
        except ValueError as exc:
            raise SpecError(path, "doe.file", str(exc)) from None
        if n == 0:
            raise SpecError(path, "doe.file", f"{file} has a header and no points")
    else:
        n = int(d.points)
    outputs = _point_outputs(path, family, shape, "doe", d.outputs, every=True)
    return Doe(design=d.design, points=n, outputs=tuple(outputs), levels=levels, seed=d.seed,
               file=None if d.file is None else str((path.parent / d.file).resolve()), chunk=d.chunk)


def _point_outputs(path: Path, family: type[Family], shape: SpecFile, table: str, given: list[str] | None,
                   every: bool) -> tuple[str, ...]:
    """The outputs a sampling study keeps per point: ``given`` (checked to be computed per point), else
    every such output (``every``) or the objectives and constraints; the objectives and constraints
    always among them."""
    per_candidate = [o.name for o in family.outputs if not o.per_design]
    wanted = [*shape.objectives, *shape.constraints]
    outputs = given if given is not None else per_candidate if every else wanted
    for i, name in enumerate(outputs):
        if name not in per_candidate:
            raise SpecError(path, f"{table}.outputs[{i}]", f"{shown(name)} is not an output computed per "
                                                           f"point; {did_you_mean(name, per_candidate)}")
    return tuple(dict.fromkeys([*outputs, *wanted]))


def _sensitivity(path: Path, family: type[Family], shape: SpecFile) -> Sensitivity | None:
    """The ``[sensitivity]`` table checked: what its method takes, a power of two of Sobol' base points,
    an even number of Morris levels, known outputs."""
    t = shape.sensitivity
    if t is None:
        return None
    _varies_variables(path, shape, "sensitivity", "a sensitivity study")
    size = "points" if t.method == "sobol" else "trajectories"
    other = "trajectories" if t.method == "sobol" else "points"
    if getattr(t, size) is None:
        raise SpecError(path, f"sensitivity.{size}", f"method {t.method!r} needs {size!r}")
    if getattr(t, other) is not None:
        raise SpecError(path, f"sensitivity.{other}", f"method {t.method!r} takes {size!r}, not {other!r}")
    if t.method == "sobol":
        _power_of_two(path, "sensitivity.points", t.points, "Saltelli's design of Sobol' base points")
    if t.method == "morris" and t.levels % 2:
        raise SpecError(path, "sensitivity.levels", f"a Morris grid needs an even number of levels, got "
                                                    f"{t.levels}")
    outputs = _point_outputs(path, family, shape, "sensitivity", t.outputs, every=False)
    return Sensitivity(method=t.method, outputs=outputs, points=t.points or 0,
                       trajectories=t.trajectories or 0, levels=t.levels, seed=t.seed,
                       resamples=t.resamples, confidence=t.confidence, chunk=t.chunk)


def _uncertainty(path: Path, family: type[Family], shape: SpecFile) -> Uncertainty | None:
    """The ``[uncertain.NAME]`` tables (each a numeric parameter of the family that is not a decision
    variable, its distribution's values in the parameter's unit) and the ``[uncertainty]`` table
    checked; the variables must have baselines, where the uncertainty is propagated."""
    from workbench import uncertainty

    if not shape.uncertain:
        if shape.uncertainty is not None:
            raise SpecError(path, "uncertainty", "no [uncertain.NAME] table gives a parameter a "
                                                 "distribution; add one per uncertain parameter")
        return None
    known = {p.name: p for p in family.parameters}
    marginals = []
    for name, u in shape.uncertain.items():
        key = f"uncertain.{name}"
        if name not in known:
            raise SpecError(path, key, f"unknown parameter of {family.name}; {did_you_mean(name, known)}")
        p = known[name]
        if p.choices or p.parse is not None:
            raise SpecError(path, key, "is not a numeric parameter; only a number can be uncertain")
        if name in shape.variables:
            raise SpecError(path, key, "is a decision variable; a parameter is either chosen (bounds) or "
                                       "uncertain (a distribution), not both")
        values = {}
        for field_name in ("mean", "sd", "median", "lower", "upper", "log_sd", "cv"):
            raw = getattr(u, field_name)
            if raw is not None:
                unit = "" if field_name in ("log_sd", "cv") else p.unit
                values[field_name] = to_si(raw, unit, path, f"{key}.{field_name}")
        try:
            marginals.append(uncertainty.marginal(u.distribution, **values))
        except ValueError as exc:
            raise SpecError(path, key, str(exc)) from None
    t = shape.uncertainty or UncertaintySpec()
    for name in t.at:
        if name not in shape.variables:
            raise SpecError(path, f"uncertainty.at.{name}", f"not a decision variable; "
                                                            f"{did_you_mean(name, shape.variables)}")
    at = {}  # a variable without a value here or a baseline is refused when the study runs
    for v in _variables(path, family, shape):
        if v.name in t.at:
            value = to_si(t.at[v.name], v.unit, path, f"uncertainty.at.{v.name}")
            if not v.lower <= value <= v.upper:
                raise SpecError(path, f"uncertainty.at.{v.name}",
                                f"{value:g} is outside the variable's bounds {v.lower:g} … {v.upper:g} "
                                f"{v.unit}")
            at[v.name] = value
        elif v.baseline is not None:
            at[v.name] = float(v.baseline)
    names = tuple(shape.uncertain)
    try:
        joint = uncertainty.JointDistribution(names, tuple(marginals), None if t.correlation is None
                                              else np.array(t.correlation, dtype=float))
    except ValueError as exc:
        raise SpecError(path, "uncertainty.correlation", f"{exc} (rows and columns in the order of the "
                                                         f"[uncertain] tables: {', '.join(names)})") from None
    replicates = REPLICATES if t.method in ("sobol", "halton") else 1
    each = t.points // replicates
    if t.method == "sobol" and each & (each - 1) or t.points % replicates:
        size = "a power of two of points" if t.method == "sobol" else "an equal number of points"
        raise SpecError(path, "uncertainty.points", f"a {t.method} sample is {replicates} scramblings of "
                        f"{size} each: got {t.points}; use e.g. {replicates * 512} or {replicates * 1024}")
    for i, q in enumerate(t.quantiles):
        if not 0.0 < q < 1.0:
            raise SpecError(path, f"uncertainty.quantiles[{i}]", f"{shown(q)} is not a probability in (0, 1)")
    outputs = _point_outputs(path, family, shape, "uncertainty", t.outputs, every=False)
    return Uncertainty(joint=joint, method=t.method, points=t.points, outputs=outputs, at=at, seed=t.seed,
                       replicates=replicates, chaos_order=t.chaos_order, quantiles=tuple(t.quantiles),
                       confidence=t.confidence, chunk=t.chunk)


def _robust(path: Path, family: type[Family], shape: SpecFile) -> Robust | None:
    """The ``[robust]`` table checked against the objectives, the constraints (a chance constraint has
    one limit, ``min`` or ``max``) and the ``[uncertain.NAME]`` tables; the common sample drawn."""
    from workbench.problems.robust_model import Statistic

    t = shape.robust
    if t is None:
        return None
    if not shape.uncertain:
        raise SpecError(path, "robust", "a robust problem needs uncertain parameters; give each a "
                                        "distribution in an [uncertain.NAME] table")
    statistics: dict[str, Any] = {}
    for name, o in t.objectives.items():
        key = f"robust.objectives.{name}"
        if name not in shape.objectives:
            raise SpecError(path, key, f"not an objective of the spec; "
                                       f"{did_you_mean(name, shape.objectives)}")
        needs = {"mean_plus_k_sd": "k", "mean_minus_k_sd": "k", "quantile": "q"}.get(o.statistic)
        for arg in ("k", "q"):
            if (getattr(o, arg) is not None) != (arg == needs):
                what = "needs" if arg == needs else "does not take"
                raise SpecError(path, f"{key}.{arg}", f"statistic {o.statistic!r} {what} {arg!r}")
        statistics[name] = Statistic(o.statistic, k=o.k or 0.0, q=o.q if o.q is not None else 0.5)
    for name, c in t.chance.items():
        key = f"robust.chance.{name}"
        limits = shape.constraints.get(name)
        if limits is None:
            raise SpecError(path, key, f"not a constraint of the spec; "
                                       f"{did_you_mean(name, shape.constraints)}")
        sides = [side for side in ("min", "max", "equal") if getattr(limits, side) is not None]
        if sides not in (["min"], ["max"]):
            raise SpecError(path, key, f"a chance constraint bounds one side: the constraint has "
                                       f"{' and '.join(sides)}; give it only min or only max")
        if name in statistics:
            raise SpecError(path, key, "is also a robust objective; an output takes one statistic")
        limit = to_si(getattr(limits, sides[0]), family.output(name).unit, path,
                      f"constraints.{name}.{sides[0]}")
        statistics[name] = Statistic("chance", q=c.probability, limit=limit, side=sides[0])
    u = _uncertainty(path, family, shape)
    assert u is not None
    if t.method == "sobol":
        _power_of_two(path, "robust.samples", t.samples, "a Sobol' sample")
    sample = u.joint.sample(t.samples, t.method, t.seed)
    settings = {"samples": t.samples, "method": t.method, "seed": t.seed,
                "statistics": {k: vars(v) for k, v in statistics.items()},
                "distributions": [m.describe() for m in u.joint.marginals], "names": list(u.joint.names),
                "correlation": None if u.joint.correlation is None else u.joint.correlation.tolist()}
    return Robust(statistics=statistics, sample=sample, joint=u.joint, settings=settings,
                  check_points=t.check_points, seed=t.seed)


def _surrogate(path: Path, family: type[Family], shape: SpecFile) -> Surrogates | None:
    """The ``[surrogate]`` table checked: a file of surrogates (``workbench surrogate`` writes one) of
    outputs of this family over its parameters."""
    from workbench.problems.surrogate_model import SurrogateModel
    from workbench.surrogates import io

    t = shape.surrogate
    if t is None:
        return None
    file = (path.parent / t.file).resolve()
    try:
        found = io.load(file)
        outputs = tuple(t.outputs if t.outputs is not None else found)
        missing = [o for o in outputs if o not in found]
        if missing:
            raise ValueError(f"{file} has no surrogate of {missing[0]}; it has {', '.join(found)}")
        SurrogateModel(family(), {o: found[o] for o in outputs})
    except ValueError as exc:
        raise SpecError(path, "surrogate.file", str(exc)) from None
    sha = hashlib.sha256(file.read_bytes()).hexdigest()
    return Surrogates(file=str(file), sha256=sha, outputs=outputs)


def load_preset(name_or_path: str | Path, roots: Roots = ()) -> SolverPreset:
    """Read and validate a solver preset: a path, or a bare name in ``solvers/`` (see :func:`resolve`)."""
    path = resolve(name_or_path, "solvers", roots)
    shape = _read_shaped(path, PresetFile)
    if shape.algorithm not in ALGORITHMS:
        raise SpecError(path, "algorithm", f"unknown algorithm {shape.algorithm!r}; "
                                           f"{did_you_mean(shape.algorithm, ALGORITHMS)}")
    for key, value in shape.options.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise SpecError(path, f"options.{key}", f"{shown(value)} is not a finite number")
    preset = SolverPreset(name=shape.name, algorithm=shape.algorithm, description=shape.description,
                          budget=shape.budget, options=dict(shape.options))
    check_preset(preset, path, "options")
    return preset


def check_preset(preset: SolverPreset, file: str | Path, key: str) -> None:
    """Raise SpecError if the preset's options (or budget) are not accepted by its algorithm."""
    try:
        resolve_options(preset)
    except ValueError as exc:
        raise SpecError(file, key, str(exc)) from None
