# cython: language_level=3, binding=False, boundscheck=False, wraparound=False, cdivision=True
"""The typed kernel of ``FlightController.update``: the same equations in C doubles
(docs/performance.md 4).

Role: the compiled path's flight-control fast loop. ``FlightController.update`` in ``flight.py``
(with ``trajectory.py``'s segment sampling, ``control/altitude.py``, ``control/position.py``,
``control/integral.py``, ``control/attitude.py`` and ``mixer.py``) is the specification,
explained by docs/model.md 5 and read by the tests; this module performs the same floating-point
operations in the same order on C doubles, so its outputs are the spec's bit for bit (compiled
without fast-math and with ``-ffp-contract=off``; the libm functions are the ones ``math``
calls). Every function below names the Python function it mirrors; a change to one is a change
to both, and ``tests/unit/test_flight_typed.py`` compares them.

The kernel keeps no state of its own: every update reads the controller's state (reference
segments, tilt filters, integrators, h_r) from the ``FlightController`` and writes it back there,
so copies, pickling, resets, new limits, gains, masses and setpoints all go through the Python
object as before. What it caches is the C form of immutable inputs (a segment's coefficients,
the gains, the inertia, the mixer's columns, the limits), each keyed by the identity of the
object it was read from and holding a reference to it, so a new object is always re-read.

Only the per-update sampling of the reference segments is in C: planning a new segment (a new
target, a velocity change) happens once per setpoint change and stays in ``trajectory.py``.

Where Python would raise (``math.cos`` of an infinite angle, a division by a zero norm) or the
input is not what the firmware builds (an ``Estimate`` of plain float tuples), the kernel writes
nothing and runs the spec itself, which then behaves as the pure-Python path does.
"""

from libc.math cimport asin, atan2, copysign, cos, exp, fabs, isfinite, isinf, sin, sqrt
from cpython.tuple cimport PyTuple_GET_SIZE
from cpython.float cimport PyFloat_CheckExact

import math

from hgar_fc.firmware.control.attitude import MIN_COS_PITCH as _MIN_COS_PITCH
from hgar_fc.firmware.control.integral import (
    ALT_LIMIT_M_S2 as _ALT_LIMIT,
    ATT_LIMIT_RAD_S2 as _ATT_LIMIT,
    XY_LIMIT_M_S2 as _XY_LIMIT,
)
from hgar_fc.firmware.control.altitude import MIN_TILT_COSINE as _MIN_TILT_COSINE
from hgar_fc.firmware.control.position import MIN_LIFT_FRACTION as _MIN_LIFT_FRACTION
from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.trajectory import Quintic, VelocityRamp
from hgar_fc.frames import wrap_pi

cdef double PI = math.pi
cdef double MIN_COS_PITCH = _MIN_COS_PITCH
cdef double ALT_LIMIT = _ALT_LIMIT
cdef double ATT_LIMIT = _ATT_LIMIT
cdef double XY_LIMIT = _XY_LIMIT
cdef double MIN_TILT_COSINE = _MIN_TILT_COSINE
cdef double MIN_LIFT_FRACTION = _MIN_LIFT_FRACTION
cdef object _Estimate = Estimate
cdef object _Quintic = Quintic
cdef object _VelocityRamp = VelocityRamp
cdef object _wrap_pi = wrap_pi
cdef object _UNSET = object()
"""What the caches hold before their first read (None is a value: ``limits`` may be None)."""

cdef enum Kind:
    QUINTIC = 0
    RAMP = 1
    OTHER = 2


# ---------------------------------------------------------------------- trajectory.py


