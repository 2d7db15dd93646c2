"""The side panel: vehicle choice, status table, status texts, live plots, replay controls.

Role: docs/viewer.md 6. ``status_markdown`` and ``texts_markdown`` format one ``VehicleTrack``
(pure functions: the tests read what a person reads); ``Panel`` owns the viser GUI handles and
plans writes into the frame's ``Outbox`` only when their content changed. Plots (uPlot) show
the last ``PLOT_WINDOW_S`` of vehicle time: altitude and its setpoint [m], the four rotor speeds
[rad/s], the four arm angles [deg]. Units on screen: m, m/s, V, A, %, kg, deg, rad/s, s of
vehicle time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from hgar_view.dialect import enum_label
from hgar_view.outbox import Outbox
from hgar_view.telemetry import VehicleTrack

PLOT_WINDOW_S = 30.0
ROTOR_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd")
"""Rotor/arm 1 left, 2 front, 3 right, 4 rear (docs/model.md 2.1)."""
SPEEDS = ("0.25", "0.5", "1", "2", "5", "10")
ALTITUDE_LABELS = ("altitude [m]", "setpoint [m]")
ALTITUDE_COLOURS = ("#222222", "#d62728")
_SCALES = {"x": {"time": False}}
"""x is vehicle time in seconds, not a date."""
_PAYLOAD_SOURCES = (0, 1, 2)
_PAYLOAD_SOURCE_LABELS = {0: "commanded", 1: "measured (gripper)", 2: "estimated"}


def _num(value: float, fmt: str, unit: str = "") -> str:
    if not math.isfinite(value):
        return "-"
    return f"{value:{fmt}}{(' ' + unit) if unit else ''}"


def _payload(track: VehicleTrack) -> str:
    parts = []
    for source in _PAYLOAD_SOURCES:
        kg = track.payload_by_source_kg.get(source)
        text = "-" if kg is None else _num(kg, ".3f", "kg")
        if source == track.payload_source:
            text = f"**{text}**"
        parts.append(f"{_PAYLOAD_SOURCE_LABELS[source]} {text}")
    return " / ".join(parts)


def status_rows(track: VehicleTrack, alive: bool) -> list[tuple[str, str]]:
    """(label, value) rows of the status table of one vehicle."""
    deg = [math.degrees(a) for a in track.arm_angle_rad]
    locks = "".join("L" if track.arm_lock_bits & (1 << i) else "-" for i in range(4))
    transform = f"{track.transform_phase_name} {track.transform_progress_pct} %"
    battery = (
        f"{_num(track.battery_v, '.2f', 'V')}, {_num(track.battery_a, '.1f', 'A')}, "
        f"{track.battery_pct if track.battery_pct >= 0 else '-'} %"
    )
    return [
        ("vehicle", f"sysid {track.sysid}" + ("" if alive else " **LOST**")),
        ("mode", track.mode),
        ("armed", "ARMED" if track.armed else "disarmed"),
        ("configuration", track.configuration_name),
        ("transform", transform),
        ("landed state", track.landed_state_name),
        ("altitude", _num(track.altitude_m, ".2f", "m")),
        (
            "speed",
            f"{_num(track.ground_speed_m_s, '.2f', 'm/s')} ground, "
            f"{_num(track.climb_m_s, '.2f', 'm/s')} climb",
        ),
        ("battery", battery),
        ("payload", _payload(track)),
        ("gripper", "closed" if track.gripper_closed else "open"),
        ("arm angles", " ".join(_num(d, ".1f") for d in deg) + f" deg, locks {locks}"),
        ("rotor speeds", " ".join(_num(w, ".0f") for w in track.rotor_rad_s) + " rad/s"),
        ("vehicle time", _num(track.t_boot_s, ".3f", "s")),
    ]


def status_key(track: VehicleTrack, alive: bool) -> tuple[Any, ...]:
    """What the panel shows that changes in steps (mode, armed, configuration, transform phase,
    landed state, locks, gripper, payload source, liveness, the last status text): when it
    changes, the panel is rewritten in the same frame, not at the next ``PANEL_PERIOD_S``."""
    return (
        track.sysid,
        alive,
        track.mode,
        track.armed,
        track.hgar_seen,
        track.configuration,
        track.transform_phase,
        track.landed_state,
        track.arm_lock_bits,
        track.gripper_closed,
        track.payload_source,
        track.texts[-1] if track.texts else None,
    )


def status_markdown(track: VehicleTrack, alive: bool) -> str:
    rows = status_rows(track, alive)
    lines = ["| | |", "|---|---|"]
    lines.extend(f"| {label} | {value} |" for label, value in rows)
    return "\n".join(lines)


def texts_markdown(track: VehicleTrack) -> str:
    if not track.texts:
        return "*no status text yet*"
    lines = []
    for t in reversed(track.texts):
        when = _num(t.t_s, ".1f", "s")
        text = t.text.replace("|", "/").replace("*", "")
        lines.append(f"- `{when}` {enum_label('MAV_SEVERITY', t.severity)}: {text}")
    return "\n".join(lines)


def _window(t: Sequence[float], now: float) -> int:
    """Index of the first sample within the plot window ending at ``now``."""
    start = now - PLOT_WINDOW_S
    for k, v in enumerate(t):
        if v >= start:
            return k
    return len(t)


def plot_data(track: VehicleTrack) -> dict[str, tuple[np.ndarray, ...]]:
    """The three plots' arrays (x = vehicle time [s]); NaN where a value was not reported.
    float32 (1 ms of vehicle time resolved up to 2 h); viser's uPlot widget casts what it is given
    to float64 and sends that."""
    p = track.plots
    now = track.t_boot_s if math.isfinite(track.t_boot_s) else 0.0
    out: dict[str, tuple[np.ndarray, ...]] = {}
    t = list(p.alt_t_s)
    k = _window(t, now)
    out["altitude"] = (
        np.array(t[k:], dtype=np.float32),
        np.array(list(p.alt_m)[k:], dtype=np.float32),
        np.array(list(p.alt_setpoint_m)[k:], dtype=np.float32),
    )
    t = list(p.hgar_t_s)
    k = _window(t, now)
    tt = np.array(t[k:], dtype=np.float32)
    out["rotors"] = (tt, *(np.array(list(s)[k:], dtype=np.float32) for s in p.rotor_rad_s))
    out["arms"] = (tt, *(np.degrees(np.array(list(s)[k:], dtype=np.float32)) for s in p.arm_rad))
    return out


def fill_gaps(y: np.ndarray) -> np.ndarray:
    """NaN samples take the last finite value before them (the first finite one at the start);
    all NaN gives zeros. uPlot draws nothing at all for a series holding NaN, and the setpoint is
    unknown only where the vehicle did not report one (the series is then hidden)."""
    finite = np.isfinite(y)
    if finite.all():
        return y
    if not finite.any():
        return np.zeros_like(y)
    idx = np.where(finite, np.arange(y.size), 0)
    np.maximum.accumulate(idx, out=idx)
    out = y[idx]
    first = int(np.argmax(finite))
    out[:first] = y[first]
    return out


def _series(
    labels: Sequence[str], colours: Sequence[str], dashed: Sequence[bool] = ()
) -> tuple[dict[str, Any], ...]:
    series: list[dict[str, Any]] = [{"label": "t [s]"}]
    for i, (label, colour) in enumerate(zip(labels, colours, strict=True)):
        s: dict[str, Any] = {"label": label, "stroke": colour, "width": 1.5, "spanGaps": False}
        if i < len(dashed) and dashed[i]:
            s["dash"] = [6, 4]
        series.append(s)
    return tuple(series)


class Panel:
    """The viser GUI of the viewer (one instance per server)."""

    def __init__(self, gui: Any, title: str, outbox: Outbox) -> None:
        self.gui = gui
        self.outbox = outbox
        gui.configure_theme(control_width="large", dark_mode=False, show_logo=False)
        self.title = gui.add_markdown(f"**{title}**")
        self.vehicle = gui.add_dropdown("vehicle", ("-",), initial_value="-")
        self.follow = gui.add_checkbox("follow vehicle", initial_value=True)
        self.status = gui.add_markdown("*waiting for a vehicle (HEARTBEAT)*")
        self._last: dict[str, Any] = {}
        empty = np.zeros(0)
        with gui.add_folder("plots"):
            self.plots = {
                "altitude": gui.add_uplot(
                    (empty, empty, empty),
                    _series(ALTITUDE_LABELS, ALTITUDE_COLOURS, (False, True)),
                    title="altitude and setpoint [m]",
                    scales=_SCALES,
                    aspect=2.2,
                ),
                "rotors": gui.add_uplot(
                    (empty, empty, empty, empty, empty),
                    _series(tuple(f"rotor {i}" for i in range(1, 5)), ROTOR_COLOURS),
                    title="rotor speeds [rad/s]",
                    scales=_SCALES,
                    aspect=2.2,
                ),
                "arms": gui.add_uplot(
                    (empty, empty, empty, empty, empty),
                    _series(tuple(f"arm {i}" for i in range(1, 5)), ROTOR_COLOURS),
                    title="arm angles [deg]",
                    scales=_SCALES,
                    aspect=2.2,
                ),
            }
        with gui.add_folder("status texts"):
            self.texts = gui.add_markdown("*no status text yet*")
        self.replay: ReplayControls | None = None

    def set_vehicles(self, sysids: Sequence[int]) -> None:
        options = tuple(str(s) for s in sysids) or ("-",)
        if self._last.get("options") != options:
            self._last["options"] = options
            current = self.vehicle.value
            self.vehicle.options = options
            self.vehicle.value = current if current in options else options[0]

    def selected(self) -> int | None:
        value = self.vehicle.value
        return int(value) if value.isdigit() else None

    def _write(self, key: str, handle: Any, attr: str, value: Any) -> None:
        if self._last.get(key) is not value and self._last.get(key) != value:
            self._last[key] = value
            self.outbox.put(handle, attr, value)

    def show_status(self, track: VehicleTrack, alive: bool) -> None:
        self._write("status", self.status, "content", status_markdown(track, alive))
        self._write("texts", self.texts, "content", texts_markdown(track))

    def show_plots(self, track: VehicleTrack) -> None:
        a, h = track.plots.alt_t_s, track.plots.hgar_t_s
        key = (track.sysid, len(a), a[-1] if a else None, len(h), h[-1] if h else None)
        if self._last.get("plots") == key:
            return
        self._last["plots"] = key
        data = plot_data(track)
        shown = bool(np.isfinite(data["altitude"][2]).any())
        if self._last.get("setpoint_shown") != shown:
            self._last["setpoint_shown"] = shown
            series = _series(ALTITUDE_LABELS, ALTITUDE_COLOURS, (False, True))
            series[2]["show"] = shown  # hidden: out of the y range too
            self.outbox.put(self.plots["altitude"], "series", series)
        t, alt, setpoint = data["altitude"]
        data["altitude"] = (t, alt, fill_gaps(setpoint))
        for name, arrays in data.items():
            self.outbox.put(self.plots[name], "data", arrays)


class ReplayControls:
    """Time slider, a typed time ("go to", to the millisecond), play/pause and speed of a replay;
    callbacks run on viser's thread."""

    def __init__(
        self,
        gui: Any,
        duration_s: float,
        on_seek: Callable[[float], None],
        on_play: Callable[[bool], None],
        on_speed: Callable[[float], None],
    ) -> None:
        step = 0.01 if duration_s < 100.0 else 0.1
        with gui.add_folder("replay", order=0.5):
            self.info = gui.add_markdown("")
            self.slider = gui.add_slider(
                "time [s]", min=0.0, max=max(duration_s, step), step=step, initial_value=0.0
            )
            self.goto = gui.add_number(
                "go to [s]", initial_value=0.0, min=0.0, max=max(duration_s, step), step=0.001
            )
            self.play = gui.add_button("Play")
            self.speed = gui.add_dropdown("speed", SPEEDS, initial_value="1")
        self._playing = False

        @self.slider.on_update
        def _(event: Any) -> None:
            if event.client is not None:  # a person moved it (not show_time below)
                on_seek(float(self.slider.value))

        @self.goto.on_update
        def _(event: Any) -> None:
            if event.client is not None:  # a typed time: seek there exactly
                on_seek(float(self.goto.value))

        @self.play.on_click
        def _(_event: Any) -> None:
            self._playing = not self._playing
            self.play.label = "Pause" if self._playing else "Play"
            on_play(self._playing)

        @self.speed.on_update
        def _(_event: Any) -> None:
            on_speed(float(self.speed.value))

    def show_time(self, t_s: float, duration_s: float, playing: bool) -> None:
        """Move the slider to the replay time without it seeking again."""
        value = round(t_s, 2)
        if abs(float(self.slider.value) - value) >= 0.005:
            self.slider.value = value
        text = f"log time **{t_s:.3f}** of {duration_s:.3f} s"
        if self.info.content != text:
            self.info.content = text
        if not playing and self._playing:
            self._playing = False
            self.play.label = "Play"
