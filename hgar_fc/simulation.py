"""``Simulation``: the in-process closed loop for researchers, notebooks and tests.

Role: drive one ``Vehicle`` (plant + sensors + firmware) with plain Python calls instead of
MAVLink. Commands are non-blocking: they are handed to the firmware at once (a refusal raises
``CommandRefusedError`` carrying the firmware's reason) and ``run_for`` advances simulated time,
1 kHz physics and 500 Hz control, as fast as the machine allows. ``state`` is the latest truth and
firmware status; ``log`` holds time series (numpy arrays) sampled at ``log_rate_hz``.

Example::

    sim = Simulation(payload_kg=0.25)
    sim.arm(); sim.takeoff(2.0); sim.run_for(8.0)
    print(sim.state.pos_ned_m, sim.log.pos_ned_m[:, 2].min())
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hgar_fc.airframe import hover_rotor_speeds
from hgar_fc.firmware.types import (
    CONFIGURATION_NAMES,
    Arm,
    AttitudeTarget,
    ChangeAltitude,
    Command,
    CommandResult,
    Configuration,
    Disarm,
    DriveTo,
    Event,
    Land,
    MissionItem,
    MissionType,
    Reposition,
    Result,
    SetPayload,
    StartMission,
    Takeoff,
    Transform,
    UploadPlan,
)
from hgar_fc.frames import euler_to_quat
from hgar_fc.interfaces import Quad, Vec3
from hgar_fc.params import ParamDef
from hgar_fc.vehicle import (
    DEFAULT_ORIGIN,
    FIRMWARE_RATE_HZ,
    GAIN_PARAM_NAMES,
    PHYSICS_DT_US,
    PHYSICS_RATE_HZ,
    Vehicle,
    apply_sensor_profile,
    build_registry,
)

TRANSFORM_TARGETS = {"ground": Configuration.GROUND, "air": Configuration.AIR}


class CommandRefusedError(RuntimeError):
    """A command was refused; the message is the firmware's reason, ``result`` the full answer."""

    def __init__(self, result: CommandResult) -> None:
        super().__init__(result.reason or result.result.name)
        self.result = result


@dataclass(frozen=True)
class SimState:
    """Latest truth and firmware status."""

    t_s: float
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    euler_rad: Vec3
    omega_frd_rad_s: Vec3
    rotor_omega_rad_s: Quad
    arm_angle_rad: Quad
    arm_rate_rad_s: Quad
    configuration: str
    """"ground", "air", "to_ground" or "to_air"."""
    armed: bool
    mode: str
    """Mode name, e.g. "Hold", "Takeoff", "Mission"."""
    landed: bool
    hard_landing: bool
    payload_kg: float
    """True carried payload."""
    believed_payload_kg: float
    battery_soc: float
    transform_progress: int
    payload_estimate_kg: float | None = None
    """In-flight payload estimate (docs/payload_estimation.md), None while PLD_EST_MODE = 0."""


LOG_FIELDS: tuple[tuple[str, int], ...] = (
    ("t_s", 1),
    ("pos_ned_m", 3),
    ("vel_ned_m_s", 3),
    ("euler_rad", 3),
    ("omega_frd_rad_s", 3),
    ("rotor_omega_rad_s", 4),
    ("arm_angle_rad", 4),
    ("arm_rate_rad_s", 4),
    ("ref_pos_ned_m", 3),
    ("ref_euler_rad", 3),
    ("thrust_n", 1),
    ("landed", 1),
    ("configuration", 1),
    ("armed", 1),
    ("arm_ref_rad", 4),
    ("arm_moving", 4),
    ("est_pos_ned_m", 3),
    ("est_vel_ned_m_s", 3),
    ("est_euler_rad", 3),
    ("est_valid", 1),
    ("believed_payload_kg", 1),
    ("payload_estimate_kg", 1),
)


class SimLog:
    """Time series of a run; each attribute of ``LOG_FIELDS`` is a numpy array (N,) or (N, k)."""

    def __init__(self) -> None:
        self._rows: list[tuple] = []
        self._cache: dict[str, np.ndarray] | None = None

    def append(self, row: tuple) -> None:
        self._rows.append(row)
        self._cache = None

    def __len__(self) -> int:
        return len(self._rows)

    def _arrays(self) -> dict[str, np.ndarray]:
        if self._cache is None:
            columns = list(zip(*self._rows, strict=True)) if self._rows else [()] * len(LOG_FIELDS)
            self._cache = {
                name: np.asarray(col, dtype=float).reshape(-1, width)
                if width > 1
                else np.asarray(col, dtype=float)
                for (name, width), col in zip(LOG_FIELDS, columns, strict=True)
            }
        return self._cache

    def __getattr__(self, name: str) -> np.ndarray:
        if name.startswith("_"):
            raise AttributeError(name)
        arrays = self._arrays()
        if name not in arrays:
            raise AttributeError(
                f"log has no series {name!r}; fields: {[f for f, _ in LOG_FIELDS]}"
            )
        return arrays[name]


