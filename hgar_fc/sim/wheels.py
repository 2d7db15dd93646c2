"""Ground mode: differential-drive unicycle with the CG ahead of the axle (docs/model.md 7.1-7.2).

Role: the plant's dynamics while LANDED. States (x, y, psi, v, r) of the axle midpoint P (the GC)
plus the two wheel angles, integrated with RK4 over the step:

    x' = v cos(psi),  y' = v sin(psi),  psi' = r
    v' = d r^2 + (F - c_v v) / m
    r' = (M_z - c_r r - m d v r) / (I_zz + m d^2)
    F = (tau_R + tau_L) / r_w,  M_z = (b/2)(tau_L - tau_R) / r_w,  w_R,L = (v -+ r b/2) / r_w

d = x_c(m_l) is the CG offset ahead of P. The wheel torques are clipped to the motor limit
(0.6 N*m); a wheel at its speed limit (20 rad/s) gets no further torque in that direction, and the
wheel speeds are held within the limit after the step (the motors cannot spin faster). The brake
holds v = r = 0. Rotor forces along the body x axis and rotor yaw moments about P also act (a
folded rotor's horizontal thrust); lateral forces are taken by the wheels (no slip).

The plant keeps the CG position: p = P + Rz(psi) [x_c, y_c], z = 0 (continuous with flight), and
the CG velocity p' = v_P + r e_z x Rz(psi) [x_c, y_c].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hgar_fc.airframe import GroundParams, MassProperties

Ground = tuple[float, float, float, float, float, float, float]
"""(x_P, y_P, psi, v, r, wheel_angle_left, wheel_angle_right) [m, m, rad, m/s, rad/s, rad, rad]."""


@dataclass(frozen=True)
class GroundModel:
    """Constants of the ground dynamics for one payload."""

    mass_kg: float
    cg_ahead_m: float
    """d = x_c(m_l)."""
    cg_right_m: float
    """y_c(m_l), used only to place the CG (the dynamics ignore it, docs/model.md 7.1)."""
    yaw_inertia_kg_m2: float
    """I_zz(m_l) + m d^2 about P."""
    wheel_radius_m: float
    track_width_m: float
    wheel_torque_max_n_m: float
    wheel_speed_max_rad_s: float
    damping_v_n_s_m: float
    damping_r_n_m_s: float
    wheel_drive_efficiency: float

    @classmethod
    def build(cls, ground: GroundParams, mp: MassProperties, efficiency: float) -> GroundModel:
        d = mp.cg_frd_m[0]
        return cls(
            mass_kg=mp.mass_kg,
            cg_ahead_m=d,
            cg_right_m=mp.cg_frd_m[1],
            yaw_inertia_kg_m2=mp.inertia_frd_kg_m2[2][2] + mp.mass_kg * d * d,
            wheel_radius_m=ground.wheel_radius_m,
            track_width_m=ground.track_width_m,
            wheel_torque_max_n_m=ground.wheel_torque_max_n_m,
            wheel_speed_max_rad_s=ground.wheel_speed_max_rad_s,
            damping_v_n_s_m=ground.damping_v_n_s_m,
            damping_r_n_m_s=ground.damping_r_n_m_s,
            wheel_drive_efficiency=efficiency,
        )

    # ------------------------------------------------------------------ kinematics

    def wheel_speeds(self, v: float, r: float) -> tuple[float, float]:
        """(left, right) wheel speeds [rad/s] for forward speed v and yaw rate r."""
        half = 0.5 * r * self.track_width_m
        return ((v + half) / self.wheel_radius_m, (v - half) / self.wheel_radius_m)

    def cg_from_axle(self, x: float, y: float, psi: float) -> tuple[float, float]:
        """CG position in NED (x, y) from the axle midpoint P and heading."""
        c, s = math.cos(psi), math.sin(psi)
        xc, yc = self.cg_ahead_m, self.cg_right_m
        return (x + c * xc - s * yc, y + s * xc + c * yc)

    def axle_from_cg(self, x: float, y: float, psi: float) -> tuple[float, float]:
        """Axle midpoint P in NED (x, y) from the CG position and heading."""
        c, s = math.cos(psi), math.sin(psi)
        xc, yc = self.cg_ahead_m, self.cg_right_m
        return (x - c * xc + s * yc, y - s * xc - c * yc)

    def cg_velocity(self, v: float, r: float, psi: float) -> tuple[float, float]:
        """CG velocity in NED (x, y) [m/s]: v_P + r e_z x Rz(psi) [x_c, y_c]."""
        c, s = math.cos(psi), math.sin(psi)
        xc, yc = self.cg_ahead_m, self.cg_right_m
        return (v * c - r * (s * xc + c * yc), v * s + r * (c * xc - s * yc))

    # ------------------------------------------------------------------ dynamics

    def applied_torques(
        self, torque_cmd_n_m: tuple[float, float], v: float, r: float
    ) -> tuple[float, float]:
        """Wheel torques (left, right) after the motor torque and speed limits; NaN reads 0."""
        tau_max, w_max = self.wheel_torque_max_n_m, self.wheel_speed_max_rad_s
        out = []
        for tau, w in zip(torque_cmd_n_m, self.wheel_speeds(v, r), strict=True):
            if not math.isfinite(tau):
                tau = 0.0
            tau = tau_max if tau > tau_max else -tau_max if tau < -tau_max else tau
            if (w >= w_max and tau > 0.0) or (w <= -w_max and tau < 0.0):
                tau = 0.0
            out.append(tau)
        return (out[0], out[1])

    def accelerations(
        self, v: float, r: float, force_n: float, moment_n_m: float
    ) -> tuple[float, float]:
        """(v', r') of docs/model.md 7.2 for total forward force F and yaw moment M_z about P."""
        m, d = self.mass_kg, self.cg_ahead_m
        dv = d * r * r + (force_n - self.damping_v_n_s_m * v) / m
        dr = (moment_n_m - self.damping_r_n_m_s * r - m * d * v * r) / self.yaw_inertia_kg_m2
        return (dv, dr)

    def drive_force_moment(self, tau_left: float, tau_right: float) -> tuple[float, float]:
        """F = (tau_R + tau_L)/r_w and M_z = (b/2)(tau_L - tau_R)/r_w."""
        rw = self.wheel_radius_m
        return ((tau_left + tau_right) / rw, 0.5 * self.track_width_m * (tau_left - tau_right) / rw)

    def step(self, g: Ground, force_n: float, moment_n_m: float, dt_s: float) -> Ground:
        """RK4 over ``dt_s`` with constant total force and moment; wheel speeds then limited."""
        x, y, psi, v, r, al, ar = g
        rw, half_b = self.wheel_radius_m, 0.5 * self.track_width_m
        acc = self.accelerations
        cos, sin = math.cos, math.sin

        def f(psi_: float, v_: float, r_: float) -> tuple[float, ...]:
            dv, dr = acc(v_, r_, force_n, moment_n_m)
            return (v_ * cos(psi_), v_ * sin(psi_), r_, dv, dr)

        h2 = 0.5 * dt_s
        k1 = f(psi, v, r)
        k2 = f(psi + h2 * k1[2], v + h2 * k1[3], r + h2 * k1[4])
        k3 = f(psi + h2 * k2[2], v + h2 * k2[3], r + h2 * k2[4])
        k4 = f(psi + dt_s * k3[2], v + dt_s * k3[3], r + dt_s * k3[4])
        h6 = dt_s / 6.0
        nx, ny, npsi, nv, nr = (
            s0 + h6 * (a + 2.0 * (b + c) + e)
            for s0, a, b, c, e in zip((x, y, psi, v, r), k1, k2, k3, k4, strict=True)
        )
        # the wheel angles integrate the (linear) wheel speeds with the same weights
        vs = h6 * (v + 2.0 * ((v + h2 * k1[3]) + (v + h2 * k2[3])) + (v + dt_s * k3[3]))
        rs = h6 * (r + 2.0 * ((r + h2 * k1[4]) + (r + h2 * k2[4])) + (r + dt_s * k3[4]))
        al += (vs + half_b * rs) / rw
        ar += (vs - half_b * rs) / rw
        nv, nr = self._limit_wheel_speeds(nv, nr)
        if npsi > math.pi:
            npsi -= 2.0 * math.pi
        elif npsi <= -math.pi:
            npsi += 2.0 * math.pi
        return (nx, ny, npsi, nv, nr, al, ar)

    def _limit_wheel_speeds(self, v: float, r: float) -> tuple[float, float]:
        w_max = self.wheel_speed_max_rad_s
        wl, wr = self.wheel_speeds(v, r)
        if -w_max <= wl <= w_max and -w_max <= wr <= w_max:
            return (v, r)
        wl = max(-w_max, min(w_max, wl))
        wr = max(-w_max, min(w_max, wr))
        rw = self.wheel_radius_m
        return (0.5 * rw * (wl + wr), rw * (wl - wr) / self.track_width_m)

    def wheel_power_w(self, tau_left: float, tau_right: float, v: float, r: float) -> float:
        """Electrical power of the wheel motors: sum |tau w| / efficiency [W]."""
        wl, wr = self.wheel_speeds(v, r)
        return (abs(tau_left * wl) + abs(tau_right * wr)) / self.wheel_drive_efficiency
