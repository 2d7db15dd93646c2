"""Attitude geometry for the firmware: ZYX Euler angles, their kinematics, quaternions, wrap.

Role: the small, pure helpers the control laws and the telemetry share (MODEL.md 1.2-1.3).
Angles in radians, eta = (roll, pitch, yaw) in ZYX order, R = Rz(yaw) Ry(pitch) Rx(roll) maps
FRD body components to NED earth components; quaternions are w-x-y-z with the same meaning.

Kinematics (MODEL.md 1.3):
    eta_dot = W(eta) omega, W = [[1, sphi tth, cphi tth], [0, cphi, -sphi], [0, sphi/cth, cphi/cth]]
    omega = E(eta) eta_dot, E = W^-1 = [[1, 0, -sth], [0, cphi, sphi cth], [0, -sphi, cphi cth]]
    E_dot eta_dot = [-cth thd psd,
                     -sphi phd thd + cphi cth phd psd - sphi sth thd psd,
                     -cphi phd thd - sphi cth phd psd - cphi sth thd psd]

Everything is plain floats and tuples (no numpy) because the attitude law calls into the same
formulas at 500 Hz. W has 1/cos(pitch): the tilt limit keeps |pitch| <= 30 deg in flight, and
``MIN_COS_PITCH`` keeps the functions finite at the singularity instead of dividing by zero.
"""

from __future__ import annotations

import math

from hgar_fc.interfaces import Quat, Vec3

Mat3 = tuple[Vec3, Vec3, Vec3]

TWO_PI = 2.0 * math.pi

MIN_COS_PITCH = 1e-6
"""|cos(pitch)| floor used by W: the ZYX singularity at pitch = +-90 deg gives large but finite
rates rather than a ZeroDivisionError (flight never gets there: the tilt limit is 30 deg)."""


def wrap_pi(angle_rad: float) -> float:
    """``angle_rad`` wrapped to (-pi, pi]. A non-finite angle gives NaN (never raises)."""
    if not math.isfinite(angle_rad):
        return math.nan
    wrapped = math.remainder(angle_rad, TWO_PI)  # in [-pi, pi]
    if wrapped <= -math.pi:
        wrapped += TWO_PI
    return wrapped


def _safe_cos_pitch(pitch_rad: float) -> float:
    c = math.cos(pitch_rad)
    if abs(c) < MIN_COS_PITCH:
        return MIN_COS_PITCH if c >= 0.0 else -MIN_COS_PITCH
    return c


def w_matrix(eta_rad: Vec3) -> Mat3:
    """W(eta): body rates to Euler-angle rates, eta_dot = W omega."""
    roll, pitch, _ = eta_rad
    sr, cr = math.sin(roll), math.cos(roll)
    cp = _safe_cos_pitch(pitch)
    tp = math.sin(pitch) / cp
    return ((1.0, sr * tp, cr * tp), (0.0, cr, -sr), (0.0, sr / cp, cr / cp))


def e_matrix(eta_rad: Vec3) -> Mat3:
    """E(eta) = W^-1: Euler-angle rates to body rates, omega = E eta_dot."""
    roll, pitch, _ = eta_rad
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    return ((1.0, 0.0, -sp), (0.0, cr, sr * cp), (0.0, -sr, cr * cp))


def euler_rates(eta_rad: Vec3, omega_frd_rad_s: Vec3) -> Vec3:
    """eta_dot = W(eta) omega [rad/s]."""
    roll, pitch, _ = eta_rad
    p, q, r = omega_frd_rad_s
    sr, cr = math.sin(roll), math.cos(roll)
    cp = _safe_cos_pitch(pitch)
    qr = sr * q + cr * r
    return (p + math.sin(pitch) / cp * qr, cr * q - sr * r, qr / cp)


def body_rates(eta_rad: Vec3, eta_dot_rad_s: Vec3) -> Vec3:
    """omega = E(eta) eta_dot [rad/s]."""
    roll, pitch, _ = eta_rad
    phd, thd, psd = eta_dot_rad_s
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    return (phd - sp * psd, cr * thd + sr * cp * psd, -sr * thd + cr * cp * psd)


def e_dot_eta_dot(eta_rad: Vec3, eta_dot_rad_s: Vec3) -> Vec3:
    """E_dot(eta, eta_dot) eta_dot [rad/s^2]: the part of omega_dot due to the changing E."""
    roll, pitch, _ = eta_rad
    phd, thd, psd = eta_dot_rad_s
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    return (
        -cp * thd * psd,
        -sr * phd * thd + cr * cp * phd * psd - sr * sp * thd * psd,
        -cr * phd * thd - sr * cp * phd * psd - cr * sp * thd * psd,
    )


def rotation_body_to_ned(eta_rad: Vec3) -> Mat3:
    """R = Rz(yaw) Ry(pitch) Rx(roll): FRD body components to NED (MODEL.md 1.2)."""
    roll, pitch, yaw = eta_rad
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    sy, cy = math.sin(yaw), math.cos(yaw)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def euler_to_quat(eta_rad: Vec3) -> Quat:
    """Unit quaternion (w, x, y, z) of the ZYX Euler angles."""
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
    clamped to [-1, 1] so rounding cannot push asin out of its domain.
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
