"""``hgar-view`` and ``hgar-fc --view`` as commands: the page is served, the options are checked,
a bad log is refused, and the viewer started by --view ends with the vehicle. No browser: the
page's content is the browser test's job (test_view_browser.py)."""

from __future__ import annotations

import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from hgar_view.cli import RUNNING_LINE
from tests.e2e.view_browser import start_viewer

VIEWER_START_GUARD_S = 120.0

pytestmark = pytest.mark.e2e


def _get(url: str) -> str:
    with urllib.request.urlopen(url, timeout=VIEWER_START_GUARD_S) as r:  # a hang guard
        assert r.status == 200
        return r.read().decode("utf-8", "replace")


def test_viewer_serves_its_page_and_stops_on_sigterm(launch) -> None:
    vehicle = launch("--lockstep")
    viewer = start_viewer(f"udpout:127.0.0.1:{vehicle.gcs_port}")
    try:
        assert viewer.url.startswith("http://127.0.0.1:")
        assert "<html" in _get(viewer.url).lower()
    finally:
        out = viewer.stop()
    assert "hgar-view stopped on SIGTERM" in out  # seeing the vehicle: test_view_browser.py


def test_fc_view_starts_the_viewer_and_stops_it_with_the_vehicle(launch) -> None:
    vehicle = launch("--lockstep", "--view", "0")
    # The viewer, a child of hgar-fc, prints its serving line (with the URL) into the vehicle's
    # console once it has started; wait for it (a hang guard, not a speed limit).
    running: list[str] = []
    deadline = time.monotonic() + VIEWER_START_GUARD_S
    while not running and time.monotonic() < deadline:
        running = [ln for ln in vehicle.stdout.splitlines() if ln.startswith(RUNNING_LINE)]
        time.sleep(0.2)
    assert running, vehicle.stdout
    url = running[0][len(RUNNING_LINE) :].split()[0]
    assert "<html" in _get(url).lower()
    assert vehicle.stop() == 0
    with pytest.raises((urllib.error.URLError, ConnectionError)):
        _get(url)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rate", "500"], "--rate must be within"),
        (["udp-nonsense"], "expected udpout:HOST:PORT"),
        (["--instance", "3-1"], "outside 0..254"),
        (["--tlog", "x.tlog", "--instance", "1"], "give no connection"),
    ],
)
def test_bad_options_are_refused(args: list[str], message: str) -> None:
    r = subprocess.run(
        [sys.executable, "-m", "hgar_view", *args], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 2
    assert message in r.stderr


def test_a_file_that_is_not_a_log_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.tlog"
    bad.write_bytes(b"not a telemetry log")
    r = subprocess.run(
        [sys.executable, "-m", "hgar_view", "--tlog", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 1
    assert "no MAVLink record" in r.stderr
