"""Replay of a tlog written byte by byte here (8-byte big-endian microsecond stamp + frame, the
pymavlink mavlogfile format): the fleet at a log time is the state of the records up to it,
forwards, backwards across keyframes, and with a torn last record."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from hgar_view.dialect import hgar
from hgar_view.replay import Replay, TlogError, read_tlog

EPOCH_US = 1_700_000_000_000_000
PERIOD_S = 0.1
N = 200  # 20 s of records


def _status(t_ms: int, configuration: int, angle: float):
    return hgar.MAVLink_hgar_status_message(
        t_ms, configuration, 0, 0, (angle,) * 4, (0.0,) * 4, 0, (0.0,) * 4, 0.0, 0, (0, 0, 0), 0
    )


def _configuration_at(k: int) -> int:
    """The log's script: AIR (2) for 8 s, TO_GROUND (3) for 4 s, then GROUND (1)."""
    return 2 if k < 80 else 3 if k < 120 else 1


def _angle_at(k: int) -> float:
    return 0.0 if k < 80 else min(1.4835, (k - 80) * 0.037)


def write_log(path: Path, torn: bool = False) -> None:
    mav = hgar.MAVLink(None, 1, 1)
    gcs = hgar.MAVLink(None, 255, 190)
    with open(path, "wb") as f:
        for k in range(N):
            stamp = struct.pack(">Q", EPOCH_US + round(k * PERIOD_S * 1e6))
            if k % 10 == 0:
                f.write(stamp + hgar.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(mav))
                f.write(stamp + hgar.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(gcs))
            f.write(stamp + _status(k * 100, _configuration_at(k), _angle_at(k)).pack(mav))
        if torn:
            f.write(struct.pack(">Q", EPOCH_US + 99_000_000) + b"\xfd\x20\x00")


@pytest.fixture
def log(tmp_path: Path) -> Path:
    p = tmp_path / "flight.tlog"
    write_log(p)
    return p


def test_read_splits_every_record(log: Path) -> None:
    t = read_tlog(log)
    assert len(t.frames) == N + 2 * (N // 10)
    assert t.start_unix_us == EPOCH_US
    assert t.duration_s == pytest.approx((N - 1) * PERIOD_S)
    assert t.skipped_bytes == 0


def test_a_torn_last_record_is_skipped(tmp_path: Path) -> None:
    p = tmp_path / "torn.tlog"
    write_log(p, torn=True)
    t = read_tlog(p)
    assert len(t.frames) == N + 2 * (N // 10)
    assert t.skipped_bytes == 11


def test_not_a_log(tmp_path: Path) -> None:
    p = tmp_path / "x.tlog"
    p.write_bytes(b"hello world, not mavlink")
    with pytest.raises(TlogError):
        read_tlog(p)


@pytest.mark.parametrize("k", [0, 5, 79, 80, 100, 119, 120, 199])
def test_seek_shows_the_record_at_that_time(log: Path, k: int) -> None:
    replay = Replay(read_tlog(log), keyframe_s=3.0)
    track = replay.seek(k * PERIOD_S + 0.05).tracks[1]
    assert track.t_boot_s == pytest.approx(k * 0.1)
    assert track.configuration == _configuration_at(k)
    assert track.arm_angle_rad[0] == pytest.approx(_angle_at(k), abs=1e-6)


def test_seek_back_and_forth_equals_a_straight_run(log: Path) -> None:
    replay = Replay(read_tlog(log), keyframe_s=3.0)
    for t in (15.0, 2.0, 11.3, 11.3, 0.0, 19.9, 9.05):
        track = replay.seek(t).tracks[1]
        k = int(t / PERIOD_S + 1e-9)
        assert track.t_boot_s == pytest.approx(k * 0.1), t
        assert len(track.plots.hgar_t_s) == min(k + 1, 400), t
    fresh = Replay(read_tlog(log)).seek(9.05).tracks[1]
    assert list(fresh.plots.hgar_t_s) == list(replay.fleet.tracks[1].plots.hgar_t_s)


def test_liveness_in_log_time(log: Path) -> None:
    replay = Replay(read_tlog(log))
    fleet = replay.seek(10.0)
    assert fleet.tracks[1].alive(replay.t_s)
    assert list(fleet.tracks) == [1]  # the GCS heartbeats make no vehicle


def test_before_the_first_vehicle_frame_there_is_no_vehicle(tmp_path: Path) -> None:
    p = tmp_path / "late.tlog"
    mav = hgar.MAVLink(None, 3, 1)
    with open(p, "wb") as f:
        f.write(struct.pack(">Q", EPOCH_US) + _status(0, 2, 0.0).pack(mav))
        f.write(
            struct.pack(">Q", EPOCH_US + 2_000_000)
            + hgar.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(mav)
        )
    replay = Replay(read_tlog(p))
    assert replay.seek(1.0).tracks == {}
    assert list(replay.seek(2.0).tracks) == [3]
