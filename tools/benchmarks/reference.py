"""The reference step: a plain-Python RK4 step of a generic quadrotor, timed in the same run.

Role: absolute times on a shared 2-core machine vary by 3x from day to day, so every speed
figure of issue 16 is also printed as a ratio to this step, measured in the same run. The
reference is deliberately independent of hgar-fc: a textbook 13-state rigid body (NED position
and velocity, unit quaternion, FRD rates) with four rotors on an X frame (thrust k_t w^2, yaw
torque k_d w^2), linear drag and a diagonal inertia, integrated by one classic RK4 step of 1 ms
on Python lists, the way a plain-Python simulator writes it (RotorPy's equations, no numpy).

Figures: ``reference_step_us`` (median microseconds per step) and ``reference_step_min_us``.
Other modules compute ``<figure>_ref`` ratios from it (``tools/bench.py`` prints them).
"""

from __future__ import annotations

import math

from tools.benchmarks.timing import median_us_per_call

_MASS_KG = 1.0
_INERTIA = (0.0036, 0.0036, 0.0072)
_ARM_M = 0.17
_K_T = 6.0e-6
_K_D = 1.0e-7
_DRAG = 0.3
_G = 9.81
_X = (1.0, -1.0, -1.0, 1.0)
_Y = (1.0, -1.0, 1.0, -1.0)
_SPIN = (1.0, 1.0, -1.0, -1.0)
_STEPS = 5000


def _derivative(s: list[float], w: list[float]) -> list[float]:
    """d/dt of the 13-state: NED kinematics, Newton-Euler with body thrust and drag."""
    _, _, _, vx, vy, vz, qw, qx, qy, qz, p, q, r = s
    thrust = [_K_T * wi * wi for wi in w]
    f = sum(thrust)
    arm = _ARM_M / math.sqrt(2.0)
    tx = arm * sum(-y * t for y, t in zip(_Y, thrust, strict=True))
    ty = arm * sum(x * t for x, t in zip(_X, thrust, strict=True))
    tz = sum(-sp * _K_D * wi * wi for sp, wi in zip(_SPIN, w, strict=True))
    # R (body -> NED) applied to (0, 0, -f)
    ax = -f * 2.0 * (qx * qz + qw * qy) / _MASS_KG - _DRAG * vx / _MASS_KG
    ay = -f * 2.0 * (qy * qz - qw * qx) / _MASS_KG - _DRAG * vy / _MASS_KG
    az = -f * (1.0 - 2.0 * (qx * qx + qy * qy)) / _MASS_KG + _G - _DRAG * vz / _MASS_KG
    ix, iy, iz = _INERTIA
    return [
        vx,
        vy,
        vz,
        ax,
        ay,
        az,
        0.5 * (-qx * p - qy * q - qz * r),
        0.5 * (qw * p + qy * r - qz * q),
        0.5 * (qw * q - qx * r + qz * p),
        0.5 * (qw * r + qx * q - qy * p),
        (tx - (iz - iy) * q * r) / ix,
        (ty - (ix - iz) * p * r) / iy,
        (tz - (iy - ix) * p * q) / iz,
    ]


def reference_step(s: list[float], w: list[float], dt: float = 1e-3) -> list[float]:
    """One classic RK4 step of the reference quadrotor, quaternion renormalised."""
    k1 = _derivative(s, w)
    k2 = _derivative([a + 0.5 * dt * b for a, b in zip(s, k1, strict=True)], w)
    k3 = _derivative([a + 0.5 * dt * b for a, b in zip(s, k2, strict=True)], w)
    k4 = _derivative([a + dt * b for a, b in zip(s, k3, strict=True)], w)
    out = [
        a + dt / 6.0 * (b + 2.0 * c + 2.0 * d + e)
        for a, b, c, d, e in zip(s, k1, k2, k3, k4, strict=True)
    ]
    norm = math.sqrt(sum(v * v for v in out[6:10]))
    out[6:10] = [v / norm for v in out[6:10]]
    return out


def bench_reference_step() -> dict[str, float]:
    """Median cost of one reference RK4 step in hover."""
    hover = math.sqrt(_MASS_KG * _G / (4.0 * _K_T))
    rotors = [hover * 1.001, hover, hover * 0.999, hover]
    holder = [[0.0, 0.0, -10.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]

    def batch(n: int) -> None:
        s = holder[0]
        for _ in range(n):
            s = reference_step(s, rotors)
        holder[0] = s

    median, minimum = median_us_per_call(batch, _STEPS)
    return {"reference_step_us": median, "reference_step_min_us": minimum}


BENCHMARKS = {"reference_step": bench_reference_step}
