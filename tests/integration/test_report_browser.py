"""The HTML reports in a real browser (issue 13, part 4).

Each report (``enginemount reproduce``'s ``report.html`` and a study folder's ``report.html``) is
opened in headless Chromium, Debian's ``/usr/bin/chromium`` driven by playwright (no browser of
playwright's own is downloaded), and must:

- load with no console error and no page error (an uncaught script exception);
- make no request other than for the report file itself (its figures are ``data:`` URIs);
- show every ``<img>`` loaded (``complete`` and ``naturalWidth > 0``) with a non-empty ``alt``
  text, and every ``<svg>`` drawn (non-zero box) with an accessible name;
- give a full-page screenshot, saved under ``$ENGINEMOUNT_TEST_ARTEFACTS`` (default: the test's
  ``tmp_path``), that is a real picture (a PNG of many pixels and many colours).

Without ``/usr/bin/chromium`` the tests skip, unless ``ENGINEMOUNT_REQUIRE_BROWSER=1`` (set by
``.ci/run``), where they fail. The reports are built once per module: ``reproduce --points 4``
(the fewest it takes) and a 6-design Morris study with its sensitivity analysis, so that both of
the study report's figures (the scatter matrix and the sensitivity bars) are there.
"""

from __future__ import annotations

import base64
import io
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from enginemount.cli import main

CHROMIUM = Path("/usr/bin/chromium")
REQUIRE_BROWSER = os.environ.get("ENGINEMOUNT_REQUIRE_BROWSER") == "1"

STUDY = """
metrics = ["engine_mode_1_hz", "max_static_deflection_m", "peak:engine_z:5:15"]

[study]
name = "browser-check"
vehicle = "paper"

[[variables]]
path = "mounts.rear.rates[2]"
scale = [0.8, 1.2]

[[variables]]
path = "mounts.right.rates[2]"
scale = [0.8, 1.2]

[sampler]
kind = "morris"
trajectories = 2
seed = 3

[analyses]
modes = true
static = true

[analyses.road]
method = "linear"
freq_min = 5
freq_max = 15
points = 11
spacing = "linear"
"""

# what a report's page says of its figures, read in the page after it has loaded
_FIGURES_JS = """() => ({
  images: Array.from(document.images).map(i => ({
    alt: i.getAttribute('alt'), complete: i.complete, width: i.naturalWidth, height: i.naturalHeight,
    src: (i.getAttribute('src') || '').slice(0, 40)})),
  svgs: Array.from(document.querySelectorAll('svg')).filter(s => !s.parentElement.closest('svg')).map(s => {
    const box = s.getBoundingClientRect();
    const title = s.querySelector('title');
    return {name: s.getAttribute('aria-label') || (title ? title.textContent : '') || '',
            width: box.width, height: box.height};
  }),
  figures: Array.from(document.querySelectorAll('figure')).map(f => f.querySelectorAll('img, svg').length),
  title: document.title,
})"""


@dataclass
class Visit:
    """What the browser saw of one report."""

    url: str
    console_errors: list[str] = field(default_factory=list)
    page_errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)
    failed_requests: list[str] = field(default_factory=list)
    figures: dict[str, Any] = field(default_factory=dict)
    screenshot: Path | None = None


def _need_browser() -> None:
    if CHROMIUM.is_file():
        return
    message = f"{CHROMIUM} is not installed (apt-get install -y --no-install-recommends chromium)"
    if REQUIRE_BROWSER:
        pytest.fail(f"ENGINEMOUNT_REQUIRE_BROWSER=1 but {message}")
    pytest.skip(message)


@pytest.fixture(scope="module")
def browser() -> Any:
    _need_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        # --no-sandbox: Chromium's sandbox refuses to run as root (CI containers)
        launched = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=["--no-sandbox"])
        try:
            yield launched
        finally:
            launched.close()


@pytest.fixture(scope="module")
def artefacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    given = os.environ.get("ENGINEMOUNT_TEST_ARTEFACTS")
    folder = Path(given) if given else tmp_path_factory.mktemp("artefacts")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _visit(browser: Any, report: Path, screenshot: Path) -> Visit:
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    visit = Visit(report.resolve().as_uri())
    page.on("console", lambda m: visit.console_errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: visit.page_errors.append(str(e)))
    page.on("request", lambda r: visit.requests.append(r.url))
    page.on("requestfailed", lambda r: visit.failed_requests.append(f"{r.url}: {r.failure}"))
    try:
        page.goto(visit.url, wait_until="load")
        visit.figures = page.evaluate(_FIGURES_JS)
        page.screenshot(path=str(screenshot), full_page=True)
        visit.screenshot = screenshot
    finally:
        page.close()
    return visit


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    _need_browser()  # no 40 s of computing for a test that then skips
    out = tmp_path_factory.mktemp("paper") / "study"
    result = CliRunner().invoke(main, ["reproduce", "--out", str(out), "--points", "4", "--workers", "1", "--quiet"])
    assert result.exit_code == 0, result.output
    return out / "report.html"


