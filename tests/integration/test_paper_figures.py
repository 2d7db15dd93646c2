"""tools/paper_figures.py: the paper's figures 6-14 from the closed loop, and their error table.

The CLI run (--quick) must write nine readable PNGs and print, on its last line, errors that
reproduce docs/model.md 8 (5 s altitude quintic within 1e-4 m, rotor speed ranges, arm within 0.1
deg)
and the attitude-mode (b) tracking of Fig. 10-12. The attitude run's references must be the
closed-form quintics of docs/model.md 5.1, and its yaw step must respect docs/model.md 3.5. The
paper-frame
sign table (docs/model.md 1.4) and the arm reference rate are checked on synthetic runs.
"""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image

from hgar_fc.vehicle import FIRMWARE_RATE_HZ
from tools import paper_figures as pf

ROOT = Path(__file__).resolve().parents[2]
EXPECTED_PNGS = {
    "fig06_altitude.png",
    "fig07_y.png",
    "fig08_x.png",
    "fig09_rotor_speeds.png",
    "fig10_yaw.png",
    "fig11_pitch.png",
    "fig12_roll.png",
    "fig13_arm_angle.png",
    "fig14_arm_rate.png",
}


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> tuple[Path, list[str], dict[str, float]]:
    out = tmp_path_factory.mktemp("figures")
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "paper_figures.py"), "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    lines = proc.stdout.strip().splitlines()
    return out, lines, json.loads(lines[-1])


@pytest.mark.slow
def test_quick_run_writes_nine_readable_images(quick_run) -> None:
    out, _, _ = quick_run
    assert {p.name for p in out.glob("*.png")} == EXPECTED_PNGS
    for name in EXPECTED_PNGS:
        pixels = image.imread(out / name)
        assert pixels.ndim == 3 and pixels.shape[0] > 200 and pixels.shape[1] > 300
        assert pixels.std() > 0.05, f"{name} is blank"


@pytest.mark.slow
def test_altitude_quintic_error_is_the_model_md_figure(quick_run) -> None:
    _, lines, figures = quick_run
    for tag in ("0g", "250g"):
        err = figures[f"fig06_altitude_err_max_m_{tag}"]
        # docs/model.md 8: 5.5e-5 / 5.4e-5 m from the control zero-order hold. Not zero: a zero
        # would
        # mean the reference was compared with itself.
        assert 1e-6 < err <= 1e-4
    assert any(line.startswith("fig06_altitude_err_max_m_0g ") for line in lines[:-1])


@pytest.mark.slow
def test_rotor_speeds_and_arm_errors_reproduce_model_md(quick_run) -> None:
    _, _, f = quick_run
    assert f["fig09_omega2_min_rad_s_0g"] == pytest.approx(95.98, abs=0.05)
    assert f["fig09_omega2_max_rad_s_0g"] == pytest.approx(100.81, abs=0.05)
    assert f["fig09_omega4_min_rad_s_0g"] == pytest.approx(82.28, abs=0.05)
    assert f["fig09_omega4_max_rad_s_0g"] == pytest.approx(86.43, abs=0.05)
    assert f["fig09_omega2_max_rad_s_250g"] == pytest.approx(105.8, abs=0.1)
    for tag in ("0g", "250g"):
        assert f[f"fig13_arm_angle_fold_err_max_deg_{tag}"] <= 0.1  # docs/model.md 8: 0.06 deg
        # the combined run, within twice the tabulated errors (north 1.4 cm, east 0.7 cm,
        # altitude 2e-5 m, yaw 0.005 deg)
        assert f[f"fig08_x_err_max_m_{tag}"] <= 2 * 0.014
        assert f[f"fig07_y_err_max_m_{tag}"] <= 2 * 0.007
        assert f[f"combined_altitude_err_max_m_{tag}"] <= 2 * 2e-5
        assert f[f"combined_yaw_err_max_deg_{tag}"] <= 2 * 0.005


@pytest.mark.slow
def test_attitude_mode_figures_track_the_quintics_to_the_control_hold(quick_run) -> None:
    _, _, f = quick_run
    for tag in ("0g", "250g"):
        # reference mode (b): the feedback linearisation makes eta'' = U, so only the 500 Hz
        # control hold is left (the acceptance bound of tests/integration/test_attitude_mode.py)
        for key in (f"fig11_pitch_err_max_deg_{tag}", f"fig12_roll_err_max_deg_{tag}"):
            assert 0.0 < f[key] <= math.degrees(1e-4), key
        # yaw flies the same 20 deg / 10 s quintic as the docs/model.md 8 combined run, whose hold
        # error (0.005 deg) the barely damped PAPER yaw loop (Kd = 0.003) keeps, not decays
        assert 0.0 < f[f"fig10_yaw_err_max_deg_{tag}"] <= 2 * 0.005
        assert 0.0 < f[f"attitude_altitude_err_max_m_{tag}"] <= 1e-4


