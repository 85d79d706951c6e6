"""The presets in solvers/*.toml, option validation, and the docs that list the options."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from workbench.result import STATUSES
from workbench.solvers import ALGORITHMS, SolverPreset, resolve_options, solve

REPO = Path(__file__).resolve().parents[2]
PRESETS = sorted((REPO / "solvers").glob("*.toml"))
MINE = {"ga": "pymoo.ga", "de": "pymoo.de", "pso": "pymoo.pso", "nsga2": "pymoo.nsga2",
        "ipopt": "casadi.ipopt", "slsqp": "scipy.slsqp"}


def test_the_presets_exist():
    assert set(MINE) <= {p.stem for p in PRESETS}


@pytest.mark.parametrize("path", PRESETS, ids=[p.stem for p in PRESETS])
def test_preset_parses_and_its_options_are_accepted(path):
    raw = tomllib.loads(path.read_text())
    assert set(raw) == {"name", "algorithm", "description", "budget", "options"}
    assert raw["name"] == path.stem
    assert raw["algorithm"] in ALGORITHMS
    assert isinstance(raw["budget"], int) and raw["budget"] >= 1 and raw["description"]
    preset = SolverPreset(raw["name"], raw["algorithm"], raw["description"], raw["budget"],
                          raw["options"])
    options = resolve_options(preset)
    assert set(options) == set(ALGORITHMS[raw["algorithm"]].options)


@pytest.mark.parametrize(("name", "expected"), [
    ("ga", {"pop_size": 50}), ("de", {"pop_size": 40, "CR": 0.9, "F": 0.8}),
    ("pso", {"pop_size": 40}), ("nsga2", {"pop_size": 100}),
    ("ipopt", {"starts": 8, "tol": 1e-10, "points": 21}), ("slsqp", {"starts": 8}),
])
def test_preset_defaults(name, expected):
    raw = tomllib.loads((REPO / "solvers" / f"{name}.toml").read_text())
    assert raw["algorithm"] == MINE[name]
    assert {k: raw["options"][k] for k in expected} == expected


def test_unknown_option_is_a_clear_error_before_anything_runs(circle):
    bad = SolverPreset("ga", "pymoo.ga", budget=100, options={"popsize": 20})
    with pytest.raises(ValueError, match=r"unknown option 'popsize' for pymoo\.ga; allowed: "
                                         r"crossover_eta, crossover_prob, mutation_eta, pop_size"):
        solve(circle, bad, 0)


@pytest.mark.parametrize(("algorithm", "options", "budget", "message"), [
    ("pymoo.ga", {"pop_size": "20"}, 100, "'pop_size' must be int"),
    ("pymoo.ga", {"pop_size": 1}, 100, "'pop_size' = 1 must be >= 2"),
    ("pymoo.ga", {"pop_size": True}, 100, "'pop_size' must be int"),
    ("pymoo.de", {"variant": "DE/foo/1/bin"}, 100, "allowed: 'DE/rand/1/bin'"),
    ("pymoo.de", {"CR": 1.5}, 100, "'CR' = 1.5 must be <= 1"),
    ("pymoo.nsga2", {}, 50, "budget 50 is smaller than pop_size 100"),
    ("casadi.ipopt", {"sampling": "sobol"}, 100, "allowed: 'lhs', 'uniform'"),
    ("scipy.slsqp", {}, 0, "budget must be an integer >= 1"),
    ("nosuch.solver", {}, 100, "unknown algorithm 'nosuch.solver'; registered: casadi.ipopt"),
])
def test_bad_values_are_clear_errors(circle, algorithm, options, budget, message):
    with pytest.raises(ValueError, match=message.replace(".", r"\.").replace("(", r"\(")):
        solve(circle, SolverPreset("bad", algorithm, budget=budget, options=options), 0)


def test_a_float_option_accepts_an_int():
    assert resolve_options(SolverPreset("d", "pymoo.de", options={"F": 1}))["F"] == 1


def _toml(value) -> str:
    if value is None:  # not set: the problem's own value
        return "the spec's"
    if isinstance(value, bool):
        return "true" if value else "false"
    return f'"{value}"' if isinstance(value, str) else repr(value)


def test_docs_describe_every_option_with_its_default_and_every_status():
    text = (REPO / "docs" / "solvers.md").read_text()
    for algorithm, record in ALGORITHMS.items():
        section = text.split(f"### `{algorithm}`")[1].split("\n## ")[0].split("\n### ")[0]
        for name, option in record.options.items():
            assert f"| `{name}` | `{_toml(option.default)}` |" in section, (algorithm, name)
    for status in STATUSES:
        assert f"| `{status}` |" in text, status
