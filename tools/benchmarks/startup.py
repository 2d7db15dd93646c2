"""Start-up benchmark: wall time from ``hgar-fc`` launch to its first HEARTBEAT on the wire.

Figures: ``startup_heartbeat_s`` (median of ``RUNS`` starts of ``hgar-fc --no-default-targets``
on the path this process runs: a GCS socket sends heartbeats to the vehicle's GCS port until a
HEARTBEAT comes back), ``startup_cpu_s`` (the median CPU time, user + system, the vehicle process
had used when that HEARTBEAT came back: what the start-up costs whatever else loads the machine,
and about its wall time on an idle one; Linux only), ``startup_first_run_s`` (the start before
them, which writes Python's bytecode caches where they are missing) and ``kernel_cache_built``
(1.0 when the compiled kernel's cache holds a build of the current sources, so the compiled path
starts without compiling).

"After the first run" means with the bytecode caches written, as Python writes them on a user's
machine: the vehicles started here run without ``PYTHONDONTWRITEBYTECODE`` even where this
process has it (CI environments set it). Without the caches every start compiles the package
again, 1.1-1.3 s of CPU, the generated 1.9 MB dialect module 0.6 s of it (docs/performance.md 5).

The first run on a fresh machine has no kernel cache either: it starts on the pure-Python path,
as fast as ``startup_heartbeat_s`` with ``HGAR_FC_KERNEL=python`` (the ``_python`` figure), and
an interactive run compiles the kernel in the background for the next one; ``kernel_build_s``
(only with ``HGAR_BENCH_KERNEL_BUILD=1``: minutes of CPU) times that build into an empty cache.
"""

from __future__ import annotations

import math
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hgar_fc import kernel
from hgar_fc.mavlink.mavutil_setup import register_hgar_dialect
from hgar_fc.mavlink.transport import GCS_LOCAL_PORT_BASE, PortPlan
from hgar_fc.testing.process import EXIT_WITH_PARENT, hgar_fc_command

hgar = register_hgar_dialect()
RUNS = 3
TIMEOUT_S = 60.0


def _vehicle_env() -> dict[str, str]:
    """This process's environment, with Python allowed to write bytecode caches."""
    return {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def _cpu_s(pid: int) -> float:
    """CPU time (user + system) process ``pid`` has used so far [s]; NaN where /proc has none."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return math.nan
    fields = stat[stat.rindex(")") + 2 :].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _first_heartbeat_s() -> tuple[float, float]:
    """Wall time to the first HEARTBEAT of a fresh ``hgar-fc``, and its CPU time by then."""
    instance = next(n for n in range(200, 255) if PortPlan.for_instance(n).can_bind())
    cmd = [*hgar_fc_command(), EXIT_WITH_PARENT]
    mav = hgar.MAVLink(None, 255, 190)
    hb = hgar.MAVLink_heartbeat_message(hgar.MAV_TYPE_GCS, 8, 0, 0, 4, 3).pack(mav)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.01)
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [*cmd, "--instance", str(instance), "--no-default-targets", "--log-level", "error"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=_vehicle_env(),
    )
    try:
        while time.perf_counter() - t0 < TIMEOUT_S:
            sock.sendto(hb, ("127.0.0.1", GCS_LOCAL_PORT_BASE + instance))
            try:
                data = sock.recv(65535)
            except (TimeoutError, ConnectionRefusedError):
                continue
            for m in mav.parse_buffer(data) or ():
                if m.get_type() == "HEARTBEAT":
                    return time.perf_counter() - t0, _cpu_s(proc.pid)
        raise RuntimeError("no HEARTBEAT from hgar-fc")
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
        sock.close()


def bench_startup() -> dict[str, float]:
    first, _ = _first_heartbeat_s()
    runs = [_first_heartbeat_s() for _ in range(RUNS)]
    out = {
        "startup_heartbeat_s": statistics.median(wall for wall, _ in runs),
        "startup_cpu_s": statistics.median(cpu for _, cpu in runs),
        "startup_first_run_s": first,
        "kernel_cache_built": float(kernel.built()),
    }
    if os.environ.get("HGAR_BENCH_KERNEL_BUILD") == "1":
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, kernel.CACHE_ENV: cache}
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "hgar_fc.kernel", "build"], env=env, check=True)
            out["kernel_build_s"] = time.perf_counter() - t0
    return out


BENCHMARKS = {"startup": bench_startup}
