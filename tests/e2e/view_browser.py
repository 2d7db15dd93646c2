"""Helpers of the viewer's browser tests: an ``hgar-view`` subprocess, headless Chromium through
Playwright, reading the panel as a person reads it, comparing screenshots by region.

Chromium is Debian's (``chromium`` on PATH, installed by ``.ci/run``), driven by the Playwright
package with that executable (no browser download). Where either is missing the tests skip and
say why. The flags (headless, WebGL on Chromium's software rasteriser) are
``hgar_view.browser.CHROMIUM_FLAGS``, shared with the viewer benchmark.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hgar_view.browser import CHROMIUM_FLAGS, chromium_path
from hgar_view.cli import RUNNING_LINE

CHROMIUM = chromium_path()
"""Debian's chromium, found on PATH."""
VIEWPORT = {"width": 1280, "height": 800}
START_TIMEOUT_S = 60.0
PAGE_TIMEOUT_S = 120.0
"""Generous waits: the page renders in software on a shared machine; nothing is timed."""
ARM_REGION = (slice(120, 560), slice(420, 860))
"""(rows, columns) of the screenshot around the followed vehicle: the camera looks at it from
``hgar_view.camera.CAMERA_OFFSET_M``, so the folded arms rise into this box; the panel (right) and
the notifications (top left) are outside it."""


def chromium_or_skip() -> Any:
    """The Playwright module, or skip with the reason."""
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} is missing (.ci/run installs Debian's chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        pytest.skip(f"playwright is not installed ({exc}); pip install -e '.[test]'")
    return sync_playwright


@contextlib.contextmanager
def browser() -> Iterator[Any]:
    """A headless Chromium with a fresh profile, closed afterwards."""
    sync_playwright = chromium_or_skip()
    with sync_playwright() as p:
        try:
            b = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_FLAGS))
        except Exception as exc:  # a broken browser install is a reason to skip, not to fail
            pytest.skip(f"chromium does not start here: {exc}")
        try:
            yield b
        finally:
            b.close()


STOP_GUARD_S = 120.0


@dataclass
class ViewerProcess:
    proc: subprocess.Popen[str]
    url: str
    lines: list[str]

    def stop(self) -> str:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            # A hang guard, not a speed limit: a loaded machine may take long to shut viser down.
            out, _ = self.proc.communicate(timeout=STOP_GUARD_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, _ = self.proc.communicate()
        return "\n".join(self.lines) + "\n" + (out or "")


def start_viewer(*args: str) -> ViewerProcess:
    """``hgar-view --port 0 *args``; returns once it printed the URL it serves."""
    cmd = [sys.executable, "-m", "hgar_view", "--port", "0", *args]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert proc.stdout is not None
    timer = threading.Timer(START_TIMEOUT_S, proc.kill)
    timer.start()
    lines: list[str] = []
    try:
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if line.startswith(RUNNING_LINE):
                url = line[len(RUNNING_LINE) :].split()[0]
                return ViewerProcess(proc, url, lines)
    finally:
        timer.cancel()
    raise RuntimeError("hgar-view did not start:\n" + "\n".join(lines))


def open_page(b: Any, url: str) -> Any:
    page = b.new_page(viewport=VIEWPORT)
    page.set_default_timeout(PAGE_TIMEOUT_S * 1000)
    page.goto(url)
    page.get_by_text("follow vehicle").first.wait_for()
    return page


_PANEL_JS = """(label) => {
  for (const td of document.querySelectorAll('td')) {
    if (td.innerText.trim() === label && td.nextElementSibling)
      return td.nextElementSibling.innerText.trim();
  }
  return null;
}"""


def panel_value(page: Any, label: str) -> str | None:
    """The value cell of a row of the status table, as rendered."""
    return page.evaluate(_PANEL_JS, label)


def wait_panel(
    page: Any, label: str, ok: Callable[[str], bool], timeout_s: float = PAGE_TIMEOUT_S
) -> str:
    """Poll the panel until ``ok(value)``; fail with the last value seen."""
    deadline = time.monotonic() + timeout_s
    value = None
    while time.monotonic() < deadline:
        value = panel_value(page, label)
        if value is not None and ok(value):
            return value
        page.wait_for_timeout(200)
    raise AssertionError(f"panel {label!r} never satisfied the condition; last {value!r}")


def screenshot(page: Any) -> np.ndarray:
    from PIL import Image

    png = page.screenshot(timeout=PAGE_TIMEOUT_S * 1000)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.float32)


def save_png(img: np.ndarray, path: Path) -> None:
    """Write a screenshot (as ``screenshot`` returns it) to ``path``."""
    from PIL import Image

    Image.fromarray(img.astype(np.uint8)).save(path)


VEHICLE_PIXELS = 2000
"""Dark pixels (the body, tubes, wheels) in the arm region once the vehicle is drawn."""


def drawn(img: np.ndarray) -> bool:
    return int(np.count_nonzero(region(img).max(axis=2) < 110)) >= VEHICLE_PIXELS


SETTLE_S = 60.0
"""Budget of ``settled_screenshot``, in wall seconds (a liveness bound, not a timing)."""


def settled_screenshot(page: Any, budget_s: float = SETTLE_S) -> np.ndarray:
    """A screenshot once the vehicle is drawn in the arm region and two shots in a row agree
    there (the software renderer has caught up with the scene); when ``budget_s`` runs out, the
    last one. The budget is wall time, not a number of shots: on a loaded machine (two CPU
    burners beside the suite) one shot takes seconds, and 8 shots 0.5 s apart once ran out
    before the fold was redrawn, so the "after" shot compared like no reference at all."""
    deadline = time.monotonic() + budget_s
    last = screenshot(page)
    while time.monotonic() < deadline:
        page.wait_for_timeout(500)
        now = screenshot(page)
        if drawn(now) and region_distance(now, last) < 0.5:
            return now
        last = now
    return last


def region(img: np.ndarray) -> np.ndarray:
    return img[ARM_REGION]


def region_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean absolute difference of the arm regions, in grey levels (0..255)."""
    return float(np.mean(np.abs(region(a) - region(b))))
