"""The one place where the viewer gets the HGAR MAVLink dialect.

Role: every other module of ``hgar_view`` imports the generated dialect module (message classes,
enums, ``MAVLink`` parser) from here, so that moving to another home of the dialect is a one-line
change below. The viewer reads the vehicle only from the wire: the dialect is the whole contract
it shares with the emulator (docs/mavlink.md 5). No units here.
"""

from __future__ import annotations

from types import ModuleType

from hgar_fc.mavlink.mavutil_setup import register_hgar_dialect

hgar: ModuleType = register_hgar_dialect()
"""The generated HGAR dialect (``hgar_fc.mavlink.dialect.hgar``), registered with pymavlink."""


def enum_label(enum: str, value: int, prefix: str | None = None) -> str:
    """Short name of an enum value, e.g. ``HGAR_CONFIGURATION`` 1 -> ``GROUND``; unknown -> the
    number. ``prefix`` defaults to the enum name plus ``_``."""
    entry = hgar.enums.get(enum, {}).get(value)
    if entry is None or entry.name.endswith("_ENUM_END"):
        return str(value)
    cut = f"{enum}_" if prefix is None else prefix
    return entry.name[len(cut) :] if entry.name.startswith(cut) else entry.name
