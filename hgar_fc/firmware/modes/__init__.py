"""Flight and drive modes (docs/mavlink.md 4): one file per mode, registered in registry.py."""
