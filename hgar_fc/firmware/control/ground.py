"""Ground-mode control: wheel odometry, computed-torque speed/yaw-rate loop, waypoint steering.

docs/model.md 7.2-7.3, differential drive with the CG a distance d ahead of the axle midpoint P:
    omega_R,L = (v -/+ r b/2) / r_w                 (r > 0 turns right: the left wheel is faster)
    F_cmd = m (clip(k_v (v_ref - v), +-a_max) - d r^2) + c_v v
    M_cmd = (I_zz + m d^2) k_r (r_ref - r) + c_r r + m d v r
    tau_L = r_w (F_cmd/2 + M_cmd/b),  tau_R = r_w (F_cmd/2 - M_cmd/b),  each clipped to +-tau_max
Waypoint outer loop: rho = distance, alpha = wrap(atan2(de, dn) - psi);
    v_ref = min(v_max, k_rho rho) max(cos alpha, 0),  r_ref = clip(k_alpha alpha, +-r_max),
    reached when rho < waypoint radius.
Units: m, m/s, rad, rad/s, kg, kg*m^2, N*m. Positions are of P in NED (north, east).
"""

from __future__ import annotations

import math

from hgar_fc.airframe import GroundParams
from hgar_fc.frames import wrap_pi


def odometry(
    omega_left: float, omega_right: float, wheel_radius_m: float, track_m: float
) -> tuple[float, float]:
    """(v [m/s], r [rad/s]) of P from the wheel speeds, inverting omega_R,L = (v -/+ r b/2)/r_w."""
    return (
        0.5 * wheel_radius_m * (omega_left + omega_right),
        wheel_radius_m * (omega_left - omega_right) / track_m,
    )


def wheel_speeds(
    v_m_s: float, r_rad_s: float, wheel_radius_m: float, track_m: float
) -> tuple[float, float]:
    """(omega_left, omega_right) [rad/s] for a forward speed and yaw rate of P."""
    half = 0.5 * r_rad_s * track_m
    return (v_m_s + half) / wheel_radius_m, (v_m_s - half) / wheel_radius_m


def _clip(value: float, limit: float) -> float:
    if not value == value:  # NaN demand: nothing
        return 0.0
    return limit if value > limit else (-limit if value < -limit else value)


class GroundController:
    """Computed-torque inner loop of docs/model.md 7.3 (velocity / yaw-rate command mode)."""

    def __init__(self, ground: GroundParams) -> None:
        self.ground = ground

    def torques(
        self,
        v_ref: float,
        r_ref: float,
        v: float,
        r: float,
        mass_kg: float,
        d_m: float,
        izz_kg_m2: float,
    ) -> tuple[float, float]:
        """(tau_left, tau_right) [N*m], positive drives forward, each within +-tau_w,max.

        The references are first limited to the command limits (|v| <= v_max, |r| <= r_max)."""
        gp = self.ground
        v_ref = _clip(v_ref, gp.speed_max_m_s)
        r_ref = _clip(r_ref, gp.yaw_rate_max_rad_s)
        accel = _clip(gp.k_v_1_s * (v_ref - v), gp.accel_max_m_s2)
        force = mass_kg * (accel - d_m * r * r) + gp.damping_v_n_s_m * v
        moment = (
            (izz_kg_m2 + mass_kg * d_m * d_m) * gp.k_r_1_s * (r_ref - r)
            + gp.damping_r_n_m_s * r
            + mass_kg * d_m * v * r
        )
        rw, b, tmax = gp.wheel_radius_m, gp.track_width_m, gp.wheel_torque_max_n_m
        return (
            _clip(rw * (0.5 * force + moment / b), tmax),
            _clip(rw * (0.5 * force - moment / b), tmax),
        )


def waypoint_refs(
    pos_n: float,
    pos_e: float,
    yaw_rad: float,
    target_n: float,
    target_e: float,
    ground: GroundParams,
) -> tuple[float, float, bool]:
    """(v_ref [m/s], r_ref [rad/s], reached) steering P towards the target point."""
    dn, de = target_n - pos_n, target_e - pos_e
    rho = math.hypot(dn, de)
    if not rho >= ground.waypoint_radius_m:  # reached (or a NaN position: stop)
        return 0.0, 0.0, rho == rho
    alpha = wrap_pi(math.atan2(de, dn) - yaw_rad)
    if alpha != alpha:
        return 0.0, 0.0, False
    v_ref = min(ground.speed_max_m_s, ground.waypoint_gain_1_s * rho) * max(math.cos(alpha), 0.0)
    r_ref = _clip(ground.bearing_gain_1_s * alpha, ground.yaw_rate_max_rad_s)
    return v_ref, r_ref, False
