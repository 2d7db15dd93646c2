"""6-DOF rigid-body flight dynamics of the HGAR about its shifted CG, one fixed RK4 step.

Role: integrates docs/model.md 4.1-4.2 in NED (earth) and FRD (body at the CG for the carried
payload):

    m v' = R F_b + m g e_z - K_f (v - w)                 (4.1; F_b = [0, 0, -T] with level arms)
    I w' = tau - w x (I w) - w x H - K_fa w              (4.2; H = I_r sum(s_i w_i) e_z level)
    q'   = q (x) (0, w) / 2                              (unit quaternion, renormalised each step)

(w the wind's air velocity, ``sim/wind.py``; still air is w = 0 exactly) with the full symmetric
inertia tensor about the CG (airframe.mass_properties, docs/model.md 3.2). The
body-frame wrench (F_b, tau, H) comes from ``rotors.rotor_wrench`` and is given at the three RK4
node times (start, middle, end of the step), so rotor lag and moving arms enter at the right time.

Hot path: ``BodyDynamics`` is built once per (payload, drag) and binds every constant into the
closure of its ``rk4`` function, which works on a flat 13-tuple of floats
(px, py, pz, vx, vy, vz, qw, qx, qy, qz, p, q, r) with no arrays and no attribute look-ups.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from hgar_fc.airframe import Airframe, MassProperties

Body = tuple[float, ...]
"""(px, py, pz, vx, vy, vz, qw, qx, qy, qz, p, q, r): NED position and velocity of the CG,
attitude quaternion, FRD body rates."""
Wrench = tuple[float, float, float, float, float, float, float, float, float]
"""(fx, fy, fz, tx, ty, tz, hx, hy, hz): body force [N], torque about the CG [N*m] and rotor
angular momentum [N*m*s], all FRD."""
FlightRk4 = Callable[[Body, Wrench, Wrench, Wrench, float, tuple[float, float, float]], Body]
CALM = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class BodyDynamics:
    """Mass, inertia and drag for one payload, and the RK4 stepper bound to them."""

    mass_props: MassProperties
    mass_kg: float
    gravity_m_s2: float
    drag_force_n_s_m: tuple[float, float, float]
    drag_torque_n_m_s: tuple[float, float, float]
    rk4: FlightRk4
    """``rk4(body, wrench_start, wrench_mid, wrench_end, dt_s, wind_ned_m_s) -> body``."""

    def specific_force_frd(
        self, body: Body, wrench: Wrench, wind_ned_m_s: tuple[float, float, float] = CALM
    ) -> tuple[float, float, float]:
        """a - g in FRD [m/s^2] = (F_b + R^T(-K_f (v - w))) / m: what an ideal accelerometer
        reads."""
        _, _, _, vx, vy, vz, w, x, y, z, _, _, _ = body
        kx, ky, kz = self.drag_force_n_s_m
        wn, we, wd = wind_ned_m_s
        dx, dy, dz = -kx * (vx - wn), -ky * (vy - we), -kz * (vz - wd)  # earth-frame drag force
        # R^T d: the rows of R^T are the body axes expressed in NED
        bx = (1.0 - 2.0 * (y * y + z * z)) * dx + 2.0 * (x * y + w * z) * dy
        bx += 2.0 * (x * z - w * y) * dz
        by = 2.0 * (x * y - w * z) * dx + (1.0 - 2.0 * (x * x + z * z)) * dy
        by += 2.0 * (y * z + w * x) * dz
        bz = 2.0 * (x * z + w * y) * dx + 2.0 * (y * z - w * x) * dy
        bz += (1.0 - 2.0 * (x * x + y * y)) * dz
        inv_m = 1.0 / self.mass_kg
        return ((wrench[0] + bx) * inv_m, (wrench[1] + by) * inv_m, (wrench[2] + bz) * inv_m)


def inverse_symmetric_3x3(
    a: tuple[tuple[float, float, float], ...],
) -> tuple[float, float, float, float, float, float]:
    """Inverse of a symmetric 3x3 matrix as its six unique entries (xx, xy, xz, yy, yz, zz)."""
    (axx, axy, axz), (_, ayy, ayz), (_, _, azz) = a
    cxx = ayy * azz - ayz * ayz
    cxy = axz * ayz - axy * azz
    cxz = axy * ayz - axz * ayy
    det = axx * cxx + axy * cxy + axz * cxz
    if not det > 0.0:
        raise ValueError(f"inertia tensor is not positive definite (det = {det!r})")
    cyy = axx * azz - axz * axz
    cyz = axy * axz - axx * ayz
    czz = axx * ayy - axy * axy
    inv = 1.0 / det
    return (cxx * inv, cxy * inv, cxz * inv, cyy * inv, cyz * inv, czz * inv)


def body_dynamics(airframe: Airframe, mp: MassProperties, drag_enabled: bool) -> BodyDynamics:
    """Bind the constants of docs/model.md 4.1-4.3 for one payload into a ``BodyDynamics``."""
    drag = airframe.drag
    k_f = drag.k_f_n_s_m if drag_enabled else (0.0, 0.0, 0.0)
    k_fa = drag.k_fa_n_m_s_rad if drag_enabled else (0.0, 0.0, 0.0)
    return BodyDynamics(
        mass_props=mp,
        mass_kg=mp.mass_kg,
        gravity_m_s2=airframe.gravity_m_s2,
        drag_force_n_s_m=k_f,
        drag_torque_n_m_s=k_fa,
        rk4=_make_rk4(mp, airframe.gravity_m_s2, k_f, k_fa),
    )


def _make_rk4(
    mp: MassProperties,
    g: float,
    k_f: tuple[float, float, float],
    k_fa: tuple[float, float, float],
) -> FlightRk4:
    """Build the RK4 stepper with every constant bound in its closure (the hot loop)."""
    inv_m = 1.0 / mp.mass_kg
    cfx, cfy, cfz = k_f[0] * inv_m, k_f[1] * inv_m, k_f[2] * inv_m
    kax, kay, kaz = k_fa
    (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = mp.inertia_frd_kg_m2
    jxx, jxy, jxz, jyy, jyz, jzz = inverse_symmetric_3x3(mp.inertia_frd_kg_m2)
    sqrt = math.sqrt

    def deriv(
        vx: float, vy: float, vz: float,
        w: float, x: float, y: float, z: float,
        p: float, q: float, r: float,
        wr: Wrench, wn: float, we: float, wd: float,
    ) -> tuple[float, ...]:  # fmt: skip
        fx, fy, fz, tx, ty, tz, hx, hy, hz = wr
        # translation (4.1): R F_b / m + g e_z - K_f (v - w) / m, R from the quaternion
        xx, yy, zz = x * x, y * y, z * z
        xy, xz, yz = x * y, x * z, y * z
        wx, wy, wz = w * x, w * y, w * z
        ax = ((1.0 - 2.0 * (yy + zz)) * fx + 2.0 * (xy - wz) * fy + 2.0 * (xz + wy) * fz) * inv_m
        ay = (2.0 * (xy + wz) * fx + (1.0 - 2.0 * (xx + zz)) * fy + 2.0 * (yz - wx) * fz) * inv_m
        az = (2.0 * (xz - wy) * fx + 2.0 * (yz + wx) * fy + (1.0 - 2.0 * (xx + yy)) * fz) * inv_m
        # rotation (4.2): I^-1 (tau - w x (I w + H) - K_fa w)
        lx = ixx * p + ixy * q + ixz * r + hx
        ly = ixy * p + iyy * q + iyz * r + hy
        lz = ixz * p + iyz * q + izz * r + hz
        mx = tx - (q * lz - r * ly) - kax * p
        my = ty - (r * lx - p * lz) - kay * q
        mz = tz - (p * ly - q * lx) - kaz * r
        return (
            ax - cfx * (vx - wn),
            ay - cfy * (vy - we),
            az + g - cfz * (vz - wd),
            0.5 * (-x * p - y * q - z * r),
            0.5 * (w * p + y * r - z * q),
            0.5 * (w * q - x * r + z * p),
            0.5 * (w * r + x * q - y * p),
            jxx * mx + jxy * my + jxz * mz,
            jxy * mx + jyy * my + jyz * mz,
            jxz * mx + jyz * my + jzz * mz,
        )

    def rk4(
        body: Body, w0: Wrench, wm: Wrench, w1: Wrench, dt: float, wind: tuple[float, float, float]
    ) -> Body:
        px, py, pz, vx, vy, vz, qw, qx, qy, qz, p, q, r = body
        wn, we, wd = wind
        h2 = 0.5 * dt
        a1, b1, c1, e1, f1, g1, k1, p1, q1, r1 = deriv(
            vx, vy, vz, qw, qx, qy, qz, p, q, r, w0, wn, we, wd
        )
        vx2, vy2, vz2 = vx + h2 * a1, vy + h2 * b1, vz + h2 * c1
        a2, b2, c2, e2, f2, g2, k2, p2, q2, r2 = deriv(
            vx2, vy2, vz2,
            qw + h2 * e1, qx + h2 * f1, qy + h2 * g1, qz + h2 * k1,
            p + h2 * p1, q + h2 * q1, r + h2 * r1, wm, wn, we, wd,
        )  # fmt: skip
        vx3, vy3, vz3 = vx + h2 * a2, vy + h2 * b2, vz + h2 * c2
        a3, b3, c3, e3, f3, g3, k3, p3, q3, r3 = deriv(
            vx3, vy3, vz3,
            qw + h2 * e2, qx + h2 * f2, qy + h2 * g2, qz + h2 * k2,
            p + h2 * p2, q + h2 * q2, r + h2 * r2, wm, wn, we, wd,
        )  # fmt: skip
        vx4, vy4, vz4 = vx + dt * a3, vy + dt * b3, vz + dt * c3
        a4, b4, c4, e4, f4, g4, k4, p4, q4, r4 = deriv(
            vx4, vy4, vz4,
            qw + dt * e3, qx + dt * f3, qy + dt * g3, qz + dt * k3,
            p + dt * p3, q + dt * q3, r + dt * r3, w1, wn, we, wd,
        )  # fmt: skip
        h6 = dt / 6.0
        nw = qw + h6 * (e1 + 2.0 * (e2 + e3) + e4)
        nx = qx + h6 * (f1 + 2.0 * (f2 + f3) + f4)
        ny = qy + h6 * (g1 + 2.0 * (g2 + g3) + g4)
        nz = qz + h6 * (k1 + 2.0 * (k2 + k3) + k4)
        inv_norm = 1.0 / sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        return (
            px + h6 * (vx + 2.0 * (vx2 + vx3) + vx4),
            py + h6 * (vy + 2.0 * (vy2 + vy3) + vy4),
            pz + h6 * (vz + 2.0 * (vz2 + vz3) + vz4),
            vx + h6 * (a1 + 2.0 * (a2 + a3) + a4),
            vy + h6 * (b1 + 2.0 * (b2 + b3) + b4),
            vz + h6 * (c1 + 2.0 * (c2 + c3) + c4),
            nw * inv_norm,
            nx * inv_norm,
            ny * inv_norm,
            nz * inv_norm,
            p + h6 * (p1 + 2.0 * (p2 + p3) + p4),
            q + h6 * (q1 + 2.0 * (q2 + q3) + q4),
            r + h6 * (r1 + 2.0 * (r2 + r3) + r4),
        )

    return rk4
