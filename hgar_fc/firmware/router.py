"""Setpoint routing: a mode's ``Setpoint`` to the controller that serves it, by type, via tables.

Role: flight setpoints (HoverAt, FlyVelocity, FlyAttitude, AttitudeTo) go to the flight controller
in AIR configuration -- which starts holding exactly where the vehicle is the first time flight
control takes over -- ground setpoints (Drive, DriveTo) to the ground driver while on the wheels,
anything else (Idle, or a setpoint the configuration cannot serve) idles: rotors at idle when
armed in AIR configuration, stopped otherwise, wheels braked (docs/model.md 5, 7.3). The result is
the
tick's ``ActuatorCommand``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hgar_fc.airframe import MassProperties, RotorConstants
from hgar_fc.firmware.driving import GroundDriver
from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.flight import FlightController, FlightGains
from hgar_fc.firmware.setpoints import (
    AttitudeTo,
    Drive,
    DriveTo,
    FlyAttitude,
    FlyVelocity,
    HoverAt,
    Setpoint,
)
from hgar_fc.firmware.types import Configuration
from hgar_fc.interfaces import ActuatorCommand

ZERO4 = (0.0, 0.0, 0.0, 0.0)
LOCKS_ON = (True, True, True, True)
NO_TORQUE = (0.0, 0.0)
_AIR = Configuration.AIR
"""Bound once: an enum member read through its class costs a metaclass lookup per tick
(docs/performance.md 6)."""

FLIGHT_SETPOINTS: dict[type, Callable[[FlightController, Any, float], None]] = {
    HoverAt: FlightController.go_to,
    FlyVelocity: FlightController.fly_velocity,
    FlyAttitude: FlightController.fly_attitude,
    AttitudeTo: FlightController.attitude_to,
}
"""Flight setpoint type -> how the flight controller takes it (one row each)."""

GROUND_SETPOINTS: dict[
    type, Callable[[GroundDriver, Any, Estimate, MassProperties], tuple[float, float]]
] = {
    Drive: GroundDriver.drive,
    DriveTo: GroundDriver.drive_to,
}
"""Ground setpoint type -> the wheel torques of the ground driver (one row each)."""


class SetpointRouter:
    """Routes setpoints; remembers whether flight control is running (to start it cleanly)."""

    def __init__(self, flight: FlightController, driver: GroundDriver, rotor: RotorConstants):
        self.flight = flight
        self.driver = driver
        self._omega_idle = rotor.omega_idle_rad_s
        self.gains: FlightGains | None = None
        self.flight_active = False
        """Flight control ran in the last tick (its references continue from there)."""

    def route(
        self,
        sp: Setpoint,
        est: Estimate,
        configuration: Configuration,
        armed: bool,
        mass: MassProperties,
        gripper_closed: bool,
        t_s: float,
        dt_s: float,
    ) -> ActuatorCommand:
        air = configuration is _AIR
        take = FLIGHT_SETPOINTS.get(type(sp))
        if take is not None and air:
            flight = self.flight
            if not self.flight_active:
                n, e, d = est.pos_ned_m
                flight.reset_at(t_s, n, e, -d, est.yaw_rad)
                self.flight_active = True
            take(flight, sp, t_s)
            assert self.gains is not None
            omegas = flight.update(est, t_s, dt_s, self.gains, self._omega_idle)
            return ActuatorCommand(omegas, LOCKS_ON, NO_TORQUE, False, gripper_closed)
        self.flight_active = False
        if air and armed:
            w = self._omega_idle
            rotors = (w, w, w, w)
        else:
            rotors = ZERO4
        drive = GROUND_SETPOINTS.get(type(sp))
        if drive is not None and est.on_ground:
            torques = drive(self.driver, sp, est, mass)
            return ActuatorCommand(rotors, LOCKS_ON, torques, False, gripper_closed)
        return ActuatorCommand(rotors, LOCKS_ON, NO_TORQUE, True, gripper_closed)