@pytest.mark.slow
def test_attitude_run_references_are_the_commanded_quintics() -> None:
    man = dataclasses.replace(pf.ATTITUDE, hover_s=0.2, run_s=pf.ATTITUDE.duration_s + 0.5)
    run = pf.fly_attitude(0.0, "paper", man, 100.0)
    tau = np.clip(run.t_s / man.duration_s, 0.0, 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5  # docs/model.md 5.1, from rest to rest
    steps = (man.roll_rad, man.pitch_rad, man.yaw_rad, man.climb_m)
    desired = np.column_stack((run.ref_euler_rad, -run.ref_pos_ned_m[:, 2]))
    # the firmware starts the quintics at its next tick: the offset costs peak rate x one period
    slack = 1.875 * np.abs(steps) / man.duration_s / FIRMWARE_RATE_HZ
    assert (np.abs(desired - np.outer(s, steps)).max(axis=0) <= slack * 1.01).all()
    # the figures show them in the paper's frame: steps of +3, +4 and +20 deg
    by_number = {spec.number: spec for spec in pf.FLIGHT_FIGURES}
    finals = {n: by_number[n].series(run)[0][-1] for n in (12, 11, 10)}
    assert finals == pytest.approx({12: 3.0, 11: 4.0, 10: 20.0}, abs=1e-9)
    assert all(by_number[n].run == "attitude" for n in finals)
    # held at a few degrees of tilt with the position loop off, the vehicle flies off
    # north-east (pitch nose down, roll right): the run is not position-held
    assert run.pos_ned_m[-1, 0] > 1.0 and run.pos_ned_m[-1, 1] > 1.0


def test_attitude_yaw_step_respects_the_yaw_authority_of_model_md_3_5() -> None:
    yaw_acc_max = 0.025  # docs/model.md 3.5: half the yaw authority
    man = pf.ATTITUDE
    assert 10.0 / math.sqrt(3.0) * abs(man.yaw_rad) / man.duration_s**2 <= yaw_acc_max
    assert man.yaw_refusal(yaw_acc_max) is None
    # docs/model.md 3.5: a 90 deg yaw needs 19 s
    quarter = dataclasses.replace(man, yaw_rad=math.radians(90.0), duration_s=18.9)
    assert "docs/model.md 3.5" in (quarter.yaw_refusal(yaw_acc_max) or "")
    assert dataclasses.replace(quarter, duration_s=19.1).yaw_refusal(yaw_acc_max) is None
    with pytest.raises(RuntimeError, match="HGAR_YAW_ACC_MAX"):
        pf.fly_attitude(0.0, "paper", quarter, 100.0)


def _synthetic_run(pos_ned_m: tuple, ref_pos_ned_m: tuple, euler: tuple, ref_euler: tuple):
    return pf.FlightRun(
        payload_kg=0.0,
        t_s=np.array([0.0]),
        pos_ned_m=np.array([pos_ned_m]),
        ref_pos_ned_m=np.array([ref_pos_ned_m]),
        euler_rad=np.array([euler]),
        ref_euler_rad=np.array([ref_euler]),
        rotor_omega_rad_s=np.zeros((1, 4)),
    )


def test_flight_figures_use_the_paper_frame_of_model_md_1_4() -> None:
    # NED truth: 1 m north, 2 m east, 3 m up; roll 0.1, pitch 0.2, yaw 0.3 rad (references 0)
    run = _synthetic_run((1.0, 2.0, -3.0), (0.0,) * 3, (0.1, 0.2, 0.3), (0.0,) * 3)
    expected_actual = {
        6: 3.0,  # h = -z
        7: -2.0,  # paper Y points west
        8: 1.0,  # X = north
        10: -math.degrees(0.3),  # psi_paper = -psi
        11: -math.degrees(0.2),  # theta_paper = -theta
        12: math.degrees(0.1),  # phi unchanged
    }
    by_number = {spec.number: spec for spec in pf.FLIGHT_FIGURES}
    assert set(by_number) == set(expected_actual)
    for number, value in expected_actual.items():
        desired, actual = by_number[number].series(run)
        assert actual[0] == pytest.approx(value), f"Fig. {number}"
        assert desired[0] == 0.0
    # the reference goes through the same map as the truth
    ref_run = _synthetic_run((0.0,) * 3, (1.0, 2.0, -3.0), (0.0,) * 3, (0.1, 0.2, 0.3))
    for number, value in expected_actual.items():
        desired, _ = by_number[number].series(ref_run)
        assert desired[0] == pytest.approx(value), f"Fig. {number} reference"


def test_arm_reference_rate_is_the_quintic_rate_and_undefined_while_not_tracked() -> None:
    dt, t0, duration, delta = 0.002, 0.5, 2.0, math.radians(85.0)
    t = np.arange(0.0, 3.0, dt)
    tau = np.clip((t - t0) / duration, 0.0, 1.0)
    ref = delta * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    rate = delta * 30 * tau**2 * (1 - tau) ** 2 / duration
    moving = (t >= 0.3) & (t <= 2.7)
    quad = np.stack([ref] * 4, axis=1)
    log = {
        "t_s": t + 7.0,
        "arm_angle_rad": quad,
        "arm_rate_rad_s": np.stack([rate] * 4, axis=1),
        "arm_ref_rad": quad,
        "arm_moving": np.stack([moving.astype(float)] * 4, axis=1),
    }
    run = pf._arm_run("fold", 0.0, log)
    assert run.t_s[0] == 0.0
    assert np.isnan(run.ref_rad[~moving]).all() and np.isnan(run.ref_rate_rad_s[~moving]).all()
    inner = moving & (t > 0.31) & (t < 2.69)
    assert np.abs(run.ref_rate_rad_s[inner, 0] - rate[inner]).max() < 1e-4
    angle_err, rate_err = (pf.max_abs_error(*spec.series(run)) for spec in pf.ARM_FIGURES)
    assert angle_err == 0.0 and rate_err < math.degrees(1e-4)


def test_max_abs_error_ignores_undefined_samples() -> None:
    assert pf.max_abs_error(np.array([1.0, np.nan, 3.0]), np.array([1.5, 100.0, 1.0])) == 2.0
    assert math.isnan(pf.max_abs_error(np.array([np.nan]), np.array([1.0])))


def test_manoeuvre_description_names_every_leg() -> None:
    assert pf.ALTITUDE.describe() == "hover 2 s, then altitude +2 m in 5 s"
    assert pf.COMBINED.describe() == (
        "hover 1 s, then north +2 m, east +1 m, altitude +2 m in 8 s, yaw +20 deg in 10 s"
    )
    # the attitude run is commanded in NED and described in the paper's frame, as plotted
    assert pf.ATTITUDE.describe() == (
        "hover 1 s, then reference mode (b): altitude +2 m, paper phi +3, theta +4, psi +20 deg,"
        " all in 10 s"
    )


def test_unknown_gain_preset_is_refused(capsys) -> None:
    with pytest.raises(SystemExit):
        pf.main(["--gains", "nope"])
    assert "invalid choice" in capsys.readouterr().err


def test_unwritable_output_directory_is_a_readable_refusal(tmp_path, capsys) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert pf.main(["--quick", "--out", str(blocker / "figures")]) == 1
    assert "paper_figures:" in capsys.readouterr().err


@pytest.mark.slow
def test_payload_comparison_plots_the_three_controllers_and_only_the_pd_one_keeps_the_offset(
    tmp_path,
) -> None:
    """docs/payload_estimation.md 8: unsensed 250 g, PAPER gains. The PD controller settles at
    docs/model.md 8's offset (1.63 m N, 0.61 m E, 0.067 m low: 1.74 m); the robust and the
    estimating controllers return to the station, the estimating one first."""
    report = pf.payload_comparison(tmp_path, gains="paper", run_s=25.0)
    (path,) = report.paths
    assert path.name == pf.PAYLOAD_SLUG
    pixels = image.imread(path)
    assert pixels.shape[0] > 400 and pixels.shape[1] > 600
    assert pixels[..., :3].std() > 0.05  # not blank
    f = report.figures
    assert f["payload_paper_final_station_error_m"] == pytest.approx(
        math.sqrt(1.63**2 + 0.61**2 + 0.067**2), rel=0.10
    )
    assert f["payload_estimating_final_station_error_m"] < 0.01
    assert f["payload_robust_final_station_error_m"] < 0.2
    assert abs(f["payload_estimating_final_estimate_error_kg"]) < 0.005
    assert f["payload_estimating_max_station_error_m"] < f["payload_paper_max_station_error_m"]