class Simulation:
    """In-process HGAR: plant + firmware closed loop, commanded from Python."""

    def __init__(
        self,
        payload_kg: float = 0.0,
        believed_payload_kg: float | None = None,
        gains: str = "default",
        seed: int = 0,
        configuration: str = "air",
        params: dict[str, float] | None = None,
        log_rate_hz: float = 100.0,
        extra_param_defs: tuple[ParamDef, ...] = (),
        sensors: str = "ideal",
    ) -> None:
        registry = build_registry(extra_param_defs)
        apply_sensor_profile(registry, sensors)  # "ideal" keeps the paper runs exact
        registry.set_all({"SIM_PAYLOAD_KG": payload_kg, **(params or {})})
        self.vehicle = Vehicle(
            registry,
            DEFAULT_ORIGIN,
            seed=seed,
            configuration=configuration,
            gains=gains,
            believed_payload_kg=believed_payload_kg,
            # gains given by name in ``params`` win over the preset, as in a parameter file
            gain_overrides={k: v for k, v in (params or {}).items() if k in GAIN_PARAM_NAMES},
        )
        self.params = registry
        self.firmware = self.vehicle.firmware
        self.log = SimLog()
        self._tick = 0
        self._log_every = max(1, round(PHYSICS_RATE_HZ / log_rate_hz))
        self._fw_every = PHYSICS_RATE_HZ // FIRMWARE_RATE_HZ
        self._events: deque[Event] = deque(maxlen=10_000)
        self._step()  # t = 0: first sensor frame, firmware ready for commands

    # ------------------------------------------------------------------ time
    @property
    def t_s(self) -> float:
        return self._tick * PHYSICS_DT_US * 1e-6

    def _step(self) -> None:
        t_us = self._tick * PHYSICS_DT_US
        v = self.vehicle
        if self._tick % self._fw_every == 0:
            v.firmware_tick(t_us)
        if self._tick % self._log_every == 0:
            self._record(t_us)
        v.physics_tick(t_us)
        self._tick += 1

    def run_for(self, seconds: float) -> SimState:
        """Advance simulated time by ``seconds`` (rounded to whole physics steps)."""
        for _ in range(round(seconds * PHYSICS_RATE_HZ)):
            self._step()
        self._events.extend(self.firmware.drain_events())
        return self.state

    def run_until(
        self, predicate: Callable[[SimState], bool], timeout_s: float, check_every_s: float = 0.02
    ) -> SimState:
        """Run until ``predicate(state)`` holds; raises TimeoutError after ``timeout_s``."""
        end = self.t_s + timeout_s
        while self.t_s < end:
            self.run_for(check_every_s)
            state = self.state
            if predicate(state):
                return state
        raise TimeoutError(f"condition not met within {timeout_s} s (t = {self.t_s:.2f} s)")

    def _record(self, t_us: int) -> None:
        s = self.vehicle.state
        fw = self.firmware
        status = fw.status
        refs = fw.references()
        est = status.estimate
        assert est is not None  # the firmware ran first in this tick
        pld = fw.payload_estimate
        self.log.append(
            (
                t_us * 1e-6,
                s.pos_ned_m,
                s.vel_ned_m_s,
                s.euler_rad,
                s.omega_frd_rad_s,
                s.rotor_omega_rad_s,
                s.arm_angle_rad,
                s.arm_rate_rad_s,
                refs.ref_pos_ned_m,
                refs.ref_euler_rad,
                refs.thrust_n,
                float(s.landed),
                float(int(status.configuration)),
                float(status.armed),
                refs.arm_ref_rad,
                refs.arm_tracking,
                est.pos_ned_m,
                est.vel_ned_m_s,
                est.euler_rad,
                float(est.valid),
                status.payload.payload_kg,
                math.nan if pld is None else pld.payload_kg,
            )
        )

    # ------------------------------------------------------------------ state
    @property
    def state(self) -> SimState:
        s = self.vehicle.state
        status = self.firmware.status
        pld = self.firmware.payload_estimate
        return SimState(
            t_s=self.t_s,
            pos_ned_m=s.pos_ned_m,
            vel_ned_m_s=s.vel_ned_m_s,
            euler_rad=s.euler_rad,
            omega_frd_rad_s=s.omega_frd_rad_s,
            rotor_omega_rad_s=s.rotor_omega_rad_s,
            arm_angle_rad=s.arm_angle_rad,
            arm_rate_rad_s=s.arm_rate_rad_s,
            configuration=CONFIGURATION_NAMES[status.configuration],
            armed=status.armed,
            mode=status.mode_name,
            landed=s.landed,
            hard_landing=s.hard_landing,
            payload_kg=s.payload_kg,
            believed_payload_kg=status.payload.payload_kg,
            battery_soc=s.battery_soc,
            transform_progress=status.transform.progress,
            payload_estimate_kg=None if pld is None else pld.payload_kg,
        )

    # ------------------------------------------------------------------ commands
    def command(self, cmd: Command) -> CommandResult:
        """Hand a firmware command over; ``CommandRefusedError`` unless accepted or in progress."""
        result = self.firmware.handle_command(cmd)
        if result.result not in (Result.ACCEPTED, Result.IN_PROGRESS):
            raise CommandRefusedError(result)
        return result

    def set_param(self, name: str, value: float) -> None:
        """PARAM_SET equivalent; a refused value raises ValueError with the registry's reason."""
        self.params.set_all({name: value})

    def arm(self, force: bool = False) -> None:
        self.command(Arm(force=force))

    def disarm(self, force: bool = False) -> None:
        self.command(Disarm(force=force))

    def takeoff(self, altitude_m: float | None = None) -> None:
        """Climb to ``altitude_m`` above home (None: MIS_TAKEOFF_ALT), then hold."""
        self.command(Takeoff(altitude_m))

    def set_altitude(self, altitude_m: float) -> None:
        self.command(ChangeAltitude(altitude_m))

    def goto(
        self, north_m: float, east_m: float, altitude_m: float, duration_s: float | None = None
    ) -> None:
        """Fly to a point (NED north/east from the origin, altitude above home) and hold.

        ``duration_s`` stretches the quintic reference to at least that long (research use)."""
        self.command(Reposition(north_m, east_m, altitude_m, duration_s=duration_s))

    def start_hover(
        self,
        altitude_m: float,
        euler_rad: tuple[float, float, float] = (0.0, 0.0, 0.0),
        hold_yaw_rad: float = 0.0,
    ) -> None:
        """Research start: put the plant in free hover at ``altitude_m`` (attitude ``euler_rad``,
        hover rotor speeds of the true payload), arm, and hold the point above the origin with
        heading ``hold_yaw_rad``: any difference to ``euler_rad`` is an initial error, as in the
        paper's step runs (docs/model.md 8)."""
        v = self.vehicle
        hover = hover_rotor_speeds(v.state.payload_kg, v.airframe.rotor)
        v.state = dataclasses.replace(
            v.state,
            pos_ned_m=(0.0, 0.0, -altitude_m),
            quat_wxyz=euler_to_quat(euler_rad),
            landed=False,
            rotor_omega_rad_s=hover,
        )
        v.command = dataclasses.replace(v.command, rotor_omega_rad_s=hover)
        self.firmware.update(
            v.sensors.sample(v.state, self._tick * PHYSICS_DT_US), self._tick * PHYSICS_DT_US
        )
        self.command(Arm(force=True))
        self.firmware.hold_reference((0.0, 0.0, -altitude_m), hold_yaw_rad)

    def fly_attitude(
        self,
        altitude_m: float,
        roll_rad: float,
        pitch_rad: float,
        yaw_rad: float,
        duration_s: float | None = None,
    ) -> None:
        """Reference mode (b) of docs/model.md 5.1: quintics for altitude, roll, pitch and yaw.

        The position loop is off while it runs (the paper's Fig. 6 and 10-12), so a held tilt
        moves the vehicle; ``goto`` or ``set_altitude`` return to position control."""
        self.command(AttitudeTarget(altitude_m, roll_rad, pitch_rad, yaw_rad, duration_s))

    def land(self) -> None:
        self.command(Land())

    def drive_to(self, north_m: float, east_m: float) -> None:
        """Ground mode: drive to a point and stop (either configuration, landed and armed)."""
        self.command(DriveTo(north_m, east_m))

    def transform(self, target: str) -> None:
        """Start folding ("ground") or unfolding ("air"); progress in ``state``."""
        if target not in TRANSFORM_TARGETS:
            raise ValueError(f"transform target must be 'ground' or 'air', not {target!r}")
        self.command(Transform(TRANSFORM_TARGETS[target]))

    def set_payload(self, kg: float) -> None:
        """Tell the firmware the payload mass (the believed payload; the plant keeps its own)."""
        self.command(SetPayload(kg))

    def upload_mission(self, items: list[MissionItem] | tuple[MissionItem, ...]) -> None:
        self.command(UploadPlan(MissionType.MISSION, tuple(items)))

    def start_mission(self, first_seq: int = 0) -> None:
        self.command(StartMission(first_seq))

    def events(self) -> list[Event]:
        """Firmware events (status texts, mission progress, final results) since the last call."""
        self._events.extend(self.firmware.drain_events())
        events = list(self._events)
        self._events.clear()
        return events
