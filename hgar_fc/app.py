"""The emulator's composition root: one vehicle, its MAVLink endpoint, UDP sockets and the loop.

Role: the only module that imports the plant side (through ``hgar_fc.vehicle``), the firmware and
the MAVLink layer together (docs/architecture.md 5). ``Emulator`` builds, from an
``EmulatorConfig``:

* the parameter registry (plant ``SIM_*``, firmware, MAVLink ``SR_*``), loaded from a parameter
  file when one is given, and the ``Vehicle`` (1 kHz RK4 physics, docs/model.md 4.5; 500 Hz
  firmware);
* the sans-IO ``MavlinkEndpoint`` and the ``UdpTransport`` of the PX4-SITL port plan
(docs/mavlink.md 2);
* the scheduler task table below, run in real time (``speedup`` x) or in lockstep.

Task table (base 1 kHz, table order within a tick, docs/architecture.md 2):

  ==========  =======  ===========================================================================
  task        rate     job
  ==========  =======  ===========================================================================
  firmware    500 Hz   sensors.sample + firmware.update
  physics     1000 Hz  plant.step (dt = 1 ms)
  mavlink     1000 Hz  receive every datagram, feed the endpoint, pump every link, send. The paced
                       runner also runs it as soon as a datagram arrives, so a command is handled
                       and answered at once; the next firmware update (<= 2 ms) acts on it
  links       1 Hz     forget endpoint links the transport has forgotten (also done at once by
                       the I/O task when a newcomer pushed one out; ground stations' are parked)
  tlog        1 Hz     flush the telemetry log (only with a log)
  pace        1 Hz     paced runs: say at once (console and STATUSTEXT) when the requested speedup
                       is not kept, with the factor achieved (``hgar_fc.pace``)
  ==========  =======  ===========================================================================

Lockstep runs as fast as the CPU allows and polls the sockets (non-blocking) at the first tick
after ``LOCKSTEP_POLL_GAP_S`` of wall time since the last poll (``UdpTransport.receive_due``), so
a client sees ``time_boot_ms`` (vehicle time) run faster than its wall clock and a tick costs no
syscall when no datagram can have come. Paced runs poll only after the runner's wait (made before
every tick) saw data: an idle tick costs no syscall. The endpoint pumps its links in one batch
(``MavlinkEndpoint.pump_links``): idle links are skipped, and a stream due on several links in a
tick is built once. Frames due on a link in one tick go out packed into few datagrams
(``DATAGRAM_MAX_BYTES``).

The telemetry log records every frame the endpoint accepted (so never one it rejected for its CRC
or signature), what one dedicated endpoint link (``TLOG``, the default streams plus every event
and broadcast) sends -- one copy of the vehicle's telemetry, whatever the number of clients -- and
every reply sent on a client's link (``TrafficRecorder``, ``hgar_fc.mavlink.traffic_log``). Its
timestamps are ``epoch_unix_us + t_us``.

Time: nothing here reads the wall clock; the caller passes the UNIX time of ``t_us = 0``
(``EmulatorConfig.epoch_unix_us``) for SYSTEM_TIME, signing and the log. Units: SI; ``--home``
takes degrees and metres AMSL, converted here once to the firmware's ``GeoOrigin`` and the plant's
initial heading (radians).
"""

from __future__ import annotations

import logging
import math
import re
import time
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass
from pathlib import Path

from hgar_fc.airframe import PRESETS
from hgar_fc.firmware.parameters import GAIN_PARAM_NAMES, PRESET_NAMES
from hgar_fc.firmware.types import GeoOrigin, MissionType, Severity, UploadPlan
from hgar_fc.mavlink import streams
from hgar_fc.mavlink.endpoint import COMMAND_DEDUPE_US, EndpointConfig, MavlinkEndpoint
from hgar_fc.mavlink.heartbeat import AUTOPILOTS
from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.mavlink.logs import LogStore
from hgar_fc.mavlink.signing import SECRET_KEY_LEN, SigningConfig
from hgar_fc.mavlink.tlog import TlogWriter
from hgar_fc.mavlink.traffic_log import TrafficRecorder
from hgar_fc.mavlink.transport import Address, LinkId, PortPlan, UdpTransport
from hgar_fc.pace import PaceMonitor, PaceNotice
from hgar_fc.params import ParamRegistry
from hgar_fc.persist import Persister, atomic_write, check_input_path, check_output_path, plans_path
from hgar_fc.scheduler import BASE_RATE_HZ, Scheduler, SchedulerStats, Task
from hgar_fc.vehicle import (
    CONFIGURATIONS,
    DEFAULT_ORIGIN,
    FIRMWARE_RATE_HZ,
    PHYSICS_RATE_HZ,
    SENSOR_PROFILES,
    Vehicle,
    apply_sensor_profile,
    build_registry,
)
from hgar_fc.wakeup import tune_current_thread

