"""A small typed ground-station client for hgar-fc over pymavlink, timed by the vehicle's clock.

Role: the verbs a test, a script or ``hgar-gcs`` needs (docs/mavlink.md 3-5): connect, wait_ready,
arm/disarm, takeoff, set_altitude, goto, land, set_mode, transform (IN_PROGRESS..ACCEPTED),
set_payload, missions, parameters, Offboard setpoints, plain ``command_long``/``command_int`` that
return the COMMAND_ACK, and the STATUSTEXTs seen.

Vehicle time. Every timeout is in VEHICLE seconds, read from the ``time_boot_ms`` of the
vehicle's telemetry (docs/architecture.md 2, ArduPilot autotest's ``get_sim_time``), so the same
script works at real time, at ``--speedup N`` and in lockstep. For the same reason the GCS
HEARTBEAT (link-loss failsafe, ``COM_DL_LOSS_T``) and a streamed Offboard setpoint are sent every
period of vehicle time (or of wall time, whichever comes first). A wall-clock guard only catches
a vehicle that stopped talking (``VehicleLostError`` after ``stall_timeout_s`` of silence).

Threads. A reader thread receives every message, keeps the latest of each type and the STATUSTEXT
history, feeds the inboxes of waiting calls and sends the periodic messages; calls made from the
user's thread only send and wait. ``connect()`` registers the HGAR dialect with pymavlink's
``mavutil`` (``hgar_fc.dialect.use_hgar_dialect``) when it connects; importing this module
changes nothing in the environment or in ``sys.modules``.

Answers. A COMMAND_ACK carries no request id, and a vehicle answers every copy of a resent
command, so ACKs of an earlier request can arrive late. The client counts the copies each
request sent and the answers it got: answers still owed by earlier requests of the same command
are consumed first, never taken as the answer of a new one (they expire after
``STALE_ANSWER_S``). ACKs addressed to another ground station are ignored.

Units: SI and NED inside (positions north/east/down in metres from the vehicle's NED origin,
altitudes in metres above home); wire units only through ``hgar_fc.dialect`` (the one public
module of hgar_fc this package uses, besides pymavlink).
"""

from __future__ import annotations

import math
import struct
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from hgar_fc.dialect import (
    CONFIGURATION_NAMES,
    EARTH_RADIUS_M,
    MODES,
    GeoOrigin,
    e7_to_deg,
    enlarge_receive_buffer,
    mode_name,
    ned_to_lat_lon_e7,
    use_hgar_dialect,
)
from hgar_fc.dialect import mavlink as _dialect

mavlink: Any = _dialect

GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = mavlink.MAV_COMP_ID_MISSIONPLANNER
VEHICLE_COMPONENT_ID = mavlink.MAV_COMP_ID_AUTOPILOT1

RESULT_NAMES = {
    value: entry.name.removeprefix("MAV_RESULT_")
    for value, entry in mavlink.enums["MAV_RESULT"].items()
    if not entry.name.endswith("ENUM_END")
}
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
FAILED = mavlink.MAV_RESULT_FAILED
IN_PROGRESS = mavlink.MAV_RESULT_IN_PROGRESS
CANCELLED = mavlink.MAV_RESULT_CANCELLED

CONFIGURATIONS = {
    "ground": mavlink.HGAR_CONFIGURATION_GROUND,
    "air": mavlink.HGAR_CONFIGURATION_AIR,
}

PARAM_TYPE_INT32 = mavlink.MAV_PARAM_TYPE_INT32
PARAM_TYPE_REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
ARM_FORCE_MAGIC = 21196
NO_POSITION_TYPE_MASK = (
    mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
)
NO_VELOCITY_TYPE_MASK = (
    mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE
)
NO_ACCEL_TYPE_MASK = (
    mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
)
NO_YAW_TYPE_MASK = mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
NO_YAW_RATE_TYPE_MASK = mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE

STATUSTEXT_CHUNK_LEN = 50
MISSION_TIMEOUT_S = 1.5
"""MISSION_COUNT / ITEM resend interval [vehicle s] (docs/mavlink.md 3: 1500 ms)."""
MISSION_RETRIES = 10
"""Resends of one MISSION_COUNT or item without an answer before an upload gives up: enough
for a link that loses a third of the datagrams each way (0.51^10: one upload in 800)."""
MISSION_REQUEST_RETRY_S = 0.25
"""A download re-requests a missing MISSION_COUNT or item after this [vehicle s] (PX4's
mission retry timeout)."""
COMMAND_RESEND_S = 0.5
"""Resend a COMMAND_* that has no ACK after this long [vehicle s] (MAVSDK's interval)."""
STALE_ANSWER_S = 5.0
"""An answer still owed by an earlier request is no longer expected after this [vehicle s]."""
PARAM_RETRY_S = 1.0
REASON_WAIT_S = 0.1
"""How long a refusal waits for the STATUSTEXT that explains it [vehicle s]."""
REASON_SEVERITY_MAX = mavlink.MAV_SEVERITY_WARNING
"""The vehicle explains refusals at WARNING (phase announcements and the like are INFO)."""
_ANSWERS = frozenset({"COMMAND_ACK", "PARAM_VALUE", "MISSION_ACK"})
"""Answers whose refusal STATUSTEXT follows them: each is stamped with the text count."""
_POLL_S = 0.05


class VehicleError(RuntimeError):
    """Base of the client's errors."""


class VehicleLostError(VehicleError):
    """No message from the vehicle for ``stall_timeout_s`` of wall time."""


class CommandError(VehicleError):
    """A command was not ACCEPTED; ``ack`` is the final answer, ``reason`` the STATUSTEXT."""

    def __init__(self, what: str, ack: Ack | None, reason: str | None) -> None:
        result = "no answer" if ack is None else ack.result_name
        super().__init__(f"{what}: {result}" + (f" ({reason})" if reason else ""))
        self.ack = ack
        self.reason = reason


