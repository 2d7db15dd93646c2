"""The viewer's target follows the vehicle's live setpoint: an hgar-fc flies a takeoff and two
gotos while an in-process ``hgar-view`` (its live link, fleet and scene, as ``hgar-view`` runs
them) watches it over UDP, each render frame reading the sockets. After each command the viewer's
target -- the fleet's target and the red ball of the scene -- moves to the commanded point while
the vehicle is still on its way there (so it is the setpoint, not the position). Waits are in
vehicle time; no browser (the page is test_view_browser.py's job).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator

import pytest

from hgar_view import geometry as g
from hgar_view.app import Viewer
from hgar_view.link import Endpoint, LiveSource
from hgar_view.telemetry import Fleet

pytestmark = pytest.mark.e2e

TOLERANCE_M = 0.05
"""The goto travels as lat/lon degE7 (about 1 cm) before the firmware holds it in NED."""
FLIGHT_GUARD_S = 60.0
"""Vehicle seconds within which the viewer must show a target (a hang guard)."""


@pytest.fixture
def watched(launch) -> Iterator[tuple]:
    vehicle = launch("--speedup", "4")
    gcs = vehicle.client()
    gcs.wait_ready()
    source = LiveSource(
        [Endpoint("udpout", "127.0.0.1", vehicle.gcs_port)], Fleet(), threading.Lock()
    )
    viewer = Viewer(source, "setpoint test", port=0)
    try:
        yield vehicle, gcs, viewer
    finally:
        viewer.close()


def _rendered(viewer: Viewer, sysid: int) -> bool:
    """One render frame (it also receives: the viewer reads its sockets once a frame); whether
    the vehicle has a track."""
    viewer.frame(time.monotonic())
    return sysid in viewer.source.fleet.tracks


def _shown(viewer: Viewer, sysid: int) -> tuple[tuple | None, tuple | None]:
    """One render frame; the fleet's target (NED) and the scene's target ball (scene axes)."""
    _rendered(viewer, sysid)
    track = viewer.source.fleet.tracks.get(sysid)
    view = viewer.views.get(sysid)
    if track is None or view is None:
        return None, None
    ball = tuple(view.target.handle.position) if view.target.handle.visible else None
    return track.target_ned_m(), ball


def _follows(viewer: Viewer, gcs, sysid: int, ned: tuple[float, float, float]) -> float:
    """Wait until the fleet and the ball show ``ned``; the vehicle's distance from it then."""
    scene = g.ned_to_scene(ned)
    seen: dict[str, object] = {}

    def shown(c) -> bool:
        target, ball = _shown(viewer, sysid)
        seen["target"], seen["ball"] = target, ball
        if target is None or ball is None:
            return False
        return (
            math.dist(target, ned) < TOLERANCE_M and math.dist(ball, scene) < TOLERANCE_M
        ) and c.latest("LOCAL_POSITION_NED") is not None

    gcs.wait_for(shown, FLIGHT_GUARD_S, f"the viewer showing the target {ned} ({seen})")
    return math.dist(gcs.position_ned_m, ned)


def test_viewer_target_follows_takeoff_and_gotos(watched) -> None:
    vehicle, gcs, viewer = watched
    sysid = vehicle.sysid
    gcs.wait_for(lambda c: _rendered(viewer, sysid), FLIGHT_GUARD_S, "a track")
    assert _shown(viewer, sysid)[0] is None  # on the ground, disarmed: no setpoint yet
    gcs.arm()
    gcs.takeoff(2.5)
    n0, e0, _ = gcs.position_ned_m
    away = _follows(viewer, gcs, sysid, (n0, e0, -2.5))
    assert away > 0.5, "the target appeared only once the vehicle was there"
    gcs.wait_altitude(2.5, tolerance_m=0.2)
    for north, east, alt in ((4.0, -3.0, 4.0), (-2.0, 2.0, 3.0)):
        gcs.goto(north, east, alt)
        away = _follows(viewer, gcs, sysid, (north, east, -alt))
        assert away > 1.0, "the target appeared only once the vehicle was there"
    # the altitude plot's setpoint series follows it too (altitude above home = -z)
    start = gcs.vehicle_time_s  # LOCAL_POSITION_NED frames after the target changed
    gcs.wait_for(lambda c: _rendered(viewer, sysid) and c.vehicle_time_s - start >= 0.5, 5.5)
    with viewer.source.lock:
        setpoints = list(viewer.source.fleet.tracks[sysid].plots.alt_setpoint_m)
    assert setpoints[-1] == pytest.approx(3.0, abs=TOLERANCE_M)
    assert max(v for v in setpoints if math.isfinite(v)) == pytest.approx(4.0, abs=TOLERANCE_M)
