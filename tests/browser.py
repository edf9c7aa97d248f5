"""A real browser for the HTML tests: Debian's chromium driven by playwright.

The browser cannot be downloaded here (``playwright install`` fetches its own build); the
tests use the system's ``chromium`` (Debian package, installed by ``.ci/run``) through
``executable_path``, headless with the network-free flags this machine needs. Where no
chromium or no playwright can be had, the tests skip and say why.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]


def chromium_path() -> str | None:
    for name in (os.environ.get("HAMMERLAB_CHROMIUM"), "chromium", "chromium-browser"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="playwright is not installed (pip install playwright)")
    exe = chromium_path()
    if exe is None:
        pytest.skip("no chromium on this machine (Debian: apt-get install chromium; "
                    "or set HAMMERLAB_CHROMIUM)")
    with sync_api.sync_playwright() as p:
        try:
            b = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        except Exception as exc:                      # noqa: BLE001 - skip with the reason
            pytest.skip(f"chromium at {exe} does not start headless: {exc}")
        yield b
        b.close()


def open_page(browser, path: Path, width: int = 1280):
    """Load a local HTML file at ``width`` px; returns (page, console errors, failed
    requests)."""
    page = browser.new_page(viewport={"width": width, "height": 900})
    errors, failed = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("requestfailed", lambda r: failed.append(r.url))
    page.goto(Path(path).resolve().as_uri(), wait_until="load")
    return page, errors, failed


def page_checks(page) -> dict:
    """What every report page must satisfy, measured in the browser."""
    return page.evaluate("""() => {
        const de = document.documentElement;
        const imgs = Array.from(document.images).map(i => ({src: i.src,
            ok: i.complete && i.naturalWidth > 0}));
        const heads = Array.from(document.querySelectorAll('table')).map(t =>
            Array.from(t.querySelectorAll('tr:first-child th')).map(th => th.textContent));
        return {scrollWidth: de.scrollWidth, clientWidth: de.clientWidth, images: imgs,
                headers: heads};
    }""")


def table_fit(page) -> list[dict]:
    """Per table box (``div.table``) on the page as laid out now: its scroll and client
    widths, whether it is folded away (inside a closed ``details``), and the most text
    lines any of its cells wraps to (the distinct line boxes of the cell's text)."""
    return page.evaluate("""() => Array.from(document.querySelectorAll('div.table')).map(d => {
        let lines = 0, worst = '';
        for (const cell of d.querySelectorAll('td, th')) {
            const r = document.createRange();
            r.selectNodeContents(cell);
            const tops = new Set(Array.from(r.getClientRects())
                .filter(b => b.width > 0 && b.height > 0).map(b => Math.round(b.top)));
            if (tops.size > lines) { lines = tops.size; worst = cell.textContent.trim(); }
        }
        const t = d.querySelector('table');
        return {scrollWidth: d.scrollWidth, clientWidth: d.clientWidth,
                folded: !!d.closest('details:not([open])'), lines: lines, worst: worst,
                className: d.className, right: t.getBoundingClientRect().right,
                pageWidth: document.documentElement.clientWidth};
    })""")


#: an A4 page's printable width at 96 px/in, with chromium's default 0.4 in margins
A4_PRINT_WIDTH_PX = round((210 / 25.4 - 2 * 0.4) * 96)


def print_pages(page) -> tuple[bytes, int]:
    """The page printed to PDF by chromium (A4, print media): the PDF and its page count
    (its ``/Type /Page`` objects)."""
    import re
    page.emulate_media(media="print")
    pdf = page.pdf(format="A4")
    return pdf, len(re.findall(rb"/Type\s*/Page(?![s\w])", pdf))
