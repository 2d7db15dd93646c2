"""Sensor models: readings at rest, flat-earth GPS, ISA barometer, noise, faults
(docs/model.md 1.4)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hgar_fc import airframe as af
from hgar_fc.frames import euler_to_quat
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig, Sensors

G = af.GRAVITY_M_S2
HOME = (47.397742, 8.545594, 488.0)
R_E = 6378137.0


def _sensors(cfg: PlantConfig, seed: int = 1) -> Sensors:
    return Sensors(cfg, *HOME, np.random.default_rng(seed))


def _hover_cmd() -> ActuatorCommand:
    return ActuatorCommand(
        rotor_omega_rad_s=af.hover_rotor_speeds(0.0),
        arm_lock_engaged=(True, True, True, True),
        wheel_torque_n_m=(0.0, 0.0),
        wheel_brake=True,
        gripper_closed=True,
    )


def test_at_rest_the_sensors_read_gravity_and_home() -> None:
    cfg = PlantConfig.from_params({"SIM_PAYLOAD_KG": 0.1})
    plant = Plant(cfg)
    state = plant.initial_state("ground")
    f = _sensors(cfg).sample(state, 1234)
    assert f.t_us == 1234
    assert f.imu.specific_force_frd_m_s2 == (0.0, 0.0, -G)
    assert f.imu.gyro_frd_rad_s == (0.0, 0.0, 0.0)
    assert (f.gps.lat_deg, f.gps.lon_deg, f.gps.alt_amsl_m) == HOME
    assert f.gps.fix_type == 3 and f.gps.satellites == 12 and f.gps.vel_ned_m_s == (0, 0, 0)
    assert f.baro.alt_amsl_m == HOME[2]
    assert f.ground_contact and f.manipulator_home and f.gripper_closed
    assert f.gripper_force_n == pytest.approx(0.1 * G, rel=1e-6)
    assert f.arms.angle_rad == (af.ARM.beta_lock_rad,) * 4 and f.arms.locked == (True,) * 4
    assert f.battery.remaining_frac == 1.0 and f.battery.consumed_ah == 0.0
    assert f.battery.voltage_v == pytest.approx(af.BATTERY.open_circuit_voltage_v(1.0), rel=1e-3)
    assert f.ideal is not None
    assert f.ideal.pos_ned_m == state.pos_ned_m and f.ideal.quat_wxyz == state.quat_wxyz
    # one physics step later nothing has moved
    state = plant.step(state, dataclasses.replace(_hover_cmd(), rotor_omega_rad_s=(0.0,) * 4))
    assert _sensors(cfg).sample(state, 0).imu.specific_force_frd_m_s2 == (0.0, 0.0, -G)


def test_imu_reads_minus_g_in_hover_and_zero_in_free_fall() -> None:
    cfg = PlantConfig.from_params({"SIM_DRAG_EN": 0})
    plant = Plant(cfg)
    s = dataclasses.replace(plant.initial_state("air"), landed=False, pos_ned_m=(0, 0, -20.0))
    sensors = _sensors(cfg)
    hover = plant.step(s, _hover_cmd())
    assert sensors.sample(hover, 0).imu.specific_force_frd_m_s2 == pytest.approx(
        (0.0, 0.0, -G), abs=1e-12
    )
    tilted = dataclasses.replace(s, quat_wxyz=euler_to_quat((0.4, -0.3, 1.0)))
    falling = plant.step(tilted, dataclasses.replace(_hover_cmd(), rotor_omega_rad_s=(0.0,) * 4))
    assert sensors.sample(falling, 0).imu.specific_force_frd_m_s2 == pytest.approx(
        (0.0, 0.0, 0.0), abs=1e-12
    )


def test_gps_uses_the_flat_earth_map_of_model_1_4() -> None:
    cfg = PlantConfig.default()
    s = dataclasses.replace(
        Plant(cfg).initial_state("air"),
        pos_ned_m=(1000.0, -2000.0, -50.0),
        vel_ned_m_s=(1.0, 2.0, -0.5),
    )
    gps = _sensors(cfg).sample(s, 0).gps
    assert gps.lat_deg == pytest.approx(HOME[0] + math.degrees(1000.0 / R_E), abs=1e-12)
    lon = HOME[1] + math.degrees(-2000.0 / (R_E * math.cos(math.radians(HOME[0]))))
    assert gps.lon_deg == pytest.approx(lon, abs=1e-12)
    assert gps.alt_amsl_m == pytest.approx(HOME[2] + 50.0)
    assert gps.vel_ned_m_s == (1.0, 2.0, -0.5)


@pytest.mark.parametrize(
    ("alt_m", "pressure_pa", "temp_c"),
    [(0.0, 101325.0, 15.0), (1000.0, 89874.6, 8.5), (5000.0, 54019.9, -17.5)],
)
def test_barometer_follows_the_standard_atmosphere(alt_m, pressure_pa, temp_c) -> None:
    cfg = PlantConfig.default()
    s = dataclasses.replace(Plant(cfg).initial_state("air"), pos_ned_m=(0.0, 0.0, -alt_m))
    baro = Sensors(cfg, 0.0, 0.0, 0.0, np.random.default_rng(0)).sample(s, 0).baro
    assert baro.pressure_pa == pytest.approx(pressure_pa, abs=0.5)
    assert baro.temperature_c == pytest.approx(temp_c, abs=1e-9)
    assert baro.alt_amsl_m == alt_m


def test_noise_is_off_by_default_whatever_the_seed() -> None:
    cfg = PlantConfig.default()
    s = Plant(cfg).initial_state("ground")
    assert _sensors(cfg, 1).sample(s, 0) == _sensors(cfg, 2).sample(s, 0)


def test_noise_is_reproducible_for_a_seed_and_has_the_set_spread() -> None:
    cfg = PlantConfig.from_params({"SIM_NOISE_EN": 1})
    s = Plant(cfg).initial_state("ground")
    a, b, c = _sensors(cfg, 7), _sensors(cfg, 7), _sensors(cfg, 8)
    frames_a = [a.sample(s, i) for i in range(2000)]
    frames_b = [b.sample(s, i) for i in range(2000)]
    assert frames_a == frames_b
    assert c.sample(s, 0) != frames_a[0]
    acc = np.array([f.imu.specific_force_frd_m_s2 for f in frames_a])
    gyro = np.array([f.imu.gyro_frd_rad_s for f in frames_a])
    alt = np.array([f.baro.alt_amsl_m for f in frames_a])
    assert acc.std(axis=0) == pytest.approx([cfg.accel_noise_m_s2] * 3, rel=0.1)
    assert gyro.std(axis=0) == pytest.approx([cfg.gyro_noise_rad_s] * 3, rel=0.1)
    assert alt.std() == pytest.approx(cfg.baro_noise_m, rel=0.1)
    # a constant turn-on bias: the mean is off the truth by more than the noise of the mean
    bias = acc.mean(axis=0) - (0.0, 0.0, -G)
    assert np.abs(bias).max() > 5 * cfg.accel_noise_m_s2 / math.sqrt(len(acc))
    assert np.abs(bias).max() < 5 * cfg.accel_bias_m_s2


def test_gps_failure_drops_the_fix() -> None:
    cfg = PlantConfig.from_params({"SIM_GPS_FAIL": 1})
    gps = _sensors(cfg).sample(Plant(cfg).initial_state("ground"), 0).gps
    assert gps.fix_type == 0 and gps.satellites == 0


def test_manipulator_fault_and_ideal_switch() -> None:
    cfg = PlantConfig.from_params({"SIM_MANIP_FAULT": 1, "SIM_IDEAL_EN": 0})
    f = _sensors(cfg).sample(Plant(cfg).initial_state("ground"), 0)
    assert not f.manipulator_home
    assert f.ideal is None


def test_reconfigure_applies_to_the_next_sample() -> None:
    cfg = PlantConfig.default()
    sensors = _sensors(cfg)
    s = Plant(cfg).initial_state("ground")
    assert sensors.sample(s, 0).gps.fix_type == 3
    sensors.reconfigure(PlantConfig.from_params({"SIM_GPS_FAIL": 1}))
    assert sensors.sample(s, 0).gps.fix_type == 0


@pytest.mark.parametrize(
    "origin", [(90.0, 0.0, 0.0), (math.nan, 0.0, 0.0), (0.0, 200.0, 0.0), (0.0, 0.0, math.inf)]
)
def test_bad_origin_is_refused_with_a_reason(origin) -> None:
    with pytest.raises(ValueError, match="origin"):
        Sensors(PlantConfig.default(), *origin, np.random.default_rng(0))


def test_magnetometer_reads_the_home_field_in_body_axes() -> None:
    from hgar_fc.geomag import field_ned_gauss

    cfg = PlantConfig.default()
    mn, me, md = field_ned_gauss(HOME[0], HOME[1])
    plant = Plant(cfg)
    level = _sensors(cfg).sample(plant.initial_state("ground"), 0).mag.field_frd_gauss
    assert level == pytest.approx((mn, me, md), abs=1e-12)
    # heading east: body x points east, body y south
    east = plant.initial_state("ground", yaw_rad=math.pi / 2)
    assert _sensors(cfg).sample(east, 0).mag.field_frd_gauss == pytest.approx(
        (me, -mn, md), abs=1e-12
    )
    # Zurich: about 0.48 G, inclination about 65 deg (the IGRF dipole)
    assert math.sqrt(mn * mn + me * me + md * md) == pytest.approx(0.49, abs=0.03)
    assert math.degrees(math.atan2(md, math.hypot(mn, me))) == pytest.approx(65.0, abs=2.0)


def test_magnetometer_noise_and_bias_have_the_set_spread() -> None:
    cfg = PlantConfig.from_params({"SIM_NOISE_EN": 1})
    s = Plant(cfg).initial_state("ground")
    clean = _sensors(PlantConfig.default()).sample(s, 0).mag.field_frd_gauss
    mags = [_sensors(cfg, seed).sample(s, 0).mag.field_frd_gauss for seed in range(400)]
    err = np.array(mags) - clean  # one sample each: bias and noise together
    expected = math.hypot(cfg.mag_noise_gauss, cfg.mag_bias_gauss)
    assert err.std(axis=0) == pytest.approx([expected] * 3, rel=0.15)


def test_gps_delivers_at_its_rate_the_state_of_its_delay_before() -> None:
    cfg = PlantConfig.from_params({"SIM_GPS_HZ": 10, "SIM_GPS_DELAY_MS": 110})
    sensors = _sensors(cfg)
    base = Plant(cfg).initial_state("air")
    fixes = []
    for k in range(200):  # 0.4 s at 500 Hz, the vehicle moving north at 1 m/s
        t_us = 2000 * k
        s = dataclasses.replace(base, pos_ned_m=(t_us * 1e-6, 0.0, 0.0))
        fixes.append((t_us, sensors.sample(s, t_us).gps))
    new = [(t, g) for i, (t, g) in enumerate(fixes) if i == 0 or g != fixes[i - 1][1]]
    assert [t for t, _ in new] == [0, 100_000, 200_000, 300_000]
    for t_us, g in new:
        assert g.t_fix_us == t_us
        north = (g.lat_deg - HOME[0]) / math.degrees(1.0 / R_E)
        assert north == pytest.approx(max(0.0, (t_us - 110_000) * 1e-6), abs=1e-9)


def test_odometry_scale_error_and_encoder_steps_with_noise_on() -> None:
    cfg = PlantConfig.from_params({"SIM_NOISE_EN": 1, "SIM_ODO_NOISE": 0.0})
    s = dataclasses.replace(Plant(cfg).initial_state("ground"), wheel_omega_rad_s=(10.0, 10.0))
    f = _sensors(cfg, 3).sample(s, 0)
    scale = np.array(f.wheels.omega_rad_s) / 10.0 - 1.0
    assert np.all(np.abs(scale) < 4 * cfg.odometry_scale_sigma) and np.all(scale != 0.0)
    steps = np.array(f.arms.angle_rad) / (2 * math.pi / 4096)
    assert steps == pytest.approx(np.round(steps), abs=1e-9)
    assert np.abs(np.array(f.arms.angle_rad) - af.ARM.beta_lock_rad).max() < 0.02
