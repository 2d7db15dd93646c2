"""Reference trajectories: quintic segments, velocity ramps and the flight reference generators.

Role: turn a target (a point, a velocity, an attitude) into smooth references (q, q_dot, q_ddot)
that the control laws track with feedforward. Units SI; altitude h = -z [m]; angles in radians.

docs/model.md 5.1, the rest-to-rest quintic over duration T starting at t0:
    tau = clip((t - t0)/T, 0, 1),  s = 10 tau^3 - 15 tau^4 + 6 tau^5,  q = q0 + (q1 - q0) s
    peak |q_dot| = 1.875 |dq|/T at tau = 0.5, peak |q_ddot| = 5.774 |dq|/T^2 at tau = 0.211, 0.789
``Quintic`` also accepts an initial rate and acceleration (v0, a0): a new target given while the
reference moves then continues it with q, q_dot and q_ddot continuous (the classic quintic with
the boundary conditions (q0, v0, a0) -> (q1, 0, 0)); with v0 = a0 = 0 it is exactly 5.1.

Two reference modes (docs/model.md 5.1):
* ``PositionReference`` (a): north, east and altitude share one duration, so the path from rest is
  a straight line; yaw has its own duration from the authority rule of docs/model.md 3.5
  (T_yaw >= sqrt(5.774 |dpsi| / yaw_accel_max), 19 s for 90 deg at 0.025 rad/s^2).
* ``AttitudeReference`` (b): quintics for h, roll, pitch and yaw directly (paper Fig. 6, 10-12).
Both can also follow a commanded rate (``VelocityRamp``: the rate changes along the same smooth
s-curve, then stays constant) for stick and offboard velocity control.

``sample`` is on the 500 Hz path: segments precompute their polynomial coefficients.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from hgar_fc.frames import wrap_pi

QUINTIC_PEAK_RATE = 15.0 / 8.0
"""max of ds/dtau = 1.875, at tau = 0.5."""
QUINTIC_PEAK_ACCEL = 10.0 / math.sqrt(3.0)
"""max of |d2s/dtau2| = 5.7735, at tau = 0.5 -+ sqrt(3)/6."""
BRAKE_PEAK_ACCEL = 1.5
"""Peak |q_ddot| T / v0 of the stopping quintic (q0, v0, 0) -> (q0 + v0 T/2, 0, 0)."""

_DURATION_GROWTH = 1.15
_DURATION_ITERATIONS = 40
_CHECK_POINTS = 48
_LIMIT_SLACK = 1.0 + 1e-9
_MIN_MOVING_DURATION_S = 1e-3
"""Floor of a re-plan's duration when the reference moves but the distance is zero."""

Sample = tuple[float, float, float]
"""(q, q_dot, q_ddot) of one axis."""


