"""The firmware facade: ``update``, ``handle_command``, ``status``, ``snapshot``, ``drain_events``.

Role: the onboard flight controller of the HGAR, closed around whatever produces ``SensorFrame``s
(docs/architecture.md "One tick"). One ``update(sensors, t_us)`` at 500 Hz runs, in this order:

  estimate -> payload belief -> transformation sequencer -> configuration from the arms ->
  mode (setpoint) -> setpoint router (flight controller, ground driver or idle; the sequencer's
  output while it runs) -> publish the ``VehicleStatus`` -> supervisor (health, failsafe,
  auto-disarm; the status again if it changed anything) -> the commands the mode issued

and returns the ``ActuatorCommand`` held until the next update. Commands arrive as typed
dataclasses and go through the table of ``hgar_fc.firmware.commands``, judged on the published
status; every refusal is a typed ``Refusal``. The parts live in ``FirmwareCore``; this class is
the whole public surface. Never imports the plant (``hgar_fc.sim``).
"""

from __future__ import annotations

from typing import NamedTuple

from hgar_fc.airframe import HGAR, Airframe, RotorConstants
from hgar_fc.firmware.arming import arming_denial
from hgar_fc.firmware.commands import HANDLERS, STREAMED
from hgar_fc.firmware.core import FirmwareCore
from hgar_fc.firmware.estimate import estimate_from
from hgar_fc.firmware.modes.base import HoldRequest, Target
from hgar_fc.firmware.payload_estimator import PayloadEstimate
from hgar_fc.firmware.plans import MissionStore
from hgar_fc.firmware.results import CommandResult, Refusal, RefusalCode
from hgar_fc.firmware.router import LOCKS_ON, NO_TORQUE, ZERO4
from hgar_fc.firmware.setpoints import IDLE, position_target
from hgar_fc.firmware.status import VehicleStatus, arming_context
from hgar_fc.firmware.types import (
    Command,
    Event,
    GeoOrigin,
    MissionType,
    ModeId,
    TelemetrySnapshot,
)
from hgar_fc.interfaces import ActuatorCommand, Quad, QuadBool, SensorFrame, Vec3
from hgar_fc.params import ParamRegistry


class ControlReferences(NamedTuple):
    """What the controllers aimed at in the last tick, for logs and plots."""

    ref_pos_ned_m: Vec3
    ref_euler_rad: Vec3
    thrust_n: float
    arm_ref_rad: Quad
    """Per arm, the angle the sequencer drove it to (the measured one while resting) [rad]."""
    arm_tracking: QuadBool
    """Per arm, whether the eq. 47 arm law drove it."""


