"""The viewer in a real browser: headless Chromium opens hgar-view's page while an hgar-fc folds.

* Live: the panel shows the configuration that HGAR_STATUS reports (read by the test's own
  client), before and after the fold, and the arm angles it reports; the screenshots before and
  after differ in the arm region.
* Replay and references: a tlog written here holds HGAR_STATUS with the arms at known angles
  (0, 20, 40, 60, 85 deg) for 2 s each, the vehicle standing where the live one stands. Opened
  with ``hgar-view --tlog``, a time typed into "go to [s]" (which moves the time slider) in each
  interval makes the panel show the angles and configuration the log holds there; those renders
  are the references: the live screenshot before the
  fold is nearest the 0 deg render and the one after nearest the 85 deg render, clearly.

Every wait is for content (panel text, a settled screenshot), with generous limits; nothing
asserts on speed. Skipped, with the reason, where Chromium or Playwright is missing.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path
from typing import Any

import pytest

from hgar_view.dialect import hgar
from tests.e2e.view_browser import (
    browser,
    chromium_or_skip,
    open_page,
    panel_value,
    region_distance,
    save_png,
    settled_screenshot,
    start_viewer,
    wait_panel,
)

pytestmark = pytest.mark.e2e

REFERENCE_DEG = (0.0, 20.0, 40.0, 60.0, 85.0)
REFERENCE_HOLD_S = 2.0
EPOCH_US = 1_700_000_000_000_000


def _angles_deg(text: str | None) -> list[float]:
    return [float(v) for v in (text or "").split(" deg")[0].split()]


def write_reference_log(path: Path, sysid: int, yaw_rad: float) -> None:
    """A vehicle standing at home, level, heading ``yaw_rad``, rotors stopped, whose four arms
    sit at REFERENCE_DEG[k] from k * REFERENCE_HOLD_S for REFERENCE_HOLD_S (10 Hz records)."""
    mav = hgar.MAVLink(None, sysid, 1)
    half = 0.5 * yaw_rad
    q = (math.cos(half), 0.0, 0.0, math.sin(half))
    with open(path, "wb") as f:
        for k, deg in enumerate(REFERENCE_DEG):
            beta = math.radians(deg)
            config = 2 if deg == 0.0 else 1 if deg == 85.0 else 3
            for j in range(round(REFERENCE_HOLD_S * 10)):
                t_ms = round((k * REFERENCE_HOLD_S + j * 0.1) * 1000)
                stamp = struct.pack(">Q", EPOCH_US + t_ms * 1000)
                msgs = [
                    hgar.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3),
                    hgar.MAVLink_local_position_ned_message(t_ms, 0.0, 0.0, 0.0, 0, 0, 0),
                    hgar.MAVLink_attitude_quaternion_message(t_ms, *q, 0, 0, 0, (0,) * 4),
                    hgar.MAVLink_hgar_status_message(
                        t_ms, config, 0, 0, (beta,) * 4, (0,) * 4, 0, (0,) * 4, 0, 0, (0,) * 3, 0
                    ),
                ]
                for m in msgs:
                    f.write(stamp + m.pack(mav))


def go_to(page: Any, t_s: float) -> None:
    """Type a log time into the replay's "go to [s]" (it moves the time slider there too)."""
    page.get_by_label("go to [s]").fill(f"{t_s:.3f}")
    page.keyboard.press("Tab")


def test_fold_seen_in_the_browser_matches_the_reported_angles(launch, tmp_path: Path) -> None:
    chromium_or_skip()
    vehicle = launch("--speedup", "4")
    gcs = vehicle.client()
    gcs.wait_ready()
    live = start_viewer(f"udpout:127.0.0.1:{vehicle.gcs_port}")
    refs = []
    try:
        with browser() as b:
            page = open_page(b, live.url)
            assert gcs.wait_message("HGAR_STATUS").configuration == hgar.HGAR_CONFIGURATION_AIR
            assert wait_panel(page, "configuration", lambda v: v != "?") == "AIR"
            before_deg = _angles_deg(wait_panel(page, "arm angles", lambda v: "deg" in v))
            before = settled_screenshot(page)
            # Every shot stays in tmp_path, so a failure can be looked at, not only read.
            save_png(before, tmp_path / "live_before.png")
            q = gcs.wait_message("ATTITUDE_QUATERNION")
            yaw = 2.0 * math.atan2(q.q4, q.q1)  # level on the ground: a rotation about z only

            gcs.arm()
            assert gcs.transform("ground").accepted
            gcs.wait_configuration("ground", timeout_s=5.0)
            reported = gcs.wait_message("HGAR_STATUS")
            assert reported.configuration == hgar.HGAR_CONFIGURATION_GROUND
            assert wait_panel(page, "configuration", lambda v: v == "GROUND") == "GROUND"
            after_deg = _angles_deg(
                wait_panel(page, "arm angles", lambda v: min(_angles_deg(v)) > 80.0)
            )
            assert after_deg == pytest.approx(
                [math.degrees(a) for a in reported.arm_angle], abs=0.15
            )
            wait_panel(page, "rotor speeds", lambda v: v.startswith("0 0 0 0"))
            after = settled_screenshot(page)
            save_png(after, tmp_path / "live_after.png")
            page.close()
            changed = region_distance(before, after)
            assert changed > 2.0, (
                f"the arm region did not change on the fold ({changed:.2f}; shots in {tmp_path})"
            )

            ref_log = tmp_path / "reference.tlog"
            write_reference_log(ref_log, vehicle.sysid, yaw)
            ref_viewer = start_viewer("--tlog", str(ref_log))
            try:
                ref_page = open_page(b, ref_viewer.url)
                for k, deg in enumerate(REFERENCE_DEG):
                    go_to(ref_page, (k + 0.5) * REFERENCE_HOLD_S)
                    wait_panel(
                        ref_page,
                        "arm angles",
                        lambda v, d=deg: _angles_deg(v) == pytest.approx([d] * 4, abs=0.05),
                    )
                    config = panel_value(ref_page, "configuration")
                    assert config == (
                        "AIR" if deg == 0 else "GROUND" if deg == 85 else ("TRANSFORMING_TO_GROUND")
                    )
                    refs.append(settled_screenshot(ref_page))
                    save_png(refs[-1], tmp_path / f"reference_{deg:.0f}deg.png")
            finally:
                (tmp_path / "ref_viewer.log").write_text(ref_viewer.stop())
    finally:
        log = live.stop()
        (tmp_path / "live_viewer.log").write_text(log)
    assert "hgar-view stopped on SIGTERM" in log, log

    def nearest(img) -> tuple[float, list[float]]:
        d = [region_distance(img, r) for r in refs]
        return REFERENCE_DEG[d.index(min(d))], d

    angle_before, d_before = nearest(before)
    angle_after, d_after = nearest(after)
    where = f"(screenshots in {tmp_path})"
    assert angle_before == pytest.approx(max(before_deg), abs=10.0), (d_before, where)
    assert angle_after == pytest.approx(min(after_deg), abs=10.0), (d_after, where)
    assert sorted(d_after)[0] < 0.5 * sorted(d_after)[1], (d_after, where)  # clearly folded
