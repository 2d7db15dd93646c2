"""Flight controller: references, the paper's feedback-linearising loops and the mixer, per update.

Role: turn a flight setpoint (HoverAt, FlyVelocity, FlyAttitude) into four rotor speeds at 500 Hz.
The chain is docs/model.md 5: rest-to-rest quintic references (5.1) -> x/y PD outer loop and
corrected
nonholonomic mapping with the tilt reference filter (5.3) -> altitude feedback linearisation (5.2)
-> exact attitude feedback linearisation (5.4) -> mixer with yaw-last saturation (5.6).

Each new HoverAt target starts quintics from the current reference (``PositionReference``):
north/east/altitude share one duration (a straight path) set by the speed and acceleration limits,
yaw has its own from the yaw-authority rule of docs/model.md 3.5. Velocity setpoints ramp the
reference
rates. Attitude setpoints (Altitude mode) replace the position loop's tilt by the sticks' tilt.

Two paths (docs/performance.md 4): ``FlightController.update`` below is the specification of the
fast loop. On the compiled path a controller runs the typed kernel ``flight_typed.FlightKernel``
instead (``self.update`` is its ``update``): the same equations in C doubles, in the same
floating-point order, reading and writing the same controller state, so the same result bit for
bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hgar_fc.airframe import MassProperties, RotorConstants
from hgar_fc.firmware.control.altitude import altitude_thrust
from hgar_fc.firmware.control.attitude import attitude_torque
from hgar_fc.firmware.control.integral import (
    ALT_LIMIT_M_S2,
    ATT_LIMIT_RAD_S2,
    XY_LIMIT_M_S2,
    integrate,
)
from hgar_fc.firmware.control.position import TiltFilter, horizontal_accel, tilt_from_accel
from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.mixer import Mixer
from hgar_fc.firmware.setpoints import AttitudeTo, FlyAttitude, FlyVelocity, HoverAt
from hgar_fc.firmware.trajectory import (
    AttitudeLimits,
    AttitudeReference,
    PositionReference,
    ReferenceLimits,
)
from hgar_fc.interfaces import Quad, Vec3
from hgar_fc.typed_kernel import TypedKernelBound, find_typed_kernel

VELOCITY_REPLAN_M_S = 0.02
YAW_RATE_REPLAN_RAD_S = 0.002
"""Smallest change of a commanded velocity / yaw rate that re-plans the reference ramps."""

_typed_kernel = find_typed_kernel("hgar_fc.firmware.flight_typed")
"""The typed kernel of ``FlightController.update`` on the compiled path, None on the Python path."""

TILT_RATE_MAX_RAD_S = 1.0
TILT_ACCEL_MAX_RAD_S2 = 4.0
"""Limits of attitude-mode (b) quintics when no duration is given: far inside the roll/pitch
authority (about 70 rad/s^2, docs/model.md 3.5), so the tracking stays exact."""


@dataclass(frozen=True, slots=True)
class FlightLimits:
    """Reference limits, from parameters (MPC_*, HGAR_YAW_ACC_MAX, HGAR_TILT_MAX)."""

    speed_xy_m_s: float
    speed_up_m_s: float
    speed_down_m_s: float
    accel_xy_m_s2: float
    accel_z_m_s2: float
    yaw_accel_rad_s2: float
    tilt_rad: float


@dataclass(frozen=True, slots=True)
class FlightGains:
    """(Kp, Kd) per loop, and the drag the controller cancels (docs/model.md 3.3, 4.3)."""

    kp_att: Vec3
    kd_att: Vec3
    kp_alt: float
    kd_alt: float
    kp_xy: float
    kd_xy: float
    k_f: Vec3
    k_fa: Vec3
    ki_xy: float = 0.0
    ki_alt: float = 0.0
    ki_att: float = 0.0
    """Integral gains of the robust option (docs/payload_estimation.md 6); 0 is off."""


class FlightController(TypedKernelBound):
    """Stateful flight control chain; ``update`` is the 500 Hz fast loop."""

    _kernel_method = "update"

    def __init__(
        self,
        mass: MassProperties,
        rotor: RotorConstants,
        gravity_m_s2: float,
        spin: tuple[int, int, int, int],
    ) -> None:
        self.rotor = rotor
        self.g = gravity_m_s2
        self.spin = spin
        self.mixer = Mixer(mass, rotor)
        self.mass = mass
        self._inertia = mass.inertia_frd_kg_m2
        self._roll_f = TiltFilter()
        self._pitch_f = TiltFilter()
        self.limits: FlightLimits | None = None
        self.ref = PositionReference(ReferenceLimits(1.0, 1.0, 1.0, 1.0, 1.0, 0.025))
        self.att_ref = AttitudeReference(AttitudeLimits(1.0, 1.0, 1.0, 0.5, 1.0, 4.0, 0.025))
        self._att_profile: tuple[float, ...] | None = None
        """The AttitudeTo target being flown in reference mode (b), else None."""
        self._last_point = (0.0, 0.0, 0.0, 0.0)
        self._last_euler: Vec3 = (0.0, 0.0, 0.0)
        self._target: tuple[float, ...] | None = None
        self._velocity: tuple[float, float, float, float] | None = None
        self._att_cmd: tuple[float, float] | None = None
        self._h_r = 0.0
        self._ref_end_s = 0.0
        self._i_n = self._i_e = self._i_h = self._i_roll = self._i_pitch = 0.0
        """Integrator states of the robust option (docs/payload_estimation.md 6)."""
        self.last_omega_rad_s: Quad = (0.0, 0.0, 0.0, 0.0)
        self.ref_pos_ned_m: Vec3 = (0.0, 0.0, 0.0)
        self.ref_euler_rad: Vec3 = (0.0, 0.0, 0.0)
        self.thrust_n = 0.0
        self._bind_typed()

    def _new_kernel(self) -> Any:
        """On the compiled path ``update`` is the typed kernel's (``hgar_fc.typed_kernel``): it
        keeps no state of its own, everything it reads and writes is this object's."""
        if _typed_kernel is None:
            return None
        return _typed_kernel.FlightKernel(self, FlightController.update)

    # -- configuration
    def set_mass(self, mass: MassProperties) -> None:
        """The believed payload changed: re-derive inertia and rebuild the mixer
        (docs/model.md 5.6)."""
        self.mass = mass
        self._inertia = mass.inertia_frd_kg_m2
        self.mixer.rebuild(mass)

    def set_limits(self, limits: FlightLimits) -> None:
        self.limits = limits
        self.ref.set_limits(
            ReferenceLimits(
                speed_max_m_s=limits.speed_xy_m_s,
                accel_max_m_s2=limits.accel_xy_m_s2,
                climb_speed_max_m_s=limits.speed_up_m_s,
                descent_speed_max_m_s=limits.speed_down_m_s,
                vert_accel_max_m_s2=limits.accel_z_m_s2,
                yaw_accel_max_rad_s2=limits.yaw_accel_rad_s2,
            )
        )
        self.att_ref.set_limits(
            AttitudeLimits(
                climb_speed_max_m_s=limits.speed_up_m_s,
                descent_speed_max_m_s=limits.speed_down_m_s,
                vert_accel_max_m_s2=limits.accel_z_m_s2,
                tilt_max_rad=limits.tilt_rad,
                tilt_rate_max_rad_s=TILT_RATE_MAX_RAD_S,
                tilt_accel_max_rad_s2=TILT_ACCEL_MAX_RAD_S2,
                yaw_accel_max_rad_s2=limits.yaw_accel_rad_s2,
            )
        )

    def set_filter_bandwidth(self, omega_f_rad_s: float) -> None:
        """Tilt reference filter bandwidth (docs/model.md 5.3: 15 rad/s)."""
        self._roll_f.set_bandwidth(omega_f_rad_s)
        self._pitch_f.set_bandwidth(omega_f_rad_s)

    def reset_at(self, t_s: float, n: float, e: float, h: float, yaw: float) -> None:
        """Start holding exactly here (used when flight control starts from the ground)."""
        self.step_reference(t_s, n, e, h, yaw)
        self._roll_f.reset(0.0)
        self._pitch_f.reset(0.0)
        self._i_n = self._i_e = self._i_h = self._i_roll = self._i_pitch = 0.0

    # -- references
    def reference_done(self, t_s: float) -> bool:
        """True when the quintic references have reached their target and rest.

        Outside velocity control every segment is a quintic or a hold, so "done" is just the end
        time of the last one, cached when the reference is (re)started (a 500 Hz question).
        """
        return self._velocity is None and t_s >= self._ref_end_s

    def go_to(self, sp: HoverAt, t_s: float) -> None:
        """Start quintics from the current reference to ``sp`` when the target changes."""
        n, e, d = sp.pos_ned_m
        target = (n, e, -d, sp.yaw_rad, sp.speed_m_s, sp.min_duration_s)
        self._leave_attitude_profile(t_s)
        if target == self._target:
            return
        self._target = target
        self._velocity = None
        self._att_cmd = None
        self._ref_end_s = self.ref.start(
            t_s, n, e, -d, sp.yaw_rad, speed_max_m_s=sp.speed_m_s, min_duration_s=sp.min_duration_s
        )

    def step_reference(self, t_s: float, n: float, e: float, h: float, yaw: float) -> None:
        """Put the reference at a point at once (a step): the paper's initial-error runs."""
        self._att_profile = None
        self.ref.reset(t_s, n, e, h, yaw)
        self._ref_end_s = t_s
        self._target = None
        self._velocity = None
        self._att_cmd = None

    def fly_velocity(self, sp: FlyVelocity, t_s: float) -> None:
        """Ramp the reference rates to the commanded velocity when it changes."""
        vn, ve, vd = sp.vel_ned_m_s
        velocity = (vn, ve, -vd, sp.yaw_rate_rad_s)
        self._att_cmd = None
        self._leave_attitude_profile(t_s)
        if not self._velocity_changed(velocity):
            return
        self._velocity = velocity
        self._target = None
        self.ref.start_velocity(t_s, vn, ve, -vd, sp.yaw_rate_rad_s)

    def _velocity_changed(self, velocity: tuple[float, float, float, float]) -> bool:
        """Whether a commanded (vn, ve, climb, yaw rate) differs enough to re-plan the ramps.

        Each re-plan starts an s-curve ramp at zero acceleration, so re-planning on every small
        change (stick noise, a yaw-dependent rotation in the last digit) would keep the reference
        from ever accelerating; below these steps the running ramp is kept.
        """
        last = self._velocity
        if last is None:
            return True
        return (abs(velocity[0] - last[0]) > VELOCITY_REPLAN_M_S
                or abs(velocity[1] - last[1]) > VELOCITY_REPLAN_M_S
                or abs(velocity[2] - last[2]) > VELOCITY_REPLAN_M_S
                or abs(velocity[3] - last[3]) > YAW_RATE_REPLAN_RAD_S)  # fmt: skip

    def fly_attitude(self, sp: FlyAttitude, t_s: float) -> None:
        """Altitude mode: stick tilt replaces the position loop; climb and yaw rates ramp."""
        velocity = (0.0, 0.0, sp.climb_rate_m_s, sp.yaw_rate_rad_s)
        self._leave_attitude_profile(t_s)
        if self._velocity_changed(velocity):
            self._velocity = velocity
            self._target = None
            self.ref.start_velocity(t_s, 0.0, 0.0, sp.climb_rate_m_s, sp.yaw_rate_rad_s)
        tilt = self.limits.tilt_rad if self.limits else 0.5
        self._att_cmd = (max(-tilt, min(tilt, sp.roll_rad)), max(-tilt, min(tilt, sp.pitch_rad)))

    def attitude_to(self, sp: AttitudeTo, t_s: float) -> None:
        """Reference mode (b): new quintics for h, roll, pitch, yaw when the target changes."""
        target = (sp.altitude_m, sp.roll_rad, sp.pitch_rad, sp.yaw_rad, sp.duration_s)
        if target == self._att_profile:
            return
        if self._att_profile is None:
            _, _, h, _ = self._last_point
            roll, pitch, yaw = self._last_euler
            self.att_ref.reset(t_s, h, roll, pitch, yaw)
        self._att_profile = target
        self._target = None
        self._velocity = None
        self._att_cmd = None
        self._ref_end_s = self.att_ref.start(
            t_s, sp.altitude_m, sp.roll_rad, sp.pitch_rad, sp.yaw_rad, duration_s=sp.duration_s
        )

    def _leave_attitude_profile(self, t_s: float) -> None:
        """Back to position references: restart them from where the vehicle is."""
        if self._att_profile is not None:
            self._att_profile = None
            self._target = None
            self._velocity = None
            self.ref.reset(t_s, *self._last_point)
            self._roll_f.reset(self._last_euler[0])
            self._pitch_f.reset(self._last_euler[1])

    # -- the fast loop
    def update(
        self, est: Estimate, t_s: float, dt_s: float, gains: FlightGains, omega_lo_rad_s: float
    ) -> Quad:
        """One control update: references -> thrust and torques -> rotor speeds [rad/s]."""
        pn, pe, pd = est.pos_ned_m
        vn, ve, vd = est.vel_ned_m_s
        roll, pitch, yaw = est.euler_rad
        self._last_point = (pn, pe, -pd, yaw)
        self._last_euler = est.euler_rad
        if self._att_profile is not None:
            return self._update_attitude_profile(est, t_s, gains, omega_lo_rad_s)
        h_rate = -vd
        m = self.mass.mass_kg
        r = self.ref.sample(t_s)
        k_fx, k_fy, k_fz = gains.k_f
        h_dd = r.h_dd
        integrating = not est.on_ground  # no integration against the ground's reaction
        if gains.ki_alt > 0.0:
            if integrating:
                self._i_h = integrate(self._i_h, r.h + pd, gains.ki_alt, dt_s, ALT_LIMIT_M_S2)
            h_dd += gains.ki_alt * self._i_h
        thrust, u_h = altitude_thrust(
            r.h,
            r.h_d,
            h_dd,
            -pd,
            h_rate,
            roll,
            pitch,
            m,
            gains.kp_alt,
            gains.kd_alt,
            k_fz,
            self.g,
        )
        if self._att_cmd is None:
            a_n, a_e = horizontal_accel(r.north, r.east, pn, pe, vn, ve, gains.kp_xy, gains.kd_xy)
            if gains.ki_xy > 0.0:
                a_n, a_e = self._xy_integral(a_n, a_e, r.n - pn, r.e - pe, gains.ki_xy, dt_s,
                                             integrating)  # fmt: skip
            tilt = self.limits.tilt_rad if self.limits else 0.5
            wn, we, _ = est.wind_ned_m_s  # drag acts on the airspeed (0 on the truth source)
            roll_d, pitch_d = tilt_from_accel(
                a_n, a_e, u_h, vn - wn, ve - we, h_rate, yaw, m, k_fx, k_fy, k_fz, self.g, tilt
            )
        else:
            roll_d, pitch_d = self._att_cmd
        r_q = self._roll_f.update(roll_d, dt_s)
        p_q = self._pitch_f.update(pitch_d, dt_s)
        roll_dd, pitch_dd = r_q[2], p_q[2]
        if gains.ki_att > 0.0:
            ki = gains.ki_att
            if integrating:
                self._i_roll = integrate(self._i_roll, r_q[0] - roll, ki, dt_s, ATT_LIMIT_RAD_S2)
                self._i_pitch = integrate(self._i_pitch, p_q[0] - pitch, ki, dt_s, ATT_LIMIT_RAD_S2)
            roll_dd += ki * self._i_roll
            pitch_dd += ki * self._i_pitch
        tau = attitude_torque(
            (r_q[0], p_q[0], r.yaw),
            (r_q[1], p_q[1], r.yaw_d),
            (roll_dd, pitch_dd, r.yaw_dd),
            (roll, pitch, yaw),
            est.omega_frd_rad_s,
            self._inertia,
            self._h_r,
            gains.k_fa,
            gains.kp_att,
            gains.kd_att,
        )
        self.ref_pos_ned_m = (r.n, r.e, -r.h)
        self.ref_euler_rad = (r_q[0], p_q[0], r.yaw)
        return self._mix(thrust, tau, omega_lo_rad_s)

    def _xy_integral(
        self, a_n: float, a_e: float, e_n: float, e_e: float, ki: float, dt_s: float, on: bool
    ) -> tuple[float, float]:
        """(a_n, a_e) plus the north/east integral terms (docs/payload_estimation.md 6)."""
        if on:
            self._i_n = integrate(self._i_n, e_n, ki, dt_s, XY_LIMIT_M_S2)
            self._i_e = integrate(self._i_e, e_e, ki, dt_s, XY_LIMIT_M_S2)
        return a_n + ki * self._i_n, a_e + ki * self._i_e

    def _update_attitude_profile(
        self, est: Estimate, t_s: float, gains: FlightGains, omega_lo_rad_s: float
    ) -> Quad:
        """Reference mode (b): the attitude quintics feed the attitude law directly (no position
        loop, no tilt filter: the quintic is already smooth), the altitude quintic the thrust."""
        a = self.att_ref.sample(t_s)
        roll, pitch, _ = est.euler_rad
        thrust, _ = altitude_thrust(
            a.h, a.h_d, a.h_dd, -est.pos_ned_m[2], -est.vel_ned_m_s[2], roll, pitch,
            self.mass.mass_kg, gains.kp_alt, gains.kd_alt, gains.k_f[2], self.g,
        )  # fmt: skip
        tau = attitude_torque(
            a.eta, a.eta_d, a.eta_dd, est.euler_rad, est.omega_frd_rad_s, self._inertia,
            self._h_r, gains.k_fa, gains.kp_att, gains.kd_att,
        )  # fmt: skip
        n, e, _, _ = self._last_point
        self.ref_pos_ned_m = (n, e, -a.h)
        self.ref_euler_rad = a.eta
        return self._mix(thrust, tau, omega_lo_rad_s)

    def _mix(self, thrust: float, tau: Vec3, omega_lo_rad_s: float) -> Quad:
        """Mixer (docs/model.md 5.6), and the rotor momentum h_r the next attitude update uses."""
        omegas = self.mixer.mix(
            thrust, tau[0], tau[1], tau[2], omega_lo_rad_s, self.rotor.omega_max_rad_s
        )
        s = self.spin
        self._h_r = self.rotor.rotor_inertia_kg_m2 * (
            s[0] * omegas[0] + s[1] * omegas[1] + s[2] * omegas[2] + s[3] * omegas[3]
        )
        self.last_omega_rad_s = omegas
        self.thrust_n = thrust
        return omegas
