"""Setpoints: what a mode asks of the controllers for one update.

Role: the only output of ``Mode.run``. A mode never touches the mixer, the sequencer or MAVLink; it
returns one of these and the firmware routes it through a table to the right controller (flight
position/velocity/attitude, ground speed/waypoint, or idle). Units SI, NED, radians.

``position_target`` gives the setpoint of a tick as the ``PositionTarget`` that telemetry reports
(POSITION_TARGET_LOCAL_NED, docs/mavlink.md 6.2): the parts the setpoint sets, NaN for the rest.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hgar_fc.interfaces import Vec3


@dataclass(frozen=True, slots=True)
class HoverAt:
    """Fly to ``pos_ned_m`` along a rest-to-rest quintic (docs/model.md 5.1) and hold there."""

    pos_ned_m: Vec3
    yaw_rad: float
    speed_m_s: float | None = None
    min_duration_s: float = 0.0


@dataclass(frozen=True, slots=True)
class FlyVelocity:
    """Track a velocity (NED) and yaw rate directly, e.g. from sticks or Offboard."""

    vel_ned_m_s: Vec3
    yaw_rate_rad_s: float = 0.0


@dataclass(frozen=True, slots=True)
class FlyAttitude:
    """Altitude mode: tilt angles from the sticks, climb rate and yaw rate (reference mode b)."""

    roll_rad: float
    pitch_rad: float
    yaw_rate_rad_s: float
    climb_rate_m_s: float


@dataclass(frozen=True, slots=True)
class AttitudeTo:
    """Reference mode (b): quintics to an altitude (above the NED origin) and attitude."""

    altitude_m: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    duration_s: float | None = None


@dataclass(frozen=True, slots=True)
class Drive:
    """Ground mode: forward speed and yaw rate references (docs/model.md 7.3 command mode)."""

    speed_m_s: float
    yaw_rate_rad_s: float


@dataclass(frozen=True, slots=True)
class DriveTo:
    """Ground mode: drive to a point (NED north/east) with the waypoint outer loop of 7.3.

    ``speed_m_s`` lowers the ground speed limit for this leg (a mission's CHANGE_SPEED)."""

    north_m: float
    east_m: float
    speed_m_s: float | None = None


@dataclass(frozen=True, slots=True)
class Idle:
    """On the ground, nothing to do: rotors idle (AIR, armed) or stopped, wheels braked."""


IDLE = Idle()

Setpoint = HoverAt | FlyVelocity | FlyAttitude | AttitudeTo | Drive | DriveTo | Idle


# --------------------------------------------------------------------------- the reported target

NAN = float("nan")
_NAN3: Vec3 = (NAN, NAN, NAN)


@dataclass(frozen=True, slots=True)
class PositionTarget:
    """The setpoint of the tick as a position target (POSITION_TARGET_LOCAL_NED on the wire).

    NED about the origin [m, m/s], yaw [rad] and yaw rate [rad/s]; NaN marks a part the setpoint
    does not set (the wire's type_mask ignore bits), as PX4 marks its trajectory setpoint."""

    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    yaw_rad: float
    yaw_rate_rad_s: float


def _hover_at(sp: HoverAt, yaw_rad: float) -> PositionTarget:
    return PositionTarget(sp.pos_ned_m, _NAN3, sp.yaw_rad, NAN)


def _fly_velocity(sp: FlyVelocity, yaw_rad: float) -> PositionTarget:
    return PositionTarget(_NAN3, sp.vel_ned_m_s, NAN, sp.yaw_rate_rad_s)


def _fly_attitude(sp: FlyAttitude, yaw_rad: float) -> PositionTarget:
    return PositionTarget(_NAN3, (NAN, NAN, -sp.climb_rate_m_s), NAN, sp.yaw_rate_rad_s)


def _attitude_to(sp: AttitudeTo, yaw_rad: float) -> PositionTarget:
    return PositionTarget((NAN, NAN, -sp.altitude_m), _NAN3, sp.yaw_rad, NAN)


def _drive(sp: Drive, yaw_rad: float) -> PositionTarget:
    """Forward speed along the heading -> NED horizontal velocity (docs/model.md 7.3)."""
    v = sp.speed_m_s
    vel = (v * math.cos(yaw_rad), v * math.sin(yaw_rad), NAN)
    return PositionTarget(_NAN3, vel, NAN, sp.yaw_rate_rad_s)


def _drive_to(sp: DriveTo, yaw_rad: float) -> PositionTarget:
    """A ground point: north and east; the height is the ground's (not set)."""
    return PositionTarget((sp.north_m, sp.east_m, NAN), _NAN3, NAN, NAN)


_TARGET_OF: dict[type, Callable[[Any, float], PositionTarget]] = {
    HoverAt: _hover_at,
    FlyVelocity: _fly_velocity,
    FlyAttitude: _fly_attitude,
    AttitudeTo: _attitude_to,
    Drive: _drive,
    DriveTo: _drive_to,
}
"""Setpoint type -> its position target; Idle (and anything else) has none."""


def position_target(sp: Setpoint, yaw_rad: float) -> PositionTarget | None:
    """The position target of a mode's setpoint, ``yaw_rad`` the heading estimate (for Drive's
    forward speed); None for Idle."""
    build = _TARGET_OF.get(sp.__class__)
    return None if build is None else build(sp, yaw_rad)
