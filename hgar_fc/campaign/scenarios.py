"""Campaign scenarios: what one run flies, and the metrics it reports.

Role: the built-in scenarios as a table (``SCENARIOS``), each a function ``fly(sim, setup)`` that
commands a ready ``Simulation`` through its public methods and returns a flat dict of metrics, plus
the ``module:function`` form for users' own scenarios (``resolve``). A scenario never reads the
wall clock or touches the network: a run is a pure function of its inputs and its seed.

Units are those in the names: metres, degrees, seconds of vehicle time, rad/s. Errors are actual
minus reference (``alt_err_m`` > 0: above the target). "Tilt" is the angle between the body z
axis and the vertical, acos(cos(roll) cos(pitch)). The scenarios follow docs/model.md section 8:

* ``hover``: free hover held above the origin (``start_hover``), with optional initial attitude
  errors; the station error is the distance from the held point (the unsensed-payload row).
* ``altitude_step``: hover, then a rest-to-rest quintic climb (docs/model.md 5.1; the Fig. 6 run).
* ``combined``: hover, then north/east/altitude in one quintic and a yaw quintic (docs/model.md 8
  "combined": 0 -> 2 m north, 1 m east, 2 m up in 8 s, yaw 0 -> 20 deg in 10 s).
* ``transform``: fold ("ground") or unfold ("air") on the ground (docs/model.md 6.4).
* ``ground_square``: drive waypoints in the ground configuration (docs/model.md 7.3).
* ``mission``: fly a QGroundControl ``.plan`` (or QGC WPL 110) file, as uploaded over MAVLink.
"""

from __future__ import annotations

import importlib
import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from hgar_fc.campaign.keys import KEYWORDS, Check, is_number, number_in, one_of
from hgar_fc.firmware.types import MissionItemReached, Reposition
from hgar_fc.simulation import Simulation

QUINTIC_PEAK_ACCEL = 10.0 / math.sqrt(3.0)
"""Peak acceleration of a rest-to-rest quintic of amplitude A and duration T is
(10/sqrt 3) A / T^2 (docs/model.md 5.1); the firmware sizes a yaw quintic from HGAR_YAW_ACC_MAX."""
STOP_SPEED_M_S = 0.01
"""Ground speed below which a driven waypoint counts as reached (with the tolerance)."""
CHECK_EVERY_S = 0.02
"""How often a scenario's end condition is looked at [s of vehicle time]."""

Metrics = dict[str, Any]


@dataclass(frozen=True)
class Option:
    """One scenario option: its default, its check and what it means."""

    default: Any
    check: Check
    doc: str
    required: bool = False


@dataclass(frozen=True)
class Setup:
    """What ``fly`` gets besides the Simulation: every option (defaults filled in), the initial
    attitude errors [rad] (roll, pitch, yaw), the scenario's prepared data (mission items) and
    the run's seed (the one the Simulation got)."""

    options: Mapping[str, Any]
    initial_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    data: Any = None
    seed: int = 0


@dataclass(frozen=True)
class Prepared:
    """Data a scenario reads before the campaign starts (shipped with each run), and a digest of
    its source so that a changed file makes new runs."""

    data: Any
    digest: str


@dataclass(frozen=True)
class Scenario:
    """A scenario: ``fly``, its options and how its Simulation is built.

    ``options`` None means free keyword options (``module:function``, checked against the
    function's signature). ``configuration`` gives the start configuration from the options;
    ``params`` the parameters the scenario sets itself from its options."""

    name: str
    fly: Callable[[Simulation, Setup], Mapping[str, Any]]
    options: Mapping[str, Option] | None
    doc: str
    configuration: Callable[[Mapping[str, Any]], str] | None = None
    log_rate_hz: float | None = None
    starts_in_hover: bool = False
    params: Callable[[Mapping[str, Any]], dict[str, float]] = field(default=lambda options: {})
    params_hint: str = ""
    """How to leave those parameters to the spec (shown when a spec sets one)."""
    prepare: Callable[[Mapping[str, Any], Path], Prepared] | None = None
    """Reads what the options name (a plan file) on the client, once, before any run."""

    @property
    def builtin(self) -> bool:
        return self.options is not None


