"""The manual in a real browser: every page loaded in headless Chromium at 1280 px fails on a
console error, an image that did not load, or a table or figure wider than the text column.

Needs a Chromium (``chromium``, ``chromium-browser`` or ``google-chrome`` on the PATH, or
``$LEAKDEM_CHROMIUM``) and the ``playwright`` package (the test extra); skipped otherwise,
with how to get them. On Debian or Ubuntu: ``apt-get install chromium``; ``.ci/run``
installs it where it can.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MANUAL = REPO / "docs" / "manual"
WIDTH = 1280

# What a page must not have, measured in the page: console errors and uncaught exceptions
# are collected by the listeners; images, tables and figures by this script (px).
DEFECTS_JS = """() => {
  const col = document.querySelector('article[role=main]') || document.querySelector('article') || document.body;
  const right = col.getBoundingClientRect().left + col.clientWidth;
  const out = [];
  for (const img of document.images) {
    if (!img.complete || img.naturalWidth === 0) out.push('image did not load: ' + img.getAttribute('src'));
  }
  for (const img of col.querySelectorAll('.runoutput img')) {
    const a = img.closest('a');
    if (!a || !a.getAttribute('href')) out.push('figure without a link to its full-size image: ' + img.getAttribute('src'));
  }
  for (const el of col.querySelectorAll('table, figure, img')) {
    const r = el.getBoundingClientRect();
    if (r.width === 0) continue;
    if (r.right > right + 1) {
      const what = el.tagName.toLowerCase() + (el.id ? '#' + el.id : '');
      const text = (el.innerText || el.getAttribute('src') || '').trim().slice(0, 60).replace(/\\s+/g, ' ');
      out.push(`${what} ${Math.round(r.width)} px wide, ${Math.round(r.right - right)} px past the text column: ${text}`);
    }
  }
  return out;
}"""


def chromium() -> str | None:
    exe = os.environ.get("LEAKDEM_CHROMIUM")
    if exe:
        return exe if Path(exe).exists() else None
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


def _playwright_chromium() -> str | None:
    """The Chromium that ``playwright install chromium`` put in place, if any."""
    try:
        from playwright.sync_api import sync_playwright
        with sync_playwright() as p:
            path = p.chromium.executable_path
    except Exception:  # noqa: BLE001 - no playwright or no browser: skipped below
        return None
    return path if path and Path(path).exists() else None


def _browser_or_skip():
    exe = chromium() or _playwright_chromium()
    if exe is None:
        pytest.skip("no Chromium on this machine: install one (Debian/Ubuntu: apt-get install chromium) or set "
                    "LEAKDEM_CHROMIUM to its executable; the browser test then runs")
    try:
        from playwright.sync_api import sync_playwright  # noqa: F401
    except ImportError:
        pytest.skip("the playwright package is missing: pip install -e '.[test]' installs it")
    return exe


def page_defects(page, url: str) -> list[str]:
    """Everything wrong with ``url`` in ``page`` (a Playwright page at 1280 px)."""
    errors = []
    on_console = lambda m: errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None
    on_error = lambda e: errors.append(f"page error: {e}")
    page.on("console", on_console)
    page.on("pageerror", on_error)
    try:
        page.goto(url, wait_until="load")
        page.wait_for_timeout(150)  # MathJax and late images
        return errors + page.evaluate(DEFECTS_JS)
    finally:
        page.remove_listener("console", on_console)
        page.remove_listener("pageerror", on_error)


@pytest.fixture(scope="module")
def browser():
    exe = _browser_or_skip()
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    _browser_or_skip()
    out = tmp_path_factory.mktemp("manual-browser")
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           "-d", str(out / "doctrees"), str(MANUAL), str(out / "html")],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out / "html"


def test_every_page_loads_clean_and_fits_the_text_column_at_1280_px(built, browser):
    page = browser.new_page(viewport={"width": WIDTH, "height": 900})
    pages = sorted(p for p in built.rglob("*.html") if "_static" not in p.parts and p.name not in ("genindex.html",
                                                                                                   "search.html"))
    assert len(pages) > 10
    found = {}
    for p in pages:
        d = page_defects(page, p.as_uri())
        if d:
            found[str(p.relative_to(built))] = d
    page.close()
    assert not found, "\n".join(f"{k}:\n  " + "\n  ".join(v) for k, v in found.items())


def test_the_check_fails_on_an_over_wide_table_and_a_missing_image(built, browser, tmp_path):
    # A page of the built manual with a 3000 px table (its width fixed, so no wrapping CSS can
    # save it) and a broken image put in.
    src = built / "index.html"
    bad = src.with_name("_overwide_probe.html")
    html = src.read_text()
    probe = ('<table class="docutils" style="min-width: 3000px"><tr><td>' + "wide " * 50 + "</td></tr></table>"
             '<img src="no-such-image.png" alt="missing">')
    bad.write_text(html.replace("</article>", probe + "</article>", 1))
    page = browser.new_page(viewport={"width": WIDTH, "height": 900})
    try:
        d = page_defects(page, bad.as_uri())
    finally:
        page.close()
        bad.unlink()
    assert any(x.startswith("table") and "past the text column" in x for x in d), d
    assert any("image did not load: no-such-image.png" in x for x in d), d
