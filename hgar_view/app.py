"""The viewer: a viser server, a source of vehicle state (live links or a replayed log), a loop.

Role: docs/viewer.md 1 and 8. ``Viewer.frame()`` is one render tick: under the source's lock it
creates a ``VehicleView`` for every new sysid and plans, into an ``Outbox``, what each vehicle's
nodes and the panel must show (status and texts at ``PANEL_PERIOD_S`` or at once when a stepwise
field such as the mode changed, plots at ``PLOT_PERIOD_S``); after the lock it sends the plan in
one viser atomic block (none when nothing changed) and, when "follow" is on, moves every
browser's camera off the chosen vehicle (``hgar_view.camera``). ``Viewer.run``
calls it at ``rate_hz`` until stopped and counts frames and CPU for the exit summary.

Sources: ``LiveSource`` (``hgar_view.link``, wall clock) and ``ReplaySource`` (below: a
``replay.Replay`` driven by the replay controls; its clock is log time). Only this module and
``link`` read the wall clock; the state itself only knows vehicle time.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any, Protocol

from hgar_view import geometry as g
from hgar_view.camera import CameraFollower, look_point, placed_position
from hgar_view.outbox import Outbox
from hgar_view.panel import Panel, ReplayControls, status_key
from hgar_view.replay import Replay
from hgar_view.scene import VehicleView, add_world
from hgar_view.telemetry import Fleet

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
DEFAULT_RATE_HZ = 25.0
PANEL_PERIOD_S = 0.5
"""The status table is rewritten twice a second for its continuous values (altitude, speeds,
battery, vehicle time), and in the frame where a stepwise one changes (``status_key``)."""
PLOT_PERIOD_S = 0.5
"""Plots redraw twice a second: each redraw sends the whole 30 s window of nine series, the
largest message the page gets, and a 30 s window moves 1.7 % of its width in 0.5 s."""
REPLAY_TIME_PERIOD_S = 0.2
"""The replay's slider and log time move five times a second while it plays."""


class Source(Protocol):
    """Where the fleet comes from; ``lock`` guards it against the source's own thread."""

    lock: threading.Lock

    @property
    def fleet(self) -> Fleet: ...

    def now_s(self) -> float: ...

    def advance(self, dt_wall_s: float) -> None: ...

    def close(self) -> None: ...


class ReplaySource:
    """A replayed tlog: play/pause, speed and seeks from the GUI, advanced by the render loop."""

    def __init__(self, replay: Replay) -> None:
        self.replay = replay
        self.lock = threading.Lock()
        self.playing = False
        self.speed = 1.0

    @property
    def fleet(self) -> Fleet:
        return self.replay.fleet

    def now_s(self) -> float:
        return self.replay.t_s

    def advance(self, dt_wall_s: float) -> None:
        if not self.playing:
            return
        with self.lock:
            t = self.replay.t_s + dt_wall_s * self.speed
            self.replay.seek(t)
            if t >= self.replay.duration_s:
                self.playing = False

    def seek(self, t_s: float) -> None:
        with self.lock:
            self.replay.seek(t_s)

    def play(self, playing: bool) -> None:
        with self.lock:
            if playing and self.replay.t_s >= self.replay.duration_s:
                self.replay.seek(0.0)  # play at the end starts again
            self.playing = playing

    def set_speed(self, speed: float) -> None:
        self.speed = speed

    def close(self) -> None:
        pass


@dataclass
class Stats:
    frames: int = 0
    vehicle_updates: int = 0
    writes: int = 0
    """Node and widget property writes sent (each one websocket message)."""
    wall_s: float = 0.0
    cpu_s: float = 0.0

    def line(self, vehicles: int) -> str:
        rate = self.frames / self.wall_s if self.wall_s > 0 else 0.0
        cpu = 100.0 * self.cpu_s / self.wall_s if self.wall_s > 0 else 0.0
        return (
            f"{self.frames} frames in {self.wall_s:.1f} s ({rate:.1f} Hz), "
            f"{vehicles} vehicle(s), {self.vehicle_updates} vehicle updates, cpu {cpu:.1f}%"
        )


