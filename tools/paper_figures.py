"""Regenerate the paper's figures 6-14 from the in-process closed loop, and print the errors.

Role: fly the docs/model.md section 8 runs through ``hgar_fc.Simulation`` (the firmware's own
controllers on the plant) with the PAPER gains (Table III) at payloads 0 and 250 g, plot desired
against actual as PNG files with matplotlib (Agg backend, no display), and print the maximum
tracking error of every figure and payload, plus the docs/model.md 8 checks of runs whose axis is
not plotted: an aligned table, then one JSON object on the last line (flat, like tools/bench.py)
for tests and CI.

Paper figure -> what is plotted (the captions of section VI):
    6  altitude               h = -z above the hover start    altitude run (5 s quintic, +2 m)
    7  Y-axis position        Y = -y (paper Y is west)        combined run
    8  X-axis position        X = x (north)                   combined run
    9  rotor speeds           omega_1..omega_4 [rad/s]        altitude run
    10 yaw                    psi_paper = -psi                attitude run
    11 pitch                  theta_paper = -theta            attitude run
    12 roll                   phi_paper = phi                 attitude run
    13 arm angle              beta (paper phi), arms 1, 2     fold 0 -> 85 deg, unfold 85 -> 0
    14 arm rate               beta' (paper phi')              same runs
The sign flips are docs/model.md 1.4 (NED/FRD inside, the paper's Z-up frame in the plots, stated in
each axis label).

Runs (docs/model.md 8; the recipes of tests/integration/test_model_section8.py):
* altitude: free hover at ``START_ALT_M`` for 2 s, then a rest-to-rest quintic (docs/model.md 5.1)
  of +2 m in exactly 5 s (``goto(..., duration_s=5)``); docs/model.md 8: max |e_h| = 5.5e-5 m.
* combined: north 0 -> 2 m, east 0 -> 1 m, altitude +2 m in 8 s and yaw 0 -> 20 deg in 10 s
  (HGAR_YAW_ACC_MAX = 5.774 dpsi / T^2 makes the yaw quintic 10 s long), reference mode (a) of
  docs/model.md 5.1: the position loop makes the tilt references, so only x and y are plotted; its
  altitude and yaw errors are printed as the ``combined_*`` checks of docs/model.md 8.
* attitude: reference mode (b) of docs/model.md 5.1, as the paper flies Fig. 10-12
  (``Simulation.fly_attitude``): quintics of altitude +2 m and, in the paper's frame, phi +3 deg,
  theta +4 deg and psi +20 deg together in 10 s, then 4 s of hold: the yaw error peaks 1.8 s
  after the quintic ends, on the barely damped 8.9 s swing of the PAPER yaw loop (docs/model.md 8),
  and keeps that amplitude after. The duration keeps the yaw quintic within docs/model.md 3.5
  (|psi''| <= HGAR_YAW_ACC_MAX, so T >= sqrt(5.774 |dpsi| / 0.025) = 9.0 s; checked before
  flying); a few degrees of tilt keep the drift it causes (the position loop is off) modest.
  Its altitude error is the ``attitude_*`` check.
* transform: fold (stage A arms 1+3, stage B arms 2+4) then unfold, eq. 46-48 with L1; the
  desired rate is the time derivative of the logged quintic reference (500 Hz samples).

Errors are actual minus desired, over the whole logged run after the start (hover included),
and for the arms over the samples where the sequencer tracks a reference.

Beyond the paper (``--payload``, docs/payload_estimation.md 8): an unsensed payload
(``UNSENSED_KG``, the belief 0 kg) from a free hover at START_ALT_M, flown three ways with the
same gains: the paper's controller (PD only; PLD_EST_MODE 1, so its estimate is plotted while the
controller is bit-identical to the estimator off), the robust option (integral action,
``ROBUST_KI``) and the estimating controller (PLD_EST_MODE 2). One PNG,
``payload_estimation.png``: station error and payload estimate over time.

Usage:
    .venv/bin/python tools/paper_figures.py [--out DIR] [--gains paper|default] [--quick]
    .venv/bin/python tools/paper_figures.py --payload [--out DIR] [--gains paper|default]
``--quick`` keeps the altitude run (the docs/model.md 8 figure) exact and shortens the hover, logs
the combined, attitude and transform runs at 100 Hz and skips the unfold: for tests, seconds.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

try:
    import matplotlib
except ImportError:  # the README's first set-up command installs no plotting library
    raise SystemExit(
        "tools/paper_figures.py needs matplotlib, which the 'plots' extra installs: "
        ".venv/bin/pip install -e '.[plots]' (the 'test' extra has it too)"
    ) from None

matplotlib.use("Agg")

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hgar_fc import Simulation
from hgar_fc.firmware.trajectory import QUINTIC_PEAK_ACCEL, yaw_duration
from hgar_fc.firmware.types import LongCommandFinished, Reposition, Result

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "out" / "figures"
PAYLOADS_KG = (0.0, 0.25)
GAIN_CHOICES = ("paper", "default")
START_ALT_M = 10.0
"""Free hover well above the ground: the runs are of flight, not of ground contact."""
FULL_LOG_HZ = 500.0
QUICK_LOG_HZ = 100.0
TRANSFORM_TIMEOUT_S = 14.0
TRANSFORM_POLL_S = 0.1
DPI = 100


PAPER_EULER_SIGN = (1.0, -1.0, -1.0)
"""docs/model.md 1.4: phi_paper = phi, theta_paper = -theta, psi_paper = -psi."""
PAPER_EULER_NAMES = ("phi", "theta", "psi")


@dataclass(frozen=True)
class Manoeuvre:
    """A hover start and one Reposition, relative to the hover point (docs/model.md 8)."""

    hover_s: float
    north_m: float
    east_m: float
    climb_m: float
    duration_s: float
    yaw_rad: float
    yaw_duration_s: float
    run_s: float
    """Time flown after the command."""

    def describe(self) -> str:
        """One line for the figure titles, e.g. "hover 2 s, then altitude +2 m in 5 s"."""
        legs = [
            f"{name} {value:+g} m"
            for name, value in (("north", self.north_m), ("east", self.east_m))
            if value
        ]
        legs.append(f"altitude {self.climb_m:+g} m in {self.duration_s:g} s")
        if self.yaw_rad:
            legs.append(f"yaw {math.degrees(self.yaw_rad):+g} deg in {self.yaw_duration_s:g} s")
        return f"hover {self.hover_s:g} s, then " + ", ".join(legs)


@dataclass(frozen=True)
class AttitudeManoeuvre:
    """A hover start and one AttitudeTarget (reference mode b, docs/model.md 5.1): quintics of the
    altitude (relative to the hover point), roll, pitch and yaw (NED/FRD), all over duration_s."""

    hover_s: float
    climb_m: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    duration_s: float
    run_s: float
    """Time flown after the command."""

    def describe(self) -> str:
        """One line for the figure titles, the angles in the paper's frame as plotted."""
        euler = (self.roll_rad, self.pitch_rad, self.yaw_rad)
        angles = ", ".join(
            f"{name} {sign * math.degrees(value):+.3g}"
            for name, sign, value in zip(PAPER_EULER_NAMES, PAPER_EULER_SIGN, euler, strict=True)
        )
        return (
            f"hover {self.hover_s:g} s, then reference mode (b): altitude {self.climb_m:+g} m, "
            f"paper {angles} deg, all in {self.duration_s:g} s"
        )

    def yaw_refusal(self, yaw_accel_max_rad_s2: float) -> str | None:
        """Why the yaw quintic would outrun the yaw authority (docs/model.md 3.5), or None."""
        shortest_s = yaw_duration(self.yaw_rad, yaw_accel_max_rad_s2)
        if self.duration_s >= shortest_s:
            return None
        return (
            f"attitude run: yaw {math.degrees(self.yaw_rad):+g} deg in {self.duration_s:g} s "
            f"exceeds HGAR_YAW_ACC_MAX = {yaw_accel_max_rad_s2:g} rad/s^2 "
            f"(docs/model.md 3.5 needs at least {shortest_s:.2f} s)"
        )


