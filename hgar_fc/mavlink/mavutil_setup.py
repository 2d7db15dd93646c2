"""Make pymavlink's ``mavutil`` (and MAVProxy) decode the HGAR dialect, in MAVLink 2.

Role: docs/mavlink.md 1 and 8. ``mavutil.set_dialect`` / ``mavlink_connection(dialect=...)`` only
find
modules named ``pymavlink.dialects.v20.<name>`` (with MAVLINK20 set) or ``...v10.<name>``.
``register_hgar_dialect`` registers the generated MAVLink 2 module under both names (in
``sys.modules`` only; pymavlink's installed files and the environment are not touched), so a
``dialect="hgar"`` connection speaks MAVLink 2 whatever MAVLINK20 says. Nothing happens at import:
clients call it when they connect. No units here.

Command line: ``python -m hgar_fc.mavlink.mavutil_setup mavproxy [MAVProxy options]`` starts
MAVProxy in this process with the dialect registered and ``--dialect hgar`` added, so MAVProxy
shows HGAR_STATUS and names MAV_CMD_HGAR_* with no change to the pymavlink installation.
``python -m hgar_fc.mavlink.mavutil_setup TOOL [options]`` does the same for the log tools that
pymavlink and MAVProxy install as scripts (``mavlogdump.py``, ``mavmission.py``,
``MAVExplorer.py``, ... found beside this interpreter or on PATH; the ``.py`` may be left out):
they then name HGAR_STATUS, ESC_STATUS and CURRENT_MODE instead of ``UNKNOWN_<id>``.
"""

from __future__ import annotations

import runpy
import shutil
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from hgar_fc.mavlink.transport import size_udp_receive_buffer

DIALECT_NAME = "hgar"
CLIENT_RX_BUFFER_BYTES = 4 << 20
"""Receive buffer a client's UDP socket asks for (the kernel caps it at net.core.rmem_max): a
``--lockstep`` vehicle sends its telemetry many times faster than real time, and the default
(208 KiB, a few hundred small datagrams with the kernel's per-datagram overhead) fills in the
tens of milliseconds a Python client's thread may not run."""


def enlarge_receive_buffer(conn: Any) -> None:
    """Give a pymavlink UDP connection's socket ``CLIENT_RX_BUFFER_BYTES``; other connections
    (TCP, serial, logs) are left as they are."""
    size_udp_receive_buffer(getattr(conn, "port", None), CLIENT_RX_BUFFER_BYTES)


def register_hgar_dialect() -> ModuleType:
    """Make ``pymavlink.dialects.v20.hgar`` and ``...v10.hgar`` importable; return the module.

    Idempotent; connections created afterwards with ``dialect="hgar"`` decode HGAR messages.
    """
    import pymavlink.dialects.v10 as v10
    import pymavlink.dialects.v20 as v20

    from hgar_fc.mavlink.dialect import hgar

    for package in (v10, v20):
        sys.modules[f"{package.__name__}.{DIALECT_NAME}"] = hgar
        setattr(package, DIALECT_NAME, hgar)
    return hgar


def use_hgar_dialect() -> ModuleType:
    """Register the HGAR dialect and select it in mavutil; return the ``mavutil`` module."""
    register_hgar_dialect()
    from pymavlink import mavutil

    mavutil.set_dialect(DIALECT_NAME)
    return mavutil


def _udp_with_large_buffers() -> None:
    """Every ``mavutil.mavudp`` made in this process from now on gets the larger receive
    buffer (MAVProxy opens its connections itself)."""
    from pymavlink import mavutil

    if getattr(mavutil.mavudp, "_hgar_large_buffers", False):
        return
    original = mavutil.mavudp.__init__

    def init(self: Any, *args: Any, **kwargs: Any) -> None:
        original(self, *args, **kwargs)
        enlarge_receive_buffer(self)

    mavutil.mavudp.__init__ = init
    mavutil.mavudp._hgar_large_buffers = True


def run_mavproxy(args: list[str]) -> None:
    """Run MAVProxy's command line in this process with the HGAR dialect registered and UDP
    receive buffers sized for a lockstep vehicle (``CLIENT_RX_BUFFER_BYTES``)."""
    register_hgar_dialect()
    _udp_with_large_buffers()
    sys.argv = ["mavproxy.py", "--dialect", DIALECT_NAME, *args]
    runpy.run_module("MAVProxy.mavproxy", run_name="__main__", alter_sys=True)


_DIALECT_OPTION_TOOLS = frozenset({"mavlogdump.py"})
"""Tools with a ``--dialect`` option of their own (default ardupilotmega): it is set to hgar."""


def find_tool(name: str) -> Path | None:
    """The installed script ``name`` (``.py`` added if missing): beside ``sys.executable`` (a
    virtual environment's bin/) first, then on PATH."""
    script = name if name.endswith(".py") else f"{name}.py"
    here = Path(sys.executable).parent / script
    if here.is_file():
        return here
    found = shutil.which(script)
    return Path(found) if found else None


def run_tool(name: str, args: list[str]) -> None:
    """Run the pymavlink/MAVProxy script ``name`` in this process with the dialect registered."""
    path = find_tool(name)
    if path is None:
        raise FileNotFoundError(f"{name}: no such pymavlink or MAVProxy tool installed")
    register_hgar_dialect()
    if path.name in _DIALECT_OPTION_TOOLS and not any(a.startswith("--dialect") for a in args):
        args = ["--dialect", DIALECT_NAME, *args]
    sys.argv = [str(path), *args]
    runpy.run_path(str(path), run_name="__main__")


USAGE = (
    "usage: python -m hgar_fc.mavlink.mavutil_setup mavproxy [MAVProxy options]\n"
    "       python -m hgar_fc.mavlink.mavutil_setup TOOL [options]   "
    "(mavlogdump.py, mavmission.py, MAVExplorer.py, ...)"
)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args or args[0] in ("-h", "--help"):
        print(USAGE, file=sys.stderr)
        return 2
    if args[0] == "mavproxy":
        run_mavproxy(args[1:])
        return 0
    try:
        run_tool(args[0], args[1:])
    except FileNotFoundError as exc:
        print(f"{exc}\n{USAGE}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
