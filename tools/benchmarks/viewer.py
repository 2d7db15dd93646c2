"""Benchmarks of ``hgar-view``: update rate and CPU with 1 and 10 real-time vehicles and a browser.

Figures (printed by ``tools/bench.py``, not asserted; the issue's targets in brackets):

* ``view_frames_hz_1v`` [>= 20], ``view_frames_hz_10v`` [>= 5]: render frames per wall second of
  the viewer (each frame re-sends every vehicle's pose, arm angles and rotor state that changed:
  the page shows state at this rate), from its exit summary, while 1 or 10 hgar-fc instances run
  at real time and one headless Chromium shows the page.
* ``view_cpu_share_1v`` [<= 0.05, of one core], ``view_cpu_share_10v``: the viewer process's own
  CPU time (user + system of all its threads: MAVLink receive, render loop, web server; from
  /proc/<pid>/stat) per wall second while the page is open. Only the viewer process counts: not
  the browser, not the vehicles, not the machine's load (which still slows every instruction the
  viewer runs: compare with ``reference_step`` of the same run and ``view_load_avg_*``).
* ``view_cpu_share_nobrowser_1v``, ``view_cpu_share_nobrowser_10v``: the same with no page open
  (measured first, in the same run).
* ``view_load_avg_1v``, ``view_load_avg_10v``: the 1-minute load average at the end of the run.
* ``view_browser_cpu_share_1v``: the headless browser's CPU (all its processes) per wall second,
  for information: it renders WebGL in software here, which a machine with a GPU does not.

Without Debian's chromium or Playwright the figures with a page open are absent and a line on
stderr says why.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from hgar_view.browser import CHROMIUM_FLAGS, chromium_path
from tools.benchmarks.emulator import _start

WARMUP_S = 5.0
MEASURE_S = 20.0
CHROMIUM = chromium_path()
"""Debian's chromium, found on PATH."""
_SUMMARY = re.compile(r"\((?P<hz>[0-9.]+) Hz\), (?P<n>\d+) vehicle\(s\)")
_TICKS = os.sysconf("SC_CLK_TCK")


def _cpu_s(pids: list[int]) -> float:
    """User + system CPU seconds of these processes (0 for one that is gone)."""
    total = 0
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += int(fields[11]) + int(fields[12])
    return total / _TICKS


def _cpu_share(pid: int) -> float:
    """CPU seconds of one process per wall second over ``MEASURE_S``."""
    c0, t0 = _cpu_s([pid]), time.perf_counter()
    time.sleep(MEASURE_S)
    return (_cpu_s([pid]) - c0) / (time.perf_counter() - t0)


def _descendants(root: int) -> list[int]:
    parents: dict[int, int] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                parents[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    out, frontier = [], [root]
    while frontier:
        p = frontier.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        out.extend(kids)
        frontier.extend(kids)
    return out


def _start_viewer(ports: list[int]) -> tuple[subprocess.Popen[str], str]:
    cmd = [sys.executable, "-m", "hgar_view", "--port", "0"]
    cmd += [f"udpout:127.0.0.1:{p}" for p in ports]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("hgar-view: serving"):
            return proc, line.split()[2]
    raise RuntimeError("hgar-view did not start")


def _measure(n_vehicles: int, tag: str) -> dict[str, float]:
    from hgar_fc.mavlink.transport import GCS_LOCAL_PORT_BASE

    vehicles = []
    figures: dict[str, float] = {}
    try:
        for _ in range(n_vehicles):
            vehicles.append(_start())
        viewer, url = _start_viewer([GCS_LOCAL_PORT_BASE + n for _, n in vehicles])
        try:
            time.sleep(WARMUP_S)
            figures[f"view_cpu_share_nobrowser_{tag}"] = _cpu_share(viewer.pid)
            others = [viewer.pid, *(proc.pid for proc, _ in vehicles)]
            figures.update(_with_browser(viewer, url, tag, others))
            figures[f"view_load_avg_{tag}"] = os.getloadavg()[0]
        finally:
            viewer.send_signal(signal.SIGTERM)
            out, _ = viewer.communicate(timeout=30)
        match = _SUMMARY.search(out)
        if match is None:
            raise RuntimeError(f"no summary from hgar-view: {out!r}")
        figures[f"view_frames_hz_{tag}"] = float(match["hz"])
        if int(match["n"]) != n_vehicles:
            raise RuntimeError(f"the viewer saw {match['n']} of {n_vehicles} vehicles")
    finally:
        for proc, _ in vehicles:
            proc.send_signal(signal.SIGTERM)
        for proc, _ in vehicles:
            proc.communicate(timeout=60)
    return dict(sorted(figures.items()))


def _with_browser(
    viewer: subprocess.Popen[str], url: str, tag: str, others: list[int]
) -> dict[str, float]:
    """Open the page (if a browser is here), warm up, then measure CPU and messages."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    if sync_playwright is None or not CHROMIUM.exists():
        print("viewer bench: no chromium/playwright; no figures with a page open", file=sys.stderr)
        return {}
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_FLAGS))
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(url)
            page.get_by_text("vehicle time").first.wait_for(timeout=120_000)
            time.sleep(WARMUP_S)
            me = os.getpid()
            browser_pids = [p for p in _descendants(me) if p not in others]
            c0, b0, t0 = _cpu_s([viewer.pid]), _cpu_s(browser_pids), time.perf_counter()
            time.sleep(MEASURE_S)
            wall = time.perf_counter() - t0
            c1, b1 = _cpu_s([viewer.pid]), _cpu_s(browser_pids)
        finally:
            browser.close()
    figures = {f"view_cpu_share_{tag}": (c1 - c0) / wall}
    if tag == "1v":
        figures[f"view_browser_cpu_share_{tag}"] = (b1 - b0) / wall
    return figures


def bench_view_one() -> dict[str, float]:
    """One real-time vehicle, one page."""
    return _measure(1, "1v")


def bench_view_ten() -> dict[str, float]:
    """Ten real-time vehicles, one page."""
    return _measure(10, "10v")


BENCHMARKS = {
    "viewer_one_vehicle": bench_view_one,
    "viewer_ten_vehicles": bench_view_ten,
}