TLOG = "tlog"
SPEEDUP_MIN = 0.001
"""Slowest pacing: one 1 ms tick per wall second."""
SPEEDUP_MAX = 1000.0
"""Fastest pacing; beyond it every tick is late anyway (use --lockstep)."""
PERSIST_RATE_HZ = 10
"""Parameters and plans are saved at most 0.1 s (vehicle time) after they change."""
LOG = logging.getLogger("hgar-fc")
"""Endpoint link key whose frames go to the telemetry log instead of a socket."""

DATAGRAM_MAX_BYTES = 1472
"""Frames due on a link in one tick are packed into datagrams of at most this size (the UDP
payload of a 1500-byte Ethernet MTU, so remote links never fragment). PX4 packs the same way;
QGC, MAVSDK and pymavlink parse several frames per datagram."""

SLOW_TASK_RATE_HZ = 1
MAX_PARKED_LINKS = 64
"""Forgotten ground-station links whose state is kept for their return (docs/mavlink.md 2)."""

PAYLOAD_PARAM = "SIM_PAYLOAD_KG"
GAIN_PRESET_PARAM = "HGAR_GAIN_PRESET"


@dataclass(frozen=True)
class Home:
    """``--home LAT,LON,ALT,YAW``: the NED origin and the vehicle's initial heading."""

    lat_deg: float = DEFAULT_ORIGIN.lat_deg
    lon_deg: float = DEFAULT_ORIGIN.lon_deg
    alt_amsl_m: float = DEFAULT_ORIGIN.alt_amsl_m
    yaw_deg: float = 0.0
    """Initial heading, degrees clockwise from north."""

    def __post_init__(self) -> None:
        values = (self.lat_deg, self.lon_deg, self.alt_amsl_m, self.yaw_deg)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"home {values} must be finite numbers")
        if not -90.0 <= self.lat_deg <= 90.0:
            raise ValueError(f"home latitude {self.lat_deg} deg outside -90..90")
        if not -180.0 <= self.lon_deg <= 180.0:
            raise ValueError(f"home longitude {self.lon_deg} deg outside -180..180")

    @property
    def origin(self) -> GeoOrigin:
        return GeoOrigin(self.lat_deg, self.lon_deg, self.alt_amsl_m)

    @property
    def yaw_rad(self) -> float:
        return math.radians(self.yaw_deg)


@dataclass(frozen=True)
class EmulatorConfig:
    """Everything the ``hgar-fc`` command line chooses; the defaults are the README's run."""

    instance: int = 0
    """Port and sysid offset (``PortPlan.for_instance``)."""
    sysid: int | None = None
    """None: 1 + instance."""
    out: tuple[Address, ...] = ()
    listen: tuple[Address, ...] = ()
    default_targets: bool = True
    """False: no 14550 / 14540+N targets, only ``out`` and peers that write first."""
    lockstep: bool = False
    speedup: float = 1.0
    """Paced runs: simulated seconds per wall second (ignored with lockstep)."""
    home: Home = Home()
    params_file: Path | None = None
    """Loaded at start when it exists; the final values are saved to ``params_save``."""
    params_save: Path | None = None
    """Where the final parameters go on exit; None: ``params_file`` (None too: not saved)."""
    payload_kg: float | None = None
    """True payload (``SIM_PAYLOAD_KG``); None keeps the parameter file's or the default."""
    gains: str | None = None
    """Gain preset; None: the parameter file's HGAR_GAIN_PRESET with its tuned gains."""
    seed: int = 0
    sensors: str | None = None
    """"noisy" (PX4 SITL's start: noise on, EKF_EN = 1) or "ideal" (noise off, EKF_EN = 0);
    None: "noisy" under the parameter file's values, a name: that profile over them."""
    tlog: Path | None = None
    configuration: str = "air"
    autopilot: str = "px4"
    duration_s: float | None = None
    """Stop after this much simulated time; None: run until ``stop()``."""
    signing_key: bytes | None = None
    epoch_unix_us: int | None = None
    """UNIX time [us] at t_us = 0; required for signing and for meaningful log times."""

    def __post_init__(self) -> None:
        if self.sysid is not None and not 1 <= self.sysid <= 255:
            raise ValueError(f"sysid {self.sysid} outside 1..255")
        if not (math.isfinite(self.speedup) and SPEEDUP_MIN <= self.speedup <= SPEEDUP_MAX):
            raise ValueError(
                f"speedup must be a positive number from {SPEEDUP_MIN:g} to {SPEEDUP_MAX:g} "
                f"(--lockstep runs as fast as possible), got {self.speedup:g}"
            )
        if self.duration_s is not None and not (
            math.isfinite(self.duration_s) and self.duration_s >= 0.0
        ):
            raise ValueError(f"duration must be >= 0 s, got {self.duration_s}")
        if self.configuration not in CONFIGURATIONS:
            raise ValueError(f"configuration must be one of {CONFIGURATIONS}")
        if self.autopilot not in AUTOPILOTS:
            raise ValueError(f"autopilot must be one of {tuple(AUTOPILOTS)}")
        if self.sensors is not None and self.sensors not in SENSOR_PROFILES:
            raise ValueError(f"sensors must be one of {tuple(SENSOR_PROFILES)}")
        if self.gains is not None and self.gains not in PRESETS:
            raise ValueError(f"gains must be one of {sorted(PRESETS)}, not {self.gains!r}")
        if self.signing_key is not None:
            if len(self.signing_key) != SECRET_KEY_LEN:
                raise ValueError(f"signing key must be {SECRET_KEY_LEN} bytes")
            if self.epoch_unix_us is None:
                raise ValueError("signing needs epoch_unix_us (signing time is UNIX-based)")