cdef class _Segment:
    """The C form of one reference segment (a ``Quintic`` or ``VelocityRamp``), re-read when the
    axis holds a different segment object."""

    cdef object src
    """The segment read (None before the first: a segment is never None)."""
    cdef Kind kind
    cdef double k[18]
    """Quintic._k: t0, T, 1/T, q0, c1..c5, d1..d5, e2..e5."""
    cdef double q0, q1, v0, v1, t0, duration

    cdef void load(self, object seg) except *:
        cdef int i
        if seg is self.src:
            return
        cls = type(seg)
        if cls is _Quintic:
            k = seg._k
            for i in range(18):
                self.k[i] = k[i]
            self.q0 = seg.q0
            self.q1 = seg.q1
            self.kind = QUINTIC
        elif cls is _VelocityRamp:
            self.q0 = seg.q0
            self.v0 = seg.v0
            self.v1 = seg.v1
            self.t0 = seg.t0_s
            self.duration = seg.duration_s
            self.kind = RAMP
        else:
            self.kind = OTHER
        self.src = seg

    cdef void sample(self, double t_s, double* out) except *:
        """Quintic.sample / VelocityRamp.sample: out = (q, q_dot, q_ddot)."""
        cdef double dt, tau, t2, dv, duration, s, sd
        cdef const double* k = self.k
        if self.kind == QUINTIC:
            dt = t_s - k[0]
            if dt < 0.0:
                out[0], out[1], out[2] = self.q0, 0.0, 0.0
            elif dt >= k[1]:
                out[0], out[1], out[2] = self.q1, 0.0, 0.0
            else:
                tau = dt * k[2]
                out[0] = k[3] + tau * (k[4] + tau * (k[5] + tau * (k[6] + tau * (k[7] + tau * k[8]))))
                out[1] = k[9] + tau * (k[10] + tau * (k[11] + tau * (k[12] + tau * k[13])))
                out[2] = k[14] + tau * (k[15] + tau * (k[16] + tau * k[17]))
        elif self.kind == RAMP:
            dt = t_s - self.t0
            if dt < 0.0:
                out[0], out[1], out[2] = self.q0, self.v0, 0.0
                return
            duration = self.duration
            dv = self.v1 - self.v0
            if dt >= duration:
                # max(duration, 0.0) keeps duration unless 0.0 > duration (NaN stays)
                out[0] = self.q0 + self.v0 * dt + dv * (dt - 0.5 * (0.0 if 0.0 > duration else duration))
                out[1], out[2] = self.v1, 0.0
                return
            tau = dt / duration
            t2 = tau * tau
            out[0] = self.q0 + self.v0 * dt + dv * duration * t2 * t2 * (2.5 + tau * (-3.0 + tau))
            s = t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
            sd = t2 * (30.0 + tau * (-60.0 + 30.0 * tau))
            out[1] = self.v0 + dv * s
            out[2] = dv * sd / duration
        else:
            q, q_d, q_dd = self.src.sample(t_s)
            out[0], out[1], out[2] = q, q_d, q_dd


cdef inline double _sample_yaw(_Segment seg, double t_s, double* out) except? -1.0:
    """PositionReference.sample / AttitudeReference.sample's yaw, wrapped to (-pi, pi]."""
    seg.sample(t_s, out)
    if out[0] > PI or out[0] <= -PI:
        out[0] = _wrap_pi(out[0])
    return out[0]


# ---------------------------------------------------------------------- control/*.py


cdef inline double _integrate(
    double state, double error, double ki, double dt_s, double limit
) noexcept:
    """integral.integrate."""
    cdef double s = state + error * dt_s
    if not s == s:
        return state
    cdef double bound = limit / ki
    return bound if s > bound else (-bound if s < -bound else s)


cdef inline double _altitude_thrust(
    double h_d, double h_d_dot, double h_d_ddot, double h_m, double h_rate, double roll,
    double pitch, double mass_kg, double kp, double kd, double k_fz, double g, double* u_h
) noexcept:
    """altitude.altitude_thrust: returns the thrust, ``u_h`` receives U_h."""
    u_h[0] = h_d_ddot + kp * (h_d - h_m) + kd * (h_d_dot - h_rate)
    cdef double c = cos(roll) * cos(pitch)
    if c < MIN_TILT_COSINE:
        c = MIN_TILT_COSINE
    return (mass_kg * (u_h[0] + g) + k_fz * h_rate) / c


