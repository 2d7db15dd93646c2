# cython: language_level=3, binding=False, boundscheck=False, wraparound=False, cdivision=True
"""The typed kernel of ``Plant.step``: the same equations in C doubles (docs/performance.md 4).

Role: the compiled path's plant step. ``Plant.step`` in ``plant.py`` (with ``rigid_body.py``,
``rotors.py``, ``arms.py``, ``contact.py``, ``battery.py``, ``wheels.py``, ``payload.py``) is
the specification, explained by docs/model.md and read by the tests; this module performs the
same floating-point operations in the same order on C doubles, so that its result is the
Python step's bit for bit (C double arithmetic is CPython float arithmetic when the order is the
same; the libm calls are the ones ``math`` makes; compiled without fast-math and with
``-ffp-contract=off``). C division does not raise: the divisors of the step are airframe
constants (non-zero by construction), configuration values checked when the plant is configured
(a zero one runs the spec itself, which raises) and the quaternion norm, checked where it is
used. The states the plant produces are finite; for a
state holding an infinity (where ``math.sin`` raises and C's returns NaN) the two paths differ.

Every function below names the Python function it mirrors; a change to one is a change to both,
and ``tests/unit/test_plant_typed.py`` compares the two over random states.

The state lives in flat C arrays inside the step (body 13, wrench 9, per-rotor 4); the frozen
``PlantState`` is read once at the start and built once at the end, by setting its slots
directly (``object.__setattr__``, the way its generated ``__init__`` does, without the Python
frames). Constants are copied from the ``Plant`` when it is built or reconfigured (``sync``)
and per payload value on first use (``_Payload``), from the same Python objects the spec uses.
"""

from libc.math cimport NAN, atan2, cos, exp, fabs, isfinite, remainder, sin, sqrt
from cpython.object cimport PyObject_GenericSetAttr

import math

from hgar_fc.sim.params import BatteryFault
from hgar_fc.sim.rigid_body import inverse_symmetric_3x3
from hgar_fc.sim.state import PlantState

cdef double PI = math.pi
cdef double TWO_PI = 2.0 * math.pi  # frames.TWO_PI
cdef double HALF_PI = 0.5 * math.pi  # arms._HALF_PI
cdef double INF = math.inf
cdef object _new = object.__new__
cdef int MAX_OCV_POINTS = 32


cdef class _Payload:
    """Every constant of one payload value: ``PayloadModels`` (body, rotors, ground) flattened."""

    cdef double mass_kg, inv_m, cfx, cfy, cfz, kax, kay, kaz
    cdef double kfx, kfy, kfz
    cdef double ixx, ixy, ixz, iyy, iyz, izz
    cdef double jxx, jxy, jxz, jyy, jyz, jzz
    cdef double kt, kd, ir, omega_max, rp, l1, xc, yc, zc
    cdef double ux[4]
    cdef double uy[4]
    cdef double spin[4]
    cdef double lax[4]
    cdef double lay[4]
    cdef double laz[4]
    cdef double lh[4]
    cdef double cg[3]
    # ground model
    cdef double g_mass, g_d, g_yc, g_iyaw, g_rw, g_track, g_tau_max, g_w_max, g_cv, g_cr, g_eff

    def __init__(self, models):
        cdef int i
        dyn = models.body
        mp = models.mass_props
        geom = models.rotors
        gm = models.ground
        # rigid_body._make_rk4
        self.mass_kg = dyn.mass_kg
        self.inv_m = 1.0 / mp.mass_kg
        k_f = dyn.drag_force_n_s_m
        self.kfx, self.kfy, self.kfz = k_f
        self.cfx, self.cfy, self.cfz = k_f[0] * self.inv_m, k_f[1] * self.inv_m, k_f[2] * self.inv_m
        self.kax, self.kay, self.kaz = dyn.drag_torque_n_m_s
        (self.ixx, self.ixy, self.ixz), (_, self.iyy, self.iyz), (_, _, self.izz) = (
            mp.inertia_frd_kg_m2
        )
        self.jxx, self.jxy, self.jxz, self.jyy, self.jyz, self.jzz = inverse_symmetric_3x3(
            mp.inertia_frd_kg_m2
        )
        # rotors.RotorGeometry
        self.kt, self.kd, self.ir = geom.k_t_n_s2, geom.k_d_n_m_s2, geom.rotor_inertia_kg_m2
        self.omega_max = geom.omega_max_rad_s
        self.rp, self.l1 = geom.pivot_radius_m, geom.l1_m
        self.xc, self.yc, self.zc = geom.cg_frd_m
        for i in range(4):
            self.ux[i], self.uy[i], self.spin[i] = geom.rotors[i]
            self.lax[i] = geom.level_rows[0][i]
            self.lay[i] = geom.level_rows[1][i]
            self.laz[i] = geom.level_rows[2][i]
            self.lh[i] = geom.level_rows[3][i]
        self.cg[0], self.cg[1], self.cg[2] = mp.cg_frd_m
        # wheels.GroundModel
        self.g_mass, self.g_d, self.g_yc = gm.mass_kg, gm.cg_ahead_m, gm.cg_right_m
        self.g_iyaw, self.g_rw, self.g_track = (
            gm.yaw_inertia_kg_m2, gm.wheel_radius_m, gm.track_width_m
        )
        self.g_tau_max, self.g_w_max = gm.wheel_torque_max_n_m, gm.wheel_speed_max_rad_s
        self.g_cv, self.g_cr, self.g_eff = (
            gm.damping_v_n_s_m, gm.damping_r_n_m_s, gm.wheel_drive_efficiency
        )


