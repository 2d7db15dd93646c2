"""A user's mission script: fly to an inspection point, land there, fold, drive home, unfold.

The HGAR flies over what it cannot drive across and drives where flying would waste energy. This
mission takes off, flies to a point north/east of home, lands, folds its arms for driving, drives
back to home on its wheels, unfolds and disarms. It talks to the vehicle through
``ground_station.client``, so every wait counts vehicle seconds and the same script works at real
time, at ``--speedup N`` and in lockstep.

Run it against a vehicle (``.venv/bin/hgar-fc``; its GCS endpoint is udpout:127.0.0.1:18570):

    .venv/bin/python inspection.py udpout:127.0.0.1:18570 --north 3 --east 1

It exits 0 when the vehicle is home, unfolded and disarmed, 1 with the reason otherwise.
``tests/test_inspection.py`` tests it against the pytest plugin's ``hgar_vehicle``.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass

from ground_station.client import Client, VehicleError, connect

POSITION_TOLERANCE_M = 0.15
ALTITUDE_TOLERANCE_M = 0.1
PARKED_SPEED_M_S = 0.02
HOVER_SPEED_M_S = 0.1
"""Settled in the hover: a vehicle told to land while still flying at speed lands where it
stops, past the point."""


class MissionRefusedError(RuntimeError):
    """The vehicle is not in a state this mission can start from."""


@dataclass(frozen=True)
class Step:
    """One finished step: its name, the vehicle time it ended at and where the vehicle was."""

    name: str
    vehicle_time_s: float
    pos_ned_m: tuple[float, float, float]


def _arrive(c: Client, north_m: float, east_m: float, down_m: float | None, what: str) -> None:
    def there(c: Client) -> bool:
        n, e, d = c.position_ned_m
        close = math.dist((n, e), (north_m, east_m)) < POSITION_TOLERANCE_M
        level = down_m is None or abs(d - down_m) < POSITION_TOLERANCE_M
        limit = PARKED_SPEED_M_S if down_m is None else HOVER_SPEED_M_S
        slow = math.hypot(*c.velocity_ned_m_s[:2]) < limit
        return close and level and slow

    c.wait_for(there, timeout_s=60.0, what=what)


def run(c: Client, north_m: float, east_m: float, altitude_m: float = 2.0) -> list[Step]:
    """Fly the mission on a connected client; returns the steps in order."""
    c.wait_message("HGAR_STATUS")  # the configuration is known from the first one on
    if c.configuration != "air":
        raise MissionRefusedError(
            f"vehicle is in {c.configuration} configuration; it must start unfolded"
        )
    if c.armed:
        raise MissionRefusedError("vehicle is already armed; start from the ground, disarmed")
    steps: list[Step] = []

    def done(name: str) -> None:
        steps.append(Step(name, c.vehicle_time_s, c.position_ned_m))

    c.wait_armable()  # a vehicle on noisy sensors is not ready for its first seconds
    c.arm()
    c.takeoff(altitude_m)
    c.wait_altitude(altitude_m, ALTITUDE_TOLERANCE_M, timeout_s=30.0)
    done("takeoff")
    c.goto(north_m, east_m, altitude_m)
    _arrive(c, north_m, east_m, -altitude_m, "the inspection point")
    done("fly out")
    c.land()
    c.wait_disarmed(timeout_s=60.0)  # the vehicle disarms itself after touching down
    done("land")
    c.arm()  # folding needs the rotors: armed on the ground
    c.transform("ground")
    done("fold")
    c.goto(0.0, 0.0, 0.0)  # in ground configuration a reposition is a drive target
    _arrive(c, 0.0, 0.0, None, "home on the wheels")
    done("drive home")
    c.transform("air")
    done("unfold")
    c.disarm()
    done("disarm")
    return steps


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("url", help="the vehicle's MAVLink URL, e.g. udpout:127.0.0.1:18570")
    parser.add_argument("--north", type=float, default=3.0, help="inspection point north, m")
    parser.add_argument("--east", type=float, default=1.0, help="inspection point east, m")
    parser.add_argument("--altitude", type=float, default=2.0, help="flight altitude, m")
    args = parser.parse_args(argv)
    try:
        with connect(args.url) as c:
            for step in run(c, args.north, args.east, args.altitude):
                n, e, d = step.pos_ned_m
                where = f"N {n:5.2f} E {e:5.2f} D {d:5.2f}"
                print(f"t = {step.vehicle_time_s:6.1f} s  {step.name:<10}  {where}")
    except (MissionRefusedError, VehicleError, TimeoutError) as exc:
        print(f"inspection: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
