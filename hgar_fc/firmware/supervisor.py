"""The supervisor: land detection, health, failsafe and auto-disarm, as tasks with declared rates.

Role: PX4 commander's watchdog side, judged on the same ``VehicleStatus`` as every command. It
runs at the end of each firmware tick, right after the status is published; each row of
``SUPERVISOR_TASKS`` runs at its own rate (a divisor of the 500 Hz firmware rate):

  ============  ======  =======================================================================
  task          rate    job
  ============  ======  =======================================================================
  landing       500 Hz  lift-off / touch-down edges: "Landed", the auto-disarm count's start
  health        50 Hz   health flags (False == healthy): GPS, IMU, battery, GCS link, sticks,
                        transformation fault, arm locks (timeouts are seconds, not milliseconds)
  failsafe      50 Hz   the ordered failsafe decision of ``failsafe.decide``; a new, more severe
                        action switches mode (never while transforming); "cleared" when it ends
  auto_disarm   500 Hz  disarm COM_DISARM_LAND after a landing, counting only time spent idle on
                        the ground in flight configuration
  ============  ======  =======================================================================

It acts only through ``SupervisorActions`` (switch mode, disarm, say something) and reports
whether what it publishes (health, failsafe) changed, so the firmware republishes the status only
then. No docs/model.md equation; thresholds are the parameters of docs/mavlink.md 7.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from hgar_fc.firmware.failsafe import FailsafeAction, FailsafeConfig, FailsafeInput, decide
from hgar_fc.firmware.pilot import PilotInputs
from hgar_fc.firmware.status import VehicleStatus
from hgar_fc.firmware.types import Configuration, Health, ModeId, Severity
from hgar_fc.params import ParamRegistry

FAILSAFE_MODES: dict[FailsafeAction, ModeId] = {
    FailsafeAction.HOLD: ModeId.HOLD,
    FailsafeAction.RETURN: ModeId.RETURN,
    FailsafeAction.LAND: ModeId.LAND,
}
"""The mode each failsafe action switches to (WARN only says so)."""

STICK_MODES = frozenset({ModeId.POSITION, ModeId.ALTITUDE})
"""Modes flown on MANUAL_CONTROL sticks: only there is their loss a failsafe."""


class SupervisorActions(Protocol):
    """What the supervisor may do to the vehicle."""

    def switch_mode(self, mode: ModeId) -> None: ...

    def disarm(self, text: str) -> None: ...

    def notify(self, severity: Severity, text: str) -> None: ...


@dataclass(frozen=True, slots=True)
class SupervisorTask:
    """One row of the supervisor's task table: ``run(supervisor, status)`` at ``rate_hz``."""

    name: str
    rate_hz: int
    run: Callable[[Supervisor, VehicleStatus], bool]
    """Returns True when it changed what the status reports (health, failsafe, armed, mode)."""


