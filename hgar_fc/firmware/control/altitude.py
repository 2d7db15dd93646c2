"""Altitude law: collective thrust from the altitude error (docs/model.md 5.2, eq. 36-37 for h =
-z).

    U_h = h_d'' + K_zp (h_d - h) + K_zd (h_d' - h')
    T   = (m U_h + m g + K_fz h') / (cos(phi) cos(theta)),   cos(phi) cos(theta) clamped >= 0.5

Units: metres, m/s, radians, kilograms, newtons. phi and theta are the *measured* roll and pitch,
so the vertical component of the tilted thrust is what the altitude loop asks for; the clamp
(60 deg of combined tilt) stops the division from demanding huge thrust when far from level.
"""

from __future__ import annotations

import math

MIN_TILT_COSINE = 0.5
"""Lower bound of cos(phi) cos(theta) in the thrust division (docs/model.md 5.2)."""


def altitude_thrust(
    h_d: float,
    h_d_dot: float,
    h_d_ddot: float,
    h_m: float,
    h_rate_m_s: float,
    roll_rad: float,
    pitch_rad: float,
    mass_kg: float,
    kp: float,
    kd: float,
    k_fz: float,
    g: float,
) -> tuple[float, float]:
    """(thrust_n, u_h): the collective thrust [N] and the commanded vertical acceleration U_h
    [m/s^2], which the position loop reuses for G_z (docs/model.md 5.3)."""
    u_h = h_d_ddot + kp * (h_d - h_m) + kd * (h_d_dot - h_rate_m_s)
    c = math.cos(roll_rad) * math.cos(pitch_rad)
    if c < MIN_TILT_COSINE:
        c = MIN_TILT_COSINE
    return (mass_kg * (u_h + g) + k_fz * h_rate_m_s) / c, u_h
