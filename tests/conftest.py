"""Shared test helpers: the CLI run the way users run it, and spec files to break."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parent.parent
WORKBENCH = shutil.which("workbench", path=str(Path(sys.executable).parent)) or "workbench"


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the installed ``workbench`` console script; capture its output."""
    env = {**os.environ, "COLUMNS": "120"}
    return subprocess.run([WORKBENCH, *args], cwd=cwd or REPO, env=env, capture_output=True,
                          text=True, timeout=timeout)


def refused_line(proc: subprocess.CompletedProcess) -> str:
    """The one line a refused command prints, after checking it is refused as bad input: exit 2,
    one line, no traceback."""
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    line = proc.stderr.strip()
    assert "\n" not in line and "Traceback" not in line, line
    return line


def call_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """``workbench.cli.main(args)`` in this process, its output captured, like :func:`run_cli`.

    The command runs in ``cwd`` (default the repository) and its exit code,
    stdout and stderr come back as a CompletedProcess. Use :func:`run_cli`
    only where the process boundary is what a test is about (signals, kill -9).
    """
    import contextlib
    import io

    from workbench import cli

    out, err = io.StringIO(), io.StringIO()
    here = Path.cwd()
    os.chdir(cwd or REPO)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = cli.main(list(args))
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(["workbench", *args], code, out.getvalue(), err.getvalue())


@pytest.fixture
def cli(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("COLUMNS", "120")
    return call_cli


@pytest.fixture
def spec_text() -> str:
    """The damper-tuning spec, to edit into broken variants."""
    return (REPO / "problems" / "damper_tuning.toml").read_text()


# ------------------------------------------------------------------- browser
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
LAPTOP = {"width": 1366, "height": 768}

# After every <details> is opened: images that did not decode, inline SVGs
# with an empty box, and whether the page overflows the viewport sideways.
# Reported, not asserted (the tests that need them do): tables wider than
# their container with no ancestor that scrolls sideways (overflow-x auto or
# scroll), and each inline SVG's axis labels. Matplotlib's SVG writes an Axes
# as <g id="axes_N">, its x then y axis as <g id="matplotlib.axis_M"> children,
# and an axis label as the axis group's first direct <g id="text_K"> child
# (tick labels sit one level deeper, inside <g id="xtick_J">).
_PAGE_PROBE = """() => {
  document.querySelectorAll('details').forEach(d => { d.open = true; });
  const img = [...document.images].filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src);
  const svg = [...document.querySelectorAll('svg')].map((s, k) => [k, s.getBoundingClientRect()])
    .filter(([, r]) => !(r.width > 0 && r.height > 0)).map(([k]) => k);
  const scrolls = el => {
    for (let a = el.parentElement; a && a !== document.documentElement; a = a.parentElement) {
      if (['auto', 'scroll'].includes(getComputedStyle(a).overflowX)) return true;
    }
    return false;
  };
  const where = el => {
    const section = el.closest('section[id]');
    const head = el.querySelector('caption, th')?.textContent.trim().slice(0, 40) ?? '';
    return `${section ? '#' + section.id : 'page'} table "${head}"`;
  };
  const clipped = [...document.querySelectorAll('table')]
    .filter(t => t.scrollWidth > t.parentElement.clientWidth + 1 && !scrolls(t))
    .map(t => `${where(t)}: ${t.scrollWidth} px in ${t.parentElement.clientWidth} px`);
  const label = axis => {
    const text = axis && axis.querySelector(':scope > g[id^="text_"]');
    return text ? text.textContent.trim() : '';
  };
  const plots = [...document.querySelectorAll('svg')].map(s => {
    const caption = s.closest('figure')?.querySelector('figcaption')?.textContent.trim() ?? '';
    const axes = [...s.querySelectorAll('g[id^="axes_"]')].map(a => {
      const [x, y] = a.querySelectorAll(':scope > g[id^="matplotlib.axis_"]');
      return {x: label(x), y: label(y)};
    });
    return {caption: caption.slice(0, 80), axes, hasText: s.textContent.trim().length > 0};
  });
  const name = el => el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') +
    (el.className && typeof el.className === 'string' ? '.' + el.className.split(' ').join('.') : '');
  const right = el => el.getBoundingClientRect().right;
  const overflow = document.documentElement.scrollWidth - window.innerWidth;
  const wide = [...(overflow > 0 ? document.body.querySelectorAll('*') : [])]  // outermost past the edge
    .filter(el => right(el) > window.innerWidth + 0.5 && !scrolls(el))
    .filter(el => right(el.parentElement) <= window.innerWidth + 0.5)
    .slice(0, 5).map(el => `${name(el)} in ${where(el).split(' ')[0]} to ${Math.round(right(el))} px`);
  return {brokenImages: img, emptySvgs: svg, nSvgs: document.querySelectorAll('svg').length,
          overflow, wide,
          clippedTables: clipped, plots, text: document.body.innerText};
}"""


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    """Headless Chromium (Debian's ``chromium``) driven by Playwright, one per session."""
    executable = shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(executable).exists():
        pytest.fail("chromium not found on PATH or at /usr/bin/chromium: the browser tests need "
                    "it (`make` installs it; on Debian: apt-get install chromium)", pytrace=False)
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        pytest.fail(f"playwright is not installed ({exc}): pip install -e '.[dev]'", pytrace=False)
    with sync_playwright() as p:
        instance = p.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        yield instance
        instance.close()


@pytest.fixture
def check_page(browser: Any, tmp_path: Path) -> Iterator[Callable[[Path], dict[str, Any]]]:
    """Open a local HTML file, fail on anything broken, save a full-page screenshot.

    Returns a function ``check(path, width=None) -> probe``; it fails the test
    on a console error, a page error, a request that leaves the machine, a
    broken image, an empty inline SVG or sideways overflow at laptop width (or
    at ``width`` px, 900 px high), and returns the probe: ``text`` (the visible
    text with every ``<details>`` open), ``nSvgs``, ``clippedTables`` (tables
    wider than their container with no sideways-scrolling ancestor), ``plots``
    (per inline SVG: ``caption``, ``axes`` as ``{x, y}`` label texts,
    ``hasText``) and ``screenshot`` (the PNG path under ``tmp_path``).
    """
    contexts = []

    def check(path: Path, width: int | None = None) -> dict[str, Any]:
        context = browser.new_context(viewport=LAPTOP if width is None else {"width": width, "height": 900})
        contexts.append(context)
        page = context.new_page()
        problems: list[str] = []
        page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}")
                if m.type == "error" else None)
        page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
        page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
        page.on("request", lambda r: None if r.url.startswith(("file:", "data:", "about:"))
                else problems.append(f"network request: {r.url}"))
        page.goto(Path(path).resolve().as_uri(), wait_until="load")
        probe = page.evaluate(_PAGE_PROBE)
        probe["screenshot"] = tmp_path / f"{Path(path).parent.name}{'' if width is None else f'-{width}'}.png"
        page.screenshot(path=probe["screenshot"], full_page=True)
        assert not problems, problems
        assert not probe["brokenImages"], f"broken images: {probe['brokenImages']}"
        assert not probe["emptySvgs"], f"inline SVGs with an empty box: {probe['emptySvgs']}"
        assert probe["overflow"] <= 0, (f"page overflows the viewport by {probe['overflow']} px; "
                                        f"widest elements: {probe['wide']}")
        return probe

    yield check
    for context in contexts:
        context.close()
