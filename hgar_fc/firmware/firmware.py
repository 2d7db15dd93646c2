"""The firmware facade: ``update``, ``handle_command``, ``snapshot``, ``drain_events``.

Role: the onboard flight controller of the HGAR, closed around whatever produces ``SensorFrame``s.
One ``update(sensors, t_us)`` at 500 Hz runs: estimate -> payload belief -> failsafe -> auto-disarm
-> mode -> setpoint router (flight controller, ground driver, transformation sequencer or idle) ->
``ActuatorCommand``. Commands arrive as typed dataclasses and are dispatched through one table;
every refusal carries its reason. Never imports the plant (``hgar_fc.sim``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from hgar_fc.airframe import HGAR, Airframe, RotorConstants, preset
from hgar_fc.firmware.arming import ArmingContext, arming_denial, disarm_denial
from hgar_fc.firmware.driving import GroundDriver
from hgar_fc.firmware.estimate import Estimate, estimate_from
from hgar_fc.firmware.estimator import Estimator, EstimatorConfig, EstimatorStatus
from hgar_fc.firmware.estimator.params import estimator_config
from hgar_fc.firmware.failsafe import (
    FailsafeAction,
    FailsafeConfig,
    FailsafeInput,
    decide,
)
from hgar_fc.firmware.flight import FlightController, FlightGains, FlightLimits
from hgar_fc.firmware.mission import MissionExecutor, MissionStore
from hgar_fc.firmware.modes.base import Mode, ModeContext, Target
from hgar_fc.firmware.modes.hold import HoldMode
from hgar_fc.firmware.modes.registry import build_modes
from hgar_fc.firmware.parameters import PRESET_NAMES, apply_preset
from hgar_fc.firmware.payload import PayloadBelief
from hgar_fc.firmware.setpoints import (
    IDLE,
    AttitudeTo,
    Drive,
    DriveTo,
    FlyAttitude,
    FlyVelocity,
    HoverAt,
    Idle,
    Setpoint,
)
from hgar_fc.firmware.transform import TransformSequencer, configuration_from_arms
from hgar_fc.firmware.types import (
    ACCEPTED,
    Arm,
    AttitudeTarget,
    CancelTransform,
    ChangeAltitude,
    ChangeSpeed,
    Command,
    CommandResult,
    Configuration,
    Disarm,
    Event,
    GcsHeartbeat,
    GeoOrigin,
    Gripper,
    Health,
    Land,
    LandedState,
    LongCommandFinished,
    ManualControl,
    MissionType,
    ModeId,
    OffboardSetpoint,
    PayloadSource,
    Reposition,
    Result,
    ReturnToLaunch,
    SetMissionCurrent,
    SetMode,
    SetPayload,
    Severity,
    StartMission,
    StatusEvent,
    Takeoff,
    TelemetrySnapshot,
    Transform,
    UploadPlan,
)
from hgar_fc.firmware.types import (
    DriveTo as DriveToCommand,
)
from hgar_fc.interfaces import ACTUATORS_SAFE, ActuatorCommand, SensorFrame
from hgar_fc.params import ParamRegistry

FAILSAFE_PERIOD_US = 20_000
"""Health and failsafe evaluation at 50 Hz: their timeouts are in seconds, not milliseconds."""
ZERO4 = (0.0, 0.0, 0.0, 0.0)
LOCKS_ON = (True, True, True, True)
NO_DRAG = (0.0, 0.0, 0.0)


def _denied(reason: str) -> CommandResult:
    return CommandResult(Result.DENIED, reason)


def _busy(reason: str) -> CommandResult:
    return CommandResult(Result.TEMPORARILY_REJECTED, reason)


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
        self.airframe = airframe
        self.rotor = rotor or airframe.rotor
        self.payload = PayloadBelief(payload_kg)
        self._payload_version = self.payload.version
        self.flight = FlightController(
            self.payload.mass, self.rotor, airframe.gravity_m_s2, airframe.rotor_spin
        )
        self.driver = GroundDriver(airframe.ground)
        self.sequencer = TransformSequencer(
            airframe.arm, self.rotor, params["HGAR_ARM_KP"], params["HGAR_ARM_KD"]
        )
        self.store = MissionStore()
        self._events: list[Event] = []
        self.executor = MissionExecutor(self.store, self._events.append)
        self.ctx = ModeContext(params, self._request_mode, self._emit, self.handle_command)
        self.modes: dict[ModeId, Mode] = build_modes(self.executor)
        self.mode_id = ModeId.HOLD
        self.armed = False
        self.t_us = 0
        self.sensors: SensorFrame | None = None
        self.est: Estimate | None = None
        self.estimator = Estimator(self._estimator_config(), origin.lat_deg, origin.lon_deg)
        self.ekf_enabled = params["EKF_EN"] == 1
        self.configuration = Configuration.GROUND
        self._arms_key: tuple | None = None
        self.flying = False
        self._lifted_since_arm = False
        self._landed_since_s: float | None = None
        self._home_set = False
        self.home_yaw_rad = 0.0
        self._gcs_t_s: float | None = None
        self._failsafe = FailsafeAction.NONE
        self._next_failsafe_us = 0
        self._failsafe_reason: str | None = None
        self._was_flight_active = False
        self._last_setpoint: Setpoint = IDLE
        self._command: ActuatorCommand = ACTUATORS_SAFE
        self._gripper_closed = True
        self._transform_command_active = False
        self._params_dirty = True
        params.subscribe("", self._on_param_change)
        self._handlers: dict[type, Callable[[Command], CommandResult]] = {
            Arm: self._cmd_arm,
            Disarm: self._cmd_disarm,
            Takeoff: self._cmd_takeoff,
            Land: lambda c: self._set_mode(ModeId.LAND),
            ReturnToLaunch: lambda c: self._set_mode(ModeId.RETURN),
            SetMode: lambda c: self._set_mode(c.mode),  # type: ignore[union-attr]
            Reposition: self._cmd_reposition,
            ChangeAltitude: self._cmd_change_altitude,
            ChangeSpeed: self._cmd_change_speed,
            AttitudeTarget: self._cmd_attitude_target,
            Transform: self._cmd_transform,
            CancelTransform: self._cmd_cancel_transform,
            SetPayload: self._cmd_set_payload,
            Gripper: self._cmd_gripper,
            DriveToCommand: self._cmd_drive_to,
            OffboardSetpoint: self._cmd_offboard,
            ManualControl: self._cmd_manual,
            GcsHeartbeat: self._cmd_gcs_heartbeat,
            UploadPlan: self._cmd_upload,
            SetMissionCurrent: self._cmd_set_current,
            StartMission: self._cmd_start_mission,
        }
        self._refresh_params()

    # ------------------------------------------------------------------ parameters
    def _on_param_change(self, name: str, value: float) -> None:
        if name == "HGAR_GAIN_PRESET":
            apply_preset(self.params, preset(PRESET_NAMES[int(value)]))
        self._params_dirty = True

    def _estimator_config(self) -> EstimatorConfig:
        k_f = self.airframe.drag.k_f_n_s_m if self.params["HGAR_DRAG_COMP"] == 1 else NO_DRAG
        return estimator_config(
            self.params, self.airframe.ground, self.payload.mass.mass_kg, (k_f[0], k_f[1])
        )

    def _refresh_params(self) -> None:
        p = self.params
        drag = self.airframe.drag
        comp = p["HGAR_DRAG_COMP"] == 1
        self._gains = FlightGains(
            kp_att=(p["HGAR_ROLL_KP"], p["HGAR_PITCH_KP"], p["HGAR_YAW_KP"]),
            kd_att=(p["HGAR_ROLL_KD"], p["HGAR_PITCH_KD"], p["HGAR_YAW_KD"]),
            kp_alt=p["HGAR_ALT_KP"],
            kd_alt=p["HGAR_ALT_KD"],
            kp_xy=p["HGAR_XY_KP"],
            kd_xy=p["HGAR_XY_KD"],
            k_f=drag.k_f_n_s_m if comp else NO_DRAG,
            k_fa=drag.k_fa_n_m_s_rad if comp else NO_DRAG,
        )
        self._limits = FlightLimits(
            speed_xy_m_s=p["MPC_XY_VEL_MAX"],
            speed_up_m_s=p["MPC_Z_VEL_MAX_UP"],
            speed_down_m_s=p["MPC_Z_VEL_MAX_DN"],
            accel_xy_m_s2=p["MPC_ACC_HOR"],
            accel_z_m_s2=p["MPC_ACC_VERT"],
            yaw_accel_rad_s2=p["HGAR_YAW_ACC_MAX"],
            tilt_rad=math.radians(p["HGAR_TILT_MAX"]),
        )
        self.flight.set_filter_bandwidth(p["HGAR_TILT_FILT"])
        self.flight.set_limits(self._limits)
        self.sequencer.set_gains(p["HGAR_ARM_KP"], p["HGAR_ARM_KD"])
        self.driver.set_limits(
            dataclasses.replace(
                self.airframe.ground,
                speed_max_m_s=p["HGAR_GND_VMAX"],
                yaw_rate_max_rad_s=p["HGAR_GND_RMAX"],
                accel_max_m_s2=p["HGAR_GND_ACC"],
                waypoint_radius_m=p["HGAR_GND_ACC_RAD"],
            )
        )
        self._failsafe_cfg = FailsafeConfig(
            int(p["NAV_DLL_ACT"]),
            int(p["NAV_RCL_ACT"]),
            int(p["COM_LOW_BAT_ACT"]),
            int(p["COM_POSCTL_NAVL"]),
        )
        self.estimator.configure(self._estimator_config())
        ekf = p["EKF_EN"] == 1
        if ekf and not self.ekf_enabled:
            self.estimator.reset()  # switched on: align again from the next sample
        self.ekf_enabled = ekf
        self._params_dirty = False

    # ------------------------------------------------------------------ events
    def _emit(self, severity: Severity, text: str) -> None:
        self._events.append(StatusEvent(severity, text))

    def drain_events(self) -> list[Event]:
        """Status events since the last call (STATUSTEXT, final ACKs, mission progress)."""
        events, self._events[:] = list(self._events), []
        return events

    # ------------------------------------------------------------------ the fast loop
    def update(self, sensors: SensorFrame, t_us: int) -> ActuatorCommand:
        """One firmware cycle (500 Hz). Returns the actuator command held until the next one."""
        dt_s = 0.0 if self.sensors is None else (t_us - self.t_us) * 1e-6
        self.t_us = t_us
        t_s = t_us * 1e-6
        self.sensors = sensors
        if self._params_dirty:
            self._refresh_params()
        if self.ekf_enabled:
            est = self.estimator.update(sensors)
        else:
            ground = self.airframe.ground
            est = estimate_from(sensors, ground.wheel_radius_m, ground.track_width_m)
        self.est = est
        if not self._home_set and est.valid:
            self._set_home(est)
        self._update_payload(t_s, sensors)
        self._update_configuration(sensors)
        self._update_flying(est, t_s)
        self._refresh_context(t_s, est)
        if t_us >= self._next_failsafe_us:
            self._next_failsafe_us = t_us + FAILSAFE_PERIOD_US
            self._update_failsafe(t_s, sensors)
        self._auto_disarm(t_s)

        if self.sequencer.active:
            out = self.sequencer.update(t_s, sensors.arms)
            self._drain_sequencer()
            if self.armed:
                self.modes[self.mode_id].run(self.ctx, dt_s)  # a mission waits on its item
            self._command = ActuatorCommand(
                out.rotor_omega_rad_s, out.arm_lock_engaged, (0.0, 0.0), True, self._gripper_closed
            )
            self._was_flight_active = False
            return self._command
        self._drain_sequencer()
        if not self.armed:
            self._was_flight_active = False
            self._last_setpoint = IDLE
            self._command = ActuatorCommand(ZERO4, LOCKS_ON, (0.0, 0.0), True, self._gripper_closed)
            return self._command
        mode = self.modes[self.mode_id]
        setpoint = mode.run(self.ctx, dt_s)
        if self.ctx.configuration is not self.configuration:
            setpoint = IDLE
        self._last_setpoint = setpoint
        self._command = self._route(setpoint, est, t_s, dt_s)
        return self._command

    def _route(self, sp: Setpoint, est: Estimate, t_s: float, dt_s: float) -> ActuatorCommand:
        """Setpoint -> controller, by type (one table row each)."""
        in_air_config = self.configuration is Configuration.AIR
        mass = self.payload.mass
        if isinstance(sp, (HoverAt, FlyVelocity, FlyAttitude, AttitudeTo)) and in_air_config:
            if not self._was_flight_active:
                n, e, d = est.pos_ned_m
                self.flight.reset_at(t_s, n, e, -d, est.yaw_rad)
                self._was_flight_active = True
            if isinstance(sp, HoverAt):
                self.flight.go_to(sp, t_s)
            elif isinstance(sp, FlyVelocity):
                self.flight.fly_velocity(sp, t_s)
            elif isinstance(sp, AttitudeTo):
                self.flight.attitude_to(sp, t_s)
            else:
                self.flight.fly_attitude(sp, t_s)
            omegas = self.flight.update(est, t_s, dt_s, self._gains, self.rotor.omega_idle_rad_s)
            return ActuatorCommand(omegas, LOCKS_ON, (0.0, 0.0), False, self._gripper_closed)
        self._was_flight_active = False
        rotors = self._idle_rotors()
        if isinstance(sp, Drive) and est.on_ground:
            torques = self.driver.drive(sp, est, mass)
            return ActuatorCommand(rotors, LOCKS_ON, torques, False, self._gripper_closed)
        if isinstance(sp, DriveTo) and est.on_ground:
            torques = self.driver.drive_to(sp, est, mass)
            return ActuatorCommand(rotors, LOCKS_ON, torques, False, self._gripper_closed)
        return ActuatorCommand(rotors, LOCKS_ON, (0.0, 0.0), True, self._gripper_closed)

    def _idle_rotors(self) -> tuple[float, float, float, float]:
        if self.configuration is Configuration.AIR and self.armed:
            w = self.rotor.omega_idle_rad_s
            return (w, w, w, w)
        return ZERO4

    # ------------------------------------------------------------------ per-update state
    def _set_home(self, est: Estimate) -> None:
        self._home_set = True
        n, e, _ = est.pos_ned_m
        self.ctx.home_ned_m = (n, e, 0.0)
        self.ctx.home_yaw_rad = est.yaw_rad
        self.home_yaw_rad = est.yaw_rad

    def _update_payload(self, t_s: float, sensors: SensorFrame) -> None:
        if self.payload.grabbing:
            text = self.payload.update_grab(t_s, sensors.gripper_force_n)
            if text:
                self._emit(Severity.INFO, text)
        if self.payload.version != self._payload_version:
            self._payload_version = self.payload.version
            self.flight.set_mass(self.payload.mass)
            self.estimator.configure(self._estimator_config())
        self.ctx.gripper_busy = self.payload.grabbing

    def _update_configuration(self, sensors: SensorFrame) -> None:
        if self.sequencer.active:
            self.configuration = self.sequencer.configuration
            self._arms_key = None
            return
        arms = sensors.arms
        key = (arms.angle_rad, arms.locked, self.sequencer.fault)
        if key != self._arms_key:  # the arms rarely move: classify them only when they do
            self._arms_key = key
            self.configuration = self.sequencer.configuration_from_arms(arms)

    def _update_flying(self, est: Estimate, t_s: float) -> None:
        flying = not est.on_ground
        if flying and not self.flying:
            self._lifted_since_arm = True
            self._landed_since_s = None
        if not flying and self.flying:
            self._landed_since_s = t_s
            self._emit(Severity.INFO, "Landed")
        self.flying = flying

    def _refresh_context(self, t_s: float, est: Estimate) -> None:
        c = self.ctx
        c.t_s = t_s
        c.est = est
        c.configuration = self.configuration
        c.armed = self.armed
        c.flying = self.flying
        c.flight_reference_done = self.flight.reference_done(t_s)
        c.drive_reached_target = self.driver.target if self.driver.reached else None
        c.transform_active = self.sequencer.active

    def _health(self, t_s: float, sensors: SensorFrame) -> Health:
        p = self.params
        c = self.ctx
        soc = sensors.battery.remaining_frac
        return Health(
            gps_unhealthy=sensors.gps.fix_type < 3,
            imu_unhealthy=not all(math.isfinite(v) for v in sensors.imu.gyro_frd_rad_s),
            battery_low=soc < p["BAT_LOW_THR"],
            battery_critical=soc < p["BAT_CRIT_THR"],
            gcs_link_lost=self._gcs_t_s is not None and t_s - self._gcs_t_s > p["COM_DL_LOSS_T"],
            manual_control_lost=c.manual is not None and t_s - c.manual_t_s > p["COM_RC_LOSS_T"],
            transform_fault=self.sequencer.fault is not None,
            arms_unlocked=not self._arms_locked_full(sensors),
            position_lost=self.ekf_enabled and not self.estimator.status.position_valid,
            estimator_unhealthy=self.ekf_enabled and not self.estimator.status.ready,
        )

    def _update_failsafe(self, t_s: float, sensors: SensorFrame) -> None:
        health = self._health(t_s, sensors)
        self._health_flags = health
        manual_in_use = self.ctx.manual is not None and self.mode_id in (
            ModeId.POSITION,
            ModeId.ALTITUDE,
        )
        if not self.armed:  # a disarmed vehicle has nothing to fail safe; arming re-evaluates
            self._failsafe, self._failsafe_reason = FailsafeAction.NONE, None
            return
        decision = decide(
            FailsafeInput(health, self.configuration, not self.flying, manual_in_use),
            self._failsafe_cfg,
        )
        if decision.action is FailsafeAction.NONE:
            if self._failsafe is not FailsafeAction.NONE:
                self._emit(Severity.NOTICE, f"Failsafe cleared: {self._failsafe_reason}")
            self._failsafe, self._failsafe_reason = FailsafeAction.NONE, None
            return
        if decision.action <= self._failsafe:
            return
        self._failsafe, self._failsafe_reason = decision.action, decision.reason
        action_mode = {
            FailsafeAction.HOLD: ModeId.HOLD,
            FailsafeAction.ALTITUDE: ModeId.ALTITUDE,
            FailsafeAction.RETURN: ModeId.RETURN,
            FailsafeAction.LAND: ModeId.LAND,
        }.get(decision.action)
        what = decision.action.name.lower()
        self._emit(
            Severity.CRITICAL if decision.action >= FailsafeAction.RETURN else Severity.WARNING,
            f"Failsafe: {decision.reason}, {what}",
        )
        if action_mode is not None and self.armed and not self.sequencer.active:
            self._switch_mode(action_mode, force=True)

    def _auto_disarm(self, t_s: float) -> None:
        """Disarm COM_DISARM_LAND after a landing, counting only time spent idle on the ground.

        Whatever the vehicle does next on its wheels (a transformation, driving, a mission that
        goes on) restarts the count, since for the HGAR landing is often not the end of the job.
        """
        delay = self.params["COM_DISARM_LAND"]
        if not self.armed or delay < 0 or self.flying or not self._lifted_since_arm:
            return
        busy = (
            self.sequencer.active
            or self.configuration is not Configuration.AIR
            or not isinstance(self._last_setpoint, Idle)
            or (self.mode_id is ModeId.MISSION and self.executor.active)
        )
        if busy:
            self._landed_since_s = t_s
            return
        if self._landed_since_s is not None and t_s - self._landed_since_s >= delay:
            self._disarm("Disarmed after landing")

    def _drain_sequencer(self) -> None:
        for event in self.sequencer.drain_events():
            kind, text = event
            if kind == "phase":
                self._emit(Severity.INFO, text)
            elif self._transform_command_active:
                result = {"done": Result.ACCEPTED, "cancelled": Result.CANCELLED}.get(
                    kind, Result.FAILED
                )
                self._transform_command_active = False
                self._emit(Severity.INFO if result is Result.ACCEPTED else Severity.ERROR, text)
                self._events.append(
                    LongCommandFinished(
                        "transform", result, None if result is Result.ACCEPTED else text
                    )
                )
            else:
                self._emit(Severity.INFO, text)

    # ------------------------------------------------------------------ modes
    def _request_mode(self, mode_id: ModeId, reason: str) -> None:
        if mode_id is not self.mode_id:
            self._emit(Severity.INFO, reason)
            self._switch_mode(mode_id, force=True)

    def _switch_mode(self, mode_id: ModeId, force: bool = False) -> str | None:
        new = self.modes[mode_id]
        if not force:
            reason = new.can_enter(self.ctx)
            if reason is not None:
                return reason
        old = self.modes[self.mode_id]
        if self.est is not None:
            old.exit(self.ctx)
        self.mode_id = mode_id
        if self.est is not None:
            new.enter(self.ctx)
        return None

    def _set_mode(self, mode_id: ModeId) -> CommandResult:
        if mode_id is self.mode_id:
            if isinstance(self.modes[mode_id], HoldMode) and self.est is not None:
                self.modes[mode_id].enter(self.ctx)  # re-entering Hold captures a new point
            return ACCEPTED
        if self.est is None:
            return _busy("no sensor data yet")
        reason = self._switch_mode(mode_id)
        if reason is None:
            return ACCEPTED
        if "transformation in progress" in reason:
            return _busy(f"{self.modes[mode_id].name} refused: {reason}")
        return _denied(f"{self.modes[mode_id].name} refused: {reason}")

    # ------------------------------------------------------------------ commands
    def handle_command(self, cmd: Command) -> CommandResult:
        """Carry out one command; refusals say why. Unknown command types are UNSUPPORTED."""
        handler = self._handlers.get(type(cmd))
        if handler is None:
            return CommandResult(Result.UNSUPPORTED, f"unsupported command {type(cmd).__name__}")
        if self._params_dirty:
            self._refresh_params()
        if self.est is not None:
            self._refresh_context(self.t_us * 1e-6, self.est)
        return handler(cmd)

    def _arms_locked_full(self, sensors: SensorFrame) -> bool:
        """All four arms locked in one full configuration (the sequencer's classification)."""
        full = configuration_from_arms(sensors.arms, self.airframe.arm)
        return full in (Configuration.AIR, Configuration.GROUND)

    def _arming_context(self) -> ArmingContext:
        s = self.sensors
        assert s is not None and self.est is not None
        mode = self.modes[self.mode_id]
        soc = s.battery.remaining_frac
        return ArmingContext(
            configuration=self.configuration,
            arms_locked_full=self._arms_locked_full(s),
            transform_active=self.sequencer.active,
            transform_fault=self.sequencer.fault,
            battery_critical=soc < self.params["BAT_CRIT_THR"],
            mode_name=mode.name,
            mode_allows_arming=mode.arming_allowed,
            estimate_valid=self.est.valid,
            gps_ok=s.gps.fix_type >= 3,
            flying=self.flying,
            estimator_ready=self._estimator_ready(),
        )

    def _estimator_ready(self) -> bool:
        """EKF_EN = 0 flies on the truth; otherwise aligned, settled and, to fly, positioned."""
        if not self.ekf_enabled:
            return True
        status: EstimatorStatus = self.estimator.status
        if self.configuration is Configuration.AIR:
            return status.ready
        return status.attitude_ready

    def _cmd_arm(self, cmd: Arm) -> CommandResult:  # type: ignore[override]
        if self.armed:
            return ACCEPTED
        if self.sensors is None:
            return _busy("Arming denied: no sensor data yet")
        reason = arming_denial(self._arming_context(), force=cmd.force)
        if reason is not None:
            return _denied(reason)
        self.armed = True
        self._lifted_since_arm = self.flying
        self._landed_since_s = None
        if not self.flying and self.est is not None:
            self._set_home(self.est)
        if self.sequencer.fault and cmd.force:
            self._emit(Severity.WARNING, "Armed with a transformation fault: transform only")
        self._emit(Severity.INFO, "Armed")
        self.ctx.armed = True
        self.modes[self.mode_id].enter(self.ctx)
        return ACCEPTED

    def _disarm(self, text: str) -> None:
        self.armed = False
        self.ctx.armed = False
        self.ctx.speed_override_m_s = None
        self._lifted_since_arm = False
        self._was_flight_active = False
        if self.sequencer.active:
            self.sequencer.abort("disarmed during transformation")
            self._drain_sequencer()
        self._emit(Severity.INFO, text)
        if not self.modes[self.mode_id].arming_allowed:
            # Landed by Land or Return: leave a mode that would refuse the next arming, so that
            # "arm, take off" works again with no mode change (what MAVSDK scripts expect).
            self._switch_mode(ModeId.HOLD, force=True)

    def _cmd_disarm(self, cmd: Disarm) -> CommandResult:  # type: ignore[override]
        if not self.armed:
            return ACCEPTED
        reason = disarm_denial(self._arming_context(), force=cmd.force)
        if reason is not None:
            return _denied(reason)
        self._disarm("Disarmed" if not cmd.force else "Disarmed (forced)")
        return ACCEPTED

    def _takeoff_refusal(self) -> CommandResult | None:
        if self.sequencer.active:
            return _busy("Takeoff refused: transformation in progress")
        if self.configuration is not Configuration.AIR:
            return _denied("Takeoff refused: arms folded (ground configuration); unfold first")
        if self.sensors is None or not self._arms_locked_full(self.sensors):
            return _denied("Takeoff refused: arms not locked at 0 deg")
        if self.sequencer.fault:
            return _denied(f"Takeoff refused: transformation fault ({self.sequencer.fault})")
        if not self.armed:
            return _denied("Takeoff refused: not armed")
        return None

    def _cmd_takeoff(self, cmd: Takeoff) -> CommandResult:  # type: ignore[override]
        refusal = self._takeoff_refusal()
        if refusal is not None:
            return refusal
        altitude = cmd.altitude_m
        if altitude is not None and not (0.5 <= altitude <= 100.0):
            return _denied(f"Takeoff refused: altitude {altitude:g} m outside 0.5..100 m")
        self.ctx.takeoff_altitude_m = altitude
        if self.mode_id is ModeId.TAKEOFF:
            self.modes[ModeId.TAKEOFF].enter(self.ctx)
            return ACCEPTED
        return self._set_mode(ModeId.TAKEOFF)

    def _hold_at(self, target: Target) -> CommandResult:
        self.ctx.reposition = target
        return self._enter_hold()

    def _enter_hold(self) -> CommandResult:
        """Hold takes the new ``ctx.reposition`` / ``ctx.attitude_target``, entering if needed."""
        if self.mode_id is ModeId.HOLD:
            hold = self.modes[ModeId.HOLD]
            assert isinstance(hold, HoldMode)
            hold.retarget(self.ctx)
            return ACCEPTED
        return self._set_mode(ModeId.HOLD)

    def _cmd_reposition(self, cmd: Reposition) -> CommandResult:  # type: ignore[override]
        if self.est is None:
            return _busy("no sensor data yet")
        if not self.armed:
            return _denied("Reposition refused: not armed")
        if self.sequencer.active:
            return _busy("Reposition refused: transformation in progress")
        here = self.ctx.here()
        n, e, d = here.pos_ned_m
        if cmd.speed_m_s is not None and cmd.speed_m_s > 0:
            self.ctx.speed_override_m_s = cmd.speed_m_s
        yaw = here.yaw_rad if cmd.yaw_rad is None else cmd.yaw_rad
        if self.configuration is Configuration.AIR and (
            self.flying or (cmd.altitude_m is not None and cmd.altitude_m > 0.1)
        ):
            hold = self.modes[ModeId.HOLD]
            if self.mode_id is ModeId.HOLD and isinstance(hold, HoldMode) and hold.target:
                n, e, d = hold.target.pos_ned_m
            if not self.flying:
                return _denied("Reposition refused: on the ground; take off first")
            d = d if cmd.altitude_m is None else self.ctx.home_ned_m[2] - cmd.altitude_m
            n = n if cmd.north_m is None else cmd.north_m
            e = e if cmd.east_m is None else cmd.east_m
            return self._hold_at(Target((n, e, d), yaw, cmd.duration_s or 0.0))
        n = n if cmd.north_m is None else cmd.north_m
        e = e if cmd.east_m is None else cmd.east_m
        return self._hold_at(Target((n, e, 0.0), yaw))

    def _cmd_change_altitude(self, cmd: ChangeAltitude) -> CommandResult:  # type: ignore[override]
        if not self.flying:
            return _denied("Change altitude refused: not flying")
        if not (0.0 < cmd.altitude_m <= 100.0):
            return _denied(f"Change altitude refused: {cmd.altitude_m:g} m outside 0..100 m")
        return self._cmd_reposition(Reposition(altitude_m=cmd.altitude_m))

    def _cmd_attitude_target(self, cmd: AttitudeTarget) -> CommandResult:  # type: ignore
        values = (cmd.altitude_m, cmd.roll_rad, cmd.pitch_rad, cmd.yaw_rad)
        if not all(math.isfinite(v) for v in values):
            return _denied("Attitude target refused: non-finite value")
        if not self.flying:
            return _denied("Attitude target refused: not flying")
        tilt = math.radians(self.params["HGAR_TILT_MAX"])
        if abs(cmd.roll_rad) > tilt or abs(cmd.pitch_rad) > tilt:
            return _denied(f"Attitude target refused: tilt above HGAR_TILT_MAX "
                           f"({self.params['HGAR_TILT_MAX']:g} deg)")  # fmt: skip
        self.ctx.attitude_target = AttitudeTo(
            cmd.altitude_m, cmd.roll_rad, cmd.pitch_rad, cmd.yaw_rad, cmd.duration_s
        )
        return self._enter_hold()

    def _cmd_change_speed(self, cmd: ChangeSpeed) -> CommandResult:  # type: ignore[override]
        speed = cmd.speed_m_s
        if not math.isfinite(speed) or speed <= 0:
            self.ctx.speed_override_m_s = None
        else:
            self.ctx.speed_override_m_s = speed
        return ACCEPTED

    def _stationary_refusal(self) -> str | None:
        est = self.est
        assert est is not None
        p = self.params
        if abs(est.ground_speed_m_s) >= p["HGAR_STILL_V"] or est.speed_m_s >= p["HGAR_STILL_V"]:
            return "vehicle is moving"
        if abs(est.ground_yaw_rate_rad_s) >= p["HGAR_STILL_R"]:
            return "vehicle is turning"
        if isinstance(self._last_setpoint, (Drive, DriveTo)) and self._command.wheel_torque_n_m != (
            0.0,
            0.0,
        ):
            return "wheels are driven"
        return None

    def _cmd_transform(self, cmd: Transform) -> CommandResult:  # type: ignore[override]
        target = cmd.target
        if target not in (Configuration.GROUND, Configuration.AIR):
            return _denied(f"Transform refused: {target!r} is not a target configuration")
        if self.sequencer.active:
            if self.sequencer.target is target:
                return CommandResult(Result.IN_PROGRESS, None, self.sequencer.progress)
            return _busy("Transform refused: another transformation is running")
        if self.est is None or self.sensors is None:
            return _busy("Transform refused: no sensor data yet")
        if self.flying:
            return _denied("Transform refused: vehicle is flying; land first")
        if not self.armed:
            return _denied("Transform refused: vehicle is disarmed; arm first")
        if self.configuration is target and self.sequencer.fault is None:
            return ACCEPTED
        still = self._stationary_refusal()
        if still is not None:
            return _busy(f"Transform refused: {still}")
        if self.est.tilt_rad > math.radians(self.params["HGAR_TF_TILT_MAX"]):
            return _denied("Transform refused: tilt above the transform limit")
        if not self.sensors.manipulator_home:
            return _denied("Transform refused: manipulator not in its home position")
        health = self._health(self.est.t_s, self.sensors)
        if health.battery_low or health.battery_critical:
            return _denied("Transform refused: battery low")
        reason = self.sequencer.start(target, self.est.t_s, self.sensors.arms)
        if reason is not None:
            return _denied(f"Transform refused: {reason}")
        self._transform_command_active = True
        self._drain_sequencer()
        return CommandResult(Result.IN_PROGRESS, None, self.sequencer.progress)

    def _cmd_cancel_transform(self, cmd: CancelTransform) -> CommandResult:  # type: ignore
        if not self.sequencer.active:
            return _denied("Cancel refused: no transformation running")
        reason = self.sequencer.cancel(self.t_us * 1e-6)
        if reason is not None:
            return _denied(f"Cancel refused: {reason}")
        return ACCEPTED

    def _cmd_set_payload(self, cmd: SetPayload) -> CommandResult:  # type: ignore[override]
        reason = self.payload.set(cmd.payload_kg, PayloadSource.COMMANDED)
        if reason is not None:
            return _denied(f"Set payload refused: {reason}")
        self._emit(Severity.INFO, f"Payload set to {self.payload.state.payload_kg:.3f} kg")
        return ACCEPTED

    def _cmd_gripper(self, cmd: Gripper) -> CommandResult:  # type: ignore[override]
        if self.flying:
            return _denied("Gripper refused: the manipulator works only on the ground")
        if self.payload.grabbing:
            return _busy("Gripper refused: grab in progress")
        self._gripper_closed = cmd.grab
        if cmd.grab:
            self.payload.start_grab(self.t_us * 1e-6)
            self.ctx.gripper_busy = True
        else:
            self.payload.set(0.0, PayloadSource.GRIPPER)
            self._emit(Severity.INFO, "Gripper released: payload 0 kg")
        return ACCEPTED

    def _cmd_drive_to(self, cmd: DriveToCommand) -> CommandResult:  # type: ignore[override]
        if self.flying:
            return _denied("Drive refused: vehicle is flying")
        return self._cmd_reposition(Reposition(north_m=cmd.north_m, east_m=cmd.east_m))

    def _cmd_offboard(self, cmd: OffboardSetpoint) -> CommandResult:  # type: ignore[override]
        self.ctx.offboard = cmd
        self.ctx.offboard_t_s = self.t_us * 1e-6
        return ACCEPTED

    def _cmd_manual(self, cmd: ManualControl) -> CommandResult:  # type: ignore[override]
        self.ctx.manual = cmd
        self.ctx.manual_t_s = self.t_us * 1e-6
        return ACCEPTED

    def _cmd_gcs_heartbeat(self, cmd: GcsHeartbeat) -> CommandResult:  # type: ignore[override]
        self._gcs_t_s = self.t_us * 1e-6
        return ACCEPTED

    def _cmd_upload(self, cmd: UploadPlan) -> CommandResult:  # type: ignore[override]
        if (
            cmd.mission_type is MissionType.MISSION
            and self.mode_id is ModeId.MISSION
            and (self.executor.active)
        ):
            return _busy("Upload refused: mission running; switch mode first")
        reason = self.store.replace(cmd.mission_type, cmd.items)
        if reason is not None:
            return _denied(f"Plan refused: {reason}")
        if cmd.mission_type is MissionType.MISSION:
            self.executor.plan_replaced()
        return ACCEPTED

    def _cmd_set_current(self, cmd: SetMissionCurrent) -> CommandResult:  # type: ignore
        reason = self.executor.set_current(cmd.seq)
        return ACCEPTED if reason is None else _denied(reason)

    def _cmd_start_mission(self, cmd: StartMission) -> CommandResult:  # type: ignore[override]
        if not self.executor.has_plan():
            return _denied("Mission refused: no mission uploaded")
        reason = self.executor.set_current(cmd.first_seq)
        if reason is not None:
            return _denied(reason)
        if self.mode_id is ModeId.MISSION:
            self.modes[ModeId.MISSION].enter(self.ctx)
            return ACCEPTED
        return self._set_mode(ModeId.MISSION)

    def hold_reference(self, pos_ned_m: tuple[float, float, float], yaw_rad: float) -> None:
        """Research hook: hold ``pos_ned_m``/``yaw_rad`` with the reference stepped there at once.

        The vehicle must be armed and flying. Used to reproduce the paper's initial-error runs
        (e.g. yaw released 3 deg off its reference, MODEL.md 8), where a quintic hides the step.
        """
        if not (self.armed and self.flying):
            raise RuntimeError("hold_reference needs the vehicle armed and flying")
        n, e, d = pos_ned_m
        self._switch_mode(ModeId.HOLD, force=True)
        hold = self.modes[ModeId.HOLD]
        assert isinstance(hold, HoldMode)
        hold.target = Target(pos_ned_m, yaw_rad)
        self.flight.step_reference(self.t_us * 1e-6, n, e, -d, yaw_rad)
        self._was_flight_active = True

    # ------------------------------------------------------------------ telemetry
    def landed_state(self) -> LandedState:
        if self.flying:
            if self.mode_id is ModeId.LAND or (
                self.mode_id is ModeId.RETURN
                and getattr(self.modes[ModeId.RETURN], "phase", "") == "land"
            ):
                return LandedState.LANDING
            if self.mode_id is ModeId.TAKEOFF:
                return LandedState.TAKEOFF
            return LandedState.IN_AIR
        if self.armed and self.mode_id is ModeId.TAKEOFF:
            return LandedState.TAKEOFF
        return LandedState.ON_GROUND

    def snapshot(self) -> TelemetrySnapshot:
        """A consistent view of the vehicle for every telemetry stream."""
        s = self.sensors
        est = self.est
        if s is None or est is None:
            raise RuntimeError("snapshot() before the first update()")
        prearm = None
        if not self.armed:
            prearm = arming_denial(self._arming_context())
        health = getattr(self, "_health_flags", Health())
        target = None
        hold = self.modes[ModeId.HOLD]
        if self.mode_id is ModeId.HOLD and isinstance(hold, HoldMode) and hold.target:
            target = hold.target.pos_ned_m
        mp = self.payload.mass
        omega_max = self.rotor.omega_max_rad_s
        cmd_w = self._command.rotor_omega_rad_s
        thrust_frac = sum(w * w for w in cmd_w) / (4.0 * omega_max * omega_max)
        gps = s.gps
        return TelemetrySnapshot(
            t_us=self.t_us,
            armed=self.armed,
            mode=self.mode_id,
            configuration=self.configuration,
            landed_state=self.landed_state(),
            pos_ned_m=est.pos_ned_m,
            vel_ned_m_s=est.vel_ned_m_s,
            euler_rad=est.euler_rad,
            quat_wxyz=est.quat_wxyz,
            omega_frd_rad_s=est.omega_frd_rad_s,
            origin=self.origin,
            home_ned_m=self.ctx.home_ned_m,
            home_yaw_rad=self.home_yaw_rad,
            gps_lat_deg=gps.lat_deg,
            gps_lon_deg=gps.lon_deg,
            gps_alt_amsl_m=gps.alt_amsl_m,
            gps_vel_ned_m_s=gps.vel_ned_m_s,
            gps_fix_type=gps.fix_type,
            gps_satellites=gps.satellites,
            gps_eph_m=gps.eph_m,
            gps_epv_m=gps.epv_m,
            baro_pressure_pa=s.baro.pressure_pa,
            baro_temperature_c=s.baro.temperature_c,
            battery_voltage_v=s.battery.voltage_v,
            battery_current_a=s.battery.current_a,
            battery_consumed_ah=s.battery.consumed_ah,
            battery_remaining_frac=s.battery.remaining_frac,
            rotor_omega_rad_s=s.rotor_omega_rad_s,
            rotor_omega_cmd_rad_s=cmd_w,
            throttle_frac=thrust_frac,
            arm_angle_rad=s.arms.angle_rad,
            arm_rate_rad_s=s.arms.rate_rad_s,
            arm_locked=s.arms.locked,
            transform_phase=int(self.sequencer.phase),
            transform_phase_name=self.sequencer.phase_name,
            transform_progress=self.sequencer.progress,
            payload_kg=self.payload.state.payload_kg,
            payload_source=self.payload.state.source,
            cg_frd_m=mp.cg_frd_m,
            gripper_closed=self._gripper_closed,
            gripper_force_n=s.gripper_force_n,
            health=health,
            prearm_ok=prearm is None,
            prearm_reason=prearm,
            mission_current_seq=self.executor.current_seq,
            mission_count=len(self.store.get(MissionType.MISSION)),
            mission_active=self.executor.active,
            target_pos_ned_m=target,
            failsafe_active=self._failsafe_reason,
            plans=self.store.plans(),
            truth=s.ideal,
            estimator=self.estimator.status if self.ekf_enabled else None,
        )
