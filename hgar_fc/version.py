"""The project version, a leaf: ``hgar_fc.__version__``, ``hgar-fc --version`` and the MAVLink
AUTOPILOT_VERSION.flight_custom_version read it here (pyproject.toml carries the same string; a
test keeps the two equal)."""

__version__ = "0.1.0"
