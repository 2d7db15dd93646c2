"""Wind: a steady wind plus Dryden turbulence, the air velocity the drag model acts against.

Role: ``Wind.step(dt_s) -> (wn, we, wd)`` [m/s, NED] advances the air velocity at the vehicle by one
physics step; the plant applies its linear drag to the airspeed v - w (docs/model.md 4.3 with wind,
docs/estimator.md 3). Parameters as ArduPilot SITL names them: SIM_WIND_SPD [m/s], SIM_WIND_DIR
[deg, the direction it blows *from*, clockwise from north], SIM_WIND_TURB [m/s rms per axis].

Steady part: w = -V (cos chi, sin chi, 0) for a wind from chi.

Turbulence: on each axis the Dryden longitudinal form of MIL-F-8785C, the first-order spectrum

    Phi(Omega) = sigma^2 (2 L / pi) / (1 + (L Omega)^2),

which in time, for eddies carried past at speed U (Taylor's frozen turbulence, U = the steady
wind speed, at least ``MIN_ADVECTION_M_S`` so that hovering in calm air still sees gusts), is the
Gauss-Markov process  u' = -(U / L) u + sigma sqrt(2 U / L) n. It is sampled exactly:

    u[k+1] = a u[k] + sigma sqrt(1 - a^2) n[k],   a = exp(-U dt / L),

so the rms is sigma at any step and the spectrum corner is at U / L rad/s. Length scales are the
low-altitude values of MIL-F-8785C at the reference height of 10 m (33 ft): L_w = h = 10 m,
L_u = L_v = h / (0.177 + 0.000823 h)^1.2 = 67 m (h in ft). The process starts in its stationary
distribution (one draw of sigma n), and draws come from the seeded generator, in blocks, only
while SIM_WIND_TURB > 0.
"""

from __future__ import annotations

import math

import numpy as np

from hgar_fc.sim.params import PlantConfig

REFERENCE_HEIGHT_FT = 10.0 / 0.3048
LENGTH_W_M = 10.0
LENGTH_UV_M = REFERENCE_HEIGHT_FT / (0.177 + 0.000823 * REFERENCE_HEIGHT_FT) ** 1.2 * 0.3048
"""MIL-F-8785C low-altitude horizontal scale at 10 m [m] (about 67 m)."""
MIN_ADVECTION_M_S = 1.0
_BLOCK = 3 * 512
CALM = (0.0, 0.0, 0.0)


class Wind:
    """Air velocity at the vehicle, NED [m/s]; one ``step`` per physics step."""

    def __init__(self, config: PlantConfig, rng: np.random.Generator) -> None:
        self._rng = rng
        self._draws: list[float] = []
        self._gust = CALM
        self._gust_started = False
        self._dt_s = -1.0
        self.reconfigure(config)

    def reconfigure(self, config: PlantConfig) -> None:
        """Apply new SIM_WIND_* values from the next step on (the gust state carries over)."""
        speed = config.wind_speed_m_s
        chi = math.radians(config.wind_from_deg)
        self._steady = (-speed * math.cos(chi), -speed * math.sin(chi), 0.0)
        self._sigma = config.wind_turbulence_m_s
        self._advection_m_s = max(speed, MIN_ADVECTION_M_S)
        self._dt_s = -1.0  # recompute the discrete coefficients
        if self._sigma == 0.0:
            self._gust, self._gust_started = CALM, False

    @property
    def steady_ned_m_s(self) -> tuple[float, float, float]:
        return self._steady

    @property
    def current_ned_m_s(self) -> tuple[float, float, float]:
        """The air velocity of the last step (steady + gust)."""
        s, g = self._steady, self._gust
        return (s[0] + g[0], s[1] + g[1], s[2] + g[2])

    def _normals(self) -> tuple[float, float, float]:
        draws = self._draws
        if len(draws) < 3:
            draws.extend(self._rng.standard_normal(_BLOCK).tolist())
        c, b, a = draws.pop(), draws.pop(), draws.pop()
        return (a, b, c)

    def step(self, dt_s: float) -> tuple[float, float, float]:
        """Advance by ``dt_s`` and return the air velocity (north, east, down) [m/s]."""
        sigma = self._sigma
        if sigma == 0.0:
            return self._steady
        if dt_s != self._dt_s:
            self._dt_s = dt_s
            u = self._advection_m_s
            self._a_uv = math.exp(-u * dt_s / LENGTH_UV_M)
            self._a_w = math.exp(-u * dt_s / LENGTH_W_M)
            self._b_uv = sigma * math.sqrt(1.0 - self._a_uv * self._a_uv)
            self._b_w = sigma * math.sqrt(1.0 - self._a_w * self._a_w)
        n1, n2, n3 = self._normals()
        if not self._gust_started:
            self._gust_started = True
            g = (sigma * n1, sigma * n2, sigma * n3)
        else:
            gn, ge, gd = self._gust
            a_uv, b_uv = self._a_uv, self._b_uv
            g = (a_uv * gn + b_uv * n1, a_uv * ge + b_uv * n2, self._a_w * gd + self._b_w * n3)
        self._gust = g
        s = self._steady
        return (s[0] + g[0], s[1] + g[1], s[2] + g[2])