# ---------------------------------------------------------------------- rotors.py


cdef void _level_wrench(
    const double* w, const double* wd, _Payload m, double* out
) noexcept:
    """rotors.level_wrench."""
    cdef double q1 = w[0] * w[0], q2 = w[1] * w[1], q3 = w[2] * w[2], q4 = w[3] * w[3]
    out[0] = 0.0
    out[1] = 0.0
    out[2] = -m.kt * (q1 + q2 + q3 + q4)
    out[3] = m.lax[0] * q1 + m.lax[1] * q2 + m.lax[2] * q3 + m.lax[3] * q4
    out[4] = m.lay[0] * q1 + m.lay[1] * q2 + m.lay[2] * q3 + m.lay[3] * q4
    out[5] = m.laz[0] * q1 + m.laz[1] * q2 + m.laz[2] * q3 + m.laz[3] * q4 - (
        m.lh[0] * wd[0] + m.lh[1] * wd[1] + m.lh[2] * wd[2] + m.lh[3] * wd[3]
    )
    out[6] = 0.0
    out[7] = 0.0
    out[8] = m.lh[0] * w[0] + m.lh[1] * w[1] + m.lh[2] * w[2] + m.lh[3] * w[3]


cdef void _rotor_wrench(
    const double* w, const double* wd, const double* beta, _Payload m, double* out
) noexcept:
    """rotors.rotor_wrench with cos/sin of beta (Plant._wrench, tilted arms)."""
    cdef double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0
    cdef double hx = 0.0, hy = 0.0, hz = 0.0
    cdef double ux, uy, s, cb, sb, w2, thrust, dx, dy, dz, rad, rx, ry, rz, gx, gy, gz
    cdef double axial, spin
    cdef int i
    for i in range(4):
        ux, uy, s = m.ux[i], m.uy[i], m.spin[i]
        cb, sb = cos(beta[i]), sin(beta[i])
        w2 = w[i] * w[i]
        thrust = m.kt * w2
        dx, dy, dz = -ux * sb, -uy * sb, -cb
        rad = m.rp + m.l1 * cb
        rx, ry, rz = rad * ux - m.xc, rad * uy - m.yc, -m.l1 * sb - m.zc
        gx, gy, gz = thrust * dx, thrust * dy, thrust * dz
        fx += gx
        fy += gy
        fz += gz
        axial = s * (m.kd * w2 + m.ir * wd[i])
        tx += ry * gz - rz * gy + axial * dx
        ty += rz * gx - rx * gz + axial * dy
        tz += rx * gy - ry * gx + axial * dz
        spin = -m.ir * s * w[i]
        hx += spin * dx
        hy += spin * dy
        hz += spin * dz
    out[0], out[1], out[2], out[3], out[4], out[5] = fx, fy, fz, tx, ty, tz
    out[6], out[7], out[8] = hx, hy, hz


cdef inline bint _is_zero4(const double* b) noexcept:
    return b[0] == 0.0 and b[1] == 0.0 and b[2] == 0.0 and b[3] == 0.0


cdef inline bint _same4(const double* a, const double* b) noexcept:
    return a[0] == b[0] and a[1] == b[1] and a[2] == b[2] and a[3] == b[3]


cdef void _wrench(
    const double* w, const double* wd, const double* beta, _Payload m, double* out
) noexcept:
    """Plant._wrench."""
    if _is_zero4(beta):
        _level_wrench(w, wd, m, out)
    else:
        _rotor_wrench(w, wd, beta, m, out)


# ---------------------------------------------------------------------- rigid_body.py


cdef void _deriv(
    _Payload m, double g,
    double vx, double vy, double vz, double w, double x, double y, double z,
    double p, double q, double r, const double* wr, double wn, double we, double wd,
    double* out,
) noexcept:
    """rigid_body._make_rk4.deriv."""
    cdef double fx = wr[0], fy = wr[1], fz = wr[2], tx = wr[3], ty = wr[4], tz = wr[5]
    cdef double hx = wr[6], hy = wr[7], hz = wr[8]
    cdef double xx = x * x, yy = y * y, zz = z * z
    cdef double xy = x * y, xz = x * z, yz = y * z
    cdef double wx = w * x, wy = w * y, wz = w * z
    cdef double inv_m = m.inv_m
    cdef double ax = (
        (1.0 - 2.0 * (yy + zz)) * fx + 2.0 * (xy - wz) * fy + 2.0 * (xz + wy) * fz
    ) * inv_m
    cdef double ay = (
        2.0 * (xy + wz) * fx + (1.0 - 2.0 * (xx + zz)) * fy + 2.0 * (yz - wx) * fz
    ) * inv_m
    cdef double az = (
        2.0 * (xz - wy) * fx + 2.0 * (yz + wx) * fy + (1.0 - 2.0 * (xx + yy)) * fz
    ) * inv_m
    cdef double lx = m.ixx * p + m.ixy * q + m.ixz * r + hx
    cdef double ly = m.ixy * p + m.iyy * q + m.iyz * r + hy
    cdef double lz = m.ixz * p + m.iyz * q + m.izz * r + hz
    cdef double mx = tx - (q * lz - r * ly) - m.kax * p
    cdef double my = ty - (r * lx - p * lz) - m.kay * q
    cdef double mz = tz - (p * ly - q * lx) - m.kaz * r
    out[0] = ax - m.cfx * (vx - wn)
    out[1] = ay - m.cfy * (vy - we)
    out[2] = az + g - m.cfz * (vz - wd)
    out[3] = 0.5 * (-x * p - y * q - z * r)
    out[4] = 0.5 * (w * p + y * r - z * q)
    out[5] = 0.5 * (w * q - x * r + z * p)
    out[6] = 0.5 * (w * r + x * q - y * p)
    out[7] = m.jxx * mx + m.jxy * my + m.jxz * mz
    out[8] = m.jxy * mx + m.jyy * my + m.jyz * mz
    out[9] = m.jxz * mx + m.jyz * my + m.jzz * mz


