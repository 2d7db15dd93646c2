"""The ``hgar-fc`` command: parse the options, build the ``Emulator``, run it, summarise on exit.

Role: the emulator's entry point (docs/architecture.md 1: ``cli.py``). It turns the command line
into an ``EmulatorConfig`` (docs/mavlink.md 1 and 2: sysid, instance ports, --out/--listen,
autopilot
personality, signing), prints the endpoints one line each, runs in real time (``--speedup``) or in
lockstep, and stops cleanly on SIGINT/SIGTERM or after ``--duration`` simulated seconds with a
one-line summary (simulated and wall time, real-time factor, jitter, overruns, frames in/out).

The UNIX epoch of ``t_us = 0`` is read here, once, and passed down (SYSTEM_TIME, signing, tlog);
nothing below reads the wall clock except the scheduler and the transport. Units on the command
line: degrees and metres AMSL (``--home``), kg (``--payload``), simulated seconds
(``--duration``). No docs/model.md equation is implemented here.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import importlib.util
import logging
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType

from hgar_fc.airframe import PRESETS
from hgar_fc.app import Emulator, EmulatorConfig, Home
from hgar_fc.kernel import build_in_background
from hgar_fc.mavlink.heartbeat import AUTOPILOTS
from hgar_fc.mavlink.signing import SECRET_KEY_LEN
from hgar_fc.mavlink.transport import (
    GCS_LOCAL_PORT_BASE,
    MAX_INSTANCE,
    Address,
    TransportError,
    parse_address,
)
from hgar_fc.persist import StorageError
from hgar_fc.swarm import MAX_COUNT, Swarm
from hgar_fc.vehicle import CONFIGURATIONS
from hgar_fc.version import __version__

LOG = logging.getLogger("hgar-fc")
LOG_LEVELS = ("debug", "info", "warning", "error")
RUNNING_LINE = "hgar-fc: running; Ctrl-C (SIGINT) or SIGTERM stops it"
"""The last start-up line: everything above it is the banner (scripts wait for it)."""
EXIT_OK = 0
EXIT_RUNTIME_ERROR = 1
EXIT_USAGE = 2
VIEW_PORT = 8080
VIEW_INSTALL = "pip install 'viser>=1.1.1,<1.2'"
"""What ``--view`` needs when viser is missing (it is a dependency of the package)."""


def _address(text: str) -> Address:
    try:
        return parse_address(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _home(text: str) -> Home:
    fields = [f.strip() for f in text.split(",")]
    if len(fields) not in (3, 4):
        raise argparse.ArgumentTypeError(f"{text!r} is not LAT,LON,ALT[,YAW]")
    try:
        values = [float(f) for f in fields]
        return Home(*values)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None


def _signing_key(text: str) -> bytes:
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise argparse.ArgumentTypeError("signing key must be hexadecimal") from None
    if len(key) != SECRET_KEY_LEN:
        raise argparse.ArgumentTypeError(
            f"signing key must be {SECRET_KEY_LEN} bytes ({2 * SECRET_KEY_LEN} hex digits), "
            f"got {len(key)}"
        )
    return key


def _int_in(name: str, low: int, high: int) -> Callable[[str], int]:
    """An argparse type: an integer within low..high, refusals naming the option."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{name} {value} outside {low}..{high}")
        return value

    return parse