# --------------------------------------------------------------------------- metric helpers


def _tilt_deg(euler_rad: np.ndarray) -> np.ndarray:
    """Angle of the body z axis from the vertical [deg]: acos(cos(roll) cos(pitch))."""
    c = np.cos(euler_rad[:, 0]) * np.cos(euler_rad[:, 1])
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def _wrap_deg(angle_rad: float) -> float:
    """An angle difference wrapped to -180..180 deg."""
    return math.degrees(math.remainder(angle_rad, math.tau))


def _abs_wrapped_deg(angle_rad: np.ndarray) -> np.ndarray:
    """|angle differences| wrapped to 0..180 deg."""
    return np.degrees(np.abs(np.remainder(angle_rad + math.pi, math.tau) - math.pi))


def _rotor_metrics(rotor_omega: np.ndarray) -> Metrics:
    return {
        "rotor_min_rad_s": float(rotor_omega.min()),
        "rotor_max_rad_s": float(rotor_omega.max()),
    }


def _start_hover(sim: Simulation, setup: Setup) -> tuple[float, float]:
    """Start in free hover at the option ``altitude_m`` with the initial errors; hold heading 0.

    Returns (start time [s], altitude [m])."""
    altitude = float(setup.options["altitude_m"])
    sim.start_hover(altitude, setup.initial_rad, hold_yaw_rad=0.0)
    return sim.state.t_s, altitude


# --------------------------------------------------------------------------- built-ins


def fly_hover(sim: Simulation, setup: Setup) -> Metrics:
    """Hold the point above the origin for ``duration_s``; station error against time."""
    t0, altitude = _start_hover(sim, setup)
    duration = float(setup.options["duration_s"])
    end = sim.run_for(duration)
    log = sim.log
    w = log.t_s > t0
    t = log.t_s[w]
    err = log.pos_ned_m[w] - np.array([0.0, 0.0, -altitude])
    dist = np.linalg.norm(err, axis=1)
    yaw = log.euler_rad[w, 2]
    tail = t >= t0 + duration / 2.0
    final = np.subtract(end.pos_ned_m, (0.0, 0.0, -altitude))
    return {
        "station_err_m": float(np.linalg.norm(final)),
        "station_err_max_m": float(dist.max()),
        "station_err_rms_m": float(np.sqrt(np.mean(dist**2))),
        "north_err_m": float(final[0]),
        "east_err_m": float(final[1]),
        "alt_err_m": float(-final[2]),
        "yaw_err_deg": _wrap_deg(end.euler_rad[2]),
        "yaw_err_tail_max_deg": float(_abs_wrapped_deg(yaw[tail]).max()),
        "tilt_max_deg": float(_tilt_deg(log.euler_rad[w]).max()),
        **_rotor_metrics(log.rotor_omega_rad_s[w]),
    }


def fly_altitude_step(sim: Simulation, setup: Setup) -> Metrics:
    """Hover ``hover_s``, then climb ``step_m`` in a quintic of ``duration_s``; settle."""
    o = setup.options
    _, altitude = _start_hover(sim, setup)
    sim.run_for(float(o["hover_s"]))
    t0 = sim.state.t_s
    target = altitude + float(o["step_m"])
    sim.goto(0.0, 0.0, target, duration_s=float(o["duration_s"]))
    end = sim.run_for(float(o["duration_s"]) + float(o["settle_s"]))
    log = sim.log
    w = log.t_s >= t0
    alt = -log.pos_ned_m[w, 2]
    ref_alt = -log.ref_pos_ned_m[w, 2]
    return {
        "alt_track_err_max_m": float(np.abs(alt - ref_alt).max()),
        "alt_err_m": float(-end.pos_ned_m[2] - target),
        "overshoot_m": float(max(0.0, alt.max() - target)),
        "horiz_err_max_m": float(np.hypot(log.pos_ned_m[w, 0], log.pos_ned_m[w, 1]).max()),
        "tilt_max_deg": float(_tilt_deg(log.euler_rad[w]).max()),
        **_rotor_metrics(log.rotor_omega_rad_s[w]),
    }