cdef bint _rk4(
    _Payload m, double g, double* b, const double* w0, const double* wm, const double* w1,
    double dt, double wn, double we, double wd,
) noexcept:
    """rigid_body._make_rk4.rk4, in place on the 13-array ``b``; False (``b`` unchanged) where
    the quaternion's norm is 0 and Python's division raises."""
    cdef double px = b[0], py = b[1], pz = b[2], vx = b[3], vy = b[4], vz = b[5]
    cdef double qw = b[6], qx = b[7], qy = b[8], qz = b[9], p = b[10], q = b[11], r = b[12]
    cdef double k1[10]
    cdef double k2[10]
    cdef double k3[10]
    cdef double k4[10]
    cdef double h2 = 0.5 * dt
    _deriv(m, g, vx, vy, vz, qw, qx, qy, qz, p, q, r, w0, wn, we, wd, k1)
    cdef double vx2 = vx + h2 * k1[0], vy2 = vy + h2 * k1[1], vz2 = vz + h2 * k1[2]
    _deriv(
        m, g, vx2, vy2, vz2,
        qw + h2 * k1[3], qx + h2 * k1[4], qy + h2 * k1[5], qz + h2 * k1[6],
        p + h2 * k1[7], q + h2 * k1[8], r + h2 * k1[9], wm, wn, we, wd, k2,
    )
    cdef double vx3 = vx + h2 * k2[0], vy3 = vy + h2 * k2[1], vz3 = vz + h2 * k2[2]
    _deriv(
        m, g, vx3, vy3, vz3,
        qw + h2 * k2[3], qx + h2 * k2[4], qy + h2 * k2[5], qz + h2 * k2[6],
        p + h2 * k2[7], q + h2 * k2[8], r + h2 * k2[9], wm, wn, we, wd, k3,
    )
    cdef double vx4 = vx + dt * k3[0], vy4 = vy + dt * k3[1], vz4 = vz + dt * k3[2]
    _deriv(
        m, g, vx4, vy4, vz4,
        qw + dt * k3[3], qx + dt * k3[4], qy + dt * k3[5], qz + dt * k3[6],
        p + dt * k3[7], q + dt * k3[8], r + dt * k3[9], w1, wn, we, wd, k4,
    )
    cdef double h6 = dt / 6.0
    cdef double nw = qw + h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
    cdef double nx = qx + h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4])
    cdef double ny = qy + h6 * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5])
    cdef double nz = qz + h6 * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6])
    cdef double norm = sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    if norm == 0.0:
        return False
    cdef double inv_norm = 1.0 / norm
    b[0] = px + h6 * (vx + 2.0 * (vx2 + vx3) + vx4)
    b[1] = py + h6 * (vy + 2.0 * (vy2 + vy3) + vy4)
    b[2] = pz + h6 * (vz + 2.0 * (vz2 + vz3) + vz4)
    b[3] = vx + h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
    b[4] = vy + h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
    b[5] = vz + h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
    b[6] = nw * inv_norm
    b[7] = nx * inv_norm
    b[8] = ny * inv_norm
    b[9] = nz * inv_norm
    b[10] = p + h6 * (k1[7] + 2.0 * (k2[7] + k3[7]) + k4[7])
    b[11] = q + h6 * (k1[8] + 2.0 * (k2[8] + k3[8]) + k4[8])
    b[12] = r + h6 * (k1[9] + 2.0 * (k2[9] + k3[9]) + k4[9])
    return True


cdef void _specific_force(
    _Payload m, const double* b, const double* wr, double wn, double we, double wd, double* out
) noexcept:
    """rigid_body.BodyDynamics.specific_force_frd."""
    cdef double vx = b[3], vy = b[4], vz = b[5], w = b[6], x = b[7], y = b[8], z = b[9]
    cdef double dx = -m.kfx * (vx - wn), dy = -m.kfy * (vy - we), dz = -m.kfz * (vz - wd)
    cdef double bx = (1.0 - 2.0 * (y * y + z * z)) * dx + 2.0 * (x * y + w * z) * dy
    bx += 2.0 * (x * z - w * y) * dz
    cdef double by = 2.0 * (x * y - w * z) * dx + (1.0 - 2.0 * (x * x + z * z)) * dy
    by += 2.0 * (y * z + w * x) * dz
    cdef double bz = 2.0 * (x * z + w * y) * dx + 2.0 * (y * z - w * x) * dy
    bz += (1.0 - 2.0 * (x * x + y * y)) * dz
    cdef double inv_m = 1.0 / m.mass_kg
    out[0] = (wr[0] + bx) * inv_m
    out[1] = (wr[1] + by) * inv_m
    out[2] = (wr[2] + bz) * inv_m


