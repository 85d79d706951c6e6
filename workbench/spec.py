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
import tomllib
import types
import typing
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any, Literal

import pint
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from workbench.problems import FAMILIES
from workbench.problems.base import Constraint, Family, Objective, Problem, Variable
from workbench.solvers import ALGORITHMS, SolverPreset, resolve_options
from workbench.solvers.base import DESIGNS

REPO_ROOT = Path(__file__).resolve().parent.parent
Raw = float | int | str


class SpecError(ValueError):
    """A user mistake in a spec or preset file: one line, file and key path first."""

    def __init__(self, file: str | Path, key: str, message: str):
        self.file, self.key, self.message = str(file), key, message
        super().__init__(f"{self.file}: {key}: {message}" if key else f"{self.file}: {message}")


# --------------------------------------------------------------- file shape
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=False)


class VariableSpec(_Strict):
    lower: Raw
    upper: Raw
    baseline: Raw | None = None
    description: str = ""


class ObjectiveSpec(_Strict):
    sense: Literal["min", "max"] = "min"
    description: str = ""


class ConstraintSpec(_Strict):
    max: Raw | None = None
    min: Raw | None = None
    equal: Raw | None = None
    description: str = ""


class StudySpec(_Strict):
    solvers: list[str] = Field(min_length=1)
    repeats: int = Field(30, ge=1, le=10000)
    budget: int | None = Field(None, ge=1)
    first_seed: int = Field(0, ge=0)


class SpecFile(_Strict):
    family: str
    name: str | None = None
    title: str = ""
    description: str = ""
    parameters: dict[str, Raw] = {}
    variables: dict[str, VariableSpec] = {}
    objectives: dict[str, ObjectiveSpec] = Field(min_length=1)
    constraints: dict[str, ConstraintSpec] = {}
    study: StudySpec | None = None


class PresetFile(_Strict):
    name: str
    algorithm: str
    description: str = ""
    budget: int = Field(5000, ge=1)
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

    @property
    def sha256(self) -> str:
        """Hash of what defines the problem (not the study): same problem, same hash.

        A data-file parameter counts by its content, not by where the file lies."""
        files = {p.name for p in FAMILIES[self.family].parameters if p.file}
        parameters = {k: ("sha256:" + hashlib.sha256(Path(str(v)).read_bytes()).hexdigest()
                          if k in files else v) for k, v in self.parameters.items()}
        body = {"family": self.family, "parameters": parameters,
                "variables": [vars(v) for v in self.variables],
                "objectives": [vars(o) for o in self.objectives],
                "constraints": [vars(c) for c in self.constraints]}
        return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()

    def build(self) -> Problem:
        """The Problem this spec states."""
        return Problem(name=self.name, family=FAMILIES[self.family](), parameters=dict(self.parameters),
                       variables=list(self.variables), objectives=list(self.objectives),
                       constraints=list(self.constraints), title=self.title,
                       spec_sha256=self.sha256)


# --------------------------------------------------------------- units
@cache
def units() -> pint.UnitRegistry:
    return pint.UnitRegistry()


def to_si(value: Raw, unit: str, file: str | Path, key: str) -> float:
    """Convert ``value`` (a number in ``unit``'s SI form, or a string with units) to SI."""
    if isinstance(value, bool):
        raise SpecError(file, key, f"{value!r} is not a number")
    if isinstance(value, int | float):
        return float(value)
    ureg = units()
    try:
        q = ureg.Quantity(value)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError, SyntaxError) as exc:
        raise SpecError(file, key, f"cannot read {value!r} as a quantity ({exc})") from None
    target = ureg.Quantity(1, unit or "dimensionless")
    if not q.is_compatible_with(target):
        have = q.dimensionality if str(q.dimensionality) != "dimensionless" else "no units"
        raise SpecError(file, key, f"{value!r} has dimension {have}; expected a quantity "
                                   f"convertible to {unit or 'a plain number'} ({target.dimensionality})")
    base = target.to_base_units().magnitude  # SI value of one `unit`
    return float(q.to_base_units().magnitude / base)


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
    return SpecError(file, key, f"{err['msg']} (got {err.get('input')!r})")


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


def resolve(name_or_path: str | Path, folder: str) -> Path:
    """A path as given, else ``folder/NAME.toml`` under the working directory or the repo."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists() or len(p.parts) > 1:
        return p
    for base in (Path.cwd(), REPO_ROOT):
        candidate = base / folder / f"{p}.toml"
        if candidate.exists():
            return candidate
    return p


# --------------------------------------------------------------- loaders
def load_spec(path: str | Path) -> Spec:
    """Read and validate a problem spec (see ``docs/spec.md``)."""
    path = resolve(path, "problems")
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
    return Spec(path=str(path), name=shape.name or path.stem, family=shape.family,
                title=shape.title, description=shape.description,
                parameters=parameters,
                variables=_variables(path, family, shape),
                objectives=_objectives(path, family, shape),
                constraints=_constraints(path, family, shape),
                study=_study(path, shape, tunes=bool(shape.variables)))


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
            if raw not in p.choices:
                raise SpecError(path, key, f"{raw!r} is not allowed; allowed: {', '.join(p.choices)}")
            values[p.name] = str(raw)
        elif p.parse is not None:
            if p.file and isinstance(raw, str):
                raw = str((path.parent / raw).resolve())
            try:
                values[p.name] = p.parse(raw)
            except ValueError as exc:
                raise SpecError(path, key, str(exc)) from None
        else:
            values[p.name] = to_si(raw, p.unit, path, key)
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
        lo, hi = to_si(v.lower, p.unit, path, f"{key}.lower"), to_si(v.upper, p.unit, path, f"{key}.upper")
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


def _study(path: Path, shape: SpecFile, tunes: bool) -> Study | None:
    if shape.study is None:
        return None
    for i, name in enumerate(shape.study.solvers):
        if not resolve(name, "solvers").exists():
            raise SpecError(path, f"study.solvers[{i}]", f"no solver preset {name!r}; "
                                                         f"{did_you_mean(name, preset_names())}")
        algorithm = load_preset(name).algorithm
        if not tunes and algorithm not in DESIGNS:
            raise SpecError(path, f"study.solvers[{i}]", f"{name!r} ({algorithm}) tunes decision "
                                                         "variables and this spec has none; give "
                                                         "[variables] or use a design: "
                                                         + ", ".join(sorted(DESIGNS)))
    s = shape.study
    return Study(solvers=list(s.solvers), repeats=s.repeats, budget=s.budget, first_seed=s.first_seed)


def preset_names() -> list[str]:
    """Names of the presets in ``solvers/`` (working directory first, then the repo)."""
    names = set()
    for base in (Path.cwd(), REPO_ROOT):
        names.update(p.stem for p in (base / "solvers").glob("*.toml"))
    return sorted(names)


def load_preset(name_or_path: str | Path) -> SolverPreset:
    """Read and validate a solver preset (``solvers/NAME.toml`` or a path)."""
    path = resolve(name_or_path, "solvers")
    if not path.exists() and path.suffix != ".toml":
        raise SpecError(path, "", f"no solver preset {str(name_or_path)!r}; "
                                  f"{did_you_mean(str(name_or_path), preset_names())}")
    shape = _read_shaped(path, PresetFile)
    if shape.algorithm not in ALGORITHMS:
        raise SpecError(path, "algorithm", f"unknown algorithm {shape.algorithm!r}; "
                                           f"{did_you_mean(shape.algorithm, ALGORITHMS)}")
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
