"""Flight pack: electrical load from momentum theory, terminal voltage, state of charge.

Role: docs/model.md 3.4 for the plant, with the 6S 5 Ah pack of ``airframe.BATTERY``.

    P_rotor,i = T_i^1.5 / (FM sqrt(2 rho A)) / drive_efficiency   (never K_d w^3, docs/model.md 3.4)
    P_wheels  = sum |tau_w w_w| / wheel_drive_efficiency
    P = sum P_rotor,i + P_wheels + P_avionics
    V = OCV(soc) - I R,  P = V I   =>   I = (OCV - sqrt(OCV^2 - 4 R P)) / (2 R)
    soc' = -I / (3600 C),  consumed_ah' = I / 3600

The load is evaluated once per step at mid-step (rotor speeds are held or follow the lag; the
charge changes by ~1e-7 per millisecond, so one evaluation per step is exact to that order).
Beyond the pack's maximum power point OCV^2 / (4 R) the current is limited to OCV / (2 R).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from hgar_fc.airframe import ROTOR_DISK_AREA_M2, BatteryPack

_SECONDS_PER_HOUR = 3600.0


@dataclass(frozen=True)
class BatteryModel:
    """The pack with its capacity, and the constants of the power model."""

    pack: BatteryPack
    capacity_ah: float
    rotor_power_coeff: float
    """1 / (FM sqrt(2 rho A) eta): P_rotor = coeff * T^1.5 [W / N^1.5]."""

    @classmethod
    def build(
        cls, pack: BatteryPack, capacity_ah: float, disk_area_m2: float = ROTOR_DISK_AREA_M2
    ) -> BatteryModel:
        coeff = 1.0 / (
            pack.figure_of_merit
            * math.sqrt(2.0 * pack.air_density_kg_m3 * disk_area_m2)
            * pack.drive_efficiency
        )
        return cls(pack=pack, capacity_ah=capacity_ah, rotor_power_coeff=coeff)

    def open_circuit_voltage_v(self, soc: float) -> float:
        """Pack OCV [V]: the pack's piecewise-linear cell curve times the cell count."""
        pack = self.pack
        pts, vs = pack.soc_points, pack.cell_ocv_points_v
        s = 0.0 if soc < 0.0 else 1.0 if soc > 1.0 else soc
        i = bisect.bisect_left(pts, s)
        if i == 0:
            return pack.cells * vs[0]
        f = (s - pts[i - 1]) / (pts[i] - pts[i - 1])
        return pack.cells * (vs[i - 1] + f * (vs[i] - vs[i - 1]))

    def rotor_power_w(self, omega_rad_s: tuple[float, ...], k_t_n_s2: float) -> float:
        """Electrical power of the rotor drives [W]: momentum theory on T_i = K_t w_i^2."""
        sqrt = math.sqrt
        total = 0.0
        for w in omega_rad_s:
            thrust = k_t_n_s2 * w * w
            total += thrust * sqrt(thrust)
        return self.rotor_power_coeff * total

    def current_a(self, soc: float, power_w: float) -> tuple[float, float]:
        """(current [A], terminal voltage [V]) that deliver ``power_w`` at ``soc``."""
        ocv = self.open_circuit_voltage_v(soc)
        res = self.pack.internal_resistance_ohm
        disc = ocv * ocv - 4.0 * res * power_w
        current = (ocv - math.sqrt(disc)) / (2.0 * res) if disc > 0.0 else ocv / (2.0 * res)
        return (current, ocv - current * res)

    def step(
        self, soc: float, consumed_ah: float, load_w: float, dt_s: float
    ) -> tuple[float, float, float, float]:
        """(soc, consumed_ah, voltage_v, current_a) after drawing ``load_w`` for ``dt_s``.

        ``load_w`` excludes the avionics, which are added here.
        """
        current, voltage = self.current_a(soc, load_w + self.pack.avionics_power_w)
        charge_ah = current * dt_s / _SECONDS_PER_HOUR
        soc -= charge_ah / self.capacity_ah
        return (soc if soc > 0.0 else 0.0, consumed_ah + charge_ah, voltage, current)
