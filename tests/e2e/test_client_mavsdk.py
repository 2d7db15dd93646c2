"""Client matrix, MAVSDK native (``mavsdk`` 4.1.0, libcmavsdk; no mavsdk_server): parameters
(including a refused set answered at once), message rates with a non-integer interval, a
mission uploaded, downloaded and flown until ``is_mission_finished``, and the file services of
docs/mavlink.md 3.9-3.11 through MAVSDK's own plugins: ``ftp`` (list, download with and without
burst, ``are_files_identical`` on the server's CRC32, a refused remove), ``log_files`` (entries and
a download of an earlier tlog) and ``component_metadata`` (the parameter JSON). Connect, health,
telemetry, arm/takeoff/land are in test_clients.py. MAVSDK keeps wall-clock timeouts and
heartbeats, so the vehicle runs paced (x4) here; every wait below is bounded and nothing asserts
on speed."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest

from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.vehicle import build_registry
from tests.e2e.test_clients import _free_udp_port
from tests.unit.test_mavlink_ftp import _decode_pck

pytestmark = pytest.mark.e2e

WALL_TIMEOUT_S = 60.0
HOME = (47.397742, 8.545594)
DEG_PER_M_LAT = 1.0 / 111_132.0


def _until(check, what: str, timeout_s: float = WALL_TIMEOUT_S) -> None:
    end = time.monotonic() + timeout_s
    while not check():
        assert time.monotonic() < end, f"MAVSDK: {what} not seen"
        time.sleep(0.05)


EARLIER_LOG = bytes(range(256)) * 20 + b"earlier run"
"""An older tlog in the vehicle's log directory (5131 bytes: not a multiple of 90 or 239)."""


