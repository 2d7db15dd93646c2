"""Integral action, the robust option of the position, altitude and attitude loops
(docs/payload_estimation.md 6).

Each loop's PD law of docs/model.md 5.2-5.4 gains a term K_i int e dt added to its commanded
acceleration (U_h, a_n, a_e, U_roll, U_pitch), so that a constant force or torque the model does
not know (an unsensed payload's weight and CG shift) leaves no steady error:

    s_k = s_{k-1} + e_k dt,  clamped so that |K_i s_k| <= limit        (anti-windup)
    u_i = K_i s_k

With the PD gains (K_p, K_d) the error obeys e''' + K_d e'' + K_p e' + K_i e = 0, stable for
0 < K_i < K_p K_d (Routh). Units: the error's unit times s for the state; the limit in m/s^2 or
rad/s^2. Plain floats for the 500 Hz loop.
"""

from __future__ import annotations

XY_LIMIT_M_S2 = 1.5
"""Largest horizontal acceleration the north/east integrators may command."""
ALT_LIMIT_M_S2 = 3.0
"""Largest vertical acceleration the altitude integrator may command."""
ATT_LIMIT_RAD_S2 = 3.0
"""Largest roll/pitch acceleration the attitude integrators may command."""


def integrate(state: float, error: float, ki: float, dt_s: float, limit: float) -> float:
    """The integrator state after one step, clamped so that |ki * state| <= limit."""
    s = state + error * dt_s
    if not s == s:  # a NaN error: keep the state
        return state
    bound = limit / ki
    return bound if s > bound else (-bound if s < -bound else s)