def _combined_params(options: Mapping[str, Any]) -> dict[str, float]:
    """HGAR_YAW_ACC_MAX that makes the yaw quintic last ``yaw_duration_s`` (0: the parameter's
    own value), from the quintic's peak acceleration (docs/model.md 5.1)."""
    duration = float(options["yaw_duration_s"])
    dyaw = abs(math.radians(float(options["yaw_deg"])))
    if duration <= 0.0 or dyaw == 0.0:
        return {}
    # 1e-4 above the limit, so that rounding never stretches the quintic past the duration
    return {"HGAR_YAW_ACC_MAX": QUINTIC_PEAK_ACCEL * dyaw / duration**2 * 1.0001}


def fly_combined(sim: Simulation, setup: Setup) -> Metrics:
    """Hover ``hover_s``, then one reposition north/east/up with a yaw change; track errors."""
    o = setup.options
    _, altitude = _start_hover(sim, setup)
    sim.run_for(float(o["hover_s"]))
    t0 = sim.state.t_s
    target = (float(o["north_m"]), float(o["east_m"]), altitude + float(o["climb_m"]))
    yaw = math.radians(float(o["yaw_deg"]))
    sim.command(Reposition(*target, yaw_rad=yaw, duration_s=float(o["duration_s"])))
    end = sim.run_for(
        max(float(o["duration_s"]), float(o["yaw_duration_s"])) + float(o["settle_s"])
    )
    log = sim.log
    w = log.t_s >= t0
    err = log.pos_ned_m[w] - log.ref_pos_ned_m[w]
    yaw_err = _abs_wrapped_deg(log.euler_rad[w, 2] - log.ref_euler_rad[w, 2])
    final = np.subtract(end.pos_ned_m, (target[0], target[1], -target[2]))
    return {
        "track_err_north_max_m": float(np.abs(err[:, 0]).max()),
        "track_err_east_max_m": float(np.abs(err[:, 1]).max()),
        "track_err_alt_max_m": float(np.abs(err[:, 2]).max()),
        "track_err_yaw_max_deg": float(yaw_err.max()),
        "pos_err_m": float(np.linalg.norm(final)),
        "yaw_err_deg": _wrap_deg(end.euler_rad[2] - yaw),
        "tilt_max_deg": float(_tilt_deg(log.euler_rad[w]).max()),
        **_rotor_metrics(log.rotor_omega_rad_s[w]),
    }


TRANSFORMING = ("to_ground", "to_air")


def _transform_start(options: Mapping[str, Any]) -> str:
    return "air" if options["target"] == "ground" else "ground"


def fly_transform(sim: Simulation, setup: Setup) -> Metrics:
    """Arm on the ground and fold (``target = "ground"``) or unfold (``"air"``)."""
    o = setup.options
    sim.arm()
    t0 = sim.state.t_s
    sim.transform(o["target"])
    try:
        end = sim.run_until(
            lambda s: s.configuration not in TRANSFORMING,
            float(o["timeout_s"]),
            check_every_s=CHECK_EVERY_S,
        )
    except TimeoutError:
        end = sim.state
    success = end.configuration == o["target"]
    log = sim.log
    w = log.t_s >= t0
    moving = log.arm_moving[w] > 0.0
    arm_err = np.abs(log.arm_ref_rad[w] - log.arm_angle_rad[w])[moving]
    return {
        "success": success,
        "transform_time_s": end.t_s - t0 if success else None,
        "arm_track_err_max_deg": float(np.degrees(arm_err.max())) if arm_err.size else 0.0,
        "arm_peak_deg": float(np.degrees(log.arm_angle_rad[w].max())),
        "arm_final_deg": float(np.degrees(np.mean(end.arm_angle_rad))),
        "progress_pct": end.transform_progress,
        "end_configuration": end.configuration,
        "rotor_max_rad_s": float(log.rotor_omega_rad_s[w].max()),
    }


