"""In-flight payload estimator: payload mass and CG from the vertical dynamics and the torque
balance (docs/payload_estimation.md 2-4).

Role: the firmware's estimate of a payload it was never told about. Over windows of
``WINDOW_S`` of usable flight it integrates the measured rotor thrusts (ESC speeds, T_i = K_t
w_i^2) and compares them with the change of velocity and body rate of the estimate the firmware
flies on (the truth when EKF_EN = 0, the estimator when 1). Integral (window) forms avoid
differentiating a velocity (docs/payload_estimation.md 2):

    vertical (NED):  m (g dt - dv_D) = int T R_22 dt + K_fz int v_D dt,   m_l = m - m_R
    pitch (FRD):     x_c int T dt    = int L (T_2 - T_4) dt - I_y. dw - K_fay int q dt
    roll (FRD):      y_c int T dt    = int L (T_3 - T_1) dt + I_x. dw + K_fax int p dt

Each window gives one measurement z of (m_l, x_c, y_c); each is tracked by a scalar recursive
least-squares filter with forgetting factor lambda = 1 - WINDOW_S / PLD_EST_TAU
(``ScalarRls``), whose residual variance is learnt on line, so that its covariance is a 1-sigma
in kg (m). The pitch balance also measures the mass through the Table II fit x_c(m_l), inverted
by interpolation (``CgFitInverse``); the two mass measurements are fused by inverse variance when
they agree (docs/payload_estimation.md 3). A window counts only while the flight controller
flies in the AIR configuration, no rotor is within ``SATURATION_MARGIN_RAD_S`` of its bounds, the
tilt is below ``TILT_MAX_RAD``, the estimate is valid and ``SETTLE_S`` have passed since lift-off;
otherwise the partial window is dropped (docs/payload_estimation.md 4). A run of large residuals
of one sign is a payload change: the filters restart from the current estimate with a wide
covariance (covariance resetting).

Written for the 500 Hz loop: plain floats, one ``step`` per tick (a few additions), the filters
once per window. Units SI; the estimate is read as ``PayloadEstimate``.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from typing import NamedTuple

from hgar_fc.airframe import PAYLOAD_MAX_KG, PAYLOAD_MIN_KG, mass_properties

WINDOW_S = 0.1
"""Length of one integration window: the RLS filters update at 10 Hz."""
SETTLE_S = 0.5
"""Flight time after lift-off (or after any unusable tick) before windows count again."""
SATURATION_MARGIN_RAD_S = 1.0
"""A rotor within this of omega_lo or omega_hi is saturated: the thrust model does not hold."""
TILT_MAX_RAD = math.radians(35.0)
"""Beyond this tilt the altitude law clamps its division (docs/model.md 5.2): no update."""
MIN_MASS_WINDOWS = 5
"""Windows (0.5 s) before the mass can be declared converged."""
CHANGE_MIN_WINDOWS = 20
"""Windows (2 s) of residual-variance learning before the change test may fire."""
CHANGE_TAU_S = 1.0
"""Time constant of the mean residual the change test watches: the per-window residuals of a
flight on the estimator are large (its velocity jumps at each GPS fusion) but their sum
telescopes, so a 1 s mean is several times quieter than one window."""
CHANGE_GATE = 4.0
"""A mean residual beyond this many of its own sigma is a change candidate ..."""
CHANGE_COUNT = 3
"""... and this many consecutive candidates of one sign restart the filters."""
RESET_VARIANCE_SCALE = 1e4
"""Normalised covariance after a (re)start: the next window almost replaces the estimate."""
NOISE_FLOOR_KG = 0.002
"""Lower bound of the per-window mass residual sigma: keeps the change test from firing on the
tiny model errors of exact sensors (rotor lag, the control hold)."""
NOISE_FLOOR_M = 1e-4
"""Lower bound of the per-window CG residual sigma."""
FIT_STEP_KG = 0.01
"""Spacing of the tabulated Table II CG fit that ``CgFitInverse`` interpolates."""


class PayloadEstimate(NamedTuple):
    """The estimator's output (docs/payload_estimation.md 2-3)."""

    payload_kg: float
    """Fused payload mass estimate, clipped to the fitted 0..0.25 kg."""
    sigma_kg: float
    """Its 1-sigma [kg] (inf before the first window)."""
    cg_frd_m: tuple[float, float]
    """CG offset (x_c, y_c) from the geometric centre measured by the torque balance [m, FRD]."""
    cg_sigma_m: tuple[float, float]
    converged: bool
    """Enough windows and sigma_kg <= PLD_EST_SIG."""
    windows: int
    """Windows fused since the last (re)start."""