@dataclass(frozen=True)
class RunSummary:
    """What one run did: the one-line summary printed on exit."""

    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    cpu_share: float
    jitter_p50_ms: float
    jitter_p99_ms: float
    jitter_max_ms: float
    paced_ticks: int
    overruns: int
    slips: int
    frames_in: int
    frames_out: int
    datagrams_in: int
    datagrams_out: int
    signing: str | None = None
    """Signing drops per reason (None: signing off)."""
    kernel_drops: int | None = None
    """Datagrams the kernel dropped for a full receive buffer (None: unknown)."""
    rx: str | None = None
    """Received frames counted but not decoded, deferred and dropped by the receive budget
    (``EndpointStats.rx_line``; None: not reported)."""
    faults: dict[str, int] | None = None
    """Exceptions contained at the endpoint, by kind (None or empty: none)."""
    commands_executed: int = 0
    command_repeats: int = 0
    """Command copies answered without executing them (resends, network duplicates)."""
    work_overruns: int = 0
    """Of the overruns, those the loop's own CPU time explains (``SchedulerStats``); the rest
    are the host's."""
    tick_cpu_p50_ms: float = 0.0
    """The loop thread's CPU time per paced tick, median [ms]."""
    tick_cpu_p99_ms: float = 0.0
    tick_cpu_max_ms: float = 0.0
    io_wakeups: int = 0
    """Times a paced wait ended early for received data (``SchedulerStats.io_wakeups``)."""

    def line(self) -> str:
        """The exit summary (``parse_summary`` reads it back; keep the two together)."""
        jitter = (
            f"jitter p50/p99/max {self.jitter_p50_ms:.3f}/{self.jitter_p99_ms:.3f}/"
            f"{self.jitter_max_ms:.3f} ms, overruns {self.overruns} (own work "
            f"{self.work_overruns}, host {self.overruns - self.work_overruns}), cpu per tick "
            f"p50/p99/max {self.tick_cpu_p50_ms:.3f}/{self.tick_cpu_p99_ms:.3f}/"
            f"{self.tick_cpu_max_ms:.3f} ms, io wakeups {self.io_wakeups}"
            if self.paced_ticks
            else "lockstep (no pacing jitter)"
        )
        return (
            f"sim {self.sim_time_s:.3f} s in {self.wall_time_s:.3f} s wall "
            f"(x{self.real_time_factor:.2f}, cpu {100.0 * self.cpu_share:.1f}%), {jitter}, "
            f"frames in {self.frames_in} out {self.frames_out}, commands executed "
            f"{self.commands_executed} (repeats answered {self.command_repeats})"
            + ("" if self.kernel_drops is None else f", kernel drops {self.kernel_drops}")
            + ("" if self.rx is None else f", {self.rx}")
            + ("" if self.signing is None else f", {self.signing}")
            + (
                ""
                if not self.faults
                else ", faults contained: " + ", ".join(f"{k} {n}" for k, n in self.faults.items())
            )
        )


