"""hgar-fc: a MAVLink flight-controller emulator for the Hybrid Ground Aerial Robot."""

__version__ = "0.1.0"