@dataclass(frozen=True, slots=True)
class Quintic:
    """Quintic from (q0, v0, a0) at t0_s to (q1, 0, 0) at t0_s + duration_s; holds q1 after.

    Before t0_s it holds q0 (with zero rates). ``duration_s <= 0`` is a step to q1 at t0_s.
    """

    q0: float
    q1: float
    t0_s: float
    duration_s: float
    v0: float = 0.0
    a0: float = 0.0
    _k: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _before: Sample = field(init=False, repr=False, compare=False)
    _after: Sample = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        t = self.duration_s if self.duration_s > 0.0 else 0.0
        d = self.q1 - self.q0
        v = self.v0 * t
        a = self.a0 * t * t
        # q(tau) = q0 + v tau + a/2 tau^2 + c3 tau^3 + c4 tau^4 + c5 tau^5 with q, q', q'' at
        # tau = 1 equal to (q1, 0, 0).
        c1, c2 = v, 0.5 * a
        c3 = 10.0 * d - 6.0 * v - 1.5 * a
        c4 = -15.0 * d + 8.0 * v + 1.5 * a
        c5 = 6.0 * d - 3.0 * v - 0.5 * a
        inv_t = 1.0 / t if t > 0.0 else 0.0
        inv_t2 = inv_t * inv_t
        # Rate and acceleration polynomials in tau, already divided by T and T^2.
        k = (
            *(self.t0_s, t, inv_t, self.q0, c1, c2, c3, c4, c5),
            *(c1 * inv_t, 2.0 * c2 * inv_t, 3.0 * c3 * inv_t, 4.0 * c4 * inv_t, 5.0 * c5 * inv_t),
            *(2.0 * c2 * inv_t2, 6.0 * c3 * inv_t2, 12.0 * c4 * inv_t2, 20.0 * c5 * inv_t2),
        )
        object.__setattr__(self, "_k", k)
        object.__setattr__(self, "_before", (self.q0, 0.0, 0.0))
        object.__setattr__(self, "_after", (self.q1, 0.0, 0.0))

    @property
    def end_s(self) -> float:
        return self.t0_s + max(self.duration_s, 0.0)

    def sample(self, t_s: float) -> Sample:
        """(q, q_dot, q_ddot) at ``t_s``."""
        k = self._k
        dt = t_s - k[0]
        if dt < 0.0:
            return self._before
        if dt >= k[1]:
            return self._after
        _, _, inv_t, q0, c1, c2, c3, c4, c5, d1, d2, d3, d4, d5, e2, e3, e4, e5 = k
        tau = dt * inv_t
        return (
            q0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5)))),
            d1 + tau * (d2 + tau * (d3 + tau * (d4 + tau * d5))),
            e2 + tau * (e3 + tau * (e4 + tau * e5)),
        )


@dataclass(frozen=True, slots=True)
class VelocityRamp:
    """Rate moving from v0 to v1 along the quintic s-curve over duration_s, then constant v1.

    q(t) = q0 + v0 (t - t0) + (v1 - v0) T (2.5 tau^4 - 3 tau^5 + tau^6)   (the integral of s)
    for tau <= 1, and q continues at v1 afterwards. Peak |q_ddot| = 1.875 |v1 - v0| / T.
    """

    q0: float
    v0: float
    v1: float
    t0_s: float
    duration_s: float

    @property
    def end_s(self) -> float:
        return self.t0_s + max(self.duration_s, 0.0)

    def sample(self, t_s: float) -> Sample:
        dt = t_s - self.t0_s
        if dt < 0.0:
            return (self.q0, self.v0, 0.0)
        duration = self.duration_s
        dv = self.v1 - self.v0
        if dt >= duration:
            # 0.5 T dv: the integral of s over the ramp.
            return (self.q0 + self.v0 * dt + dv * (dt - 0.5 * max(duration, 0.0)), self.v1, 0.0)
        tau = dt / duration
        t2 = tau * tau
        q = self.q0 + self.v0 * dt + dv * duration * t2 * t2 * (2.5 + tau * (-3.0 + tau))
        s = t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
        sd = t2 * (30.0 + tau * (-60.0 + 30.0 * tau))
        return (q, self.v0 + dv * s, dv * sd / duration)


Segment = Quintic | VelocityRamp


def _limit_ok(value: float) -> bool:
    return value > 0.0 and value == value  # NaN-safe "positive"


def quintic_duration(delta: float, speed_max: float, accel_max: float, min_s: float = 0.0) -> float:
    """Smallest T with 1.875|d|/T <= v_max and 5.774|d|/T^2 <= a_max, and T >= min_s.

    A limit that is not positive (or NaN) is treated as absent, a NaN delta as zero, so bad input
    gives a finite duration instead of an exception.
    """
    d = abs(delta) if delta == delta else 0.0
    t = min_s if min_s == min_s and min_s > 0.0 else 0.0
    if d == 0.0:
        return t
    if _limit_ok(speed_max):
        t = max(t, QUINTIC_PEAK_RATE * d / speed_max)
    if _limit_ok(accel_max):
        t = max(t, math.sqrt(QUINTIC_PEAK_ACCEL * d / accel_max))
    return t


