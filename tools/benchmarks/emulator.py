"""Benchmarks of the whole emulator: ``hgar-fc`` as a subprocess with a GCS on loopback UDP.

Figures (printed by ``tools/bench.py``, not asserted; the issue's targets in brackets):

* ``lockstep_rtf`` [>= 25]: simulated seconds per wall second of ``hgar-fc --lockstep`` while one
  ground station (``ground_station.client``: heartbeats every vehicle second, every message
  decoded) is connected and the default streams run, read from the emulator's exit summary.
* ``ack_latency_p50_ms``, ``ack_latency_p99_ms`` [<= 1, <= 3]: COMMAND_LONG -> COMMAND_ACK at real
  time, measured on a raw socket (no client threads in the path) over ``ACK_COMMANDS`` harmless
  MAV_CMD_REQUEST_MESSAGE(PROTOCOL_VERSION) commands at irregular intervals.
* ``tick_jitter_p99_ms`` [<= 1], ``cpu_share_realtime`` [<= 0.10, of one core]: the same real-time
  run's scheduler statistics (tick-start lateness, process CPU / wall), from its exit summary;
  ``realtime_tick_cpu_p50_ms`` (the loop's CPU time per tick, median), ``realtime_overrun_frac``
  and ``realtime_work_overrun_frac`` (overruns per tick, all and those of the vehicle's own work,
  docs/performance.md 5) from the same summary; ``realtime_run_delay_frac``, the share of the
  run's wall time the vehicle's loop thread was ready to run but waited for a core
  (/proc/PID/schedstat), and ``realtime_steal_frac``, the share of the machine's CPU time the
  hypervisor took (/proc/stat): the host's parts of a late tick.

The emulator runs in its own process, as users run it, so the figures include the transport,
the endpoint and the streams; they depend on the machine and on its other load.
"""

from __future__ import annotations

import signal
import socket
import statistics
import subprocess
import time

from hgar_fc.app import SummaryFigures, parse_summary
from hgar_fc.cli import RUNNING_LINE
from hgar_fc.mavlink.mavutil_setup import register_hgar_dialect
from hgar_fc.mavlink.transport import API_LOCAL_PORT_BASE, GCS_LOCAL_PORT_BASE
from hgar_fc.testing.process import EXIT_WITH_PARENT, hgar_fc_command
from tools.benchmarks.timing import host_sample, host_shares

hgar = register_hgar_dialect()

INSTANCES = range(200, 255)
LOCKSTEP_SIM_S = 30.0
ACK_COMMANDS = 200
ACK_GAP_S = (0.004, 0.009, 0.013, 0.021)
"""Pauses between commands, cycled, so that sends fall at every phase of the 1 ms tick."""
ACK_TIMEOUT_S = 1.0
GCS_SYSID = 255
GCS_COMPID = hgar.MAV_COMP_ID_MISSIONPLANNER


def nan_if_none(value: float | None) -> float:
    """A figure a summary did not carry, as bench.py prints it (nan)."""
    return float("nan") if value is None else value


def _free_instance() -> int:
    for n in INSTANCES:
        ports = (GCS_LOCAL_PORT_BASE + n, API_LOCAL_PORT_BASE + n)
        try:
            for port in ports:
                with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                    s.bind(("127.0.0.1", port))
        except OSError:
            continue
        return n
    raise RuntimeError("no free hgar-fc instance for the benchmark")


