"""Setpoints: what a mode asks of the controllers for one update.

Role: the only output of ``Mode.run``. A mode never touches the mixer, the sequencer or MAVLink; it
returns one of these and the firmware routes it through a table to the right controller (flight
position/velocity/attitude, ground speed/waypoint, or idle). Units SI, NED, radians.
"""

from __future__ import annotations

from dataclasses import dataclass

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
