"""Example mission, step by step: fold for driving, drive out and back, unfold, hop, land.

Run it against a running ``hgar-fc`` (any speed; every wait is in vehicle time):

    .venv/bin/hgar-fc --lockstep &
    .venv/bin/python ground_station/scripts/fold_and_drive.py

The transformation is MAV_CMD_HGAR_TRANSFORM (IN_PROGRESS acks, then ACCEPTED); driving uses
MAV_CMD_DO_REPOSITION at altitude 0, which in ground configuration is a drive target. CI runs it
(tests/e2e/test_scripts.py); it exits 0 when every step was reached, 1 otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys

from ground_station.cli import default_url
from ground_station.client import Client, VehicleError, connect

TOLERANCE_M = 0.1


def drive_to(c: Client, north_m: float, east_m: float) -> None:
    c.goto(north_m, east_m, 0.0)
    c.wait_for(
        lambda c: (
            math.dist(c.position_ned_m[:2], (north_m, east_m)) < TOLERANCE_M
            and math.hypot(*c.velocity_ned_m_s[:2]) < 0.02
        ),
        timeout_s=60.0,
        what=f"drive to ({north_m:g}, {east_m:g})",
    )
    print(f"t = {c.vehicle_time_s:6.1f} s  parked at N {north_m:g} E {east_m:g}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instance", type=int, default=0)
    parser.add_argument("--url", help="default: the vehicle's GCS port of --instance")
    parser.add_argument("--distance", type=float, default=3.0, help="drive distance, m")
    args = parser.parse_args(argv)
    try:
        with connect(args.url or default_url(args.instance)) as c:
            print(f"connected to sysid {c.target_system}, configuration {c.configuration}")
            c.wait_armable()  # a noisy vehicle is not ready for its first seconds
            c.arm()
            ack = c.transform("ground")
            print(f"t = {c.vehicle_time_s:6.1f} s  folded, progress {list(ack.in_progress)}")
            drive_to(c, args.distance, 0.0)
            drive_to(c, args.distance, args.distance)
            drive_to(c, 0.0, 0.0)
            c.sleep(0.5)
            ack = c.transform("air")
            print(f"t = {c.vehicle_time_s:6.1f} s  unfolded, progress {list(ack.in_progress)}")
            c.takeoff(1.5)
            c.wait_altitude(1.5, 0.1, timeout_s=30.0)
            print(f"t = {c.vehicle_time_s:6.1f} s  hop to {c.altitude_m:.2f} m")
            c.land()
            c.wait_disarmed(timeout_s=60.0)
            print(f"t = {c.vehicle_time_s:6.1f} s  landed and disarmed")
    except (VehicleError, TimeoutError) as exc:
        print(f"fold_and_drive: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
