"""What a report needs to be rebuilt and its runs reproduced: a study's :class:`~workbench.store.Recipe`.

``recipe(spec, presets, command)`` collects the spec's TOML text, each preset as
TOML (budget and options as run), the data files' sha256, the library versions
(:func:`environment`) and the command; :func:`workbench.study.compare_all` stores
it beside the runs. ``rebuild(recipe)`` turns the stored texts back into the spec
and presets, so ``workbench report DIR`` works after the spec file moved.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
import math
import os
import platform
import re
import tempfile
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from workbench.problems import FAMILIES
from workbench.solvers import SolverPreset
from workbench.spec import Spec, SpecError, load_preset, load_spec
from workbench.store import DataFile, Recipe

PACKAGES = {"NumPy": "numpy", "SciPy": "scipy", "CasADi": "casadi", "pymoo": "pymoo",
            "python-control": "control", "slycot": "slycot"}
"""Shown name to distribution name of each library whose version a report records."""
_IPOPT_LIBRARY = re.compile(r"libipopt[.-](?:so\.)?(\d+\.\d+\.\d+)")
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


@functools.cache
def environment() -> dict[str, str]:
    """Python, the libraries of :data:`PACKAGES` and CasADi's IPOPT with their versions, and the platform.

    A library that is not installed reads ``"not installed"``.
    """
    versions = {"Python": platform.python_version()}
    for shown, dist in PACKAGES.items():
        try:
            versions[shown] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            versions[shown] = "not installed"
    versions["IPOPT (CasADi's)"] = ipopt_version()
    versions["platform"] = platform.platform()
    return versions


def ipopt_version() -> str:
    """The version of the IPOPT library CasADi ships, read from its file name (``libipopt.so.3.14.19``);
    ``"unknown"`` if CasADi has none."""
    try:
        files = importlib.metadata.files("casadi") or []
    except importlib.metadata.PackageNotFoundError:
        return "unknown"
    found = sorted({m.group(1) for f in files if (m := _IPOPT_LIBRARY.search(Path(str(f)).name))})
    return found[-1] if found else "unknown"


def shown_path(path: str | Path, cwd: str | Path) -> str:
    """``path`` relative to ``cwd`` when it lies below it, else absolute."""
    path = Path(path).resolve()
    try:
        return path.relative_to(Path(cwd).resolve()).as_posix()
    except ValueError:
        return path.as_posix()


def data_files(spec: Spec) -> tuple[DataFile, ...]:
    """The data files the spec's file parameters (``Parameter.file``) name, each with its sha256 and its
    path relative to the spec's folder (as a spec names it)."""
    folder = Path(spec.path).resolve().parent
    names = [p.name for p in FAMILIES[spec.family].parameters if p.file and p.name in spec.parameters]
    return tuple(DataFile(name, Path(os.path.relpath(str(spec.parameters[name]), folder)).as_posix(),
                          hashlib.sha256(Path(str(spec.parameters[name])).read_bytes()).hexdigest())
                 for name in names)


def preset_toml(preset: SolverPreset) -> str:
    """The preset as a TOML file that :func:`~workbench.spec.load_preset` reads back to the same sha256."""
    lines = [f"name = {_toml(preset.name)}", f"algorithm = {_toml(preset.algorithm)}",
             f"description = {_toml(preset.description)}", f"budget = {preset.budget}"]
    if preset.options:
        lines += ["", "[options]", *(f"{_key(k)} = {_toml(v)}" for k, v in preset.options.items())]
    return "\n".join(lines) + "\n"


def _key(name: str) -> str:
    return name if _BARE_KEY.fullmatch(name) else json.dumps(name)


