# cython: language_level=3, binding=False, boundscheck=False, wraparound=False, cdivision=True
"""The typed kernel of ``Sensors.sample``: the same readings in C doubles (docs/performance.md 4).

Role: the compiled path's sensor sampling. ``Sensors.sample`` in ``sensors.py`` is the
specification; this module performs its floating-point operations in the same order on C
doubles (the rules of ``plant_typed.pyx``: no fast-math, ``-ffp-contract=off``, the libm calls
``math`` makes, Python's ``round`` half to even), so each ``SensorFrame`` is the Python one bit
for bit. What keeps state between samples stays in the spec's own methods, called from here:
the GPS receiver (``Sensors._gps_fix``: history, latency, fix epochs) and the battery monitor
(``Sensors._battery``: the stuck reading) in every case but a healthy pack's, whose reading
(and the clearing of a stuck one) is built here, since it is every sample's; the noise is
drawn from the same generator, in the same call, as in the spec. The frozen frame types are
built by setting their slots directly (the way their generated ``__init__`` does, without the
Python frames).

Every part below names the Python code it mirrors; a change to one is a change to both, and
``tests/unit/test_sensors_typed.py`` compares the two.
"""

from libc.math cimport asin, atan2, fabs, isfinite, pow, round
from cpython.object cimport PyObject_GenericSetAttr

import builtins
import dataclasses
import math
import sys

from hgar_fc.interfaces import (
    ArmSample,
    BaroSample,
    BatterySample,
    IdealState,
    ImuSample,
    MagSample,
    SensorFrame,
    WheelSample,
)
from hgar_fc.sim.params import BatteryFault

_spec = sys.modules["hgar_fc.sim.sensors"]  # imported by it, so not yet an attribute of the package

cdef object _new = object.__new__
cdef double ISA_P0 = _spec.ISA_P0_PA
cdef double ISA_T0 = _spec.ISA_T0_K
cdef double ISA_L = _spec.ISA_LAPSE_K_M
cdef double ISA_EXP = _spec.ISA_EXPONENT
cdef double KELVIN = _spec._KELVIN_OFFSET
cdef double STEP = _spec.ENCODER_STEP_RAD
cdef int DRAWS = _spec._NOISE_DRAWS


def _names(cls) -> tuple:
    return tuple(f.name for f in dataclasses.fields(cls))


cdef tuple IMU = _names(ImuSample)
cdef tuple MAG = _names(MagSample)
cdef tuple BARO = _names(BaroSample)
cdef tuple ARMS = _names(ArmSample)
cdef tuple WHEELS = _names(WheelSample)
cdef tuple BATTERY = _names(BatterySample)
cdef object FAULT_NONE = BatteryFault.NONE
cdef tuple IDEAL = _names(IdealState)
cdef tuple FRAME = _names(SensorFrame)


cdef object _make(type cls, tuple names, tuple values):
    """``cls(*values)`` for a frozen slots dataclass without ``__post_init__``."""
    cdef Py_ssize_t i
    if len(values) != len(names):
        raise TypeError(f"{cls.__name__} takes {len(names)} values, got {len(values)}")
    obj = _new(cls)
    for i in range(len(names)):
        PyObject_GenericSetAttr(obj, names[i], values[i])
    return obj


cdef double PI = math.pi
cdef tuple _NAN3 = (math.nan, math.nan, math.nan)  # frames.quat_to_euler's


cdef tuple _quat_to_euler(double w, double x, double y, double z):
    """frames.quat_to_euler: the same operations in the same order."""
    cdef double ww = w * w, xx = x * x, yy = y * y, zz = z * z
    cdef double norm_sq = ww + xx + yy + zz
    if not norm_sq > 0.0:
        return _NAN3
    cdef double roll = atan2(2.0 * (w * x + y * z), ww - xx - yy + zz)
    cdef double sin_pitch = 2.0 * (w * y - x * z) / norm_sq
    cdef double pitch = asin(1.0 if sin_pitch > 1.0 else (-1.0 if sin_pitch < -1.0 else sin_pitch))
    cdef double yaw = atan2(2.0 * (w * z + x * y), ww + xx - yy - zz)
    if yaw <= -PI:
        yaw = PI
    return (roll, pitch, yaw)