def _start(*args: str) -> tuple[subprocess.Popen[str], int]:
    n = _free_instance()
    # --exit-with-parent: a bench that dies half-way leaves no vehicle running beside the next
    proc = subprocess.Popen(
        [*hgar_fc_command(), "--instance", str(n), EXIT_WITH_PARENT, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith(RUNNING_LINE):
            return proc, n
    raise RuntimeError(f"hgar-fc did not start: {proc.communicate()[1]}")


def _summary(proc: subprocess.Popen[str], stop: bool) -> SummaryFigures:
    if stop:
        proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    try:
        return parse_summary(out)
    except ValueError:
        raise RuntimeError(f"no summary from hgar-fc: {out!r} {err!r}") from None


def bench_lockstep_rtf() -> dict[str, float]:
    """Lockstep real-time factor with one GCS link and the default streams."""
    from ground_station.client import connect

    proc, n = _start("--lockstep", "--duration", str(LOCKSTEP_SIM_S))
    client = connect(f"udpout:127.0.0.1:{GCS_LOCAL_PORT_BASE + n}")
    try:
        got = _summary(proc, stop=False)
    finally:
        client.close()
    return {"lockstep_rtf": got.real_time_factor}


def _ack_latencies_ms(gcs_port: int) -> list[float]:
    mav = hgar.MAVLink(None, GCS_SYSID, GCS_COMPID)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    target = ("127.0.0.1", gcs_port)
    latencies: list[float] = []
    try:
        heartbeat = hgar.MAVLink_heartbeat_message(
            hgar.MAV_TYPE_GCS, hgar.MAV_AUTOPILOT_INVALID, 0, 0, hgar.MAV_STATE_ACTIVE, 3
        ).pack(mav)
        sock.sendto(heartbeat, target)
        sysid = None
        sock.settimeout(5.0)
        while sysid is None:
            data = sock.recv(65535)
            for msg in mav.parse_buffer(data) or ():
                if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    sysid = msg.get_srcSystem()
        for i in range(ACK_COMMANDS):
            if i % 50 == 0:
                sock.sendto(heartbeat, target)
            frame = hgar.MAVLink_command_long_message(
                sysid,
                1,
                hgar.MAV_CMD_REQUEST_MESSAGE,
                0,
                hgar.MAVLINK_MSG_ID_PROTOCOL_VERSION,
                0,
                float(i),
                0,
                0,
                0,
                0,
            ).pack(mav)
            sock.settimeout(ACK_TIMEOUT_S)
            t0 = time.perf_counter_ns()
            sock.sendto(frame, target)
            acked = False
            while not acked:
                data = sock.recv(65535)
                t1 = time.perf_counter_ns()
                for msg in mav.parse_buffer(data) or ():
                    if msg.get_type() == "COMMAND_ACK" and msg.command == (
                        hgar.MAV_CMD_REQUEST_MESSAGE
                    ):
                        latencies.append((t1 - t0) / 1e6)
                        acked = True
            time.sleep(ACK_GAP_S[i % len(ACK_GAP_S)])
    finally:
        sock.close()
    return latencies


def bench_realtime() -> dict[str, float]:
    """COMMAND_LONG -> COMMAND_ACK latency, tick jitter and CPU share at real time."""
    proc, n = _start()
    try:
        time.sleep(0.5)
        before = host_sample(proc.pid)
        latencies = sorted(_ack_latencies_ms(GCS_LOCAL_PORT_BASE + n))
        host = host_shares(before, host_sample(proc.pid))
    finally:
        got = _summary(proc, stop=True)
    p99_index = min(len(latencies) - 1, round(0.99 * (len(latencies) - 1)))
    return {
        "ack_latency_p50_ms": statistics.median(latencies),
        "ack_latency_p99_ms": latencies[p99_index],
        "tick_jitter_p99_ms": nan_if_none(got.jitter_p99_ms),
        "cpu_share_realtime": got.cpu_share,
        "realtime_tick_cpu_p50_ms": nan_if_none(got.tick_cpu_p50_ms),
        "realtime_overrun_frac": nan_if_none(got.overrun_share),
        "realtime_work_overrun_frac": nan_if_none(got.work_overrun_share),
        "realtime_run_delay_frac": host["run_delay_frac"],
        "realtime_steal_frac": host["steal_frac"],
    }


BENCHMARKS = {
    "emulator_lockstep": bench_lockstep_rtf,
    "emulator_realtime": bench_realtime,
}
