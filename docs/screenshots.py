"""Screenshots of a few reports for the README: ``make screenshots`` writes ``docs/img/*.png``.

Each report is built by ``workbench compare`` (in-process) with small solver presets in a
temporary directory, opened in headless Chromium (Debian's ``chromium``, driven by Playwright, as
the browser tests do) at 1400 × 900 px, and one screen (the first, or the one that starts at a
chosen element) saved as a palette PNG (at most :data:`COLOURS` colours, no dithering, so text
stays crisp) under :data:`MAX_BYTES`. The numbers on the pictures come from these small runs, not
from the catalogue studies.

Run from the repository root: ``.venv/bin/python docs/screenshots.py [--out docs/img]``.
"""

from __future__ import annotations

import argparse
import io
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))  # run as a script: tests.conftest holds the browser set-up

from PIL import Image  # noqa: E402 - after the path set-up above

from tests.conftest import CHROMIUM_ARGS, call_cli  # noqa: E402

VIEWPORT = {"width": 1400, "height": 900}  # the first screen of a desktop browser
COLOURS = 96  # palette size: enough for the series colours, text anti-aliasing and badges
MAX_BYTES = 150_000

# Small presets under the catalogue's names (each solver keeps its colour in every report).
PRESETS = {
    "pso": 'algorithm = "pymoo.pso"\nbudget = 1000\n\n[options]\npop_size = 20\n',
    "de": 'algorithm = "pymoo.de"\nbudget = 1000\n\n[options]\npop_size = 20\n',
    "ga": 'algorithm = "pymoo.ga"\nbudget = 1000\n\n[options]\npop_size = 20\n',
    "ipopt": 'algorithm = "casadi.ipopt"\nbudget = 2000\n\n[options]\nstarts = 4\nsampling = "lhs"\n'
             'tol = 1e-10\nmax_iter = 300\n',
    "slsqp": 'algorithm = "scipy.slsqp"\nbudget = 2000\n\n[options]\nstarts = 4\nsampling = "lhs"\n'
             'ftol = 1e-10\nmaxiter = 100\n',
}


@dataclass(frozen=True)
class Shot:
    """One picture: the spec compared, its solvers (a key of PRESETS or a catalogue preset), seeds,
    and the element scrolled to the top of the screen (None: the page's first screen)."""

    image: str
    spec: str
    solvers: tuple[str, ...]
    repeats: int = 1
    anchor: str | None = None  # a CSS selector


SHOTS = (
    Shot("damper_tuning_verdict", "damper_tuning", ("ipopt", "slsqp", "ga", "de", "pso"), repeats=3),
    Shot("active_suspension_hinf_designs", "active_suspension_hinf",
         ("hinf_comfort", "hinf_balanced", "hinf_handling", "passive")),
    Shot("cog_identification_estimate", "cog_identification", ("wls", "ipopt", "pso"), repeats=2,
         anchor="#designs"),
)


def build(shot: Shot, work: Path) -> Path:
    """Run ``shot``'s comparison under ``work``; the report's ``index.html``."""
    presets = work / "presets"
    presets.mkdir(exist_ok=True)
    for name, text in PRESETS.items():
        (presets / f"{name}.toml").write_text(f'name = "{name}"\ndescription = "{name}, small '
                                              f'(a screenshot, not a study)"\n{text}')
    solvers = ",".join(str(presets / f"{s}.toml") if s in PRESETS else s for s in shot.solvers)
    out = work / shot.image
    proc = call_cli("compare", str(REPO / "problems" / f"{shot.spec}.toml"), "--solvers", solvers,
                    "--repeats", str(shot.repeats), "--workers", "1", "--out", str(out))
    if proc.returncode != 0:
        raise SystemExit(f"{shot.spec}: workbench compare failed (exit {proc.returncode}):\n{proc.stderr}")
    return out / "index.html"


def palette_png(png: bytes, colours: int = COLOURS) -> bytes:
    """``png`` quantised to ``colours`` palette entries (median cut, no dithering), optimised."""
    image = Image.open(io.BytesIO(png)).convert("RGB")
    small = image.quantize(colors=colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    buf = io.BytesIO()
    small.save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "docs" / "img"), help="folder for the PNGs")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        pages = [(shot, build(shot, Path(tmp))) for shot in SHOTS]
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        try:
            for shot, page_path in pages:
                page = browser.new_page(viewport=VIEWPORT)
                page.goto(page_path.resolve().as_uri(), wait_until="load")
                if shot.anchor is not None:
                    page.locator(shot.anchor).first.evaluate("e => e.scrollIntoView()")
                data = palette_png(page.screenshot(full_page=False))
                page.close()
                if len(data) > MAX_BYTES:
                    raise SystemExit(f"{shot.image}.png: {len(data)} bytes, over {MAX_BYTES}")
                (out / f"{shot.image}.png").write_bytes(data)
                print(f"{out / shot.image}.png: {len(data) // 1000} kB, {shot.spec}")
        finally:
            browser.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