def yaw_duration(delta_rad: float, yaw_accel_max_rad_s2: float) -> float:
    """Yaw quintic duration of docs/model.md 3.5: T = sqrt(5.774 |dpsi| / yaw_accel_max)."""
    return quintic_duration(delta_rad, math.inf, yaw_accel_max_rad_s2)


def ramp_duration(delta_rate: float, accel_max: float) -> float:
    """Duration of a ``VelocityRamp`` changing the rate by ``delta_rate``: 1.875|dv|/a_max."""
    return quintic_duration(delta_rate, accel_max, math.inf)


@dataclass(frozen=True, slots=True)
class AxisGroup:
    """Axes that share one duration and one pair of limits on the magnitude of their vector.

    ``speed_max`` limits |(q_dot_i)| and ``accel_max`` limits |(q_ddot_i)| over the group's axes
    (for north and east: the horizontal speed and acceleration). ``speed_max_neg`` (if set) is the
    speed limit when the single-axis group moves towards negative q (descent for altitude).
    """

    speed_max: float
    accel_max: float
    speed_max_neg: float | None = None


def _group_limits(group: AxisGroup, deltas: tuple[float, ...]) -> tuple[float, float]:
    speed = group.speed_max
    if group.speed_max_neg is not None and len(deltas) == 1 and deltas[0] < 0.0:
        speed = group.speed_max_neg
    return speed, group.accel_max


def _peaks(segments: tuple[Quintic, ...]) -> tuple[float, float]:
    """Largest vector rate and acceleration magnitude of quintics sharing t0 and duration,
    sampled on a grid (the end point is at rest by construction)."""
    if not segments or segments[0].duration_s <= 0.0:
        return 0.0, 0.0
    t0, duration = segments[0].t0_s, segments[0].duration_s
    peak_v = peak_a = 0.0
    for k in range(_CHECK_POINTS):
        t = t0 + duration * k / _CHECK_POINTS
        v2 = a2 = 0.0
        for seg in segments:
            _, qd, qdd = seg.sample(t)
            v2 += qd * qd
            a2 += qdd * qdd
        peak_v = max(peak_v, v2)
        peak_a = max(peak_a, a2)
    return math.sqrt(peak_v), math.sqrt(peak_a)


def plan_quintics(
    starts: tuple[Sample, ...],
    targets: tuple[float, ...],
    t0_s: float,
    group: AxisGroup,
    min_s: float = 0.0,
) -> tuple[Quintic, ...]:
    """Quintics from each (q, q_dot, q_ddot) start to its target, sharing the shortest duration
    that keeps the group's vector rate and acceleration within its limits.

    From rest this is the closed form of ``quintic_duration`` on the vector distance (a straight
    path). With initial motion the duration grows until the sampled peaks fit; the rate limit is
    then max(speed_max, |v0|), since a reference already faster than the limit can only slow down.
    """
    deltas = tuple(q1 - s[0] for s, q1 in zip(starts, targets, strict=True))
    distance = math.sqrt(sum(d * d for d in deltas))
    speed_max, accel_max = _group_limits(group, deltas)
    duration = quintic_duration(distance, speed_max, accel_max, min_s)
    moving = any(s[1] != 0.0 or s[2] != 0.0 for s in starts)

    def build(t: float) -> tuple[Quintic, ...]:
        return tuple(
            Quintic(s[0], q1, t0_s, t, s[1], s[2]) for s, q1 in zip(starts, targets, strict=True)
        )

    segments = build(duration)
    if not moving:
        return segments
    v0 = math.sqrt(sum(s[1] * s[1] for s in starts))
    a0 = math.sqrt(sum(s[2] * s[2] for s in starts))
    speed_cap = max(speed_max, v0) if _limit_ok(speed_max) else math.inf
    accel_cap = max(accel_max, a0) if _limit_ok(accel_max) else math.inf
    if duration <= 0.0:
        duration = max(
            v0 / accel_max if _limit_ok(accel_max) else 0.0, min_s, _MIN_MOVING_DURATION_S
        )
        segments = build(duration)
    for _ in range(_DURATION_ITERATIONS):
        peak_v, peak_a = _peaks(segments)
        if peak_v <= speed_cap * _LIMIT_SLACK and peak_a <= accel_cap * _LIMIT_SLACK:
            break
        duration *= _DURATION_GROWTH
        segments = build(duration)
    return segments


