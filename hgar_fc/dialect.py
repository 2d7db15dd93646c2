"""The public client module of hgar-fc's wire contract (docs/mavlink.md): what a ground station,
a viewer or a script needs, and nothing of the vehicle's internals.

* ``mavlink`` -- the generated HGAR dialect (pymavlink mavgen, MAVLink 2): message classes,
  MAV_CMD_HGAR_* and HGAR_* enums, and every common message;
* ``register_hgar_dialect()`` / ``use_hgar_dialect()`` -- make pymavlink's ``mavutil`` decode it
  (``mavutil.mavlink_connection(url, dialect="hgar")``); call them when connecting, nothing
  happens at import; ``enlarge_receive_buffer(conn)`` gives a UDP connection a receive buffer
  sized for a ``--lockstep`` vehicle;
* wire units: ``deg_to_e7``, ``e7_to_deg``, ``ned_to_lat_lon_e7``, ``lat_lon_e7_to_ned`` (the
  flat-earth map of docs/model.md 1.4 about a ``GeoOrigin``), ``EARTH_RADIUS_M``;
* the PX4 mode table: ``MODES`` (name -> ``ModeWire``: main/sub mode, custom_mode) and
  ``mode_name(custom_mode)``; ``CONFIGURATION_NAMES`` of HGAR_CONFIGURATION;
* the port plan's vehicle-side ports: ``GCS_LOCAL_PORT_BASE``, ``API_LOCAL_PORT_BASE`` (+ instance).
"""

from __future__ import annotations

from hgar_fc.firmware.types import GeoOrigin
from hgar_fc.mavlink.convert import (
    EARTH_RADIUS_M,
    MODE_TABLE,
    ModeWire,
    Refusal,
    deg_to_e7,
    e7_to_deg,
    lat_lon_e7_to_ned,
    mode_from_custom_mode,
    ned_to_lat_lon_e7,
)
from hgar_fc.mavlink.convert import mode_name as _name_of_mode
from hgar_fc.mavlink.dialect import hgar as mavlink
from hgar_fc.mavlink.mavutil_setup import (
    DIALECT_NAME,
    enlarge_receive_buffer,
    register_hgar_dialect,
    use_hgar_dialect,
)
from hgar_fc.mavlink.transport import API_LOCAL_PORT_BASE, GCS_LOCAL_PORT_BASE

__all__ = [
    "API_LOCAL_PORT_BASE",
    "CONFIGURATION_NAMES",
    "DIALECT_NAME",
    "EARTH_RADIUS_M",
    "GCS_LOCAL_PORT_BASE",
    "MODES",
    "GeoOrigin",
    "ModeWire",
    "deg_to_e7",
    "e7_to_deg",
    "enlarge_receive_buffer",
    "lat_lon_e7_to_ned",
    "mavlink",
    "mode_name",
    "ned_to_lat_lon_e7",
    "register_hgar_dialect",
    "use_hgar_dialect",
]

MODES: dict[str, ModeWire] = {wire.name: wire for wire in MODE_TABLE}
"""Mode name ("Hold", "Offboard", ...) -> its PX4 wire form."""

CONFIGURATION_NAMES: dict[int, str] = {
    mavlink.HGAR_CONFIGURATION_GROUND: "ground",
    mavlink.HGAR_CONFIGURATION_AIR: "air",
    mavlink.HGAR_CONFIGURATION_TRANSFORMING_TO_GROUND: "to_ground",
    mavlink.HGAR_CONFIGURATION_TRANSFORMING_TO_AIR: "to_air",
}
"""HGAR_STATUS.configuration -> "ground", "air", "to_ground", "to_air"."""


def mode_name(custom_mode: int) -> str | None:
    """The mode name of a HEARTBEAT's PX4 custom_mode, or None for one this vehicle has not."""
    mode = mode_from_custom_mode(custom_mode)
    return None if isinstance(mode, Refusal) else _name_of_mode(mode)
