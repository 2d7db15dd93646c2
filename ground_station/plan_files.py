"""Mission files for ``hgar-gcs mission upload FILE``: QGroundControl ``.plan`` and QGC WPL 110.

Role: turn a plan file into the client's ``WireItem`` rows (docs/mavlink.md 3 mission protocol); the
vehicle validates the items (its wire conversion ``mission_item_from_wire``) and refuses what
it cannot fly with a MAV_MISSION_RESULT. Units as in the files: latitude/longitude in degrees
(sent as degE7), altitude in metres in the item's frame. No docs/model.md equation applies.

* ``.plan`` (JSON, QGC's own format): ``mission.items`` of ``"type": "SimpleItem"`` with
  ``command``, ``frame``, ``params`` (7 values, ``null`` for NaN) and ``autoContinue``. Complex
  items (surveys, structure scans) are refused: QGC expands them only when it uploads itself.
* ``.txt``/``.waypoints`` (``QGC WPL 110``, MAVProxy ``wp save``): one row per item,
  ``seq current frame command p1 p2 p3 p4 x y z autocontinue``, tab or space separated. Every row
  is uploaded; ArduPilot files start with a home row 0, which a PX4-style vehicle would take as
  item 0, so remove it from such files.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from ground_station.client import WireItem, mavlink
from hgar_fc.dialect import deg_to_e7

WPL_HEADER = "QGC WPL 110"
LOCAL_XY_SCALE = 1e4
"""MISSION_ITEM_INT x/y in MAV_FRAME_LOCAL_NED: metres x 1e4 (MAVLink common.xml)."""
GLOBAL_FRAMES = frozenset(
    {
        mavlink.MAV_FRAME_GLOBAL,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mavlink.MAV_FRAME_GLOBAL_INT,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
        mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)


class PlanFileError(ValueError):
    """The file cannot be read as a plan; the message names the file, the row and why."""


def _number(value: Any) -> float:
    return math.nan if value is None else float(value)


def _xy(frame: int, x: float, y: float) -> tuple[int, int]:
    if frame in GLOBAL_FRAMES:
        return deg_to_e7(x), deg_to_e7(y)
    if frame == mavlink.MAV_FRAME_LOCAL_NED:
        return round(x * LOCAL_XY_SCALE), round(y * LOCAL_XY_SCALE)
    return (0 if math.isnan(x) else round(x)), (0 if math.isnan(y) else round(y))


def _item(frame: int, command: int, p: list[float], autocontinue: bool) -> WireItem:
    x, y = _xy(frame, p[4], p[5])
    return WireItem(frame, command, (p[0], p[1], p[2], p[3]), x, y, p[6], autocontinue)


def read_qgc_plan(text: str, name: str = "plan") -> list[WireItem]:
    try:
        doc = json.loads(text)
        raw_items = doc["mission"]["items"]
    except (ValueError, KeyError, TypeError) as exc:
        raise PlanFileError(f"{name}: not a QGC .plan file ({exc})") from None
    items = []
    for i, raw in enumerate(raw_items):
        kind = raw.get("type", "SimpleItem") if isinstance(raw, dict) else None
        if kind != "SimpleItem":
            raise PlanFileError(f"{name}: item {i} is a {kind!r}; only SimpleItems are uploaded")
        try:
            params = [_number(v) for v in raw["params"]]
            if len(params) != 7:
                raise ValueError(f"{len(params)} params, 7 expected")
            items.append(
                _item(
                    int(raw["frame"]),
                    int(raw["command"]),
                    params,
                    bool(raw.get("autoContinue", True)),
                )
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise PlanFileError(f"{name}: item {i}: {exc}") from None
    return items


def read_wpl(text: str, name: str = "plan") -> list[WireItem]:
    lines = [ln.strip() for ln in text.splitlines()]
    if not lines or not lines[0].startswith(WPL_HEADER):
        raise PlanFileError(f"{name}: first line must be {WPL_HEADER!r}")
    items = []
    for lineno, line in enumerate(lines[1:], 2):
        if not line:
            continue
        fields = line.split()
        if len(fields) != 12:
            raise PlanFileError(f"{name}: line {lineno}: {len(fields)} fields, 12 expected")
        try:
            frame, command = int(fields[2]), int(fields[3])
            params = [float(f) for f in fields[4:11]]
            autocontinue = bool(int(fields[11]))
        except ValueError as exc:
            raise PlanFileError(f"{name}: line {lineno}: {exc}") from None
        items.append(_item(frame, command, params, autocontinue))
    return items


def read_plan(path: Path) -> list[WireItem]:
    """Items of a ``.plan`` (JSON) or QGC WPL 110 file, by content."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise PlanFileError(f"{path}: {exc}") from None
    if text.lstrip().startswith("{"):
        return read_qgc_plan(text, str(path))
    return read_wpl(text, str(path))
