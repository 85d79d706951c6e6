"""Shared test helpers: the CLI run the way users run it, and spec files to break."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
WORKBENCH = shutil.which("workbench", path=str(Path(sys.executable).parent)) or "workbench"


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the installed ``workbench`` console script; capture its output."""
    env = {**os.environ, "COLUMNS": "120"}
    return subprocess.run([WORKBENCH, *args], cwd=cwd or REPO, env=env, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def spec_text() -> str:
    """The damper-tuning spec, to edit into broken variants."""
    return (REPO / "problems" / "damper_tuning.toml").read_text()
