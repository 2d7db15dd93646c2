"""The latest streamed inputs of a pilot or a ground station: sticks, Offboard setpoints, speed.

Role: one small store with one writer -- the command handlers (``ManualControl``,
``OffboardSetpoint``, ``ChangeSpeed`` / a reposition's speed) -- and readers that only read: the
modes (through ``ModeInputs``) and the supervisor (manual-control loss). Times are the firmware's
vehicle time [s] of the last sample; "fresh" means younger than the loss time parameter
(COM_RC_LOSS_T, COM_OF_LOSS_T). No docs/model.md equation.
"""

from __future__ import annotations

import math

from hgar_fc.firmware.types import ManualControl, OffboardSetpoint


class PilotInputs:
    """Latest sticks and Offboard setpoint with their arrival times; the speed override."""

    __slots__ = ("manual", "manual_t_s", "offboard", "offboard_t_s", "speed_override_m_s")

    def __init__(self) -> None:
        self.manual: ManualControl | None = None
        self.manual_t_s = -math.inf
        self.offboard: OffboardSetpoint | None = None
        self.offboard_t_s = -math.inf
        self.speed_override_m_s: float | None = None
        """A commanded horizontal speed limit below MPC_XY_VEL_MAX (None: the parameter's)."""

    def fresh_manual(self, t_s: float, loss_s: float) -> ManualControl | None:
        """The sticks when they arrived within ``loss_s`` before ``t_s``, else None."""
        if self.manual is not None and t_s - self.manual_t_s <= loss_s:
            return self.manual
        return None

    def fresh_offboard(self, t_s: float, loss_s: float) -> OffboardSetpoint | None:
        """The Offboard setpoint when it arrived within ``loss_s`` before ``t_s``, else None."""
        if self.offboard is not None and t_s - self.offboard_t_s <= loss_s:
            return self.offboard
        return None
