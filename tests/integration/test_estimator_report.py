"""tools/estimator_report.py (docs/estimator.md 5): its error measures against closed forms, its
table's over-target marks, and one short noisy hover through the same recording and plotting
code the full report runs."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def report():
    spec = importlib.util.spec_from_file_location(
        "estimator_report", ROOT / "tools" / "estimator_report.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _synthetic(n: int = 400) -> dict[str, np.ndarray]:
    """Estimate = truth + known errors: a constant 0.3 m north / 0.4 m east offset (horizontal
    RMS 0.5 m), a +-0.2 m square wave in down (RMS 0.2 m), a 0.1 m/s sine in vx of amplitude
    0.1*sqrt(2) (RMS 0.1 m/s), and a yaw error of 2 deg across the +-180 deg seam."""
    t = np.arange(n) * 0.02
    truth = np.zeros((n, 3))
    est = truth + np.array([0.3, 0.4, 0.0])
    est[:, 2] = np.where(np.arange(n) % 2, 0.2, -0.2)
    vel = np.zeros((n, 3))
    est_vel = vel.copy()
    est_vel[:, 0] = 0.1 * math.sqrt(2.0) * np.sin(2 * math.pi * t / (n * 0.02) * 4)
    eul = np.zeros((n, 3))
    eul[:, 2] = math.radians(179.0)
    est_eul = np.zeros((n, 3))
    est_eul[:, 2] = math.radians(-179.0)
    est_eul[:, 0] = math.radians(0.3)
    est_eul[:, 1] = math.radians(0.4)
    return {
        "t_s": t,
        "pos": truth,
        "est_pos": est,
        "vel": vel,
        "est_vel": est_vel,
        "eul": eul,
        "est_eul": est_eul,
    }


def test_errors_are_the_rms_of_estimate_minus_truth(report) -> None:
    figures = report._errors(_synthetic(), t0=0.0)
    assert figures["horiz_m"] == pytest.approx(0.5, rel=1e-12)
    assert figures["alt_m"] == pytest.approx(0.2, rel=1e-12)
    assert figures["vel_m_s"] == pytest.approx(0.1, rel=1e-3)  # whole periods: A / sqrt(2)
    assert figures["yaw_deg"] == pytest.approx(2.0, rel=1e-9)  # wrapped, not 358 deg
    assert figures["tilt_deg"] == pytest.approx(0.5, rel=1e-9)  # hypot(0.3, 0.4) deg


def test_errors_use_only_the_window_after_t0(report) -> None:
    a = _synthetic()
    a["est_pos"][:200, 0] += 100.0  # a huge error before the window
    figures = report._errors(a, t0=a["t_s"][200])
    assert figures["horiz_m"] == pytest.approx(0.5, rel=1e-12)


def test_table_marks_exactly_the_figures_over_their_target(report) -> None:
    targets = report.TARGETS
    under = {k: 0.9 * v for k, v in targets.items()}
    over_alt = {**under, "alt_m": 1.1 * targets["alt_m"]}
    wind = {k: 1.9 * v for k, v in targets.items()}  # wind's bound is twice the target
    scenarios = [
        report.Scenario("hover", {}, 0.0, under),
        report.Scenario("combined", {}, 0.0, over_alt),
        report.Scenario("wind", {}, 0.0, {**wind, "station_m": 0.4}),
    ]
    text, flat = report.table(scenarios)
    rows = {line.split()[0]: line for line in text.splitlines()}
    assert "!" not in rows["hover"]
    assert rows["combined"].count("!") == 1
    assert "!" not in rows["wind"]
    assert flat["combined_alt_m"] == over_alt["alt_m"]
    assert flat["wind_station_m"] == 0.4


def test_a_short_noisy_hover_is_within_the_targets_and_plots(report, tmp_path: Path) -> None:
    arrays, t0, extra = report.hover(seed=1, hover_s=2.0)
    figures = {**report._errors(arrays, t0), **extra}
    for name, bound in report.TARGETS.items():
        assert figures[name] <= bound, (name, figures[name])
    assert figures["station_m"] <= 0.5
    assert np.all(np.diff(arrays["t_s"]) > 0)
    # 50 Hz samples: RECORD_EVERY firmware ticks of 2 ms each
    assert np.median(np.diff(arrays["t_s"])) == pytest.approx(report.RECORD_EVERY * 0.002)
    paths = report.plot(report.Scenario("hover", arrays, t0, figures), tmp_path)
    assert paths
    for path in paths:
        assert path.parent == tmp_path
        assert path.read_bytes()[:8] == PNG_SIGNATURE
