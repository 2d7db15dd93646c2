"""Fly the estimator's target scenarios, plot estimate against truth and print the RMS errors.

Role: the measurement behind docs/estimator.md 5, as tools/paper_figures.py is for the paper.
Each scenario flies ``hgar_fc.Simulation(sensors="noisy")`` (noise and biases on, the firmware on
its estimator) and records, at 50 Hz, the estimate, the truth and the estimator's status. Output:

* PNGs per scenario: position, velocity and attitude errors (estimate - truth) with the
  estimator's own 3-sigma band where it has one, and the innovations with their test ratios;
* a table of RMS errors against the targets, then one JSON object on the last line (flat).

Scenarios (targets of the issue; the RMS is over the window after take-off and settling):
    hover     60 s hover at 2 m, no wind                 tilt 0.5 deg, heading 1.5 deg,
                                                         horizontal 0.3 m, altitude 0.15 m,
                                                         velocity 0.1 m/s
    combined  docs/model.md 8's combined manoeuvre       the same bounds
              (north 2 m, east 1 m, up 2 m in 8 s, yaw 20 deg)
    wind      60 s hover in 5 m/s wind + 1 m/s rms       twice the bounds; station <= 0.5 m
              turbulence
    ground    the docs/model.md 7.3 square on wheels     every waypoint within 0.3 m (truth)

Usage:
    python tools/estimator_report.py [--out DIR] [--seed N] [--quick]
``--quick`` shortens the hovers to 10 s (for tests and a first look).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

from hgar_fc import Simulation  # noqa: E402
from hgar_fc.firmware.types import Reposition  # noqa: E402

DEFAULT_OUT = _ROOT / "docs" / "figures" / "estimator"
RECORD_EVERY = 10
"""Firmware ticks between recorded samples (50 Hz)."""
TARGETS = {"tilt_deg": 0.5, "yaw_deg": 1.5, "horiz_m": 0.3, "alt_m": 0.15, "vel_m_s": 0.1}
SQUARE = ((2.0, 0.0), (2.0, 2.0), (0.0, 2.0), (0.0, 0.0))


@dataclass
class Record:
    """Samples of one run (lists of tuples, turned into arrays by ``arrays``)."""

    rows: dict[str, list] = field(default_factory=dict)

    def add(self, **values: object) -> None:
        for k, v in values.items():
            self.rows.setdefault(k, []).append(v)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.rows.items()}


def _recording(sim: Simulation) -> Record:
    """Wrap the vehicle's firmware tick so that every 10th records estimate, truth, status."""
    rec = Record()
    vehicle, fw = sim.vehicle, sim.firmware
    tick = vehicle.firmware_tick
    count = [0]

    def record(t_us: int) -> None:
        tick(t_us)
        count[0] += 1
        if count[0] % RECORD_EVERY:
            return
        est, truth, st = fw.status.estimate, vehicle.state, fw.status.estimator
        assert st is not None  # the noisy profile flies on the estimator
        assert est is not None
        rec.add(
            t_s=t_us * 1e-6,
            est_pos=est.pos_ned_m,
            est_vel=est.vel_ned_m_s,
            est_eul=est.euler_rad,
            pos=truth.pos_ned_m,
            vel=truth.vel_ned_m_s,
            eul=truth.euler_rad,
            sigma=(st.pos_horiz_accuracy_m, st.pos_vert_accuracy_m),
            pos_innov=st.pos_innov_ne_m,
            vel_innov=st.vel_innov_ned_m_s,
            baro_innov=st.baro_innov_m,
            mag_innov=st.mag_heading_innov_rad,
            ratios=(st.pos_horiz_ratio, st.vel_ratio, st.pos_vert_ratio, st.mag_ratio),
            valid=float(st.ready),
        )

    vehicle.firmware_tick = record  # type: ignore[method-assign]
    return rec


def _ready_sim(seed: int, configuration: str = "air", **params: float) -> tuple[Simulation, Record]:
    sim = Simulation(sensors="noisy", seed=seed, configuration=configuration, params=params or None)
    rec = _recording(sim)
    sim.run_until(lambda s: sim.firmware.status.estimator.ready, timeout_s=5.0)
    return sim, rec


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else math.nan


