"""Mission plan files for the ``mission`` scenario: a QGC ``.plan`` (or WPL) -> firmware items.

Role: read the file with the ground station's reader (``ground_station.plan_files``, which gives the
MISSION_ITEM_INT rows QGroundControl would upload) and turn every row into a firmware
``MissionItem`` with the vehicle's own wire conversion (``hgar_fc.mavlink.convert``), so a campaign
flies a plan exactly as the emulator flies it after an upload. The plan is then offered to a
throwaway ``Simulation``, which refuses what the firmware would refuse, before any run starts.

Positions in global frames are placed relative to the vehicle's start: the plan's
``plannedHomePosition`` (QGC writes it) or the scenario's ``home`` option; its altitude is the
AMSL reference of GLOBAL (AMSL) items. Local-frame plans need no home. No docs/model.md equation.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from hgar_fc.firmware.types import GeoOrigin, MissionItem
from hgar_fc.simulation import CommandRefusedError, Simulation

NO_ORIGIN = GeoOrigin(0.0, 0.0, 0.0)
"""Stands in for the origin of a plan without global-frame items (it is not used)."""


def _planned_home(text: str) -> list[float] | None:
    try:
        home = json.loads(text)["mission"]["plannedHomePosition"]
    except (ValueError, KeyError, TypeError):
        return None
    if isinstance(home, list) and len(home) == 3 and all(isinstance(v, (int, float)) for v in home):
        return [float(v) for v in home]
    return None


def load_plan(
    path: Path, home: list[float] | None, configuration: str
) -> tuple[tuple[MissionItem, ...], str]:
    """(firmware mission items, digest of the file and home) of a plan file.

    Raises ValueError naming the file and the item for anything the vehicle would refuse."""
    from ground_station.plan_files import GLOBAL_FRAMES, read_plan
    from hgar_fc.mavlink.convert import mission_item_from_wire

    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"cannot read plan {path}: {exc}") from None
    rows = read_plan(path)  # PlanFileError is a ValueError naming the file and row
    if not rows:
        raise ValueError(f"{path}: the plan has no mission items")
    start = home if home is not None else _planned_home(text)
    if start is None and any(row.frame in GLOBAL_FRAMES for row in rows):
        raise ValueError(
            f"{path}: global-frame items need a home; the file has no plannedHomePosition, "
            "so give [scenario] home = [lat_deg, lon_deg, alt_amsl_m]"
        )
    origin = GeoOrigin(*start) if start is not None else NO_ORIGIN
    items = []
    for seq, row in enumerate(rows):
        item: Any = mission_item_from_wire(
            seq,
            row.frame,
            row.command,
            *row.params,
            row.x,
            row.y,
            row.z,
            origin,
            autocontinue=int(row.autocontinue),
        )
        if not isinstance(item, MissionItem):
            raise ValueError(f"{path}: item {seq}: {item.reason}")
        items.append(item)
    try:
        Simulation(configuration=configuration).upload_mission(items)
    except CommandRefusedError as exc:
        raise ValueError(f"{path}: the vehicle refuses the plan: {exc}") from None
    digest = hashlib.sha256(json.dumps([text, start]).encode()).hexdigest()
    return tuple(items), digest
