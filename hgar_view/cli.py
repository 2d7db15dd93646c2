"""The ``hgar-view`` command: connect to vehicles (or open a log), serve the page, run.

Role: docs/viewer.md 1. Connections are positional (``udpout:HOST:PORT``, ``udpin:HOST:PORT``) or
``--instance N`` / ``--instance A-B`` (hgar-fc instances on ``--vehicle-host``); with neither, the
viewer talks to hgar-fc instance 0 on this machine. ``--tlog FILE`` replays a log instead. The page
is served on ``--host``/``--port`` (viser moves to the next free port when the asked one is taken;
the banner prints the real URL). It runs until Ctrl-C or SIGTERM, or ``--duration`` wall seconds,
and ends with a one-line summary (frames, rate, vehicles, CPU).
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
import webbrowser
from collections.abc import Sequence
from types import FrameType

from hgar_view import __version__
from hgar_view.app import (
    DEFAULT_HOST,
    DEFAULT_PORT,
    DEFAULT_RATE_HZ,
    ReplaySource,
    Viewer,
    describe,
)
from hgar_view.link import (
    DEFAULT_HOST as VEHICLE_HOST,
)
from hgar_view.link import (
    Endpoint,
    LinkError,
    LiveSource,
    instance_endpoint,
    parse_endpoint,
)
from hgar_view.replay import Replay, TlogError, read_tlog
from hgar_view.telemetry import Fleet

LOG = logging.getLogger("hgar-view")
RUNNING_LINE = "hgar-view: serving"
"""Start of the banner line that gives the URL (scripts and tests wait for it)."""
MAX_INSTANCE = 254
EXIT_OK = 0
EXIT_RUNTIME_ERROR = 1


def _instances(text: str) -> list[int]:
    """``N`` or ``A-B`` (inclusive) within 0..MAX_INSTANCE."""
    low_text, sep, high_text = text.partition("-")
    try:
        low = int(low_text)
        high = int(high_text) if sep else low
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not N or A-B") from None
    if not 0 <= low <= high <= MAX_INSTANCE:
        raise argparse.ArgumentTypeError(f"instances {text!r} outside 0..{MAX_INSTANCE}")
    return list(range(low, high + 1))


def _endpoint(text: str) -> Endpoint:
    try:
        return parse_endpoint(text)
    except LinkError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _rate(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.5 <= value <= 120.0:
        raise argparse.ArgumentTypeError("--rate must be within 0.5..120 Hz")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hgar-view",
        description="Live 3D view of running hgar-fc vehicles (or replay of a .tlog) in the "
        "browser. With no connection it talks to hgar-fc instance 0 on this machine.",
    )
    p.add_argument("--version", action="version", version=f"hgar-view {__version__}")
    p.add_argument(
        "connections",
        nargs="*",
        type=_endpoint,
        metavar="URL",
        help="udpout:HOST:PORT (a vehicle's ground-station port, e.g. udpout:127.0.0.1:18570) "
        "or udpin:HOST:PORT (where vehicles send with hgar-fc --out)",
    )
    p.add_argument(
        "--instance",
        type=_instances,
        action="append",
        default=[],
        metavar="N|A-B",
        help="hgar-fc instance(s) on --vehicle-host (port 18570+N); repeatable",
    )
    p.add_argument(
        "--vehicle-host",
        default=VEHICLE_HOST,
        metavar="HOST",
        help="host of the --instance vehicles (default %(default)s)",
    )
    p.add_argument("--tlog", metavar="FILE", help="replay this telemetry log instead")
    p.add_argument("--host", default=DEFAULT_HOST, help="address of the page (default %(default)s)")
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help="port of the page (default %(default)s)"
    )
    p.add_argument(
        "--rate",
        type=_rate,
        default=DEFAULT_RATE_HZ,
        metavar="HZ",
        help="scene updates per second (default %(default)g)",
    )
    p.add_argument("--open", action="store_true", help="open the page in the default browser")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S wall-clock seconds")
    p.add_argument("--log-level", choices=("debug", "info", "warning", "error"), default="info")
    return p


def _endpoints(args: argparse.Namespace) -> list[Endpoint]:
    endpoints = list(args.connections)
    for group in args.instance:
        endpoints.extend(instance_endpoint(n, args.vehicle_host) for n in group)
    return endpoints or [instance_endpoint(0, args.vehicle_host)]


class _StopOnSignal:
    def __init__(self, viewer: Viewer) -> None:
        self.viewer = viewer
        self.received: str | None = None

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self.received is not None:
            raise KeyboardInterrupt
        self.received = signal.Signals(signum).name
        self.viewer.stop()


def _print(line: str) -> None:
    print(line, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=getattr(logging, args.log_level.upper()),
        format="hgar-view: %(levelname)s: %(message)s",
        stream=sys.stderr,
    )
    if args.tlog and (args.connections or args.instance):
        parser.error("--tlog replays a log; give no connection with it")
    try:
        if args.tlog:
            source: ReplaySource | LiveSource = ReplaySource(Replay(read_tlog(args.tlog)))
        else:
            source = LiveSource(_endpoints(args), Fleet(), threading.Lock())
    except (OSError, TlogError, LinkError) as exc:
        LOG.error("%s", exc)
        return EXIT_RUNTIME_ERROR
    title = f"hgar-view - {describe(source)}"
    try:
        viewer = Viewer(source, title, host=args.host, port=args.port, rate_hz=args.rate)
    except OSError as exc:
        source.close()
        LOG.error("cannot serve on %s:%d: %s", args.host, args.port, exc)
        return EXIT_RUNTIME_ERROR
    stopper = _StopOnSignal(viewer)
    signal.signal(signal.SIGINT, stopper)
    signal.signal(signal.SIGTERM, stopper)
    if viewer.server.get_port() != args.port and args.port != 0:
        LOG.warning("port %d is taken; serving on %d instead", args.port, viewer.server.get_port())
    _print(f"hgar-view: {describe(source)}")
    _print(f"{RUNNING_LINE} {viewer.url} ; Ctrl-C (SIGINT) or SIGTERM stops it")
    if args.open:
        webbrowser.open(viewer.url)
    status = EXIT_OK
    try:
        stats = viewer.run(args.duration)
    except KeyboardInterrupt:
        stats = viewer.stats
    except Exception:
        LOG.exception("viewer stopped by an internal error")
        stats = viewer.stats
        status = EXIT_RUNTIME_ERROR
    finally:
        viewer.close()
    why = f"on {stopper.received}" if stopper.received else "after --duration"
    _print(f"hgar-view stopped {why}: {stats.line(len(viewer.views))}")
    return status