cdef class _Filter:
    """A ``TiltFilter``'s state, read from and written back to the Python filter."""

    cdef double omega, dt_s, decay, q, q_dot
    cdef bint new_dt

    cdef void read(self, object f) except *:
        self.omega = f._omega
        self.dt_s = f._dt_s
        self.decay = f._decay
        self.q = f.q
        self.q_dot = f.q_dot

    cdef bint update(self, double target, double dt_s, double* out) noexcept:
        """position.TiltFilter.update on the read state; False where ``math.exp`` would raise."""
        cdef double w = self.omega, x0, c, x
        self.new_dt = dt_s != self.dt_s
        if self.new_dt:
            self.dt_s = dt_s
            self.decay = exp(-w * dt_s) if dt_s > 0.0 else 1.0
            if isinf(self.decay) and isfinite(-w * dt_s):  # OverflowError in math.exp
                return False
        if target != target:
            target = self.q
        if dt_s > 0.0:
            x0 = self.q - target
            c = self.q_dot + w * x0
            x = (x0 + c * dt_s) * self.decay
            self.q_dot = (self.q_dot - w * c * dt_s) * self.decay
            self.q = target + x
        x = self.q - target
        out[0], out[1], out[2] = self.q, self.q_dot, -w * (w * x + 2.0 * self.q_dot)
        return True

    cdef void write(self, object f, double dt_s) except *:
        if self.new_dt:
            f._dt_s = self.dt_s
            f._decay = self.decay
        if dt_s > 0.0:
            f.q = self.q
            f.q_dot = self.q_dot


