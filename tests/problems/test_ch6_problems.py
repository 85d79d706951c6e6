"""Book Ch. 6 problems 1, 2 and 4 through `workbench evaluate --json`, against the corrected answers."""

from __future__ import annotations

import json

import pytest


def _outputs(cli, spec: str, *sets: str) -> dict[str, float]:
    args = ["evaluate", f"problems/{spec}.toml", "--json"]
    for s in sets:
        args += ["--set", s]
    run = cli(*args)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)["outputs"]


def test_problem_1a_level_ground(cli):
    out = _outputs(cli, "ch6_problem1", "slope=0")
    assert out["gross_traction"] / 1e3 == pytest.approx(24.4, abs=0.05)
    assert out["traction_coefficient"] == pytest.approx(1.04, abs=0.005)


def test_problem_1b_on_the_stated_10_degree_slope(cli):
    out = _outputs(cli, "ch6_problem1")  # baseline slope 10°; the book's 16 kN, 0.86 are at 15°
    assert out["gross_traction"] / 1e3 == pytest.approx(18.5, abs=0.05)
    assert out["traction_coefficient"] == pytest.approx(0.93, abs=0.005)
    at15 = _outputs(cli, "ch6_problem1", "slope=15 deg")
    assert at15["gross_traction"] / 1e3 == pytest.approx(16.0, abs=0.1)
    assert at15["traction_coefficient"] == pytest.approx(0.86, abs=0.005)


def test_problem_2_lugged_and_smooth(cli):
    out = _outputs(cli, "ch6_problem2")
    assert out["contact_pressure"] == pytest.approx(60e3)
    assert out["maximum_thrust"] / 1e3 == pytest.approx(3.6, abs=0.005)
    assert out["smooth_thrust"] / 1e3 == pytest.approx(1.65, abs=0.005)


def test_problem_4_hitch_height(cli):
    out = _outputs(cli, "ch6_problem4")
    assert out["stability_height"] == pytest.approx(0.795, abs=0.0005)  # 0.80 m to two digits