def plan_brake(starts: tuple[Sample, ...], t0_s: float, accel_max: float) -> tuple[Quintic, ...]:
    """Quintics that bring moving axes to rest without reversing: (q, v, a) -> (q + v T/2, 0, 0).

    With a = 0 the rate falls monotonically ((1 - tau)^2 (1 + 2 tau) v0) with peak deceleration
    1.5 |v0| / T, so T = 1.5 |v0| / a_max; then it grows like ``plan_quintics`` if a != 0.
    """
    v0 = math.sqrt(sum(s[1] * s[1] for s in starts))
    if v0 == 0.0 and all(s[2] == 0.0 for s in starts):
        return tuple(Quintic(s[0], s[0], t0_s, 0.0) for s in starts)
    duration = BRAKE_PEAK_ACCEL * v0 / accel_max if _limit_ok(accel_max) else 0.0
    duration = max(duration, _MIN_MOVING_DURATION_S)
    segments: tuple[Quintic, ...] = ()
    for _ in range(_DURATION_ITERATIONS):
        segments = tuple(
            Quintic(s[0], s[0] + 0.5 * s[1] * duration, t0_s, duration, s[1], s[2]) for s in starts
        )
        _, peak_a = _peaks(segments)
        cap = max(accel_max, math.sqrt(sum(s[2] * s[2] for s in starts)))
        if not _limit_ok(accel_max) or peak_a <= cap * _LIMIT_SLACK:
            break
        duration *= _DURATION_GROWTH
    return segments


# --------------------------------------------------------------------------- mode (a)


@dataclass(frozen=True, slots=True)
class ReferenceLimits:
    """Limits the flight references respect (values come from the firmware parameters)."""

    speed_max_m_s: float
    """Horizontal speed [m/s]."""
    accel_max_m_s2: float
    """Horizontal acceleration [m/s^2]."""
    climb_speed_max_m_s: float
    descent_speed_max_m_s: float
    vert_accel_max_m_s2: float
    yaw_accel_max_rad_s2: float
    """Yaw reference acceleration, half the yaw authority (docs/model.md 3.5)."""
    yaw_rate_max_rad_s: float = math.inf


class PositionRef(NamedTuple):
    """Position-mode reference at one instant: north, east [m], altitude h = -z [m], yaw [rad],
    each with its first and second time derivative (``_d`` per s, ``_dd`` per s^2)."""

    n: float
    n_d: float
    n_dd: float
    e: float
    e_d: float
    e_dd: float
    h: float
    h_d: float
    h_dd: float
    yaw: float
    """Wrapped to (-pi, pi]."""
    yaw_d: float
    yaw_dd: float

    @property
    def north(self) -> Sample:
        return (self.n, self.n_d, self.n_dd)

    @property
    def east(self) -> Sample:
        return (self.e, self.e_d, self.e_dd)

    @property
    def altitude(self) -> Sample:
        return (self.h, self.h_d, self.h_dd)

    @property
    def heading(self) -> Sample:
        return (self.yaw, self.yaw_d, self.yaw_dd)


def _hold_segment(q: float, t_s: float) -> Quintic:
    return Quintic(q, q, t_s, 0.0)


