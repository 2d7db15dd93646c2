"""Sensor models: what the firmware can know about the true ``PlantState`` at one instant.

Role: ``Sensors.sample(state, t_us) -> SensorFrame`` (hgar_fc.interfaces). Frames and units are
those of the interfaces; the models are:

* IMU: specific force a - g in FRD at the CG (level at rest it reads (0, 0, -g)) and body rates;
* GPS: the flat-earth map of MODEL.md 1.4 about the origin (lat0, lon0, h0):
  lat = lat0 + deg(x / R_E), lon = lon0 + deg(y / (R_E cos lat0)), alt = h0 - z, R_E = 6378137 m;
* barometer: ISA troposphere, T = T0 - L h, p = p0 (T / T0)^(g0 M / (R L));
* arm encoders and lock switches, wheel odometry, ESC rotor speeds, battery monitor, gripper load
  cell (carried payload * g while closed), manipulator home switch, weight-on-wheels;
* the ground truth (``IdealState``) unless SIM_IDEAL_EN = 0.

Noise and turn-on biases are off by default (SIM_NOISE_EN). When on, white noise is drawn per
sample and the biases once at construction (as unit normals scaled by the current 1-sigma
parameters), all from the seeded ``numpy.random.Generator`` passed in, so a seed reproduces a run.
SIM_GPS_FAIL drops the fix (fix_type 0, no satellites, zero position and velocity).
"""

from __future__ import annotations

import math

import numpy as np

from hgar_fc.airframe import HGAR, Airframe
from hgar_fc.interfaces import (
    ArmSample,
    BaroSample,
    BatterySample,
    GpsSample,
    IdealState,
    ImuSample,
    SensorFrame,
    WheelSample,
)
from hgar_fc.sim.params import PlantConfig
from hgar_fc.sim.state import PlantState

EARTH_RADIUS_M = 6378137.0
"""Flat-earth map radius of MODEL.md 1.4 (WGS-84 equatorial radius)."""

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

_NOISE_DRAWS = 13
"""Per sample: accelerometer 3, gyroscope 3, GPS position 3, GPS velocity 3, barometer 1."""


def isa_pressure_pa(alt_amsl_m: float) -> float:
    """ISA static pressure [Pa] at a geopotential altitude [m] (troposphere)."""
    return ISA_P0_PA * (1.0 - ISA_LAPSE_K_M * alt_amsl_m / ISA_T0_K) ** ISA_EXPONENT


def isa_temperature_c(alt_amsl_m: float) -> float:
    """ISA temperature [degC] at an altitude [m] (troposphere)."""
    return ISA_T0_K - ISA_LAPSE_K_M * alt_amsl_m - _KELVIN_OFFSET


class Sensors:
    """Samples a ``PlantState`` into a ``SensorFrame`` about a fixed origin (home)."""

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
        # turn-on biases, drawn once, as unit normals (scaled by the parameters at sample time)
        self._acc_bias_unit = tuple(rng.standard_normal(3).tolist())
        self._gyro_bias_unit = tuple(rng.standard_normal(3).tolist())

    @property
    def origin(self) -> tuple[float, float, float]:
        """(lat0 [deg], lon0 [deg], h0 AMSL [m]) of the flat-earth map."""
        return (self._lat0_deg, self._lon0_deg, self._alt0_m)

    def reconfigure(self, config: PlantConfig) -> None:
        """Apply new ``SIM_*`` values from the next sample on (biases keep their draw)."""
        self._config = config

    def sample(self, state: PlantState, t_us: int) -> SensorFrame:
        """The sensor readings for ``state`` at time ``t_us``."""
        cfg = self._config
        px, py, pz = state.pos_ned_m
        vel = state.vel_ned_m_s
        sf = state.specific_force_frd_m_s2
        gyro = state.omega_frd_rad_s
        baro_alt = self._alt0_m - pz
        if cfg.noise_enabled:
            n = self._rng.standard_normal(_NOISE_DRAWS).tolist()
            a_n, a_b = cfg.accel_noise_m_s2, cfg.accel_bias_m_s2
            g_n, g_b = cfg.gyro_noise_rad_s, cfg.gyro_bias_rad_s
            ab, gb = self._acc_bias_unit, self._gyro_bias_unit
            sf = tuple(s + a_b * b + a_n * e for s, b, e in zip(sf, ab, n[0:3], strict=True))
            gyro = tuple(s + g_b * b + g_n * e for s, b, e in zip(gyro, gb, n[3:6], strict=True))
            p_n, v_n = cfg.gps_noise_m, cfg.gps_vel_noise_m_s
            gx, gy, gz = px + p_n * n[6], py + p_n * n[7], pz + p_n * n[8]
            vel_gps = tuple(v + v_n * e for v, e in zip(vel, n[9:12], strict=True))
            baro_alt += cfg.baro_noise_m * n[12]
        else:
            gx, gy, gz = px, py, pz
            vel_gps = vel
        if cfg.gps_fail:
            gps = GpsSample(
                lat_deg=0.0,
                lon_deg=0.0,
                alt_amsl_m=0.0,
                vel_ned_m_s=(0.0, 0.0, 0.0),
                fix_type=GPS_NO_FIX,
                satellites=0,
                eph_m=GPS_NO_FIX_ACCURACY_M,
                epv_m=GPS_NO_FIX_ACCURACY_M,
            )
        else:
            gps = GpsSample(
                lat_deg=self._lat0_deg + gx * self._deg_per_m_north,
                lon_deg=self._lon0_deg + gy * self._deg_per_m_east,
                alt_amsl_m=self._alt0_m - gz,
                vel_ned_m_s=vel_gps,  # type: ignore[arg-type]
                fix_type=GPS_FIX_3D,
                satellites=cfg.gps_satellites,
                eph_m=cfg.gps_eph_m,
                epv_m=cfg.gps_epv_m,
            )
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
            gps=gps,
            baro=BaroSample(
                pressure_pa=isa_pressure_pa(baro_alt),
                temperature_c=isa_temperature_c(baro_alt),
                alt_amsl_m=baro_alt,
            ),
            arms=ArmSample(
                angle_rad=state.arm_angle_rad,
                rate_rad_s=state.arm_rate_rad_s,
                locked=state.arm_locked,
            ),
            wheels=WheelSample(
                omega_rad_s=state.wheel_omega_rad_s, angle_rad=state.wheel_angle_rad
            ),
            rotor_omega_rad_s=state.rotor_omega_rad_s,
            battery=BatterySample(
                voltage_v=state.voltage_v,
                current_a=state.current_a,
                consumed_ah=state.consumed_ah,
                remaining_frac=state.battery_soc,
            ),
            gripper_closed=closed,
            gripper_force_n=state.payload_kg * self._gravity_m_s2 if closed else 0.0,
            manipulator_home=not cfg.manipulator_fault,
            ground_contact=state.landed,
            ideal=ideal,
        )
