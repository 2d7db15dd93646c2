"""Load on a real-time ``hgar-fc`` (issue 10 item 8): five ground stations asking for 50 Hz
streams plus a 10,000 messages/s flood from another peer for 10 s.

Two runs of the vehicle at ``--speedup 1``, the same five links in each: a reference run without
the flood, then the run with it. Figures (printed by ``tools/bench.py``, not asserted; the issue's
target in brackets):

* ``load_overrun_frac_ref`` / ``load_overrun_frac_flood`` [< 0.01 on an idle machine]: overruns
  (ticks that started more than one period late) / ticks, from each run's exit summary;
* ``load_work_overrun_frac_ref`` / ``load_work_overrun_frac_flood``: of those, the ones the
  vehicle's own CPU time explains (late on any host; the rest are the host's: late wake-ups,
  waits for a core, stalls; docs/performance.md 5), per tick;
* ``load_run_delay_frac_ref`` / ``load_run_delay_frac_flood``: the share of the measured
  10 s the vehicle's loop thread was ready but waited for a core (/proc/PID/schedstat), and
  ``load_steal_frac_flood`` the hypervisor's share of the machine's CPU time (/proc/stat);
* ``load_tick_cpu_p50_ms_ref`` / ``load_tick_cpu_p99_ms_flood``: the loop's CPU time per tick,
  median without the flood and p99 with it; ``load_io_wakeups_per_tick_flood``: the times per
  tick the paced wait ended early for data during the flood (at most one early run per tick
  gap, the rest at the deadline's poll: docs/performance.md 5.1);
* ``load_cpu_share_ref`` / ``load_cpu_share_flood``: process CPU / wall (1.0 = one core);
* ``load_link_rate_min_hz`` / ``load_link_rate_max_hz``: the slowest and fastest of the five
  links' ATTITUDE rate during the flood, in vehicle time (received samples / span of their
  ``time_boot_ms``) [50], and ``load_link_gap_max_ms`` the longest gap between two of them;
* ``load_link_samples_lost_frac``: 50 Hz samples missing on the five links during the flood;
* ``load_commands_acked_frac`` [1.0]: of the commands the five links send during the flood (a
  MAV_CMD_REQUEST_MESSAGE every ``COMMAND_GAP_S``, links in turn), those ACKed within
  ``ACK_TIMEOUT_S``; ``load_command_ack_p99_ms``: their ACK latency (wall time);
* ``load_rx_not_decoded`` / ``load_rx_deferred`` / ``load_rx_dropped``: flood frames counted by the
  header pre-filter without a decode, frames the per-tick receive budget served a tick later,
  and frames it dropped for a full link queue (from the summary);
* ``load_flood_sent``: flood datagrams sent; ``load_kernel_drops``: of them, dropped by the
  kernel for a full receive buffer (from the summary);
* ``load_rss_before_mb`` / ``load_rss_after_mb``: the vehicle's resident memory once the links
  run and at the end of the flood [bounded];
* ``load_rx_cost_us``: the vehicle's cost of one flood message (receive, decode, handle),
  measured in process on the same frames: ``1e6 / load_rx_cost_us`` messages/s is what one
  idle core can take beside the loop;
* ``load_loadavg_1min``: the machine's load average when the flood run started (the target is
  for an idle machine; compare with the reference run's figures);
* ``load_lockstep_*``: the vehicle's own cost under the same load without a host in the way:
  the five links and the flood (a burst of 100 datagrams before every tenth tick) against an
  in-process lockstep vehicle, thread CPU per tick over 10,000 ticks: the mean without and with
  the flood, the p90 of the ticks that read a burst, the ticks over 2 ms, and the work overruns
  the own-work recursion of docs/performance.md 5.1 gives over the trace (what a host that never
  delayed the loop would show at real time).

Run it in a private network namespace so that its ports meet nobody (docs/testing.md)::

    unshare -n bash -c 'ip link set lo up; .venv/bin/python tools/bench.py --only emulator_load'
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import selectors
import socket
import time
from collections.abc import Callable

from hgar_fc.mavlink.mavutil_setup import register_hgar_dialect
from hgar_fc.mavlink.transport import GCS_LOCAL_PORT_BASE
from tools.benchmarks.emulator import _free_instance, _start, _summary, nan_if_none
from tools.benchmarks.timing import host_sample, host_shares

hgar = register_hgar_dialect()

LINKS = 5
STREAM_HZ = 50
MAIN_STREAMS = (
    hgar.MAVLINK_MSG_ID_ATTITUDE,
    hgar.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    hgar.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    hgar.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    hgar.MAVLINK_MSG_ID_VFR_HUD,
    hgar.MAVLINK_MSG_ID_HGAR_STATUS,
)
FLOOD_RATE = 10_000
"""Messages per second, one per datagram."""
FLOOD_S = 10.0
SETTLE_S = 2.0
"""Wall seconds the links run before a phase is measured."""
COMMAND_GAP_S = 0.1
"""During the flood a command every 100 ms, on the five links in turn."""
ACK_TIMEOUT_S = 1.0


def _rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def _flood_frames() -> list[bytes]:
    """Heartbeats, parameter reads and messages the vehicle decodes but does not handle."""
    mav = hgar.MAVLink(None, 42, 191)
    frames = []
    for i in range(300):
        kind = i % 3
        if kind == 0:
            msg = hgar.MAVLink_heartbeat_message(
                hgar.MAV_TYPE_ONBOARD_CONTROLLER, hgar.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
            )
        elif kind == 1:
            msg = hgar.MAVLink_param_request_read_message(0, 0, b"", i % 80)
        else:
            msg = hgar.MAVLink_attitude_message(i, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
        frames.append(msg.pack(mav))
    return frames


def _flood(port: int, rate: int, seconds: float) -> None:
    """A peer sending ``rate`` messages/s for ``seconds``, one per datagram, paced in 10 ms
    slices."""
    frames = _flood_frames()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 16)
    dest = ("127.0.0.1", port)
    per_slice = rate // 100
    t0 = time.perf_counter()
    sent = 0
    while (now := time.perf_counter() - t0) < seconds:
        due = min(int(now * rate) + per_slice, int(seconds * rate))
        while sent < due:
            sock.sendto(frames[sent % len(frames)], dest)
            sent += 1
        time.sleep(0.01)
    sock.close()
    os._exit(0)  # a forked child: no teardown of the parent's state


class _Links:
    """Five ground stations on raw sockets: 50 Hz main streams, ATTITUDE samples recorded."""

    def __init__(self, port: int) -> None:
        self.dest = ("127.0.0.1", port)
        self.sel = selectors.DefaultSelector()
        self.links = []
        for i in range(LINKS):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.bind(("127.0.0.1", 0))
            s.setblocking(False)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
            mav = hgar.MAVLink(None, 250 - i, 190)
            self.links.append((s, mav))
            self.sel.register(s, selectors.EVENT_READ, i)
        self.samples: list[list[int]] = [[] for _ in range(LINKS)]
        self.recording = False
        self._hb = 0.0
        self._cmd = 0.0
        self.commands = 0
        self.sent_at: dict[int, float] = {}
        """Link index -> wall time of its command waiting for an ACK."""
        self.ack_ms: list[float] = []

    def _send_all(self, make) -> None:
        for s, mav in self.links:
            s.sendto(make().pack(mav), self.dest)

    def start_streams(self) -> None:
        self._send_all(
            lambda: hgar.MAVLink_heartbeat_message(
                hgar.MAV_TYPE_GCS, hgar.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
            )
        )
        for msg_id in MAIN_STREAMS:
            self._send_all(
                lambda msg_id=msg_id: hgar.MAVLink_command_long_message(
                    0, 1, hgar.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / STREAM_HZ,
                    0, 0, 0, 0, 0,
                )
            )  # fmt: skip

    def spin(self, seconds: float) -> None:
        end = time.perf_counter() + seconds
        while (now := time.perf_counter()) < end:
            if now - self._hb >= 1.0:
                self._hb = now
                self._send_all(
                    lambda: hgar.MAVLink_heartbeat_message(
                        hgar.MAV_TYPE_GCS, hgar.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
                    )
                )
            if self.recording and now - self._cmd >= COMMAND_GAP_S:
                self._cmd = now
                self._command(self.commands % LINKS, now)
            for key, _ in self.sel.select(0.01):
                s, mav = self.links[key.data]
                try:
                    while True:
                        data = s.recv(65535)
                        for m in mav.parse_buffer(data) or ():
                            kind = m.get_type()
                            if self.recording and kind == "ATTITUDE":
                                self.samples[key.data].append(m.time_boot_ms)
                            elif kind == "COMMAND_ACK":
                                self._acked(key.data, m, time.perf_counter())
                except BlockingIOError:
                    pass

    def _command(self, i: int, now: float) -> None:
        s, mav = self.links[i]
        msg = hgar.MAVLink_command_long_message(
            0, 1, hgar.MAV_CMD_REQUEST_MESSAGE, 0,
            hgar.MAVLINK_MSG_ID_PROTOCOL_VERSION, 0, 0, 0, 0, 0, 0,
        )  # fmt: skip
        s.sendto(msg.pack(mav), self.dest)
        self.commands += 1
        self.sent_at[i] = now

    def _acked(self, i: int, ack, now: float) -> None:
        sent = self.sent_at.get(i)
        if sent is None or ack.command != hgar.MAV_CMD_REQUEST_MESSAGE:
            return
        del self.sent_at[i]
        if now - sent <= ACK_TIMEOUT_S:
            self.ack_ms.append((now - sent) * 1e3)

    def close(self) -> None:
        self.sel.close()
        for s, _ in self.links:
            s.close()


def _summary_figures(proc) -> dict[str, float]:
    """Stop the vehicle and read its exit summary's figures (``emulator._summary``)."""
    got = _summary(proc, stop=True)
    return {
        "overrun_frac": nan_if_none(got.overrun_share),
        "work_overrun_frac": nan_if_none(got.work_overrun_share),
        "tick_cpu_p50_ms": nan_if_none(got.tick_cpu_p50_ms),
        "tick_cpu_p99_ms": nan_if_none(got.tick_cpu_p99_ms),
        "io_wakeups_per_tick": (
            float("nan") if got.io_wakeups is None or not got.ticks else got.io_wakeups / got.ticks
        ),
        "cpu": got.cpu_share,
        "drops": -1 if got.kernel_drops is None else got.kernel_drops,
        "not_decoded": -1 if got.rx_not_decoded is None else sum(got.rx_not_decoded.values()),
        "deferred": -1 if got.rx_deferred is None else got.rx_deferred,
        "dropped": -1 if got.rx_dropped is None else got.rx_dropped,
    }