class ScalarRls:
    """Recursive least squares of one constant with forgetting, z_k = theta + e_k.

        P^- = P / lambda,   K = P^- / (1 + P^-),   theta <- theta + K (z - theta),   P = (1 - K) P^-
        R   <- R + (1 - lambda) ((z - theta^-)^2 / (1 + P^-) - R)       (residual variance)

    P is normalised by the residual variance R, so the 1-sigma of theta is sqrt(P R). theta is
    the exponentially weighted mean of the last 1 / (1 - lambda) windows; in steady state
    P = 1 - lambda, conservative by sqrt(1 + lambda) (docs/payload_estimation.md 2). Change
    test (section 4): the residual's mean over CHANGE_TAU_S, e_bar <- e_bar + a (e - e_bar),
    against its own learnt variance V.
    """

    __slots__ = ("_alpha", "_floor_var", "e_bar", "lam", "n", "p", "r", "run", "theta", "v_bar")

    def __init__(self, theta: float, lam: float, noise_floor: float) -> None:
        self.lam = lam
        self._floor_var = noise_floor * noise_floor
        self.theta = theta
        self.p = RESET_VARIANCE_SCALE
        self.r = self._floor_var
        self.n = 0
        self.run = 0
        """Signed count of consecutive change candidates."""
        self._alpha = WINDOW_S / CHANGE_TAU_S
        self.e_bar = 0.0
        self.v_bar = self._floor_var

    def restart(self, theta: float) -> None:
        """Start again from ``theta`` with a wide covariance (a payload change)."""
        self.theta = theta
        self.p = RESET_VARIANCE_SCALE
        self.n = 0
        self.run = 0
        self.e_bar = 0.0

    @property
    def sigma(self) -> float:
        return math.sqrt(self.p * self.r) if self.n > 0 else math.inf

    def update(self, z: float) -> bool:
        """Fuse one window; True when it completes a run of change candidates."""
        p_pred = self.p / self.lam
        e = z - self.theta
        s = 1.0 + p_pred
        changed = False
        if self.n > 0:
            self.e_bar += self._alpha * (e - self.e_bar)
        e_bar = self.e_bar
        if self.n >= CHANGE_MIN_WINDOWS and e_bar * e_bar > CHANGE_GATE * CHANGE_GATE * self.v_bar:
            if e_bar > 0.0:
                self.run = self.run + 1 if self.run > 0 else 1
            else:
                self.run = self.run - 1 if self.run < 0 else -1
            changed = abs(self.run) >= CHANGE_COUNT
            # a candidate does not teach the noise levels (it would hide the change)
        else:
            self.run = 0
            if self.n > 0:
                lam1 = 1.0 - self.lam
                r = self.r + lam1 * (e * e / s - self.r)
                self.r = r if r > self._floor_var else self._floor_var
                v = self.v_bar + lam1 * (e_bar * e_bar - self.v_bar)
                self.v_bar = v if v > self._floor_var else self._floor_var
        k = p_pred / s
        self.theta += k * e
        self.p = (1.0 - k) * p_pred
        self.n += 1
        return changed


class CgFitInverse:
    """Payload mass from the CG offset x_c through the Table II fit (docs/model.md 3.2),
    inverted by linear interpolation of a table at ``FIT_STEP_KG`` (x_c rises monotonically
    from 31.43 to 38.91 mm over 0..250 g)."""

    def __init__(self) -> None:
        n = round((PAYLOAD_MAX_KG - PAYLOAD_MIN_KG) / FIT_STEP_KG)
        self.payload_kg = [PAYLOAD_MIN_KG + i * FIT_STEP_KG for i in range(n + 1)]
        self.x_m = [mass_properties(m).cg_frd_m[0] for m in self.payload_kg]

    def payload_and_slope(self, x_m: float) -> tuple[float, float]:
        """(payload [kg] clipped to the fitted range, dx_c/dm_l [m/kg] there)."""
        xs, ms = self.x_m, self.payload_kg
        i = min(max(bisect_left(xs, x_m), 1), len(xs) - 1)
        slope = (xs[i] - xs[i - 1]) / (ms[i] - ms[i - 1])
        m = ms[i - 1] + (x_m - xs[i - 1]) / slope
        return min(max(m, PAYLOAD_MIN_KG), PAYLOAD_MAX_KG), slope


