"""The firmware's parts and the few operations that span them (arm, disarm, switch mode, publish).

Role: what the facade (``firmware.Firmware``), the command table (``commands``) and the supervisor
share: the controllers, the sequencer, the payload belief, the plans and the mission executor, the
modes, the pilot inputs and the supervisor, plus the facts of the latest tick (estimate,
configuration, flying, setpoint, actuator command). ``publish`` turns those facts into the
``VehicleStatus`` everyone else reads (docs/architecture.md "One tick"). Operations here change
state; they never judge a command (the command table does that on the status).
"""

from __future__ import annotations

import dataclasses
import math

from hgar_fc.airframe import Airframe, RotorConstants, preset
from hgar_fc.firmware.driving import GroundDriver
from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.estimator import Estimator, EstimatorConfig
from hgar_fc.firmware.estimator.params import estimator_config
from hgar_fc.firmware.failsafe import FailsafeConfig
from hgar_fc.firmware.flight import FlightController, FlightGains, FlightLimits
from hgar_fc.firmware.modes.base import ModeInputs, ModeRequest
from hgar_fc.firmware.modes.manager import ModeManager
from hgar_fc.firmware.modes.mission import MissionExecutor
from hgar_fc.firmware.modes.registry import build_modes
from hgar_fc.firmware.parameters import PRESET_NAMES, apply_preset
from hgar_fc.firmware.payload import EstimateUse, PayloadBelief
from hgar_fc.firmware.payload_estimator import PayloadEstimate, PayloadEstimator
from hgar_fc.firmware.pilot import PilotInputs
from hgar_fc.firmware.plans import MissionStore
from hgar_fc.firmware.rest import RestFilter
from hgar_fc.firmware.router import SetpointRouter
from hgar_fc.firmware.setpoints import IDLE, Drive, DriveTo, Idle, Setpoint
from hgar_fc.firmware.status import VehicleStatus, landed_state
from hgar_fc.firmware.supervisor import Supervisor
from hgar_fc.firmware.transform import TransformEventKind, TransformSequencer
from hgar_fc.firmware.types import (
    Configuration,
    Event,
    GeoOrigin,
    LongCommand,
    LongCommandFinished,
    ModeId,
    Result,
    Severity,
    StatusEvent,
)
from hgar_fc.interfaces import ACTUATORS_SAFE, ActuatorCommand, SensorFrame, Vec3
from hgar_fc.params import ParamRegistry

_new_status = tuple.__new__

FIRMWARE_RATE_HZ = 500
"""The fast loop's rate; the supervisor's task rates divide it."""
NO_DRAG = (0.0, 0.0, 0.0)
FULL = frozenset({Configuration.AIR, Configuration.GROUND})
_DRIVE_SETPOINTS = (Drive, DriveTo)
"""The setpoints served by the ground driver (whose wheel torque ``wheels_driven`` reports)."""

_TRANSFORM_RESULTS = {
    TransformEventKind.DONE: Result.ACCEPTED,
    TransformEventKind.CANCELLED: Result.CANCELLED,
    TransformEventKind.FAULT: Result.FAILED,
}
"""The final answer of a Transform command by how the sequencer's run ended."""