ALTITUDE = Manoeuvre(2.0, 0.0, 0.0, 2.0, 5.0, 0.0, 0.0, 6.0)
COMBINED = Manoeuvre(1.0, 2.0, 1.0, 2.0, 8.0, math.radians(20.0), 10.0, 14.0)
ATTITUDE = AttitudeManoeuvre(
    1.0, 2.0, math.radians(3.0), math.radians(-4.0), math.radians(-20.0), 10.0, 14.0
)
"""Steps of +3, +4 and +20 deg in the paper's frame (theta_paper = -theta, psi_paper = -psi)."""
QUICK_HOVER_S = 0.5


@dataclass(frozen=True)
class FlightRun:
    """A logged flight, time from the manoeuvre command, positions relative to the hover point."""

    payload_kg: float
    t_s: np.ndarray
    pos_ned_m: np.ndarray
    ref_pos_ned_m: np.ndarray
    euler_rad: np.ndarray
    ref_euler_rad: np.ndarray
    rotor_omega_rad_s: np.ndarray


@dataclass(frozen=True)
class ArmRun:
    """A logged transformation, time from its command; ref and ref rate NaN while not tracked."""

    label: str
    payload_kg: float
    t_s: np.ndarray
    angle_rad: np.ndarray
    rate_rad_s: np.ndarray
    ref_rad: np.ndarray
    ref_rate_rad_s: np.ndarray


