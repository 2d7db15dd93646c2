"""How ``hgar-view``'s page is opened in a headless Chromium (tests, benchmarks, screenshots).

Role: docs/viewer.md 9. One list of command-line flags for Debian's ``chromium`` driven by
Playwright (``executable_path``, no browser download): headless, no sandbox (containers and CI run
as root), no GPU and WebGL on Chromium's software rasteriser (SwiftShader: a trusted local page,
hence ``--enable-unsafe-swiftshader``), and no background traffic (sync, updates, QUIC) that would
cost CPU in a measurement or reach the network from a test.
"""

from __future__ import annotations

import shutil
from pathlib import Path

CHROMIUM_FLAGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
)
"""Flags of a headless Chromium showing the viewer's page (see the module docstring)."""


def chromium_path() -> Path:
    """Debian's ``chromium`` as found on PATH (the bare name when it is not there)."""
    return Path(shutil.which("chromium") or "chromium")