cdef double _round_half_even(double x):
    """Python's ``round(x)`` of a finite float (CPython's float.__round__, ndigits None)."""
    cdef double r = round(x)
    if fabs(x - r) == 0.5:
        r = 2.0 * round(x / 2.0)
    return r


cdef object _isa_pressure(double alt):
    """sensors.isa_pressure_pa; a base <= 0 (above the troposphere, where Python's float power
    of a negative base is complex) goes to the spec."""
    cdef double base = 1.0 - ISA_L * alt / ISA_T0
    if not base > 0.0:
        return _spec.isa_pressure_pa(alt)
    return ISA_P0 * pow(base, ISA_EXP)


cdef class SensorKernel:
    """``Sensors.sample`` typed, for one ``Sensors`` (its configuration read when it changes)."""

    cdef object _sensors
    cdef object _cfg
    cdef object _rng
    cdef object _gps_fix
    cdef object _battery
    cdef object _fault
    cdef double alt0, f_n, f_e, f_d, gravity
    cdef double ab[3]
    cdef double gb[3]
    cdef double mb[3]
    cdef double odo[2]
    cdef double enc[4]
    cdef bint noise, gps_fail, ideal, manipulator_home
    cdef double a_n, a_b, g_n, g_b, m_n, m_b, baro_n, o_n, o_s, e_b

    def __init__(self, sensors):
        s = sensors
        self._sensors = s
        self._rng = s._rng
        self._gps_fix = s._gps_fix
        self._battery = s._battery
        self.alt0 = s._alt0_m
        self.f_n, self.f_e, self.f_d = s._field_ned_gauss
        self.gravity = s._gravity_m_s2
        self.ab[0], self.ab[1], self.ab[2] = s._acc_bias_unit
        self.gb[0], self.gb[1], self.gb[2] = s._gyro_bias_unit
        self.mb[0], self.mb[1], self.mb[2] = s._mag_bias_unit
        self.odo[0], self.odo[1] = s._odo_scale_unit
        self.enc[0], self.enc[1], self.enc[2], self.enc[3] = s._encoder_bias_unit
        self._cfg = None

    cdef _sync(self, cfg):
        """The configuration's values (``Sensors.reconfigure`` replaces the object)."""
        self._cfg = cfg
        self.noise = cfg.noise_enabled
        self.a_n, self.a_b = cfg.accel_noise_m_s2, cfg.accel_bias_m_s2
        self.g_n, self.g_b = cfg.gyro_noise_rad_s, cfg.gyro_bias_rad_s
        self.m_n, self.m_b = cfg.mag_noise_gauss, cfg.mag_bias_gauss
        self.baro_n = cfg.baro_noise_m
        self.o_n, self.o_s = cfg.odometry_noise_rad_s, cfg.odometry_scale_sigma
        self.e_b = cfg.encoder_bias_rad
        self.gps_fail = cfg.gps_fail
        self.ideal = cfg.ideal_enabled
        self.manipulator_home = not cfg.manipulator_fault
        self._fault = cfg.battery_fault

    def sample(self, state, t_us):
        """sensors.Sensors.sample (the same arguments and result)."""
        cfg = self._sensors._config
        if cfg is not self._cfg:
            self._sync(cfg)
        cdef double pz = state.pos_ned_m[2]
        vel = state.vel_ned_m_s
        sf = state.specific_force_frd_m_s2
        gyro = state.omega_frd_rad_s
        cdef double w, x, y, z
        w, x, y, z = state.quat_wxyz
        cdef double mn = self.f_n, me = self.f_e, md = self.f_d
        # R^T m: the rows of R^T are the body axes expressed in NED
        cdef double m0 = (
            (1.0 - 2.0 * (y * y + z * z)) * mn + 2.0 * (x * y + w * z) * me
            + 2.0 * (x * z - w * y) * md
        )
        cdef double m1 = (
            2.0 * (x * y - w * z) * mn + (1.0 - 2.0 * (x * x + z * z)) * me
            + 2.0 * (y * z + w * x) * md
        )
        cdef double m2 = (
            2.0 * (x * z + w * y) * mn + 2.0 * (y * z - w * x) * me
            + (1.0 - 2.0 * (x * x + y * y)) * md
        )
        cdef double baro_alt = self.alt0 - pz
        wheel_omega = state.wheel_omega_rad_s
        arm_angle = state.arm_angle_rad
        n = None
        cdef double s0, s1, s2, a0, a1, a2, a3, wl, wr
        if self.noise:
            n = self._rng.standard_normal(DRAWS).tolist()
            s0, s1, s2 = sf
            sf = (
                s0 + self.a_b * self.ab[0] + self.a_n * <double>n[0],
                s1 + self.a_b * self.ab[1] + self.a_n * <double>n[1],
                s2 + self.a_b * self.ab[2] + self.a_n * <double>n[2],
            )
            s0, s1, s2 = gyro
            gyro = (
                s0 + self.g_b * self.gb[0] + self.g_n * <double>n[3],
                s1 + self.g_b * self.gb[1] + self.g_n * <double>n[4],
                s2 + self.g_b * self.gb[2] + self.g_n * <double>n[5],
            )
            m0 = m0 + self.m_b * self.mb[0] + self.m_n * <double>n[13]
            m1 = m1 + self.m_b * self.mb[1] + self.m_n * <double>n[14]
            m2 = m2 + self.m_b * self.mb[2] + self.m_n * <double>n[15]
            baro_alt += self.baro_n * <double>n[12]
            wl, wr = wheel_omega
            wheel_omega = (
                wl * (1.0 + self.o_s * self.odo[0]) + self.o_n * <double>n[16],
                wr * (1.0 + self.o_s * self.odo[1]) + self.o_n * <double>n[17],
            )
            a0, a1, a2, a3 = arm_angle
            arm_angle = (
                self._encoder(a0, 0), self._encoder(a1, 1), self._encoder(a2, 2),
                self._encoder(a3, 3),
            )
        fix = self._gps_fix(state, t_us, n)
        if self.gps_fail:
            gps = _spec.no_fix_sample(fix.t_fix_us)  # the spec's own, one copy
        else:
            gps = fix
        ideal = None
        if self.ideal:
            euler = state._euler_rad  # PlantState.euler_rad, computed here in C at its first read
            if euler is None:
                euler = _quat_to_euler(w, x, y, z)
                PyObject_GenericSetAttr(state, "_euler_rad", euler)  # the frozen state's cache
            ideal = _make(
                IdealState, IDEAL,
                (state.pos_ned_m, vel, state.quat_wxyz, euler, state.omega_frd_rad_s),
            )
        if self._fault is FAULT_NONE:  # Sensors._battery's first branch
            spec = self._sensors
            if spec._stuck_battery is not None:
                spec._stuck_battery = None
            battery = _make(BatterySample, BATTERY, (
                state.voltage_v, state.current_a, state.consumed_ah, state.battery_soc
            ))
        else:
            battery = self._battery(state, self._fault)
        closed = state.gripper_closed
        return _make(SensorFrame, FRAME, (
            t_us,
            _make(ImuSample, IMU, (sf, gyro)),
            _make(MagSample, MAG, ((m0, m1, m2),)),
            gps,
            _make(BaroSample, BARO, (
                _isa_pressure(baro_alt), ISA_T0 - ISA_L * baro_alt - KELVIN, baro_alt
            )),
            _make(ArmSample, ARMS, (arm_angle, state.arm_rate_rad_s, state.arm_locked)),
            _make(WheelSample, WHEELS, (wheel_omega, state.wheel_angle_rad)),
            state.rotor_omega_rad_s,
            battery,
            closed,
            state.payload_kg * self.gravity if closed else 0.0,
            self.manipulator_home,
            state.landed,
            ideal,
        ))

    cdef double _encoder(self, double beta, int i) except? -1.0:
        """One arm of the 12-bit encoder reading: round((b + e_b u) / step) * step."""
        cdef double v = (beta + self.e_b * self.enc[i]) / STEP
        if not isfinite(v):
            builtins.round(v)  # raises for NaN and infinities, as the spec does
        # the spec multiplies the int that round returns, which has no -0: + 0.0 drops it
        return (_round_half_even(v) + 0.0) * STEP