@dataclass(frozen=True)
class Report:
    """What ``generate`` made: the printed figures (units in the names) and the PNG files."""

    figures: dict[str, float]
    paths: tuple[Path, ...]


def fly(payload_kg: float, gains: str, man: Manoeuvre, log_hz: float) -> FlightRun:
    """Hover at START_ALT_M, then fly ``man`` with the firmware's position reference."""
    sim = Simulation(payload_kg=payload_kg, gains=gains, log_rate_hz=log_hz)
    if man.yaw_duration_s > 0.0:
        # the yaw quintic's duration comes from its acceleration limit: pick the limit for T
        yaw_acc = QUINTIC_PEAK_ACCEL * abs(man.yaw_rad) / man.yaw_duration_s**2
        sim.set_param("HGAR_YAW_ACC_MAX", yaw_acc * (1.0 + 1e-4))
    sim.start_hover(START_ALT_M)
    t_start = sim.t_s
    sim.run_for(man.hover_s)
    t0 = sim.t_s
    target = (man.north_m, man.east_m, START_ALT_M + man.climb_m)
    sim.command(Reposition(*target, yaw_rad=man.yaw_rad, duration_s=man.duration_s))
    sim.run_for(man.run_s)
    return _flight_run(sim, payload_kg, t_start, t0)


def fly_attitude(payload_kg: float, gains: str, man: AttitudeManoeuvre, log_hz: float) -> FlightRun:
    """Hover at START_ALT_M, then fly ``man`` in reference mode (b); raises RuntimeError if its
    yaw quintic would need more yaw acceleration than HGAR_YAW_ACC_MAX allows."""
    sim = Simulation(payload_kg=payload_kg, gains=gains, log_rate_hz=log_hz)
    refusal = man.yaw_refusal(sim.params["HGAR_YAW_ACC_MAX"])
    if refusal is not None:
        raise RuntimeError(refusal)
    sim.start_hover(START_ALT_M)
    t_start = sim.t_s
    sim.run_for(man.hover_s)
    t0 = sim.t_s
    sim.fly_attitude(
        START_ALT_M + man.climb_m, man.roll_rad, man.pitch_rad, man.yaw_rad, man.duration_s
    )
    sim.run_for(man.run_s)
    return _flight_run(sim, payload_kg, t_start, t0)


def _flight_run(sim: Simulation, payload_kg: float, t_start: float, t0: float) -> FlightRun:
    """The log from the hover start, time from the command ``t0``, about the hover point."""
    log = sim.log
    keep = log.t_s >= t_start
    origin = np.array([0.0, 0.0, -START_ALT_M])
    return FlightRun(
        payload_kg=payload_kg,
        t_s=log.t_s[keep] - t0,
        pos_ned_m=log.pos_ned_m[keep] - origin,
        ref_pos_ned_m=log.ref_pos_ned_m[keep] - origin,
        euler_rad=log.euler_rad[keep],
        ref_euler_rad=log.ref_euler_rad[keep],
        rotor_omega_rad_s=log.rotor_omega_rad_s[keep],
    )


def _finish(sim: Simulation) -> LongCommandFinished:
    end = sim.t_s + TRANSFORM_TIMEOUT_S
    while sim.t_s < end:
        sim.run_for(TRANSFORM_POLL_S)
        for event in sim.events():
            if isinstance(event, LongCommandFinished):
                return event
    raise RuntimeError(f"transformation did not finish within {TRANSFORM_TIMEOUT_S} s")


