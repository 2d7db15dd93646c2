"""``hgar-gcs``: a few ground-station verbs on the command line, over ``ground_station.client``.

Role: one command per verb for shell use and CI (docs/mavlink.md 3-5): ``status``, ``arm``,
``disarm``, ``takeoff [ALT]``, ``land``, ``mode NAME``, ``transform ground|air``, ``payload KG``,
``param get|set|list``, ``mission upload FILE [--start]``. It connects to the vehicle's own GCS
port by default (``udpout:127.0.0.1:18570+N``), so it works while QGroundControl holds 14550.
Timeouts are in vehicle seconds. Exit status: 0 done, 1 refused/timed out (the vehicle's reason
is printed), 2 usage. Units: metres above home, kg. No docs/model.md equation applies.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from ground_station.client import MODES, Client, VehicleError, connect
from ground_station.plan_files import PlanFileError, read_plan
from hgar_fc.dialect import GCS_LOCAL_PORT_BASE

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2


def default_url(instance: int) -> str:
    """The vehicle's GCS socket of ``--instance N`` (learned as a link from our heartbeat)."""
    return f"udpout:127.0.0.1:{GCS_LOCAL_PORT_BASE + instance}"


STATUS_MESSAGES = (
    "HEARTBEAT",
    "HGAR_STATUS",
    "LOCAL_POSITION_NED",
    "GLOBAL_POSITION_INT",
    "BATTERY_STATUS",
)
"""What ``status`` reads; BATTERY_STATUS, the slowest, comes at 1 Hz."""


def _status(c: Client, args: argparse.Namespace) -> str:
    c.wait_for(
        lambda c: all(c.latest(m) is not None for m in STATUS_MESSAGES), 3.0, "status telemetry"
    )
    bat = c.latest("BATTERY_STATUS")
    remaining = "?" if bat is None else f"{bat.battery_remaining}%"
    n, e, _ = c.position_ned_m
    return (
        f"sysid {c.target_system}: {'armed' if c.armed else 'disarmed'}, mode {c.mode}, "
        f"configuration {c.configuration}, position N {n:.2f} E {e:.2f} m, "
        f"altitude {c.altitude_m:.2f} m, battery {remaining}, t = {c.vehicle_time_s:.1f} s"
    )


def _arm(c: Client, args: argparse.Namespace) -> str:
    c.arm(force=args.force)
    return "armed"


def _disarm(c: Client, args: argparse.Namespace) -> str:
    c.disarm(force=args.force)
    return "disarmed"


def _takeoff(c: Client, args: argparse.Namespace) -> str:
    c.takeoff(args.altitude)
    if args.wait:
        target = args.altitude if args.altitude is not None else c.get_param("MIS_TAKEOFF_ALT")
        c.wait_altitude(target, 0.1, args.timeout)
        return f"at {c.altitude_m:.2f} m"
    return "taking off"


def _land(c: Client, args: argparse.Namespace) -> str:
    c.land()
    if args.wait:
        c.wait_disarmed(args.timeout)
        return "landed and disarmed"
    return "landing"


def _mode(c: Client, args: argparse.Namespace) -> str:
    c.set_mode(args.name)
    return f"mode {args.name}"


def _transform(c: Client, args: argparse.Namespace) -> str:
    ack = c.transform(args.target, timeout_s=args.timeout)
    steps = " ".join(str(p) for p in ack.in_progress)
    return f"configuration {args.target} (progress {steps} -> {ack.result_name})"


def _payload(c: Client, args: argparse.Namespace) -> str:
    c.set_payload(args.kg)
    return f"payload {args.kg:g} kg"


def _param(c: Client, args: argparse.Namespace) -> str:
    if args.action == "get":
        return f"{args.name} {c.get_param(args.name):g}"
    if args.action == "set":
        return f"{args.name} {c.set_param(args.name, args.value):g}"
    plist = c.fetch_all_params()
    order = sorted(plist.values, key=plist.indices.__getitem__)
    return "\n".join(f"{name:<16} {plist.values[name]:g}" for name in order)


