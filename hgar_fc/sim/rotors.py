"""Rotor speeds (clamp, optional first-order lag) and the body wrench they produce.

Role: docs/model.md 2.1-2.2 and 4 for the plant.

* Commands are clamped to [0, omega_max]; a non-finite command reads as 0 (a stopped motor), and an
  injected motor failure forces that rotor to 0.
* Rotor lag (docs/model.md 4, optional): omega' = (omega_cmd - omega) / tau_m, solved exactly over
the
  step (the command is held), and sampled at the three RK4 node times. With tau_m = 0 the rotor is
  algebraic, as in the paper. With lag, the spin-up reaction -I_r s_i omega_i' acts on the body.
* Wrench (docs/model.md 2.1, generalised to folding arms, 6.1): rotor i sits on arm i, which pivots
  about a horizontal axis perpendicular to it at radius r_p = L - L1 from the GC. Folded by beta_i
  the hub is at (r_p + L1 cos beta) u_i - L1 sin beta e_z from the GC (up is -z) and the thrust
  acts along d_i = -sin(beta) u_i - cos(beta) e_z: perpendicular to the arm, vertical component
  T cos(beta), horizontal component along the arm towards the body. At beta = 0 this is exactly
  the allocation of docs/model.md 2.2: F = (0, 0, -T), tau = (-sum y_i T_i, sum x_i T_i,
  -sum s_i K_d w_i^2) with hub positions relative to the CG. The reaction torque is
  s_i K_d w_i^2 d_i and the rotor angular momentum -I_r s_i w_i d_i (= +I_r s_i w_i e_z level).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hgar_fc.airframe import (
    ROTOR_POSITION_UNIT_FRD,
    Airframe,
    MassProperties,
)
from hgar_fc.interfaces import Quad
from hgar_fc.sim.rigid_body import Wrench

ZERO_QUAD: Quad = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RotorGeometry:
    """Per-payload constants of the wrench computation (hub geometry relative to the CG)."""

    k_t_n_s2: float
    k_d_n_m_s2: float
    rotor_inertia_kg_m2: float
    omega_max_rad_s: float
    pivot_radius_m: float
    l1_m: float
    cg_frd_m: tuple[float, float, float]
    rotors: tuple[tuple[float, float, int], ...]
    """(u_x, u_y, s_i) per rotor: unit arm direction from the GC (FRD) and spin about +z_b."""
    level_rows: tuple[tuple[float, float, float, float], ...]
    """With every arm flat: rows (tau_x, tau_y, tau_z) of the allocation A per omega_i^2, then
    I_r s_i (angular momentum per omega_i), docs/model.md 2.2."""


def rotor_geometry(airframe: Airframe, mp: MassProperties) -> RotorGeometry:
    """Wrench constants for one payload (the CG offset moves the hubs relative to the CG)."""
    rotor = airframe.rotor
    kt, kd, ir = rotor.k_t_n_s2, rotor.k_d_n_m_s2, rotor.rotor_inertia_kg_m2
    xc, yc, _ = mp.cg_frd_m
    length = airframe.arm_length_m
    hubs = [(ux * length - xc, uy * length - yc) for ux, uy in ROTOR_POSITION_UNIT_FRD]
    spins = airframe.rotor_spin
    level_rows = (
        tuple(-kt * y for _, y in hubs),
        tuple(kt * x for x, _ in hubs),
        tuple(-s * kd for s in spins),
        tuple(ir * s for s in spins),
    )
    return RotorGeometry(
        k_t_n_s2=rotor.k_t_n_s2,
        k_d_n_m_s2=rotor.k_d_n_m_s2,
        rotor_inertia_kg_m2=rotor.rotor_inertia_kg_m2,
        omega_max_rad_s=rotor.omega_max_rad_s,
        pivot_radius_m=airframe.arm_length_m - airframe.arm.l1_m,
        l1_m=airframe.arm.l1_m,
        cg_frd_m=mp.cg_frd_m,
        rotors=tuple(
            (ux, uy, s)
            for (ux, uy), s in zip(ROTOR_POSITION_UNIT_FRD, airframe.rotor_spin, strict=True)
        ),
        level_rows=level_rows,  # type: ignore[arg-type]
    )


def clamp_commands(omega_cmd: Quad, omega_max_rad_s: float, failed_rotor: int) -> Quad:
    """Speeds limited to [0, omega_max]; NaN reads 0; rotor ``failed_rotor`` (1..4) reads 0."""
    out = [0.0, 0.0, 0.0, 0.0]
    for i, w in enumerate(omega_cmd):
        if w > 0.0:  # False for NaN and for negative commands
            out[i] = w if w < omega_max_rad_s else omega_max_rad_s
    if failed_rotor:
        out[failed_rotor - 1] = 0.0
    return (out[0], out[1], out[2], out[3])


def lag_nodes(omega0: Quad, target: Quad, tau_s: float, dt_s: float) -> tuple[Quad, ...]:
    """Exact first-order response at t0, t0 + dt/2, t0 + dt: (w0, wm, w1, wd0, wdm, wd1).

    omega(t) = c + (omega0 - c) exp(-t / tau), omega'(t) = -(omega0 - c) exp(-t / tau) / tau.
    """
    em = math.exp(-0.5 * dt_s / tau_s)
    e1 = em * em
    inv_tau = 1.0 / tau_s
    w0 = omega0
    wm = tuple(c + (w - c) * em for w, c in zip(omega0, target, strict=True))
    w1 = tuple(c + (w - c) * e1 for w, c in zip(omega0, target, strict=True))
    d0 = tuple((c - w) * inv_tau for w, c in zip(omega0, target, strict=True))
    dm = tuple(d * em for d in d0)
    d1 = tuple(d * e1 for d in d0)
    return (w0, wm, w1, d0, dm, d1)  # type: ignore[return-value]


def level_wrench(omega: Quad, omega_dot: Quad, geom: RotorGeometry) -> Wrench:
    """``rotor_wrench`` with every arm at beta = 0, from the allocation rows (hover fast path)."""
    w1, w2, w3, w4 = omega
    q1, q2, q3, q4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    (ax1, ax2, ax3, ax4), (ay1, ay2, ay3, ay4), (az1, az2, az3, az4), (h1, h2, h3, h4) = (
        geom.level_rows
    )
    d1, d2, d3, d4 = omega_dot
    return (
        0.0,
        0.0,
        -geom.k_t_n_s2 * (q1 + q2 + q3 + q4),
        ax1 * q1 + ax2 * q2 + ax3 * q3 + ax4 * q4,
        ay1 * q1 + ay2 * q2 + ay3 * q3 + ay4 * q4,
        az1 * q1 + az2 * q2 + az3 * q3 + az4 * q4 - (h1 * d1 + h2 * d2 + h3 * d3 + h4 * d4),
        0.0,
        0.0,
        h1 * w1 + h2 * w2 + h3 * w3 + h4 * w4,
    )


def rotor_wrench(
    omega: Quad,
    omega_dot: Quad,
    cos_beta: Quad,
    sin_beta: Quad,
    geom: RotorGeometry,
) -> Wrench:
    """Body force, torque about the CG and rotor angular momentum (FRD) of the four rotors."""
    kt, kd, ir = geom.k_t_n_s2, geom.k_d_n_m_s2, geom.rotor_inertia_kg_m2
    rp, l1 = geom.pivot_radius_m, geom.l1_m
    xc, yc, zc = geom.cg_frd_m
    fx = fy = fz = tx = ty = tz = hx = hy = hz = 0.0
    for (ux, uy, s), w, wd, cb, sb in zip(
        geom.rotors, omega, omega_dot, cos_beta, sin_beta, strict=True
    ):
        w2 = w * w
        thrust = kt * w2
        dx, dy, dz = -ux * sb, -uy * sb, -cb
        rad = rp + l1 * cb
        rx, ry, rz = rad * ux - xc, rad * uy - yc, -l1 * sb - zc
        gx, gy, gz = thrust * dx, thrust * dy, thrust * dz
        fx += gx
        fy += gy
        fz += gz
        axial = s * (kd * w2 + ir * wd)  # reaction and spin-up torque, along d
        tx += ry * gz - rz * gy + axial * dx
        ty += rz * gx - rx * gz + axial * dy
        tz += rx * gy - ry * gx + axial * dz
        spin = -ir * s * w
        hx += spin * dx
        hy += spin * dy
        hz += spin * dz
    return (fx, fy, fz, tx, ty, tz, hx, hy, hz)