def _arm_run(label: str, payload_kg: float, log_slice: dict[str, np.ndarray]) -> ArmRun:
    moving = log_slice["arm_moving"] > 0.0
    ref = np.where(moving, log_slice["arm_ref_rad"], np.nan)
    t = log_slice["t_s"]
    return ArmRun(
        label=label,
        payload_kg=payload_kg,
        t_s=t - t[0],
        angle_rad=log_slice["arm_angle_rad"],
        rate_rad_s=log_slice["arm_rate_rad_s"],
        ref_rad=ref,
        ref_rate_rad_s=np.gradient(ref, t, axis=0),
    )


def transform(payload_kg: float, gains: str, log_hz: float, unfold: bool) -> list[ArmRun]:
    """Fold the arms (and unfold them again); raises RuntimeError if a sequence fails."""
    sim = Simulation(payload_kg=payload_kg, gains=gains, log_rate_hz=log_hz)
    sim.arm()
    legs = [("fold", "ground")] + ([("unfold", "air")] if unfold else [])
    bounds = []
    for label, target in legs:
        start = len(sim.log)
        sim.transform(target)
        finished = _finish(sim)
        if finished.result is not Result.ACCEPTED:
            raise RuntimeError(f"{label} ended {finished.result.name}: {finished.reason}")
        bounds.append((label, start, len(sim.log)))
    log = sim.log
    names = ("t_s", "arm_angle_rad", "arm_rate_rad_s", "arm_ref_rad", "arm_moving")
    return [
        _arm_run(label, payload_kg, {n: getattr(log, n)[a:b] for n in names})
        for label, a, b in bounds
    ]


# ---------------------------------------------------------------- what each figure plots
Series = tuple[np.ndarray, np.ndarray]
"""(desired, actual) in the paper's frame and the plotted unit."""


@dataclass(frozen=True)
class FlightFigure:
    """A desired-vs-actual figure of a flight run, in the paper's frame (docs/model.md 1.4)."""

    number: int
    slug: str
    caption: str
    run: str
    """Key of the run: "altitude", "combined" or "attitude"."""
    ylabel: str
    unit: str
    series: Callable[[FlightRun], Series]
    err_scale: float
    """The error panel shows (actual - desired) * err_scale in err_unit."""
    err_unit: str


def _position(axis: int, sign: float) -> Callable[[FlightRun], Series]:
    return lambda r: (sign * r.ref_pos_ned_m[:, axis], sign * r.pos_ned_m[:, axis])


def _angle_deg(axis: int, sign: float) -> Callable[[FlightRun], Series]:
    return lambda r: (
        sign * np.degrees(r.ref_euler_rad[:, axis]),
        sign * np.degrees(r.euler_rad[:, axis]),
    )


FLIGHT_FIGURES: tuple[FlightFigure, ...] = (
    FlightFigure(6, "altitude", "altitude", "altitude", "altitude h = -z_NED above the start",
                 "m", _position(2, -1.0), 1e3, "mm"),
    FlightFigure(7, "y", "Y-axis position", "combined", "paper Y (west) = -y_NED (east)",
                 "m", _position(1, -1.0), 1e3, "mm"),
    FlightFigure(8, "x", "X-axis position", "combined", "paper X = x_NED (north)",
                 "m", _position(0, 1.0), 1e3, "mm"),
    FlightFigure(10, "yaw", "yawing angle", "attitude", "paper psi = -psi_NED",
                 "deg", _angle_deg(2, PAPER_EULER_SIGN[2]), 1e3, "mdeg"),
    FlightFigure(11, "pitch", "pitching angle", "attitude", "paper theta = -theta_NED",
                 "deg", _angle_deg(1, PAPER_EULER_SIGN[1]), 1e3, "mdeg"),
    FlightFigure(12, "roll", "rolling angle", "attitude", "paper phi = phi_NED",
                 "deg", _angle_deg(0, PAPER_EULER_SIGN[0]), 1e3, "mdeg"),
)  # fmt: skip


@dataclass(frozen=True)
class Check:
    """A docs/model.md 8 error of a run whose axis no figure shows: key RUN_slug_err_max_UNIT_Pg."""

    run: str
    slug: str
    unit: str
    series: Callable[[FlightRun], Series]