class Viewer:
    """The web page and its render loop (see the module docstring)."""

    def __init__(
        self,
        source: Source,
        title: str,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        rate_hz: float = DEFAULT_RATE_HZ,
    ) -> None:
        import viser  # here, so that importing hgar_view for its pure parts needs no server

        self.source = source
        self.rate_hz = rate_hz
        self.server = viser.ViserServer(host=host, port=port, label="hgar-view", verbose=False)
        add_world(self.server.scene)
        origin = look_point((0.0, 0.0, g.CG_HEIGHT_M))
        self.server.initial_camera.position = placed_position(origin)
        self.server.initial_camera.look_at = origin
        self.server.on_client_connect(self._on_connect)
        self.outbox = Outbox()
        self.panel = Panel(self.server.gui, title, self.outbox)
        self._status_key: tuple[Any, ...] | None = None
        self.cameras = CameraFollower()
        self.views: dict[int, VehicleView] = {}
        self.stats = Stats()
        self._panel_due = 0.0
        self._plot_due = 0.0
        self._replay_due = 0.0
        self._last_frame_s: float | None = None
        self._stop = threading.Event()
        if isinstance(source, ReplaySource):
            self.panel.replay = ReplayControls(
                self.server.gui,
                source.replay.duration_s,
                on_seek=source.seek,
                on_play=source.play,
                on_speed=source.set_speed,
            )

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}"

    def stop(self) -> None:
        self._stop.set()

    def close(self) -> None:
        self.source.close()
        self.server.stop()

    # ------------------------------------------------------------------ the loop

    def run(self, duration_s: float | None = None) -> Stats:
        """Render at ``rate_hz`` until ``stop()`` (or for ``duration_s`` wall seconds)."""
        period = 1.0 / self.rate_hz
        start = time.perf_counter()
        cpu0 = time.process_time()
        nxt = start
        while not self._stop.is_set():
            now = time.perf_counter()
            if duration_s is not None and now - start >= duration_s:
                break
            self.frame(now)
            nxt += period
            delay = nxt - time.perf_counter()
            if delay < -period:
                nxt = time.perf_counter()  # fell behind: drop frames instead of bursting
            elif delay > 0:
                self._stop.wait(delay)
        self.stats.wall_s = time.perf_counter() - start
        self.stats.cpu_s = time.process_time() - cpu0
        return self.stats

    def frame(self, wall_s: float) -> None:
        dt = 0.0 if self._last_frame_s is None else min(wall_s - self._last_frame_s, 0.5)
        self._last_frame_s = wall_s
        source = self.source
        source.advance(dt)
        panel_due = wall_s >= self._panel_due
        plot_due = wall_s >= self._plot_due
        look = None
        with source.lock:
            fleet = source.fleet
            now = source.now_s()
            sysids = fleet.sysids()
            for sysid in sysids:
                if sysid not in self.views:
                    self.views[sysid] = VehicleView(self.server.scene, sysid, self.outbox)
            for sysid in [s for s in self.views if s not in fleet.tracks]:
                self.views.pop(sysid).remove()  # a replay seek back before it appeared
            for sysid in sysids:
                track = fleet.tracks[sysid]
                self.views[sysid].update(track, wall_s, dt, track.alive(now))
                self.stats.vehicle_updates += 1
            if panel_due:
                self._panel_due = wall_s + PANEL_PERIOD_S
            self.panel.set_vehicles(sysids)
            track = self._chosen_track()
            if track is not None:
                alive = track.alive(now)
                key = status_key(track, alive)
                if panel_due or key != self._status_key:
                    self._status_key = key
                    self.panel.show_status(track, alive)
                if plot_due:
                    self._plot_due = wall_s + PLOT_PERIOD_S
                    self.panel.show_plots(track)
                if self.panel.follow.value and track.has_position:
                    look = g.ned_to_scene(track.pos_ned_m)
            replay = self.panel.replay
            if (
                replay is not None
                and isinstance(source, ReplaySource)
                and wall_s >= self._replay_due
            ):
                self._replay_due = wall_s + REPLAY_TIME_PERIOD_S
                replay.show_time(now, source.replay.duration_s, source.playing)
        if self.outbox:
            with self.server.atomic():
                self.stats.writes += self.outbox.apply()
        if look is not None:
            self._follow(look)
        self.stats.frames += 1

    def _on_connect(self, client: Any) -> None:
        """A new browser starts at CAMERA_OFFSET_M from the followed vehicle (or the origin)."""
        with self.source.lock:
            track = self._chosen_track()
            cg = (0.0, 0.0, g.CG_HEIGHT_M)
            if track is not None and track.has_position:
                cg = g.ned_to_scene(track.pos_ned_m)
        self.cameras.connect(client, look_point(cg))

    def _chosen_track(self) -> Any:
        chosen = self.panel.selected()
        return self.source.fleet.tracks.get(chosen) if chosen is not None else None

    def _follow(self, cg_scene_m: tuple[float, float, float]) -> None:
        """Every browser's camera on the followed vehicle (``hgar_view.camera``)."""
        self.cameras.follow(self.server.get_clients(), look_point(cg_scene_m))


def describe(source: Any) -> str:
    """One line naming the source, for the page title and the banner."""
    if isinstance(source, ReplaySource):
        log = source.replay.log
        return f"replay of {log.path} ({log.duration_s:.1f} s, {len(log.frames)} frames)"
    return "live: " + ", ".join(str(c.endpoint) for c in source.connections)
