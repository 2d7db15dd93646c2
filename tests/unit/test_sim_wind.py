"""Wind of sim/wind.py and its path through the drag model (docs/estimator.md 3)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hgar_fc import airframe as af
from hgar_fc.interfaces import ActuatorCommand
from hgar_fc.sim import Plant, PlantConfig
from hgar_fc.sim.wind import LENGTH_UV_M, LENGTH_W_M, Wind

OFF = ActuatorCommand((0.0,) * 4, (True,) * 4, (0.0, 0.0), False, True)


def _wind(seed: int = 3, **params: float) -> Wind:
    return Wind(PlantConfig.from_params(params), np.random.default_rng(seed))


def test_steady_wind_blows_from_its_direction() -> None:
    w = _wind(SIM_WIND_SPD=4.0, SIM_WIND_DIR=90.0)  # from the east: air moves west
    assert w.step(1e-3) == pytest.approx((0.0, -4.0, 0.0), abs=1e-12)
    w = _wind(SIM_WIND_SPD=3.0, SIM_WIND_DIR=180.0)  # from the south: air moves north
    assert w.step(1e-3) == pytest.approx((3.0, 0.0, 0.0), abs=1e-12)


def test_calm_air_is_exactly_zero_and_draws_nothing() -> None:
    rng = np.random.default_rng(1)
    w = Wind(PlantConfig.default(), rng)
    assert all(w.step(1e-3) == (0.0, 0.0, 0.0) for _ in range(100))
    assert rng.standard_normal() == np.random.default_rng(1).standard_normal()


def test_unpowered_vehicle_drifts_downwind_to_the_drag_terminal_speed() -> None:
    """m v' = -K_f (v - w) horizontally: v(t) = w (1 - exp(-K_f t / m)), free fall vertically."""
    cfg = PlantConfig.default()
    plant = Plant(cfg)
    s = dataclasses.replace(plant.initial_state("air"), landed=False, pos_ned_m=(0.0, 0.0, -5000.0))
    wind = (-6.0, 2.0, 0.0)  # from the north-north-west
    m = af.mass_properties(0.0).mass_kg
    kx, ky, _ = af.DRAG.k_f_n_s_m
    for _ in range(4000):
        s = plant.step(s, OFF, 1e-3, wind)
    t = 4.0
    assert s.vel_ned_m_s[0] == pytest.approx(wind[0] * (1 - math.exp(-kx * t / m)), rel=1e-6)
    assert s.vel_ned_m_s[1] == pytest.approx(wind[1] * (1 - math.exp(-ky * t / m)), rel=1e-6)
    for _ in range(60000):  # 60 s more: ~8 time constants m / K_f
        s = plant.step(s, OFF, 1e-3, wind)
    assert s.vel_ned_m_s[0] == pytest.approx(wind[0], rel=1e-3)
    assert s.vel_ned_m_s[1] == pytest.approx(wind[1], rel=1e-3)


def test_still_air_step_equals_the_windless_step_bit_for_bit() -> None:
    cfg = PlantConfig.default()
    plant = Plant(cfg)
    s = dataclasses.replace(
        plant.initial_state("air"), landed=False, pos_ned_m=(0, 0, -50.0), vel_ned_m_s=(1, -2, 0.5)
    )
    assert plant.step(s, OFF, 1e-3) == plant.step(s, OFF, 1e-3, (0.0, 0.0, 0.0))


def test_wind_pushes_a_rolling_vehicle_along_its_heading_only() -> None:
    cfg = PlantConfig.default()
    plant = Plant(cfg)
    s0 = plant.initial_state("ground")  # heading north, brakes released by OFF
    behind = s0
    side = s0
    for _ in range(2000):
        behind = plant.step(behind, OFF, 1e-3, (8.0, 0.0, 0.0))
        side = plant.step(side, OFF, 1e-3, (0.0, 8.0, 0.0))
    assert behind.pos_ned_m[0] > 0.05 and behind.ground_speed_m_s > 0.05
    assert side.pos_ned_m == pytest.approx(s0.pos_ned_m, abs=1e-9)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_turbulence_has_the_set_rms_and_the_dryden_first_order_spectrum(axis: int) -> None:
    """Autocorrelation exp(-U tau / L) is the Fourier pair of the Dryden form
    sigma^2 (2L/pi) / (1 + (L Omega)^2); sampled at 20 Hz over 3000 s."""
    sigma, speed, dt = 1.5, 20.0, 0.05
    w = _wind(seed=11, SIM_WIND_SPD=speed, SIM_WIND_TURB=sigma)
    steady = np.array(w.steady_ned_m_s)
    x = np.array([w.step(dt) for _ in range(60000)]) - steady
    g = x[:, axis]
    assert g.std() == pytest.approx(sigma, rel=0.08)
    length = LENGTH_W_M if axis == 2 else LENGTH_UV_M
    tau_c = length / speed
    for lag_s in (0.5 * tau_c, tau_c, 2.0 * tau_c):
        k = round(lag_s / dt)
        rho = np.corrcoef(g[:-k], g[k:])[0, 1]
        assert rho == pytest.approx(math.exp(-k * dt / tau_c), abs=0.06)


def test_turbulence_is_reproducible_for_a_seed() -> None:
    a = _wind(seed=5, SIM_WIND_TURB=1.0)
    b = _wind(seed=5, SIM_WIND_TURB=1.0)
    c = _wind(seed=6, SIM_WIND_TURB=1.0)
    sa = [a.step(1e-3) for _ in range(3000)]
    assert sa == [b.step(1e-3) for _ in range(3000)]
    assert sa != [c.step(1e-3) for _ in range(3000)]
