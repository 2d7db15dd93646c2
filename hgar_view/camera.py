"""The following camera: each browser's camera placed at ``CAMERA_OFFSET_M`` from the chosen
vehicle and then kept at the offset and orbit its user chose (docs/viewer.md 6, "The camera").

Role: decides, per browser, when to send a camera pose; no drawing, no wall clock. Scene axes
(east, north, up), metres.

A placement counts only once the browser has *reported* it. A page sets its own start-up camera
when it mounts, and under load it can do that after the pose this viewer sent on connect had
arrived: the page then reports viser's default camera (3, 3, 3 m looking at the origin), and a
follower that took that report for the user's choice would keep its offset for good (the vehicle
seen from 5 m away, as one loaded browser test caught). So until a report matches the pose last
sent (within ``MATCH_TOL_M``), every report that differs is answered with the placement again;
after that, reports are the user's orbit and zoom, kept by translating the camera with the
vehicle (``follow``).

A report is read from viser's cache of the camera, and viser runs the callbacks (and the connect
callback) on a thread pool: a callback submitted for the page's report can run after this
viewer's next write replaced that report in the cache, and would then read the placement back
as if the page had confirmed it. That happened under load: the first report's callback ran
after ``connect`` placed the camera, the page was taken as confirmed while it still showed its
own start-up camera, and that camera was then kept as the user's. So a callback that finds the
cache as this viewer last wrote it (the cache's ``update_timestamp`` is that write's) is not a
report and is ignored; the page reports again once it applies the placement.

viser caches each browser's camera: its setters send nothing when the value equals the cache,
and each report from the browser replaces the cache. ``report`` runs on viser's threads and
``connect``/``follow`` on the render loop; one lock orders them.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any

Vec3 = tuple[float, float, float]

CAMERA_OFFSET_M: Vec3 = (0.6, -0.9, 0.5)
"""Camera position relative to the point it looks at (scene axes: east, north, up): from the
south-east, above."""
CAMERA_LOOK_UP_M = 0.05
"""The camera looks at this far above the vehicle's CG."""
FOLLOW_DEADBAND_M = 0.01
"""The camera re-centres when the vehicle is more than this off its look-at point: a vehicle
standing still with a wandering position estimate (about 1 cm at 10 Hz) leaves the camera, and
its websocket messages, at rest; one moving faster than 0.25 m/s is re-centred at every frame."""
MATCH_TOL_M = 1e-3
"""A reported position and look-at this close to the ones sent confirm a placement (the page's
round trip through its own axes is exact to about 1e-12 m)."""


def look_point(cg_scene_m: Vec3) -> Vec3:
    """The point a camera following a vehicle whose CG is at ``cg_scene_m`` looks at."""
    return (cg_scene_m[0], cg_scene_m[1], cg_scene_m[2] + CAMERA_LOOK_UP_M)


@dataclass
class _Browser:
    look_m: Vec3
    """The placement last sent (read until the browser confirms it; then the camera follows
    from its own look-at)."""
    confirmed: bool = False
    """The browser reported the placement: its later reports are its user's."""
    own_stamp: float | None = None
    """viser's ``update_timestamp`` of the cache after this viewer's last write that changed
    it: a callback that finds it there reads that write, not a report (module docstring)."""

    def place(self, client: Any) -> None:
        """Place the browser's camera looking at ``look_m`` and keep the stamp of the write
        (unchanged when the cache already held the placement: viser's setters then send and
        stamp nothing)."""
        stamp = _place(client, self.look_m)
        if stamp is not None:
            self.own_stamp = stamp


class CameraFollower:
    """Places and follows the cameras of all connected browsers (module docstring)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._browsers: dict[int, _Browser] = {}

    def connect(self, client: Any, look_m: Vec3) -> None:
        """A new browser (its camera holds its first report): place it looking at ``look_m``,
        and listen to its reports."""
        with self._lock:
            cam = client.camera
            # Listening first, under the lock: a report that comes while this runs waits for
            # the lock and then finds the browser, so none is missed.
            cam.on_update(self.report)
            state = _Browser(look_m)
            state.confirmed = _matches(cam, look_m)
            self._browsers[client.client_id] = state
            if not state.confirmed:
                state.place(client)

    def report(self, cam: Any) -> None:
        """A browser reported its camera (viser's ``on_update``): until the placement is
        confirmed, answer a report that differs with the placement again."""
        with self._lock:
            state = self._browsers.get(cam.client.client_id)
            if state is None or state.confirmed or cam.update_timestamp == state.own_stamp:
                return
            if _matches(cam, state.look_m):
                state.confirmed = True
            else:
                state.place(cam.client)

    def follow(self, clients: dict[int, Any], look_m: Vec3) -> None:
        """Keep every browser looking at ``look_m``: re-centre a camera that is more than
        ``FOLLOW_DEADBAND_M`` off it, keeping the offset a confirmed browser's user chose (viser
        moves the look-at with the position, so translating the camera by look - look_at keeps
        the offset and the orbit)."""
        with self._lock:
            for gone in [cid for cid in self._browsers if cid not in clients]:
                del self._browsers[gone]
            for cid, client in clients.items():
                state = self._browsers.get(cid)
                if state is None:  # connected between viser's callback and this frame
                    state = self._browsers[cid] = _Browser(look_m)
                    state.place(client)
                    continue
                if not state.confirmed:
                    if math.dist(state.look_m, look_m) > FOLLOW_DEADBAND_M:
                        state.look_m = look_m
                        state.place(client)
                    continue
                cam = client.camera
                old = tuple(cam.look_at)
                if math.dist(old, look_m) <= FOLLOW_DEADBAND_M:
                    continue
                pos = cam.position
                with client.atomic():  # position and the look-at it drags: one wake-up of viser
                    cam.position = (
                        pos[0] + look_m[0] - old[0],
                        pos[1] + look_m[1] - old[1],
                        pos[2] + look_m[2] - old[2],
                    )

    def confirmed(self, client_id: int) -> bool:
        """Whether that browser reported its placement (for tests and the exit summary)."""
        with self._lock:
            state = self._browsers.get(client_id)
            return state is not None and state.confirmed


def placed_position(look_m: Vec3) -> Vec3:
    """Where a placed camera looking at ``look_m`` stands."""
    ox, oy, oz = CAMERA_OFFSET_M
    return (look_m[0] + ox, look_m[1] + oy, look_m[2] + oz)


def _place(client: Any, look_m: Vec3) -> float | None:
    """Put a browser's camera at CAMERA_OFFSET_M from ``look_m``, looking at it; the cache's
    ``update_timestamp`` after the write, or None when the cache already held the placement
    (viser's setters then send and stamp nothing)."""
    cam = client.camera
    before = cam.update_timestamp
    with client.atomic():
        cam.position = placed_position(look_m)
        cam.look_at = look_m
    after = cam.update_timestamp
    return None if after == before else after


def _matches(cam: Any, look_m: Vec3) -> bool:
    """Whether the camera (as viser last heard or set it) is the placement looking at ``look_m``."""
    return (
        math.dist(tuple(cam.look_at), look_m) <= MATCH_TOL_M
        and math.dist(tuple(cam.position), placed_position(look_m)) <= MATCH_TOL_M
    )
