"""hgar-view: a live 3D view of running HGAR vehicles in the browser, and replay of a tlog.

A ground-side MAVLink client (like ``ground_station``): it reads the vehicles only from the wire
and draws them with viser from the airframe data. See docs/viewer.md.
"""

from __future__ import annotations

__version__ = "0.1.0"
