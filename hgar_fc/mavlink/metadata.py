"""Component metadata (MAVLink "Component Metadata Protocol"): general and parameter JSON files.

Role: docs/mavlink.md 3.10. QGroundControl 4.x asks for COMPONENT_METADATA (397) with
MAV_CMD_REQUEST_MESSAGE, falling back to the deprecated COMPONENT_INFORMATION (395); both give
the ``mftp://`` URI and the CRC of the general metadata file, which lists the parameter metadata
file with its own URI and CRC. Both files are generated once from the vehicle's parameter
definitions (``ParamDef``: name, type, units, range, description, default, choices), so the
names, units, ranges and descriptions a ground station shows are the registry's, never a second
copy. The JSON follows the MAVLink ``general.schema.json`` and ``parameter.schema.json``
(format version 3, the schema's minimum). CRCs are the FTP server's CalcFileCRC32 (``ftp_crc32``),
so a client can check a file it downloaded against the CRC it was announced with.
No docs/model.md equation.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.ftp import ftp_crc32
from hgar_fc.params import ParamDef, ParamType
from hgar_fc.version import __version__

METADATA_DIR = "metadata"
GENERAL_FILE = "general.json"
PARAMETER_FILE = "parameters.json"
GENERAL_URI = f"mftp://{METADATA_DIR}/{GENERAL_FILE}"
PARAMETER_URI = f"mftp://{METADATA_DIR}/{PARAMETER_FILE}"
"""QGC strips ``mftp://`` (and an optional ``[;comp=N]``) and asks the FTP server for the rest."""

PARAMETER_FORMAT_VERSION = 3
GENERAL_FORMAT_VERSION = 1


class CompMetadataType(IntEnum):
    """COMP_METADATA_TYPE (common.xml; not in pymavlink 2.4.50)."""

    GENERAL = 0
    PARAMETER = 1


GROUPS: tuple[tuple[str, str], ...] = (
    ("SIM_", "Simulation"),
    ("HGAR_", "HGAR"),
    ("SR_", "Telemetry rates"),
    ("EKF_", "Estimator"),
    ("MPC_", "Multicopter position control"),
    ("COM_", "Commander"),
    ("NAV_", "Navigation"),
    ("BAT_", "Battery"),
    ("MIS_", "Mission"),
    ("RTL_", "Return mode"),
    ("SYS_", "System"),
)
"""Name prefix -> the group QGC's parameter editor shows it under (PX4's group names)."""

_TYPES = {ParamType.INT32: "Int32", ParamType.REAL32: "Float"}


def group_of(name: str) -> str:
    """The parameter's group: the first matching prefix of ``GROUPS``, else "Other"."""
    return next((group for prefix, group in GROUPS if name.startswith(prefix)), "Other")


def _decimals(pdef: ParamDef) -> int:
    """Display decimals: enough for three significant digits of the smallest non-zero bound."""
    if pdef.ptype is ParamType.INT32:
        return 0
    bounds = (pdef.default, pdef.min_value, pdef.max_value)
    scales = [abs(v) for v in bounds if v and math.isfinite(v)]
    if not scales:
        return 3
    return max(1, min(7, 2 - math.floor(math.log10(min(scales)))))


def _number(value: float, ptype: ParamType) -> int | float:
    return int(value) if ptype is ParamType.INT32 else float(value)


def parameter_entry(pdef: ParamDef) -> dict[str, Any]:
    """One ``parameters`` item of parameter.schema.json."""
    short = pdef.description.partition(". ")[0]
    entry: dict[str, Any] = {
        "name": pdef.name,
        "type": _TYPES[pdef.ptype],
        "shortDesc": short.rstrip("."),
        "longDesc": pdef.description,
        "units": pdef.units,
        "default": _number(pdef.default, pdef.ptype),
        "decimalPlaces": _decimals(pdef),
        "group": group_of(pdef.name),
    }
    if math.isfinite(pdef.min_value):
        entry["min"] = _number(pdef.min_value, pdef.ptype)
    if math.isfinite(pdef.max_value):
        entry["max"] = _number(pdef.max_value, pdef.ptype)
    if pdef.choices:
        entry["values"] = [{"value": v, "description": text} for v, text in pdef.choices]
    return entry


def parameter_json(defs: Iterable[ParamDef]) -> bytes:
    """parameters.json (COMP_METADATA_TYPE_PARAMETER)."""
    doc = {
        "version": PARAMETER_FORMAT_VERSION,
        "parameters": [parameter_entry(d) for d in defs],
    }
    return json.dumps(doc, indent=1, sort_keys=False).encode("ascii")


def _semver(version: str) -> str:
    """major.minor.patch of the project version (the schema's pattern), 0.0.0 if none."""
    m = re.match(r"(\d+)\.(\d+)(?:\.(\d+))?", version)
    if m is None:
        return "0.0.0"
    return f"{m.group(1)}.{m.group(2)}.{m.group(3) or 0}"


def general_json(parameter_file_crc: int) -> bytes:
    """general.json (COMP_METADATA_TYPE_GENERAL): vendor, model, version and the files."""
    doc = {
        "version": GENERAL_FORMAT_VERSION,
        "vendorName": "hgar-fc",
        "modelName": "HGAR hybrid ground aerial robot (emulated)",
        "firmwareVersion": _semver(__version__),
        "metadataTypes": [
            {
                "type": int(CompMetadataType.PARAMETER),
                "uri": PARAMETER_URI,
                "fileCrc": parameter_file_crc,
            }
        ],
    }
    return json.dumps(doc, indent=1).encode("ascii")


@dataclass(frozen=True)
class ComponentMetadata:
    """The two files with their CRCs, and the messages that announce them."""

    general: bytes
    general_crc: int
    parameters: bytes
    parameters_crc: int

    @classmethod
    def build(cls, defs: Iterable[ParamDef]) -> ComponentMetadata:
        params = parameter_json(defs)
        params_crc = ftp_crc32(params)
        general = general_json(params_crc)
        return cls(general, ftp_crc32(general), params, params_crc)

    def component_metadata(self, time_boot_ms: int) -> Any:
        """COMPONENT_METADATA (397)."""
        return hgar.MAVLink_component_metadata_message(
            time_boot_ms, self.general_crc, GENERAL_URI.encode("ascii")
        )

    def component_information(self, time_boot_ms: int) -> Any:
        """COMPONENT_INFORMATION (395, deprecated): the same general file, no peripherals."""
        return hgar.MAVLink_component_information_message(
            time_boot_ms, self.general_crc, GENERAL_URI.encode("ascii"), 0, b""
        )