# ---------------------------------------------------------------------- frames.py, contact.py


cdef double _wrap_pi(double a) noexcept:
    """frames.wrap_pi."""
    if not isfinite(a):
        return NAN
    cdef double wrapped = remainder(a, TWO_PI)
    if wrapped <= -PI:
        wrapped += TWO_PI
    return wrapped


cdef inline double _yaw_of_level_quat(double qw, double qz) noexcept:
    """frames.yaw_of_level_quat."""
    return _wrap_pi(2.0 * atan2(qz, qw))


cdef inline void _level_quat(double yaw, double* b) noexcept:
    """frames.level_quat into b[6:10]."""
    b[6] = cos(0.5 * yaw)
    b[7] = 0.0
    b[8] = 0.0
    b[9] = sin(0.5 * yaw)


cdef void _touchdown_body(double* b) noexcept:
    """contact.touchdown_body, in place."""
    cdef double yaw = atan2(
        2.0 * (b[6] * b[9] + b[7] * b[8]), 1.0 - 2.0 * (b[8] * b[8] + b[9] * b[9])
    )
    b[2] = 0.0
    b[3] = 0.0
    b[4] = 0.0
    b[5] = 0.0
    _level_quat(yaw, b)
    b[10] = 0.0
    b[11] = 0.0
    b[12] = 0.0


# ---------------------------------------------------------------------- wheels.py


cdef inline void _wheel_speeds(
    _Payload m, double v, double r, double* wl, double* wr
) noexcept:
    """wheels.GroundModel.wheel_speeds."""
    cdef double half = 0.5 * r * m.g_track
    wl[0] = (v + half) / m.g_rw
    wr[0] = (v - half) / m.g_rw


cdef inline void _accelerations(
    _Payload m, double v, double r, double force, double moment, double* dv, double* dr
) noexcept:
    """wheels.GroundModel.accelerations."""
    cdef double mass = m.g_mass, d = m.g_d
    dv[0] = d * r * r + (force - m.g_cv * v) / mass
    dr[0] = (moment - m.g_cr * r - mass * d * v * r) / m.g_iyaw


cdef inline double _max(double a, double b) noexcept:
    """Python's max(a, b): b only when b > a."""
    return b if b > a else a


cdef inline double _min(double a, double b) noexcept:
    """Python's min(a, b): b only when b < a."""
    return b if b < a else a


cdef void _ground_rk4(
    _Payload m, double* gs, double force, double moment, double dt
) noexcept:
    """wheels.GroundModel.step, in place on (x, y, psi, v, r, al, ar)."""
    cdef double x = gs[0], y = gs[1], psi = gs[2], v = gs[3], r = gs[4]
    cdef double rw = m.g_rw, half_b = 0.5 * m.g_track
    cdef double h2 = 0.5 * dt
    cdef double k1[5]
    cdef double k2[5]
    cdef double k3[5]
    cdef double k4[5]
    _ground_f(m, psi, v, r, force, moment, k1)
    _ground_f(m, psi + h2 * k1[2], v + h2 * k1[3], r + h2 * k1[4], force, moment, k2)
    _ground_f(m, psi + h2 * k2[2], v + h2 * k2[3], r + h2 * k2[4], force, moment, k3)
    _ground_f(m, psi + dt * k3[2], v + dt * k3[3], r + dt * k3[4], force, moment, k4)
    cdef double h6 = dt / 6.0
    cdef double nx = x + h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
    cdef double ny = y + h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
    cdef double npsi = psi + h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
    cdef double nv = v + h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
    cdef double nr = r + h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4])
    cdef double vs = h6 * (v + 2.0 * ((v + h2 * k1[3]) + (v + h2 * k2[3])) + (v + dt * k3[3]))
    cdef double rs = h6 * (r + 2.0 * ((r + h2 * k1[4]) + (r + h2 * k2[4])) + (r + dt * k3[4]))
    gs[5] += (vs + half_b * rs) / rw
    gs[6] += (vs - half_b * rs) / rw
    # GroundModel._limit_wheel_speeds
    cdef double w_max = m.g_w_max, wl, wr
    _wheel_speeds(m, nv, nr, &wl, &wr)
    if not (-w_max <= wl <= w_max and -w_max <= wr <= w_max):
        wl = _max(-w_max, _min(w_max, wl))
        wr = _max(-w_max, _min(w_max, wr))
        nv = 0.5 * rw * (wl + wr)
        nr = rw * (wl - wr) / m.g_track
    if npsi > PI:
        npsi -= 2.0 * PI
    elif npsi <= -PI:
        npsi += 2.0 * PI
    gs[0], gs[1], gs[2], gs[3], gs[4] = nx, ny, npsi, nv, nr


