"""The mode registry: one line per mode. Adding a mode is one file plus one line here."""

from __future__ import annotations

from hgar_fc.firmware.modes.altitude import AltitudeMode
from hgar_fc.firmware.modes.base import Mode
from hgar_fc.firmware.modes.hold import HoldMode
from hgar_fc.firmware.modes.land import LandMode
from hgar_fc.firmware.modes.mission import MissionExecutor, MissionMode
from hgar_fc.firmware.modes.offboard import OffboardMode
from hgar_fc.firmware.modes.position import PositionMode
from hgar_fc.firmware.modes.rtl import ReturnMode
from hgar_fc.firmware.modes.takeoff import TakeoffMode
from hgar_fc.firmware.types import ModeId


def build_modes(executor: MissionExecutor) -> dict[ModeId, Mode]:
    """Instantiate every mode, keyed by its id."""
    modes: list[Mode] = [
        PositionMode(),
        AltitudeMode(),
        HoldMode(),
        TakeoffMode(),
        LandMode(),
        ReturnMode(),
        MissionMode(executor),
        OffboardMode(),
    ]
    return {m.mode_id: m for m in modes}
