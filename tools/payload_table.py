"""Print the table of docs/payload_estimation.md 8: estimate error and station offset per payload
and preset, for a payload the firmware is never told about.

Role: fly, through ``hgar_fc.Simulation``, a takeoff to MIS_TAKEOFF_ALT and a hover of
``HOVER_S`` with the true payload 0, 50, ..., 250 g and the belief 0 kg, for the PAPER and
DEFAULT gains, once with PLD_EST_MODE 2 (estimate and use) and once with the estimator off (the
paper's controller), and print per run: the estimate error after 10 s of hover and at the end,
the time after lift-off at which the estimate entered and stayed within 10 g (0: the prior was
already within 10 g), the largest
rotor-speed step of one firmware tick during the first blend (control included: meaningful on
exact sensors, where nothing else moves the rotors), the largest rotor-speed change a single
belief step causes through the mixer alone, and the final station offsets
(distance from the hold point) of both runs. A Markdown table, then one JSON object on the last
line (like tools/bench.py).

Usage:
    .venv/bin/python tools/payload_table.py [--sensors ideal|noisy] [--hover S]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass

import numpy as np

from hgar_fc import Simulation
from hgar_fc.airframe import GRAVITY_M_S2, HGAR, mass_properties
from hgar_fc.firmware.mixer import Mixer

PAYLOADS_KG = (0.0, 0.05, 0.10, 0.15, 0.20, 0.25)
GAINS = ("paper", "default")
HOVER_S = 20.0
CONVERGED_KG = 0.010
LOG_HZ = 500.0
"""Every firmware tick (500 Hz) is logged, so rotor steps are per tick."""


@dataclass(frozen=True)
class Row:
    gains: str
    payload_kg: float
    error_10s_g: float
    error_end_g: float
    converged_after_liftoff_s: float
    blend_step_max_rad_s: float
    mixer_step_max_rad_s: float
    offset_estimating_m: float
    offset_off_m: float


def _fly(payload_kg: float, gains: str, mode: int, sensors: str, hover_s: float) -> Simulation:
    sim = Simulation(
        payload_kg=payload_kg,
        believed_payload_kg=0.0,
        gains=gains,
        sensors=sensors,
        params={"PLD_EST_MODE": mode},
        log_rate_hz=LOG_HZ,
    )
    sim.run_until(lambda s: sim.firmware.status.estimator_ready, 10.0)
    sim.arm()
    sim.takeoff()
    sim.run_until(lambda s: s.mode == "Hold", 30.0)
    sim.run_for(hover_s)
    return sim


def _offset(sim: Simulation) -> float:
    alt = sim.params["MIS_TAKEOFF_ALT"]
    x, y, z = sim.state.pos_ned_m
    return float(np.linalg.norm((x, y, z + alt)))


def _mixer_step(true_kg: float, before_kg: np.ndarray, after_kg: np.ndarray) -> float:
    """Largest rotor-speed change [rad/s] one belief step causes by itself: the mixer's output
    for the true hover wrench (m g, 0, 0, 0) before and after the step (docs/model.md 5.6)."""
    thrust = mass_properties(true_kg).mass_kg * GRAVITY_M_S2
    largest = 0.0
    for a, b in {(float(x), float(y)) for x, y in zip(before_kg, after_kg, strict=True)}:
        wa = Mixer(mass_properties(a), HGAR.rotor).mix(thrust, 0.0, 0.0, 0.0, 0.0, 1e9)
        wb = Mixer(mass_properties(b), HGAR.rotor).mix(thrust, 0.0, 0.0, 0.0, 0.0, 1e9)
        largest = max(largest, max(abs(x - y) for x, y in zip(wa, wb, strict=True)))
    return largest


def row(payload_kg: float, gains: str, sensors: str, hover_s: float) -> Row:
    """Both runs of one payload and preset."""
    sim = _fly(payload_kg, gains, 2, sensors, hover_s)
    log = sim.log
    t_end = log.t_s[-1]
    t_hover = t_end - hover_s
    err = np.abs(log.payload_estimate_kg - payload_kg)
    at_10 = np.searchsorted(log.t_s, t_hover + 10.0)
    airborne = np.flatnonzero(log.landed == 0.0)
    t_lift = log.t_s[airborne[0]]
    ok = err <= CONVERGED_KG  # NaN (before the first window) is not
    bad = np.flatnonzero(~ok)
    if not ok[-1]:
        t_conv = np.nan
    else:
        t_conv = (log.t_s[bad[-1] + 1] if bad.size else log.t_s[0]) - t_lift
    moving = np.flatnonzero(np.diff(log.believed_payload_kg) != 0.0)
    if moving.size:
        first = moving[0]  # the first blend: until the belief rests for 0.1 s
        gaps = np.flatnonzero(np.diff(moving) > LOG_HZ * 0.1)
        last = moving[gaps[0]] if gaps.size else moving[-1]
        blend = slice(first, last + 2)
        step = float(np.abs(np.diff(log.rotor_omega_rad_s[blend], axis=0)).max())
    else:
        step = 0.0
    mixer_step = _mixer_step(
        payload_kg, log.believed_payload_kg[moving], log.believed_payload_kg[moving + 1]
    )
    off = _fly(payload_kg, gains, 0, sensors, hover_s)
    return Row(
        gains=gains,
        payload_kg=payload_kg,
        error_10s_g=float(1000.0 * (log.payload_estimate_kg[at_10] - payload_kg)),
        error_end_g=float(1000.0 * (log.payload_estimate_kg[-1] - payload_kg)),
        converged_after_liftoff_s=float(t_conv),
        blend_step_max_rad_s=step,
        mixer_step_max_rad_s=mixer_step,
        offset_estimating_m=_offset(sim),
        offset_off_m=_offset(off),
    )


def markdown(rows: list[Row], hover_s: float) -> str:
    head = (
        "| gains | payload [g] | estimate error at 10 s of hover [g] | at "
        f"{hover_s:g} s [g] | within 10 g after lift-off [s] | largest tick step in the first "
        "blend [rad/s] | largest step one belief step adds [rad/s] | "
        f"offset at {hover_s:g} s, estimating [m] | offset, estimator off [m] |\n"
        "|---|---|---|---|---|---|---|---|---|"
    )
    lines = [
        f"| {r.gains.upper()} | {1000 * r.payload_kg:.0f} | {r.error_10s_g:+.3f} | "
        f"{r.error_end_g:+.3f} | {max(r.converged_after_liftoff_s, 0.0):.2f} | "
        f"{r.blend_step_max_rad_s:.3f} | {r.mixer_step_max_rad_s:.4f} | "
        f"{r.offset_estimating_m:.3f} | {r.offset_off_m:.3f} |"
        for r in rows
    ]
    return "\n".join([head, *lines])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sensors", choices=("ideal", "noisy"), default="ideal")
    parser.add_argument("--hover", type=float, default=HOVER_S, help="hover time [s]")
    args = parser.parse_args(argv)
    rows = [row(p, g, args.sensors, args.hover) for g in GAINS for p in PAYLOADS_KG]
    print(f"sensors {args.sensors}, takeoff to MIS_TAKEOFF_ALT, hover {args.hover:g} s")
    print(markdown(rows, args.hover))
    print(json.dumps([asdict(r) for r in rows]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
