"""One NED axis of the navigation Kalman filter: position, velocity, acceleration error.

Role: the linear part of the cascaded estimator (docs/estimator.md 4.2). Per axis the state is
x = (p, v, b) [m, m/s, m/s^2] with

    p' = v,   v' = a_m - b + w_a,   b' = w_b

where a_m is the accelerometer rotated to NED plus gravity (``navigator.py`` integrates x at the
firmware rate). The covariance P is kept here as its six unique entries (pp, pv, pb, vv, vb, bb)
and is propagated only at the fusion epochs, over the whole epoch T at once: the transition
F(T) = [[1, T, -T^2/2], [0, 1, -T], [0, 0, 1]] composes exactly (F(T1) F(T2) = F(T1 + T2)), so one
propagation per epoch equals one per IMU sample. Measurements are scalar (H selects p or v) and
are fused one at a time, P <- P - K H P with K = P H^T / S, S = H P H^T + R.

Plain floats and tuples: this runs at 50 Hz per axis in CPython.
"""

from __future__ import annotations

from typing import NamedTuple

Cov = tuple[float, float, float, float, float, float]
"""(pp, pv, pb, vv, vb, bb) of the symmetric 3x3 covariance."""


def propagate(cov: Cov, t_s: float, accel_psd: float, bias_psd: float) -> Cov:
    """F P F^T + Q over ``t_s``; Q from white acceleration noise [m^2/s^3] and a random-walk
    acceleration error [m^2/s^5] (the first-order terms of each)."""
    a, b, c, d, e, f = cov
    h = -0.5 * t_s * t_s
    m = -t_s
    r00 = a + t_s * b + h * c
    r01 = b + t_s * d + h * e
    r02 = c + t_s * e + h * f
    r11 = d + m * e
    r12 = e + m * f
    t2 = t_s * t_s
    return (
        r00 + t_s * r01 + h * r02 + accel_psd * t2 * t_s / 3.0,
        r01 + m * r02 + accel_psd * 0.5 * t2,
        r02,
        r11 + m * r12 + accel_psd * t_s,
        r12,
        f + bias_psd * t_s,
    )


class Fused(NamedTuple):
    """Result of one scalar update: the state correction, the new covariance, the test ratio."""

    dp: float
    dv: float
    db: float
    cov: Cov
    innovation: float
    variance: float
    """Innovation variance S."""
    test_ratio: float
    """innovation^2 / (gate^2 S): > 1 rejects the measurement (as PX4 EKF2)."""


def fuse(cov: Cov, index: int, innovation: float, noise_var: float, gate_sigma: float) -> Fused:
    """Scalar update of the position (``index`` 0) or velocity (1) of one axis.

    A measurement whose test ratio exceeds 1 is not fused (the state and covariance are returned
    unchanged) but its ratio is reported."""
    a, b, c, d, e, f = cov
    if index == 0:
        k0, k1, k2, s = a, b, c, a + noise_var
    else:
        k0, k1, k2, s = b, d, e, d + noise_var
    ratio = innovation * innovation / (gate_sigma * gate_sigma * s)
    if ratio > 1.0:
        return Fused(0.0, 0.0, 0.0, cov, innovation, s, ratio)
    inv = 1.0 / s
    g0, g1, g2 = k0 * inv, k1 * inv, k2 * inv
    new = (a - g0 * k0, b - g0 * k1, c - g0 * k2, d - g1 * k1, e - g1 * k2, f - g2 * k2)
    return Fused(g0 * innovation, g1 * innovation, g2 * innovation, new, innovation, s, ratio)