@pytest.fixture
def system(launch, tmp_path):
    try:
        import mavsdk
    except Exception as exc:  # the native library may fail to load (not an ImportError)
        pytest.skip(f"MAVSDK-Python cannot be loaded here: {exc!r}")
    port = _free_udp_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "earlier.tlog").write_bytes(EARLIER_LOG)
    os.utime(logs / "earlier.tlog", (1_700_000_000, 1_700_000_000))  # older than the run's log
    launch("--speedup", "4", "--out", f"127.0.0.1:{port}", "--tlog", str(logs / "run.tlog"))
    sdk = mavsdk.Mavsdk(
        mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION)
    )
    try:
        assert (
            sdk.add_any_connection(f"udpin://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
        )
        sys_ = sdk.first_autopilot(WALL_TIMEOUT_S)
        assert sys_ is not None
        yield sys_
    finally:
        sdk.destroy()


def test_mavsdk_params_and_a_refused_set_answered_at_once(system) -> None:
    from mavsdk.plugins.param import Param, ParamError, ParamResult

    param = Param(system)
    param.set_param_float("MIS_TAKEOFF_ALT", 3.5)
    assert param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(3.5)
    with pytest.raises(ParamError) as refused:
        param.set_param_float("MIS_TAKEOFF_ALT", 5000.0)
    # PARAM_ERROR names the reason; without it MAVSDK retries to a TIMEOUT (the result says
    # which: no wall-clock bound is needed to tell "answered at once" from "timed out")
    assert refused.value.result == ParamResult.VALUE_OUT_OF_RANGE
    with pytest.raises(ParamError) as unknown:
        param.set_param_float("NO_SUCH_PARAM", 1.0)
    assert unknown.value.result in (ParamResult.DOES_NOT_EXIST, ParamResult.WRONG_TYPE)
    assert param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(3.5)


def test_mavsdk_message_rates_with_a_non_integer_interval(system) -> None:
    from mavsdk.plugins.telemetry import Telemetry

    telemetry = Telemetry(system)
    telemetry.set_rate_position(3.0)  # 333333.34 us: refused before issue 9, rounded now
    telemetry.set_rate_attitude_euler(7.0)


def test_mavsdk_mission_upload_download_progress_to_finished(system) -> None:
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan
    from mavsdk.plugins.telemetry import Telemetry

    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    _until(telemetry.health_all_ok, "health_all_ok")
    lat, lon = HOME
    plan = MissionPlan(
        [
            MissionItem(lat, lon, 2.5, vehicle_action=MissionItem.VehicleAction.TAKEOFF),
            MissionItem(lat + 4.0 * DEG_PER_M_LAT, lon, 2.5, speed_m_s=2.0, is_fly_through=False),
            MissionItem(
                lat + 4.0 * DEG_PER_M_LAT, lon, 0.0, vehicle_action=MissionItem.VehicleAction.LAND
            ),
        ]
    )
    mission.upload_mission(plan)
    down = mission.download_mission()
    assert len(down.mission_items) == len(plan.mission_items)
    assert down.mission_items[1].latitude_deg == pytest.approx(lat + 4.0 * DEG_PER_M_LAT, abs=1e-6)
    assert not mission.is_mission_finished()
    action.arm()
    _until(telemetry.armed, "armed")
    mission.start_mission()
    _until(mission.is_mission_finished, "is_mission_finished", 120.0)
    progress = mission.mission_progress()
    assert progress.current == progress.total == len(plan.mission_items)
    _until(lambda: not telemetry.in_air(), "landed")


def test_mavsdk_ftp_lists_downloads_and_checks_the_crc(system, tmp_path: Path) -> None:
    from mavsdk.plugins.ftp import FilesystemEntry, Ftp, FtpError, FtpResult

    ftp = Ftp(system)
    root = {e.name: e.entry_type for e in ftp.list_directory("/").entries}
    assert root == {n: FilesystemEntry.EntryType.DIRECTORY for n in ("@PARAM", "metadata", "log")}
    logs = {e.name: e.size_bytes for e in ftp.list_directory("/log").entries}
    assert logs["earlier.tlog"] == len(EARLIER_LOG) and "run.tlog" in logs
    copies = []
    for burst in (False, True):
        local = tmp_path / f"burst{int(burst)}"
        local.mkdir()
        done: list = []
        ftp.download_async(
            "@PARAM/param.pck",
            str(local),
            burst,
            lambda result, _progress, _ud, done=done: done.append(result),
        )
        _until(
            lambda done=done: any(r != FtpResult.NEXT for r in done), f"download (burst {burst})"
        )
        assert done[-1] == FtpResult.SUCCESS
        copies.append((local / "param.pck").read_bytes())
    assert copies[0] == copies[1]
    _, entries = _decode_pck(copies[0])
    assert [e[0] for e in entries] == [d.name for d in build_registry(LINK_PARAMS)]
    assert ftp.are_files_identical(str(tmp_path / "burst0" / "param.pck"), "@PARAM/param.pck")
    changed = tmp_path / "changed.pck"
    changed.write_bytes(copies[0][:-1] + bytes((copies[0][-1] ^ 1,)))
    assert not ftp.are_files_identical(str(changed), "@PARAM/param.pck")
    with pytest.raises(FtpError) as refused:
        ftp.remove_file("@PARAM/param.pck")
    assert refused.value.result == FtpResult.FILE_PROTECTED


def test_mavsdk_log_files_lists_and_downloads_the_logs(system, tmp_path: Path) -> None:
    from mavsdk.plugins.log_files import LogFiles, LogFilesResult

    log_files = LogFiles(system)
    entries = log_files.get_entries()
    assert [e.id for e in entries] == [1, 2]  # the earlier log first, then the run's
    assert entries[0].size_bytes == len(EARLIER_LOG)
    assert entries[0].date.startswith("2023-11-14T22:13:20")  # its modification time, UTC
    out = tmp_path / "downloaded.tlog"
    done: list = []
    log_files.download_log_file_async(
        entries[0], str(out), lambda result, _progress, _ud: done.append(result)
    )
    _until(lambda: any(r != LogFilesResult.NEXT for r in done), "log download")
    assert done[-1] == LogFilesResult.SUCCESS
    assert out.read_bytes() == EARLIER_LOG


def test_mavsdk_component_metadata_gives_the_parameter_table(system) -> None:
    from mavsdk.plugins.component_metadata import (
        ComponentMetadata,
        ComponentMetadataError,
        MetadataType,
    )

    metadata = ComponentMetadata(system)
    metadata.request_autopilot_component()
    found: list = []

    def available() -> bool:
        try:
            found.append(metadata.get_metadata(1, MetadataType.PARAMETER))
        except ComponentMetadataError:
            return False
        return True

    _until(available, "parameter metadata")
    doc = json.loads(found[-1].json_metadata)
    by_name = {p["name"]: p for p in doc["parameters"]}
    registry = build_registry(LINK_PARAMS)
    assert list(by_name) == [d.name for d in registry]
    alt = registry.definition("MIS_TAKEOFF_ALT")
    entry = by_name["MIS_TAKEOFF_ALT"]
    assert (entry["min"], entry["max"], entry["units"]) == (alt.min_value, alt.max_value, alt.units)
