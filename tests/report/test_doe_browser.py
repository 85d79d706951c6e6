"""The design-of-experiments page of three families in Chromium at 1400 and 800 px: nothing broken or
clipped, every plot's axes labelled with units, and the answer's best point the store's own (read
back with plain SQL)."""

from __future__ import annotations

import re
import sqlite3
from pathlib import Path

import pytest

from tests.conftest import REPO, call_cli
from tests.report.test_family_reports_browser import _check_plots

CASES = {"damper_tuning": ("accel_wk_rms", "MIN", "256"),
         "tractive_efficiency_rigid_wheel": ("tractive_efficiency", "MAX", None),
         "tractor_ballast_drawbar": ("drawbar_pull", "MAX", "400")}


@pytest.fixture(scope="module")
def doe_pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("doe")
    pages = {}
    for name, (_, _, points) in CASES.items():
        out = root / name
        args = ["doe", name, "--workers", "1", "--out", str(out), *(["--points", points] if points else [])]
        proc = call_cli(*args, cwd=REPO)
        assert proc.returncode == 0, proc.stderr
        pages[name] = out
    return pages


# every page at laptop width; one at 800 px, where a wide table would be clipped (the same template)
@pytest.mark.parametrize(("name", "width"),
                         [*((n, 1400) for n in sorted(CASES)), ("tractor_ballast_drawbar", 800)])
def test_a_doe_page_in_the_browser(name: str, width: int, doe_pages, check_page):
    out = doe_pages[name]
    probe = check_page(out / "index.html", width=width)
    assert not probe["clippedTables"], probe["clippedTables"]
    _check_plots(probe["plots"])
    assert sum("Main effects on" in p["caption"] for p in probe["plots"]) >= 1
    assert any("over every variable" in p["caption"] for p in probe["plots"])  # the scatter matrix
    assert any("minimised) over" in p["caption"] or "maximised) over" in p["caption"]
               for p in probe["plots"])  # a response surface (the probe keeps 80 characters of a caption)
    objective, best, _ = CASES[name]
    with sqlite3.connect(out / "results.sqlite") as db:
        (table,) = db.execute("SELECT points_table FROM samplings").fetchone()
        sql = f'SELECT {best}("output.{objective}") FROM {table} WHERE feasible = 1'
        (value,) = db.execute(sql).fetchone()
        (n_ok,) = db.execute(f"SELECT COUNT(*) FROM {table} WHERE feasible = 1").fetchone()
    text = probe["text"]
    shown = re.search(rf"Best feasible {objective} \((?:min|max)\): ([\d.,]+)", text)
    assert shown is not None, text[:600]
    assert float(shown.group(1).replace(",", "")) == pytest.approx(value, rel=5e-6)  # 6 digits shown
    assert f"{n_ok:,} of" in text