class PositionReference:
    """Reference generator of position mode (a).

    ``reset`` puts the reference on a given state (e.g. the current estimate at mode entry);
    ``start`` begins new quintics from the current reference (q, q_dot, q_ddot all continuous)
    to a target; ``start_velocity`` ramps to commanded rates; ``hold`` brakes to the nearest stop.
    A None target component keeps that axis's current target.
    """

    def __init__(
        self,
        limits: ReferenceLimits,
        north_m: float = 0.0,
        east_m: float = 0.0,
        altitude_m: float = 0.0,
        yaw_rad: float = 0.0,
        t_s: float = 0.0,
    ) -> None:
        self.limits = limits
        self._n: Segment = _hold_segment(north_m, t_s)
        self._e: Segment = _hold_segment(east_m, t_s)
        self._h: Segment = _hold_segment(altitude_m, t_s)
        self._yaw: Segment = _hold_segment(yaw_rad, t_s)

    def set_limits(self, limits: ReferenceLimits) -> None:
        """New limits for the next ``start``/``hold`` (the running segments are kept)."""
        self.limits = limits

    def reset(
        self,
        t_s: float,
        north_m: float,
        east_m: float,
        altitude_m: float,
        yaw_rad: float,
        vel_ned_m_s: tuple[float, float, float] | None = None,
        yaw_rate_rad_s: float = 0.0,
    ) -> None:
        """Hold the given point (from the current state). With ``vel_ned_m_s`` the reference
        keeps that velocity instead (call ``hold`` or ``start`` next to shape it)."""
        if vel_ned_m_s is None:
            self._n = _hold_segment(north_m, t_s)
            self._e = _hold_segment(east_m, t_s)
            self._h = _hold_segment(altitude_m, t_s)
        else:
            vn, ve, vd = vel_ned_m_s
            self._n = VelocityRamp(north_m, vn, vn, t_s, 0.0)
            self._e = VelocityRamp(east_m, ve, ve, t_s, 0.0)
            self._h = VelocityRamp(altitude_m, -vd, -vd, t_s, 0.0)
        if yaw_rate_rad_s == 0.0:
            self._yaw = _hold_segment(wrap_pi(yaw_rad), t_s)
        else:
            self._yaw = VelocityRamp(wrap_pi(yaw_rad), yaw_rate_rad_s, yaw_rate_rad_s, t_s, 0.0)

    def start(
        self,
        t_s: float,
        north_m: float | None = None,
        east_m: float | None = None,
        altitude_m: float | None = None,
        yaw_rad: float | None = None,
        *,
        speed_max_m_s: float | None = None,
        min_duration_s: float = 0.0,
    ) -> float:
        """Begin quintics to a target; returns the time the last axis arrives [s].

        North, east and altitude share one duration (the largest any of the horizontal or
        vertical limits needs); yaw takes the shortest way round with its own duration.
        A None or non-finite component keeps that axis's current target;
        ``speed_max_m_s`` lowers the horizontal speed limit for this leg.
        """
        lim = self.limits
        n0, e0, h0 = self._n.sample(t_s), self._e.sample(t_s), self._h.sample(t_s)
        y0 = self._yaw.sample(t_s)
        tn = _pick(north_m, self.target_north_m)
        te = _pick(east_m, self.target_east_m)
        th = _pick(altitude_m, self.target_altitude_m)
        speed = lim.speed_max_m_s
        if speed_max_m_s is not None and _limit_ok(speed_max_m_s):
            speed = min(speed, speed_max_m_s)
        horizontal = plan_quintics(
            (n0, e0), (tn, te), t_s, AxisGroup(speed, lim.accel_max_m_s2), min_duration_s
        )
        (vertical,) = plan_quintics(
            (h0,),
            (th,),
            t_s,
            AxisGroup(lim.climb_speed_max_m_s, lim.vert_accel_max_m_s2, lim.descent_speed_max_m_s),
            min_duration_s,
        )
        shared = max(horizontal[0].duration_s, vertical.duration_s)
        # Re-plan with the shared duration: a longer T only lowers the peaks from rest, and the
        # moving case was already checked at its own T; sharing keeps the path straight.
        self._n = Quintic(n0[0], tn, t_s, shared, n0[1], n0[2])
        self._e = Quintic(e0[0], te, t_s, shared, e0[1], e0[2])
        self._h = Quintic(h0[0], th, t_s, shared, h0[1], h0[2])
        yaw_start = (wrap_pi(y0[0]), y0[1], y0[2])
        yaw_goal = _pick(yaw_rad, self.target_yaw_rad)
        yaw_target = yaw_start[0] + wrap_pi(yaw_goal - yaw_start[0])
        (self._yaw,) = plan_quintics(
            (yaw_start,),
            (yaw_target,),
            t_s,
            AxisGroup(lim.yaw_rate_max_rad_s, lim.yaw_accel_max_rad_s2),
        )
        return max(self._n.end_s, self._yaw.end_s)

    def start_velocity(
        self,
        t_s: float,
        vel_north_m_s: float,
        vel_east_m_s: float,
        climb_rate_m_s: float,
        yaw_rate_rad_s: float,
    ) -> None:
        """Ramp the reference rates to the commanded ones (clamped to the limits) and keep them.

        The horizontal pair shares one ramp duration (the velocity vector turns straight);
        altitude and yaw ramp on their own.
        """
        lim = self.limits
        vn, ve = _clamp_vector(vel_north_m_s, vel_east_m_s, lim.speed_max_m_s)
        climb = _clamp(climb_rate_m_s, -lim.descent_speed_max_m_s, lim.climb_speed_max_m_s)
        yaw_rate = _clamp(yaw_rate_rad_s, -lim.yaw_rate_max_rad_s, lim.yaw_rate_max_rad_s)
        n0, e0 = self._n.sample(t_s), self._e.sample(t_s)
        dv = math.hypot(vn - n0[1], ve - e0[1])
        t_h = ramp_duration(dv, lim.accel_max_m_s2)
        self._n = VelocityRamp(n0[0], n0[1], vn, t_s, t_h)
        self._e = VelocityRamp(e0[0], e0[1], ve, t_s, t_h)
        self._h = _ramp(self._h, t_s, climb, lim.vert_accel_max_m_s2)
        self._yaw = _ramp(self._yaw, t_s, yaw_rate, lim.yaw_accel_max_rad_s2, wrap=True)

    def hold(self, t_s: float) -> float:
        """Stop at the nearest point the limits allow; returns the time the reference is at rest."""
        lim = self.limits
        n0, e0, h0 = self._n.sample(t_s), self._e.sample(t_s), self._h.sample(t_s)
        y0 = self._yaw.sample(t_s)
        self._n, self._e = plan_brake((n0, e0), t_s, lim.accel_max_m_s2)
        (self._h,) = plan_brake((h0,), t_s, lim.vert_accel_max_m_s2)
        (self._yaw,) = plan_brake(((wrap_pi(y0[0]), y0[1], y0[2]),), t_s, lim.yaw_accel_max_rad_s2)
        return max(self._n.end_s, self._h.end_s, self._yaw.end_s)

    def sample(self, t_s: float) -> PositionRef:
        n, n_d, n_dd = self._n.sample(t_s)
        e, e_d, e_dd = self._e.sample(t_s)
        h, h_d, h_dd = self._h.sample(t_s)
        yaw, yaw_d, yaw_dd = self._yaw.sample(t_s)
        if yaw > math.pi or yaw <= -math.pi:
            yaw = wrap_pi(yaw)
        return PositionRef(n, n_d, n_dd, e, e_d, e_dd, h, h_d, h_dd, yaw, yaw_d, yaw_dd)

    def done(self, t_s: float) -> bool:
        """True when every axis has reached its target and rests (never for a velocity ramp
        with a non-zero final rate)."""
        return all(_at_rest(seg, t_s) for seg in (self._n, self._e, self._h, self._yaw))

    @property
    def end_s(self) -> float:
        """When the last running segment ends [s]."""
        return max(seg.end_s for seg in (self._n, self._e, self._h, self._yaw))

    @property
    def target_north_m(self) -> float:
        return _final(self._n)

    @property
    def target_east_m(self) -> float:
        return _final(self._e)

    @property
    def target_altitude_m(self) -> float:
        return _final(self._h)

    @property
    def target_yaw_rad(self) -> float:
        return wrap_pi(_final(self._yaw))


