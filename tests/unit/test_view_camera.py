"""The following camera (``hgar_view.camera``, docs/viewer.md 6): a placement counts once the
browser reported it, so a page that mounts its own start-up camera after the placement arrived
is placed again; a confirmed browser's orbit is kept while the vehicle moves; a standing vehicle
sends nothing.

The browser is a fake with viser 1.1's ``CameraHandle`` semantics: the server caches the camera,
a setter sends nothing when the value equals the cache, the position setter drags the look-at by
the same offset, each report from the page replaces the cache, and both stamp it
(``update_timestamp``). The page applies what was sent when ``deliver`` is called, then reports.
viser runs the report callbacks on a thread pool, so a callback may run after a later write:
``report(deferred=True)`` updates the cache and returns the callbacks to run later.
"""

from __future__ import annotations

import contextlib
import itertools
import math
from collections.abc import Callable

import pytest

from hgar_view.camera import (
    FOLLOW_DEADBAND_M,
    CameraFollower,
    look_point,
    placed_position,
)

Vec3 = tuple[float, float, float]
VISER_DEFAULT = ((3.0, 3.0, 3.0), (0.0, 0.0, 0.0))
"""The camera a viser page mounts with when it has no initial camera yet."""


def _close(a: Vec3, b: Vec3) -> bool:
    return math.dist(a, b) < 1e-9


_STAMPS = itertools.count(1)


class FakeCamera:
    def __init__(self, browser: FakeBrowser) -> None:
        self.client = browser
        self._pos, self._look = browser.page
        self.callbacks: list[Callable[[FakeCamera], None]] = []
        self.update_timestamp = float(next(_STAMPS))

    @property
    def position(self) -> Vec3:
        return self._pos

    @position.setter
    def position(self, p: Vec3) -> None:
        p = tuple(float(v) for v in p)
        if _close(p, self._pos):
            return
        offset = [a - b for a, b in zip(p, self._pos, strict=True)]
        self._pos = p
        self.update_timestamp = float(next(_STAMPS))
        self.client.sent.append(("position", p))
        self.look_at = tuple(a + d for a, d in zip(self._look, offset, strict=True))

    @property
    def look_at(self) -> Vec3:
        return self._look

    @look_at.setter
    def look_at(self, q: Vec3) -> None:
        q = tuple(float(v) for v in q)
        if _close(q, self._look):
            return
        self._look = q
        self.update_timestamp = float(next(_STAMPS))
        self.client.sent.append(("look_at", q))

    def on_update(self, cb: Callable[[FakeCamera], None]) -> None:
        self.callbacks.append(cb)


class FakeBrowser:
    """The page's camera (``page``), what the server sent it (``sent``) and its report."""

    def __init__(self, client_id: int, page: tuple[Vec3, Vec3]) -> None:
        self.client_id = client_id
        self.page = page
        self.sent: list[tuple[str, Vec3]] = []
        self.camera = FakeCamera(self)

    def atomic(self) -> contextlib.AbstractContextManager[None]:
        return contextlib.nullcontext()

    def report(self, deferred: bool = False) -> Callable[[], None]:
        """The page reports its camera: the cache takes it, then the callbacks run (now, or
        when the returned function is called: a thread pool that ran them late)."""
        cam = self.camera
        cam._pos, cam._look = self.page
        cam.update_timestamp = float(next(_STAMPS))

        def run() -> None:  # viser reads the callback list when it runs them, as here
            for cb in list(cam.callbacks):
                cb(cam)

        if not deferred:
            run()
        return run

    def deliver(self, report: bool = True) -> None:
        """The page applies every message sent so far, in order, and reports if it moved."""
        pos, look = self.page
        for kind, v in self.sent:
            if kind == "position":
                pos = v
            else:
                look = v
        self.sent.clear()
        moved = (pos, look) != self.page
        self.page = (pos, look)
        if moved and report:
            self.report()

    def mount_own_camera(self) -> None:
        """The page resets to its start-up camera (after what it had applied) and reports."""
        self.page = VISER_DEFAULT
        self.report()


LOOK = look_point((2.0, -1.0, 0.1))


def _placed(b: FakeBrowser, look: Vec3) -> bool:
    return _close(b.page[0], placed_position(look)) and _close(b.page[1], look)


