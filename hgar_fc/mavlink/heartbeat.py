"""Identity and connection: HEARTBEAT, AUTOPILOT_VERSION, PROTOCOL_VERSION, GCS heartbeats.

Role: docs/mavlink.md 1 (framing and identity) and 3 (heartbeat/connection). The vehicle's HEARTBEAT
has the constant type MAV_TYPE_QUADROTOR (clients fix the type from the first one; ground/air
state is mirrored elsewhere), ``autopilot`` MAV_AUTOPILOT_PX4 by default (the PX4-compatible
personality) or MAV_AUTOPILOT_GENERIC by configuration, and base_mode/custom_mode/system_status
from ``convert``. A HEARTBEAT from a MAV_TYPE_GCS sender keeps the GCS link alive (the firmware's
COM_DL_LOSS_T failsafe); other senders (companion computers, cameras) do not count.

AUTOPILOT_VERSION reports what the endpoint really serves, a flight_sw_version PX4-aware clients
accept and the project version in flight_custom_version. No docs/model.md equation applies.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

from hgar_fc.firmware.types import TelemetrySnapshot
from hgar_fc.mavlink import convert
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.version import __version__

AUTOPILOTS: dict[str, int] = {
    "px4": hgar.MAV_AUTOPILOT_PX4,
    "generic": hgar.MAV_AUTOPILOT_GENERIC,
}
"""``--autopilot`` choices: the HEARTBEAT.autopilot field only (docs/mavlink.md 1)."""

MAVLINK_WIRE_VERSION = 3
"""HEARTBEAT.mavlink_version, fixed by the protocol."""

MAVLINK_VERSION_200 = 200
"""PROTOCOL_VERSION fields: MAVLink 2 is the only version spoken, from the first frame."""

PX4_COMPATIBLE_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | hgar.FIRMWARE_VERSION_TYPE_OFFICIAL
"""AUTOPILOT_VERSION.flight_sw_version, "PX4 1.15.0 official": QGC's PX4 plugin warns about any
version below 1.4.1 (0 included) and shows -1.-1.-1 for 0; MAVSDK only displays it."""

CAPABILITIES = (
    hgar.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | hgar.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | hgar.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | hgar.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    | hgar.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | hgar.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
    | hgar.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | hgar.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
)
"""Exactly what the endpoint serves (fence and rally plans included)."""


@dataclass(frozen=True)
class Identity:
    """Who the vehicle is on the wire: what HEARTBEAT, AUTOPILOT_VERSION, SYSTEM_TIME say."""

    autopilot: int
    uid: int
    epoch_unix_us: int | None
    """UNIX time [us] at t_us = 0 (SYSTEM_TIME.time_unix_usec); None: unknown, sent as 0."""
    capabilities: int = CAPABILITIES
    """AUTOPILOT_VERSION.capabilities: what the endpoint serves (FTP added by the endpoint)."""


def stable_uid(sysid: int) -> int:
    """A 64-bit uid that is the same on every run of the same vehicle (sysid), never 0."""
    digest = hashlib.sha256(f"hgar-fc/{sysid}".encode()).digest()
    return int.from_bytes(digest[:8], "little") or 1


def is_gcs_heartbeat(msg: Any) -> bool:
    """True for a HEARTBEAT sent by a ground station (QGC, MAVProxy, MAVSDK as GroundStation)."""
    return msg.type == hgar.MAV_TYPE_GCS


def heartbeat(ident: Identity, s: TelemetrySnapshot, t_us: int, index: int) -> tuple[Any, ...]:
    """HEARTBEAT of the vehicle (docs/mavlink.md 1)."""
    mode = s.mode
    return (
        hgar.MAVLink_heartbeat_message(
            hgar.MAV_TYPE_QUADROTOR,
            ident.autopilot,
            convert.base_mode(mode, s.armed),
            convert.custom_mode_of(mode),
            convert.mav_state(s.armed, s.failsafe_active is not None),
            MAVLINK_WIRE_VERSION,
        ),
    )


def _version_bytes(version: str) -> tuple[int, ...]:
    raw = version.encode("ascii")[:8]
    return tuple(raw) + (0,) * (8 - len(raw))


_CUSTOM_VERSION = _version_bytes(__version__)
_ZERO8 = (0,) * 8
_ZERO18 = (0,) * 18


def autopilot_version(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    """AUTOPILOT_VERSION (MAV_CMD_REQUEST_MESSAGE 148, REQUEST_AUTOPILOT_CAPABILITIES)."""
    return (
        hgar.MAVLink_autopilot_version_message(
            ident.capabilities,
            PX4_COMPATIBLE_SW_VERSION,
            0,
            0,
            0,
            _CUSTOM_VERSION,
            _ZERO8,
            _ZERO8,
            0,
            0,
            ident.uid,
            _ZERO18,
        ),
    )


def protocol_version(
    ident: Identity, s: TelemetrySnapshot, t_us: int, index: int
) -> tuple[Any, ...]:
    """PROTOCOL_VERSION (older QGC asks for it): 2.0 is current, minimum and maximum."""
    v = MAVLINK_VERSION_200
    return (hgar.MAVLink_protocol_version_message(v, v, v, _ZERO8, _ZERO8),)
