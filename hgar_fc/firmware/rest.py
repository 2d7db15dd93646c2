"""At-rest filter: the wheel-odometry speed and yaw rate the transformation's precondition reads.

Role: low-pass the odometry speed v and yaw rate r of each tick before they are compared with
``HGAR_STILL_V`` / ``HGAR_STILL_R`` (docs/model.md 6.4). One odometry sample carries the encoder
noise: with ``SIM_ODO_NOISE`` 0.05 rad/s per wheel, r = r_w (w_L - w_R) / b has
sigma = r_w sqrt(2) 0.05 / b = 0.012 rad/s, so one parked tick in eleven read as "turning" at
0.02 rad/s and a transformation on the default (noisy) vehicle was refused at random.

Equation: the first-order low-pass x_k = x_(k-1) + a (u_k - x_(k-1)), a = dt / (tau + dt),
tau = ``REST_TAU_S``. For white noise it divides sigma by sqrt((2 - a) / a) = 4.6 at the 500 Hz
tick (0.012 -> 0.0026 rad/s, the threshold 7.7 sigma away), and a stop from u0 reads as at rest
after about (tau + dt) ln(u0 / threshold) (67 ms from 0.5 rad/s), less than a client's round trip.
A sample that is not finite carries no information and leaves both outputs where they are.
Units: m/s and rad/s (yaw rate > 0 turns right).
"""

from __future__ import annotations

REST_TAU_S = 0.02
"""Time constant of the at-rest low-pass [s]."""


class RestFilter:
    """Low-passed odometry speed [m/s] and yaw rate [rad/s]; ``update`` once per firmware tick."""

    __slots__ = ("ground_speed_m_s", "yaw_rate_rad_s")

    def __init__(self) -> None:
        self.ground_speed_m_s = 0.0
        self.yaw_rate_rad_s = 0.0

    def update(self, ground_speed_m_s: float, yaw_rate_rad_s: float, dt_s: float) -> None:
        """Move both outputs toward this tick's odometry by a = dt / (tau + dt)."""
        if (ground_speed_m_s - ground_speed_m_s) or (yaw_rate_rad_s - yaw_rate_rad_s):
            return  # x - x is 0.0 for every finite x and NaN (truthy) for NaN and +-inf
        a = dt_s / (REST_TAU_S + dt_s)
        v = self.ground_speed_m_s
        r = self.yaw_rate_rad_s
        self.ground_speed_m_s = v + a * (ground_speed_m_s - v)
        self.yaw_rate_rad_s = r + a * (yaw_rate_rad_s - r)