def fly_ground_square(sim: Simulation, setup: Setup) -> Metrics:
    """Arm folded and drive to each waypoint in turn, stopping at each (docs/model.md 7.3)."""
    o = setup.options
    tolerance = float(o["tolerance_m"])
    sim.arm()
    t0 = sim.state.t_s
    reached = 0
    errors = []
    t_reached = None
    for north, east in o["waypoints"]:
        sim.drive_to(float(north), float(east))

        def stopped_at(s, n=float(north), e=float(east)) -> bool:
            dist = math.hypot(s.pos_ned_m[0] - n, s.pos_ned_m[1] - e)
            return dist < tolerance and math.hypot(*s.vel_ned_m_s[:2]) < STOP_SPEED_M_S

        try:
            s = sim.run_until(stopped_at, float(o["leg_timeout_s"]), check_every_s=CHECK_EVERY_S)
        except TimeoutError:
            break
        reached += 1
        t_reached = s.t_s - t0
        errors.append(math.hypot(s.pos_ned_m[0] - north, s.pos_ned_m[1] - east))
    end = sim.state
    last_n, last_e = o["waypoints"][reached - 1] if reached else (0.0, 0.0)
    log = sim.log
    w = log.t_s >= t0
    return {
        "legs_reached": reached,
        "reached_all": reached == len(o["waypoints"]),
        "time_s": t_reached,
        "wp_err_max_m": max(errors) if errors else None,
        "final_err_m": math.hypot(end.pos_ned_m[0] - last_n, end.pos_ned_m[1] - last_e),
        "speed_max_m_s": float(np.hypot(log.vel_ned_m_s[w, 0], log.vel_ned_m_s[w, 1]).max()),
    }


def fly_mission(sim: Simulation, setup: Setup) -> Metrics:
    """Upload the plan, arm, start it, and run until the vehicle leaves Mission mode."""
    o = setup.options
    items = setup.data
    sim.upload_mission(items)
    sim.arm()
    t0 = sim.state.t_s
    sim.start_mission()
    sim.run_for(CHECK_EVERY_S)
    try:
        end = sim.run_until(
            lambda s: s.mode != "Mission", float(o["timeout_s"]), check_every_s=CHECK_EVERY_S
        )
        mission_time = end.t_s - t0
    except TimeoutError:
        mission_time = None
    if float(o["after_s"]) > 0.0:
        sim.run_for(float(o["after_s"]))
    end = sim.state
    reached = {e.seq for e in sim.events() if isinstance(e, MissionItemReached)}
    log = sim.log
    w = log.t_s >= t0
    return {
        "completed": bool(items) and items[-1].seq in reached,
        "items_reached": len(reached),
        "mission_time_s": mission_time,
        "end_mode": end.mode,
        "tilt_max_deg": float(_tilt_deg(log.euler_rad[w]).max()),
        "speed_max_m_s": float(np.linalg.norm(log.vel_ned_m_s[w], axis=1).max()),
        "final_north_m": end.pos_ned_m[0],
        "final_east_m": end.pos_ned_m[1],
        "final_alt_m": -end.pos_ned_m[2],
        "hard_landing": end.hard_landing,
        "battery_used": 1.0 - end.battery_soc,
    }


def prepare_mission(options: Mapping[str, Any], base_dir: Path) -> Prepared:
    """The plan's firmware mission items, converted as the vehicle converts an upload."""
    from hgar_fc.campaign.missions import load_plan

    path = Path(options["plan"])
    items, digest = load_plan(
        path if path.is_absolute() else base_dir / path,
        options["home"],
        options["configuration"],
    )
    return Prepared(items, digest)


# --------------------------------------------------------------------------- option checks


def _positive(units: str, high: float = 3600.0) -> Check:
    check = number_in(0.0, high, units)

    def positive(value: Any) -> str | None:
        return check(value) or (None if value > 0 else f"{value:g} must be > 0")

    return positive