class Supervisor:
    """Land detection, health, failsafe and auto-disarm of one vehicle."""

    def __init__(
        self,
        params: ParamRegistry,
        pilot: PilotInputs,
        actions: SupervisorActions,
        firmware_rate_hz: int,
    ) -> None:
        bad = [t.name for t in SUPERVISOR_TASKS if firmware_rate_hz % t.rate_hz]
        if bad:
            raise ValueError(f"supervisor task rates must divide {firmware_rate_hz} Hz: {bad}")
        self._params = params
        self._pilot = pilot
        self._actions = actions
        self._schedule = [[0, 1_000_000 // t.rate_hz, t.run] for t in SUPERVISOR_TASKS]
        """Per task, in table order: [next due time (us), period (us), run]."""
        self.config = FailsafeConfig(0, 0, 0)
        self.health = Health()
        self.failsafe = FailsafeAction.NONE
        self.failsafe_reason: str | None = None
        self._gcs_t_s: float | None = None
        self._was_flying = False
        self._lifted_since_arm = False
        self._landed_since_s: float | None = None

    # -- inputs the command handlers feed
    def gcs_heartbeat(self, t_s: float) -> None:
        """A ground station's heartbeat arrived (the GCS link-loss failsafe's clock)."""
        self._gcs_t_s = t_s

    def on_armed(self, flying: bool) -> None:
        """Armed: the auto-disarm count starts only after a lift-off (unless armed in the air)."""
        self._lifted_since_arm = flying
        self._landed_since_s = None

    def on_disarmed(self) -> None:
        self._lifted_since_arm = False

    # -- the tick
    def step(self, status: VehicleStatus) -> bool:
        """Run the tasks due at ``status.t_us``; True when one changed what the status shows."""
        t_us = status.t_us
        changed = False
        for task in self._schedule:  # one flat list per task: this runs every tick
            if t_us >= task[0]:
                task[0] = t_us + task[1]
                if task[2](self, status):
                    changed = True
        return changed

    def _landing(self, s: VehicleStatus) -> bool:
        flying = s.flying
        if flying is self._was_flying:  # no edge (both are bools): the common tick
            return False
        if flying and not self._was_flying:
            self._lifted_since_arm = True
            self._landed_since_s = None
        elif not flying and self._was_flying:
            self._landed_since_s = s.t_us * 1e-6
            self._actions.notify(Severity.INFO, "Landed")
        self._was_flying = flying
        return False

    def _health(self, s: VehicleStatus) -> bool:
        sensors = s.sensors
        if sensors is None:
            return False
        p = self._params
        t_s = s.t_us * 1e-6
        soc = sensors.battery.remaining_frac
        pilot = self._pilot
        health = Health(
            gps_unhealthy=sensors.gps.fix_type < 3,
            imu_unhealthy=not all(math.isfinite(v) for v in sensors.imu.gyro_frd_rad_s),
            battery_low=soc < p["BAT_LOW_THR"],
            battery_critical=soc < p["BAT_CRIT_THR"],
            gcs_link_lost=self._gcs_t_s is not None and t_s - self._gcs_t_s > p["COM_DL_LOSS_T"],
            manual_control_lost=(
                pilot.manual is not None and t_s - pilot.manual_t_s > p["COM_RC_LOSS_T"]
            ),
            transform_fault=s.transform.fault is not None,
            arms_unlocked=not s.arms_locked_full,
            position_lost=s.estimator is not None and not s.estimator.position_valid,
            estimator_unhealthy=s.estimator is not None and not s.estimator.ready,
        )
        if health == self.health:
            return False
        self.health = health
        return True

    def _failsafe(self, s: VehicleStatus) -> bool:
        before = (self.failsafe, self.failsafe_reason)
        if not s.armed:  # a disarmed vehicle has nothing to fail safe; arming re-evaluates
            self.failsafe, self.failsafe_reason = FailsafeAction.NONE, None
            return before != (self.failsafe, self.failsafe_reason)
        manual_in_use = self._pilot.manual is not None and s.mode in STICK_MODES
        decision = decide(
            FailsafeInput(self.health, s.configuration, not s.flying, manual_in_use), self.config
        )
        if decision.action is FailsafeAction.NONE:
            if self.failsafe is not FailsafeAction.NONE:
                self._actions.notify(Severity.NOTICE, f"Failsafe cleared: {self.failsafe_reason}")
            self.failsafe, self.failsafe_reason = FailsafeAction.NONE, None
            return before != (self.failsafe, self.failsafe_reason)
        if decision.action <= self.failsafe:
            return False
        self.failsafe, self.failsafe_reason = decision.action, decision.reason
        severe = decision.action >= FailsafeAction.RETURN
        self._actions.notify(
            Severity.CRITICAL if severe else Severity.WARNING,
            f"Failsafe: {decision.reason}, {decision.action.name.lower()}",
        )
        mode = FAILSAFE_MODES.get(decision.action)
        if mode is not None and not s.transform.active:  # Hold again: stop where it is
            self._actions.switch_mode(mode)
        return True

    def _auto_disarm(self, s: VehicleStatus) -> bool:
        """Whatever the vehicle does next on its wheels (a transformation, driving, a mission that
        goes on) restarts the count, since for the HGAR landing is often not the end of the job."""
        if not s.armed or s.flying or not self._lifted_since_arm:
            return False
        delay = self._params["COM_DISARM_LAND"]
        if delay < 0:
            return False
        t_s = s.t_us * 1e-6
        busy = (
            s.transform.active
            or s.configuration is not Configuration.AIR
            or not s.setpoint_idle
            or (s.mode is ModeId.MISSION and s.mission_active)
        )
        if busy:
            self._landed_since_s = t_s
            return False
        if self._landed_since_s is not None and t_s - self._landed_since_s >= delay:
            self._actions.disarm("Disarmed after landing")
            return True
        return False


SUPERVISOR_TASKS: tuple[SupervisorTask, ...] = (
    SupervisorTask("landing", 500, Supervisor._landing),
    SupervisorTask("health", 50, Supervisor._health),
    SupervisorTask("failsafe", 50, Supervisor._failsafe),
    SupervisorTask("auto_disarm", 500, Supervisor._auto_disarm),
)
"""The supervisor's task table, in run order."""
