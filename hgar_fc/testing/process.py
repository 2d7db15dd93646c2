"""An ``hgar-fc`` subprocess for tests: free ports, no default targets, logs in files.

Role: start one emulated vehicle as a user would run it, on an instance number whose ports are
free, wait for its start-up banner, hand out its URLs and connected clients, stop it with
SIGTERM and keep what it printed. The pytest plugin (``hgar_fc.testing.plugin``) and the
project's own end-to-end tests (``tests/e2e/conftest.py``) both start their vehicles here, so
there is one copy of the port rule (docs/testing.md#ports-no-clash-and-no-qgroundcontrol).

Ports. A test vehicle runs ``hgar-fc --instance N --no-default-targets`` with N in
``INSTANCE_FIRST..INSTANCE_LAST``, far from the interactive instances 0, 1, 2...; before a start
the instance's two local ports are probed (``PortPlan.can_bind``), the search starts at an offset
drawn from the process id so that parallel pytest-xdist workers rarely probe the same numbers,
and a start that still loses the race for a port ("cannot bind") is retried on the next number.
``--exit-with-parent`` stops it when the test process ends, however that ends.
``--no-default-targets`` keeps the vehicle from ever sending to 14550 / 14540+N, so a
QGroundControl or MAVSDK open on the same machine does not see test vehicles; clients reach it
with ``udpout:127.0.0.1:<port>`` and become links with their first heartbeat (docs/mavlink.md).

Output. stdout and stderr go to ``stdout.txt`` and ``stderr.txt`` in the vehicle's log directory
(a pipe that nobody drains would block a chatty vehicle); the banner is read from the file. Start
and stop time-outs are wall-clock guards against a vehicle that never comes up or never exits;
nothing a test asserts depends on them.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ground_station.client import Client

INSTANCE_FIRST = 100
INSTANCE_LAST = 253
"""Instances 100..253: sysid 101..254 (255 is the ground stations' own id)."""
START_TIMEOUT_S = 60.0
"""Wall-clock guard for the banner (a loaded CI machine imports slowly)."""
STOP_TIMEOUT_S = 600.0
"""Wall-clock guard for an exit (a SIGTERM, or the end of a ``--duration`` run): a guard against
a hang, not a speed limit, since a lockstep run takes as long as the machine's load makes it."""
START_ATTEMPTS = 5
NO_DEFAULT_TARGETS = "--no-default-targets"
EXIT_WITH_PARENT = "--exit-with-parent"
"""Every test vehicle stops when the test process ends: a test run killed by a signal (or a
CI time-out) leaves no vehicle holding its ports."""
BIND_FAILURE = "cannot bind"
STDOUT_FILE = "stdout.txt"
STDERR_FILE = "stderr.txt"
_POLL_S = 0.02
_IDENTITY = re.compile(r"^hgar-fc: sysid (\d+) ")
_ENDPOINT = re.compile(r"^(\w+): udp ([0-9.]+):(\d+)")


class VehicleStartError(RuntimeError):
    """``hgar-fc`` did not come up; the message carries its command line and what it printed."""


def hgar_fc_command() -> list[str]:
    """The ``hgar-fc`` console script next to this interpreter, else ``python -m hgar_fc``."""
    script = Path(sys.executable).parent / "hgar-fc"
    return [str(script)] if script.exists() else [sys.executable, "-m", "hgar_fc"]


def running_line() -> str:
    """The line that ends the banner (imported late: ``hgar_fc.cli`` pulls in the emulator)."""
    from hgar_fc.cli import RUNNING_LINE

    return RUNNING_LINE


def cli_supports(option: str) -> bool:
    """True when this ``hgar-fc`` has the command-line option (e.g. ``--sensors``)."""
    from hgar_fc.cli import build_parser

    usage = build_parser().format_usage()
    return re.search(rf"(?<![\w-]){re.escape(option)}(?![\w-])", usage) is not None


def instance_ports_free(instance: int) -> bool:
    """True when both local ports of ``--instance N`` can be bound now."""
    from hgar_fc.mavlink.transport import PortPlan

    return PortPlan.for_instance(instance).can_bind()


class InstancePicker:
    """Hands out instance numbers whose ports are free, never the same one twice in a process."""

    def __init__(self, first: int = INSTANCE_FIRST, last: int = INSTANCE_LAST) -> None:
        self._first = first
        self._span = last - first + 1
        self._next = os.getpid() % self._span
        self._lock = threading.Lock()

    def take(self) -> int:
        with self._lock:
            for _ in range(self._span):
                n = self._first + self._next
                self._next = (self._next + 1) % self._span
                if instance_ports_free(n):
                    return n
        last = self._first + self._span - 1
        raise VehicleStartError(f"no hgar-fc instance in {self._first}..{last} has free ports")


INSTANCES = InstancePicker()


class HgarProcess:
    """A running ``hgar-fc``: identity and endpoints from its banner, output in its log files."""

    def __init__(
        self,
        proc: subprocess.Popen[bytes],
        instance: int,
        args: tuple[str, ...],
        log_dir: Path,
        banner: list[str],
        *,
        owns_log_dir: bool = False,
    ) -> None:
        self.proc = proc
        self.instance = instance
        self.args = args
        """The options given to ``start_vehicle`` (without ``--instance``)."""
        self.log_dir = log_dir
        self.banner = banner
        """The start-up lines above the 'running' line: identity, home, endpoints, tlog."""
        self.clients: list[Client] = []
        self._owns_log_dir = owns_log_dir
        self._output: tuple[str, str] | None = None
        identity = _IDENTITY.match(banner[0]) if banner else None
        self.sysid = int(identity.group(1)) if identity else 1 + instance
        self.ports: dict[str, int] = {}
        """Local UDP port of each endpoint ("gcs", "api", "listen1", ...), from the banner."""
        for line in banner:
            if (m := _ENDPOINT.match(line)) is not None:
                self.ports[m.group(1)] = int(m.group(3))

    # ------------------------------------------------------------------ endpoints

    @property
    def gcs_port(self) -> int:
        return self.ports["gcs"]

    @property
    def api_port(self) -> int:
        return self.ports["api"]

    @property
    def gcs_url(self) -> str:
        """pymavlink URL of the GCS endpoint (``hgar-gcs --url``, MAVProxy ``--master``)."""
        return f"udpout:127.0.0.1:{self.gcs_port}"

    @property
    def api_url(self) -> str:
        """pymavlink URL of the API endpoint (MAVSDK: ``udpout://127.0.0.1:<api_port>``)."""
        return f"udpout:127.0.0.1:{self.api_port}"

    @property
    def tlog_path(self) -> Path | None:
        """The ``--tlog`` file, when one was asked for."""
        args = list(self.args)
        if "--tlog" in args[:-1]:
            return Path(args[args.index("--tlog") + 1])
        return None

    def connect(self, **options: Any) -> Client:
        """A new ``ground_station.client.Client`` on the GCS endpoint, closed at ``stop()``."""
        from ground_station.client import connect

        client = connect(self.gcs_url, **options)
        self.clients.append(client)
        return client

    # ------------------------------------------------------------------ output

    def _read(self, name: str) -> str:
        try:
            return (self.log_dir / name).read_text(errors="replace")
        except FileNotFoundError:
            return ""

    @property
    def stdout(self) -> str:
        return self._output[0] if self._output is not None else self._read(STDOUT_FILE)

    @property
    def stderr(self) -> str:
        return self._output[1] if self._output is not None else self._read(STDERR_FILE)

    @property
    def summary(self) -> str:
        """The exit summary line ("hgar-fc stopped ..."); empty while it runs."""
        lines = [ln for ln in self.stdout.splitlines() if ln.startswith("hgar-fc stopped")]
        return lines[-1] if lines else ""

    # ------------------------------------------------------------------ life cycle

    @property
    def running(self) -> bool:
        return self.proc.poll() is None

    @property
    def returncode(self) -> int | None:
        return self.proc.poll()

    def stop(self, sig: int = signal.SIGTERM) -> int:
        """Close the clients, signal the process, wait for it; returns its exit code."""
        for client in self.clients:
            with contextlib.suppress(Exception):
                client.close()
        self.clients.clear()
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        return self.wait()

    def wait(self, timeout_s: float = STOP_TIMEOUT_S) -> int:
        """Wait for the exit (killing it after ``timeout_s`` of wall time); returns the code."""
        try:
            self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        if self._owns_log_dir and self._output is None:
            self._output = (self._read(STDOUT_FILE), self._read(STDERR_FILE))
            shutil.rmtree(self.log_dir, ignore_errors=True)
        return self.proc.returncode

    def __enter__(self) -> HgarProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


class HgarVehicle(HgarProcess):
    """What the ``hgar_vehicle`` fixture gives a test: the process and a connected ``client``."""

    client: Client
    """A ``ground_station.client.Client`` connected to the GCS endpoint (vehicle-time waits)."""

    def __repr__(self) -> str:
        return f"<HgarVehicle sysid {self.sysid} on {self.gcs_url}, logs {self.log_dir}>"


def _wait_for_banner(proc: subprocess.Popen[bytes], stdout: Path, end: str) -> list[str] | None:
    """Lines before ``end`` once it is printed; None when the process exits or the guard expires."""
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        text = stdout.read_text(errors="replace")
        lines = text.splitlines()
        if end in lines:
            return lines[: lines.index(end)]
        if proc.poll() is not None:  # it may have printed the line just before exiting
            lines = stdout.read_text(errors="replace").splitlines()
            return lines[: lines.index(end)] if end in lines else None
        time.sleep(_POLL_S)
    proc.kill()
    proc.wait()
    return None


def start_vehicle(
    *args: str,
    instance: int | None = None,
    log_dir: Path | None = None,
    default_targets: bool = False,
    cls: type[HgarProcess] = HgarProcess,
    attempts: int = START_ATTEMPTS,
) -> HgarProcess:
    """Start ``hgar-fc --instance N [--no-default-targets] *args`` and return once it runs.

    ``instance`` None picks a free one (retrying on a lost bind race); ``log_dir`` None uses a
    temporary directory that ``stop()`` removes after reading the output. Raises
    ``VehicleStartError`` with the command line and the output when the vehicle does not start.
    """
    owns = log_dir is None
    directory = Path(tempfile.mkdtemp(prefix="hgar-fc-")) if log_dir is None else log_dir
    directory.mkdir(parents=True, exist_ok=True)
    end = running_line()
    extra = (EXIT_WITH_PARENT, *(() if default_targets else (NO_DEFAULT_TARGETS,)))
    failure = ""
    for _ in range(attempts):
        n = INSTANCES.take() if instance is None else instance
        cmd = [*hgar_fc_command(), "--instance", str(n), *extra, *args]
        out_path, err_path = directory / STDOUT_FILE, directory / STDERR_FILE
        with out_path.open("wb") as out, err_path.open("wb") as err:
            proc = subprocess.Popen(cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL)
        banner = _wait_for_banner(proc, out_path, end)
        if banner is not None:
            return cls(proc, n, tuple(args), directory, banner, owns_log_dir=owns)
        proc.wait()
        err_text = err_path.read_text(errors="replace")
        failure = (
            f"{' '.join(cmd)} exited with {proc.returncode}:\n"
            f"{err_text or out_path.read_text(errors='replace')}"
        )
        if instance is not None or BIND_FAILURE not in err_text:
            break
    if owns:
        shutil.rmtree(directory, ignore_errors=True)
    raise VehicleStartError(f"hgar-fc did not start: {failure}")


def command_line(
    *,
    speedup: float | None = None,
    payload_kg: float | None = None,
    gains: str | None = None,
    configuration: str | None = None,
    params_file: Path | None = None,
    sensors: str | None = None,
    tlog: Path | None = None,
    extra: Sequence[str] = (),
) -> list[str]:
    """``hgar-fc`` options for these settings; ``speedup`` None runs in lockstep."""
    args = ["--lockstep"] if speedup is None else ["--speedup", f"{speedup:g}"]
    for option, value in (
        ("--payload", payload_kg),
        ("--gains", gains),
        ("--configuration", configuration),
        ("--params", params_file),
        ("--sensors", sensors),
        ("--tlog", tlog),
    ):
        if value is not None:
            args += [option, str(value)]
    return [*args, *extra]