@dataclass(frozen=True)
class Ack:
    """A COMMAND_ACK, with the progress of every IN_PROGRESS answer seen before it."""

    command: int
    result: int
    progress: int
    in_progress: tuple[int, ...] = ()
    """``progress`` of the IN_PROGRESS answers before this one, in arrival order."""
    statustext_mark: int = 0
    """STATUSTEXTs seen when it arrived: the vehicle's reason for a refusal comes next."""

    @property
    def result_name(self) -> str:
        return RESULT_NAMES.get(self.result, str(self.result))

    @property
    def accepted(self) -> bool:
        return self.result == ACCEPTED


@dataclass(frozen=True)
class StatusText:
    severity: int
    text: str
    vehicle_time_s: float
    """Vehicle time when it arrived (latest time_boot_ms seen)."""


@dataclass(frozen=True)
class ParamList:
    """Result of a full parameter download (PARAM_REQUEST_LIST)."""

    values: dict[str, float]
    types: dict[str, int]
    indices: dict[str, int]
    counts_seen: frozenset[int]
    """Every ``param_count`` the PARAM_VALUEs carried (one value when consistent)."""
    messages: int
    """PARAM_VALUEs received, duplicates included."""

    @property
    def count(self) -> int:
        return max(self.counts_seen) if self.counts_seen else 0


@dataclass(frozen=True)
class PlanItem:
    """One mission item in the client's terms: MAV_CMD, params 1-4, optional position.

    ``north_m``/``east_m`` are metres from the vehicle's NED origin (sent as lat/lon degE7 in
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT); ``alt_m`` is metres above home (NaN: the command's
    default, e.g. MIS_TAKEOFF_ALT). Without a position the item goes in MAV_FRAME_MISSION.
    """

    command: int
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    north_m: float | None = None
    east_m: float | None = None
    alt_m: float | None = None
    autocontinue: bool = True


@dataclass(frozen=True)
class WireItem:
    """A MISSION_ITEM_INT as it goes on the wire (plan files: QGC .plan, QGC WPL 110)."""

    frame: int
    command: int
    params: tuple[float, float, float, float]
    x: int
    """Latitude degE7 in global frames, metres x 1e4 in LOCAL_NED."""
    y: int
    z: float
    autocontinue: bool = True


def waypoint(north_m: float, east_m: float, alt_m: float, hold_s: float = 0.0) -> PlanItem:
    """MAV_CMD_NAV_WAYPOINT; alt 0 on the ground is a drive target."""
    return PlanItem(
        mavlink.MAV_CMD_NAV_WAYPOINT, (hold_s, 0.0, 0.0, math.nan), north_m, east_m, alt_m
    )


def takeoff_item(alt_m: float = math.nan) -> PlanItem:
    """MAV_CMD_NAV_TAKEOFF where the vehicle is (NaN: MIS_TAKEOFF_ALT)."""
    return PlanItem(mavlink.MAV_CMD_NAV_TAKEOFF, (0.0, 0.0, 0.0, math.nan), alt_m=alt_m)


def land_item() -> PlanItem:
    """MAV_CMD_NAV_LAND where the vehicle is."""
    return PlanItem(mavlink.MAV_CMD_NAV_LAND, (0.0, 0.0, 0.0, math.nan), alt_m=0.0)


def transform_item(target: str) -> PlanItem:
    """MAV_CMD_HGAR_TRANSFORM to "ground" (fold) or "air" (unfold)."""
    return PlanItem(mavlink.MAV_CMD_HGAR_TRANSFORM, (float(_configuration(target)), 0.0, 0.0, 0.0))


def payload_item(kg: float) -> PlanItem:
    """MAV_CMD_HGAR_SET_PAYLOAD."""
    return PlanItem(mavlink.MAV_CMD_HGAR_SET_PAYLOAD, (kg, 0.0, 0.0, 0.0))


def _configuration(target: str | int) -> int:
    if isinstance(target, str):
        if target not in CONFIGURATIONS:
            raise ValueError(f"configuration must be one of {sorted(CONFIGURATIONS)}")
        return CONFIGURATIONS[target]
    return int(target)


def _int_bits_as_float(value: int) -> float:
    """PARAM_ENCODE_BYTEWISE: the INT32's bytes carried in the float field."""
    return struct.unpack("<f", struct.pack("<i", int(value)))[0]


def _float_bits_as_int(value: float) -> int:
    return struct.unpack("<i", struct.pack("<f", value))[0]


def _decode_param(msg: Any) -> float:
    if msg.param_type == PARAM_TYPE_INT32:
        return float(_float_bits_as_int(msg.param_value))
    return float(msg.param_value)


def _text(value: Any) -> str:
    if isinstance(value, bytes | bytearray):
        value = value.decode("ascii", errors="replace")
    return str(value).split("\x00", 1)[0]


class _Inbox:
    """Messages of some types, queued for one waiting call."""

    __slots__ = ("messages", "types")

    def __init__(self, types: frozenset[str]) -> None:
        self.types = types
        self.messages: deque[Any] = deque()


