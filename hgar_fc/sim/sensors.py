"""Sensor models: what the firmware can know about the true ``PlantState`` at one instant.

Role: ``Sensors.sample(state, t_us) -> SensorFrame`` (hgar_fc.interfaces). Frames and units are
those of the interfaces; the models are:

* IMU: specific force a - g in FRD at the CG (level at rest it reads (0, 0, -g)) and body rates;
* GPS: the flat-earth map of docs/model.md 1.4 about the origin (lat0, lon0, h0):
  lat = lat0 + deg(x / R_E), lon = lon0 + deg(y / (R_E cos lat0)), alt = h0 - z, R_E = 6378137 m,
  a new fix every 1/SIM_GPS_HZ describing the vehicle SIM_GPS_DELAY_MS earlier (held in between);
* magnetometer: the field of the home location (``hgar_fc.geomag``) in body axes, R^T m_NED;
* barometer: ISA troposphere, T = T0 - L h, p = p0 (T / T0)^(g0 M / (R L));
* arm encoders and lock switches, wheel odometry, ESC rotor speeds, battery monitor, gripper load
  cell (carried payload * g while closed), manipulator home switch, weight-on-wheels;
* the ground truth (``IdealState``) unless SIM_IDEAL_EN = 0.

Noise and turn-on biases are off by default (SIM_NOISE_EN). When on, white noise is drawn per
sample and the biases once at construction (as unit normals scaled by the current 1-sigma
parameters), all from the seeded ``numpy.random.Generator`` passed in, so a seed reproduces a run.
The biases are accelerometer, gyroscope and magnetometer offsets, a wheel odometry scale factor
per wheel and an arm encoder mounting offset per arm; with noise on, the arm encoders also read
in 12-bit steps (a magnetic absolute encoder such as the AS5600). The default values and the
parts they come from are in docs/estimator.md 2.
SIM_GPS_FAIL drops the fix (fix_type 0, no satellites, zero position and velocity); SIM_BAT_FAIL
off (and cut) makes the battery monitor read 0 V, 0 A and 0 % remaining, stuck freezes its
readings at the sample before the fault.

Two paths (docs/performance.md 4): this module is the specification. On the compiled path a
``Sensors`` samples with the typed kernel ``sensors_typed.SensorKernel`` instead (``self.sample``
is its ``sample``; it calls this class's ``_gps_fix`` and ``_battery``, which keep the state
between samples): the same readings bit for bit; ``Sensors.sample`` stays what the docs explain.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from hgar_fc.airframe import HGAR, Airframe
from hgar_fc.geomag import field_ned_gauss
from hgar_fc.interfaces import (
    ArmSample,
    BaroSample,
    BatterySample,
    GpsSample,
    IdealState,
    ImuSample,
    MagSample,
    SensorFrame,
    WheelSample,
)
from hgar_fc.sim.params import BatteryFault, PlantConfig
from hgar_fc.sim.state import PlantState
from hgar_fc.typed_kernel import TypedKernelBound, find_typed_kernel

EARTH_RADIUS_M = 6378137.0
"""Flat-earth map radius of docs/model.md 1.4 (WGS-84 equatorial radius)."""

ISA_P0_PA = 101325.0
ISA_T0_K = 288.15
ISA_LAPSE_K_M = 0.0065
_ISA_G0_M_S2 = 9.80665
_ISA_MOLAR_MASS_KG_MOL = 0.0289644
_ISA_GAS_CONSTANT_J_MOL_K = 8.31432  # the US Standard Atmosphere 1976 value
ISA_EXPONENT = _ISA_G0_M_S2 * _ISA_MOLAR_MASS_KG_MOL / (_ISA_GAS_CONSTANT_J_MOL_K * ISA_LAPSE_K_M)
"""g0 M / (R L) = 5.2559 of the ISA troposphere."""
_KELVIN_OFFSET = 273.15

GPS_FIX_3D = 3
GPS_NO_FIX = 0
GPS_NO_FIX_ACCURACY_M = 9999.0
"""Reported eph/epv without a fix: "unknown" (MAVLink's UINT16_MAX cm is about 655 m)."""


def no_fix_sample(t_fix_us: int) -> GpsSample:
    """What a failed receiver reports (SIM_GPS_FAIL): no fix, no satellites, unknown accuracy,
    zeros elsewhere; ``t_fix_us`` is the time of the fix it would have made."""
    return GpsSample(
        lat_deg=0.0,
        lon_deg=0.0,
        alt_amsl_m=0.0,
        vel_ned_m_s=(0.0, 0.0, 0.0),
        fix_type=GPS_NO_FIX,
        satellites=0,
        eph_m=GPS_NO_FIX_ACCURACY_M,
        epv_m=GPS_NO_FIX_ACCURACY_M,
        t_fix_us=t_fix_us,
    )


_NOISE_DRAWS = 18
"""Per sample: accelerometer 3, gyroscope 3, GPS position 3, GPS velocity 3, barometer 1,
magnetometer 3, wheel odometry 2 (the GPS draws are used only when a fix is delivered)."""

_FAULT_NONE, _FAULT_OFF, _FAULT_CUT = BatteryFault.NONE, BatteryFault.OFF, BatteryFault.CUT
"""Bound once: reading an enum member through its class costs ~1,700 instructions on CPython
3.11, a module name ~20, and ``_battery`` runs in every sample (docs/performance.md 6)."""

ENCODER_STEP_RAD = 2.0 * math.pi / 4096.0
"""One count of a 12-bit absolute arm encoder."""


def isa_pressure_pa(alt_amsl_m: float) -> float:
    """ISA static pressure [Pa] at a geopotential altitude [m] (troposphere)."""
    return ISA_P0_PA * (1.0 - ISA_LAPSE_K_M * alt_amsl_m / ISA_T0_K) ** ISA_EXPONENT


def isa_temperature_c(alt_amsl_m: float) -> float:
    """ISA temperature [degC] at an altitude [m] (troposphere)."""
    return ISA_T0_K - ISA_LAPSE_K_M * alt_amsl_m - _KELVIN_OFFSET


class Sensors(TypedKernelBound):
    """Samples a ``PlantState`` into a ``SensorFrame`` about a fixed origin (home)."""

    _kernel_method = "sample"

    def __init__(
        self,
        config: PlantConfig,
        origin_lat_deg: float,
        origin_lon_deg: float,
        origin_alt_m: float,
        rng: np.random.Generator,
        airframe: Airframe = HGAR,
    ) -> None:
        if not (math.isfinite(origin_lat_deg) and -90.0 < origin_lat_deg < 90.0):
            raise ValueError(f"origin latitude {origin_lat_deg!r} must be inside (-90, 90) deg")
        if not (math.isfinite(origin_lon_deg) and -180.0 <= origin_lon_deg <= 180.0):
            raise ValueError(f"origin longitude {origin_lon_deg!r} must be in [-180, 180] deg")
        if not math.isfinite(origin_alt_m):
            raise ValueError(f"origin altitude {origin_alt_m!r} must be finite")
        self._config = config
        self._lat0_deg = origin_lat_deg
        self._lon0_deg = origin_lon_deg
        self._alt0_m = origin_alt_m
        self._deg_per_m_north = math.degrees(1.0 / EARTH_RADIUS_M)
        self._deg_per_m_east = math.degrees(
            1.0 / (EARTH_RADIUS_M * math.cos(math.radians(origin_lat_deg)))
        )
        self._rng = rng
        self._gravity_m_s2 = airframe.gravity_m_s2
        self._field_ned_gauss = field_ned_gauss(origin_lat_deg, origin_lon_deg)
        # turn-on biases, drawn once, as unit normals (scaled by the parameters at sample time)
        self._acc_bias_unit = tuple(rng.standard_normal(3).tolist())
        self._gyro_bias_unit = tuple(rng.standard_normal(3).tolist())
        self._mag_bias_unit = tuple(rng.standard_normal(3).tolist())
        self._odo_scale_unit = tuple(rng.standard_normal(2).tolist())
        self._encoder_bias_unit = tuple(rng.standard_normal(4).tolist())
        # GPS receiver: (t_us, pos, vel) history for the latency, and the fix being held
        self._history: deque[tuple[int, tuple[float, ...], tuple[float, ...]]] = deque()
        self._next_fix_us: int | None = None
        self._fix: GpsSample | None = None
        self._stuck_battery: BatterySample | None = None
        """SIM_BAT_FAIL stuck: the reading frozen when the fault began."""
        self._bind_typed()

    def _new_kernel(self) -> Any:
        """On the compiled path ``sample`` is the typed kernel's (``hgar_fc.typed_kernel``)."""
        return None if _typed_kernel is None else _typed_kernel.SensorKernel(self)

    @property
    def origin(self) -> tuple[float, float, float]:
        """(lat0 [deg], lon0 [deg], h0 AMSL [m]) of the flat-earth map."""
        return (self._lat0_deg, self._lon0_deg, self._alt0_m)

    @property
    def field_ned_gauss(self) -> tuple[float, float, float]:
        """Earth's field at the origin (north, east, down) [gauss]."""
        return self._field_ned_gauss

    def reconfigure(self, config: PlantConfig) -> None:
        """Apply new ``SIM_*`` values from the next sample on (biases keep their draw)."""
        self._config = config

    def _gps_fix(self, state: PlantState, t_us: int, noise: list[float] | None) -> GpsSample:
        """The fix held at ``t_us``: a new one at each 1/SIM_GPS_HZ epoch, of the delayed state."""
        cfg = self._config
        history = self._history
        history.append((t_us, state.pos_ned_m, state.vel_ned_m_s))
        oldest_needed = t_us - 1000 * cfg.gps_delay_ms
        while len(history) > 1 and history[1][0] <= oldest_needed:
            history.popleft()
        fix = self._fix
        if fix is not None and self._next_fix_us is not None and t_us < self._next_fix_us:
            return fix
        period_us = 1_000_000 // cfg.gps_rate_hz
        self._next_fix_us = (
            t_us + period_us
            if self._next_fix_us is None
            else max(self._next_fix_us + period_us, t_us)
        )
        _, (px, py, pz), vel = history[0]
        if noise is not None:
            p_n, v_n = cfg.gps_noise_m, cfg.gps_vel_noise_m_s
            px, py, pz = px + p_n * noise[6], py + p_n * noise[7], pz + p_n * noise[8]
            vel = (vel[0] + v_n * noise[9], vel[1] + v_n * noise[10], vel[2] + v_n * noise[11])
        fix = GpsSample(
            lat_deg=self._lat0_deg + px * self._deg_per_m_north,
            lon_deg=self._lon0_deg + py * self._deg_per_m_east,
            alt_amsl_m=self._alt0_m - pz,
            vel_ned_m_s=vel,  # type: ignore[arg-type]
            fix_type=GPS_FIX_3D,
            satellites=cfg.gps_satellites,
            eph_m=cfg.gps_eph_m,
            epv_m=cfg.gps_epv_m,
            t_fix_us=t_us,
        )
        self._fix = fix
        return fix

    def _battery(self, state: PlantState, fault: BatteryFault) -> BatterySample:
        """The pack monitor; SIM_BAT_FAIL off or cut reads an empty pack, stuck a frozen one."""
        if fault is _FAULT_NONE:  # every tick of a healthy pack: the cheapest test first
            self._stuck_battery = None
            # positional, in BatterySample's field order (voltage, current, consumed, charge)
            return BatterySample(
                state.voltage_v, state.current_a, state.consumed_ah, state.battery_soc
            )
        if fault is _FAULT_OFF or fault is _FAULT_CUT:
            self._stuck_battery = None
            return BatterySample(0.0, 0.0, state.consumed_ah, 0.0)
        reading = self._stuck_battery
        if reading is None:  # stuck from now on: the reading of this sample is the one kept
            reading = self._stuck_battery = BatterySample(
                state.voltage_v, state.current_a, state.consumed_ah, state.battery_soc
            )
        return reading

    def sample(self, state: PlantState, t_us: int) -> SensorFrame:
        """The sensor readings for ``state`` at time ``t_us``."""
        cfg = self._config
        pz = state.pos_ned_m[2]
        vel = state.vel_ned_m_s
        sf = state.specific_force_frd_m_s2
        gyro = state.omega_frd_rad_s
        w, x, y, z = state.quat_wxyz
        mn, me, md = self._field_ned_gauss
        # R^T m: the rows of R^T are the body axes expressed in NED
        mag = (
            (1.0 - 2.0 * (y * y + z * z)) * mn + 2.0 * (x * y + w * z) * me
            + 2.0 * (x * z - w * y) * md,
            2.0 * (x * y - w * z) * mn + (1.0 - 2.0 * (x * x + z * z)) * me
            + 2.0 * (y * z + w * x) * md,
            2.0 * (x * z + w * y) * mn + 2.0 * (y * z - w * x) * me
            + (1.0 - 2.0 * (x * x + y * y)) * md,
        )  # fmt: skip
        baro_alt = self._alt0_m - pz
        wheel_omega = state.wheel_omega_rad_s
        arm_angle = state.arm_angle_rad
        n: list[float] | None = None
        if cfg.noise_enabled:
            n = self._rng.standard_normal(_NOISE_DRAWS).tolist()
            a_n, a_b = cfg.accel_noise_m_s2, cfg.accel_bias_m_s2
            g_n, g_b = cfg.gyro_noise_rad_s, cfg.gyro_bias_rad_s
            m_n, m_b = cfg.mag_noise_gauss, cfg.mag_bias_gauss
            ab, gb, mb = self._acc_bias_unit, self._gyro_bias_unit, self._mag_bias_unit
            sf = tuple(s + a_b * b + a_n * e for s, b, e in zip(sf, ab, n[0:3], strict=True))
            gyro = tuple(s + g_b * b + g_n * e for s, b, e in zip(gyro, gb, n[3:6], strict=True))
            mag = tuple(s + m_b * b + m_n * e for s, b, e in zip(mag, mb, n[13:16], strict=True))
            baro_alt += cfg.baro_noise_m * n[12]
            o_n, o_s = cfg.odometry_noise_rad_s, cfg.odometry_scale_sigma
            sl, sr = self._odo_scale_unit
            wheel_omega = (
                wheel_omega[0] * (1.0 + o_s * sl) + o_n * n[16],
                wheel_omega[1] * (1.0 + o_s * sr) + o_n * n[17],
            )
            e_b, step = cfg.encoder_bias_rad, ENCODER_STEP_RAD
            arm_angle = tuple(  # type: ignore[assignment]
                round((b + e_b * u) / step) * step
                for b, u in zip(arm_angle, self._encoder_bias_unit, strict=True)
            )
        fix = self._gps_fix(state, t_us, n)
        if cfg.gps_fail:
            gps = no_fix_sample(fix.t_fix_us)
        else:
            gps = fix
        ideal = None
        if cfg.ideal_enabled:
            ideal = IdealState(
                pos_ned_m=state.pos_ned_m,
                vel_ned_m_s=vel,
                quat_wxyz=state.quat_wxyz,
                euler_rad=state.euler_rad,
                omega_frd_rad_s=state.omega_frd_rad_s,
            )
        closed = state.gripper_closed
        return SensorFrame(
            t_us=t_us,
            imu=ImuSample(specific_force_frd_m_s2=sf, gyro_frd_rad_s=gyro),  # type: ignore[arg-type]
            mag=MagSample(field_frd_gauss=mag),  # type: ignore[arg-type]
            gps=gps,
            baro=BaroSample(
                pressure_pa=isa_pressure_pa(baro_alt),
                temperature_c=isa_temperature_c(baro_alt),
                alt_amsl_m=baro_alt,
            ),
            arms=ArmSample(
                angle_rad=arm_angle,
                rate_rad_s=state.arm_rate_rad_s,
                locked=state.arm_locked,
            ),
            wheels=WheelSample(omega_rad_s=wheel_omega, angle_rad=state.wheel_angle_rad),
            rotor_omega_rad_s=state.rotor_omega_rad_s,
            battery=self._battery(state, cfg.battery_fault),
            gripper_closed=closed,
            gripper_force_n=state.payload_kg * self._gravity_m_s2 if closed else 0.0,
            manipulator_home=not cfg.manipulator_fault,
            ground_contact=state.landed,
            ideal=ideal,
        )


# Imported after this module's constants, which the typed kernel reads.
_typed_kernel = find_typed_kernel("hgar_fc.sim.sensors_typed")
"""The typed kernel of ``Sensors.sample`` on the compiled path, None on the pure-Python path."""