def test_a_page_that_mounts_its_own_camera_after_the_placement_is_placed_again() -> None:
    """The loaded browser test's sequence (logged from the viewer): placed on connect, placed
    once more by the first followed frame (a no-op: the cache already holds it), then the page
    mounts viser's default camera over the placement before it reported it, and reports that;
    the follower must not take it for the user's choice."""
    f = CameraFollower()
    b = FakeBrowser(7, VISER_DEFAULT)
    f.connect(b, LOOK)
    f.follow({7: b}, LOOK)
    b.deliver(report=False)  # the page applies the placement ...
    b.mount_own_camera()  # ... and its start-up camera overtakes it
    assert b.sent, "a differing report before confirmation is answered with the placement"
    f.follow({7: b}, LOOK)
    b.deliver()
    assert _placed(b, LOOK), b.page
    assert f.confirmed(7)
    for _ in range(5):  # standing vehicle: nothing more is sent
        f.follow({7: b}, LOOK)
    assert b.sent == []


def test_a_confirmed_browser_keeps_its_users_orbit_while_the_vehicle_moves() -> None:
    f = CameraFollower()
    b = FakeBrowser(1, (placed_position(LOOK), LOOK))  # mounted at the initial camera
    f.connect(b, LOOK)
    assert f.confirmed(1) and b.sent == []
    user_offset = (-1.5, 0.4, 2.0)
    b.page = (tuple(a + o for a, o in zip(LOOK, user_offset, strict=True)), LOOK)
    b.report()  # the user orbited and zoomed
    assert b.sent == []
    moved = (LOOK[0] + 3.0, LOOK[1] - 1.0, LOOK[2])
    f.follow({1: b}, moved)
    b.deliver()
    pos, look = b.page
    assert _close(look, moved)
    assert [p - q for p, q in zip(pos, look, strict=True)] == pytest.approx(user_offset, abs=1e-12)


def test_an_unconfirmed_browser_is_placed_where_the_vehicle_went() -> None:
    f = CameraFollower()
    b = FakeBrowser(2, VISER_DEFAULT)
    f.connect(b, LOOK)  # sent, not yet applied
    moved = (LOOK[0], LOOK[1] + 2.0 * FOLLOW_DEADBAND_M, LOOK[2])
    f.follow({2: b}, moved)
    b.deliver()
    assert _placed(b, moved), b.page
    assert f.confirmed(2)


@pytest.mark.parametrize("wander_m", [0.0, 0.5 * FOLLOW_DEADBAND_M, 0.99 * FOLLOW_DEADBAND_M])
def test_a_standing_vehicle_inside_the_deadband_sends_nothing(wander_m: float) -> None:
    f = CameraFollower()
    b = FakeBrowser(3, (placed_position(LOOK), LOOK))
    f.connect(b, LOOK)
    f.follow({3: b}, (LOOK[0] + wander_m, LOOK[1], LOOK[2]))
    assert b.sent == []


def test_a_browser_that_left_is_forgotten() -> None:
    f = CameraFollower()
    b = FakeBrowser(4, (placed_position(LOOK), LOOK))
    f.connect(b, LOOK)
    assert f.confirmed(4)
    f.follow({}, LOOK)
    assert not f.confirmed(4)


def test_a_report_whose_callback_runs_after_the_placement_is_not_its_confirmation() -> None:
    """The loaded browser test of this stop: viser runs the connect callback and the camera
    callbacks on its thread pool, so the first report's callback ran after ``connect`` had
    placed the camera, read the placement back from viser's cache and confirmed it while the
    page still showed its start-up camera; the page's default was then kept as the user's."""
    b = FakeBrowser(1, VISER_DEFAULT)
    f = CameraFollower()
    late = b.report(deferred=True)  # the page's first report; its callback waits in the pool
    f.connect(b, LOOK)  # the connect callback ran first and placed the camera
    late()  # the report's callback: the cache now holds the placement, not the page's camera
    assert not f.confirmed(1)
    b.mount_own_camera()  # the page mounts its start-up camera over the placement and reports
    assert not f.confirmed(1)
    b.deliver()  # the page applies the placement sent in answer, and reports it
    assert f.confirmed(1) and _placed(b, LOOK)