cdef class FlightKernel:
    """``FlightController.update`` for one controller, in C doubles (see the module doc)."""

    cdef object _fc
    cdef object _spec
    cdef public unsigned long long updates
    """Updates this kernel computed itself."""
    cdef public unsigned long long handed_back
    """Updates it handed to the spec (an input outside what it handles)."""
    cdef _Segment _n, _e, _h, _yaw, _ah, _aroll, _apitch, _ayaw
    cdef _Filter _roll_f, _pitch_f
    # FlightGains
    cdef object _gains
    cdef double kp_att[3]
    cdef double kd_att[3]
    cdef double k_f[3]
    cdef double k_fa[3]
    cdef double kp_alt, kd_alt, kp_xy, kd_xy, ki_xy, ki_alt, ki_att
    # FlightController.mass / _inertia / limits / rotor / spin, Mixer columns
    cdef object _mass
    cdef double mass_kg
    cdef object _inertia
    cdef double inertia[9]
    cdef object _limits
    cdef double tilt
    cdef object _rotor
    cdef double omega_max, rotor_inertia
    cdef object _spin
    cdef double spin[4]
    cdef object _col_t, _col_x, _col_y, _col_z
    cdef double col_t[4]
    cdef double col_x[4]
    cdef double col_y[4]
    cdef double col_z[4]

    def __init__(self, fc, spec):
        """``spec``: the Python ``FlightController.update`` (unbound), run where this kernel
        does not apply."""
        self._fc = fc
        self._spec = spec
        self._n, self._e, self._h, self._yaw = _Segment(), _Segment(), _Segment(), _Segment()
        self._ah, self._aroll, self._apitch, self._ayaw = (
            _Segment(), _Segment(), _Segment(), _Segment()
        )
        self._roll_f, self._pitch_f = _Filter(), _Filter()
        self._gains = self._mass = self._inertia = self._limits = _UNSET
        self._rotor = self._spin = self._col_t = self._col_x = self._col_y = self._col_z = _UNSET

    # -- cached C forms of immutable inputs
    cdef void _read_gains(self, object gains) except *:
        cdef int i
        if gains is self._gains:
            return
        for i in range(3):
            self.kp_att[i] = gains.kp_att[i]
            self.kd_att[i] = gains.kd_att[i]
            self.k_f[i] = gains.k_f[i]
            self.k_fa[i] = gains.k_fa[i]
        self.kp_alt, self.kd_alt = gains.kp_alt, gains.kd_alt
        self.kp_xy, self.kd_xy = gains.kp_xy, gains.kd_xy
        self.ki_xy, self.ki_alt, self.ki_att = gains.ki_xy, gains.ki_alt, gains.ki_att
        self._gains = gains

    cdef void _read_config(self, object fc) except *:
        cdef int i, j
        mass = fc.mass
        if mass is not self._mass:
            self.mass_kg = mass.mass_kg
            self._mass = mass
        inertia = fc._inertia
        if inertia is not self._inertia:
            for i in range(3):
                row = inertia[i]
                for j in range(3):
                    self.inertia[3 * i + j] = row[j]
            self._inertia = inertia
        limits = fc.limits
        if limits is not self._limits:
            self.tilt = limits.tilt_rad if limits is not None else 0.5
            self._limits = limits
        rotor = fc.rotor
        if rotor is not self._rotor:
            self.omega_max = rotor.omega_max_rad_s
            self.rotor_inertia = rotor.rotor_inertia_kg_m2
            self._rotor = rotor
        spin = fc.spin
        if spin is not self._spin:
            for i in range(4):
                self.spin[i] = spin[i]
            self._spin = spin
        mixer = fc.mixer
        col_t, col_x, col_y, col_z = mixer._col_t, mixer._col_x, mixer._col_y, mixer._col_z
        if (
            col_t is not self._col_t
            or col_x is not self._col_x
            or col_y is not self._col_y
            or col_z is not self._col_z
        ):
            for i in range(4):
                self.col_t[i] = col_t[i]
                self.col_x[i] = col_x[i]
                self.col_y[i] = col_y[i]
                self.col_z[i] = col_z[i]
            self._col_t, self._col_x, self._col_y, self._col_z = col_t, col_x, col_y, col_z

    cdef object _run_spec(self, est, t_s, dt_s, gains, omega_lo_rad_s):
        self.handed_back += 1
        return self._spec(self._fc, est, t_s, dt_s, gains, omega_lo_rad_s)

    # -- the fast loop
    def update(self, est, t_s, dt_s, gains, omega_lo_rad_s):
        """FlightController.update: references -> thrust and torques -> rotor speeds [rad/s]."""
        cdef object fc = self._fc
        if type(est) is not _Estimate:
            return self._run_spec(est, t_s, dt_s, gains, omega_lo_rad_s)
        cdef tuple e = <tuple>est
        pos, vel, euler, omega = e[1], e[2], e[3], e[5]
        if not (
            type(pos) is tuple and PyTuple_GET_SIZE(pos) == 3
            and type(vel) is tuple and PyTuple_GET_SIZE(vel) == 3
            and type(euler) is tuple and PyTuple_GET_SIZE(euler) == 3
            and type(omega) is tuple and PyTuple_GET_SIZE(omega) == 3
        ):
            return self._run_spec(est, t_s, dt_s, gains, omega_lo_rad_s)
        pn_o, pe_o = (<tuple>pos)[0], (<tuple>pos)[1]
        yaw_o = (<tuple>euler)[2]
        if not (PyFloat_CheckExact(pn_o) and PyFloat_CheckExact(pe_o) and PyFloat_CheckExact(yaw_o)):
            return self._run_spec(est, t_s, dt_s, gains, omega_lo_rad_s)
        cdef double pn = pn_o, pe = pe_o, pd = (<tuple>pos)[2]
        cdef double vn = (<tuple>vel)[0], ve = (<tuple>vel)[1], vd = (<tuple>vel)[2]
        cdef double roll = (<tuple>euler)[0], pitch = (<tuple>euler)[1], yaw = yaw_o
        cdef double w[3]
        w[0], w[1], w[2] = (<tuple>omega)[0], (<tuple>omega)[1], (<tuple>omega)[2]
        if isinf(roll) or isinf(pitch) or isinf(yaw):  # math.cos/sin raise
            return self._run_spec(est, t_s, dt_s, gains, omega_lo_rad_s)
        cdef double t = t_s, dt = dt_s, omega_lo = omega_lo_rad_s
        self._read_gains(gains)
        self._read_config(fc)
        if fc._att_profile is not None:
            return self._attitude_profile(fc, est, pn_o, pe_o, yaw_o, pd, vd, roll, pitch, yaw, w, t, omega_lo)
        cdef double h_rate = -vd
        cdef double m = self.mass_kg, g = fc.g
        cdef double rn[3]
        cdef double re[3]
        cdef double rh[3]
        cdef double ry[3]
        ref = fc.ref
        self._n.load(ref._n)
        self._e.load(ref._e)
        self._h.load(ref._h)
        self._yaw.load(ref._yaw)
        self._n.sample(t, rn)
        self._e.sample(t, re)
        self._h.sample(t, rh)
        _sample_yaw(self._yaw, t, ry)
        cdef double h_dd = rh[2]
        cdef bint integrating = not e[8]
        cdef double i_h = 0.0, i_n = 0.0, i_e = 0.0, i_roll = 0.0, i_pitch = 0.0
        if self.ki_alt > 0.0:
            i_h = fc._i_h
            if integrating:
                i_h = _integrate(i_h, rh[0] + pd, self.ki_alt, dt, ALT_LIMIT)
            h_dd += self.ki_alt * i_h
        cdef double u_h
        cdef double thrust = _altitude_thrust(
            rh[0], rh[1], h_dd, -pd, h_rate, roll, pitch, m, self.kp_alt, self.kd_alt,
            self.k_f[2], g, &u_h,
        )
        cdef double roll_d, pitch_d, a_n, a_e, wn, we, ki
        cdef double gx, gy, gz, gz_min, cy, sy, norm, s, lim
        att_cmd = fc._att_cmd
        if att_cmd is None:
            # position.horizontal_accel
            a_n = rn[2] + self.kp_xy * (rn[0] - pn) + self.kd_xy * (rn[1] - vn)
            a_e = re[2] + self.kp_xy * (re[0] - pe) + self.kd_xy * (re[1] - ve)
            if self.ki_xy > 0.0:  # FlightController._xy_integral
                ki = self.ki_xy
                i_n, i_e = fc._i_n, fc._i_e
                if integrating:
                    i_n = _integrate(i_n, rn[0] - pn, ki, dt, XY_LIMIT)
                    i_e = _integrate(i_e, re[0] - pe, ki, dt, XY_LIMIT)
                a_n, a_e = a_n + ki * i_n, a_e + ki * i_e
            wind = e[10]
            wn, we = wind[0], wind[1]
            # position.tilt_from_accel
            gx = -(m * a_n + self.k_f[0] * (vn - wn))
            gy = -(m * a_e + self.k_f[1] * (ve - we))
            gz = m * (u_h + g) + self.k_f[2] * h_rate
            gz_min = MIN_LIFT_FRACTION * m * g
            if not gz >= gz_min:
                gz = gz_min
            cy, sy = cos(yaw), sin(yaw)
            norm = sqrt(gx * gx + gy * gy + gz * gz)
            if norm == 0.0:  # ZeroDivisionError in the spec
                return self._run_spec(est, t_s, dt_s, gains, omega_lo_rad_s)
            pitch_d = atan2(gx * cy + gy * sy, gz)
            s = (gx * sy - gy * cy) / norm
            roll_d = asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
            lim = self.tilt
            if roll_d > lim:
                roll_d = lim
            elif roll_d < -lim:
                roll_d = -lim
            if pitch_d > lim:
                pitch_d = lim
            elif pitch_d < -lim:
                pitch_d = -lim
        else:
            roll_d, pitch_d = att_cmd
        cdef double r_q[3]
        cdef double p_q[3]
        cdef _Filter rf = self._roll_f, pf = self._pitch_f
        roll_filter, pitch_filter = fc._roll_f, fc._pitch_f
        rf.read(roll_filter)
        pf.read(pitch_filter)
        if not (rf.update(roll_d, dt, r_q) and pf.update(pitch_d, dt, p_q)):
            return self._run_spec(est, t_s, dt_s, gains, omega_lo_rad_s)
        cdef double eta_dd[3]
        eta_dd[0], eta_dd[1], eta_dd[2] = r_q[2], p_q[2], ry[2]
        if self.ki_att > 0.0:
            ki = self.ki_att
            i_roll, i_pitch = fc._i_roll, fc._i_pitch
            if integrating:
                i_roll = _integrate(i_roll, r_q[0] - roll, ki, dt, ATT_LIMIT)
                i_pitch = _integrate(i_pitch, p_q[0] - pitch, ki, dt, ATT_LIMIT)
            eta_dd[0] += ki * i_roll
            eta_dd[1] += ki * i_pitch
        cdef double eta_d[3]
        cdef double eta_d_dot[3]
        cdef double eta[3]
        cdef double tau[3]
        eta_d[0], eta_d[1], eta_d[2] = r_q[0], p_q[0], ry[0]
        eta_d_dot[0], eta_d_dot[1], eta_d_dot[2] = r_q[1], p_q[1], ry[1]
        eta[0], eta[1], eta[2] = roll, pitch, yaw
        self._attitude_torque(eta_d, eta_d_dot, eta_dd, eta, w, fc._h_r, tau)
        # everything is computed: write the state back, in no particular order (nothing reads it)
        fc._last_point = (pn_o, pe_o, -pd, yaw_o)
        fc._last_euler = euler
        rf.write(roll_filter, dt)
        pf.write(pitch_filter, dt)
        if self.ki_alt > 0.0:
            fc._i_h = i_h
        if att_cmd is None and self.ki_xy > 0.0:
            fc._i_n, fc._i_e = i_n, i_e
        if self.ki_att > 0.0:
            fc._i_roll, fc._i_pitch = i_roll, i_pitch
        fc.ref_pos_ned_m = (rn[0], re[0], -rh[0])
        fc.ref_euler_rad = (r_q[0], p_q[0], ry[0])
        self.updates += 1
        return self._mix(fc, thrust, tau, omega_lo)

    cdef object _attitude_profile(
        self, object fc, object est, object pn_o, object pe_o, object yaw_o, double pd,
        double vd, double roll, double pitch, double yaw, double* w, double t, double omega_lo
    ):
        """FlightController._update_attitude_profile (reference mode (b))."""
        cdef double ah[3]
        cdef double ar[3]
        cdef double ap[3]
        cdef double ay[3]
        att_ref = fc.att_ref
        self._ah.load(att_ref._h)
        self._aroll.load(att_ref._roll)
        self._apitch.load(att_ref._pitch)
        self._ayaw.load(att_ref._yaw)
        self._ah.sample(t, ah)
        self._aroll.sample(t, ar)
        self._apitch.sample(t, ap)
        _sample_yaw(self._ayaw, t, ay)
        cdef double u_h
        cdef double thrust = _altitude_thrust(
            ah[0], ah[1], ah[2], -pd, -vd, roll, pitch, self.mass_kg, self.kp_alt, self.kd_alt,
            self.k_f[2], fc.g, &u_h,
        )
        cdef double eta_d[3]
        cdef double eta_d_dot[3]
        cdef double eta_dd[3]
        cdef double eta[3]
        cdef double tau[3]
        eta_d[0], eta_d[1], eta_d[2] = ar[0], ap[0], ay[0]
        eta_d_dot[0], eta_d_dot[1], eta_d_dot[2] = ar[1], ap[1], ay[1]
        eta_dd[0], eta_dd[1], eta_dd[2] = ar[2], ap[2], ay[2]
        eta[0], eta[1], eta[2] = roll, pitch, yaw
        self._attitude_torque(eta_d, eta_d_dot, eta_dd, eta, w, fc._h_r, tau)
        fc._last_point = (pn_o, pe_o, -pd, yaw_o)
        fc._last_euler = (<tuple>est)[3]
        fc.ref_pos_ned_m = (pn_o, pe_o, -ah[0])
        fc.ref_euler_rad = (ar[0], ap[0], ay[0])
        self.updates += 1
        return self._mix(fc, thrust, tau, omega_lo)

    cdef void _attitude_torque(
        self, const double* eta_d, const double* eta_d_dot, const double* eta_d_ddot,
        const double* eta, const double* omega, double h_r, double* tau
    ) except *:
        """attitude.attitude_torque."""
        cdef double roll = eta[0], pitch = eta[1], yaw = eta[2]
        cdef double p = omega[0], q = omega[1], r = omega[2]
        cdef double sr = sin(roll), cr = cos(roll)
        cdef double sp = sin(pitch), cp = cos(pitch)
        cdef double cp_w = cp if fabs(cp) >= MIN_COS_PITCH else copysign(MIN_COS_PITCH, cp)
        cdef double qr = sr * q + cr * r
        cdef double phd = p + sp / cp_w * qr
        cdef double thd = cr * q - sr * r
        cdef double psd = qr / cp_w
        cdef double e_yaw = eta_d[2] - yaw
        if e_yaw > PI or e_yaw <= -PI:
            e_yaw = _wrap_pi(e_yaw) if isfinite(e_yaw) else 0.0
        cdef double u_r = eta_d_ddot[0] + self.kp_att[0] * (eta_d[0] - roll) + self.kd_att[0] * (
            eta_d_dot[0] - phd
        )
        cdef double u_p = eta_d_ddot[1] + self.kp_att[1] * (eta_d[1] - pitch) + self.kd_att[1] * (
            eta_d_dot[1] - thd
        )
        cdef double u_y = eta_d_ddot[2] + self.kp_att[2] * e_yaw + self.kd_att[2] * (
            eta_d_dot[2] - psd
        )
        cdef double srcp = sr * cp
        cdef double crcp = cr * cp
        cdef double wd_x = u_r - sp * u_y - cp * thd * psd
        cdef double wd_y = (
            cr * u_p + srcp * u_y - sr * phd * thd + crcp * phd * psd - sr * sp * thd * psd
        )
        cdef double wd_z = (
            -sr * u_p + crcp * u_y - cr * phd * thd - srcp * phd * psd - cr * sp * thd * psd
        )
        cdef const double* i = self.inertia
        cdef double lx = i[0] * p + i[1] * q + i[2] * r
        cdef double ly = i[3] * p + i[4] * q + i[5] * r
        cdef double lz = i[6] * p + i[7] * q + i[8] * r
        tau[0] = i[0] * wd_x + i[1] * wd_y + i[2] * wd_z + (q * lz - r * ly) + q * h_r + self.k_fa[0] * p
        tau[1] = i[3] * wd_x + i[4] * wd_y + i[5] * wd_z + (r * lx - p * lz) - p * h_r + self.k_fa[1] * q
        tau[2] = i[6] * wd_x + i[7] * wd_y + i[8] * wd_z + (p * ly - q * lx) + self.k_fa[2] * r

    cdef object _mix(self, object fc, double thrust, const double* tau, double omega_lo):
        """FlightController._mix with Mixer.mix (yaw sacrificed first)."""
        cdef double tau_x = tau[0], tau_y = tau[1], tau_z = tau[2]
        cdef double lo, hi, alpha, v, x
        cdef double b[4]
        cdef double d[4]
        cdef double out[4]
        cdef int i
        if tau_z - tau_z != 0.0:
            tau_z = 0.0
        lo = omega_lo * omega_lo if omega_lo > 0.0 else 0.0
        hi = self.omega_max * self.omega_max
        if not hi >= lo:
            hi = lo
        for i in range(4):
            b[i] = self.col_t[i] * thrust + self.col_x[i] * tau_x + self.col_y[i] * tau_y
            d[i] = self.col_z[i] * tau_z
        alpha = 1.0
        for i in range(4):
            if not lo <= b[i] <= hi:
                alpha = 0.0
                break
            v = b[i] + d[i]
            if v > hi:
                x = (hi - b[i]) / d[i]
                if x < alpha:  # min(alpha, x): alpha unless x is smaller
                    alpha = x
            elif v < lo:
                x = (lo - b[i]) / d[i]
                if x < alpha:
                    alpha = x
        for i in range(4):
            v = b[i] + alpha * d[i]
            if not v >= lo:
                v = lo
            elif v > hi:
                v = hi
            out[i] = sqrt(v)
        omegas = (out[0], out[1], out[2], out[3])
        fc._h_r = self.rotor_inertia * (
            self.spin[0] * out[0] + self.spin[1] * out[1] + self.spin[2] * out[2]
            + self.spin[3] * out[3]
        )
        fc.last_omega_rad_s = omegas
        fc.thrust_n = thrust
        return omegas