def _toml(value: Any) -> str:
    """A TOML value: strings as basic strings (JSON's escapes are TOML's), tables inline."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else
                                                         "inf" if value > 0 else "-inf")
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_key(str(k))} = {_toml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, Iterable):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"a preset option of type {type(value).__name__} cannot be written as TOML")


def recipe(spec: Spec, presets: Sequence[SolverPreset], command: str,
           cwd: str | Path | None = None) -> Recipe:
    """The :class:`~workbench.store.Recipe` of a study of ``spec`` with ``presets`` run by ``command``
    in ``cwd`` (default the working directory)."""
    cwd = Path.cwd() if cwd is None else Path(cwd)
    path = Path(spec.path)
    return Recipe(spec_sha256=spec.sha256, spec_path=shown_path(path, cwd),
                  spec_folder=str(path.resolve().parent), spec_toml=path.read_text(encoding="utf-8"),
                  presets={p.sha256: preset_toml(p) for p in presets}, command=command,
                  cwd=str(cwd.resolve()),
                  environment=environment(), data_files=data_files(spec))


def python_call(spec: Spec, presets: Sequence[SolverPreset], seeds: Sequence[int], store: str | Path) -> str:
    """The statement that :func:`workbench.study.compare` ran, as a recipe's command."""
    seeds = list(seeds)
    shown = (f"range({seeds[0]}, {seeds[-1] + 1})" if seeds == list(range(seeds[0], seeds[-1] + 1))
             else repr(seeds)) if seeds else "[]"
    return (f"workbench.study.compare({shown_path(spec.path, Path.cwd())!r}, "
            f"{[p.name for p in presets]!r}, seeds={shown}, store={str(store)!r})  "
            "# Python API; the presets as stored below")


def rebuild(recipe: Recipe) -> tuple[Spec, list[SolverPreset]]:
    """The spec and presets of a recipe, from its stored texts.

    The spec is read from its text under its own file name, its relative data-file
    paths resolving in :attr:`~workbench.store.Recipe.spec_folder` as when it ran.

    Raises
    ------
    SpecError
        A text that no longer loads, a data file that is gone, or a spec or preset whose hash is not
        the one its runs are stored under (a data file changed since).
    """
    name = Path(recipe.spec_path).name
    with tempfile.TemporaryDirectory(prefix="workbench-report-") as tmp:
        text = tomllib.loads(recipe.spec_toml)
        parameters, family = text.get("parameters", {}), FAMILIES.get(text.get("family", ""))
        files = [str(parameters[p.name]) for p in (family.parameters if family else ())
                 if p.file and isinstance(parameters.get(p.name), str)]
        for table in ("doe", "surrogate"):  # a CSV design, a file of surrogates beside the spec
            named = text.get(table, {}).get("file") if isinstance(text.get(table), dict) else None
            files += [named] if isinstance(named, str) else []
        ups = max((Path(f).parts.count("..") for f in files if not Path(f).is_absolute()), default=0)
        folder = Path(tmp, *["s"] * ups)  # deep enough for "../data.csv" to stay inside tmp
        folder.mkdir(parents=True, exist_ok=True)
        for f in files:
            if not Path(f).is_absolute():
                link = Path(os.path.normpath(folder / f))
                link.parent.mkdir(parents=True, exist_ok=True)
                link.symlink_to(Path(recipe.spec_folder, f).resolve())
        (folder / name).write_text(recipe.spec_toml, encoding="utf-8")
        spec = load_spec(folder / name)
        if spec.sha256 != recipe.spec_sha256:
            raise SpecError(recipe.spec_path, "", "the spec or a data file it names is not the one its runs "
                                                  f"were made with (sha256 {spec.sha256[:12]}, stored runs "
                                                  f"{recipe.spec_sha256[:12]}); re-run the study instead")
        presets = []
        for i, (sha, text) in enumerate(recipe.presets.items()):
            path = Path(tmp, f"preset{i}.toml")
            path.write_text(text, encoding="utf-8")
            preset = load_preset(path)
            if preset.sha256 != sha:
                raise SpecError(recipe.spec_path, f"preset {preset.name}", "its stored text does not read "
                                                                           "back to the preset its runs used")
            presets.append(preset)
    return spec, presets
