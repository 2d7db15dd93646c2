"""End-to-end fixtures: ``hgar-fc`` as a subprocess on free instance numbers, clients over UDP.

Each vehicle gets its own ``--instance N`` (ports 18570+N and 14580+N, sysid 1+N, MAVLINK.md 2),
chosen from a range away from the interactive default 0 and probed by binding both ports first, so
test modules (and several engineers' runs on one machine) never share a vehicle. A start that
still loses the race for a port is retried on the next number. Clients connect with
``udpout:127.0.0.1:<gcs port>``: the vehicle learns them from their first heartbeat.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from ground_station.client import Client, connect
from hgar_fc.cli import RUNNING_LINE
from hgar_fc.mavlink.transport import API_LOCAL_PORT_BASE, GCS_LOCAL_PORT_BASE

ROOT = Path(__file__).resolve().parents[2]
INSTANCE_FIRST = 100
INSTANCE_LAST = 254
START_TIMEOUT_S = 30.0
STOP_TIMEOUT_S = 15.0
EXIT_GUARD_S = 600.0
"""How long ``wait`` lets a vehicle run to its ``--duration``: a guard against a hang, not a speed
limit (a lockstep run takes as long as the machine's load makes it)."""
BANNER_END = RUNNING_LINE


def hgar_fc_command() -> list[str]:
    """The installed console script next to this interpreter, else ``python -m hgar_fc``."""
    script = Path(sys.executable).parent / "hgar-fc"
    return [str(script)] if script.exists() else [sys.executable, "-m", "hgar_fc"]


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


class _Instances:
    """Hands out instance numbers whose two ports are free, never the same one twice."""

    def __init__(self) -> None:
        span = INSTANCE_LAST - INSTANCE_FIRST + 1
        self._next = os.getpid() % span
        self._span = span
        self._lock = threading.Lock()

    def take(self) -> int:
        with self._lock:
            for _ in range(self._span):
                n = INSTANCE_FIRST + self._next
                self._next = (self._next + 1) % self._span
                if _port_free(GCS_LOCAL_PORT_BASE + n) and _port_free(API_LOCAL_PORT_BASE + n):
                    return n
        raise RuntimeError("no free hgar-fc instance number (ports 18670-18824, 14680-14834)")


INSTANCES = _Instances()


@dataclass
class VehicleProcess:
    """A running ``hgar-fc`` and what it printed."""

    proc: subprocess.Popen[str]
    instance: int
    banner: list[str]
    args: tuple[str, ...]
    stdout_rest: str = ""
    stderr: str = ""
    clients: list[Client] = field(default_factory=list)

    @property
    def sysid(self) -> int:
        return 1 + self.instance

    @property
    def gcs_port(self) -> int:
        return GCS_LOCAL_PORT_BASE + self.instance

    @property
    def api_port(self) -> int:
        return API_LOCAL_PORT_BASE + self.instance

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.gcs_port}"

    def client(self, **options: object) -> Client:
        c = connect(self.url, **options)  # type: ignore[arg-type]
        self.clients.append(c)
        return c

    def stop(self, sig: int = signal.SIGTERM) -> int:
        """Signal the process, wait for it and collect its output; returns the exit code."""
        for c in self.clients:
            c.close()
        self.clients.clear()
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        return self.wait()

    def wait(self, timeout_s: float = EXIT_GUARD_S) -> int:
        try:
            out, err = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        self.stdout_rest += out or ""
        self.stderr += err or ""
        return self.proc.returncode

    @property
    def summary(self) -> str:
        lines = [ln for ln in self.stdout_rest.splitlines() if ln.startswith("hgar-fc stopped")]
        return lines[-1] if lines else ""


def _read_banner(proc: subprocess.Popen[str]) -> list[str]:
    assert proc.stdout is not None
    lines: list[str] = []
    timer = threading.Timer(START_TIMEOUT_S, proc.kill)
    timer.start()
    try:
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if line.startswith(BANNER_END):
                break
    finally:
        timer.cancel()
    return lines


def start_vehicle(*args: str, instance: int | None = None, attempts: int = 5) -> VehicleProcess:
    """Start ``hgar-fc --instance N *args`` and return once its endpoints are printed."""
    for _ in range(attempts):
        n = INSTANCES.take() if instance is None else instance
        cmd = [*hgar_fc_command(), "--instance", str(n), *args]
        proc = subprocess.Popen(
            cmd,
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        banner = _read_banner(proc)
        if banner and banner[-1].startswith(BANNER_END):
            return VehicleProcess(proc, n, banner[:-1], tuple(args))
        out, err = proc.communicate(timeout=STOP_TIMEOUT_S)
        if instance is not None or "cannot bind" not in err:
            raise RuntimeError(f"hgar-fc {' '.join(args)} failed: {err or out}")
    raise RuntimeError(f"hgar-fc could not bind after {attempts} instance numbers")


@pytest.fixture
def vehicles() -> Iterator[list[VehicleProcess]]:
    """Started vehicles are stopped after the test, whatever happened."""
    started: list[VehicleProcess] = []
    yield started
    for v in started:
        with contextlib.suppress(Exception):
            v.stop()


@pytest.fixture
def launch(vehicles: list[VehicleProcess]):
    """``launch(*args)``: start a vehicle (stopped at teardown)."""

    def _launch(*args: str, **kw: object) -> VehicleProcess:
        v = start_vehicle(*args, **kw)  # type: ignore[arg-type]
        vehicles.append(v)
        return v

    return _launch


@pytest.fixture
def lockstep(launch) -> VehicleProcess:
    """A default vehicle (air configuration, on the ground) running in lockstep."""
    return launch("--lockstep")


@pytest.fixture
def gcs(lockstep: VehicleProcess) -> Client:
    """A connected client of the ``lockstep`` vehicle."""
    return lockstep.client()
