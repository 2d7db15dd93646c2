"""Example mission, step by step: arm, take off, fly a square, change altitude, land, disarm.

Run it against a running ``hgar-fc`` (any speed; every wait is in vehicle time):

    .venv/bin/hgar-fc --lockstep &
    .venv/bin/python ground_station/scripts/fly_and_land.py

Positions are metres north/east of the vehicle's origin, altitudes metres above home. CI runs it
(tests/e2e/test_scripts.py); it exits 0 when every step was reached, 1 otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys

from ground_station.cli import default_url
from ground_station.client import VehicleError, connect

TOLERANCE_M = 0.15


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instance", type=int, default=0)
    parser.add_argument("--url", help="default: the vehicle's GCS port of --instance")
    parser.add_argument("--altitude", type=float, default=3.0, help="flight altitude, m")
    parser.add_argument("--side", type=float, default=4.0, help="side of the square, m")
    args = parser.parse_args(argv)
    alt, side = args.altitude, args.side
    try:
        with connect(args.url or default_url(args.instance)) as c:
            print(f"connected to sysid {c.target_system}, mode {c.mode}")
            c.wait_armable()  # a noisy vehicle is not ready for its first seconds
            c.arm()
            c.takeoff(alt)
            c.wait_altitude(alt, TOLERANCE_M, timeout_s=30.0)
            print(f"t = {c.vehicle_time_s:6.1f} s  hovering at {c.altitude_m:.2f} m")
            for north, east in ((side, 0.0), (side, side), (0.0, side), (0.0, 0.0)):
                c.goto(north, east, alt)
                c.wait_for(
                    lambda c, n=north, e=east: (
                        math.dist(c.position_ned_m, (n, e, -alt)) < TOLERANCE_M
                    ),
                    timeout_s=40.0,
                    what=f"corner ({north:g}, {east:g})",
                )
                print(f"t = {c.vehicle_time_s:6.1f} s  at corner N {north:g} E {east:g}")
            c.set_altitude(alt + 1.0)
            c.wait_altitude(alt + 1.0, TOLERANCE_M, timeout_s=20.0)
            print(f"t = {c.vehicle_time_s:6.1f} s  climbed to {c.altitude_m:.2f} m")
            c.land()
            c.wait_disarmed(timeout_s=60.0)
            print(f"t = {c.vehicle_time_s:6.1f} s  landed and disarmed")
    except (VehicleError, TimeoutError) as exc:
        print(f"fly_and_land: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
