"""The vehicle state the firmware acts on, derived from one SensorFrame.

Role: the firmware's state estimate. It uses the ideal attitude/position source of docs/model.md 4.7
(the paper's full-state feedback, like ArduPilot's SITL external AHRS) and derives the ground-mode
speed and yaw rate from wheel odometry (docs/model.md 7.3). Units: SI, NED/FRD.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from hgar_fc.interfaces import SensorFrame, Vec3


class Estimate(NamedTuple):
    """Best knowledge of the vehicle state at ``t_s``.

    A NamedTuple rather than a frozen dataclass: it is built in every 500 Hz update, and a frozen
    dataclass's ``__init__`` costs ~3 us there against ~0.4 us for a tuple (same immutability).
    """

    t_s: float
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    euler_rad: Vec3
    quat_wxyz: tuple[float, float, float, float]
    omega_frd_rad_s: Vec3
    ground_speed_m_s: float
    """Forward speed of the axle midpoint from wheel odometry (ground mode) [m/s]."""
    ground_yaw_rate_rad_s: float
    """Yaw rate from wheel odometry, > 0 turns right [rad/s]."""
    on_ground: bool
    valid: bool
    wind_ned_m_s: Vec3 = (0.0, 0.0, 0.0)
    """Estimated air velocity (the estimator's drag-based wind, docs/estimator.md 4.3); the
    position loop's drag compensation acts on v - wind. Zero on the ground-truth source."""

    @property
    def altitude_m(self) -> float:
        return -self.pos_ned_m[2]

    @property
    def yaw_rad(self) -> float:
        return self.euler_rad[2]

    @property
    def tilt_rad(self) -> float:
        roll, pitch, _ = self.euler_rad
        c = math.cos(roll) * math.cos(pitch)
        return math.acos(max(-1.0, min(1.0, c)))

    @property
    def speed_m_s(self) -> float:
        vn, ve, vd = self.vel_ned_m_s
        return math.sqrt(vn * vn + ve * ve + vd * vd)


_ZERO3 = (0.0, 0.0, 0.0)
_new_estimate = tuple.__new__


def estimate_from(sensors: SensorFrame, wheel_radius_m: float, track_m: float) -> Estimate:
    """Build the estimate from the ideal source and the wheel odometry.

    Odometry inverts omega_R,L = (v -/+ r b/2)/r_w: v = r_w (w_R + w_L)/2, r = r_w (w_L - w_R)/b.
    Without the ideal source the estimate is marked invalid (the firmware then refuses to arm).
    """
    w_left, w_right = sensors.wheels.omega_rad_s
    v = wheel_radius_m * 0.5 * (w_left + w_right)
    r = wheel_radius_m * (w_left - w_right) / track_m
    ideal = sensors.ideal
    if ideal is None:
        return Estimate(
            sensors.t_us * 1e-6,
            _ZERO3,
            _ZERO3,
            _ZERO3,
            (1.0, 0.0, 0.0, 0.0),
            sensors.imu.gyro_frd_rad_s,
            v,
            r,
            sensors.ground_contact,
            False,
        )
    # tuple.__new__ with the fields in Estimate's order: this runs in every 500 Hz update, where
    # the generated __new__ called with keywords costs ~2 us more (docs/performance.md 6).
    return _new_estimate(
        Estimate,
        (
            sensors.t_us * 1e-6,
            ideal.pos_ned_m,
            ideal.vel_ned_m_s,
            ideal.euler_rad,
            ideal.quat_wxyz,
            ideal.omega_frd_rad_s,
            v,
            r,
            sensors.ground_contact,
            True,
            _ZERO3,  # wind: none on the ground-truth source
        ),
    )
