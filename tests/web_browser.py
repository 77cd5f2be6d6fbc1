"""Headless Chromium for the viewer's browser tests and screenshots: Debian's chromium package
driven by Python playwright (no ``playwright install``), WebGL through SwiftShader."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from contextlib import contextmanager
from pathlib import Path

#: Chromium flags: headless WebGL on the CPU, and no network or first-run side trips.
CHROMIUM_ARGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run", "--disable-quic",
)
VIEWPORT = {"width": 1280, "height": 800}


def chromium_binary() -> Path | None:
    """The real chromium binary of Debian's package (not the wrapper script), or None."""
    try:
        listing = subprocess.run(["dpkg", "-L", "chromium"], capture_output=True, text=True,
                                 check=False).stdout.split()
    except FileNotFoundError:
        listing = []
    for path in listing:
        if path.endswith("/chromium") and "/lib/" in path and Path(path).is_file():
            return Path(path)
    found = shutil.which("chromium")
    return Path(found) if found else None


@contextmanager
def browser_page(url: str):
    """A playwright page on ``url`` in a fresh headless Chromium profile."""
    from playwright.sync_api import sync_playwright

    binary = chromium_binary()
    if binary is None:
        raise RuntimeError("chromium is not installed (apt-get install -y chromium)")
    profile = tempfile.mkdtemp(prefix="rung-chromium-")
    try:
        with sync_playwright() as playwright:
            context = playwright.chromium.launch_persistent_context(
                profile, executable_path=str(binary), args=list(CHROMIUM_ARGS),
                headless=True, viewport=VIEWPORT,
            )
            try:
                page = context.new_page()
                page.goto(url)
                yield page
            finally:
                context.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)
