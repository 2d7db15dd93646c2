"""hgar-fc: a MAVLink flight-controller emulator for the Hybrid Ground Aerial Robot.

``hgar_fc.Simulation`` is the in-process closed loop (imported lazily, so that importing a leaf
module such as ``hgar_fc.airframe`` does not pull in the plant and the firmware).
"""

from __future__ import annotations

from typing import Any

from hgar_fc import kernel as _kernel
from hgar_fc.version import __version__

_kernel.install()  # before any kernel module is imported (docs/performance.md 4)

__all__ = ["CommandRefusedError", "Simulation", "__version__"]


def __getattr__(name: str) -> Any:
    if name in ("Simulation", "CommandRefusedError"):
        from hgar_fc import simulation

        return getattr(simulation, name)
    raise AttributeError(f"module 'hgar_fc' has no attribute {name!r}")
