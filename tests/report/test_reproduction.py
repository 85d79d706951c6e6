"""The reproduction block: command, embedded spec, data-file hashes and versions, open when printed.

Each number is checked against an independent source: versions against
``importlib.metadata`` (and IPOPT's against the banner IPOPT itself prints), the
embedded spec against the spec file parsed by ``tomllib``, a data file's hash
against ``hashlib`` over the file's bytes.
"""

from __future__ import annotations

import hashlib
import html
import importlib.metadata
import os
import re
import sqlite3
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tests.conftest import REPO, call_cli
from workbench.report import provenance
from workbench.spec import load_preset, load_spec
from workbench.store import Store

TINY = 'name = "slsqp_tiny"\nalgorithm = "scipy.slsqp"\nbudget = 60\n'  # a few ms per run


def _block(page: Path) -> str:
    text = page.read_text(encoding="utf-8")
    return text[text.index('<section id="reproduction">'):]


def _cells(block: str) -> dict[str, str]:
    """The versions table: software name to version."""
    rows = re.findall(r"<tr><th>([^<]+)</th><td><code>([^<]*)</code></td></tr>", block)
    return {html.unescape(k): html.unescape(v) for k, v in rows}


@pytest.fixture(scope="module")
def cog_page(tmp_path_factory) -> Path:
    """A WLS run of the CoG spec (it names a CSV), made from a working directory outside the repo."""
    cwd = tmp_path_factory.mktemp("cog")
    proc = call_cli("run", str(REPO / "problems" / "cog_identification.toml"), "--solver", "wls",
                    "--out", "out", cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return cwd / "out" / "index.html"


def test_the_versions_are_the_installed_ones(cog_page):
    shown = _cells(_block(cog_page))
    for name, dist in provenance.PACKAGES.items():
        assert shown[name] == importlib.metadata.version(dist), name
    assert shown["Python"] == ".".join(map(str, sys.version_info[:3]))


def test_the_ipopt_version_is_the_one_ipopt_prints():
    """IPOPT's banner ("This is Ipopt version 3.14.19") from a solve in a child process, independent
    of the library file name the block reads."""
    script = ("import casadi as ca; x = ca.SX.sym('x'); "
              "ca.nlpsol('s', 'ipopt', {'x': x, 'f': (x - 1) ** 2})(x0=0)")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    printed = re.search(r"This is Ipopt version (\d+\.\d+\.\d+)", out)
    assert printed and provenance.ipopt_version() == printed.group(1)


def test_the_embedded_spec_parses_back_to_the_spec_file(cog_page):
    block = _block(cog_page)
    embedded = re.search(r'<pre class="toml"><code>(.*?)</code></pre>', block, re.S)
    spec_file = REPO / "problems" / "cog_identification.toml"
    assert tomllib.loads(html.unescape(embedded.group(1))) == tomllib.loads(spec_file.read_text())
    assert "<details>" in block and f"<code>{spec_file.as_posix()}</code>" in block  # outside the cwd


def test_a_data_file_hash_is_hashlibs_over_its_bytes(cog_page):
    csv = REPO / "problems" / "cog_readings.csv"
    row = re.search(r"<tr><td><code>([^<]+)</code></td><td><code>readings</code></td>"
                    r'<td class="hash">([0-9a-f]{64})</td></tr>', _block(cog_page))
    assert row, "no data-file row"
    assert row.group(1) == "cog_readings.csv"  # relative to the spec, as the spec names it
    assert row.group(2) == hashlib.sha256(csv.read_bytes()).hexdigest()


def test_the_command_is_the_one_given(cog_page):
    block = _block(cog_page)
    spec = (REPO / "problems" / "cog_identification.toml").as_posix()
    assert f"<code>workbench run {spec} --solver wls --out out</code>" in block
    assert f"Run from <code>{cog_page.parent.parent.resolve()}</code>" in block


def test_a_preset_as_stored_reads_back_to_its_hash(tmp_path):
    """A preset with a nested table option survives the TOML writer: same sha256 as the original."""
    original = tmp_path / "a.toml"
    original.write_text('name = "ga_x"\nalgorithm = "pymoo.ga"\nbudget = 77\ndescription = "q\\"uote"\n'
                        "[options]\npop_size = 12\n")
    preset = load_preset(original)
    again = tmp_path / "b.toml"
    again.write_text(provenance.preset_toml(preset))
    assert load_preset(again).sha256 == preset.sha256


def test_an_old_store_without_the_table_opens_and_reports(tmp_path, monkeypatch):
    """A store from before the provenance table: its runs read, compare adds the table, and a page
    rendered from results alone says what is missing."""
    from workbench import study
    from workbench.report import render_comparison

    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(TINY)
    outcome = study.compare("damper_tuning", ["tiny.toml"], seeds=[0], store="old.sqlite")
    with sqlite3.connect("old.sqlite") as db:  # make it an old store
        db.execute("DROP TABLE provenance")
    with Store("old.sqlite") as store:
        assert store.recipe() is None and len(store.results()) == 1
    page = render_comparison(load_spec("damper_tuning").build(), outcome.results, tmp_path / "r")
    block = _block(page)
    assert "Not recorded: the command, the spec" in block
    assert _cells(block)["NumPy"] == importlib.metadata.version("numpy")
    again = study.compare("damper_tuning", ["tiny.toml"], seeds=[0], store="old.sqlite")
    assert again.ran_now == 0
    with Store("old.sqlite") as store:
        assert store.recipe().command.startswith("workbench.study.compare('")


def test_printing_opens_every_collapsed_section(cog_page, browser):
    """Under print media the content of every closed <details> is rendered; on screen none is."""
    page = browser.new_page()
    page.goto(cog_page.resolve().as_uri(), wait_until="load")
    probe = """() => [...document.querySelectorAll('details:not([open]) > :not(summary)')]
        .map(e => e.checkVisibility())"""
    closed = page.evaluate(probe)
    assert len(closed) >= 3 and not any(closed)  # parameters, spec, preset: collapsed on screen
    page.emulate_media(media="print")
    assert page.evaluate(probe) == [True] * len(closed)
    page.close()


def test_the_block_is_on_the_page(cog_page, check_page):
    probe = check_page(cog_page)
    assert "Reproduction" in probe["text"] and "slycot" in probe["text"]
    assert "workbench run " in probe["text"]
    assert os.path.getsize(cog_page) < 2_000_000  # self-contained and small