CHECKS: tuple[Check, ...] = (
    Check("combined", "altitude", "m", _position(2, -1.0)),
    Check("combined", "yaw", "deg", _angle_deg(2, PAPER_EULER_SIGN[2])),
    Check("attitude", "altitude", "m", _position(2, -1.0)),
)


@dataclass(frozen=True)
class RotorFigure:
    """The rotor speeds figure: the four omega_i of one flight run, a panel per payload."""

    number: int
    slug: str
    caption: str
    run: str


ROTOR_FIGURE = RotorFigure(9, "rotor_speeds", "angular speeds of the rotors", "altitude")


@dataclass(frozen=True)
class ArmFigure:
    """A desired-vs-actual figure of the transformation (fold and unfold panels)."""

    number: int
    slug: str
    caption: str
    ylabel: str
    unit: str
    key_unit: str
    """The unit as it appears in the JSON keys."""
    series: Callable[[ArmRun], Series]


ARM_FIGURES: tuple[ArmFigure, ...] = (
    ArmFigure(13, "arm_angle", "raising angle of the transformation mechanism",
              "arm angle beta (paper phi)", "deg", "deg",
              lambda r: (np.degrees(r.ref_rad), np.degrees(r.angle_rad))),
    ArmFigure(14, "arm_rate", "raising angular velocity of the transformation mechanism",
              "arm rate beta' (paper phi')", "deg/s", "deg_s",
              lambda r: (np.degrees(r.ref_rate_rad_s), np.degrees(r.rate_rad_s))),
)  # fmt: skip
ARMS_SHOWN = ((0, "arms 1 and 3"), (1, "arms 2 and 4"))
"""Opposite arms move together with the same reference, so one of each pair is drawn."""


def max_abs_error(desired: np.ndarray, actual: np.ndarray) -> float:
    """max |actual - desired| over the samples where both are defined (NaN if there are none)."""
    err = np.abs(np.asarray(actual, dtype=float) - np.asarray(desired, dtype=float))
    return float(np.nanmax(err)) if np.isfinite(err).any() else math.nan


def payload_tag(payload_kg: float) -> str:
    """The payload as it appears in the JSON keys, e.g. 0.25 kg -> 250g."""
    return f"{round(payload_kg * 1000.0)}g"


def flight_errors(runs: dict[str, list[FlightRun]]) -> dict[str, float]:
    """Max tracking error per flight figure and payload (figNN_slug_err_max_UNIT_Pg), of the
    CHECKS (RUN_slug_err_max_UNIT_Pg), and the rotor speed range of figure 9
    (figNN_omegaI_min/max_rad_s_Pg)."""
    figures: dict[str, float] = {}
    for spec in FLIGHT_FIGURES:
        for run in runs[spec.run]:
            tag = payload_tag(run.payload_kg)
            key = f"fig{spec.number:02d}_{spec.slug}_err_max_{spec.unit}_{tag}"
            figures[key] = max_abs_error(*spec.series(run))
    for check in CHECKS:
        for run in runs[check.run]:
            key = f"{check.run}_{check.slug}_err_max_{check.unit}_{payload_tag(run.payload_kg)}"
            figures[key] = max_abs_error(*check.series(run))
    prefix = f"fig{ROTOR_FIGURE.number:02d}"
    for run in runs[ROTOR_FIGURE.run]:
        tag = payload_tag(run.payload_kg)
        for i, omega in enumerate(run.rotor_omega_rad_s.T, start=1):
            figures[f"{prefix}_omega{i}_min_rad_s_{tag}"] = float(omega.min())
            figures[f"{prefix}_omega{i}_max_rad_s_{tag}"] = float(omega.max())
    return figures


def arm_errors(legs: dict[float, list[ArmRun]]) -> dict[str, float]:
    """Max arm angle and rate errors, all four arms, per leg and payload
    (figNN_slug_LEG_err_max_UNIT_Pg)."""
    figures: dict[str, float] = {}
    for payload_kg, runs in legs.items():
        for run in runs:
            for spec in ARM_FIGURES:
                key = (
                    f"fig{spec.number:02d}_{spec.slug}_{run.label}_err_max_{spec.key_unit}_"
                    f"{payload_tag(payload_kg)}"
                )
                figures[key] = max_abs_error(*spec.series(run))
    return figures


# ---------------------------------------------------------------- plotting
PAYLOAD_COLORS = ("tab:blue", "tab:orange", "tab:green")
ROTOR_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
FIGSIZE_IN = (8.0, 5.6)