_instance = _int_in("instance", 0, MAX_INSTANCE)
_sysid = _int_in("sysid", 1, 255)
_count = _int_in("count", 1, MAX_COUNT)


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value > 0.0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive finite number")
    return value


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value >= 0.0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hgar-fc",
        description="MAVLink flight-controller emulator of the Hybrid Ground Aerial Robot. "
        "With no options it behaves like PX4 SITL instance 0: QGroundControl on this machine "
        "connects with no settings (udp 14550), MAVSDK on udpin://:14540.",
    )
    p.add_argument("--version", action="version", version=f"hgar-fc {__version__}")
    p.add_argument(
        "--instance",
        type=_instance,
        default=0,
        metavar="N",
        help="shift every port and the sysid by N (sysid 1+N, ports 18570+N, 14580+N)",
    )
    p.add_argument("--sysid", type=_sysid, help="MAVLink system id (default 1 + instance)")
    p.add_argument(
        "--count",
        type=_count,
        default=1,
        metavar="N",
        help="run N vehicles in this process, vehicle k as --instance N+k would be (its own "
        "ports, sysid 1+instance+k); --params/--tlog FILE become FILE.k per vehicle "
        "(docs/connecting.md#several-vehicles)",
    )
    p.add_argument(
        "--out",
        type=_address,
        action="append",
        default=[],
        metavar="HOST:PORT",
        help="also send telemetry to HOST:PORT (repeatable)",
    )
    p.add_argument(
        "--no-default-targets",
        dest="default_targets",
        action="store_false",
        help="do not send to 127.0.0.1:14550 and 14540+N: only to --out targets and to clients "
        "that write first (test vehicles that a QGroundControl on this machine must not see)",
    )
    p.add_argument(
        "--listen",
        type=_address,
        action="append",
        default=[],
        metavar="HOST:PORT",
        help="also listen on HOST:PORT, e.g. 0.0.0.0:14600 for other machines (repeatable)",
    )
    timing = p.add_mutually_exclusive_group()
    timing.add_argument(
        "--speedup",
        type=_positive,
        default=1.0,
        metavar="N",
        help="run at N times real time (default 1)",
    )
    timing.add_argument(
        "--lockstep",
        action="store_true",
        help="run as fast as possible; MAVLink is still exchanged every 1 ms tick, so "
        "time_boot_ms runs faster than the wall clock",
    )
    p.add_argument(
        "--home",
        type=_home,
        default=Home(),
        metavar="LAT,LON,ALT[,YAW]",
        help="NED origin (deg, deg, m AMSL) and initial heading (deg, default 0); "
        "default PX4 SITL's Zurich home",
    )
    p.add_argument(
        "--params",
        type=Path,
        metavar="FILE",
        help="load parameters from FILE ('NAME VALUE' lines or a QGC .params file) if it "
        "exists, and save the final values back to it on exit",
    )
    p.add_argument(
        "--params-save",
        type=Path,
        metavar="FILE",
        help="save the final parameters to FILE instead (FILE given to --params is then only read)",
    )
    p.add_argument(
        "--payload",
        type=_non_negative,
        metavar="KG",
        help="true payload carried by the gripper (SIM_PAYLOAD_KG, 0..0.25 kg)",
    )
    p.add_argument(
        "--gains",
        choices=sorted(PRESETS),
        help="gain preset (default: the parameter file's HGAR_GAIN_PRESET, else 'default')",
    )
    p.add_argument("--seed", type=int, default=0, help="sensor-noise seed (reproducible runs)")
    p.add_argument(
        "--sensors",
        choices=("noisy", "ideal"),
        help="noisy: sensor noise on, fly on the estimator (EKF_EN=1), as PX4 SITL starts "
        "(default); ideal: exact sensors and the ground truth (EKF_EN=0), the paper's "
        "full-state feedback",
    )
    p.add_argument(
        "--tlog",
        type=Path,
        metavar="FILE",
        help="write a telemetry log (mavlogdump.py, MAVExplorer)",
    )
    p.add_argument(
        "--configuration",
        choices=CONFIGURATIONS,
        default="air",
        help="start state: arms unfolded for flight (air, default) or folded for driving",
    )
    p.add_argument(
        "--autopilot",
        choices=tuple(AUTOPILOTS),
        default="px4",
        help="HEARTBEAT autopilot field: PX4-compatible personality (default) or generic",
    )
    p.add_argument(
        "--duration",
        type=_non_negative,
        metavar="S",
        help="stop after S simulated seconds",
    )
    p.add_argument(
        "--signing-key",
        type=_signing_key,
        metavar="HEX",
        help=f"sign MAVLink 2 frames with this {SECRET_KEY_LEN}-byte key (hex); unsigned "
        "input other than HEARTBEAT/RADIO_STATUS is then dropped",
    )
    p.add_argument(
        "--exit-with-parent",
        action="store_true",
        help="stop as on SIGTERM when the process that started this one ends (Linux); for "
        "test harnesses, so a killed test run leaves no vehicle behind",
    )
    p.add_argument("--log-level", choices=LOG_LEVELS, default="info")
    p.add_argument(
        "--view",
        nargs="?",
        type=int,
        const=VIEW_PORT,
        metavar="PORT",
        help=f"also start hgar-view beside the vehicle: its 3D page on http://127.0.0.1:PORT "
        f"(default {VIEW_PORT}); see docs/viewer.md",
    )
    return p


def config_from_args(args: argparse.Namespace, epoch_unix_us: int) -> EmulatorConfig:
    """The emulator configuration of parsed options (raises ValueError on a bad combination)."""
    return EmulatorConfig(
        instance=args.instance,
        sysid=args.sysid,
        out=tuple(args.out),
        listen=tuple(args.listen),
        default_targets=args.default_targets,
        lockstep=args.lockstep,
        speedup=args.speedup,
        home=args.home,
        params_file=args.params,
        params_save=args.params_save,
        payload_kg=args.payload,
        gains=args.gains,
        seed=args.seed,
        sensors=args.sensors,
        tlog=args.tlog,
        configuration=args.configuration,
        autopilot=args.autopilot,
        duration_s=args.duration,
        signing_key=args.signing_key,
        epoch_unix_us=epoch_unix_us,
    )