def _waypoints(value: Any) -> str | None:
    if not isinstance(value, list) or not value:
        return "must be a non-empty list of [north_m, east_m] pairs"
    for i, wp in enumerate(value):
        if not (isinstance(wp, list) and len(wp) == 2 and all(is_number(v) for v in wp)):
            return f"waypoint {i} ({wp!r}) is not a [north_m, east_m] pair of numbers"
        if max(abs(wp[0]), abs(wp[1])) > 1000.0:
            return f"waypoint {i} is more than 1 km from the origin"
    return None


def _home(value: Any) -> str | None:
    if value is None:
        return None
    if not (isinstance(value, list) and len(value) == 3 and all(is_number(v) for v in value)):
        return "must be [lat_deg, lon_deg, alt_amsl_m]"
    if not (-90.0 <= value[0] <= 90.0 and -180.0 <= value[1] <= 180.0):
        return f"{value!r} is not a latitude/longitude"
    return None


def _path(value: Any) -> str | None:
    return None if isinstance(value, str) and value else "must be a file path (a string)"


ALTITUDE = Option(10.0, _positive("m", 1000.0), "hover altitude above home [m] (free air)")


def _hover_start(
    name: str,
    fly: Callable[[Simulation, Setup], Mapping[str, Any]],
    doc: str,
    log_rate_hz: float,
    options: dict[str, Option],
    **more: Any,
) -> Scenario:
    """A scenario that starts in free hover at ``altitude_m`` (and takes initial errors)."""
    return Scenario(
        name,
        fly,
        {"altitude_m": ALTITUDE, **options},
        doc,
        configuration=lambda o: "air",
        log_rate_hz=log_rate_hz,
        starts_in_hover=True,
        **more,
    )


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        _hover_start(
            "hover",
            fly_hover,
            "free hover above the origin; station error",
            100.0,
            {"duration_s": Option(10.0, _positive("s"), "hover time [s]")},
        ),
        _hover_start(
            "altitude_step",
            fly_altitude_step,
            "hover, then a quintic altitude step (docs/model.md 8, Fig. 6)",
            500.0,
            {
                "step_m": Option(2.0, number_in(-9.0, 100.0, "m"), "climb (negative: descend) [m]"),
                "duration_s": Option(5.0, _positive("s"), "quintic duration [s]"),
                "hover_s": Option(2.0, number_in(0.0, 600.0, "s"), "hover before the step [s]"),
                "settle_s": Option(3.0, number_in(0.0, 600.0, "s"), "time after the quintic [s]"),
            },
        ),
        _hover_start(
            "combined",
            fly_combined,
            "hover, then position and yaw quintics together (docs/model.md 8 'combined')",
            500.0,
            {
                "north_m": Option(2.0, number_in(-100.0, 100.0, "m"), "north displacement [m]"),
                "east_m": Option(1.0, number_in(-100.0, 100.0, "m"), "east displacement [m]"),
                "climb_m": Option(2.0, number_in(-9.0, 100.0, "m"), "climb [m]"),
                "yaw_deg": Option(20.0, number_in(-180.0, 180.0, "deg"), "heading change [deg]"),
                "duration_s": Option(8.0, _positive("s"), "position quintic duration [s]"),
                "yaw_duration_s": Option(
                    10.0,
                    number_in(0.0, 600.0, "s"),
                    "yaw quintic duration [s], set through HGAR_YAW_ACC_MAX (0: the parameter)",
                ),
                "hover_s": Option(1.0, number_in(0.0, 600.0, "s"), "hover before the move [s]"),
                "settle_s": Option(4.0, number_in(0.0, 600.0, "s"), "time after the quintics [s]"),
            },
            params=_combined_params,
            params_hint=", or set yaw_duration_s = 0 to use the parameter",
        ),
        Scenario(
            "transform",
            fly_transform,
            {
                "target": Option("ground", one_of(("ground", "air")), "fold or unfold"),
                "timeout_s": Option(20.0, _positive("s"), "give up after [s]"),
            },
            "fold or unfold on the ground (docs/model.md 6.4)",
            configuration=_transform_start,
            log_rate_hz=500.0,
        ),
        Scenario(
            "ground_square",
            fly_ground_square,
            {
                "waypoints": Option(
                    [[2.0, 0.0], [2.0, 2.0], [0.0, 2.0]], _waypoints, "[north_m, east_m] list"
                ),
                "tolerance_m": Option(0.1, _positive("m", 10.0), "reached within [m]"),
                "leg_timeout_s": Option(20.0, _positive("s"), "give up a leg after [s]"),
            },
            "drive waypoints folded (docs/model.md 7.3)",
            configuration=lambda o: "ground",
            log_rate_hz=50.0,
        ),
        Scenario(
            "mission",
            fly_mission,
            {
                "plan": Option(
                    None, _path, "QGC .plan or WPL file, relative to the spec", required=True
                ),
                "home": Option(
                    None, _home, "[lat, lon, alt] of the vehicle's start (default: the plan's)"
                ),
                "configuration": Option("air", one_of(("air", "ground")), "start configuration"),
                "timeout_s": Option(600.0, _positive("s", 86400.0), "give up after [s]"),
                "after_s": Option(0.0, number_in(0.0, 3600.0, "s"), "run on after the end [s]"),
            },
            "fly a mission plan as uploaded over MAVLink",
            configuration=lambda o: o["configuration"],
            log_rate_hz=20.0,
            prepare=prepare_mission,
        ),
    )
}


