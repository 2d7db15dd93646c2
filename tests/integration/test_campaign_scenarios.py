"""The built-in campaign scenarios, flown in-process through the engine's own run function.

Short versions of each scenario (a few simulated seconds), each checked against what the vehicle
is known to do (docs/model.md 8) or against a figure computed here from the Simulation's state.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hgar_fc.campaign import spec_from_dict
from hgar_fc.campaign.worker import execute


def _row(doc: dict, base_dir: Path | None = None) -> dict:
    spec = spec_from_dict(doc, base_dir=base_dir)
    assert len(spec.runs) == 1
    row = execute(spec.runs[0])
    assert row["status"] == "ok", row["error"]
    return row


def test_altitude_step_tracks_the_quintic() -> None:
    row = _row(
        {
            "scenario": {"kind": "altitude_step", "step_m": 0.5, "duration_s": 1.5},
            "vehicle": {"gains": "paper"},
        }
    )
    # docs/model.md 8: 5.5e-5 m for 2 m in 5 s; a shorter, smaller step stays well inside 1e-3
    assert row["alt_track_err_max_m"] < 1e-3
    assert abs(row["alt_err_m"]) < 1e-3 and row["horiz_err_max_m"] < 1e-6


def test_combined_reaches_its_target_with_small_tracking_errors() -> None:
    row = _row(
        {
            "scenario": {
                "kind": "combined",
                "north_m": 0.5,
                "east_m": 0.25,
                "climb_m": 0.5,
                "yaw_deg": 5.0,
                "duration_s": 2.0,
                "yaw_duration_s": 2.5,
                "hover_s": 0.2,
                "settle_s": 1.0,
            }
        }
    )
    assert row["pos_err_m"] < 0.02
    assert abs(row["yaw_err_deg"]) < 0.3 * 5.0  # turned most of the way (DEFAULT yaw still settles)
    # 0.5 m in 2 s: four times the acceleration of docs/model.md 8 (1.3 deg there)
    assert row["track_err_north_max_m"] < 0.05 and row["tilt_max_deg"] < 8.0


def test_transform_reports_success_and_the_arm_model_error_failure() -> None:
    unfold = _row({"scenario": {"kind": "transform", "target": "air"}})
    assert unfold["success"] is True and unfold["end_configuration"] == "air"
    assert unfold["arm_final_deg"] == pytest.approx(0.0, abs=0.5)
    assert 1.0 < unfold["transform_time_s"] < 15.0
    stuck = _row(
        {
            "scenario": {"kind": "transform", "target": "ground"},
            "vehicle": {"gains": "paper", "SIM_ARM_J_SCL": 1.2, "SIM_ARM_MG_SCL": 1.2},
        }
    )
    # docs/model.md 8: with +20 % J and M_g the PAPER gains leave the arm stuck near 70 deg
    assert stuck["success"] is False and stuck["transform_time_s"] is None
    assert stuck["arm_peak_deg"] == pytest.approx(70.0, abs=2.0)


def test_ground_square_reaches_its_waypoint() -> None:
    row = _row({"scenario": {"kind": "ground_square", "waypoints": [[0.6, 0.0]]}})
    assert row["reached_all"] is True and row["legs_reached"] == 1
    assert row["final_err_m"] < 0.1 and 0.0 < row["speed_max_m_s"] <= 0.81


def test_mission_plan_is_flown_to_completion(tmp_path: Path) -> None:
    home = [47.397742, 8.545594, 488.0]
    item = {"type": "SimpleItem", "frame": 3, "autoContinue": True}
    plan = {
        "fileType": "Plan",
        "version": 1,
        "mission": {
            "version": 2,
            "plannedHomePosition": home,
            "items": [
                {**item, "command": 22, "params": [0, 0, 0, None, home[0], home[1], 1.5]},
                {**item, "command": 21, "params": [0, 0, 0, None, home[0], home[1], 0.0]},
            ],
        },
    }
    (tmp_path / "hop.plan").write_text(json.dumps(plan))
    row = _row({"scenario": {"kind": "mission", "plan": "hop.plan"}}, base_dir=tmp_path)
    assert row["completed"] is True and row["items_reached"] == 2
    assert row["final_alt_m"] == pytest.approx(0.0, abs=0.05)
    assert row["hard_landing"] is False and row["mission_time_s"] > 1.0
