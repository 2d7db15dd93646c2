"""Several emulated HGARs in one process under one scheduler: ``hgar-fc --count N``.

Role: the composition root of a swarm (docs/connecting.md#several-vehicles). Vehicle k of
``--instance I --count N`` is exactly what ``hgar-fc --instance I+k`` with the same options would
be: its own ``Emulator`` (parameters, plant, firmware, MAVLink endpoint, UDP sockets of the
PX4-SITL port plan for instance I+k, sysid 1+I+k, or ``--sysid S`` + k), its own state, streams
and links, and nothing shared with its neighbours but the clock. One ``Scheduler`` runs every
vehicle's task table, each task named ``<task>.<k>`` and in vehicle order within a tick, so the
vehicles advance in the same 1 ms ticks of one vehicle time; each vehicle's task table, rates and
order are those of a single vehicle (hgar_fc/app.py), so vehicle k flies as it would alone.

Files: a per-vehicle file of ``--params FILE`` and ``--tlog FILE`` is ``FILE`` with ``.k``
before its suffix (``swarm.params`` -> ``swarm.0.params``, ``swarm.1.params``...), since N
vehicles cannot share one parameter file or one log.

Waiting: a paced swarm waits between ticks on one selector over every vehicle's sockets and marks
the vehicles whose sockets are readable, so a command is handled at once and an idle tick costs
one select() for the whole swarm. In lockstep each vehicle's transport polls when data can be
there (``UdpTransport.receive_due``). Time: nothing here reads the wall clock (the scheduler does).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

from hgar_fc.app import Emulator, EmulatorConfig, RunSummary, run_configured
from hgar_fc.mavlink.transport import MAX_INSTANCE, ReadinessGroup
from hgar_fc.scheduler import BASE_RATE_HZ, Scheduler, SchedulerStats, Task

MAX_COUNT = MAX_INSTANCE + 1
"""Instances 0..254: at most 255 vehicles (sysid 1..255)."""


def numbered_path(path: Path | None, k: int) -> Path | None:
    """``FILE`` with ``.k`` before its suffix (``a/b.tlog`` -> ``a/b.3.tlog``); None stays None."""
    if path is None:
        return None
    return path.with_name(f"{path.stem}.{k}{path.suffix}")


def vehicle_config(config: EmulatorConfig, count: int, k: int) -> EmulatorConfig:
    """The configuration of vehicle ``k`` (0-based) of a swarm of ``count`` started with ``config``.

    Raises ValueError when the swarm does not fit the instance or sysid range.
    """
    if not 1 <= count <= MAX_COUNT:
        raise ValueError(f"count {count} outside 1..{MAX_COUNT}")
    last = config.instance + count - 1
    if last > MAX_INSTANCE:
        raise ValueError(
            f"--instance {config.instance} --count {count} needs instances up to {last}, "
            f"beyond {MAX_INSTANCE} (sysid = 1 + instance)"
        )
    if config.sysid is not None and config.sysid + count - 1 > 255:
        raise ValueError(f"--sysid {config.sysid} --count {count} needs sysids beyond 255")
    if count == 1:
        return config
    return dataclasses.replace(
        config,
        instance=config.instance + k,
        sysid=None if config.sysid is None else config.sysid + k,
        params_file=numbered_path(config.params_file, k),
        params_save=numbered_path(config.params_save, k),
        tlog=numbered_path(config.tlog, k),
    )


class Swarm:
    """``count`` emulators on one scheduler: ``run()``, ``stop()`` (signal-safe), ``close()``."""

    def __init__(self, config: EmulatorConfig, count: int) -> None:
        configs = [vehicle_config(config, count, k) for k in range(count)]
        self.config = config
        self.vehicles: list[Emulator] = []
        try:
            for c in configs:
                self.vehicles.append(Emulator(c))
        except BaseException:
            self.close()
            raise
        tasks: list[Task] = []
        for k, emu in enumerate(self.vehicles):
            tasks += [dataclasses.replace(t, name=f"{t.name}.{k}") for t in emu.scheduler.tasks]
        self.scheduler = Scheduler(tasks, base_rate_hz=BASE_RATE_HZ)
        for emu in self.vehicles:
            # Every vehicle's clock, statistics and pace monitor are the swarm's.
            emu.scheduler = self.scheduler
        self._readiness = ReadinessGroup([emu.transport for emu in self.vehicles])
        self._closed = False

    @property
    def warnings(self) -> list[str]:
        return [f"vehicle {emu.sysid}: {w}" for emu in self.vehicles for w in emu.warnings]

    def startup_lines(self) -> list[str]:
        """Each vehicle's banner, one block per vehicle, then one line for the swarm."""
        lines: list[str] = []
        for emu in self.vehicles:
            lines += emu.startup_lines()
        lines.append(
            f"swarm: {len(self.vehicles)} vehicles, sysids "
            f"{self.vehicles[0].sysid}..{self.vehicles[-1].sysid}, one scheduler"
        )
        return lines

    def _wait(self, timeout_s: float) -> bool:
        """The paced runner's wait over every vehicle's sockets; marks the vehicles with data."""
        ready = self._readiness.wait(timeout_s)
        vehicles = self.vehicles
        for i in ready:
            vehicles[i].mark_readable()
        return bool(ready)

    def run(self, until: Callable[[], bool] | None = None) -> int:
        """Run until ``duration_s`` of simulated time, ``stop()`` or ``until()``; returns ticks."""
        return run_configured(self.scheduler, self.config, self._wait, until)

    def stop(self) -> None:
        """Ask ``run()`` to return after the current tick, ending a paced wait at once; safe
        from a signal handler and from another thread."""
        self.scheduler.stop()
        self.vehicles[0].transport.wake()

    @property
    def wakeup_fd(self) -> int:
        """For ``signal.set_wakeup_fd``: a signal ends the swarm's paced wait at once."""
        return self.vehicles[0].wakeup_fd

    @property
    def t_us(self) -> int:
        return self.scheduler.t_us

    def stats(self) -> SchedulerStats:
        return self.scheduler.stats()

    def summaries(self) -> list[RunSummary]:
        """Each vehicle's run summary (the timing figures are the swarm's)."""
        return [emu.summary() for emu in self.vehicles]

    def summary(self) -> RunSummary:
        """The swarm's run: the scheduler's timing; frames, datagrams and commands summed."""
        each = self.summaries()
        drops = [s.kernel_drops for s in each]
        faults: dict[str, int] = {}
        for s in each:
            for kind, n in (s.faults or {}).items():
                faults[kind] = faults.get(kind, 0) + n
        return dataclasses.replace(
            each[0],
            frames_in=sum(s.frames_in for s in each),
            frames_out=sum(s.frames_out for s in each),
            datagrams_in=sum(s.datagrams_in for s in each),
            datagrams_out=sum(s.datagrams_out for s in each),
            commands_executed=sum(s.commands_executed for s in each),
            command_repeats=sum(s.command_repeats for s in each),
            kernel_drops=None if None in drops else sum(d for d in drops if d is not None),
            signing=None,
            faults=faults,
        )

    def close(self) -> list[str]:
        """Close every vehicle (idempotent); returns their problems, each naming its sysid."""
        if getattr(self, "_closed", False):
            return []
        self._closed = True
        readiness = getattr(self, "_readiness", None)
        if readiness is not None:
            readiness.close()
        problems: list[str] = []
        for emu in self.vehicles:
            problems += [f"vehicle {emu.sysid}: {p}" for p in emu.close()]
        return problems

    def __enter__(self) -> Swarm:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
