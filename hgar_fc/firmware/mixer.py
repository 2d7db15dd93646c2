"""Mixer: thrust and body torques to four rotor speeds, yaw sacrificed first (docs/model.md 5.6,
2.2).

    [T, tau_x, tau_y, tau_z] = A [w1^2, w2^2, w3^2, w4^2]      (A about the current CG, 2.2)
    b = A^-1 [T, tau_x, tau_y, 0],   y = A^-1 [0, 0, 0, tau_z]
    alpha = largest value in [0, 1] with w_lo^2 <= b + alpha y <= w_hi^2 component-wise
    w_i = sqrt(clip(b_i + alpha y_i, w_lo^2, w_hi^2))

y is along (-1, 1, -1, 1) in w^2 space, exactly neutral in thrust, roll and pitch (with the CG
offsets), so scaling it never disturbs them. When b itself is outside the bounds the wrench cannot
be produced at all: yaw then gets nothing (alpha = 0) and the clip decides the rest. Units: N,
N*m, rad/s. ``rebuild`` recomputes A^-1 (with numpy, once, as plain floats) whenever the payload
and hence the CG and A change; ``mix`` is plain-float code for the 500 Hz loop.
"""

from __future__ import annotations

import math

import numpy as np

from hgar_fc.airframe import MassProperties, RotorConstants, allocation_matrix

Quad = tuple[float, float, float, float]


class Mixer:
    """Allocation for one set of mass properties and rotor constants."""

    def __init__(self, mp: MassProperties, rotor: RotorConstants) -> None:
        self._rotor = rotor
        self.rebuild(mp)

    def rebuild(self, mp: MassProperties) -> None:
        """Recompute A and A^-1 for new mass properties (a payload change moves the CG)."""
        a = allocation_matrix(mp, self._rotor)
        inv = np.linalg.inv(np.array(a, dtype=float))
        self.mass_properties = mp
        self._a: tuple[Quad, Quad, Quad, Quad] = tuple(  # type: ignore[assignment]
            tuple(float(v) for v in row) for row in a
        )
        # Columns of A^-1, per input: thrust, tau_x, tau_y, tau_z.
        self._col_t: Quad = tuple(float(v) for v in inv[:, 0])  # type: ignore[assignment]
        self._col_x: Quad = tuple(float(v) for v in inv[:, 1])  # type: ignore[assignment]
        self._col_y: Quad = tuple(float(v) for v in inv[:, 2])  # type: ignore[assignment]
        self._col_z: Quad = tuple(float(v) for v in inv[:, 3])  # type: ignore[assignment]

    @property
    def rotor(self) -> RotorConstants:
        return self._rotor

    def mix(
        self,
        thrust_n: float,
        tau_x: float,
        tau_y: float,
        tau_z: float,
        omega_lo_rad_s: float,
        omega_hi_rad_s: float,
    ) -> Quad:
        """Rotor speeds [rad/s] in [omega_lo, omega_hi] for the wrench, yaw scaled first.

        Non-finite demands never escape the bounds: a non-finite yaw torque counts as zero, a
        NaN w^2 from the other inputs is clipped to the lower bound."""
        if tau_z - tau_z != 0.0:  # NaN or +-inf, without a function call
            tau_z = 0.0
        lo = omega_lo_rad_s * omega_lo_rad_s if omega_lo_rad_s > 0.0 else 0.0
        hi = omega_hi_rad_s * omega_hi_rad_s
        if not hi >= lo:
            hi = lo
        t0, t1, t2, t3 = self._col_t
        x0, x1, x2, x3 = self._col_x
        y0, y1, y2, y3 = self._col_y
        z0, z1, z2, z3 = self._col_z
        b0 = t0 * thrust_n + x0 * tau_x + y0 * tau_y
        b1 = t1 * thrust_n + x1 * tau_x + y1 * tau_y
        b2 = t2 * thrust_n + x2 * tau_x + y2 * tau_y
        b3 = t3 * thrust_n + x3 * tau_x + y3 * tau_y
        d0, d1, d2, d3 = z0 * tau_z, z1 * tau_z, z2 * tau_z, z3 * tau_z
        alpha = 1.0
        for b, d in ((b0, d0), (b1, d1), (b2, d2), (b3, d3)):
            if not lo <= b <= hi:
                alpha = 0.0
                break
            v = b + d
            if v > hi:
                alpha = min(alpha, (hi - b) / d)
            elif v < lo:
                alpha = min(alpha, (lo - b) / d)
        out = []
        for b, d in ((b0, d0), (b1, d1), (b2, d2), (b3, d3)):
            v = b + alpha * d
            if not v >= lo:
                v = lo
            elif v > hi:
                v = hi
            out.append(math.sqrt(v))
        return (out[0], out[1], out[2], out[3])

    def wrench(self, omegas: Quad) -> Quad:
        """(T, tau_x, tau_y, tau_z) = A w^2 [N, N*m] of rotor speeds [rad/s]."""
        w0, w1, w2, w3 = omegas
        s0, s1, s2, s3 = w0 * w0, w1 * w1, w2 * w2, w3 * w3
        r0, r1, r2, r3 = self._a
        return (
            r0[0] * s0 + r0[1] * s1 + r0[2] * s2 + r0[3] * s3,
            r1[0] * s0 + r1[1] * s1 + r1[2] * s2 + r1[3] * s3,
            r2[0] * s0 + r2[1] * s1 + r2[2] * s2 + r2[3] * s3,
            r3[0] * s0 + r3[1] * s1 + r3[2] * s2 + r3[3] * s3,
        )

    def rotor_momentum(self, omegas: Quad, spin: tuple[int, int, int, int]) -> float:
        """h_r = I_r sum(s_i w_i) [N*m*s] of rotor speeds, for the attitude law's gyro term."""
        w0, w1, w2, w3 = omegas
        s0, s1, s2, s3 = spin
        return self._rotor.rotor_inertia_kg_m2 * (s0 * w0 + s1 * w1 + s2 * w2 + s3 * w3)
