"""Angles and attitude frames: the one copy of every angle convention the project uses.

Role: a leaf (it imports nothing of the project) shared by the plant, the firmware and the MAVLink
edge, so that a heading wraps the same way everywhere (docs/architecture.md, "One copy of each
rule"). Conventions (docs/model.md 1.2): radians; eta = (roll, pitch, yaw) in ZYX order with
R = Rz(yaw) Ry(pitch) Rx(roll) mapping FRD body components to NED earth components; quaternions
w-x-y-z with the same meaning; a heading is wrapped to (-pi, pi], or to [0, 2 pi) where a wire
field is unsigned.

Plain floats and tuples (no numpy): the plant converts the attitude for every sensor sample and the
firmware wraps yaw references at 500 Hz.
"""

from __future__ import annotations

import math

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """``angle_rad`` wrapped to (-pi, pi]. A non-finite angle gives NaN (never raises)."""
    if not math.isfinite(angle_rad):
        return math.nan
    wrapped = math.remainder(angle_rad, TWO_PI)  # in [-pi, pi]
    if wrapped <= -math.pi:
        wrapped += TWO_PI
    return wrapped


def wrap_2pi(angle_rad: float) -> float:
    """``angle_rad`` wrapped to [0, 2 pi). A non-finite angle gives NaN (never raises)."""
    if not math.isfinite(angle_rad):
        return math.nan
    wrapped = angle_rad % TWO_PI
    # a tiny negative angle rounds to exactly 2 pi in floating point
    return 0.0 if wrapped >= TWO_PI else wrapped


def euler_to_quat(eta_rad: Vec3) -> Quat:
    """Unit quaternion (w, x, y, z) of the ZYX Euler angles (roll, pitch, yaw)."""
    roll, pitch, yaw = eta_rad
    sr, cr = math.sin(0.5 * roll), math.cos(0.5 * roll)
    sp, cp = math.sin(0.5 * pitch), math.cos(0.5 * pitch)
    sy, cy = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def quat_to_euler(q_wxyz: Quat) -> Vec3:
    """ZYX Euler angles (roll, pitch, yaw in (-pi, pi]) of a quaternion (w, x, y, z).

    The quaternion need not be unit length: the formulas use its squared norm, so a slowly
    drifting integrator state still gives the right angles. At the pitch singularity the sine is
    clamped to [-1, 1] so rounding cannot push asin out of its domain; a zero quaternion gives NaN.
    """
    w, x, y, z = q_wxyz
    ww, xx, yy, zz = w * w, x * x, y * y, z * z
    norm_sq = ww + xx + yy + zz
    if not norm_sq > 0.0:
        return (math.nan, math.nan, math.nan)
    roll = math.atan2(2.0 * (w * x + y * z), ww - xx - yy + zz)
    sin_pitch = 2.0 * (w * y - x * z) / norm_sq
    pitch = math.asin(1.0 if sin_pitch > 1.0 else (-1.0 if sin_pitch < -1.0 else sin_pitch))
    yaw = math.atan2(2.0 * (w * z + x * y), ww + xx - yy - zz)
    if yaw <= -math.pi:
        yaw = math.pi
    return (roll, pitch, yaw)


def level_quat(yaw_rad: float) -> Quat:
    """Level attitude with heading ``yaw_rad``: the quaternion of Rz(yaw)."""
    return (math.cos(0.5 * yaw_rad), 0.0, 0.0, math.sin(0.5 * yaw_rad))


def yaw_of_level_quat(q_wxyz: Quat) -> float:
    """Heading of a level quaternion (w, 0, 0, z), in (-pi, pi]."""
    return wrap_pi(2.0 * math.atan2(q_wxyz[3], q_wxyz[0]))