_NUMBER = r"[0-9]+(?:\.[0-9]*)?"
_SUMMARY_HEAD = re.compile(
    rf"sim (?P<sim>{_NUMBER}) s in (?P<wall>{_NUMBER}) s wall \(x(?P<rtf>{_NUMBER}), cpu "
    rf"(?P<cpu>{_NUMBER})%\), (?:lockstep \(no pacing jitter\)|jitter p50/p99/max "
    rf"(?P<p50>{_NUMBER})/(?P<p99>{_NUMBER})/(?P<max>{_NUMBER}) ms, overruns (?P<overruns>\d+)"
    rf"(?: \(own work (?P<work>\d+), host \d+\), cpu per tick p50/p99/max "
    rf"(?P<cpu50>{_NUMBER})/(?P<cpu99>{_NUMBER})/(?P<cpumax>{_NUMBER}) ms)?"
    r"(?:, io wakeups (?P<wakeups>\d+))?), frames in "
    r"(?P<fin>\d+) out (?P<fout>\d+), commands executed (?P<cmds>\d+) \(repeats answered "
    r"(?P<reps>\d+)\)(?P<rest>[^\n]*)"
)
_SUMMARY_DROPS = re.compile(r", kernel drops (\d+)")
_SUMMARY_RX = re.compile(
    r"rx not decoded: (?P<parts>[^;]*); rx budget deferred (?P<deferred>\d+), dropped "
    r"\(queue full\) (?P<dropped>\d+)"
)


@dataclass(frozen=True)
class SummaryFigures:
    """The figures of an exit summary (``RunSummary.line()``) read back from a command's
    output: the one parser the benchmarks use, and the one a user's script can use. Figures a
    line does not carry are None (lockstep runs have no jitter; older lines no work overruns)."""

    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    cpu_share: float
    """1.0 = one core."""
    frames_in: int
    frames_out: int
    commands_executed: int
    command_repeats: int
    jitter_p50_ms: float | None = None
    jitter_p99_ms: float | None = None
    jitter_max_ms: float | None = None
    overruns: int | None = None
    work_overruns: int | None = None
    tick_cpu_p50_ms: float | None = None
    tick_cpu_p99_ms: float | None = None
    tick_cpu_max_ms: float | None = None
    io_wakeups: int | None = None
    kernel_drops: int | None = None
    rx_not_decoded: dict[str, int] | None = None
    """Frames counted without a decode, per reason."""
    rx_deferred: int | None = None
    rx_dropped: int | None = None

    @property
    def ticks(self) -> int:
        """Ticks run (the base rate times the simulated time, to the printed millisecond)."""
        return round(self.sim_time_s * BASE_RATE_HZ)

    @property
    def overrun_share(self) -> float | None:
        """Overruns per tick (None for a lockstep run)."""
        if self.overruns is None:
            return None
        return self.overruns / self.ticks if self.ticks else 0.0

    @property
    def work_overrun_share(self) -> float | None:
        if self.work_overruns is None:
            return None
        return self.work_overruns / self.ticks if self.ticks else 0.0


def parse_summary(text: str) -> SummaryFigures:
    """The figures of the last exit summary in ``text`` (a command's whole output may be
    given); ValueError when there is none."""
    matches = list(_SUMMARY_HEAD.finditer(text))
    if not matches:
        raise ValueError(f"no hgar-fc exit summary in {text[-500:]!r}")
    m = matches[-1]

    def num(name: str) -> float | None:
        return None if m[name] is None else float(m[name])

    def count(name: str) -> int | None:
        return None if m[name] is None else int(m[name])

    rest = m["rest"]
    drops = _SUMMARY_DROPS.search(rest)
    rx = _SUMMARY_RX.search(rest)
    not_decoded = None
    if rx is not None:
        not_decoded = {}
        for part in rx["parts"].split(", "):
            reason, _, n = part.rpartition(" ")
            if reason and n.isdigit():
                not_decoded[reason] = int(n)
    return SummaryFigures(
        sim_time_s=float(m["sim"]),
        wall_time_s=float(m["wall"]),
        real_time_factor=float(m["rtf"]),
        cpu_share=float(m["cpu"]) / 100.0,
        frames_in=int(m["fin"]),
        frames_out=int(m["fout"]),
        commands_executed=int(m["cmds"]),
        command_repeats=int(m["reps"]),
        jitter_p50_ms=num("p50"),
        jitter_p99_ms=num("p99"),
        jitter_max_ms=num("max"),
        overruns=count("overruns"),
        work_overruns=count("work"),
        tick_cpu_p50_ms=num("cpu50"),
        tick_cpu_p99_ms=num("cpu99"),
        tick_cpu_max_ms=num("cpumax"),
        io_wakeups=count("wakeups"),
        kernel_drops=None if drops is None else int(drops[1]),
        rx_not_decoded=not_decoded,
        rx_deferred=None if rx is None else int(rx["deferred"]),
        rx_dropped=None if rx is None else int(rx["dropped"]),
    )