# --------------------------------------------------------------------------- mode (b)


@dataclass(frozen=True, slots=True)
class AttitudeRef:
    """Attitude-mode reference: altitude h [m] and (roll, pitch, yaw) [rad], with derivatives."""

    h: float
    h_d: float
    h_dd: float
    eta: tuple[float, float, float]
    """(roll, pitch, yaw), yaw wrapped to (-pi, pi]."""
    eta_d: tuple[float, float, float]
    eta_dd: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class AttitudeLimits:
    """Limits of attitude-mode references when no explicit duration is given."""

    climb_speed_max_m_s: float
    descent_speed_max_m_s: float
    vert_accel_max_m_s2: float
    tilt_max_rad: float
    """Roll and pitch targets are clamped to +-tilt_max."""
    tilt_rate_max_rad_s: float
    tilt_accel_max_rad_s2: float
    yaw_accel_max_rad_s2: float
    yaw_rate_max_rad_s: float = math.inf


class AttitudeReference:
    """Reference generator of attitude mode (b): quintics for h, roll, pitch and yaw.

    ``start`` with ``duration_s`` runs all four quintics over that time, as the paper's Fig. 6 and
    10-12 do; without it altitude, the tilt pair and yaw each take the shortest duration their
    limits allow. ``set_rates`` ramps the climb and yaw rates instead (stick control).
    """

    def __init__(
        self,
        limits: AttitudeLimits,
        altitude_m: float = 0.0,
        yaw_rad: float = 0.0,
        t_s: float = 0.0,
    ) -> None:
        self.limits = limits
        self._h: Segment = _hold_segment(altitude_m, t_s)
        self._roll: Segment = _hold_segment(0.0, t_s)
        self._pitch: Segment = _hold_segment(0.0, t_s)
        self._yaw: Segment = _hold_segment(yaw_rad, t_s)

    def set_limits(self, limits: AttitudeLimits) -> None:
        self.limits = limits

    def reset(
        self, t_s: float, altitude_m: float, roll_rad: float, pitch_rad: float, yaw_rad: float
    ) -> None:
        """Hold the given attitude and altitude (from the current state)."""
        self._h = _hold_segment(altitude_m, t_s)
        self._roll = _hold_segment(roll_rad, t_s)
        self._pitch = _hold_segment(pitch_rad, t_s)
        self._yaw = _hold_segment(wrap_pi(yaw_rad), t_s)

    def start(
        self,
        t_s: float,
        altitude_m: float | None = None,
        roll_rad: float | None = None,
        pitch_rad: float | None = None,
        yaw_rad: float | None = None,
        *,
        duration_s: float | None = None,
    ) -> float:
        """Begin quintics to the targets (None or non-finite keeps an axis's target); returns
        the end time. Roll and pitch targets are clamped to the tilt limit."""
        lim = self.limits
        tilt = lim.tilt_max_rad
        h0, r0, p0 = self._h.sample(t_s), self._roll.sample(t_s), self._pitch.sample(t_s)
        y0 = self._yaw.sample(t_s)
        th = _pick(altitude_m, _final(self._h))
        tr = _clamp(_pick(roll_rad, _final(self._roll)), -tilt, tilt)
        tp = _clamp(_pick(pitch_rad, _final(self._pitch)), -tilt, tilt)
        yaw_start = (wrap_pi(y0[0]), y0[1], y0[2])
        yaw_goal = _pick(yaw_rad, _final(self._yaw))
        ty = yaw_start[0] + wrap_pi(yaw_goal - yaw_start[0])
        if duration_s is not None:
            d = duration_s
            self._h = Quintic(h0[0], th, t_s, d, h0[1], h0[2])
            self._roll = Quintic(r0[0], tr, t_s, d, r0[1], r0[2])
            self._pitch = Quintic(p0[0], tp, t_s, d, p0[1], p0[2])
            self._yaw = Quintic(yaw_start[0], ty, t_s, d, yaw_start[1], yaw_start[2])
        else:
            (self._h,) = plan_quintics(
                (h0,),
                (th,),
                t_s,
                AxisGroup(
                    lim.climb_speed_max_m_s, lim.vert_accel_max_m_s2, lim.descent_speed_max_m_s
                ),
            )
            self._roll, self._pitch = plan_quintics(
                (r0, p0),
                (tr, tp),
                t_s,
                AxisGroup(lim.tilt_rate_max_rad_s, lim.tilt_accel_max_rad_s2),
            )
            (self._yaw,) = plan_quintics(
                (yaw_start,),
                (ty,),
                t_s,
                AxisGroup(lim.yaw_rate_max_rad_s, lim.yaw_accel_max_rad_s2),
            )
        return self.end_s

    def set_rates(self, t_s: float, climb_rate_m_s: float, yaw_rate_rad_s: float) -> None:
        """Ramp altitude and yaw to commanded rates (clamped to the limits) and keep them."""
        lim = self.limits
        climb = _clamp(climb_rate_m_s, -lim.descent_speed_max_m_s, lim.climb_speed_max_m_s)
        yaw_rate = _clamp(yaw_rate_rad_s, -lim.yaw_rate_max_rad_s, lim.yaw_rate_max_rad_s)
        self._h = _ramp(self._h, t_s, climb, lim.vert_accel_max_m_s2)
        self._yaw = _ramp(self._yaw, t_s, yaw_rate, lim.yaw_accel_max_rad_s2, wrap=True)

    def sample(self, t_s: float) -> AttitudeRef:
        h, h_d, h_dd = self._h.sample(t_s)
        r, r_d, r_dd = self._roll.sample(t_s)
        p, p_d, p_dd = self._pitch.sample(t_s)
        y, y_d, y_dd = self._yaw.sample(t_s)
        if y > math.pi or y <= -math.pi:
            y = wrap_pi(y)
        return AttitudeRef(h, h_d, h_dd, (r, p, y), (r_d, p_d, y_d), (r_dd, p_dd, y_dd))

    def done(self, t_s: float) -> bool:
        return all(_at_rest(seg, t_s) for seg in (self._h, self._roll, self._pitch, self._yaw))

    @property
    def end_s(self) -> float:
        return max(seg.end_s for seg in (self._h, self._roll, self._pitch, self._yaw))