def _cores_apart(vehicle_pid: int) -> Callable[[], None]:
    """On a machine with more than one CPU, give the vehicle the first CPU and the load
    generators (this process, its five links and the forked flooder) the others: the machine
    is then idle as far as the vehicle can tell, which is what the target is stated for.
    Without it the scheduler wakes the links' reader on the vehicle's core (a waker's core is
    where a woken thread goes first), and the vehicle waited 5-10 % of the wall time for a core
    behind its own load generators. Returns what undoes this process's part."""
    if not hasattr(os, "sched_setaffinity"):
        return lambda: None
    before = os.sched_getaffinity(0)
    if len(before) < 2:
        return lambda: None
    first, *rest = sorted(before)
    os.sched_setaffinity(vehicle_pid, {first})
    os.sched_setaffinity(0, set(rest))
    return lambda: os.sched_setaffinity(0, before)


def _run(flood: bool) -> dict[str, float]:
    proc, n = _start("--no-default-targets")
    port = GCS_LOCAL_PORT_BASE + n
    restore = _cores_apart(proc.pid)
    links = _Links(port)
    figures: dict[str, float] = {}
    try:
        links.start_streams()
        links.spin(SETTLE_S)
        figures["rss_before"] = _rss_mb(proc.pid)
        figures["loadavg"] = os.getloadavg()[0]
        child = None
        if flood:
            ctx = multiprocessing.get_context("fork")
            child = ctx.Process(target=_flood, args=(port, FLOOD_RATE, FLOOD_S))
            child.start()
        links.recording = True
        before = host_sample(proc.pid)
        links.spin(FLOOD_S)
        figures.update(host_shares(before, host_sample(proc.pid)))
        links.recording = False
        if child is not None:
            child.join()
        figures["rss_after"] = _rss_mb(proc.pid)
    finally:
        links.close()
        restore()
        figures.update(_summary_figures(proc))
    rates, gaps, lost = [], [], 0
    period_ms = 1000 // STREAM_HZ
    for samples in links.samples:
        span_ms = samples[-1] - samples[0] if len(samples) > 1 else 0
        rates.append((len(samples) - 1) / (span_ms / 1000.0) if span_ms else 0.0)
        gaps.append(max((b - a for a, b in itertools.pairwise(samples)), default=0))
        if samples:
            lost += span_ms // period_ms + 1 - len(samples)
    expected = sum(s[-1] - s[0] for s in links.samples if len(s) > 1) // period_ms + LINKS
    figures["rate_min"], figures["rate_max"] = min(rates), max(rates)
    figures["gap_max"] = float(max(gaps))
    figures["lost_frac"] = lost / expected if expected else float("nan")
    acks = sorted(links.ack_ms)
    figures["acked_frac"] = len(acks) / links.commands if links.commands else float("nan")
    figures["ack_p99"] = acks[min(len(acks) - 1, int(0.99 * len(acks)))] if acks else float("nan")
    return figures