def _mission(c: Client, args: argparse.Namespace) -> str:
    items = read_plan(args.file)
    c.upload_mission(items)
    if args.start:
        c.start_mission()
        return f"{len(items)} items uploaded, mission started"
    return f"{len(items)} items uploaded"


GLOBAL_DEFAULTS: dict[str, object] = {
    "instance": 0,
    "url": None,
    "timeout": 60.0,
    "connect_timeout": 15.0,
}


def _global_options(parser: argparse.ArgumentParser, defaults: bool) -> None:
    """The options every verb takes, before the verb or after it. After the verb they default to
    SUPPRESS, so a value given before the verb is kept unless repeated after it."""

    def default(name: str) -> object:
        return GLOBAL_DEFAULTS[name] if defaults else argparse.SUPPRESS

    parser.add_argument(
        "--instance", type=int, default=default("instance"), help="vehicle instance (default 0)"
    )
    parser.add_argument(
        "--url", default=default("url"), help="pymavlink connection (udpout:127.0.0.1:18570+N)"
    )
    parser.add_argument(
        "--timeout",
        type=float,
        default=default("timeout"),
        help="timeout of waits, vehicle seconds (60)",
    )
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=default("connect_timeout"),
        help="wall seconds to find the vehicle (15)",
    )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hgar-gcs", description="Ground-station verbs for a running hgar-fc (MAVLink 2, UDP)."
    )
    _global_options(p, defaults=True)
    common = argparse.ArgumentParser(add_help=False)
    _global_options(common, defaults=False)
    verbs = p.add_subparsers(dest="verb", required=True)

    def verb(name: str, help_text: str) -> argparse.ArgumentParser:
        return verbs.add_parser(name, help=help_text, parents=[common])

    verb("status", "one line of vehicle state").set_defaults(run=_status)
    for name, run in (("arm", _arm), ("disarm", _disarm)):
        v = verb(name, f"{name} (--force: 21196)")
        v.add_argument("--force", action="store_true")
        v.set_defaults(run=run)
    v = verb("takeoff", "take off to ALT m above home (default MIS_TAKEOFF_ALT)")
    v.add_argument("altitude", type=float, nargs="?")
    v.add_argument("--wait", action="store_true", help="wait until the altitude is reached")
    v.set_defaults(run=_takeoff)
    v = verb("land", "land (then auto-disarm)")
    v.add_argument("--wait", action="store_true", help="wait until disarmed")
    v.set_defaults(run=_land)
    v = verb("mode", "set a mode")
    v.add_argument("name", choices=sorted(MODES))
    v.set_defaults(run=_mode)
    v = verb("transform", "fold for driving (ground) or unfold (air); waits")
    v.add_argument("target", choices=("ground", "air"))
    v.set_defaults(run=_transform)
    v = verb("payload", "payload mass the controllers use, kg")
    v.add_argument("kg", type=float)
    v.set_defaults(run=_payload)
    v = verb("param", "get NAME | set NAME VALUE | list")
    v.add_argument("action", choices=("get", "set", "list"))
    v.add_argument("name", nargs="?")
    v.add_argument("value", type=float, nargs="?")
    v.set_defaults(run=_param)
    v = verb("mission", "upload FILE (.plan or QGC WPL 110)")
    v.add_argument("action", choices=("upload",))
    v.add_argument("file", type=Path)
    v.add_argument("--start", action="store_true", help="start the mission after the upload")
    v.set_defaults(run=_mission)
    return p


def _check(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    if args.verb == "param":
        if args.action in ("get", "set") and not args.name:
            parser.error(f"param {args.action} needs NAME")
        if args.action == "set" and (args.value is None or not math.isfinite(args.value)):
            parser.error("param set needs a finite VALUE")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _check(parser, args)
    run: Callable[[Client, argparse.Namespace], str] = args.run
    url = args.url or default_url(args.instance)
    try:
        with connect(url, ready_timeout_s=args.connect_timeout) as client:
            print(run(client, args), flush=True)
    except (VehicleError, TimeoutError, KeyError, PlanFileError) as exc:
        print(f"hgar-gcs {args.verb}: {exc}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
