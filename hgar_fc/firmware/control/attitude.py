"""Attitude law: exact feedback linearisation of the rigid body (docs/model.md 5.4).

    eta_dot = W(eta) omega
    U_i     = eta_d,i'' + Kp_i (eta_d,i - eta_i) + Kd_i (eta_d,i' - eta_i'),  yaw error in (-pi, pi]
    w_des'  = E(eta) U + E_dot(eta, eta_dot) eta_dot
    tau     = I w_des' + omega x (I omega) + omega x (h_r e_z) + K_fa omega

Plugged into the plant's Euler equation (docs/model.md 4.2, I w' = tau - w x I w - w x h_r e_z -
K_fa w)
this gives w' = w_des', hence eta'' = U exactly: each axis has the error dynamics
e'' + Kd e' + Kp e = 0. tau = (tau_x, tau_y, tau_z) [N*m] about the CG in FRD; eta in radians,
omega in rad/s (FRD), I in kg*m^2 (3x3 nested tuple, full symmetric tensor), h_r = I_r sum(s_i
omega_i) [N*m*s] from the previous rotor command, K_fa in N*m*s/rad.

W (docs/model.md 1.3: [[1, sphi tth, cphi tth], [0, cphi, -sphi], [0, sphi/cth, cphi/cth]]), E =
W^-1
and E_dot are written out inline so the six sines and cosines are computed once per update (this
runs at 500 Hz). W has 1/cos(pitch): ``MIN_COS_PITCH`` keeps it finite at the singularity (flight
never gets there, the tilt limit is 30 deg).
"""

from __future__ import annotations

import math

from hgar_fc.frames import wrap_pi

_PI = math.pi

MIN_COS_PITCH = 1e-6
"""|cos(pitch)| floor of W: large but finite rates at pitch = +-90 deg, not a ZeroDivisionError."""


def attitude_torque(
    eta_d: tuple[float, float, float],
    eta_d_dot: tuple[float, float, float],
    eta_d_ddot: tuple[float, float, float],
    eta: tuple[float, float, float],
    omega_frd: tuple[float, float, float],
    inertia: tuple[tuple[float, float, float], ...],
    h_r: float,
    k_fa: tuple[float, float, float],
    kp: tuple[float, float, float],
    kd: tuple[float, float, float],
) -> tuple[float, float, float]:
    """Body torque (tau_x, tau_y, tau_z) [N*m] that makes eta'' equal the PD-shaped U."""
    roll, pitch, yaw = eta
    p, q, r = omega_frd
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    cp_w = cp if abs(cp) >= MIN_COS_PITCH else math.copysign(MIN_COS_PITCH, cp)

    # eta_dot = W omega
    qr = sr * q + cr * r
    phd = p + sp / cp_w * qr
    thd = cr * q - sr * r
    psd = qr / cp_w

    # U, with the yaw error wrapped to (-pi, pi]
    e_yaw = eta_d[2] - yaw
    if e_yaw > _PI or e_yaw <= -_PI:  # the common in-range case costs no call
        e_yaw = wrap_pi(e_yaw) if math.isfinite(e_yaw) else 0.0
    kp_r, kp_p, kp_y = kp
    kd_r, kd_p, kd_y = kd
    u_r = eta_d_ddot[0] + kp_r * (eta_d[0] - roll) + kd_r * (eta_d_dot[0] - phd)
    u_p = eta_d_ddot[1] + kp_p * (eta_d[1] - pitch) + kd_p * (eta_d_dot[1] - thd)
    u_y = eta_d_ddot[2] + kp_y * e_yaw + kd_y * (eta_d_dot[2] - psd)

    # w_des' = E U + E_dot eta_dot
    srcp = sr * cp
    crcp = cr * cp
    wd_x = u_r - sp * u_y - cp * thd * psd
    wd_y = cr * u_p + srcp * u_y - sr * phd * thd + crcp * phd * psd - sr * sp * thd * psd
    wd_z = -sr * u_p + crcp * u_y - cr * phd * thd - srcp * phd * psd - cr * sp * thd * psd

    # tau = I w_des' + w x (I w) + w x (h_r e_z) + K_fa w
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = inertia
    lx = i00 * p + i01 * q + i02 * r
    ly = i10 * p + i11 * q + i12 * r
    lz = i20 * p + i21 * q + i22 * r
    k_x, k_y, k_z = k_fa
    return (
        i00 * wd_x + i01 * wd_y + i02 * wd_z + (q * lz - r * ly) + q * h_r + k_x * p,
        i10 * wd_x + i11 * wd_y + i12 * wd_z + (r * lx - p * lz) - p * h_r + k_y * q,
        i20 * wd_x + i21 * wd_y + i22 * wd_z + (p * ly - q * lx) + k_z * r,
    )