def _rx_cost_us() -> float:
    from hgar_fc.app import Emulator, EmulatorConfig
    from tools.benchmarks.timing import median_us_per_call

    emu = Emulator(
        EmulatorConfig(instance=_free_instance(), default_targets=False, sensors="ideal")
    )
    try:
        emu.scheduler.run_lockstep(ticks=20)  # a first state to answer from
        frames = _flood_frames()
        receive, pump = emu.endpoint.receive, emu.endpoint.pump
        t = [emu.t_us]

        def batch(n: int) -> None:
            for i in range(n):
                receive(frames[i % len(frames)], t[0], "flood")
                if i % 10 == 9:  # ten messages per 1 ms tick, as at 10,000/s
                    t[0] += 1000
                    pump(t[0], "flood")

        return median_us_per_call(batch, 3000, batches=5)[0]
    finally:
        emu.close()


TRACE_TICKS = 10_000
TRACE_BURST = 100
"""``_lockstep_trace``: flood datagrams sent before every tenth tick (10,000 a vehicle second,
the bursts the real flooder sends every 10 ms)."""
TRACE_BURST_PHASE = 5
"""Which tick of ten gets the burst."""


def _lockstep_trace(flood: bool) -> dict[str, float]:
    """The vehicle's own cost per tick under the bench's load, in lockstep in this process: the
    five links at 50 Hz, with the flood as a burst of ``TRACE_BURST`` datagrams before every
    tenth tick, thread CPU per tick over ``TRACE_TICKS`` ticks. ``work_overrun_pred`` runs the
    own-work recursion of docs/performance.md 5.1 over the trace as if each tick had been a
    real-time one: the work overruns a host that never delays the loop would show."""
    from hgar_fc.app import Emulator, EmulatorConfig

    emu = Emulator(EmulatorConfig(instance=_free_instance(), default_targets=False, lockstep=True))
    links = _Links(emu.transport.local_addresses()["gcs"].port)
    flooder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        links.start_streams()  # the real-time runs' five links, never read here
        emu.transport.wait(0.5)
        emu.scheduler.run_lockstep(ticks=2000)  # the links made, the streams running
        frames = _flood_frames()
        tick = emu.scheduler.tick
        cpu = time.thread_time_ns
        costs = []
        k = 0
        for n in range(TRACE_TICKS):
            if flood and n % 10 == TRACE_BURST_PHASE:
                for _ in range(TRACE_BURST):
                    flooder.sendto(frames[k % len(frames)], links.dest)
                    k += 1
            c0 = cpu()
            tick()
            costs.append(cpu() - c0)
    finally:
        flooder.close()
        links.close()
        emu.close()
    period_ns = 1_000_000
    own = 0
    late = 0
    for c in costs:
        own = max(0, own + c - period_ns)
        late += own > period_ns
    burst = sorted(costs[TRACE_BURST_PHASE::10]) if flood else sorted(costs)
    return {
        "mean_us": sum(costs) / len(costs) / 1e3,
        "burst_p90_us": burst[int(0.9 * len(burst))] / 1e3,
        "over_2ms": float(sum(c > 2 * period_ns for c in costs)),
        "work_overrun_pred": late / len(costs),
    }


