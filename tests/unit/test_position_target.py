"""POSITION_TARGET_LOCAL_NED and POSITION_TARGET_GLOBAL_INT: the setpoint of the tick on the wire.

The type_mask values are written out from the bit values of common.xml (POSITION_TARGET_TYPEMASK:
X 1, Y 2, Z 4, VX 8, VY 16, VZ 32, AX 64, AY 128, AZ 256, YAW 1024, YAW_RATE 2048), not taken from
the code under test. The firmware half flies a real ``Simulation`` and checks that the target the
snapshot reports is the point commanded.
"""

from __future__ import annotations

import math
import struct

import pytest

from hgar_fc import Simulation
from hgar_fc.firmware.setpoints import (
    AttitudeTo,
    Drive,
    DriveTo,
    FlyVelocity,
    HoverAt,
    PositionTarget,
    position_target,
)
from tests.unit.mavlink_helpers import ORIGIN, Gcs, endpoint, of_type

R_E = 6_378_137.0
NAN = math.nan
ACCEL = 64 | 128 | 256
MASK_POSITION_YAW = 8 | 16 | 32 | ACCEL | 2048
"""A hover target: position and yaw set; velocity, acceleration and yaw rate ignored (2552)."""
MASK_NONE = 1 | 2 | 4 | 8 | 16 | 32 | ACCEL | 1024 | 2048
"""Idle: every field ignored (3583)."""
POSITION_TARGET_LOCAL_NED_ID = 85


def _frames(snap_target: PositionTarget | None, t_us: int = 2_345_000) -> tuple[list, list]:
    ep, fw = endpoint()
    fw.snap = fw.snap._replace(position_target=snap_target)
    gcs = Gcs()
    raw = list(ep.pump(t_us))
    return raw, gcs.decode(raw)


def _payload(frame: bytes, msg_id: int) -> bytes | None:
    """The payload of a MAVLink 2 frame of ``msg_id`` (trailing zeros restored to full length)."""
    if frame[0] != 0xFD:
        return None
    length = frame[1]
    mid = frame[7] | frame[8] << 8 | frame[9] << 16
    if mid != msg_id:
        return None
    return frame[10 : 10 + length]


def test_hover_target_bytes_and_fields():
    target = PositionTarget((10.0, -4.0, -12.0), (NAN, NAN, NAN), 0.5, NAN)
    raw, msgs = _frames(target)
    (m,) = of_type(msgs, "POSITION_TARGET_LOCAL_NED")
    assert (m.time_boot_ms, m.coordinate_frame, m.type_mask) == (2345, 1, MASK_POSITION_YAW)
    assert (m.x, m.y, m.z, m.yaw) == pytest.approx((10.0, -4.0, -12.0, 0.5))
    assert all(math.isnan(v) for v in (m.vx, m.vy, m.vz, m.afx, m.afy, m.afz, m.yaw_rate))
    # The wire layout of common.xml: time_boot_ms u32, x y z vx vy vz afx afy afz yaw yaw_rate
    # f32, type_mask u16, coordinate_frame u8 (51 bytes, little-endian).
    (payload,) = [p for f in raw if (p := _payload(f, POSITION_TARGET_LOCAL_NED_ID))]
    payload = payload + bytes(51 - len(payload))
    fields = struct.unpack("<I11fHB", payload)
    assert fields[0] == 2345
    assert fields[1:4] == pytest.approx((10.0, -4.0, -12.0))
    assert fields[10] == pytest.approx(0.5)
    assert fields[12:] == (MASK_POSITION_YAW, 1)


def test_global_target_by_the_flat_earth_map():
    target = PositionTarget((10.0, 5.0, -3.0), (NAN, NAN, NAN), 0.0, NAN)
    _, msgs = _frames(target)
    (g,) = of_type(msgs, "POSITION_TARGET_GLOBAL_INT")
    lat = ORIGIN.lat_deg + math.degrees(10.0 / R_E)
    lon = ORIGIN.lon_deg + math.degrees(5.0 / (R_E * math.cos(math.radians(ORIGIN.lat_deg))))
    assert (g.lat_int, g.lon_int) == (round(lat * 1e7), round(lon * 1e7))
    assert g.coordinate_frame == 0  # MAV_FRAME_GLOBAL: alt is AMSL
    assert g.alt == pytest.approx(ORIGIN.alt_amsl_m + 3.0)
    assert g.type_mask == MASK_POSITION_YAW