def _desired_actual(ax: Axes, t: np.ndarray, series: Series, color: str, tag: str) -> None:
    desired, actual = series
    ax.plot(t, desired, color=color, lw=4.0, alpha=0.3, label=f"desired, {tag}")
    ax.plot(t, actual, color=color, lw=1.2, label=f"actual, {tag}")


def _grid(*axes: Axes) -> None:
    for ax in axes:
        ax.grid(True, alpha=0.4)


def _save(fig: Figure, out: Path, number: int, slug: str) -> Path:
    path = out / f"fig{number:02d}_{slug}.png"
    fig.savefig(path, dpi=DPI)
    return path


def plot_flight(spec: FlightFigure, runs: list[FlightRun], subtitle: str, out: Path) -> Path:
    """Desired and actual (top) and their difference (bottom) for every payload."""
    fig = Figure(figsize=FIGSIZE_IN, layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    for run, color in zip(runs, PAYLOAD_COLORS, strict=False):
        tag = f"{run.payload_kg * 1000.0:.0f} g"
        desired, actual = spec.series(run)
        _desired_actual(top, run.t_s, (desired, actual), color, tag)
        err = (actual - desired) * spec.err_scale
        bottom.plot(run.t_s, err, color=color, lw=1.0, label=tag)
    fig.suptitle(
        f"Fig. {spec.number}: trajectory response for the {spec.caption}\n{subtitle}", wrap=True
    )
    top.set_ylabel(f"{spec.ylabel} [{spec.unit}]")
    top.legend(loc="best", fontsize=8, ncols=2)
    bottom.set_ylabel(f"actual - desired [{spec.err_unit}]")
    bottom.set_xlabel("time since the manoeuvre command t [s]")
    bottom.legend(loc="best", fontsize=8)
    _grid(top, bottom)
    return _save(fig, out, spec.number, spec.slug)


def plot_rotors(runs: list[FlightRun], subtitle: str, out: Path) -> Path:
    """The four rotor speeds, one panel per payload."""
    spec = ROTOR_FIGURE
    fig = Figure(figsize=(FIGSIZE_IN[0], 4.6), layout="constrained")
    axes = fig.subplots(1, len(runs), sharey=True, squeeze=False)[0]
    for ax, run in zip(axes, runs, strict=True):
        for i, color in enumerate(ROTOR_COLORS):
            omega = run.rotor_omega_rad_s[:, i]
            ax.plot(run.t_s, omega, color=color, lw=1.2, label=f"omega_{i + 1}")
        ax.set_title(f"payload {run.payload_kg * 1000.0:.0f} g", fontsize=10)
        ax.set_xlabel("time since the manoeuvre command t [s]")
        ax.legend(loc="best", fontsize=8)
        _grid(ax)
    axes[0].set_ylabel("rotor speed omega_i [rad/s]")
    fig.suptitle(f"Fig. {spec.number}: {spec.caption}\n{subtitle}", wrap=True)
    return _save(fig, out, spec.number, spec.slug)


def plot_arm(spec: ArmFigure, runs: list[ArmRun], subtitle: str, out: Path) -> Path:
    """Desired and actual (top) and their difference (bottom), one column per leg."""
    fig = Figure(figsize=FIGSIZE_IN, layout="constrained")
    grid = fig.subplots(2, len(runs), sharex="col", squeeze=False, height_ratios=(2.2, 1.0))
    for col, run in enumerate(runs):
        top, bottom = grid[0][col], grid[1][col]
        desired, actual = spec.series(run)
        for (i, pair), color in zip(ARMS_SHOWN, ROTOR_COLORS, strict=False):
            _desired_actual(top, run.t_s, (desired[:, i], actual[:, i]), color, pair)
            bottom.plot(run.t_s, actual[:, i] - desired[:, i], color=color, lw=1.0, label=pair)
        top.set_title(run.label, fontsize=10)
        top.legend(loc="center right", fontsize=8)
        bottom.set_xlabel(f"time since the {run.label} command t [s]")
        _grid(top, bottom)
    grid[0][0].set_ylabel(f"{spec.ylabel} [{spec.unit}]")
    grid[1][0].set_ylabel(f"actual - desired [{spec.unit}]")
    fig.suptitle(f"Fig. {spec.number}: {spec.caption}\n{subtitle}", wrap=True)
    return _save(fig, out, spec.number, spec.slug)


# ---------------------------------------------------------------- beyond the paper: payload
UNSENSED_KG = 0.25
PAYLOAD_RUN_S = 45.0
PAYLOAD_LOG_HZ = 50.0
ROBUST_KI = {"HGAR_XY_KI": 0.4, "HGAR_ALT_KI": 5.0, "HGAR_ATT_KI": 5.0}
"""The robust option of docs/payload_estimation.md 6 (each below the Routh bound K_p K_d)."""
PAYLOAD_RUNS: tuple[tuple[str, str, dict[str, float]], ...] = (
    ("paper", "paper's controller (PD; PLD_EST_MODE 1: estimate only)", {"PLD_EST_MODE": 1}),
    ("robust", "robust option (integral action, HGAR_*_KI)", ROBUST_KI),
    ("estimating", "estimating (PLD_EST_MODE 2)", {"PLD_EST_MODE": 2}),
)
PAYLOAD_SLUG = "payload_estimation.png"


@dataclass(frozen=True)
class PayloadRun:
    """One unsensed-payload hover: time from the hover start, station error, estimate."""

    key: str
    label: str
    t_s: np.ndarray
    station_error_m: np.ndarray
    estimate_kg: np.ndarray
    believed_kg: np.ndarray


def fly_unsensed(
    key: str, label: str, params: dict[str, float], gains: str, payload_kg: float, run_s: float
) -> PayloadRun:
    """Free hover at START_ALT_M with ``payload_kg`` aboard and the belief 0 kg."""
    sim = Simulation(
        payload_kg=payload_kg,
        believed_payload_kg=0.0,
        gains=gains,
        params=params,
        log_rate_hz=PAYLOAD_LOG_HZ,
    )
    sim.start_hover(START_ALT_M)
    t0 = sim.t_s
    sim.run_for(run_s)
    log = sim.log
    keep = log.t_s >= t0
    hold = np.array([0.0, 0.0, -START_ALT_M])
    return PayloadRun(
        key=key,
        label=label,
        t_s=log.t_s[keep] - t0,
        station_error_m=np.linalg.norm(log.pos_ned_m[keep] - hold, axis=1),
        estimate_kg=log.payload_estimate_kg[keep],
        believed_kg=log.believed_payload_kg[keep],
    )


def plot_payload(runs: list[PayloadRun], payload_kg: float, gains: str, out: Path) -> Path:
    """Station error (top, log scale) and payload estimate (bottom) of the three controllers."""
    fig = Figure(figsize=FIGSIZE_IN, layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(1.6, 1.0))
    for run, color in zip(runs, ROTOR_COLORS, strict=False):
        top.semilogy(run.t_s, np.maximum(run.station_error_m, 1e-4), color=color, lw=1.3,
                     label=run.label)  # fmt: skip
        if np.isfinite(run.estimate_kg).any():
            bottom.plot(run.t_s, 1000.0 * run.estimate_kg, color=color, lw=1.3,
                        label=f"estimate, {run.key}")  # fmt: skip
        if run.key == "estimating":
            bottom.plot(run.t_s, 1000.0 * run.believed_kg, color=color, lw=3.0, alpha=0.3,
                        label="believed (applied), estimating")  # fmt: skip
    bottom.axhline(1000.0 * payload_kg, color="black", ls="--", lw=1.0, label="true payload")
    top.set_ylabel("station error |p - p_hold| [m]")
    top.legend(loc="best", fontsize=8)
    bottom.set_ylabel("payload [g]")
    bottom.set_xlabel("time since the hover start t [s]")
    bottom.legend(loc="best", fontsize=8)
    _grid(top, bottom)
    fig.suptitle(
        f"Unsensed payload {1000.0 * payload_kg:.0f} g (the firmware believes 0 g), "
        f"free hover at {START_ALT_M:g} m, {gains.upper()} gains",
        wrap=True,
    )
    path = out / PAYLOAD_SLUG
    fig.savefig(path, dpi=DPI)
    return path


def payload_comparison(
    out: Path, gains: str = "paper", payload_kg: float = UNSENSED_KG, run_s: float = PAYLOAD_RUN_S
) -> Report:
    """Fly the three runs, write the PNG; figures: final station error per run [m], final
    estimate error of the estimating run [kg]."""
    out.mkdir(parents=True, exist_ok=True)
    runs = [fly_unsensed(k, label, p, gains, payload_kg, run_s) for k, label, p in PAYLOAD_RUNS]
    figures = {f"payload_{r.key}_final_station_error_m": float(r.station_error_m[-1]) for r in runs}
    for r in runs:
        figures[f"payload_{r.key}_max_station_error_m"] = float(r.station_error_m.max())
    est = {r.key: r for r in runs}["estimating"]
    figures["payload_estimating_final_estimate_error_kg"] = float(est.estimate_kg[-1] - payload_kg)
    return Report(figures, (plot_payload(runs, payload_kg, gains, out),))


# ---------------------------------------------------------------- the whole set
def _fly_any(
    payload_kg: float, gains: str, man: Manoeuvre | AttitudeManoeuvre, log_hz: float
) -> FlightRun:
    if isinstance(man, AttitudeManoeuvre):
        return fly_attitude(payload_kg, gains, man, log_hz)
    return fly(payload_kg, gains, man, log_hz)


def format_table(figures: dict[str, float]) -> str:
    """Figures as an aligned two-column table (units are in the names)."""
    width = max((len(k) for k in figures), default=0)
    return "\n".join(f"{key:<{width}}  {value:12.4g}" for key, value in figures.items())


def generate(out: Path, gains: str = "paper", quick: bool = False) -> Report:
    """Fly every run, write the nine PNGs into ``out``; the figures and the PNG paths."""
    out.mkdir(parents=True, exist_ok=True)
    log_hz = QUICK_LOG_HZ if quick else FULL_LOG_HZ
    hover = {"hover_s": QUICK_HOVER_S} if quick else {}
    manoeuvres: dict[str, tuple[Manoeuvre | AttitudeManoeuvre, float]] = {
        "altitude": (dataclasses.replace(ALTITUDE, **hover), FULL_LOG_HZ),
        "combined": (dataclasses.replace(COMBINED, **hover), log_hz),
        "attitude": (dataclasses.replace(ATTITUDE, **hover), log_hz),
    }
    runs = {
        key: [_fly_any(p, gains, man, hz) for p in PAYLOADS_KG]
        for key, (man, hz) in manoeuvres.items()
    }
    legs = {p: transform(p, gains, log_hz, unfold=not quick) for p in PAYLOADS_KG}
    payloads = " and ".join(f"{p * 1000.0:.0f} g" for p in PAYLOADS_KG)
    subtitles = {
        key: f"{man.describe()}; {gains.upper()} gains, payload {payloads}"
        for key, (man, _) in manoeuvres.items()
    }
    arm_legs = " then ".join(run.label for run in legs[PAYLOADS_KG[0]])
    arm_subtitle = f"{arm_legs}, {gains.upper()} gains, payload {PAYLOADS_KG[0] * 1000.0:.0f} g"
    paths = [plot_flight(s, runs[s.run], subtitles[s.run], out) for s in FLIGHT_FIGURES]
    paths.append(plot_rotors(runs[ROTOR_FIGURE.run], subtitles[ROTOR_FIGURE.run], out))
    paths.extend(plot_arm(s, legs[PAYLOADS_KG[0]], arm_subtitle, out) for s in ARM_FIGURES)
    return Report({**flight_errors(runs), **arm_errors(legs)}, tuple(sorted(paths)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="PNG directory")
    parser.add_argument("--gains", choices=GAIN_CHOICES, default="paper", help="gain preset")
    parser.add_argument("--quick", action="store_true", help="shorter runs, for tests")
    parser.add_argument(
        "--payload", action="store_true", help="only the unsensed-payload comparison"
    )
    args = parser.parse_args(argv)
    try:
        if args.payload:
            report = payload_comparison(args.out, args.gains)
        else:
            report = generate(args.out, args.gains, args.quick)
    except (OSError, RuntimeError) as exc:  # an unwritable --out, a refused or failed run
        print(f"paper_figures: {exc}", file=sys.stderr)
        return 1
    print("\n".join(str(p) for p in report.paths))
    heading = "station errors" if args.payload else "maximum tracking errors and rotor speed ranges"
    print(f"{heading}, {args.gains.upper()} gains:")
    print(format_table(dict(sorted(report.figures.items()))))
    print(json.dumps(report.figures, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