cdef inline void _ground_f(
    _Payload m, double psi, double v, double r, double force, double moment, double* out
) noexcept:
    """wheels.GroundModel.step.f."""
    cdef double dv, dr
    _accelerations(m, v, r, force, moment, &dv, &dr)
    out[0] = v * cos(psi)
    out[1] = v * sin(psi)
    out[2] = r
    out[3] = dv
    out[4] = dr


cdef double _applied_torque(_Payload m, double tau, double w) noexcept:
    """One wheel of wheels.GroundModel.applied_torques."""
    cdef double tau_max = m.g_tau_max, w_max = m.g_w_max
    if not isfinite(tau):
        tau = 0.0
    tau = tau_max if tau > tau_max else -tau_max if tau < -tau_max else tau
    if (w >= w_max and tau > 0.0) or (w <= -w_max and tau < 0.0):
        tau = 0.0
    return tau


# ---------------------------------------------------------------------- the step


cdef tuple _t3(const double* a):
    return (a[0], a[1], a[2])


cdef tuple _t4(const double* a):
    return (a[0], a[1], a[2], a[3])


cdef inline int _set(object obj, str name, object value) except -1:
    return PyObject_GenericSetAttr(obj, name, value)


cdef class PlantKernel:
    """``Plant.step`` typed, for one ``Plant`` (its configuration copied by ``sync``)."""

    cdef object _plant
    cdef object _spec
    cdef dict _payloads
    cdef bint _delegate
    # airframe, configuration
    cdef double g, hard_speed, cfg_payload, motor_tau, beta_lock_folded
    cdef int motor_fail, arm_jam
    cdef bint cut
    # arms.ArmModel
    cdef double arm_j, arm_mg, arm_l1, arm_lock, arm_tol
    # battery.BatteryModel
    cdef double cells, res, avionics, capacity, power_coeff
    cdef int n_ocv
    cdef double soc_pts[32]
    cdef double ocv_pts[32]

    def __init__(self, plant, spec):
        """``spec``: the Python ``Plant.step`` (unbound), run for a configuration the typed
        step does not take."""
        self._plant = plant
        self._spec = spec
        self.sync()

    def sync(self):
        """Copy the plant's configuration (``Plant.reconfigure`` calls it) and forget the
        per-payload constants (a new SIM_DRAG_EN rebuilds them)."""
        cdef int i
        plant = self._plant
        cfg = plant.config
        af = plant.airframe
        self._payloads = {}
        self.g = af.gravity_m_s2
        self.hard_speed = af.hard_landing_speed_m_s
        self.beta_lock_folded = af.arm.beta_lock_rad
        self.cfg_payload = cfg.payload_kg
        self.motor_tau = cfg.motor_tau_s
        # A configuration outside what the parameter table allows runs the spec itself, whatever
        # Python does with it: a fault index outside 0..4 (C arrays are not Python tuples), a
        # zero divisor (C division does not raise), an OCV curve that does not reach SOC 1.
        arm = plant.arm_model
        bat = plant.battery_model
        pack = bat.pack
        self._delegate = not (
            0 <= cfg.motor_fail <= 4
            and 0 <= cfg.arm_jam <= 4
            and arm.inertia_kg_m2 != 0.0
            and bat.capacity_ah != 0.0
            and pack.internal_resistance_ohm != 0.0
            and 0 < len(pack.soc_points) <= MAX_OCV_POINTS
            and pack.soc_points[len(pack.soc_points) - 1] >= 1.0
        )
        self.motor_fail = 0 if self._delegate else cfg.motor_fail
        self.arm_jam = 0 if self._delegate else cfg.arm_jam
        self.cut = cfg.battery_fault is BatteryFault.CUT
        self.arm_j, self.arm_mg, self.arm_l1 = arm.inertia_kg_m2, arm.gravity_moment_n_m, arm.l1_m
        self.arm_lock, self.arm_tol = arm.beta_lock_rad, arm.seat_tolerance_rad
        self.cells = pack.cells
        self.res = pack.internal_resistance_ohm
        self.avionics = pack.avionics_power_w
        self.capacity = bat.capacity_ah
        self.power_coeff = bat.rotor_power_coeff
        self.n_ocv = min(len(pack.soc_points), MAX_OCV_POINTS)
        for i in range(self.n_ocv):
            self.soc_pts[i] = pack.soc_points[i]
            self.ocv_pts[i] = pack.cell_ocv_points_v[i]

    cdef _Payload _models(self, double payload):
        found = self._payloads.get(payload)
        if found is None:
            found = _Payload(self._plant.models(payload))
            self._payloads[payload] = found
        return <_Payload>found

    # ------------------------------------------------------------------ arms.py

    cdef inline bint _seated(self, double beta) noexcept:
        """arms.ArmModel.seated."""
        return fabs(beta) <= self.arm_tol or fabs(beta - self.arm_lock) <= self.arm_tol

    cdef bint _step_arm(
        self, double beta, double rate, bint pin, double t0, double tm, double t1, double dt,
        double* out,
    ) noexcept:
        """arms.step_arm: out = (beta_end, rate_end, beta_mid); returns held."""
        if pin and self._seated(beta):
            out[0], out[1], out[2] = beta, 0.0, beta
            return True
        cdef double lever = self.arm_l1, mg = self.arm_mg, inv_j = 1.0 / self.arm_j
        cdef double h2 = 0.5 * dt
        cdef double a1 = (t0 * lever - mg * sin(HALF_PI - beta)) * inv_j
        cdef double r2 = rate + h2 * a1
        cdef double a2 = (tm * lever - mg * sin(HALF_PI - beta - h2 * rate)) * inv_j
        cdef double r3 = rate + h2 * a2
        cdef double a3 = (tm * lever - mg * sin(HALF_PI - beta - h2 * r2)) * inv_j
        cdef double r4 = rate + dt * a3
        cdef double a4 = (t1 * lever - mg * sin(HALF_PI - beta - dt * r3)) * inv_j
        cdef double h6 = dt / 6.0
        cdef double b1 = beta + h6 * (rate + 2.0 * (r2 + r3) + r4)
        cdef double v1 = rate + h6 * (a1 + 2.0 * (a2 + a3) + a4)
        cdef double hi = self.arm_lock
        if b1 < 0.0 or (b1 == 0.0 and v1 < 0.0):
            b1, v1 = 0.0, _max(v1, 0.0)
        elif b1 > hi or (b1 == hi and v1 > 0.0):
            b1, v1 = hi, _min(v1, 0.0)
        cdef bint held = pin and self._seated(b1)
        if held:
            v1 = 0.0
        cdef double bm = 0.5 * (beta + b1) + 0.125 * dt * (rate - v1)
        bm = 0.0 if bm < 0.0 else hi if bm > hi else bm
        out[0], out[1], out[2] = b1, v1, bm
        return held

    # ------------------------------------------------------------------ battery.py

    cdef double _ocv(self, double soc) noexcept:
        """battery.BatteryModel.open_circuit_voltage_v (bisect_left on the SOC points)."""
        cdef double s = 0.0 if soc < 0.0 else 1.0 if soc > 1.0 else soc
        cdef int i = 0
        while i < self.n_ocv and self.soc_pts[i] < s:
            i += 1
        if i == 0:
            return self.cells * self.ocv_pts[0]
        cdef double f = (s - self.soc_pts[i - 1]) / (self.soc_pts[i] - self.soc_pts[i - 1])
        return self.cells * (self.ocv_pts[i - 1] + f * (self.ocv_pts[i] - self.ocv_pts[i - 1]))

    # ------------------------------------------------------------------ Plant.step

    def step(self, state, cmd, dt_s=1e-3, wind_ned_m_s=(0.0, 0.0, 0.0)):
        """plant.Plant.step (the same signature, arguments and result)."""
        if not 0.0 < dt_s < INF:
            raise ValueError(f"dt_s must be a positive finite step, got {dt_s!r}")
        if self._delegate:
            return self._spec(self._plant, state, cmd, dt_s, wind_ned_m_s)
        return self._step(state, cmd, dt_s, wind_ned_m_s)

    cdef object _step(self, state, cmd, double dt_s, wind_ned_m_s):
        cdef double g = self.g
        cdef int i
        cdef double wn, we, wd
        wn, we, wd = wind_ned_m_s
        cdef double b[13]
        cdef double w0[4]
        cdef double wm[4]
        cdef double w1[4]
        cdef double d0[4]
        cdef double dm[4]
        cdef double d1[4]
        cdef double beta0[4]
        cdef double beta1[4]
        cdef double betam[4]
        cdef double rate0[4]
        cdef double rate1[4]
        cdef bint locked[4]
        cdef bint pin[4]
        cdef double wr0[9]
        cdef double wrm[9]
        cdef double wr1[9]
        cdef double sf[3]
        cdef double arm_out[3]
        cdef double old_cg[3]

        # 1. payload
        gripper = cmd.gripper_closed
        cdef double payload = self.cfg_payload if gripper else 0.0
        cdef _Payload m = self._models(payload)
        b[0], b[1], b[2] = state.pos_ned_m
        b[3], b[4], b[5] = state.vel_ned_m_s
        b[6], b[7], b[8], b[9] = state.quat_wxyz
        b[10], b[11], b[12] = state.omega_frd_rad_s
        cdef bint landed = state.landed
        cdef double state_payload = state.payload_kg
        cdef double dx, dy, dz, qw, qx, qy, qz, ex, ey, ez
        cdef _Payload old
        if payload != state_payload:  # payload.shifted_cg_position
            old = self._models(state_payload)
            dx = m.cg[0] - old.cg[0]
            dy = m.cg[1] - old.cg[1]
            dz = m.cg[2] - old.cg[2]
            qw, qx, qy, qz = b[6], b[7], b[8], b[9]
            ex = (
                (1.0 - 2.0 * (qy * qy + qz * qz)) * dx + 2.0 * (qx * qy - qw * qz) * dy
                + 2.0 * (qx * qz + qw * qy) * dz
            )
            ey = (
                2.0 * (qx * qy + qw * qz) * dx + (1.0 - 2.0 * (qx * qx + qz * qz)) * dy
                + 2.0 * (qy * qz - qw * qx) * dz
            )
            ez = (
                2.0 * (qx * qz - qw * qy) * dx + 2.0 * (qy * qz + qw * qx) * dy
                + (1.0 - 2.0 * (qx * qx + qy * qy)) * dz
            )
            b[0] = b[0] + ex
            b[1] = b[1] + ey
            b[2] = 0.0 if landed else b[2] + ez

        # 2. rotors at the RK4 nodes (rotors.clamp_commands, rotors.lag_nodes)
        cdef double c, wmax = m.omega_max
        cmd_w = cmd.rotor_omega_rad_s
        w1[0] = w1[1] = w1[2] = w1[3] = 0.0
        for i in range(len(cmd_w)):
            c = cmd_w[i]
            if c > 0.0:  # False for NaN and for negative commands
                if i >= 4:
                    raise IndexError("list assignment index out of range")
                w1[i] = c if c < wmax else wmax
        if self.motor_fail:
            w1[self.motor_fail - 1] = 0.0
        if self.cut:
            w1[0] = w1[1] = w1[2] = w1[3] = 0.0
        cdef bint lagged = self.motor_tau > 0.0
        cdef double em, e1, inv_tau
        if lagged:
            w0[0], w0[1], w0[2], w0[3] = state.rotor_omega_rad_s
            em = exp(-0.5 * dt_s / self.motor_tau)
            e1 = em * em
            inv_tau = 1.0 / self.motor_tau
            for i in range(4):
                c = w1[i]
                wm[i] = c + (w0[i] - c) * em
                w1[i] = c + (w0[i] - c) * e1
                d0[i] = (c - w0[i]) * inv_tau
                dm[i] = d0[i] * em
                d1[i] = d0[i] * e1
        else:
            for i in range(4):
                w0[i] = wm[i] = w1[i]
                d0[i] = dm[i] = d1[i] = 0.0
        cdef double kt = m.kt

        # 3. arms
        beta0[0], beta0[1], beta0[2], beta0[3] = state.arm_angle_rad
        pins = cmd.arm_lock_engaged
        cdef double fold = self.beta_lock_folded
        cdef bint all_pins = pins == (True, True, True, True)
        if all_pins and (
            _is_zero4(beta0)
            or (beta0[0] == fold and beta0[1] == fold and beta0[2] == fold and beta0[3] == fold)
        ):
            for i in range(4):
                beta1[i] = betam[i] = beta0[i]
                rate1[i] = 0.0
                locked[i] = True
        else:
            rate0[0], rate0[1], rate0[2], rate0[3] = state.arm_rate_rad_s
            pin[0], pin[1], pin[2], pin[3] = pins
            for i in range(4):
                locked[i] = self._step_arm(
                    beta0[i], rate0[i], pin[i],
                    kt * w0[i] * w0[i], kt * wm[i] * wm[i], kt * w1[i] * w1[i], dt_s, arm_out,
                )
                beta1[i], rate1[i], betam[i] = arm_out[0], arm_out[1], arm_out[2]
            if self.arm_jam:  # SIM_ARM_JAM: the hinge is stuck where it is
                i = self.arm_jam - 1
                beta1[i] = betam[i] = beta0[i]
                rate1[i] = 0.0
                locked[i] = pin[i] and self._seated(beta0[i])

        # 4. body
        _wrench(w0, d0, beta0, m, wr0)
        if not lagged and _same4(beta1, beta0) and _same4(betam, beta0):
            for i in range(9):
                wrm[i] = wr1[i] = wr0[i]
        else:
            _wrench(wm, dm, betam, m, wrm)
            _wrench(w1, d1, beta1, m, wr1)

        hard = state.hard_landing
        touchdown_speed = state.touchdown_speed_m_s
        wheel_angle = state.wheel_angle_rad
        cdef double wheel_power = 0.0, ground_v = 0.0, ground_r = 0.0
        wheel_omega = (0.0, 0.0)
        cdef double psi, v, r, vx, vy, cs, sn
        if landed and -wr0[2] > m.mass_kg * g:  # contact.lifts_off
            landed = False
            psi = _yaw_of_level_quat(b[6], b[9])
            r = state.ground_yaw_rate_rad_s
            v = state.ground_speed_m_s
            cs, sn = cos(psi), sin(psi)  # wheels.GroundModel.cg_velocity
            b[3] = v * cs - r * (sn * m.g_d + cs * m.g_yc)
            b[4] = v * sn + r * (cs * m.g_d - sn * m.g_yc)
            b[5] = 0.0
            b[10] = 0.0
            b[11] = 0.0
            b[12] = r
        if landed:
            if cmd.wheel_brake:
                b[3] = b[4] = b[5] = b[10] = b[11] = b[12] = 0.0
                sf[0], sf[1], sf[2] = 0.0, 0.0, -g
            else:
                wheel_angle, wheel_omega, wheel_power, ground_v, ground_r = self._ground_step(
                    state, cmd, m, b, wrm, dt_s, wn, we, m.kfx, sf
                )
        else:
            if not _rk4(m, g, b, wr0, wrm, wr1, dt_s, wn, we, wd):
                raise ZeroDivisionError("float division by zero")
            if b[2] >= 0.0 and b[5] > 0.0:  # contact.touches_down
                touchdown_speed = b[5]
                hard = hard or b[5] > self.hard_speed
                _touchdown_body(b)
                landed = True
                sf[0], sf[1], sf[2] = 0.0, 0.0, -g
            else:
                _specific_force(m, b, wr1, wn, we, wd, sf)

        # 5. battery (battery.BatteryModel.rotor_power_w, .step, .current_a)
        cdef double soc = state.battery_soc, consumed = state.consumed_ah
        cdef double voltage = 0.0, current = 0.0, total = 0.0, thrust, load, ocv, disc, charge
        if not self.cut:
            for i in range(4):
                thrust = kt * wm[i] * wm[i]
                total += thrust * sqrt(thrust)
            load = self.power_coeff * total + wheel_power
            ocv = self._ocv(soc)
            disc = ocv * ocv - 4.0 * self.res * (load + self.avionics)
            if disc > 0.0:
                current = (ocv - sqrt(disc)) / (2.0 * self.res)
            else:
                current = ocv / (2.0 * self.res)
            voltage = ocv - current * self.res
            charge = current * dt_s / 3600.0
            soc -= charge / self.capacity
            soc = soc if soc > 0.0 else 0.0
            consumed = consumed + charge

        out = _new(PlantState)
        _set(out, "t_s", state.t_s + dt_s)
        _set(out, "pos_ned_m", (b[0], b[1], b[2]))
        _set(out, "vel_ned_m_s", (b[3], b[4], b[5]))
        _set(out, "quat_wxyz", (b[6], b[7], b[8], b[9]))
        _set(out, "omega_frd_rad_s", (b[10], b[11], b[12]))
        _set(out, "rotor_omega_rad_s", _t4(w1))
        _set(out, "arm_angle_rad", _t4(beta1))
        _set(out, "arm_rate_rad_s", _t4(rate1))
        _set(out, "arm_locked", (locked[0], locked[1], locked[2], locked[3]))
        _set(out, "landed", landed)
        _set(out, "hard_landing", hard)
        _set(out, "touchdown_speed_m_s", touchdown_speed)
        _set(out, "ground_speed_m_s", ground_v)
        _set(out, "ground_yaw_rate_rad_s", ground_r)
        _set(out, "wheel_angle_rad", wheel_angle)
        _set(out, "wheel_omega_rad_s", wheel_omega)
        _set(out, "battery_soc", soc)
        _set(out, "consumed_ah", consumed)
        _set(out, "voltage_v", voltage)
        _set(out, "current_a", current)
        _set(out, "payload_kg", payload)
        _set(out, "gripper_closed", gripper)
        _set(out, "specific_force_frd_m_s2", _t3(sf))
        _set(out, "_euler_rad", None)  # the dataclass's default: its cache, empty until a read
        return out

    cdef tuple _ground_step(
        self, state, cmd, _Payload m, double* b, const double* wrench, double dt_s,
        double wn, double we, double k_fx, double* sf,
    ):
        """Plant._ground_step without the brake: b (pos in, body out) and sf (specific force)
        in place; returns (wheel_angle, wheel_omega, wheel_power, v1, r1)."""
        cdef double g = self.g
        cdef double psi = _yaw_of_level_quat(b[6], b[9])
        cdef double v = state.ground_speed_m_s, r = state.ground_yaw_rate_rad_s
        cdef double wl, wr, tau_l, tau_r, tq_l, tq_r
        tq_l, tq_r = (0.0, 0.0) if self.cut else cmd.wheel_torque_n_m
        _wheel_speeds(m, v, r, &wl, &wr)
        tau_l = _applied_torque(m, tq_l, wl)
        tau_r = _applied_torque(m, tq_r, wr)
        cdef double rw = m.g_rw
        cdef double force = (tau_l + tau_r) / rw
        cdef double moment = 0.5 * m.g_track * (tau_l - tau_r) / rw
        force += wrench[0]
        moment += wrench[5] + m.g_d * wrench[1] - m.g_yc * wrench[0]
        if wn or we:
            force += k_fx * (wn * cos(psi) + we * sin(psi))
        cdef double xc = m.g_d, yc = m.g_yc
        cdef double cs = cos(psi), sn = sin(psi)
        cdef double gs[7]
        gs[0] = b[0] - cs * xc + sn * yc  # axle_from_cg
        gs[1] = b[1] - sn * xc - cs * yc
        gs[2], gs[3], gs[4] = psi, v, r
        gs[5], gs[6] = state.wheel_angle_rad
        _ground_rk4(m, gs, force, moment, dt_s)
        psi = gs[2]
        cdef double v1 = gs[3], r1 = gs[4]
        cs, sn = cos(psi), sin(psi)
        b[0] = gs[0] + cs * xc - sn * yc  # cg_from_axle
        b[1] = gs[1] + sn * xc + cs * yc
        b[2] = 0.0
        b[3] = v1 * cs - r1 * (sn * xc + cs * yc)  # cg_velocity
        b[4] = v1 * sn + r1 * (cs * xc - sn * yc)
        b[5] = 0.0
        _level_quat(psi, b)
        b[10] = 0.0
        b[11] = 0.0
        b[12] = r1
        cdef double dv, dr
        _accelerations(m, v1, r1, force, moment, &dv, &dr)
        cdef double d = m.g_d
        sf[0] = dv - r1 * r1 * d
        sf[1] = v1 * r1 + dr * d
        sf[2] = -g
        # wheel_power_w at the mid-step speeds
        _wheel_speeds(m, 0.5 * (v + v1), 0.5 * (r + r1), &wl, &wr)
        cdef double power = (fabs(tau_l * wl) + fabs(tau_r * wr)) / m.g_eff
        _wheel_speeds(m, v1, r1, &wl, &wr)
        return ((gs[5], gs[6]), (wl, wr), power, v1, r1)