def _errors(a: dict[str, np.ndarray], t0: float) -> dict[str, float]:
    w = a["t_s"] >= t0
    dp = a["est_pos"][w] - a["pos"][w]
    dv = a["est_vel"][w] - a["vel"][w]
    de = (a["est_eul"][w] - a["eul"][w] + np.pi) % (2 * np.pi) - np.pi
    return {
        "tilt_deg": math.degrees(_rms(np.hypot(de[:, 0], de[:, 1]))),
        "yaw_deg": math.degrees(_rms(de[:, 2])),
        "horiz_m": _rms(np.hypot(dp[:, 0], dp[:, 1])),
        "alt_m": _rms(dp[:, 2]),
        "vel_m_s": _rms(np.linalg.norm(dv, axis=1)),
    }


@dataclass(frozen=True)
class Scenario:
    name: str
    arrays: dict[str, np.ndarray]
    t0: float
    figures: dict[str, float]


def hover(seed: int, hover_s: float, **params: float) -> tuple[dict[str, np.ndarray], float, dict]:
    sim, rec = _ready_sim(seed, **params)
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(8.0)
    t0 = sim.t_s
    sim.run_for(hover_s)
    a = rec.arrays()
    w = a["t_s"] >= t0
    station = _rms(np.hypot(a["pos"][w, 0], a["pos"][w, 1]))
    return a, t0, {"station_m": station}


def combined(seed: int) -> tuple[dict[str, np.ndarray], float, dict]:
    sim, rec = _ready_sim(seed)
    sim.arm()
    sim.takeoff(2.0)
    sim.run_for(8.0)
    t0 = sim.t_s
    sim.command(Reposition(2.0, 1.0, 4.0, yaw_rad=math.radians(20.0), duration_s=8.0))
    sim.run_for(14.0)
    return rec.arrays(), t0, {}


def ground(seed: int) -> tuple[dict[str, np.ndarray], float, dict]:
    sim, rec = _ready_sim(seed, configuration="ground")
    t0 = sim.t_s
    sim.arm()
    worst = 0.0
    for north, east in SQUARE:
        sim.drive_to(north, east)
        sim.run_for(0.02)
        reached = lambda s: sim.firmware.status.drive_reached_target is not None  # noqa: E731
        sim.run_until(reached, timeout_s=20.0)
        n, e, _ = sim.state.pos_ned_m
        worst = max(worst, math.hypot(n - north, e - east))
    return rec.arrays(), t0, {"waypoint_max_m": worst}


def run_all(seed: int, quick: bool) -> list[Scenario]:
    hover_s = 10.0 if quick else 60.0
    out = []
    for name, make in (
        ("hover", lambda: hover(seed, hover_s)),
        ("combined", lambda: combined(seed)),
        ("wind", lambda: hover(seed, hover_s, SIM_WIND_SPD=5.0, SIM_WIND_TURB=1.0)),
        ("ground", lambda: ground(seed)),
    ):
        a, t0, extra = make()
        out.append(Scenario(name, a, t0, {**_errors(a, t0), **extra}))
    return out