class _StopOnSignal:
    """SIGINT/SIGTERM ask the emulator to stop after its tick; a second one interrupts."""

    def __init__(self, emulator: Emulator | Swarm) -> None:
        self._emulator = emulator
        self.received: str | None = None

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self.received is not None:
            raise KeyboardInterrupt
        self.received = signal.Signals(signum).name
        self._emulator.stop()

    def install(self) -> None:
        signal.signal(signal.SIGINT, self)
        signal.signal(signal.SIGTERM, self)
        # A signal wakes the paced runner's wait (up to 1 s per tick at x0.001) at once.
        signal.set_wakeup_fd(self._emulator.wakeup_fd, warn_on_full_buffer=False)


PR_SET_PDEATHSIG = 1
"""prctl(2) option: the signal this process gets when its parent (the thread that forked it)
ends."""


def _exit_with_parent(parent_pid: int) -> None:
    """``--exit-with-parent``: SIGTERM (the installed clean stop) when the parent ends. A parent
    that ended before this call (we were already re-parented) stops us at once."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG)")
    except (OSError, AttributeError) as exc:  # not Linux, or no prctl
        LOG.warning("--exit-with-parent is not available here: %s", exc)
        return
    if os.getppid() != parent_pid:
        os.kill(os.getpid(), signal.SIGTERM)


def _print(line: str) -> None:
    print(line, flush=True)


# --------------------------------------------------------------------------- --view


def _start_view(args: argparse.Namespace) -> subprocess.Popen[bytes] | None:
    """``--view``: run ``hgar-view`` as a child process talking to this vehicle's ground-station
    port (docs/mavlink.md 2); None without --view. The vehicle does not depend on it."""
    if args.view is None:
        return None
    if importlib.util.find_spec("viser") is None:
        LOG.error("--view needs the viser package: %s", VIEW_INSTALL)
        return None
    gcs_port = GCS_LOCAL_PORT_BASE + args.instance
    cmd = [sys.executable, "-m", "hgar_view", "--port", str(args.view)]
    return subprocess.Popen([*cmd, f"udpout:127.0.0.1:{gcs_port}"])


def _stop_view(view: subprocess.Popen[bytes] | None) -> None:
    if view is None or view.poll() is not None:
        return
    view.terminate()
    try:
        view.wait(timeout=10)
    except subprocess.TimeoutExpired:
        view.kill()


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    parent_pid = os.getppid()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=getattr(logging, args.log_level.upper()),
        format="hgar-fc: %(levelname)s: %(message)s",
        stream=sys.stderr,
    )
    epoch_unix_us = time.time_ns() // 1000
    try:
        config = config_from_args(args, epoch_unix_us)
        emulator: Emulator | Swarm = (
            Emulator(config) if args.count == 1 else Swarm(config, args.count)
        )
    except StorageError as exc:  # one line, no usage text: the options were well-formed
        print(f"hgar-fc: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as exc:
        parser.error(str(exc))
    except (TransportError, OSError) as exc:
        LOG.error("%s", exc)
        return EXIT_RUNTIME_ERROR
    stopper = _StopOnSignal(emulator)
    stopper.install()
    if args.exit_with_parent:
        _exit_with_parent(parent_pid)
    status = EXIT_OK
    view: subprocess.Popen[bytes] | None = None
    try:
        for warning in emulator.warnings:
            LOG.warning("%s", warning)
        for line in emulator.startup_lines():
            _print(line)
        for line in emulator.scheduler.table_description():
            LOG.debug("task %s", line)
        if sys.stdout.isatty() and build_in_background():
            LOG.info(
                "kernel: pure Python this run; compiling the kernel in the background, so the "
                "next run is faster (docs/performance.md 4)"
            )
        _print(RUNNING_LINE)
        view = _start_view(args)
        emulator.run()
    except KeyboardInterrupt:
        stopper.received = stopper.received or "SIGINT"
    except Exception:
        LOG.exception("emulator stopped by an internal error")
        status = EXIT_RUNTIME_ERROR
    finally:
        _stop_view(view)
        for problem in emulator.close():
            LOG.error("%s", problem)
    why = f"on {stopper.received}" if stopper.received else "after --duration"
    if isinstance(emulator, Swarm):
        for vehicle, each in zip(emulator.vehicles, emulator.summaries(), strict=True):
            _print(f"vehicle {vehicle.sysid}: frames in {each.frames_in} out {each.frames_out}")
    _print(f"hgar-fc stopped {why}: {emulator.summary().line()}")
    # Everything is saved and closed: spare the interpreter's final collection of the MAVLink
    # dialect's objects (250-350 ms of the exit after a SIGTERM, in every timing mode).
    gc.freeze()
    return status