# --------------------------------------------------------------------------- helpers


def _ramp(
    seg: Segment, t_s: float, rate: float, accel_max: float, wrap: bool = False
) -> VelocityRamp:
    """A ramp from where ``seg`` is at ``t_s`` (value and rate) to ``rate``, within ``accel_max``;
    ``wrap`` keeps an angle in (-pi, pi]."""
    q, q_d, _ = seg.sample(t_s)
    return VelocityRamp(
        wrap_pi(q) if wrap else q, q_d, rate, t_s, ramp_duration(rate - q_d, accel_max)
    )


def _final(seg: Segment) -> float:
    """Where a segment comes to rest (a velocity ramp: where it is when its rate reaches v1,
    the best "current target" when a position target follows a velocity command)."""
    if isinstance(seg, Quintic):
        return seg.q1
    return seg.sample(seg.end_s)[0]


def _at_rest(seg: Segment, t_s: float) -> bool:
    if isinstance(seg, Quintic):
        return t_s >= seg.end_s
    return seg.v1 == 0.0 and t_s >= seg.end_s


def _pick(value: float | None, current: float) -> float:
    """A target component: None or a non-finite value keeps the current target."""
    if value is None or not math.isfinite(value):
        return current
    return value


def _clamp(value: float, lo: float, hi: float) -> float:
    if not value == value:  # NaN: command nothing rather than propagate it
        return 0.0
    return lo if value < lo else (hi if value > hi else value)


def _clamp_vector(x: float, y: float, limit: float) -> tuple[float, float]:
    if not (x == x and y == y):
        return 0.0, 0.0
    norm = math.hypot(x, y)
    if _limit_ok(limit) and norm > limit:
        scale = limit / norm
        return x * scale, y * scale
    return x, y