# --------------------------------------------------------------------------- module:function


def is_custom(kind: str) -> bool:
    return ":" in kind


@lru_cache(maxsize=64)
def resolve(kind: str) -> Scenario:
    """The scenario named ``kind``: a built-in, or ``module:function`` imported here.

    Raises ValueError naming the problem (unknown name, module not importable, not callable)."""
    if kind in SCENARIOS:
        return SCENARIOS[kind]
    if not is_custom(kind):
        raise ValueError(
            f"unknown scenario {kind!r}; built-ins: {', '.join(SCENARIOS)}, "
            "or 'package.module:function'"
        )
    module_name, _, attr = kind.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"cannot import {module_name!r} for scenario {kind!r}: {exc}") from None
    func = getattr(module, attr, None)
    if not callable(func):
        raise ValueError(f"{module_name} has no function {attr!r}")
    given = [name for name in ENGINE_ARGUMENTS if name in inspect.signature(func).parameters]

    def fly(sim: Simulation, setup: Setup) -> Mapping[str, Any]:
        extra = {name: ENGINE_ARGUMENTS[name](setup.seed) for name in given}
        return func(sim, **setup.options, **extra)

    return Scenario(kind, fly, None, func.__doc__ or "")


ENGINE_ARGUMENTS: dict[str, Callable[[int], Any]] = {
    "seed": lambda seed: seed,
    "rng": lambda seed: np.random.default_rng([seed, RNG_STREAM]),
}
"""Arguments a ``module:function`` scenario gets when its signature names them: the run's seed,
and a generator of its own seeded from it (a stream apart from the Simulation's)."""
RNG_STREAM = 0x5CE4A210


def check_custom_options(kind: str, options: Mapping[str, Any]) -> str | None:
    """Why ``func(sim, **options)`` cannot be called (None: it can), from the signature."""
    taken = [name for name in options if name in ENGINE_ARGUMENTS]
    if taken:
        return f"{', '.join(taken)}: given to the function by the engine, not an option"
    module_name, _, attr = kind.partition(":")
    func = getattr(importlib.import_module(module_name), attr)
    parameters = inspect.signature(func).parameters
    extra = {name: None for name in ENGINE_ARGUMENTS if name in parameters}
    try:
        inspect.signature(func).bind(None, **options, **extra)
    except TypeError as exc:
        return f"{kind}: {exc}"
    return None


def start_keywords(scenario: Scenario, options: Mapping[str, Any]) -> dict[str, Any]:
    """The Simulation keywords a built-in scenario chooses itself (configuration, log rate)."""
    if not scenario.builtin:
        return {}
    assert scenario.configuration is not None and scenario.log_rate_hz is not None
    chosen = {"configuration": scenario.configuration(options), "log_rate_hz": scenario.log_rate_hz}
    assert set(chosen) <= set(KEYWORDS)
    return chosen
