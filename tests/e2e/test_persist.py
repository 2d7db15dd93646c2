"""Nothing lost on a kill (issue 10 item 5): unusable paths refused at start with one line and
exit code 2; parameter changes and uploaded plans on disk soon after they happen, so a SIGKILL
loses none and the next start restores them; the tlog readable up to the last whole frame."""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path

import pytest

from ground_station.client import land_item, mavlink, takeoff_item
from hgar_fc.dialect import use_hgar_dialect
from tests.e2e.conftest import hgar_fc_command

pytestmark = pytest.mark.e2e


def test_an_unusable_path_is_refused_at_start_with_one_line_and_exit_code_2(tmp_path) -> None:
    """One real process for the exit code; the cases are in tests/unit/test_persist.py."""
    path = tmp_path / "no" / "v.params"
    result = subprocess.run(
        [*hgar_fc_command(), "--instance", "254", "--duration", "1", "--params-save", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 2, result
    assert result.stderr.strip().splitlines() == [
        f"hgar-fc: error: --params-save {path}: directory {path.parent} does not exist"
    ]
    assert "running" not in result.stdout


def _tlog_records(data: bytes) -> tuple[int, int]:
    """(whole records, bytes of a trailing partial record) of a tlog written by TlogWriter."""
    i = whole = 0
    while i + 8 + 2 <= len(data):
        magic, plen = data[i + 8], data[i + 9]
        if magic == 0xFD:
            size = 12 + plen + (13 if i + 10 < len(data) and data[i + 10] & 1 else 0)
        else:
            assert magic == 0xFE, f"record {whole} at byte {i} is not a frame"
            size = 8 + plen
        if i + 8 + size > len(data):
            break
        i += 8 + size
        whole += 1
    return whole, len(data) - i


def test_sigkill_loses_no_parameter_or_plan_and_the_tlog_stays_readable(
    launch, tmp_path: Path
) -> None:
    params = tmp_path / "v.params"
    tlog = tmp_path / "v.tlog"
    v = launch("--lockstep", "--params", str(params), "--tlog", str(tlog))
    gcs = v.client()
    assert gcs.set_param("MIS_TAKEOFF_ALT", 7.5) == 7.5
    assert gcs.upload_mission([takeoff_item(4.0), land_item()]) == mavlink.MAV_MISSION_ACCEPTED
    t0 = gcs.vehicle_time_s
    gcs.wait_for(lambda c: c.vehicle_time_s > t0 + 0.5, 60.0, "0.5 s of vehicle time")
    assert v.stop(signal.SIGKILL) == -signal.SIGKILL

    assert "MIS_TAKEOFF_ALT  7.5" in params.read_text()
    assert (tmp_path / "v.plans.json").exists()
    whole, partial = _tlog_records(tlog.read_bytes())
    assert whole > 10 and partial < 8 + 280
    log = use_hgar_dialect().mavlink_connection(str(tlog), dialect="hgar")
    read = 0
    while log.recv_msg() is not None:
        read += 1
    assert read >= whole - 1  # pymavlink reads every whole frame, ignoring a partial tail

    again = launch("--lockstep", "--params", str(params))
    gcs2 = again.client()
    assert gcs2.get_param("MIS_TAKEOFF_ALT") == 7.5
    current = gcs2.wait_message("MISSION_CURRENT")
    assert current.total == 2
