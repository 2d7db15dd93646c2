"""The vehicle states and the wire commands of the wrong-state matrix (issue 10 item 2).

Role: reach each state of ``command_matrix.STATES`` the way a ground station does -- through the
sans-IO endpoint in front of the real firmware and plant, in lockstep (1 kHz ticks: firmware at
500 Hz, physics, then the endpoint, docs/architecture.md 2), in vehicle time -- and send each
command of ``command_matrix.COMMANDS`` as the COMMAND_LONG / COMMAND_INT a client sends. Each
state is checked to really hold (``Reached.holds``) before any command is judged in it. The
expected answers are not here: they are the table in ``command_matrix.py``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hgar_fc.firmware.status import VehicleStatus
from hgar_fc.firmware.types import Configuration, ModeId
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import EndpointConfig, MavlinkEndpoint
from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.vehicle import DEFAULT_ORIGIN, Vehicle, build_registry
from tests.unit.mavlink_helpers import Gcs, of_type, quiet_streams, texts

HOME_AMSL_M = DEFAULT_ORIGIN.alt_amsl_m
LAT_E7 = round(DEFAULT_ORIGIN.lat_deg * 1e7)
LON_E7 = round(DEFAULT_ORIGIN.lon_deg * 1e7)
NORTH_3M_E7 = 270
"""About 3 m north of home in degE7 (1e-7 deg of latitude is 1.11 cm)."""


@dataclass(frozen=True)
class Answer:
    """The final COMMAND_ACK of one command and the STATUSTEXTs that came with it."""

    result: int
    texts: tuple[str, ...]


class MatrixRig:
    """One vehicle behind its endpoint, one ground station, lockstep vehicle time."""

    def __init__(self, configuration: str = "air", params: dict[str, float] | None = None) -> None:
        registry = build_registry(LINK_PARAMS)
        for name, value in (params or {}).items():
            assert registry.set(name, value).ok, name
        self.vehicle = Vehicle(registry, configuration=configuration)
        self.endpoint = MavlinkEndpoint(
            self.vehicle.firmware, EndpointConfig(), reboot=self.vehicle.reboot
        )
        self.gcs = Gcs()
        self.t_us = 0
        quiet_streams(self.endpoint, self.gcs, 0)

    @property
    def status(self) -> VehicleStatus:
        return self.vehicle.firmware.status

    def tick(self) -> None:
        t = self.t_us
        if t % 2000 == 0:
            self.vehicle.firmware_tick(t)
        self.vehicle.physics_tick(t)
        self.endpoint.pump(t)
        self.t_us += 1000

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds * 1000)):
            self.tick()

    def run_until(self, what: str, done: Callable[[VehicleStatus], bool], limit_s: float) -> None:
        for _ in range(round(limit_s * 1000)):
            if done(self.status):
                return
            self.tick()
        raise AssertionError(f"state not reached within {limit_s} s: {what}")

    def send(self, frame: bytes) -> list[Any]:
        """Feed one frame now (no tick) and return the decoded replies."""
        self.endpoint.receive(frame, self.t_us)
        return self.gcs.decode(self.endpoint.pump(self.t_us))

    def command(self, frame: bytes) -> Answer:
        """Send a command in this tick; its final ACK (IN_PROGRESS counts as the answer of a
        long command's start) and the reasons said with it."""
        replies = self.send(frame)
        acks = of_type(replies, "COMMAND_ACK")
        assert len(acks) == 1, acks
        return Answer(acks[0].result, tuple(texts(replies)))

    def ok(self, frame: bytes) -> None:
        answer = self.command(frame)
        assert answer.result in (hgar.MAV_RESULT_ACCEPTED, hgar.MAV_RESULT_IN_PROGRESS), answer

    def long(self, command: int, *params: float) -> bytes:
        return self.gcs.command_long(command, *params)

    def param(self, name: str, value: float) -> None:
        assert self.vehicle.registry.set(name, value).ok, name

    def upload_mission(self) -> None:
        """Take off to 2 m, fly 3 m north, land: uploaded with the mission protocol."""
        items = (
            (hgar.MAV_CMD_NAV_TAKEOFF, LAT_E7, LON_E7, 2.0),
            (hgar.MAV_CMD_NAV_WAYPOINT, LAT_E7 + NORTH_3M_E7, LON_E7, 2.0),
            (hgar.MAV_CMD_NAV_LAND, LAT_E7 + NORTH_3M_E7, LON_E7, 0.0),
        )
        g = self.gcs
        frames = [g.pack(hgar.MAVLink_mission_count_message(1, 1, len(items), 0))]
        for seq, (command, x, y, z) in enumerate(items):
            frames.append(
                g.pack(
                    hgar.MAVLink_mission_item_int_message(
                        1,
                        1,
                        seq,
                        hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                        command,
                        0,
                        1,
                        0,
                        0,
                        0,
                        math.nan,
                        x,
                        y,
                        z,
                        0,
                    )
                )
            )
        replies = []
        for f in frames:
            replies += self.send(f)
        (ack,) = of_type(replies, "MISSION_ACK")
        assert ack.type == hgar.MAV_MISSION_ACCEPTED, ack

    def gcs_heartbeat(self) -> None:
        self.send(self.gcs.heartbeat())


# --------------------------------------------------------------------------- the commands


def _command_int(rig: MatrixRig, command: int, x: int, y: int, z: float) -> bytes:
    frame = hgar.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    return rig.gcs.command_int(command, frame, -1, 0, 0, math.nan, x, y, z)


def _cancel_then_ask(rig: MatrixRig) -> bytes:
    return rig.long(hgar.MAV_CMD_HGAR_TRANSFORM, 2)


C = hgar
SENDERS: dict[str, Callable[[MatrixRig], bytes]] = {
    "arm": lambda r: r.long(C.MAV_CMD_COMPONENT_ARM_DISARM, 1),
    "disarm": lambda r: r.long(C.MAV_CMD_COMPONENT_ARM_DISARM, 0),
    "force disarm": lambda r: r.long(C.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196),
    "takeoff": lambda r: r.long(
        C.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, math.nan
    ),
    "land": lambda r: r.long(C.MAV_CMD_NAV_LAND),
    "return": lambda r: r.long(C.MAV_CMD_NAV_RETURN_TO_LAUNCH),
    "mode Position": lambda r: r.long(C.MAV_CMD_DO_SET_MODE, 1, 3, 0),
    "mode Hold": lambda r: r.long(C.MAV_CMD_DO_SET_MODE, 1, 4, 3),
    "standard mode Altitude": lambda r: r.long(
        C.MAV_CMD_DO_SET_STANDARD_MODE, C.MAV_STANDARD_MODE_ALTITUDE_HOLD
    ),
    "reposition 3 m north, 2 m up": lambda r: _command_int(
        r, C.MAV_CMD_DO_REPOSITION, LAT_E7 + NORTH_3M_E7, LON_E7, 2.0
    ),
    "reposition 3 m north on the ground": lambda r: _command_int(
        r, C.MAV_CMD_DO_REPOSITION, LAT_E7 + NORTH_3M_E7, LON_E7, 0.0
    ),
    "change altitude 3 m": lambda r: r.long(
        C.MAV_CMD_DO_CHANGE_ALTITUDE, HOME_AMSL_M + 3.0, C.MAV_FRAME_GLOBAL
    ),
    "change speed 1 m/s": lambda r: r.long(C.MAV_CMD_DO_CHANGE_SPEED, 1, 1.0, -1),
    "gripper grab": lambda r: r.long(C.MAV_CMD_DO_GRIPPER, 1, C.GRIPPER_ACTION_GRAB),
    "mission start": lambda r: r.long(C.MAV_CMD_MISSION_START, 0, 0),
    "set mission current 1": lambda r: r.long(C.MAV_CMD_DO_SET_MISSION_CURRENT, 1),
    "land start": lambda r: r.long(C.MAV_CMD_DO_LAND_START),
    "fold": lambda r: r.long(C.MAV_CMD_HGAR_TRANSFORM, 1),
    "unfold": lambda r: r.long(C.MAV_CMD_HGAR_TRANSFORM, 2),
    "set payload 0.1 kg": lambda r: r.long(C.MAV_CMD_HGAR_SET_PAYLOAD, 0.1),
    "request HEARTBEAT": lambda r: r.long(C.MAV_CMD_REQUEST_MESSAGE, C.MAVLINK_MSG_ID_HEARTBEAT),
    "set ATTITUDE interval": lambda r: r.long(
        C.MAV_CMD_SET_MESSAGE_INTERVAL, C.MAVLINK_MSG_ID_ATTITUDE, 100_000
    ),
    "get ATTITUDE interval": lambda r: r.long(
        C.MAV_CMD_GET_MESSAGE_INTERVAL, C.MAVLINK_MSG_ID_ATTITUDE
    ),
    "autopilot capabilities": lambda r: r.long(C.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1),
    "protocol version": lambda r: r.long(C.MAV_CMD_REQUEST_PROTOCOL_VERSION, 1),
    "get home position": lambda r: r.long(C.MAV_CMD_GET_HOME_POSITION),
    "inject GPS failure": lambda r: r.long(
        C.MAV_CMD_INJECT_FAILURE, C.FAILURE_UNIT_SENSOR_GPS, C.FAILURE_TYPE_OFF, 0
    ),
    "reboot": lambda r: r.long(C.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1),
}
"""How each command of the matrix is sent (COMMAND_LONG, or COMMAND_INT for positions)."""


# --------------------------------------------------------------------------- the states


@dataclass(frozen=True)
class Reached:
    """A state, reached: the rig, and a check that it really holds now."""

    rig: MatrixRig
    holds: Callable[[VehicleStatus], bool]


def _booting() -> Reached:
    rig = MatrixRig()
    return Reached(rig, lambda s: s.sensors is None)


def _disarmed() -> Reached:
    rig = MatrixRig()
    rig.run(0.1)
    rig.upload_mission()
    return Reached(rig, lambda s: not s.armed and not s.flying and _air(s))


def _air(s: VehicleStatus) -> bool:
    return s.configuration is Configuration.AIR and not s.transform.active


def _armed_ground(configuration: str = "air", **params: float) -> MatrixRig:
    rig = MatrixRig(configuration, params)
    rig.run(0.1)
    rig.run_until("estimator ready", lambda s: s.estimator_ready, 10.0)
    rig.upload_mission()
    rig.ok(rig.long(hgar.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    rig.run(0.1)
    return rig


def _armed() -> Reached:
    return Reached(_armed_ground(), lambda s: s.armed and not s.flying and _air(s))


def _transforming(configuration: str, target: int, cancel: bool) -> Reached:
    rig = _armed_ground(configuration)
    rig.ok(rig.long(hgar.MAV_CMD_HGAR_TRANSFORM, target))
    rig.run(1.0)
    if cancel:
        rig.send(rig.gcs.command_cancel(hgar.MAV_CMD_HGAR_TRANSFORM))
        rig.run(0.1)
    want = Configuration.GROUND if target == 1 else Configuration.AIR
    return Reached(
        rig,
        lambda s: s.armed and s.transform.active and s.transform.target is want
        and s.transform.cancelling is cancel,
    )  # fmt: skip


def _hover(**params: float) -> MatrixRig:
    rig = _armed_ground(**params)
    rig.ok(rig.long(hgar.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, math.nan))
    rig.run_until("hover after takeoff", lambda s: s.mode is ModeId.HOLD, 15.0)
    rig.run(0.5)
    return rig


def _flying_in(mode: ModeId) -> Callable[[VehicleStatus], bool]:
    return lambda s: s.armed and s.flying and s.mode is mode and s.failsafe is None


def _taking_off() -> Reached:
    rig = _armed_ground()
    rig.ok(rig.long(hgar.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, math.nan))
    rig.run(1.0)
    return Reached(rig, _flying_in(ModeId.TAKEOFF))


def _hold() -> Reached:
    return Reached(_hover(), _flying_in(ModeId.HOLD))


def _in_mode(main: int, mode: ModeId) -> Reached:
    rig = _hover()
    rig.ok(rig.long(hgar.MAV_CMD_DO_SET_MODE, 1, main, 0))
    rig.run(0.5)
    return Reached(rig, _flying_in(mode))


def _landing() -> Reached:
    rig = _hover()
    rig.ok(rig.long(hgar.MAV_CMD_NAV_LAND))
    rig.run(0.3)
    return Reached(rig, _flying_in(ModeId.LAND))


def _failsafe(what: str, mode: ModeId) -> Callable[[VehicleStatus], bool]:
    return lambda s: (
        s.armed and s.flying and s.mode is mode and s.failsafe is not None and what in s.failsafe
    )


def _gcs_lost() -> Reached:
    rig = _hover(COM_DL_LOSS_T=1, NAV_DLL_ACT=2)
    rig.gcs_heartbeat()
    rig.run(1.5)
    return Reached(rig, _failsafe("GCS", ModeId.RETURN))


def _battery_low() -> Reached:
    rig = _hover(SIM_BAT_SOC0=0.4)
    rig.param("BAT_LOW_THR", 0.5)
    rig.run(0.5)
    return Reached(rig, _failsafe("battery", ModeId.RETURN))


def _gps_lost() -> Reached:
    rig = _hover(EKF_EN=1)  # on the ground truth (EKF_EN 0) the position is never lost
    rig.param("SIM_GPS_FAIL", 1)
    rig.run(1.0)
    return Reached(rig, _failsafe("position", ModeId.LAND))


def _folded(armed: bool) -> Reached:
    if armed:
        rig = _armed_ground("ground")
    else:
        rig = MatrixRig("ground")
        rig.run(0.1)
        rig.upload_mission()
    return Reached(
        rig,
        lambda s: s.configuration is Configuration.GROUND and s.armed is armed
        and not s.transform.active,
    )  # fmt: skip


def _driving() -> Reached:
    rig = _armed_ground("ground")
    rig.ok(_command_int(rig, hgar.MAV_CMD_DO_REPOSITION, LAT_E7 + NORTH_3M_E7, LON_E7, 0.0))
    rig.run(0.5)
    return Reached(
        rig,
        lambda s: s.configuration is Configuration.GROUND and s.armed and s.wheels_driven
        and s.estimate is not None and abs(s.estimate.ground_speed_m_s) > 0.05,
    )  # fmt: skip


def _mission() -> Reached:
    rig = _armed_ground()
    rig.ok(rig.long(hgar.MAV_CMD_MISSION_START, 0, 0))
    rig.run(2.0)
    return Reached(
        rig, lambda s: s.mode is ModeId.MISSION and s.mission_active and s.flying and s.armed
    )


BUILDERS: dict[str, Callable[[], Reached]] = {
    "booting": _booting,
    "disarmed": _disarmed,
    "armed": _armed,
    "folding": lambda: _transforming("air", 1, cancel=False),
    "unfolding": lambda: _transforming("ground", 2, cancel=False),
    "cancelling fold": lambda: _transforming("air", 1, cancel=True),
    "taking off": _taking_off,
    "hover (Hold)": _hold,
    "Position": lambda: _in_mode(3, ModeId.POSITION),
    "Altitude": lambda: _in_mode(2, ModeId.ALTITUDE),
    "landing": _landing,
    "failsafe GCS lost": _gcs_lost,
    "failsafe battery": _battery_low,
    "failsafe GPS lost": _gps_lost,
    "folded": lambda: _folded(armed=False),
    "folded armed": lambda: _folded(armed=True),
    "driving": _driving,
    "mission": _mission,
}
"""How each state of the matrix is reached."""


def checkpoint(reached: Reached) -> MatrixRig:
    """A copy of the reached vehicle behind a fresh endpoint and ground station, to send one
    command to: every command of a state is judged on the same state. (pymavlink's objects do
    not deep-copy; the endpoint keeps no vehicle state a command is judged on.)"""
    rig = reached.rig
    new = object.__new__(MatrixRig)
    # The old endpoint's parameter subscription is shared, not copied.
    new.vehicle = copy.deepcopy(rig.vehicle, {id(rig.endpoint): rig.endpoint})
    new.endpoint = MavlinkEndpoint(
        new.vehicle.firmware, EndpointConfig(), reboot=new.vehicle.reboot
    )
    new.gcs = Gcs()
    new.t_us = rig.t_us
    quiet_streams(new.endpoint, new.gcs, new.t_us)
    return new
