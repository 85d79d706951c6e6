"""The ride and energy reports open in headless Chromium and show the views ride engineers expect.

Each spec runs through ``workbench compare`` (in-process) with a small solver, and the page is
checked by ``check_page`` (no console errors, no network, no empty SVG, no sideways overflow) for
its ride views and for the numbers the run stored.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from tests.conftest import REPO, call_cli
from workbench.report.formatting import format_number

SMALL_PSO = """name = "pso_small"
algorithm = "pymoo.pso"
description = "PSO, 20 particles, 120 evaluations (a report check, not a study)"
budget = 120

[options]
pop_size = 20
"""


@pytest.fixture
def small_pso(tmp_path: Path) -> Path:
    path = tmp_path / "pso_small.toml"
    path.write_text(SMALL_PSO)
    return path


def _compare(spec: str, solvers: str, out: Path) -> Path:
    proc = call_cli("compare", str(REPO / "problems" / f"{spec}.toml"), "--solvers", solvers,
                    "--repeats", "1", "--out", str(out))
    assert proc.returncode == 0, (proc.stdout, proc.stderr)
    return out / "index.html"


def _stored_outputs(out: Path) -> list[dict]:
    with sqlite3.connect(out / "results.sqlite") as db:
        return [json.loads(row[0]).get("outputs", {}) for row in db.execute("SELECT result_json FROM runs")]


def _captions(probe: dict) -> list[str]:
    return [line for line in probe["text"].splitlines() if line.startswith("Figure ")]


@pytest.mark.slow  # 20 s: the full-car family's report, as its family browser case (issue 12)
def test_full_car_report_shows_seat_psd_and_transmissibilities(small_pso, check_page, tmp_path: Path):
    page = _compare("full_car_tuning", str(small_pso), tmp_path / "full_car")
    probe = check_page(page)
    captions = " | ".join(_captions(probe))
    for view in ("Wk-weighted vertical seat acceleration PSD", "Heave transmissibility",
                 "Pitch transmissibility", "Roll transmissibility"):
        assert view in captions, (view, captions)
    (outputs,) = _stored_outputs(tmp_path / "full_car")
    assert format_number(outputs["seat_vtv"]) in probe["text"]  # the stored optimum is what the page shows


def test_harvesting_report_shows_power_against_speed(small_pso, check_page, tmp_path: Path):
    page = _compare("harvesting_damper", str(small_pso), tmp_path / "harvest")
    probe = check_page(page)
    captions = " | ".join(_captions(probe))
    assert "against speed" in captions and "Fig. 4.10" in captions, captions
    assert "against the load resistance" in captions, captions
    (outputs,) = _stored_outputs(tmp_path / "harvest")
    assert format_number(outputs["load_power"]) in probe["text"]


SMALL_NSGA2 = """name = "nsga2_small"
algorithm = "pymoo.nsga2"
description = "NSGA-II, 20 individuals, 200 evaluations (a report check, not a study)"
budget = 200

[options]
pop_size = 20
"""


@pytest.mark.slow  # 13 s: a full-car Pareto study
def test_full_car_pareto_report_marks_the_baseline_on_every_projection(check_page, tmp_path: Path):
    preset = tmp_path / "nsga2_small.toml"
    preset.write_text(SMALL_NSGA2)
    page = _compare("full_car_pareto", str(preset), tmp_path / "pareto")
    probe = check_page(page)
    captions = " | ".join(_captions(probe))
    assert "the baseline design (star)" in captions and "three pairwise projections" in captions, captions
    # the front's SVG (the page's last): three panels for the three pairs of objectives
    front = page.read_text().rsplit("<svg", 1)[1]
    assert all(f'id="axes_{k}"' in front for k in (1, 2, 3))
    for pair in (("seat_vtv", "tyre_load_ratio_worst"), ("seat_vtv", "harvested_power"),
                 ("tyre_load_ratio_worst", "harvested_power")):
        assert all(name in front for name in pair)
