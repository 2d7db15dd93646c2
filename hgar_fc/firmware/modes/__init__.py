"""Flight and drive modes (MAVLINK.md 4): one file per mode, registered in registry.py."""
