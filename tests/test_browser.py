"""The reports in a real browser: Debian's chromium (/usr/bin/chromium) driven by
Playwright, at a laptop's width (1366 px).  Every page: no horizontal overflow, every
image loads, every link resolves.

The browser is the system package (`apt-get install chromium`; .ci/run installs it), never
Playwright's own download.  Without it the tests skip saying why, except in CI (the
environment variable CI set), where a skipped browser test is a failure.
"""

from __future__ import annotations

import os
from pathlib import Path
from urllib.parse import unquote, urldefrag

import pandas as pd
import pytest

from sedtrack.reporting.html import Report

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
LAPTOP = {"width": 1366, "height": 900}


@pytest.fixture(scope="module")
def browser():
    why = None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        why = "Playwright for Python is not installed (pip install playwright)"
    if why is None and not CHROMIUM.exists():
        why = f"no {CHROMIUM}: install Debian's chromium (apt-get install -y chromium)"
    if why is not None:
        if os.environ.get("CI"):
            pytest.fail(f"the browser test must run in CI: {why}")
        pytest.skip(f"browser test skipped: {why}")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


def problems(browser, path: Path) -> list[str]:
    """What is wrong with the page at ``path`` at a laptop's width (empty: nothing)."""
    page = browser.new_page(viewport=LAPTOP)
    try:
        page.goto(path.resolve().as_uri(), wait_until="load")
        page.evaluate("document.querySelectorAll('details').forEach(d => { d.open = true; })")
        out = []
        over = page.evaluate(
            "document.documentElement.scrollWidth - document.documentElement.clientWidth"
        )
        if over > 0:
            out.append(f"{path.name}: {over} px wider than the {LAPTOP['width']} px window")
        broken = page.evaluate(
            "[...document.images].filter(i => !(i.complete && i.naturalWidth > 0))"
            ".map(i => i.alt || i.src.slice(0, 60))"
        )
        out += [f"{path.name}: image does not load: {b}" for b in broken]
        for href in page.evaluate(
            "[...document.querySelectorAll('a[href]')].map(a => a.getAttribute('href'))"
        ):
            target, fragment = urldefrag(href)
            if "://" in target or target.startswith("//"):
                out.append(f"{path.name}: link leaves the report folder: {href}")
            elif target and not (path.parent / unquote(target)).exists():
                out.append(f"{path.name}: link to a missing file: {href}")
            elif not target and fragment and not page.query_selector(f"[id='{fragment}']"):
                out.append(f"{path.name}: link to a missing anchor: {href}")
        return out
    finally:
        page.close()


def test_a_wide_long_table_neither_widens_nor_floods_the_page(browser, tmp_path):
    wide = pd.DataFrame([{f"column number {k}": 1.23456789 * k for k in range(60)}] * 40)
    rep = Report("wide")
    rep.section("A table of 60 columns and 40 rows")
    rep.table(wide, "wide")
    (tmp_path / "other.html").write_text("<p>other</p>")
    rep.link("another page", "other.html")
    assert problems(browser, rep.write(tmp_path / "wide.html")) == []
    assert "<details>" in (tmp_path / "wide.html").read_text()  # 40 rows: collapsed


def test_the_check_finds_overflow_broken_images_and_dead_links(browser, tmp_path):
    page = tmp_path / "bad.html"
    page.write_text(
        '<html><body><div style="width: 3000px">wide</div>'
        '<img src="data:image/png;base64,AAAA" alt="broken">'
        '<a href="missing.html">dead</a><a href="#nowhere">anchor</a></body></html>'
    )
    found = "\n".join(problems(browser, page))
    for wrong in ("wider than", "image does not load: broken", "missing.html", "#nowhere"):
        assert wrong in found


@pytest.mark.slow
def test_the_demo_reports_pass_in_the_browser(browser, demo_output):
    pages = [demo_output / "batch-report.html", *sorted(demo_output.glob("*/report.html"))]
    pages += sorted(demo_output.glob("*/compare.html"))
    assert len(pages) >= 13  # the batch report and the 12 folders' reports
    found = [p for page in pages for p in problems(browser, page)]
    assert found == []
