"""``workbench report DIR``: a store re-rendered without re-running, and its command re-run.

The re-rendered page is compared with the page ``compare`` wrote (the second
method: the same template fed from the live study), and the re-run command's
results with the stored ones, bit for bit.
"""

from __future__ import annotations

import re
import shlex
import sqlite3
from pathlib import Path

import pytest

from tests.conftest import REPO, call_cli, refused_line
from workbench.store import Store

TINY = 'name = "slsqp_tiny"\nalgorithm = "scipy.slsqp"\nbudget = 60\n'  # SLSQP, a few ms per run
_GENERATED = re.compile(r"Generated \d{4}-\d\d-\d\d \d\d:\d\d:\d\d UTC")


def _page(path: Path) -> str:
    """The page without its generation time, the one thing allowed to differ."""
    return _GENERATED.sub("Generated (time)", path.read_text(encoding="utf-8"))


def _runs(store: Path) -> list[dict]:
    """Every stored run as plain data, without its wall time (the one field a re-run may change)."""
    with Store(store) as s:
        return [{k: v for k, v in r.to_dict().items() if k != "wall_time_s"} for r in s.results()]


@pytest.fixture
def study(tmp_path) -> Path:
    """A damper-tuning comparison (2 seeds of a tiny SLSQP) from a copy of the spec in ``tmp_path/a``."""
    a = tmp_path / "a"
    (a / "problems").mkdir(parents=True)
    (a / "problems" / "damper.toml").write_text((REPO / "problems" / "damper_tuning.toml").read_text())
    (tmp_path / "tiny.toml").write_text(TINY)
    proc = call_cli("compare", "problems/damper.toml", "--solvers", str(tmp_path / "tiny.toml"),
                    "--repeats", "2", "--workers", "1", "--out", "out", cwd=a)
    assert proc.returncode == 0, proc.stderr
    return a / "out"


def test_report_after_the_spec_moved_gives_the_same_page(study, tmp_path):
    before = _page(study / "index.html")
    (study / "index.html").unlink()
    (study.parent / "problems" / "damper.toml").rename(tmp_path / "elsewhere.toml")
    proc = call_cli("report", str(study), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert _page(study / "index.html") == before
    assert "<code>workbench compare problems/damper.toml --solvers" in before


def test_the_command_shown_reproduces_the_runs_bit_for_bit(tmp_path):
    """Run from ``a``; the block's command run again in ``b`` gives the same stored results."""
    (tmp_path / "tiny.toml").write_text(TINY)
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    proc = call_cli("compare", "damper_tuning", "--solvers", str(tmp_path / "tiny.toml"), "--repeats", "2",
                    "--workers", "1", "--out", "out", cwd=a)
    assert proc.returncode == 0, proc.stderr
    with Store(a / "out" / "results.sqlite") as s:
        command = s.recipe().command
    page = (a / "out" / "index.html").read_text(encoding="utf-8")
    assert f"<code>{command}</code>" in page.replace("&#39;", "'")
    argv = shlex.split(command)
    assert argv[0] == "workbench"
    proc = call_cli(*argv[1:], cwd=b)
    assert proc.returncode == 0, proc.stderr
    first, again = _runs(a / "out" / "results.sqlite"), _runs(b / "out" / "results.sqlite")
    assert len(first) == 2 and again == first  # deterministic SLSQP from the seeded start: exact


def test_a_run_directory_reports_as_a_comparison_of_one_run(tmp_path):
    proc = call_cli("run", "damper_tuning", "--solver", str(REPO / "solvers" / "slsqp.toml"), "--out", "r",
                    cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert call_cli("report", "r", cwd=tmp_path).returncode == 0
    page = (tmp_path / "r" / "index.html").read_text(encoding="utf-8")
    assert "Solver comparison · 1 solver · 1 run" in page and 'id="reproduction"' in page


def test_a_directory_without_a_store_is_refused(tmp_path):
    (tmp_path / "empty").mkdir()
    line = refused_line(call_cli("report", "empty", cwd=tmp_path))
    assert line == ("error: empty: holds no results store (results.sqlite); give a directory that "
                    "'workbench compare' or 'workbench run' wrote")
    assert not (tmp_path / "empty" / "results.sqlite").exists()  # nothing created


def test_a_store_without_the_texts_is_refused(study, tmp_path):
    with sqlite3.connect(study / "results.sqlite") as db:  # as a store from before the table
        db.execute("DROP TABLE provenance")
    (study / "index.html").unlink()
    line = refused_line(call_cli("report", str(study), cwd=tmp_path))
    assert "results.sqlite: provenance: keeps no spec and preset texts" in line
    assert not (study / "index.html").exists()


def test_a_changed_data_file_is_refused(tmp_path):
    """The CoG readings edited after the run: the stored runs no longer belong to the spec."""
    (tmp_path / "problems").mkdir()
    for name in ("cog_identification.toml", "cog_readings.csv"):
        (tmp_path / "problems" / name).write_text((REPO / "problems" / name).read_text())
    assert call_cli("run", "problems/cog_identification.toml", "--solver", "wls", "--out", "r",
                    cwd=tmp_path).returncode == 0
    csv = tmp_path / "problems" / "cog_readings.csv"
    csv.write_text(csv.read_text() + "\n")
    line = refused_line(call_cli("report", "r", cwd=tmp_path))
    assert "is not the one its runs were made with" in line