@pytest.fixture(scope="module")
def study_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    _need_browser()
    folder = tmp_path_factory.mktemp("design-study")
    (folder / "study.toml").write_text(STUDY, encoding="utf-8")
    out = folder / "out"
    runner = CliRunner()
    result = runner.invoke(main, ["study", "run", str(folder / "study.toml"), "--out", str(out), "--workers", "1"])
    assert result.exit_code == 0, result.output
    result = runner.invoke(main, ["study", "sensitivity", str(out)])
    assert result.exit_code == 0, result.output
    return out / "report.html"


def _png_pixels(path: Path) -> np.ndarray:
    """The screenshot's RGB pixels (rows x columns x 3, uint8), read by Pillow (matplotlib's own
    image library)."""
    from PIL import Image

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    width, height = struct.unpack(">II", data[16:24])
    with Image.open(io.BytesIO(data)) as image:
        pixels = np.asarray(image.convert("RGB"))
    assert pixels.shape == (height, width, 3)
    return pixels


def _check(visit: Visit, min_images: int, title: str) -> None:
    assert visit.console_errors == [], visit.console_errors
    assert visit.page_errors == [], visit.page_errors
    assert visit.failed_requests == [], visit.failed_requests
    assert visit.requests == [visit.url], f"requests other than the report itself: {visit.requests}"
    figures = visit.figures
    assert title in figures["title"]
    images = figures["images"]
    assert len(images) >= min_images, images
    for image in images:
        assert image["complete"] and image["width"] > 0 and image["height"] > 0, f"not loaded: {image}"
        assert image["alt"] and image["alt"].strip(), f"no alt text: {image}"
        assert image["src"].startswith("data:image/"), f"not embedded: {image}"
    for svg in figures["svgs"]:
        assert svg["width"] > 0 and svg["height"] > 0, f"svg not drawn: {svg}"
        assert svg["name"].strip(), f"svg without an accessible name: {svg}"
    assert all(count > 0 for count in figures["figures"]), figures["figures"]
    assert visit.screenshot is not None
    pixels = _png_pixels(visit.screenshot)
    height, width = pixels.shape[:2]
    assert width >= 1000 and height > 1500, (width, height)  # the whole page, not the viewport
    # a page of text and figures: many distinct colours, and far from a blank (uniform) page
    step = max(1, height // 2000)  # every step-th row: enough to tell, fast on a 20000-row page
    rgb = pixels[::step].reshape(-1, 3).astype(np.int32)
    colours = np.unique((rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2])
    assert len(colours) > 50, len(colours)
    assert float(rgb.std()) > 10.0


def test_paper_report_in_the_browser(browser: Any, paper_report: Path, artefacts: Path) -> None:
    visit = _visit(browser, paper_report, artefacts / "report-reproduce.png")
    # sweep, nonlinear_vs_linear, time_hydraulic, time_rubber, spectra, ratios, fig10_per_mount
    _check(visit, min_images=7, title="the paper's study")


def test_study_report_in_the_browser(browser: Any, study_report: Path, artefacts: Path) -> None:
    visit = _visit(browser, study_report, artefacts / "report-study.png")
    # the scatter matrix and the sensitivity bars
    _check(visit, min_images=2, title="browser-check")
    alts = [image["alt"] for image in visit.figures["images"]]
    assert any("scatter matrix" in alt for alt in alts) and any("Morris" in alt for alt in alts), alts


_PIXEL = "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg=="
_IMG = f"<img alt='one pixel' src='data:image/png;base64,{_PIXEL}'>"


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (_IMG + "<script>console.error('boom')</script>", "boom"),
        (_IMG + "<script>undefined_function()</script>", "undefined_function"),
        (_IMG + "<img alt='another file' src='other.png'>", "requests other than the report itself"),
        (_IMG + "<img alt='lost file' src='lost.png'>", "ERR_FILE_NOT_FOUND"),  # reported first as a console error
        (_IMG + f"<img src='data:image/png;base64,{_PIXEL}'>", "no alt text"),
        (_IMG + "<img alt='bad data' src='data:image/png;base64,AAAA'>", "not loaded"),
        (_IMG + "<svg width='40' height='40'><circle r='10' cx='20' cy='20'/></svg>", "svg without an accessible name"),
        (_IMG, "(1280, "),  # a page too small and plain to be the report
    ],
    ids=["console-error", "page-error", "other-request", "missing-file", "no-alt", "broken-image", "svg", "blank"],
)
def test_each_check_can_fail(browser: Any, tmp_path: Path, body: str, message: str) -> None:
    """A page with one flaw each is refused, naming that flaw."""
    (tmp_path / "other.png").write_bytes(base64.b64decode(_PIXEL))
    page = tmp_path / "page.html"
    page.write_text(f"<!DOCTYPE html><html><head><title>flawed</title></head><body>{body}</body></html>")
    visit = _visit(browser, page, tmp_path / "page.png")
    with pytest.raises(AssertionError) as caught:
        _check(visit, min_images=1, title="flawed")
    assert message in str(caught.value)