class Client:
    """One connection to one vehicle. Build it with ``connect(url)``."""

    def __init__(
        self,
        conn: Any,
        *,
        target_system: int | None = None,
        stall_timeout_s: float = 10.0,
        heartbeat_period_s: float = 1.0,
        offboard_period_s: float = 0.1,
    ) -> None:
        self.conn = conn
        self.mav = conn.mav
        self.stall_timeout_s = stall_timeout_s
        self._hb_period_s = heartbeat_period_s
        self._sp_period_s = offboard_period_s
        self.target_system = target_system
        self.target_component = VEHICLE_COMPONENT_ID
        self._cv = threading.Condition()
        self._latest: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._inboxes: list[_Inbox] = []
        self._texts: list[StatusText] = []
        self._chunks: dict[int, str] = {}
        self._named: dict[str, float] = {}
        self._reached: list[int] = []
        self._time_ms: int | None = None
        self.time_regressions = 0
        """time_boot_ms values lower than an earlier one (a monotonic clock gives 0)."""
        self._last_rx_wall = time.monotonic()
        self._hb_sent_ms: int | None = None
        self._hb_sent_wall = 0.0
        self._setpoint: Callable[[], None] | None = None
        self._sp_sent_ms: int | None = None
        self._sp_sent_wall = 0.0
        self._closed = False
        self._error: BaseException | None = None
        self._send_lock = threading.Lock()
        self._owed: dict[int, tuple[int, float]] = {}
        """Per command id: answers earlier requests may still get, and when they were asked."""
        self._send_heartbeat()
        self._reader = threading.Thread(target=self._read_loop, name="hgar-gcs-reader", daemon=True)
        self._reader.start()

    # ------------------------------------------------------------------ reader thread

    def _read_loop(self) -> None:
        try:
            while not self._closed:
                msg = self.conn.recv_match(blocking=True, timeout=_POLL_S)
                if msg is not None:
                    self._on_message(msg)
                self._periodic()
        except Exception as exc:  # reported to every waiting call by _check_alive
            if not self._closed:
                with self._cv:
                    self._error = exc
                    self._cv.notify_all()

    def _on_message(self, msg: Any) -> None:
        mtype = msg.get_type()
        if mtype == "BAD_DATA":
            return
        src = msg.get_srcSystem()
        with self._cv:
            if self.target_system is None:
                if (
                    mtype == "HEARTBEAT"
                    and msg.get_srcComponent() == VEHICLE_COMPONENT_ID
                    and msg.type != mavlink.MAV_TYPE_GCS
                ):
                    self.target_system = src
                else:
                    return
            if src != self.target_system:
                return
            self._last_rx_wall = time.monotonic()
            ms = getattr(msg, "time_boot_ms", None)
            if ms is not None:
                if self._time_ms is not None and ms < self._time_ms:
                    self.time_regressions += 1
                else:
                    self._time_ms = ms
            self._latest[mtype] = msg
            self._counts[mtype] = self._counts.get(mtype, 0) + 1
            if mtype == "STATUSTEXT":
                self._on_statustext(msg)
            elif mtype == "NAMED_VALUE_FLOAT":
                self._named[_text(msg.name)] = msg.value
            elif mtype == "MISSION_ITEM_REACHED":
                self._reached.append(msg.seq)
            if mtype in _ANSWERS:
                msg.statustext_mark = len(self._texts)
            for inbox in self._inboxes:
                if mtype in inbox.types:
                    inbox.messages.append(msg)
            self._cv.notify_all()

    def _on_statustext(self, msg: Any) -> None:
        text = _text(msg.text)
        chunk_id = getattr(msg, "id", 0)
        if chunk_id:
            text = self._chunks.pop(chunk_id, "") + text
            if len(_text(msg.text)) >= STATUSTEXT_CHUNK_LEN:
                self._chunks[chunk_id] = text
                return
        self._texts.append(StatusText(msg.severity, text, self._vehicle_s()))

    def _periodic(self) -> None:
        """GCS heartbeat and the streamed Offboard setpoint, per vehicle or wall period."""
        now = time.monotonic()
        ms = self._time_ms
        if self._due(ms, self._hb_sent_ms, self._hb_sent_wall, self._hb_period_s, now):
            self._send_heartbeat()
            self._hb_sent_ms, self._hb_sent_wall = ms, now
        setpoint = self._setpoint
        if setpoint is not None and self._due(
            ms, self._sp_sent_ms, self._sp_sent_wall, self._sp_period_s, now
        ):
            with self._send_lock:
                setpoint()
            self._sp_sent_ms, self._sp_sent_wall = ms, now

    @staticmethod
    def _due(ms: int | None, sent_ms: int | None, sent_wall: float, period_s: float, now: float):
        if now - sent_wall >= period_s:
            return True
        return ms is not None and (sent_ms is None or ms - sent_ms >= period_s * 1000.0)

    def _send_heartbeat(self) -> None:
        with self._send_lock:
            self.mav.heartbeat_send(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE
            )

    # ------------------------------------------------------------------ waiting

    def _vehicle_s(self) -> float:
        return math.nan if self._time_ms is None else self._time_ms / 1000.0

    @property
    def vehicle_time_s(self) -> float:
        """Latest vehicle time seen (time_boot_ms), seconds; NaN before any."""
        with self._cv:
            return self._vehicle_s()

    def _check_alive(self) -> None:
        if self._error is not None:
            raise VehicleLostError(f"reader stopped: {self._error!r}")
        if time.monotonic() - self._last_rx_wall > self.stall_timeout_s:
            raise VehicleLostError(
                f"no message from the vehicle for {self.stall_timeout_s:g} s (wall time)"
            )

    def _deadline(self, timeout_s: float) -> Callable[[], bool]:
        """A check that turns true after ``timeout_s`` of vehicle time from now (of wall time
        until the first vehicle time is known). Call with the lock held."""
        start_ms = self._time_ms
        wall_end = time.monotonic() + timeout_s

        def expired() -> bool:
            nonlocal start_ms
            self._check_alive()
            now_ms = self._time_ms
            if now_ms is None:
                return time.monotonic() >= wall_end
            if start_ms is None:
                start_ms = now_ms
            return now_ms - start_ms >= timeout_s * 1000.0

        return expired

    def _wait(self, ready: Callable[[], Any], timeout_s: float) -> Any:
        """Wait (lock held) until ``ready()`` is truthy or ``timeout_s`` of vehicle time passed;
        returns ``ready()``'s value, or None on timeout."""
        expired = self._deadline(timeout_s)
        while True:
            value = ready()
            if value:
                return value
            if expired():
                return None
            self._cv.wait(_POLL_S)

    def wait_for(
        self, predicate: Callable[[Client], bool], timeout_s: float, what: str = "condition"
    ) -> None:
        """Wait until ``predicate(client)`` holds; TimeoutError after ``timeout_s`` vehicle s."""
        with self._cv:
            expired = self._deadline(timeout_s)
        while True:
            if predicate(self):
                return
            with self._cv:
                if expired():
                    raise TimeoutError(
                        f"{what} not met within {timeout_s:g} s of vehicle time "
                        f"(t = {self._vehicle_s():.2f} s); last STATUSTEXT: {self._last_text()}"
                    )
                self._cv.wait(_POLL_S)

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` of vehicle time pass."""
        with self._cv:
            start = self._vehicle_s()
        if math.isnan(start):
            self.wait_ready()
            start = self.vehicle_time_s
        self.wait_for(lambda c: c.vehicle_time_s - start >= seconds, seconds + 5.0, "sleep")

    def _last_text(self) -> str:
        return repr(self._texts[-1].text) if self._texts else "none"

    @contextmanager
    def _inbox(self, *types: str) -> Iterator[_Inbox]:
        inbox = _Inbox(frozenset(types))
        with self._cv:
            self._inboxes.append(inbox)
        try:
            yield inbox
        finally:
            with self._cv:
                self._inboxes.remove(inbox)

    def _take(self, inbox: _Inbox, match: Callable[[Any], bool]) -> Callable[[], Any]:
        def ready() -> Any:
            while inbox.messages:
                msg = inbox.messages.popleft()
                if match(msg):
                    return msg
            return None

        return ready

    # ------------------------------------------------------------------ connection state

    def wait_ready(self, timeout_s: float = 15.0) -> None:
        """Wait for the vehicle's HEARTBEAT and its first timed telemetry (wall-clock timeout:
        before telemetry there is no vehicle time)."""
        end = time.monotonic() + timeout_s
        with self._cv:
            while self.target_system is None or self._time_ms is None:
                if self._error is not None:
                    raise VehicleLostError(f"reader stopped: {self._error!r}")
                if time.monotonic() >= end:
                    raise TimeoutError(f"no vehicle heartbeat and telemetry within {timeout_s} s")
                self._cv.wait(_POLL_S)

    def latest(self, mtype: str) -> Any | None:
        """The latest message of ``mtype`` from the vehicle, or None."""
        with self._cv:
            return self._latest.get(mtype)

    def count(self, mtype: str) -> int:
        with self._cv:
            return self._counts.get(mtype, 0)

    def wait_message(self, mtype: str, timeout_s: float = 5.0) -> Any:
        """The next ``mtype`` message (vehicle-time timeout)."""
        with self._inbox(mtype) as inbox:
            with self._cv:
                msg = self._wait(self._take(inbox, lambda m: True), timeout_s)
        if msg is None:
            raise TimeoutError(f"no {mtype} within {timeout_s:g} s of vehicle time")
        return msg

    @property
    def statustexts(self) -> list[StatusText]:
        with self._cv:
            return list(self._texts)

    def texts(self) -> list[str]:
        """Every STATUSTEXT seen, in order."""
        with self._cv:
            return [t.text for t in self._texts]

    @property
    def items_reached(self) -> list[int]:
        """MISSION_ITEM_REACHED sequence numbers, in arrival order."""
        with self._cv:
            return list(self._reached)

    @property
    def named_values(self) -> dict[str, float]:
        with self._cv:
            return dict(self._named)

    @property
    def armed(self) -> bool:
        hb = self.latest("HEARTBEAT")
        return hb is not None and bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def armable(self) -> bool:
        """The vehicle's pre-arm checks pass: the latest SYS_STATUS has the
        MAV_SYS_STATUS_PREARM_CHECK health bit (what MAVSDK's ``health.is_armable`` reads).
        False before the first SYS_STATUS and while a noisy vehicle's estimator converges."""
        st = self.latest("SYS_STATUS")
        return st is not None and bool(
            st.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK
        )

    @property
    def mode(self) -> str:
        """Mode name from the HEARTBEAT's PX4 custom_mode ("" before one, "?" if unknown)."""
        hb = self.latest("HEARTBEAT")
        if hb is None:
            return ""
        return mode_name(hb.custom_mode) or "?"

    @property
    def landed_state(self) -> int:
        ess = self.latest("EXTENDED_SYS_STATE")
        return mavlink.MAV_LANDED_STATE_UNDEFINED if ess is None else ess.landed_state

    @property
    def landed(self) -> bool:
        return self.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND

    @property
    def configuration(self) -> str:
        """ "ground", "air", "to_ground", "to_air" (HGAR_STATUS), "" before one."""
        st = self.latest("HGAR_STATUS")
        return "" if st is None else CONFIGURATION_NAMES.get(st.configuration, "?")

    @property
    def position_ned_m(self) -> tuple[float, float, float]:
        lp = self.latest("LOCAL_POSITION_NED")
        return (math.nan,) * 3 if lp is None else (lp.x, lp.y, lp.z)

    @property
    def velocity_ned_m_s(self) -> tuple[float, float, float]:
        lp = self.latest("LOCAL_POSITION_NED")
        return (math.nan,) * 3 if lp is None else (lp.vx, lp.vy, lp.vz)

    @property
    def altitude_m(self) -> float:
        """Height above home [m] (GLOBAL_POSITION_INT.relative_alt)."""
        gp = self.latest("GLOBAL_POSITION_INT")
        return math.nan if gp is None else gp.relative_alt / 1000.0

    @property
    def esc_rpm(self) -> tuple[int, ...]:
        esc = self.latest("ESC_STATUS")
        return () if esc is None else tuple(esc.rpm)

    def home_amsl_m(self, timeout_s: float = 5.0) -> float:
        """Home's altitude above mean sea level [m] (HOME_POSITION.altitude)."""
        return self._home_position(timeout_s).altitude / 1000.0

    def origin(self, timeout_s: float = 5.0) -> GeoOrigin:
        """The vehicle's NED origin, from HOME_POSITION (its lat/lon/alt and x/y/z offsets)."""
        home = self._home_position(timeout_s)
        lat_home = e7_to_deg(home.latitude)
        lat0 = lat_home - math.degrees(home.x / EARTH_RADIUS_M)
        lon0 = e7_to_deg(home.longitude) - math.degrees(
            home.y / (EARTH_RADIUS_M * math.cos(math.radians(lat0)))
        )
        return GeoOrigin(lat0, lon0, home.altitude / 1000.0 + home.z)

    def _home_position(self, timeout_s: float) -> Any:
        home = self.latest("HOME_POSITION")
        if home is None:
            with self._inbox("HOME_POSITION") as inbox:
                self.command_long(
                    mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION
                )
                with self._cv:
                    home = self._wait(self._take(inbox, lambda m: True), timeout_s)
            if home is None:
                raise TimeoutError(f"no HOME_POSITION within {timeout_s:g} s")
        return home

    # ------------------------------------------------------------------ commands

    def command_long(
        self,
        command: int,
        *params: float,
        timeout_s: float = 3.0,
        final: bool = False,
        final_timeout_s: float = 60.0,
    ) -> Ack:
        """Send COMMAND_LONG (params 1-7, missing ones 0) and return its COMMAND_ACK.

        Resent every ``COMMAND_RESEND_S`` without an answer (confirmation counting up). With
        ``final`` an IN_PROGRESS answer is followed to the final one (``final_timeout_s``)."""
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        if len(p) != 7:
            raise ValueError("COMMAND_LONG has 7 parameters")

        def send(confirmation: int) -> None:
            self.mav.command_long_send(
                self.target_system or 0, self.target_component, command, confirmation, *p
            )

        return self._command(command, send, timeout_s, final, final_timeout_s)

    def command_int(
        self,
        command: int,
        frame: int,
        params: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
        x: int = 0,
        y: int = 0,
        z: float = 0.0,
        *,
        timeout_s: float = 3.0,
    ) -> Ack:
        """Send COMMAND_INT and return its COMMAND_ACK (resent like ``command_long``)."""
        p = [float(v) for v in params] + [0.0] * (4 - len(params))

        def send(confirmation: int) -> None:
            self.mav.command_int_send(
                self.target_system or 0,
                self.target_component,
                frame,
                command,
                0,
                0,
                *p[:4],
                int(x),
                int(y),
                float(z),
            )

        return self._command(command, send, timeout_s, False, timeout_s)

    def _command(
        self,
        command: int,
        send: Callable[[int], None],
        timeout_s: float,
        final: bool,
        final_timeout_s: float,
    ) -> Ack:
        progress: list[int] = []
        copies = 0
        with self._inbox("COMMAND_ACK") as inbox:
            ready = self._take(inbox, lambda m: self._answers(command, m))
            attempts = max(1, math.ceil(timeout_s / COMMAND_RESEND_S))
            ack = None
            try:
                for confirmation in range(attempts):
                    with self._send_lock:
                        send(confirmation)
                    copies += 1
                    with self._cv:
                        ack = self._wait(ready, COMMAND_RESEND_S)
                    if ack is not None:
                        break
            finally:
                self._owe(command, copies - (ack is not None))
            if ack is None:
                raise CommandError(f"command {command}", None, "no COMMAND_ACK")
            while final and ack.result == IN_PROGRESS:
                progress.append(ack.progress)
                with self._cv:
                    nxt = self._wait(ready, final_timeout_s)
                if nxt is None:
                    raise CommandError(
                        f"command {command}",
                        Ack(command, ack.result, ack.progress, tuple(progress)),
                        f"no final COMMAND_ACK within {final_timeout_s:g} s",
                    )
                ack = nxt
        return Ack(command, ack.result, ack.progress, tuple(progress), ack.statustext_mark)

    def _answers(self, command: int, msg: Any) -> bool:
        """Whether a COMMAND_ACK answers the request being made (lock held): for this command
        and this ground station, and not one still owed to an earlier request."""
        if msg.command != command or msg.target_system not in (0, self.mav.srcSystem):
            return False
        owed, asked_s = self._owed.get(command, (0, 0.0))
        if owed > 0 and not self._vehicle_s() - asked_s > STALE_ANSWER_S:
            self._owed[command] = (owed - 1, asked_s)
            return False
        return True

    def _owe(self, command: int, copies: int) -> None:
        """``copies`` sent for ``command`` whose answers are still to come."""
        if copies > 0:
            with self._cv:
                owed, _ = self._owed.get(command, (0, 0.0))
                self._owed[command] = (owed + copies, self._vehicle_s())

    def _reason_after(self, mark: int) -> str | None:
        """The first WARNING-or-worse STATUSTEXT from index ``mark`` on (the refusal reason the
        vehicle sends right after its answer), waiting briefly for it."""

        def reason() -> str | None:
            for t in self._texts[mark:]:
                if t.severity <= REASON_SEVERITY_MAX:
                    return t.text
            return None

        with self._cv:
            return self._wait(reason, REASON_WAIT_S)

    def _require(self, what: str, command: int, *params: float, **kw: Any) -> Ack:
        ack = self.command_long(command, *params, **kw)
        if not ack.accepted:
            raise CommandError(what, ack, self._reason_after(ack.statustext_mark))
        return ack

    def arm(self, force: bool = False) -> Ack:
        return self._require(
            "arm", mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, ARM_FORCE_MAGIC if force else 0
        )

    def disarm(self, force: bool = False) -> Ack:
        return self._require(
            "disarm", mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, ARM_FORCE_MAGIC if force else 0
        )

    def takeoff(self, altitude_m: float | None = None) -> Ack:
        """MAV_CMD_NAV_TAKEOFF to ``altitude_m`` above home, sent AMSL (home's AMSL altitude +
        ``altitude_m``) in param7 as QGC does (None: NaN, the vehicle's MIS_TAKEOFF_ALT, as
        MAVSDK does)."""
        amsl = math.nan if altitude_m is None else self.home_amsl_m() + altitude_m
        nan = math.nan
        return self._require("takeoff", mavlink.MAV_CMD_NAV_TAKEOFF, nan, 0, 0, nan, nan, nan, amsl)

    def set_altitude(self, altitude_m: float) -> Ack:
        """MAV_CMD_DO_CHANGE_ALTITUDE, metres above home."""
        return self._require(
            "change altitude",
            mavlink.MAV_CMD_DO_CHANGE_ALTITUDE,
            altitude_m,
            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        )

    def goto(
        self,
        north_m: float,
        east_m: float,
        altitude_m: float,
        yaw_deg: float = math.nan,
        speed_m_s: float = -1.0,
    ) -> Ack:
        """MAV_CMD_DO_REPOSITION as COMMAND_INT (QGC's and MAVSDK's goto): a point north/east of
        the origin at ``altitude_m`` above home; in ground configuration a drive target."""
        lat, lon = ned_to_lat_lon_e7(north_m, east_m, self.origin())
        ack = self.command_int(
            mavlink.MAV_CMD_DO_REPOSITION,
            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            (speed_m_s, mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0.0, yaw_deg),
            lat,
            lon,
            altitude_m,
        )
        if not ack.accepted:
            raise CommandError("reposition", ack, self._reason_after(ack.statustext_mark))
        return ack

    def land(self) -> Ack:
        return self._require("land", mavlink.MAV_CMD_NAV_LAND)

    def return_to_launch(self) -> Ack:
        return self._require("return", mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)

    def set_mode(self, name: str) -> Ack:
        """MAV_CMD_DO_SET_MODE with the PX4 main/sub mode of ``name`` (e.g. "Offboard")."""
        wire = MODES.get(name)
        if wire is None:
            raise ValueError(f"mode must be one of {sorted(MODES)}, not {name!r}")
        return self._require(
            f"set mode {name}",
            mavlink.MAV_CMD_DO_SET_MODE,
            mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            wire.main_mode,
            wire.sub_mode,
        )

    def transform(self, target: str, timeout_s: float = 60.0) -> Ack:
        """Fold ("ground") or unfold ("air"); waits for the final ACK after the IN_PROGRESS
        answers (their progress in ``Ack.in_progress``)."""
        return self._require(
            f"transform to {target}",
            mavlink.MAV_CMD_HGAR_TRANSFORM,
            _configuration(target),
            final=True,
            final_timeout_s=timeout_s,
        )

    def cancel_transform(self) -> None:
        """COMMAND_CANCEL of a running MAV_CMD_HGAR_TRANSFORM: the vehicle returns to the start
        configuration and the transform's final ACK is CANCELLED (or FAILED)."""
        with self._send_lock:
            self.mav.command_cancel_send(
                self.target_system or 0, self.target_component, mavlink.MAV_CMD_HGAR_TRANSFORM
            )

    def set_payload(self, kg: float) -> Ack:
        """MAV_CMD_HGAR_SET_PAYLOAD: the payload mass the controllers use."""
        return self._require("set payload", mavlink.MAV_CMD_HGAR_SET_PAYLOAD, kg)

    def start_mission(self, first_seq: int = 0) -> Ack:
        return self._require("start mission", mavlink.MAV_CMD_MISSION_START, first_seq)

    # ------------------------------------------------------------------ Offboard

    def stream_setpoint(
        self,
        pos_ned_m: tuple[float, float, float] | None = None,
        vel_ned_m_s: tuple[float, float, float] | None = None,
        yaw_rad: float | None = None,
        yaw_rate_rad_s: float | None = None,
    ) -> None:
        """Stream SET_POSITION_TARGET_LOCAL_NED every ``offboard_period_s`` of vehicle time
        (Offboard needs >= 2 Hz); all None stops the stream. Sent once at once."""
        if pos_ned_m is vel_ned_m_s is yaw_rad is yaw_rate_rad_s is None:
            self._setpoint = None
            return
        mask = NO_ACCEL_TYPE_MASK
        if pos_ned_m is None:
            mask |= NO_POSITION_TYPE_MASK
        if vel_ned_m_s is None:
            mask |= NO_VELOCITY_TYPE_MASK
        if yaw_rad is None:
            mask |= NO_YAW_TYPE_MASK
        if yaw_rate_rad_s is None:
            mask |= NO_YAW_RATE_TYPE_MASK
        x, y, z = pos_ned_m or (0.0, 0.0, 0.0)
        vx, vy, vz = vel_ned_m_s or (0.0, 0.0, 0.0)

        def send() -> None:
            ms = self._time_ms or 0
            self.mav.set_position_target_local_ned_send(
                ms,
                self.target_system or 0,
                self.target_component,
                mavlink.MAV_FRAME_LOCAL_NED,
                mask,
                x,
                y,
                z,
                vx,
                vy,
                vz,
                0.0,
                0.0,
                0.0,
                yaw_rad or 0.0,
                yaw_rate_rad_s or 0.0,
            )

        with self._send_lock:
            send()
        self._setpoint = send

    # ------------------------------------------------------------------ parameters

    def get_param(self, name: str, timeout_s: float = 3.0) -> float:
        """PARAM_REQUEST_READ by name; KeyError when the vehicle has no such parameter."""
        pid = name.encode("ascii")
        with self._inbox("PARAM_VALUE") as inbox:
            ready = self._take(inbox, lambda m: _text(m.param_id) == name)
            for _ in range(max(1, math.ceil(timeout_s / PARAM_RETRY_S))):
                with self._send_lock:
                    self.mav.param_request_read_send(
                        self.target_system or 0, self.target_component, pid, -1
                    )
                with self._cv:
                    msg = self._wait(ready, PARAM_RETRY_S)
                if msg is not None:
                    return _decode_param(msg)
        raise KeyError(f"no PARAM_VALUE for {name!r} within {timeout_s:g} s")

    def set_param(
        self, name: str, value: float, param_type: int | None = None, timeout_s: float = 3.0
    ) -> float:
        """PARAM_SET; returns the value the vehicle holds. Raises CommandError (with the
        STATUSTEXT) when the vehicle kept another value."""
        if param_type is None:
            param_type = self._param_type(name)
        wire = _int_bits_as_float(int(value)) if param_type == PARAM_TYPE_INT32 else float(value)
        pid = name.encode("ascii")
        with self._inbox("PARAM_VALUE") as inbox:
            ready = self._take(inbox, lambda m: _text(m.param_id) == name)
            msg = None
            for _ in range(max(1, math.ceil(timeout_s / PARAM_RETRY_S))):
                with self._send_lock:
                    self.mav.param_set_send(
                        self.target_system or 0, self.target_component, pid, wire, param_type
                    )
                with self._cv:
                    msg = self._wait(ready, PARAM_RETRY_S)
                if msg is not None:
                    break
        if msg is None:
            raise CommandError(f"set {name}", None, "no PARAM_VALUE")
        held = _decode_param(msg)
        expected = float(int(value)) if param_type == PARAM_TYPE_INT32 else _f32(value)
        if held != expected:
            reason = self._reason_after(msg.statustext_mark)
            raise CommandError(f"set {name} = {value:g}", None, reason)
        return held

    def _param_type(self, name: str) -> int:
        with self._inbox("PARAM_VALUE") as inbox:
            ready = self._take(inbox, lambda m: _text(m.param_id) == name)
            with self._send_lock:
                self.mav.param_request_read_send(
                    self.target_system or 0, self.target_component, name.encode("ascii"), -1
                )
            with self._cv:
                msg = self._wait(ready, PARAM_RETRY_S * 3)
        if msg is None:
            raise KeyError(f"vehicle has no parameter {name!r}")
        return int(msg.param_type)

    def fetch_all_params(self, timeout_s: float = 20.0) -> ParamList:
        """PARAM_REQUEST_LIST, then PARAM_REQUEST_READ by index for any index that was missed."""
        values: dict[str, float] = {}
        types: dict[str, int] = {}
        indices: dict[str, int] = {}
        by_index: dict[int, str] = {}
        counts: set[int] = set()
        received = 0
        with self._inbox("PARAM_VALUE") as inbox:

            def drain() -> bool:
                nonlocal received
                while inbox.messages:
                    m = inbox.messages.popleft()
                    received += 1
                    name = _text(m.param_id)
                    values[name] = _decode_param(m)
                    types[name] = int(m.param_type)
                    indices[name] = m.param_index
                    by_index[m.param_index] = name
                    counts.add(m.param_count)
                return bool(counts) and len(by_index) >= max(counts)

            def request_list() -> None:
                with self._send_lock:
                    self.mav.param_request_list_send(self.target_system or 0, self.target_component)

            request_list()
            with self._cv:
                done = self._wait(drain, min(timeout_s, 5.0))
                expired = self._deadline(timeout_s)
            # On a lossy link: ask again for the list until a count is known, then for every
            # index still missing, round after round, until done or ``timeout_s``.
            while not done:
                with self._cv:
                    if expired():
                        break
                if not counts:
                    request_list()
                else:
                    for index in range(max(counts)):
                        if index not in by_index:
                            with self._send_lock:
                                self.mav.param_request_read_send(
                                    self.target_system or 0, self.target_component, b"", index
                                )
                with self._cv:
                    done = self._wait(drain, PARAM_RETRY_S)
        if not done:
            raise TimeoutError(
                f"parameter download incomplete: {len(by_index)} of {max(counts, default=0)}"
            )
        return ParamList(values, types, indices, frozenset(counts), received)

    # ------------------------------------------------------------------ missions

    def upload_mission(
        self,
        items: Sequence[PlanItem | WireItem],
        mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION,
    ) -> int:
        """Upload a plan (MISSION_COUNT, MISSION_REQUEST_INT..., MISSION_ACK); returns the
        MAV_MISSION_RESULT (raises CommandError unless ACCEPTED)."""
        needs_origin = any(isinstance(i, PlanItem) and i.north_m is not None for i in items)
        origin = self.origin() if needs_origin else None
        wires = [self._item_wire(i, item, origin) for i, item in enumerate(items)]
        ts, tc = self.target_system or 0, self.target_component
        with self._inbox("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK") as inbox:

            def next_message() -> Any:
                return inbox.messages.popleft() if inbox.messages else None

            def send_count() -> None:
                with self._send_lock:
                    self.mav.mission_count_send(ts, tc, len(wires), mission_type)

            last_sent: Callable[[], None] = send_count
            send_count()
            retries = 0
            while True:
                with self._cv:
                    msg = self._wait(next_message, MISSION_TIMEOUT_S)
                if msg is None:
                    retries += 1
                    if retries > MISSION_RETRIES:
                        raise CommandError("mission upload", None, "vehicle stopped answering")
                    last_sent()
                    continue
                if getattr(msg, "mission_type", 0) != mission_type:
                    continue
                if msg.get_type() == "MISSION_ACK":
                    if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                        raise CommandError(
                            f"mission upload (MAV_MISSION_RESULT {msg.type})",
                            None,
                            self._reason_after(msg.statustext_mark),
                        )
                    return int(msg.type)
                seq = msg.seq
                if not 0 <= seq < len(wires):
                    continue
                retries = 0
                wire = wires[seq]

                def send_item(wire: tuple = wire, seq: int = seq) -> None:
                    with self._send_lock:
                        self.mav.mission_item_int_send(ts, tc, seq, *wire, mission_type)

                send_item()
                last_sent = send_item

    def download_mission(
        self, mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION, timeout_s: float = 60.0
    ) -> list[WireItem]:
        """Download a plan (MISSION_REQUEST_LIST, MISSION_COUNT, MISSION_REQUEST_INT for each
        item, MISSION_ACK); a missing answer is asked for again every
        ``MISSION_REQUEST_RETRY_S``. Raises TimeoutError after ``timeout_s`` of vehicle time."""
        ts, tc = self.target_system or 0, self.target_component
        items: list[WireItem] = []
        count: int | None = None
        with self._inbox("MISSION_COUNT", "MISSION_ITEM_INT") as inbox:

            def ask() -> None:
                with self._send_lock:
                    if count is None:
                        self.mav.mission_request_list_send(ts, tc, mission_type)
                    else:
                        self.mav.mission_request_int_send(ts, tc, len(items), mission_type)

            def answer() -> Any:
                while inbox.messages:
                    m = inbox.messages.popleft()
                    if getattr(m, "mission_type", 0) != mission_type:
                        continue
                    if count is None and m.get_type() == "MISSION_COUNT":
                        return m
                    if count is not None and m.get_type() == "MISSION_ITEM_INT":
                        if m.seq == len(items):
                            return m
                return None

            with self._cv:
                expired = self._deadline(timeout_s)
            while count is None or len(items) < count:
                ask()
                with self._cv:
                    msg = self._wait(answer, MISSION_REQUEST_RETRY_S)
                    if msg is None and expired():
                        got = f"{len(items)} of {count}" if count is not None else "no count"
                        raise TimeoutError(f"mission download incomplete: {got}")
                if msg is None:
                    continue
                if count is None:
                    count = int(msg.count)
                    continue
                items.append(
                    WireItem(
                        msg.frame,
                        msg.command,
                        (msg.param1, msg.param2, msg.param3, msg.param4),
                        msg.x,
                        msg.y,
                        msg.z,
                        bool(msg.autocontinue),
                    )
                )
        with self._send_lock:
            self.mav.mission_ack_send(ts, tc, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        return items

    @staticmethod
    def _item_wire(seq: int, item: PlanItem | WireItem, origin: GeoOrigin | None) -> tuple:
        if isinstance(item, WireItem):
            return (
                item.frame,
                item.command,
                0,
                int(item.autocontinue),
                *item.params,
                item.x,
                item.y,
                item.z,
            )
        alt = math.nan if item.alt_m is None else item.alt_m
        if item.north_m is not None and item.east_m is not None:
            assert origin is not None
            x, y = ned_to_lat_lon_e7(item.north_m, item.east_m, origin)
            frame = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        elif item.alt_m is not None:
            x, y = 0, 0
            frame = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        else:
            x, y, alt = 0, 0, 0.0
            frame = mavlink.MAV_FRAME_MISSION
        return (frame, item.command, 0, int(item.autocontinue), *item.params, x, y, alt)

    # ------------------------------------------------------------------ waits for common states

    def wait_altitude(self, altitude_m: float, tolerance_m: float = 0.1, timeout_s: float = 30.0):
        self.wait_for(
            lambda c: abs(c.altitude_m - altitude_m) <= tolerance_m,
            timeout_s,
            f"altitude {altitude_m:g} +- {tolerance_m:g} m",
        )

    def wait_mode(self, name: str, timeout_s: float = 10.0) -> None:
        self.wait_for(lambda c: c.mode == name, timeout_s, f"mode {name}")

    def wait_armable(self, timeout_s: float = 30.0) -> None:
        """Wait until the pre-arm checks pass (``armable``), as a script should before its first
        arm: a vehicle on noisy sensors refuses to arm for its first seconds, until its estimator
        has converged (docs/estimator.md 6). The vehicle reports it at the SYS_STATUS rate."""
        self.wait_for(lambda c: c.armable, timeout_s, "pre-arm checks pass")

    def wait_disarmed(self, timeout_s: float = 60.0) -> None:
        self.wait_for(lambda c: not c.armed, timeout_s, "disarmed")

    def wait_configuration(self, name: str, timeout_s: float = 30.0) -> None:
        self.wait_for(lambda c: c.configuration == name, timeout_s, f"configuration {name}")

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        self._closed = True
        self._setpoint = None
        self._reader.join(timeout=1.0)
        self.conn.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _f32(value: float) -> float:
    return struct.unpack("<f", struct.pack("<f", float(value)))[0]


def connect(
    url: str,
    *,
    source_system: int = GCS_SYSTEM_ID,
    source_component: int = GCS_COMPONENT_ID,
    target_system: int | None = None,
    ready_timeout_s: float | None = 15.0,
    signing_key: bytes | None = None,
    **options: Any,
) -> Client:
    """Open ``url`` (pymavlink syntax: ``udpin:127.0.0.1:14540``, ``udpout:127.0.0.1:18570``)
    and, unless ``ready_timeout_s`` is None, wait for the vehicle's heartbeat and telemetry.

    ``signing_key`` (32 bytes, the vehicle's ``--signing-key``) signs every frame sent; pymavlink
    stamps them from the wall clock, as the vehicle's signing clock runs on the host's UNIX time in
    every run mode, so signing works at real time, ``--speedup`` and ``--lockstep`` alike
    (docs/mavlink.md 3.8)."""
    mavutil = use_hgar_dialect()
    conn = mavutil.mavlink_connection(
        url, source_system=source_system, source_component=source_component, dialect="hgar"
    )
    enlarge_receive_buffer(conn)
    if signing_key is not None:
        conn.setup_signing(signing_key, sign_outgoing=True)
    client = Client(conn, target_system=target_system, **options)
    if ready_timeout_s is not None:
        try:
            client.wait_ready(ready_timeout_s)
        except BaseException:
            client.close()
            raise
    return client
