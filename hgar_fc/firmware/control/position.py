"""Horizontal position loop: PD outer loop, nonholonomic tilt mapping, tilt reference filter.

docs/model.md 5.3 (eq. 44-45 corrected, written in NED with altitude h = -z):
    a_n = n_d'' + K_p (n_d - n) + K_d (n_d' - v_n),   a_e likewise
    G   = [-(m a_n + K_fx v_n), -(m a_e + K_fy v_e), m U_h + K_fz h' + m g],   G_z >= 0.1 m g
    theta_d = atan2(G_n cos(psi) + G_e sin(psi), G_z)
    phi_d   = asin((G_n sin(psi) - G_e cos(psi)) / |G|)
G = T R e_z is the reversed thrust force, so G_n cos psi + G_e sin psi = T sin(theta) cos(phi),
G_n sin psi - G_e cos psi = T sin(phi) and G_z = T cos(theta) cos(phi): the mapping is exact.
Flying north needs theta < 0 (nose down), east needs phi > 0 (right side down). Both angles are
clamped to +-tilt_limit and then smoothed by ``TiltFilter`` (critically damped, omega_f = 15 rad/s),
whose state is the (angle, rate, acceleration) feedforward of the attitude loop.

Units: metres, m/s, m/s^2, radians, kilograms, N*s/m.
"""

from __future__ import annotations

import math

MIN_LIFT_FRACTION = 0.1
"""G_z >= 0.1 m g: the mapping never asks for a thrust pointing down (docs/model.md 5.3)."""


def horizontal_accel(
    n_ref: tuple[float, float, float],
    e_ref: tuple[float, float, float],
    pos_n: float,
    pos_e: float,
    vel_n: float,
    vel_e: float,
    kp: float,
    kd: float,
) -> tuple[float, float]:
    """(a_n, a_e) [m/s^2]: reference feedforward plus PD on the position and velocity errors.

    ``n_ref``/``e_ref`` are (q, q_dot, q_ddot) of the north and east references."""
    n, n_d, n_dd = n_ref
    e, e_d, e_dd = e_ref
    return (
        n_dd + kp * (n - pos_n) + kd * (n_d - vel_n),
        e_dd + kp * (e - pos_e) + kd * (e_d - vel_e),
    )


def tilt_from_accel(
    a_n: float,
    a_e: float,
    u_h: float,
    vel_n: float,
    vel_e: float,
    h_rate: float,
    yaw_rad: float,
    mass_kg: float,
    k_fx: float,
    k_fy: float,
    k_fz: float,
    g: float,
    tilt_limit_rad: float,
) -> tuple[float, float]:
    """(roll_d, pitch_d) [rad] that point the thrust along G, each clamped to +-tilt_limit."""
    gx = -(mass_kg * a_n + k_fx * vel_n)
    gy = -(mass_kg * a_e + k_fy * vel_e)
    gz = mass_kg * (u_h + g) + k_fz * h_rate
    gz_min = MIN_LIFT_FRACTION * mass_kg * g
    if not gz >= gz_min:  # also replaces a NaN
        gz = gz_min
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    norm = math.sqrt(gx * gx + gy * gy + gz * gz)
    pitch = math.atan2(gx * cy + gy * sy, gz)
    s = (gx * sy - gy * cy) / norm
    roll = math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
    lim = tilt_limit_rad
    if roll > lim:
        roll = lim
    elif roll < -lim:
        roll = -lim
    if pitch > lim:
        pitch = lim
    elif pitch < -lim:
        pitch = -lim
    return roll, pitch


class TiltFilter:
    """Critically damped second-order reference filter, one per tilt axis (docs/model.md 5.3).

        q'' = omega_f^2 (target - q) - 2 omega_f q'

    ``update`` advances it by the exact solution for a target held constant over ``dt_s``
    (x = q - target: x(t) = (x0 + (v0 + omega x0) t) e^(-omega t)), so the step response is the
    closed form 1 - (1 + omega t) e^(-omega t) at every sample, with no overshoot and no
    dependence on the loop rate.
    """

    __slots__ = ("_decay", "_dt_s", "_omega", "q", "q_dot")

    def __init__(self, omega_f_rad_s: float = 15.0) -> None:
        self._omega = omega_f_rad_s
        self._dt_s = -1.0
        self._decay = 1.0
        self.q = 0.0
        self.q_dot = 0.0

    @property
    def omega_f_rad_s(self) -> float:
        return self._omega

    def set_bandwidth(self, omega_f_rad_s: float) -> None:
        """Change omega_f (a parameter change); the state is kept."""
        if omega_f_rad_s > 0.0 and math.isfinite(omega_f_rad_s):
            self._omega = omega_f_rad_s
            self._dt_s = -1.0

    def reset(self, value: float, rate: float = 0.0) -> None:
        """Put the filter at ``value`` (e.g. the measured angle) moving at ``rate``."""
        self.q = value
        self.q_dot = rate

    def update(self, target: float, dt_s: float) -> tuple[float, float, float]:
        """Advance by ``dt_s`` towards ``target``; returns (q, q_dot, q_ddot)."""
        w = self._omega
        if dt_s != self._dt_s:
            self._dt_s = dt_s
            self._decay = math.exp(-w * dt_s) if dt_s > 0.0 else 1.0
        if target != target:  # NaN target: hold the current reference
            target = self.q
        if dt_s > 0.0:
            x0 = self.q - target
            c = self.q_dot + w * x0
            decay = self._decay
            x = (x0 + c * dt_s) * decay
            self.q_dot = (self.q_dot - w * c * dt_s) * decay
            self.q = target + x
        x = self.q - target
        return self.q, self.q_dot, -w * (w * x + 2.0 * self.q_dot)
