"""Earth's magnetic field at a location: the degree-1 (tilted dipole) terms of IGRF-13 at 2020.0.

Role: one copy of the reference field, shared by the magnetometer model (``hgar_fc.sim.sensors``)
and the firmware's estimator (as PX4 looks the declination up from its WMM table), so that the
simulated compass and the heading reference agree (docs/estimator.md 2.4). Imports nothing
internal.

With the geocentric colatitude theta, longitude phi and r = a (the reference radius) the
dipole potential V = a (g10 cos theta + (g11 cos phi + h11 sin phi) sin theta) gives

    X (north) = -g10 sin theta + (g11 cos phi + h11 sin phi) cos theta
    Y (east)  = g11 sin phi - h11 cos phi
    Z (down)  = -2 (g10 cos theta + (g11 cos phi + h11 sin phi) sin theta)

The dipole is within about 10 % of the full model in strength and a few degrees in inclination;
its declination can differ from the real one by up to ~15 deg, which does not matter here since
the sensor and the estimator use the same field.
"""

from __future__ import annotations

import math

IGRF13_G10_NT = -29404.8
IGRF13_G11_NT = -1450.9
IGRF13_H11_NT = 4652.5
NT_PER_GAUSS = 1e5


def field_ned_gauss(lat_deg: float, lon_deg: float) -> tuple[float, float, float]:
    """The field (north, east, down) [gauss] at a location on the reference sphere."""
    theta = math.radians(90.0 - lat_deg)
    phi = math.radians(lon_deg)
    ct, st = math.cos(theta), math.sin(theta)
    a = IGRF13_G11_NT * math.cos(phi) + IGRF13_H11_NT * math.sin(phi)
    x = -IGRF13_G10_NT * st + a * ct
    y = IGRF13_G11_NT * math.sin(phi) - IGRF13_H11_NT * math.cos(phi)
    z = -2.0 * (IGRF13_G10_NT * ct + a * st)
    return (x / NT_PER_GAUSS, y / NT_PER_GAUSS, z / NT_PER_GAUSS)


def declination_rad(lat_deg: float, lon_deg: float) -> float:
    """Angle from true north to magnetic north, > 0 east [rad]."""
    x, y, _ = field_ned_gauss(lat_deg, lon_deg)
    return math.atan2(y, x)