class Firmware:
    """The HGAR flight controller. See the module docstring for the loop."""

    def __init__(
        self,
        params: ParamRegistry,
        origin: GeoOrigin,
        airframe: Airframe = HGAR,
        rotor: RotorConstants | None = None,
        payload_kg: float = 0.0,
    ) -> None:
        self.params = params
        self.origin = origin
        self._core = FirmwareCore(params, origin, airframe, rotor or airframe.rotor, payload_kg)

    @property
    def status(self) -> VehicleStatus:
        """The state at the end of the last tick, with the effects of the commands since."""
        return self._core.status

    @property
    def t_us(self) -> int:
        """Vehicle time of the last update [us]."""
        return self._core.t_us

    @property
    def store(self) -> MissionStore:
        """The stored plans (kept across a reboot by the composition root)."""
        return self._core.store

    def detach(self) -> None:
        """Stop following parameter changes (this firmware is being replaced by a reboot)."""
        self._core.detach()

    # ------------------------------------------------------------------ the fast loop
    def update(self, sensors: SensorFrame, t_us: int) -> ActuatorCommand:
        """One firmware tick (500 Hz). Returns the actuator command held until the next one."""
        c = self._core
        dt_s = 0.0 if c.sensors is None else (t_us - c.t_us) * 1e-6
        c.t_us = t_us
        t_s = t_us * 1e-6
        c.sensors = sensors
        if c.params_dirty:
            c.refresh_params()
        if c.ekf_enabled:
            est = c.est = c.estimator.update(sensors)
        else:
            ground = c.airframe.ground
            est = c.est = estimate_from(sensors, ground.wheel_radius_m, ground.track_width_m)
        if not c.home_set and est.valid:
            c.set_home(est)
        c.rest.update(est.ground_speed_m_s, est.ground_yaw_rate_rad_s, dt_s)
        c.update_payload(t_s, sensors)
        seq = c.sequencer
        transforming = seq.active
        if transforming:
            out = seq.update(t_s, sensors.arms)
        c.drain_sequencer()
        c.classify_configuration(sensors)  # after the sequencer: the state it left is the truth
        c.flying = not est.on_ground
        if c.pld_mode:  # docs/payload_estimation.md: nothing at all runs while it is off
            c.update_payload_estimate(t_s, dt_s, sensors)
        if transforming:  # this tick's command is the sequencer's; a mission waits on its item
            if c.armed:
                c.modes.run(c.mode_inputs(), dt_s)  # type: ignore[arg-type]
            command = ActuatorCommand(
                out.rotor_omega_rad_s, out.arm_lock_engaged, NO_TORQUE, True, c.gripper_closed
            )
            c.router.flight_active = False
        elif not c.armed:
            c.router.flight_active = False
            c.setpoint = IDLE
            command = ActuatorCommand(ZERO4, LOCKS_ON, NO_TORQUE, True, c.gripper_closed)
        else:
            setpoint = c.setpoint = c.modes.run(c.mode_inputs(), dt_s)  # type: ignore[arg-type]
            command = c.router.route(
                setpoint, est, c.configuration, True, c.payload.mass, c.gripper_closed, t_s, dt_s
            )
        c.command = command
        if c.supervisor.step(c.publish()):
            c.publish()
        if c.modes.pending_commands:
            self._run_mode_commands()
        return command

    def _run_mode_commands(self) -> None:
        """The commands a mode issued in this tick, judged on the status just published."""
        modes = self._core.modes
        pending = modes.pending_commands
        while pending:
            issuer, cmd = pending.pop(0)
            modes.deliver(issuer, cmd, self.handle_command(cmd))

    # ------------------------------------------------------------------ commands and events
    def handle_command(self, cmd: Command) -> CommandResult:
        """Carry out one command; refusals say why. Unknown command types are UNSUPPORTED."""
        handler = HANDLERS.get(type(cmd))
        if handler is None:
            name = type(cmd).__name__
            return CommandResult.refused(
                Refusal(RefusalCode.UNSUPPORTED_COMMAND, f"unsupported command {name}")
            )
        c = self._core
        if c.params_dirty:
            c.refresh_params()
        result = handler(c, c.status, cmd)
        if type(cmd) not in STREAMED:
            c.publish()
        return result

    def drain_events(self) -> list[Event]:
        """Status events since the last call (STATUSTEXT, final ACKs, mission progress)."""
        c = self._core
        events = c.events
        c.events = []
        return events

    # ------------------------------------------------------------------ research hook
    def hold_reference(self, pos_ned_m: Vec3, yaw_rad: float) -> None:
        """Research hook: hold ``pos_ned_m``/``yaw_rad`` with the reference stepped there at once.

        The vehicle must be armed and flying. Used to reproduce the paper's initial-error runs
        (e.g. yaw released 3 deg off its reference, docs/model.md 8), where a quintic hides the
        step.
        """
        c = self._core
        if not (c.status.armed and c.status.flying):
            raise RuntimeError("hold_reference needs the vehicle armed and flying")
        n, e, d = pos_ned_m
        c.switch_mode(ModeId.HOLD, HoldRequest(target=Target(pos_ned_m, yaw_rad)))
        c.flight.step_reference(c.t_us * 1e-6, n, e, -d, yaw_rad)
        c.router.flight_active = True
        c.publish()

    # ------------------------------------------------------------------ telemetry
    def references(self) -> ControlReferences:
        """The controllers' references of the last tick (flight position/attitude, arms)."""
        c = self._core
        flight, seq = c.flight, c.sequencer
        return ControlReferences(
            flight.ref_pos_ned_m,
            flight.ref_euler_rad,
            flight.thrust_n,
            seq.arm_ref_rad,
            seq.arm_tracking,
        )

    def snapshot(self) -> TelemetrySnapshot:
        """The telemetry streams' view of the vehicle: the status, in wire-neutral units."""
        s = self._core.status
        sensors, est = s.sensors, s.estimate
        pld = self._core.payload_estimate
        if sensors is None or est is None:
            raise RuntimeError("snapshot() before the first update()")
        prearm = None if s.armed else arming_denial(arming_context(s))
        store = self._core.store
        omega_max = self._core.rotor.omega_max_rad_s
        cmd_w = s.actuators.rotor_omega_rad_s
        thrust_frac = sum(w * w for w in cmd_w) / (4.0 * omega_max * omega_max)
        gps, battery, arms = sensors.gps, sensors.battery, sensors.arms
        return TelemetrySnapshot(
            t_us=s.t_us,
            armed=s.armed,
            mode=s.mode,
            configuration=s.configuration,
            landed_state=s.landed_state,
            pos_ned_m=est.pos_ned_m,
            vel_ned_m_s=est.vel_ned_m_s,
            euler_rad=est.euler_rad,
            quat_wxyz=est.quat_wxyz,
            omega_frd_rad_s=est.omega_frd_rad_s,
            origin=self.origin,
            home_ned_m=s.home_ned_m,
            home_yaw_rad=s.home_yaw_rad,
            gps_lat_deg=gps.lat_deg,
            gps_lon_deg=gps.lon_deg,
            gps_alt_amsl_m=gps.alt_amsl_m,
            gps_vel_ned_m_s=gps.vel_ned_m_s,
            gps_fix_type=gps.fix_type,
            gps_satellites=gps.satellites,
            gps_eph_m=gps.eph_m,
            gps_epv_m=gps.epv_m,
            baro_pressure_pa=sensors.baro.pressure_pa,
            baro_temperature_c=sensors.baro.temperature_c,
            battery_voltage_v=battery.voltage_v,
            battery_current_a=battery.current_a,
            battery_consumed_ah=battery.consumed_ah,
            battery_remaining_frac=battery.remaining_frac,
            rotor_omega_rad_s=sensors.rotor_omega_rad_s,
            rotor_omega_cmd_rad_s=cmd_w,
            throttle_frac=thrust_frac,
            arm_angle_rad=arms.angle_rad,
            arm_rate_rad_s=arms.rate_rad_s,
            arm_locked=arms.locked,
            transform_phase=int(s.transform.phase),
            transform_phase_name=s.transform.phase_name,
            transform_progress=s.transform.progress,
            payload_kg=s.payload.payload_kg,
            payload_source=s.payload.source,
            cg_frd_m=s.payload.mass.cg_frd_m,
            gripper_closed=s.gripper_closed,
            gripper_force_n=sensors.gripper_force_n,
            health=s.health,
            prearm_ok=prearm is None,
            prearm_reason=None if prearm is None else prearm.text,
            mission_current_seq=s.mission_current_seq,
            mission_count=len(store.get(MissionType.MISSION)),
            mission_active=s.mission_active,
            mission_finished=s.mission_finished,
            target_pos_ned_m=s.position_target_ned_m,
            position_target=position_target(s.setpoint, est.yaw_rad),
            failsafe_active=s.failsafe,
            plans=store.plans(),
            truth=sensors.ideal,
            estimator=s.estimator,
            payload_estimate_kg=None if pld is None else pld.payload_kg,
            payload_estimate_sigma_kg=None if pld is None else pld.sigma_kg,
        )

    @property
    def payload_estimate(self) -> PayloadEstimate | None:
        """The in-flight payload estimate (docs/payload_estimation.md), None while PLD_EST_MODE
        is 0."""
        return self._core.payload_estimate
