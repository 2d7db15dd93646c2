"""Make pymavlink's ``mavutil`` (and MAVProxy) decode the HGAR dialect, in MAVLink 2.

Role: MAVLINK.md 1 and 8. ``mavutil`` starts in MAVLink 1 on the ``all`` dialect unless MAVLINK20
is set before it is imported, and ``mavutil.set_dialect`` / ``mavlink_connection(dialect=...)`` only
find modules named ``pymavlink.dialects.v20.<name>``. ``use_hgar_dialect`` sets MAVLINK20=1 and
MAVLINK_DIALECT=hgar, registers the generated module under ``pymavlink.dialects.v20.hgar`` (in
``sys.modules`` only; pymavlink's installed files are not touched) and selects it. No units here.

Command line: ``python -m hgar_fc.mavlink.mavutil_setup mavproxy [MAVProxy options]`` starts
MAVProxy in this process with the dialect registered and ``--dialect hgar`` added, so MAVProxy
shows HGAR_STATUS and names MAV_CMD_HGAR_* with no change to the pymavlink installation.
"""

from __future__ import annotations

import os
import runpy
import sys
from types import ModuleType

DIALECT_NAME = "hgar"
_V20_PACKAGE = "pymavlink.dialects.v20"


def register_hgar_dialect() -> ModuleType:
    """Set MAVLINK20=1 and make ``pymavlink.dialects.v20.hgar`` importable; return the module.

    Call it before ``from pymavlink import mavutil`` so that mavutil's import-time dialect is
    HGAR in MAVLink 2; calling it later works too, for connections created afterwards.
    """
    os.environ["MAVLINK20"] = "1"
    os.environ["MAVLINK_DIALECT"] = DIALECT_NAME
    import pymavlink.dialects.v20 as v20

    from hgar_fc.mavlink.dialect import hgar

    sys.modules[f"{_V20_PACKAGE}.{DIALECT_NAME}"] = hgar
    setattr(v20, DIALECT_NAME, hgar)
    return hgar


def use_hgar_dialect() -> ModuleType:
    """Register the HGAR dialect and select it in mavutil; return the ``mavutil`` module."""
    register_hgar_dialect()
    from pymavlink import mavutil

    mavutil.set_dialect(DIALECT_NAME)
    return mavutil


def run_mavproxy(args: list[str]) -> None:
    """Run MAVProxy's command line in this process with the HGAR dialect registered."""
    register_hgar_dialect()
    sys.argv = ["mavproxy.py", "--dialect", DIALECT_NAME, *args]
    runpy.run_module("MAVProxy.mavproxy", run_name="__main__", alter_sys=True)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args or args[0] != "mavproxy":
        print(
            "usage: python -m hgar_fc.mavlink.mavutil_setup mavproxy [MAVProxy options]",
            file=sys.stderr,
        )
        return 2
    run_mavproxy(args[1:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