class PayloadEstimator:
    """Windowed RLS estimate of the payload mass and CG (module docstring for the equations)."""

    __slots__ = (
        "_arm_m",
        "_fit",
        "_g",
        "_inertia",
        "_k_fa",
        "_k_fz",
        "_k_t",
        "_lam",
        "_m_robot",
        "_omega_hi",
        "_omega_lo",
        "_prev",
        "_sig_conv",
        "_usable_since_s",
        "_w",
        "cg_x",
        "cg_y",
        "changes",
        "estimate",
        "mass",
    )

    def __init__(
        self,
        robot_mass_kg: float,
        gravity_m_s2: float,
        k_t_n_s2: float,
        arm_m: float,
        prior_kg: float,
        prior_cg_frd_m: tuple[float, float],
        tau_s: float = 5.0,
        sigma_converged_kg: float = 0.005,
    ) -> None:
        self._m_robot = robot_mass_kg
        self._g = gravity_m_s2
        self._k_t = k_t_n_s2
        self._arm_m = arm_m
        self._fit = CgFitInverse()
        self._lam = 1.0 - WINDOW_S / tau_s
        self._sig_conv = sigma_converged_kg
        self._k_fz = 0.0
        self._k_fa = (0.0, 0.0)
        self._inertia = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        self._omega_lo = 0.0
        self._omega_hi = math.inf
        self.mass = ScalarRls(prior_kg, self._lam, NOISE_FLOOR_KG)
        self.cg_x = ScalarRls(prior_cg_frd_m[0], self._lam, NOISE_FLOOR_M)
        self.cg_y = ScalarRls(prior_cg_frd_m[1], self._lam, NOISE_FLOOR_M)
        self.changes = 0
        """Payload changes detected (covariance restarts) since boot."""
        self._prev: tuple[float, ...] | None = None
        """(t, R_22, v_D, p, q, r) of the previous usable tick."""
        self._w: list[float] | None = None
        """Open window: t0, v_D0, p0, q0, r0, then the integrals S_T, S_Tv, S_v, S_mx, S_my,
        S_p, S_q."""
        self._usable_since_s = math.inf
        self.estimate = PayloadEstimate(
            prior_kg, math.inf, prior_cg_frd_m, (math.inf, math.inf), False, 0
        )

    # -- configuration (parameter changes, a new belief)
    def configure(
        self,
        tau_s: float,
        sigma_converged_kg: float,
        k_fz: float,
        k_fa_xy: tuple[float, float],
        inertia_rows_xy: tuple[tuple[float, float, float], tuple[float, float, float]],
        omega_lo_rad_s: float,
        omega_hi_rad_s: float,
    ) -> None:
        """Tuning (PLD_EST_TAU, PLD_EST_SIG), the drag the controllers cancel and the believed
        inertia's roll and pitch rows (for I dw); the rotor bounds of the saturation test."""
        lam = 1.0 - WINDOW_S / tau_s
        self._lam = self.mass.lam = self.cg_x.lam = self.cg_y.lam = lam
        self._sig_conv = sigma_converged_kg
        self._k_fz = k_fz
        self._k_fa = k_fa_xy
        self._inertia = inertia_rows_xy
        self._omega_lo = omega_lo_rad_s
        self._omega_hi = omega_hi_rad_s

    # -- the fast loop
    def interrupt(self) -> None:
        """This tick is unusable (on the ground, transforming, not flying): drop the window."""
        self._prev = None
        self._w = None
        self._usable_since_s = math.inf

    def step(
        self,
        t_s: float,
        omegas: tuple[float, float, float, float],
        quat_wxyz: tuple[float, float, float, float],
        vel_d_m_s: float,
        omega_frd: tuple[float, float, float],
    ) -> bool:
        """Feed one flying tick; True when a window closed and the estimate changed.

        ``omegas`` are the measured rotor speeds, which the plant applied over the interval that
        ends now; ``quat_wxyz`` and ``vel_d_m_s`` come from the estimate source."""
        w1, w2, w3, w4 = omegas
        lo = self._omega_lo + SATURATION_MARGIN_RAD_S
        hi = self._omega_hi - SATURATION_MARGIN_RAD_S
        _, qx, qy, _ = quat_wxyz
        r22 = 1.0 - 2.0 * (qx * qx + qy * qy)  # cos(roll) cos(pitch) of a unit quaternion
        if (
            not (lo < w1 < hi and lo < w2 < hi and lo < w3 < hi and lo < w4 < hi)
            or not r22 > _COS_TILT_MAX
        ):
            self.interrupt()
            return False
        p, q, r = omega_frd
        prev = self._prev
        self._prev = (t_s, r22, vel_d_m_s, p, q, r)
        if prev is None:
            self._usable_since_s = t_s
            return False
        if t_s - self._usable_since_s < SETTLE_S:
            return False
        win = self._w
        if win is None:  # open a window at the previous tick's state
            self._w = [
                prev[0],
                prev[2],
                prev[3],
                prev[4],
                prev[5],
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ]
            win = self._w
        dt = t_s - prev[0]
        k_t = self._k_t
        t1, t2, t3, t4 = k_t * w1 * w1, k_t * w2 * w2, k_t * w3 * w3, k_t * w4 * w4
        thrust = t1 + t2 + t3 + t4
        win[5] += thrust * dt
        win[6] += thrust * 0.5 * (r22 + prev[1]) * dt
        win[7] += 0.5 * (vel_d_m_s + prev[2]) * dt
        win[8] += (t3 - t1) * dt
        win[9] += (t2 - t4) * dt
        win[10] += 0.5 * (p + prev[3]) * dt
        win[11] += 0.5 * (q + prev[4]) * dt
        if t_s - win[0] < WINDOW_S - 1e-9:
            return False
        self._w = None
        return self._close(t_s - win[0], win, vel_d_m_s, p, q, r)

    def _close(
        self, span_s: float, win: list[float], vel_d: float, p: float, q: float, r: float
    ) -> bool:
        """Fuse one window into the three filters (docs/payload_estimation.md 2-3)."""
        lift = self._g * span_s - (vel_d - win[1])
        if not lift > 0.0 or not win[5] > 0.0:
            return False
        z_mass = (win[6] + self._k_fz * win[7]) / lift - self._m_robot
        dp, dq, dr = p - win[2], q - win[3], r - win[4]
        (ixx, ixy, ixz), (iyx, iyy, iyz) = self._inertia
        k_fax, k_fay = self._k_fa
        arm = self._arm_m
        x_c = (arm * win[9] - (iyx * dp + iyy * dq + iyz * dr) - k_fay * win[11]) / win[5]
        y_c = (arm * win[8] + (ixx * dp + ixy * dq + ixz * dr) + k_fax * win[10]) / win[5]
        changed = self.mass.update(z_mass)
        self.cg_x.update(x_c)
        self.cg_y.update(y_c)
        if changed:
            self.changes += 1
            theta = self.mass.theta
            self.mass.restart(theta)
            self.cg_x.restart(self.cg_x.theta)
            self.cg_y.restart(self.cg_y.theta)
        self.estimate = self._fuse()
        return True

    def _fuse(self) -> PayloadEstimate:
        """Vertical mass fused with the pitch balance's mass through the fit, if they agree."""
        mass, cx, cy = self.mass, self.cg_x, self.cg_y
        m_v, s_v = mass.theta, mass.sigma
        m, s = m_v, s_v
        if cx.n >= MIN_MASS_WINDOWS and mass.n >= MIN_MASS_WINDOWS:
            m_t, slope = self._fit.payload_and_slope(cx.theta)
            s_t = cx.sigma / slope
            # agree within 3 combined sigma (both finite): inverse-variance weighting
            if (m_t - m_v) ** 2 <= 9.0 * (s_v * s_v + s_t * s_t) and s_t > 0.0 and s_v > 0.0:
                wv, wt = 1.0 / (s_v * s_v), 1.0 / (s_t * s_t)
                m = (wv * m_v + wt * m_t) / (wv + wt)
                s = 1.0 / math.sqrt(wv + wt)
        m = min(max(m, PAYLOAD_MIN_KG), PAYLOAD_MAX_KG)
        converged = mass.n >= MIN_MASS_WINDOWS and s <= self._sig_conv
        return PayloadEstimate(m, s, (cx.theta, cy.theta), (cx.sigma, cy.sigma), converged, mass.n)


_COS_TILT_MAX = math.cos(TILT_MAX_RAD)
