"""Ground driving: speed/yaw-rate tracking and waypoint following (docs/model.md 7.3).

Role: turn a ground setpoint (Drive, DriveTo) into the two wheel torques, in either configuration.
The waypoint loop steers the axle midpoint P (the reference point of the 7.2 model), recovered from
the CG position of the estimate as P = p - Rz(psi) [x_c, y_c] with the believed CG offset.
"""

from __future__ import annotations

import dataclasses
import math

from hgar_fc.airframe import GroundParams, MassProperties
from hgar_fc.firmware.control.ground import GroundController, waypoint_refs
from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.setpoints import Drive, DriveTo


class GroundDriver:
    """Wheel torques for ground setpoints; remembers whether the current waypoint was reached."""

    def __init__(self, ground: GroundParams) -> None:
        self.ground = ground
        self.controller = GroundController(ground)
        self._target: tuple[float, float] | None = None
        self._capped: tuple[float, GroundParams] | None = None
        self.reached = False

    @property
    def target(self) -> tuple[float, float] | None:
        """The current waypoint (north, east) [m], None while speed-commanded."""
        return self._target

    def set_limits(self, ground: GroundParams) -> None:
        self.ground = ground
        self.controller = GroundController(ground)
        self._capped = None

    def _limits_for(self, speed_m_s: float | None) -> GroundParams:
        """The ground limits with the speed capped for this leg (cached: a 500 Hz question)."""
        if speed_m_s is None or not speed_m_s < self.ground.speed_max_m_s:
            return self.ground
        if self._capped is None or self._capped[0] != speed_m_s:
            self._capped = (speed_m_s, dataclasses.replace(self.ground, speed_max_m_s=speed_m_s))
        return self._capped[1]

    def axle_point(self, est: Estimate, mass: MassProperties) -> tuple[float, float]:
        n, e, _ = est.pos_ned_m
        xc, yc, _ = mass.cg_frd_m
        c, s = math.cos(est.yaw_rad), math.sin(est.yaw_rad)
        return n - (c * xc - s * yc), e - (s * xc + c * yc)

    def drive(self, sp: Drive, est: Estimate, mass: MassProperties) -> tuple[float, float]:
        """Track (speed, yaw rate) with the computed-torque inner loop."""
        g = self.ground
        v_ref = max(-g.speed_max_m_s, min(g.speed_max_m_s, sp.speed_m_s))
        r_ref = max(-g.yaw_rate_max_rad_s, min(g.yaw_rate_max_rad_s, sp.yaw_rate_rad_s))
        self._target = None
        return self._torques(v_ref, r_ref, est, mass)

    def drive_to(self, sp: DriveTo, est: Estimate, mass: MassProperties) -> tuple[float, float]:
        """Drive to a point; ``reached`` latches once within the acceptance radius."""
        target = (sp.north_m, sp.east_m)
        if target != self._target:
            self._target = target
            self.reached = False
        if self.reached:
            return self._torques(0.0, 0.0, est, mass)
        pn, pe = self.axle_point(est, mass)
        v_ref, r_ref, reached = waypoint_refs(
            pn, pe, est.yaw_rad, sp.north_m, sp.east_m, self._limits_for(sp.speed_m_s)
        )
        if reached:
            self.reached = True
            v_ref, r_ref = 0.0, 0.0
        return self._torques(v_ref, r_ref, est, mass)

    def _torques(
        self, v_ref: float, r_ref: float, est: Estimate, mass: MassProperties
    ) -> tuple[float, float]:
        return self.controller.torques(
            v_ref,
            r_ref,
            est.ground_speed_m_s,
            est.ground_yaw_rate_rad_s,
            mass.mass_kg,
            mass.cg_frd_m[0],
            mass.inertia_frd_kg_m2[2][2],
        )
