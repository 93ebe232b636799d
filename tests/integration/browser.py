"""Headless Chromium for the tests, where available: Debian's /usr/bin/chromium driven by
Playwright (its own browser download is never used)."""

from __future__ import annotations

import os
import shutil

import pytest

# what the machine's closed network needs: no background connections, no sandbox as root
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]

# every figure's picture decoded, and every video's metadata loaded (or its error code)
PROBE = """async () => {
  const imgs = [...document.querySelectorAll('figure img')].map(
      i => ({id: i.closest('figure').id, width: i.naturalWidth}));
  const vids = await Promise.all([...document.querySelectorAll('figure video')].map(
      v => new Promise(done => {
        const out = () => done({id: v.closest('figure').id, error: v.error ? v.error.code : 0,
                                width: v.videoWidth, duration: v.duration});
        if (v.readyState >= 1 || v.error) return out();
        v.addEventListener('loadedmetadata', out);
        v.addEventListener('error', out);
        setTimeout(out, 10000);
      })));
  return {imgs, vids, title: document.title};
}"""


def chromium() -> str:
    """The Chromium executable, or skip the test (the report is checked where one exists)."""
    pytest.importorskip("playwright.sync_api")
    exe = os.environ.get("ROBOINFANT_CHROMIUM") or shutil.which("chromium") or shutil.which(
        "chromium-browser")
    if not exe:
        pytest.skip("no Chromium on this machine (Debian: apt-get install chromium)")
    return exe


def render(path: str, screenshot: str | None = None) -> dict:
    """Open a local HTML file in headless Chromium; what PROBE found, and a screenshot."""
    from playwright.sync_api import sync_playwright
    exe = chromium()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.goto("file://" + os.path.abspath(path), wait_until="load")
            found = page.evaluate(PROBE)
            if screenshot:
                page.screenshot(path=screenshot)
            return found
        finally:
            browser.close()