class FirmwareCore:
    """Parts, tick facts and state-changing operations of one HGAR flight controller."""

    def __init__(
        self,
        params: ParamRegistry,
        origin: GeoOrigin,
        airframe: Airframe,
        rotor: RotorConstants,
        payload_kg: float,
    ) -> None:
        self.params = params
        self.origin = origin
        self.airframe = airframe
        self.rotor = rotor
        self.events: list[Event] = []
        self.payload = PayloadBelief(payload_kg)
        self._payload_version = self.payload.version
        mp = self.payload.mass
        self.payload_estimator = PayloadEstimator(
            airframe.table_i.robot_mass_kg,
            airframe.gravity_m_s2,
            rotor.k_t_n_s2,
            airframe.arm_length_m,
            payload_kg,
            (mp.cg_frd_m[0], mp.cg_frd_m[1]),
        )
        self.estimate_use = EstimateUse()
        self._pld_rate_kg_s = 0.0
        self.pld_mode = 0
        """PLD_EST_MODE: 0 off, 1 estimate only, 2 estimate and use."""
        self.flight = FlightController(
            self.payload.mass, rotor, airframe.gravity_m_s2, airframe.rotor_spin
        )
        self.driver = GroundDriver(airframe.ground)
        self.rest = RestFilter()
        """The odometry the at-rest test reads (docs/model.md 6.4), stepped once per tick."""
        self.router = SetpointRouter(self.flight, self.driver, rotor)
        self.sequencer = TransformSequencer(
            airframe.arm, rotor, params["HGAR_ARM_KP"], params["HGAR_ARM_KD"]
        )
        self.store = MissionStore()
        self.executor = MissionExecutor(self.store, self.post)
        self.modes = ModeManager(build_modes(self.executor), self.notify, self.post)
        self.pilot = PilotInputs()
        self.supervisor = Supervisor(params, self.pilot, self, FIRMWARE_RATE_HZ)
        # Facts of the latest tick.
        self.t_us = 0
        self.sensors: SensorFrame | None = None
        self.est: Estimate | None = None
        self.estimator = Estimator(self._estimator_config(), origin.lat_deg, origin.lon_deg)
        self.ekf_enabled = params["EKF_EN"] == 1
        self.configuration = Configuration.GROUND
        self.arms_locked_full = False
        self._arms_key: tuple | None = None
        self.flying = False
        self.setpoint: Setpoint = IDLE
        self.command: ActuatorCommand = ACTUATORS_SAFE
        # Vehicle state the operations change.
        self.armed = False
        self.gripper_closed = True
        self.transform_commanded = False
        """A Transform command awaits its LongCommandFinished."""
        self.home_set = False
        self.home_ned_m: Vec3 = (0.0, 0.0, 0.0)
        self.home_yaw_rad = 0.0
        self.params_dirty = True
        params.subscribe("", self._on_param_change)
        self.refresh_params()
        self.status = self.publish()

    # ------------------------------------------------------------------ parameters
    def detach(self) -> None:
        """Stop following parameter changes (this firmware is being replaced by a reboot)."""
        self.params.unsubscribe(self._on_param_change)

    def _on_param_change(self, name: str, value: float) -> None:
        if name == "HGAR_GAIN_PRESET":
            apply_preset(self.params, preset(PRESET_NAMES[int(value)]))
        elif name == "PLD_EST_MODE" and int(value) == 2:
            self.payload.explicit = False  # hands the belief to the estimator (precedence rule)
        self.params_dirty = True

    def refresh_params(self) -> None:
        """Push parameter values into the controllers (after any change, before the next use)."""
        p = self.params
        drag = self.airframe.drag
        comp = p["HGAR_DRAG_COMP"] == 1
        self.router.gains = FlightGains(
            kp_att=(p["HGAR_ROLL_KP"], p["HGAR_PITCH_KP"], p["HGAR_YAW_KP"]),
            kd_att=(p["HGAR_ROLL_KD"], p["HGAR_PITCH_KD"], p["HGAR_YAW_KD"]),
            kp_alt=p["HGAR_ALT_KP"],
            kd_alt=p["HGAR_ALT_KD"],
            kp_xy=p["HGAR_XY_KP"],
            kd_xy=p["HGAR_XY_KD"],
            k_f=drag.k_f_n_s_m if comp else NO_DRAG,
            k_fa=drag.k_fa_n_m_s_rad if comp else NO_DRAG,
            ki_xy=p["HGAR_XY_KI"],
            ki_alt=p["HGAR_ALT_KI"],
            ki_att=p["HGAR_ATT_KI"],
        )
        self.pld_mode = int(p["PLD_EST_MODE"])
        self._pld_rate_kg_s = p["PLD_EST_RATE"]
        self._configure_payload_estimator()
        self.flight.set_filter_bandwidth(p["HGAR_TILT_FILT"])
        self.flight.set_limits(
            FlightLimits(
                speed_xy_m_s=p["MPC_XY_VEL_MAX"],
                speed_up_m_s=p["MPC_Z_VEL_MAX_UP"],
                speed_down_m_s=p["MPC_Z_VEL_MAX_DN"],
                accel_xy_m_s2=p["MPC_ACC_HOR"],
                accel_z_m_s2=p["MPC_ACC_VERT"],
                yaw_accel_rad_s2=p["HGAR_YAW_ACC_MAX"],
                tilt_rad=math.radians(p["HGAR_TILT_MAX"]),
            )
        )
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
        self.supervisor.config = FailsafeConfig(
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
        self.params_dirty = False

    def _configure_payload_estimator(self) -> None:
        """PLD_EST_* tuning, the drag the controllers cancel, the believed inertia, the rotor
        bounds of flight (docs/payload_estimation.md 4)."""
        p = self.params
        gains = self.router.gains
        assert gains is not None
        inertia = self.payload.mass.inertia_frd_kg_m2
        self.payload_estimator.configure(
            p["PLD_EST_TAU"],
            p["PLD_EST_SIG"],
            gains.k_f[2],
            (gains.k_fa[0], gains.k_fa[1]),
            (inertia[0], inertia[1]),
            self.rotor.omega_idle_rad_s,
            self.rotor.omega_max_rad_s,
        )

    def update_payload_estimate(self, t_s: float, dt_s: float, sensors: SensorFrame) -> None:
        """PLD_EST_MODE 1 and 2: one estimator tick while the flight controller flies in AIR
        (docs/payload_estimation.md 4); mode 2 moves the belief towards a converged estimate."""
        est = self.est
        assert est is not None
        pe = self.payload_estimator
        if (
            self.router.flight_active
            and self.flying
            and est.valid
            and self.configuration is Configuration.AIR
            and not self.sequencer.active
        ):
            vel_d = est.vel_ned_m_s[2]
            if pe.step(t_s, sensors.rotor_omega_rad_s, est.quat_wxyz, vel_d, est.omega_frd_rad_s):
                use = self.estimate_use
                text = use.announce(pe.estimate, pe.changes)
                if text:
                    self.notify(Severity.INFO, text)
                text = use.disagreement(self.payload, pe.estimate)
                if text:
                    self.notify(Severity.WARNING, text)
        else:
            pe.interrupt()
        use, payload = self.estimate_use, self.payload
        if self.pld_mode == 2 and use.due(payload, pe.estimate):
            text = use.step(payload, pe.estimate, True, self._pld_rate_kg_s, dt_s)
            if text:
                self.notify(Severity.INFO, text)
            self.apply_belief()

    @property
    def payload_estimate(self) -> PayloadEstimate | None:
        """The estimator's output, None while PLD_EST_MODE is 0."""
        return self.payload_estimator.estimate if self.pld_mode else None

    def _estimator_config(self) -> EstimatorConfig:
        k_f = self.airframe.drag.k_f_n_s_m if self.params["HGAR_DRAG_COMP"] == 1 else NO_DRAG
        return estimator_config(
            self.params, self.airframe.ground, self.payload.mass.mass_kg, (k_f[0], k_f[1])
        )

    def estimator_ready(self) -> bool:
        """EKF_EN = 0 flies on the truth; otherwise aligned, settled and, to fly, positioned."""
        if not self.ekf_enabled:
            return True
        status = self.estimator.status
        if self.configuration is Configuration.AIR:
            return status.ready
        return status.attitude_ready

    # ------------------------------------------------------------------ events
    def notify(self, severity: Severity, text: str) -> None:
        self.events.append(StatusEvent(severity, text))

    def post(self, event: Event) -> None:
        self.events.append(event)

    # ------------------------------------------------------------------ tick facts
    def set_home(self, est: Estimate) -> None:
        self.home_set = True
        n, e, _ = est.pos_ned_m
        self.home_ned_m = (n, e, 0.0)
        self.home_yaw_rad = est.yaw_rad

    def update_payload(self, t_s: float, sensors: SensorFrame) -> None:
        """A grab in progress weighs the payload; a new belief re-derives the mass (MODEL 5.5)."""
        payload = self.payload
        if payload.grabbing:
            text = payload.update_grab(t_s, sensors.gripper_force_n)
            if text:
                self.notify(Severity.INFO, text)
        if payload.version != self._payload_version:  # the common tick: no call at all
            self.apply_belief()

    def apply_belief(self) -> None:
        """A new belief re-derives the mass properties of the controllers, the mixer, the
        estimators (docs/model.md 5.5)."""
        payload = self.payload
        if payload.version != self._payload_version:
            self._payload_version = payload.version
            self.flight.set_mass(payload.mass)
            self.estimator.configure(self._estimator_config())
            if self.router.gains is not None:
                self._configure_payload_estimator()

    def classify_configuration(self, sensors: SensorFrame) -> None:
        """The configuration after the sequencer stepped: TO_* while it runs, else what the arms
        show (classified again only when they moved, or the sequencer's fault changed)."""
        seq = self.sequencer
        arms = sensors.arms
        if seq.active:
            self.configuration = seq.configuration
            self._arms_key = None
            full = seq.configuration_from_arms(arms) in FULL
            self.arms_locked_full = full
            return
        key = (arms.angle_rad, arms.locked, seq.fault)
        if key != self._arms_key:  # the arms rarely move: classify them only when they do
            self._arms_key = key
            self.configuration = seq.configuration_from_arms(arms)
            self.arms_locked_full = self.configuration in FULL

    def sequencer_changed(self) -> None:
        """After a command started, cancelled or aborted a run: its messages out, and the
        configuration classified again, so the status published next is already true."""
        self.drain_sequencer()
        if self.sensors is not None:
            self.classify_configuration(self.sensors)

    def drain_sequencer(self) -> None:
        """The sequencer's messages as status texts; its end as the Transform command's answer."""
        for kind, text in self.sequencer.drain_events():
            result = _TRANSFORM_RESULTS.get(kind)
            if result is None or not self.transform_commanded:
                self.notify(Severity.INFO, text)
                continue
            self.transform_commanded = False
            accepted = result is Result.ACCEPTED
            self.notify(Severity.INFO if accepted else Severity.ERROR, text)
            self.post(
                LongCommandFinished(LongCommand.TRANSFORM, result, None if accepted else text)
            )

    def mode_inputs(self) -> ModeInputs | None:
        """What a mode reads, from the current facts (None before the first sensor frame)."""
        est = self.est
        if est is None:
            return None
        t_s = self.t_us * 1e-6
        seq = self.sequencer
        driver = self.driver
        transforming = seq.active
        return _new_status(  # tuple.__new__, as in publish(): the fields in ModeInputs' order
            ModeInputs,
            (
                t_s,
                est,
                seq.configuration if transforming else self.configuration,
                self.armed,
                self.flying,
                self.home_ned_m,
                self.flight.reference_done(t_s),
                driver.target if driver.reached else None,
                transforming,
                self.payload.grabbing,
                self.params,
                self.pilot,
                not self.ekf_enabled or self.estimator.status.position_valid,
            ),
        )

    def publish(self) -> VehicleStatus:
        """Build the ``VehicleStatus`` from the facts as they stand, and make it the current one.

        Runs at least once per tick (docs/architecture.md 2), so it is written for CPython speed:
        every part bound to a local once, no property or method call where an attribute holds the
        answer (the estimator's are asked only while it flies, EKF_EN = 1), and the fields given
        as two tuple displays: a display of more than 30 items is compiled to a list built item
        by item, while two shorter ones are built on the stack and joined in one step.
        """
        seq = self.sequencer
        modes = self.modes
        mode = modes.current
        mode_id = modes.current_id
        armed = self.armed
        flying = self.flying
        command = self.command
        setpoint = self.setpoint
        kind = setpoint.__class__
        t_us = self.t_us
        driver = self.driver
        executor = self.executor
        supervisor = self.supervisor
        payload = self.payload
        ekf = self.ekf_enabled
        rest = self.rest
        # tuple.__new__ directly: the NamedTuple's generated __new__ is one more Python call
        # per tick (the fast loop, docs/architecture.md 2); the field order is VehicleStatus's.
        status = self.status = _new_status(
            VehicleStatus,
            (  # noqa: RUF005 (two displays, not one of 31 items: see the docstring)
                t_us,
                armed,
                mode_id,
                modes.current_name,
                modes.current_arming_allowed,
                seq.configuration if seq.active else self.configuration,
                self.arms_locked_full,
                landed_state(flying, armed, mode_id, mode.landing()),
                flying,
                self.est,
                self.sensors,
                command,
                self.home_ned_m,
                self.home_yaw_rad,
                seq.status(),
                payload.state,
            )
            + (
                self.gripper_closed,
                payload.grabbing,
                supervisor.health,
                supervisor.failsafe_reason,
                executor.active,
                executor.finished,
                executor.current_seq,
                mode.position_target(),
                self.flight.reference_done(t_us * 1e-6),
                driver.target if driver.reached else None,
                kind is Idle,
                kind in _DRIVE_SETPOINTS and command.wheel_torque_n_m != (0.0, 0.0),
                self.estimator.status if ekf else None,
                self.estimator_ready() if ekf else True,  # on the truth: ready (EKF_EN = 0)
                setpoint,
                rest.ground_speed_m_s,
                rest.yaw_rate_rad_s,
            ),
        )
        return status

    # ------------------------------------------------------------------ operations
    def switch_mode(self, mode: ModeId, request: ModeRequest | None = None) -> None:
        """Enter ``mode`` unchecked (a failsafe, a disarm, a research hook)."""
        self.modes.switch(mode, self.mode_inputs(), request)

    def arm(self, force: bool) -> None:
        self.armed = True
        self.supervisor.on_armed(self.flying)
        if not self.flying and self.est is not None:
            self.set_home(self.est)
        if self.sequencer.fault and force:
            self.notify(Severity.WARNING, "Armed with a transformation fault: transform only")
        self.notify(Severity.INFO, "Armed")
        inp = self.mode_inputs()
        if inp is not None:
            self.modes.current.enter(inp, None)

    def disarm(self, text: str) -> None:
        self.armed = False
        self.pilot.speed_override_m_s = None
        self.supervisor.on_disarmed()
        self.router.flight_active = False
        if self.sequencer.active:
            self.sequencer.abort("disarmed during transformation")
            self.sequencer_changed()
        self.notify(Severity.INFO, text)
        if not self.modes.current.arming_allowed:
            # Landed by Land or Return: leave a mode that would refuse the next arming, so that
            # "arm, take off" works again with no mode change (what MAVSDK scripts expect).
            self.switch_mode(ModeId.HOLD)
