"""Folding-arm mechanism: eq. 46 per arm, inelastic stops and the solenoid locks.

Role: docs/model.md 6.1-6.3 for the plant. Each arm obeys

    J_arm beta'' = T_i L1 - M_g cos(beta)                 (eq. 46, T_i = K_t w_i^2 of rotor i)

integrated with RK4 over the step using the rotor thrust at the three node times. The arm rests on
inelastic stops at 0 (flight) and beta_lock (85 deg, folded): an arm that reaches a stop stays on
it with zero rate while the net moment pushes it into the stop. A lock holds an arm while its pin
is engaged and the arm is within the seat tolerance (0.5 deg) of a stop: beta' = 0, beta held,
whatever the thrust. A pin engaged away from a stop holds nothing until the arm arrives.

The cosine is evaluated as sin(pi/2 - beta), which is exactly zero for an arm at exactly 90 deg,
so the 90-deg case of docs/model.md 6.3 (no gravity moment, thrust >= 0 only pushes up) is
reproduced
without a round-off moment pulling the arm off its stop.

Model error: the true J_arm and M_g are the airframe's scaled by SIM_ARM_J_SCL and SIM_ARM_MG_SCL,
so a test can give the firmware (which uses the airframe values) a known error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hgar_fc.airframe import ArmMechanism

_HALF_PI = 0.5 * math.pi


@dataclass(frozen=True)
class ArmModel:
    """True constants of one arm (all four identical)."""

    inertia_kg_m2: float
    gravity_moment_n_m: float
    l1_m: float
    beta_lock_rad: float
    seat_tolerance_rad: float

    @classmethod
    def from_mechanism(
        cls, arm: ArmMechanism, inertia_scale: float = 1.0, gravity_scale: float = 1.0
    ) -> ArmModel:
        """The airframe arm with its inertia and gravity moment scaled (model-error knobs)."""
        return cls(
            inertia_kg_m2=arm.inertia_kg_m2 * inertia_scale,
            gravity_moment_n_m=arm.gravity_moment_n_m * gravity_scale,
            l1_m=arm.l1_m,
            beta_lock_rad=arm.beta_lock_rad,
            seat_tolerance_rad=arm.seat_tolerance_rad,
        )

    def seated(self, beta_rad: float) -> bool:
        """Within the seat tolerance of either stop, so an engaged pin can hold the arm."""
        tol = self.seat_tolerance_rad
        return abs(beta_rad) <= tol or abs(beta_rad - self.beta_lock_rad) <= tol

    def acceleration(self, beta_rad: float, thrust_n: float) -> float:
        """beta'' of eq. 46 [rad/s^2], ignoring the stops."""
        return (
            thrust_n * self.l1_m - self.gravity_moment_n_m * math.sin(_HALF_PI - beta_rad)
        ) / self.inertia_kg_m2


ArmStep = tuple[float, float, bool, float]
"""(beta_end, rate_end, held, beta_mid) of one arm over one step."""


def step_arm(
    model: ArmModel,
    beta: float,
    rate: float,
    pin_engaged: bool,
    thrust_n: tuple[float, float, float],
    dt_s: float,
) -> ArmStep:
    """Advance one arm by ``dt_s`` with the rotor thrust at the start, middle and end of the step.

    Returns the end angle and rate, whether the lock holds the arm at the end, and the angle at
    mid-step (cubic Hermite between the ends) for the body wrench.
    """
    if pin_engaged and model.seated(beta):
        return (beta, 0.0, True, beta)
    t0, tm, t1 = thrust_n
    lever, mg, inv_j = model.l1_m, model.gravity_moment_n_m, 1.0 / model.inertia_kg_m2
    sin = math.sin
    h2 = 0.5 * dt_s
    a1 = (t0 * lever - mg * sin(_HALF_PI - beta)) * inv_j
    r2 = rate + h2 * a1
    a2 = (tm * lever - mg * sin(_HALF_PI - beta - h2 * rate)) * inv_j
    r3 = rate + h2 * a2
    a3 = (tm * lever - mg * sin(_HALF_PI - beta - h2 * r2)) * inv_j
    r4 = rate + dt_s * a3
    a4 = (t1 * lever - mg * sin(_HALF_PI - beta - dt_s * r3)) * inv_j
    h6 = dt_s / 6.0
    b1 = beta + h6 * (rate + 2.0 * (r2 + r3) + r4)
    v1 = rate + h6 * (a1 + 2.0 * (a2 + a3) + a4)
    hi = model.beta_lock_rad
    if b1 < 0.0 or (b1 == 0.0 and v1 < 0.0):  # inelastic stop at 0
        b1, v1 = 0.0, max(v1, 0.0)
    elif b1 > hi or (b1 == hi and v1 > 0.0):  # inelastic stop at beta_lock
        b1, v1 = hi, min(v1, 0.0)
    held = pin_engaged and model.seated(b1)
    if held:
        v1 = 0.0
    bm = 0.5 * (beta + b1) + 0.125 * dt_s * (rate - v1)
    bm = 0.0 if bm < 0.0 else hi if bm > hi else bm
    return (b1, v1, held, bm)