def test_velocity_target_sets_only_velocity_and_yaw_rate():
    target = PositionTarget((NAN, NAN, NAN), (1.0, -2.0, 0.5), NAN, 0.25)
    _, msgs = _frames(target)
    (m,) = of_type(msgs, "POSITION_TARGET_LOCAL_NED")
    assert m.type_mask == 1 | 2 | 4 | ACCEL | 1024
    assert (m.vx, m.vy, m.vz, m.yaw_rate) == pytest.approx((1.0, -2.0, 0.5, 0.25))
    assert of_type(msgs, "POSITION_TARGET_GLOBAL_INT") == []  # no position: not sent (as PX4)


def test_idle_vehicle_sends_a_target_with_every_field_ignored():
    _, msgs = _frames(None)
    (m,) = of_type(msgs, "POSITION_TARGET_LOCAL_NED")
    assert m.type_mask == MASK_NONE
    assert of_type(msgs, "POSITION_TARGET_GLOBAL_INT") == []


def test_default_rates_are_px4s_order():
    ep, _ = endpoint()
    gcs = Gcs()
    msgs = []
    for t in range(0, 10_000_000, 1000):
        msgs += gcs.decode(ep.pump(t))
    target = PositionTarget((1.0, 2.0, -3.0), (NAN, NAN, NAN), 0.0, NAN)
    assert len(of_type(msgs, "POSITION_TARGET_LOCAL_NED")) == 20  # 2 Hz
    assert of_type(msgs, "POSITION_TARGET_GLOBAL_INT") == []  # the fake is idle
    ep2, fw2 = endpoint()
    fw2.snap = fw2.snap._replace(position_target=target)
    msgs = []
    for t in range(0, 10_000_000, 1000):
        msgs += gcs.decode(ep2.pump(t))
    assert len(of_type(msgs, "POSITION_TARGET_GLOBAL_INT")) == 10  # 1 Hz


@pytest.mark.parametrize(
    ("setpoint", "yaw", "pos", "vel", "target_yaw", "yaw_rate"),
    [
        (HoverAt((1.0, 2.0, -3.0), 0.7), 0.0, (1.0, 2.0, -3.0), (NAN,) * 3, 0.7, NAN),
        (FlyVelocity((0.5, 0.0, -1.0), 0.1), 0.0, (NAN,) * 3, (0.5, 0.0, -1.0), NAN, 0.1),
        (AttitudeTo(4.0, 0.0, 0.0, 1.0), 0.0, (NAN, NAN, -4.0), (NAN,) * 3, 1.0, NAN),
        (Drive(2.0, 0.3), math.pi / 2, (NAN,) * 3, (0.0, 2.0, NAN), NAN, 0.3),
        (DriveTo(6.0, -1.0), 0.0, (6.0, -1.0, NAN), (NAN,) * 3, NAN, NAN),
    ],
)
def test_position_target_of_each_setpoint(setpoint, yaw, pos, vel, target_yaw, yaw_rate):
    pt = position_target(setpoint, yaw)
    assert pt is not None
    got = (*pt.pos_ned_m, *pt.vel_ned_m_s, pt.yaw_rad, pt.yaw_rate_rad_s)
    want = (*pos, *vel, target_yaw, yaw_rate)
    for g, w in zip(got, want, strict=True):
        assert (math.isnan(g) and math.isnan(w)) or g == pytest.approx(w, abs=1e-12)


def test_snapshot_reports_the_commanded_goto():
    sim = Simulation()
    sim.start_hover(10.0)
    sim.run_for(0.1)
    first = sim.firmware.snapshot().position_target
    assert first is not None and first.pos_ned_m == pytest.approx((0.0, 0.0, -10.0), abs=1e-6)
    sim.goto(5.0, 2.0, 12.0)
    sim.run_for(0.1)
    pt = sim.firmware.snapshot().position_target
    assert pt is not None
    assert pt.pos_ned_m == pytest.approx((5.0, 2.0, -12.0))
    assert all(math.isnan(v) for v in pt.vel_ned_m_s)