def run_configured(
    scheduler: Scheduler,
    cfg: EmulatorConfig,
    wait: Callable[[float], bool],
    until: Callable[[], bool] | None = None,
) -> int:
    """Run ``scheduler`` as ``cfg`` says: lockstep or paced at ``cfg.speedup`` (waiting on
    ``wait``), until ``cfg.duration_s`` of simulated time, a stop or ``until()``; returns ticks.
    A paced run first asks the OS to wake this thread on time (``hgar_fc.wakeup``)."""
    ticks = None if cfg.duration_s is None else round(cfg.duration_s * BASE_RATE_HZ)
    if ticks is not None:
        ticks = max(0, ticks - scheduler.tick_count)
    if cfg.lockstep:
        return scheduler.run_lockstep(ticks=ticks, until=until)
    LOG.debug("%s", tune_current_thread().line())
    return scheduler.run_paced(cfg.speedup, wait=wait, ticks=ticks, until=until)


def _unix_clock_us() -> int:
    return time.time_ns() // 1000


class Emulator:
    """One emulated HGAR on UDP: build, ``run()``, ``stop()`` (signal-safe), ``close()``."""

    def __init__(self, config: EmulatorConfig = EmulatorConfig()) -> None:
        self.config = cfg = config
        self.warnings: list[str] = []
        plan = PortPlan.for_instance(
            cfg.instance, out=cfg.out, listen=cfg.listen, default_targets=cfg.default_targets
        )
        self.sysid = plan.sysid if cfg.sysid is None else cfg.sysid
        self._check_paths()
        self.registry = self._build_registry()
        self.vehicle = self._build_vehicle()
        signing = None if cfg.signing_key is None else SigningConfig(cfg.signing_key)
        endpoint_config = EndpointConfig(
            sysid=self.sysid,
            autopilot=AUTOPILOTS[cfg.autopilot],
            epoch_unix_us=cfg.epoch_unix_us,
            signing=signing,
            # Signing time is UNIX time, as the clients' (docs/mavlink.md 3.8): on vehicle time it
            # would run ahead of every client in lockstep and --speedup runs.
            unix_clock_us=_unix_clock_us if signing is not None else None,
            # Clients resend on their wall clocks: the window is 1.5 s of wall time at the
            # requested speed (in lockstep the ratio is not known ahead: 1.5 s of vehicle time,
            # and numbered resends still extend it; docs/mavlink.md 3.2).
            command_dedupe_us=(
                COMMAND_DEDUPE_US
                if cfg.lockstep
                else round(COMMAND_DEDUPE_US * max(1.0, cfg.speedup))
            ),
        )
        self.warnings.extend(endpoint_config.warnings())
        # The vehicle's logs are the tlogs in the --tlog file's directory (docs/mavlink.md 3.11);
        # a listing flushes the one being written first.
        logs = (
            None
            if cfg.tlog is None
            else LogStore(Path(cfg.tlog).resolve().parent, flush=self._flush_log_now)
        )
        self.endpoint = MavlinkEndpoint(
            self.vehicle.firmware, endpoint_config, reboot=self.vehicle.reboot, logs=logs
        )
        self._epoch_us = cfg.epoch_unix_us or 0
        self.tlog = TlogWriter(cfg.tlog) if cfg.tlog is not None else None
        self._recorder = (
            None if self.tlog is None else TrafficRecorder(self.tlog, streams.STREAMED_IDS)
        )
        try:
            self.transport = UdpTransport(plan.endpoints)
        except BaseException:
            if self.tlog is not None:
                self.tlog.close()
            raise
        # The endpoint keys its links by small ints (cheap to hash in every pump); the transport's
        # LinkId of each is kept here, and TLOG stands for the log.
        self._keys: tuple[Hashable, ...] = ()
        self._key_of: dict[LinkId, int] = {}
        self._link_of: dict[int, LinkId] = {}
        self._next_key = 0
        self._parked: dict[LinkId, int] = {}
        """Forgotten ground-station links -> their endpoint key, oldest first: a peer re-learned
        gets its link back with its stream overrides and signing state (bounded)."""
        if self.tlog is not None:
            self._keys = (TLOG,)
            self.endpoint.add_link(TLOG, 0)
        for link in self.transport.links():
            self._adopt(link, 0)
        self._rx_pending = True
        """Paced runs: the transport reported data since the last receive (lockstep: always)."""
        self.persister = Persister(
            self.registry, self.params_save_path, cfg.home.origin, self._plans, LOG.warning
        )
        plans_file = cfg.params_file or self.params_save_path
        if plans_file is not None:
            self.persister.restore_plans(plans_path(plans_file), self._upload_plan)
        self._pace = PaceMonitor(cfg.speedup)
        self.pace_notices: list[PaceNotice] = []
        """What the pace task announced, oldest first (paced runs only)."""
        self.scheduler = Scheduler(self._tasks(), base_rate_hz=BASE_RATE_HZ)
        self._closed = False

    # ------------------------------------------------------------------ construction

    def _check_paths(self) -> None:
        """Refuse unusable --params / --params-save / --tlog paths now, not at exit."""
        cfg = self.config
        if cfg.params_file is not None:
            check_input_path("--params", cfg.params_file)
        save = self.params_save_path
        if save is not None:
            check_output_path("--params-save" if cfg.params_save else "--params", save)
        if cfg.tlog is not None:
            check_output_path("--tlog", Path(cfg.tlog))

    def _plans(self) -> dict[MissionType, tuple] | None:
        try:
            return self.vehicle.firmware.snapshot().plans
        except Exception:  # no state before the firmware's first update
            return None

    def _upload_plan(self, mission_type: MissionType, items: tuple) -> str | None:
        result = self.vehicle.firmware.handle_command(UploadPlan(mission_type, items))
        return None if result.ok else (result.reason or result.result.name)

    def _build_registry(self) -> ParamRegistry:
        cfg = self.config
        registry = build_registry(LINK_PARAMS)
        if cfg.sensors is None:
            apply_sensor_profile(registry, "noisy")
        path = cfg.params_file
        if path is not None and path.exists():
            try:
                text = path.read_text()
            except (OSError, UnicodeDecodeError) as exc:
                raise ValueError(f"cannot read parameter file {path}: {exc}") from None
            for problem in registry.load_text(text):
                self.warnings.append(f"{path}: {problem}")
        if cfg.sensors is not None:
            apply_sensor_profile(registry, cfg.sensors)
        if cfg.payload_kg is not None:
            result = registry.set(PAYLOAD_PARAM, cfg.payload_kg)
            if not result.ok:
                raise ValueError(f"--payload: {result.reason}")
        return registry

    def _build_vehicle(self) -> Vehicle:
        cfg = self.config
        registry = self.registry
        if cfg.gains is None:
            gains = PRESET_NAMES.get(int(registry[GAIN_PRESET_PARAM]), "default")
            # The Vehicle writes its preset's gains; gains tuned in the parameter file win.
            tuned = {name: registry[name] for name in GAIN_PARAM_NAMES}
        else:
            gains, tuned = cfg.gains, {}
        vehicle = Vehicle(
            registry,
            cfg.home.origin,
            seed=cfg.seed,
            configuration=cfg.configuration,
            gains=gains,
            yaw_rad=cfg.home.yaw_rad,
            gain_overrides=tuned,
        )
        return vehicle

    def _tasks(self) -> list[Task]:
        tasks = [
            Task("firmware", FIRMWARE_RATE_HZ, self.vehicle.firmware_tick),
            Task("physics", PHYSICS_RATE_HZ, self.vehicle.physics_tick),
            Task("mavlink", BASE_RATE_HZ, self._io, runs_on_io=True),
            Task("links", SLOW_TASK_RATE_HZ, self._reconcile_links),
            Task("persist", PERSIST_RATE_HZ, self.persister.tick),
        ]
        if self.tlog is not None:
            tasks.append(Task("tlog", SLOW_TASK_RATE_HZ, self._flush_tlog))
        if not self.config.lockstep:
            tasks.append(Task("pace", SLOW_TASK_RATE_HZ, self._check_pace))
        return tasks

    # ------------------------------------------------------------------ the I/O task (hot)

    def _adopt(self, link: LinkId, t_us: int) -> int:
        key = self._parked.pop(link, None)
        if key is None:
            key = self._next_key
            self._next_key += 1
        self._key_of[link] = key
        self._link_of[key] = link
        self.endpoint.add_link(key, t_us)
        self._keys = (*self._keys, key)
        return key

    def _wait(self, timeout_s: float) -> bool:
        """The paced runner's wait: the transport's, remembering that data is there."""
        # No cap on the wait (1 s per tick at x0.001): ``stop()`` and signals end it at once.
        if self.transport.wait(timeout_s):
            self._rx_pending = True
            return True
        return False

    def mark_readable(self) -> None:
        """A wait outside this emulator (a swarm's) saw data on its sockets: poll at the next
        I/O task."""
        self._rx_pending = True

    def _io(self, t_us: int) -> None:
        datagrams = None
        if self.config.lockstep:
            # Lockstep polls when data can be there (UdpTransport.receive_due), not every tick.
            datagrams = self.transport.receive_due()
        elif self._rx_pending:
            # Paced runs only poll after the runner's wait saw data (it waits before every tick).
            self._rx_pending = False
            datagrams = self.transport.receive()
        if datagrams or self.endpoint.rx_backlog:
            self._deliver(datagrams or (), t_us)
            for key in self.endpoint.take_new_gcs_links():
                link = self._link_of.get(key)  # type: ignore[arg-type]
                if link is not None:
                    self.transport.protect(link)
            self._reconcile_links(t_us)
        recorder = self._recorder
        if recorder is not None:
            recorder.begin_tick()
        for key, frames in self.endpoint.pump_links(t_us, self._keys):
            if recorder is not None:
                recorder.sent(frames, key is TLOG, self._epoch_us + t_us)
            if key is not TLOG:
                self._send(key, frames, t_us)

    def _deliver(self, datagrams: Iterable[tuple[LinkId, bytes]], t_us: int) -> None:
        """Hand the tick's datagrams to the endpoint, which serves them (and what earlier ticks
        left queued) within its per-tick receive budget."""
        key_of = self._key_of
        batch = []
        last: LinkId | None = None
        key: Hashable = None
        for link, data in datagrams:
            if link is not last:  # a run of one peer's datagrams (a flood's) is looked up once
                last = link
                key = key_of.get(link)
                if key is None:
                    key = self._adopt(link, t_us)
            batch.append((key, data))
        accepted = self.endpoint.receive_datagrams(batch, t_us)
        recorder = self._recorder
        if recorder is not None and accepted:
            recorder.received(accepted, self._epoch_us + t_us)

    def _send(self, key: Hashable, frames: list[bytes], t_us: int) -> None:
        link = self._link_of[key]  # type: ignore[index]
        send = self.transport.send
        if len(frames) == 1:
            send(link, frames[0])
            return
        batch: list[bytes] = []
        size = 0
        for frame in frames:
            if batch and size + len(frame) > DATAGRAM_MAX_BYTES:
                send(link, b"".join(batch))
                batch = []
                size = 0
            batch.append(frame)
            size += len(frame)
        send(link, b"".join(batch))

    # ------------------------------------------------------------------ slow tasks

    def _reconcile_links(self, t_us: int) -> None:
        """Drop (or park, for a ground station's) the endpoint links the transport forgot."""
        forgotten = self.transport.take_forgotten()
        if not forgotten:
            return
        for link in forgotten:
            key = self._key_of.pop(link, None)
            if key is None:
                continue
            del self._link_of[key]
            park = self.endpoint.is_gcs_link(key)
            self.endpoint.remove_link(key, park=park)
            if park:
                self._parked[link] = key
                if len(self._parked) > MAX_PARKED_LINKS:
                    oldest = next(iter(self._parked))
                    self.endpoint.remove_link(self._parked.pop(oldest))
        self._keys = tuple(k for k in self._keys if k is TLOG or k in self._link_of)

    def _check_pace(self, t_us: int) -> None:
        # The two times only: the full stats() walks every histogram (milliseconds a call).
        notice = self._pace.update(*self.scheduler.sim_and_wall_s())
        if notice is None:
            return
        self.pace_notices.append(notice)
        if notice.kept:
            LOG.info("%s", notice.text)
        else:
            LOG.warning("%s (a loaded machine?)", notice.text)
        severity = Severity.INFO if notice.kept else Severity.WARNING
        self.endpoint.announce(severity, notice.text, t_us)

    def _flush_log_now(self) -> None:
        tlog = getattr(self, "tlog", None)
        if tlog is not None:
            tlog.flush()

    def _flush_tlog(self, t_us: int) -> None:
        if self.tlog is not None:
            self.tlog.flush()

    # ------------------------------------------------------------------ running

    def startup_lines(self) -> list[str]:
        """What the command prints at start: identity, timing, then one line per endpoint."""
        cfg = self.config
        timing = "lockstep (as fast as possible)" if cfg.lockstep else f"speedup x{cfg.speedup:g}"
        home = cfg.home
        lines = [
            f"hgar-fc: sysid {self.sysid} compid 1, instance {cfg.instance}, autopilot "
            f"{cfg.autopilot}, {cfg.configuration} configuration, {timing}",
            f"home: {home.lat_deg:.7f}, {home.lon_deg:.7f}, {home.alt_amsl_m:g} m AMSL, "
            f"heading {home.yaw_deg:g} deg; gains {self.vehicle.preset.name}; "
            f"payload {self.registry[PAYLOAD_PARAM]:g} kg",
        ]
        lines += self.transport.endpoints_description()
        if self.tlog is not None:
            lines.append(f"tlog: {self.tlog.path}")
        save = self.params_save_path
        if save is not None:
            lines.append(f"params: saved to {save} on exit")
        return lines

    @property
    def params_save_path(self) -> Path | None:
        cfg = self.config
        return cfg.params_save if cfg.params_save is not None else cfg.params_file

    def run(self, until: Callable[[], bool] | None = None) -> int:
        """Run until ``duration_s`` of simulated time, ``stop()`` or ``until()``; returns ticks."""
        return run_configured(self.scheduler, self.config, self._wait, until)

    def stop(self) -> None:
        """Ask ``run()`` to return after the current tick, ending a paced wait at once; safe
        from a signal handler and from another thread."""
        self.scheduler.stop()
        self.transport.wake()

    @property
    def wakeup_fd(self) -> int:
        """For ``signal.set_wakeup_fd``: a signal ends the paced runner's wait at once."""
        return self.transport.wakeup_fd

    @property
    def t_us(self) -> int:
        return self.scheduler.t_us

    @property
    def links(self) -> tuple[LinkId, ...]:
        """The peers the I/O task serves, in the order they appeared (the log link aside)."""
        return tuple(self._link_of[k] for k in self._keys if k is not TLOG)  # type: ignore[index]

    def stats(self) -> SchedulerStats:
        return self.scheduler.stats()

    def summary(self) -> RunSummary:
        s = self.scheduler.stats()
        counters = self.transport.counters()
        guard = self.endpoint.signing
        return RunSummary(
            sim_time_s=s.sim_time_s,
            wall_time_s=s.wall_time_s,
            real_time_factor=s.real_time_factor,
            cpu_share=s.cpu_share,
            jitter_p50_ms=s.jitter_p50_ms,
            jitter_p99_ms=s.jitter_p99_ms,
            jitter_max_ms=s.jitter_max_ms,
            paced_ticks=s.paced_ticks,
            overruns=s.overruns,
            work_overruns=s.work_overruns,
            tick_cpu_p50_ms=s.tick_cpu_p50_ms,
            tick_cpu_p99_ms=s.tick_cpu_p99_ms,
            tick_cpu_max_ms=s.tick_cpu_max_ms,
            io_wakeups=s.io_wakeups,
            slips=s.slips,
            frames_in=self.endpoint.stats.frames_in,
            frames_out=self.endpoint.stats.frames_out,
            datagrams_in=counters.datagrams_in,
            datagrams_out=counters.datagrams_out,
            signing=None if guard is None else guard.counters.line(),
            faults=dict(self.endpoint.stats.faults),
            kernel_drops=self.transport.kernel_drops(),
            rx=self.endpoint.stats.rx_line(self.endpoint.rx_budget),
            commands_executed=self.endpoint.stats.commands_executed,
            command_repeats=self.endpoint.stats.command_repeats,
        )

    def save_params(self) -> Path | None:
        """Write the current parameters to ``params_save_path`` (None: nothing to save)."""
        path = self.params_save_path
        if path is None:
            return None
        atomic_write(path, self.registry.dump_text())
        return path

    def close(self) -> list[str]:
        """Save parameters, close the log and the sockets (idempotent); returns problems."""
        if self._closed:
            return []
        self._closed = True
        problems: list[str] = []
        self.persister.flush()
        try:
            self.save_params()
        except OSError as exc:
            problems.append(f"parameters not saved: {exc}")
        if self.tlog is not None:
            self.tlog.close()
            if self.tlog.error:
                problems.append(self.tlog.error)
        self.transport.close()
        return problems

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