def plot(s: Scenario, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # from the end of the alignment on (before it the estimator has no solution to compare)
    keep = s.arrays["valid"] > 0.0
    a = {k: v[keep] for k, v in s.arrays.items()}
    t = a["t_s"]
    paths = []
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    dp = a["est_pos"] - a["pos"]
    for i, (ax, label) in enumerate(zip(axes, ("north", "east", "down"), strict=True)):
        sigma = a["sigma"][:, 0 if i < 2 else 1]
        band = 3.0 * sigma
        ax.fill_between(t, -band, band, color="0.85", label="estimator 3-sigma")
        ax.plot(t, dp[:, i], lw=0.8, label="estimate - truth")
        lim = 1.5 * max(float(np.abs(dp[:, i]).max()), float(np.median(band)))
        ax.set_ylim(-lim, lim)
        ax.set_ylabel(f"{label} error [m]")
        ax.axvline(s.t0, color="k", ls=":", lw=0.8)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("vehicle time [s]")
    fig.suptitle(f"{s.name}: position error with the estimator's 3-sigma band")
    paths.append(_save(fig, out / f"{s.name}_position.png", plt))

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    de = np.degrees((a["est_eul"] - a["eul"] + np.pi) % (2 * np.pi) - np.pi)
    for i, label in enumerate(("roll", "pitch", "yaw")):
        axes[0].plot(t, de[:, i], lw=0.8, label=label)
    axes[0].set_ylabel("attitude error [deg]")
    axes[0].legend(loc="upper right", fontsize=8)
    dv = a["est_vel"] - a["vel"]
    for i, label in enumerate(("north", "east", "down")):
        axes[1].plot(t, dv[:, i], lw=0.8, label=label)
    axes[1].set_ylabel("velocity error [m/s]")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("vehicle time [s]")
    fig.suptitle(f"{s.name}: attitude and velocity errors (estimate - truth)")
    paths.append(_save(fig, out / f"{s.name}_attitude_velocity.png", plt))

    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    axes[0].plot(t, a["pos_innov"][:, 0], lw=0.8, label="GPS north")
    axes[0].plot(t, a["pos_innov"][:, 1], lw=0.8, label="GPS east")
    axes[0].plot(t, a["baro_innov"], lw=0.8, label="barometer height")
    axes[0].set_ylabel("innovation [m]")
    axes[0].legend(loc="upper right", fontsize=8)
    for i, label in enumerate(("north", "east", "down")):
        axes[1].plot(t, a["vel_innov"][:, i], lw=0.8, label=f"GPS velocity {label}")
    axes[1].plot(t, a["mag_innov"], lw=0.8, label="heading [rad]")
    axes[1].set_ylabel("innovation [m/s, rad]")
    axes[1].legend(loc="upper right", fontsize=8)
    for i, label in enumerate(("position", "velocity", "height", "heading")):
        axes[2].semilogy(t, np.maximum(a["ratios"][:, i], 1e-6), lw=0.8, label=label)
    axes[2].axhline(1.0, color="r", lw=0.8, ls="--")
    axes[2].set_ylabel("test ratio (> 1 rejected)")
    axes[2].legend(loc="lower right", fontsize=8)
    axes[-1].set_xlabel("vehicle time [s]")
    fig.suptitle(f"{s.name}: innovations and test ratios")
    paths.append(_save(fig, out / f"{s.name}_innovations.png", plt))
    return paths


def _save(fig, path: Path, plt) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def table(scenarios: list[Scenario]) -> tuple[str, dict[str, float]]:
    """The aligned RMS table (with each target) and the flat figures for JSON."""
    flat: dict[str, float] = {}
    lines = [f"{'scenario':<10}" + "".join(f"{k:>12}" for k in TARGETS) + "   extra"]
    for s in scenarios:
        scale = 2.0 if s.name == "wind" else 1.0
        cells = []
        for k, bound in TARGETS.items():
            v = s.figures[k]
            cells.append(f"{v:>9.3f}{'  ' if v <= scale * bound else ' !'} ")
            flat[f"{s.name}_{k}"] = v
        extra = {k: v for k, v in s.figures.items() if k not in TARGETS}
        flat.update({f"{s.name}_{k}": v for k, v in extra.items()})
        lines.append(
            f"{s.name:<10}"
            + "".join(cells)
            + "  "
            + ", ".join(f"{k} {v:.3f}" for k, v in extra.items())
        )
    lines.append(
        f"{'target':<10}" + "".join(f"{v:>12.3f}" for v in TARGETS.values())
        + "   wind: 2x, station_m <= 0.5; ground: waypoint_max_m <= 0.3; ! = over"
    )  # fmt: skip
    return "\n".join(lines), flat


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="PNG directory")
    parser.add_argument("--seed", type=int, default=0, help="noise and turbulence seed")
    parser.add_argument("--quick", action="store_true", help="10 s hovers instead of 60 s")
    args = parser.parse_args(argv)
    scenarios = run_all(args.seed, args.quick)
    try:
        paths = [p for s in scenarios for p in plot(s, args.out)]
    except OSError as exc:
        print(f"estimator_report: {exc}", file=sys.stderr)
        return 1
    print("\n".join(str(p) for p in paths))
    text, flat = table(scenarios)
    print(f"RMS of estimate - truth (seed {args.seed}):")
    print(text)
    print(json.dumps(flat, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