def bench_load() -> dict[str, float]:
    ref = _run(flood=False)
    run = _run(flood=True)
    trace_ref = _lockstep_trace(flood=False)
    trace = _lockstep_trace(flood=True)
    return {
        "load_lockstep_tick_mean_us_ref": trace_ref["mean_us"],
        "load_lockstep_tick_mean_us_flood": trace["mean_us"],
        "load_lockstep_burst_tick_p90_us": trace["burst_p90_us"],
        "load_lockstep_ticks_over_2ms_flood": trace["over_2ms"],
        "load_lockstep_work_overrun_pred_ref": trace_ref["work_overrun_pred"],
        "load_lockstep_work_overrun_pred_flood": trace["work_overrun_pred"],
        "load_rx_cost_us": _rx_cost_us(),
        "load_loadavg_1min": run["loadavg"],
        "load_overrun_frac_ref": ref["overrun_frac"],
        "load_overrun_frac_flood": run["overrun_frac"],
        "load_work_overrun_frac_ref": ref["work_overrun_frac"],
        "load_work_overrun_frac_flood": run["work_overrun_frac"],
        "load_run_delay_frac_ref": ref["run_delay_frac"],
        "load_run_delay_frac_flood": run["run_delay_frac"],
        "load_steal_frac_flood": run["steal_frac"],
        "load_tick_cpu_p50_ms_ref": ref["tick_cpu_p50_ms"],
        "load_tick_cpu_p99_ms_flood": run["tick_cpu_p99_ms"],
        "load_io_wakeups_per_tick_flood": run["io_wakeups_per_tick"],
        "load_cpu_share_ref": ref["cpu"],
        "load_cpu_share_flood": run["cpu"],
        "load_link_rate_min_hz": run["rate_min"],
        "load_link_rate_max_hz": run["rate_max"],
        "load_link_gap_max_ms": run["gap_max"],
        "load_link_samples_lost_frac": run["lost_frac"],
        "load_flood_sent": FLOOD_RATE * FLOOD_S,
        "load_kernel_drops": float(run["drops"]),
        "load_commands_acked_frac": run["acked_frac"],
        "load_command_ack_p99_ms": run["ack_p99"],
        "load_rx_not_decoded": float(run["not_decoded"]),
        "load_rx_deferred": float(run["deferred"]),
        "load_rx_dropped": float(run["dropped"]),
        "load_rss_before_mb": run["rss_before"],
        "load_rss_after_mb": run["rss_after"],
    }


BENCHMARKS = {"emulator_load": bench_load}
