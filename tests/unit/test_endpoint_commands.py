"""Command protocol over the endpoint: every MAV_CMD with its facade command and results, one
final ACK each, resends executed once, long commands with progress, cancel, streamed control."""

from __future__ import annotations

import math
import types

import pytest

from hgar_fc.firmware.types import (
    Arm,
    CancelTransform,
    ChangeAltitude,
    ChangeSpeed,
    CommandResult,
    Configuration,
    Disarm,
    GcsHeartbeat,
    Gripper,
    Land,
    LongCommand,
    LongCommandFinished,
    ManualControl,
    ModeId,
    OffboardSetpoint,
    Reposition,
    Result,
    ReturnToLaunch,
    SetMissionCurrent,
    SetMode,
    SetPayload,
    StartMission,
    Takeoff,
    Transform,
)
from hgar_fc.mavlink.dialect import hgar
from tests.unit.mavlink_helpers import (
    ORIGIN,
    Gcs,
    of_type,
    quiet_setup,
    texts,
)

NAN = math.nan
MAV_RESULT_CANCELLED = 6  # upstream common.xml; newer than pymavlink 2.4.50
R_E = 6_378_137.0
C = hgar  # MAV_CMD_* and MAV_FRAME_* constants


def _send(ep, gcs, frame, t_us=1000):
    ep.receive(frame, t_us)
    return gcs.decode(ep.pump(t_us))


def _lat_lon_of(north_m: float, east_m: float) -> tuple[float, float]:
    """Flat-earth map of docs/model.md 1.4, written out independently of convert."""
    lat = ORIGIN.lat_deg + math.degrees(north_m / R_E)
    lon = ORIGIN.lon_deg + math.degrees(east_m / (R_E * math.cos(math.radians(ORIGIN.lat_deg))))
    return lat, lon


LAT_100N, LON_50E = _lat_lon_of(100.0, 50.0)

MAPPING = [
    ("arm", C.MAV_CMD_COMPONENT_ARM_DISARM, (1,), Arm(force=False)),
    ("arm forced", C.MAV_CMD_COMPONENT_ARM_DISARM, (1, 21196), Arm(force=True)),
    ("disarm", C.MAV_CMD_COMPONENT_ARM_DISARM, (0,), Disarm(force=False)),
    ("disarm forced", C.MAV_CMD_COMPONENT_ARM_DISARM, (0, 21196), Disarm(force=True)),
    ("takeoff AMSL", C.MAV_CMD_NAV_TAKEOFF, (NAN, 0, 0, NAN, NAN, NAN, 500.0), Takeoff(12.0)),
    ("takeoff NaN", C.MAV_CMD_NAV_TAKEOFF, (NAN,) * 7, Takeoff(None)),
    ("land", C.MAV_CMD_NAV_LAND, (), Land()),
    ("rtl", C.MAV_CMD_NAV_RETURN_TO_LAUNCH, (), ReturnToLaunch()),
    ("PX4 mission", C.MAV_CMD_DO_SET_MODE, (1, 4, 4), SetMode(ModeId.MISSION)),
    ("PX4 posctl", C.MAV_CMD_DO_SET_MODE, (1, 3, NAN), SetMode(ModeId.POSITION)),
    ("PX4 offboard", C.MAV_CMD_DO_SET_MODE, (1, 6, 0), SetMode(ModeId.OFFBOARD)),
    (
        "standard takeoff",
        C.MAV_CMD_DO_SET_STANDARD_MODE,
        (C.MAV_STANDARD_MODE_TAKEOFF,),
        SetMode(ModeId.TAKEOFF),
    ),
    (
        "reposition altitude only (QGC change altitude)",
        C.MAV_CMD_DO_REPOSITION,
        (-1, 1, 0, NAN, NAN, NAN, 498.0),
        Reposition(None, None, 10.0, None, None),
    ),
    (
        "reposition lat/lon deg + yaw + speed",
        C.MAV_CMD_DO_REPOSITION,
        (3.0, 1, 0, 90.0, LAT_100N, LON_50E, NAN),
        Reposition(100.0, 50.0, None, math.pi / 2, 3.0),
    ),
    ("change altitude relative", C.MAV_CMD_DO_CHANGE_ALTITUDE, (20, 3), ChangeAltitude(20.0)),
    ("change altitude AMSL", C.MAV_CMD_DO_CHANGE_ALTITUDE, (508, 0), ChangeAltitude(20.0)),
    ("change speed", C.MAV_CMD_DO_CHANGE_SPEED, (1, 3.5, -1), ChangeSpeed(3.5)),
    ("grab", C.MAV_CMD_DO_GRIPPER, (1, 1), Gripper(grab=True)),
    ("release", C.MAV_CMD_DO_GRIPPER, (1, 0), Gripper(grab=False)),
    ("mission start", C.MAV_CMD_MISSION_START, (2, 0), StartMission(2)),
    ("mission start NaN", C.MAV_CMD_MISSION_START, (NAN, NAN), StartMission(0)),
    ("mission current", C.MAV_CMD_DO_SET_MISSION_CURRENT, (3,), SetMissionCurrent(3)),
    ("fold", C.MAV_CMD_HGAR_TRANSFORM, (1,), Transform(Configuration.GROUND)),
    ("unfold", C.MAV_CMD_HGAR_TRANSFORM, (2,), Transform(Configuration.AIR)),
    ("payload", C.MAV_CMD_HGAR_SET_PAYLOAD, (0.2,), SetPayload(0.2)),
]


def _approx_equal(a, b, abs_tol: float = 1e-6) -> bool:
    """Field-wise equality, floats within ``abs_tol`` (positions travel as float32 or degE7)."""
    if type(a) is not type(b):
        return False
    for f in a.__dataclass_fields__:
        x, y = getattr(a, f), getattr(b, f)
        if isinstance(x, float) and isinstance(y, float):
            if not math.isclose(x, y, rel_tol=1e-6, abs_tol=abs_tol):
                return False
        elif x != y:
            return False
    return True


@pytest.mark.parametrize(("label", "command", "params", "expected"), MAPPING)
def test_command_long_maps_to_the_facade_command(label, command, params, expected):
    ep, fw, gcs = quiet_setup()
    replies = _send(ep, gcs, gcs.command_long(command, *params))
    (ack,) = of_type(replies, "COMMAND_ACK")
    assert (ack.command, ack.result) == (command, hgar.MAV_RESULT_ACCEPTED)
    assert (ack.target_system, ack.target_component) == (255, 190)
    # COMMAND_LONG carries lat/lon as float32: 4e-6 deg, i.e. up to 0.25 m at this latitude.
    assert len(fw.commands) == 1 and _approx_equal(fw.commands[0], expected, 0.25), fw.commands


def test_command_int_reposition_uses_dege7_and_the_frame():
    ep, fw, gcs = quiet_setup()
    x, y = round(LAT_100N * 1e7), round(LON_50E * 1e7)
    _send(
        ep,
        gcs,
        gcs.command_int(
            C.MAV_CMD_DO_REPOSITION, C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -1, 1, 0, NAN, x, y, 15.0
        ),
    )
    (cmd,) = fw.commands
    assert _approx_equal(cmd, Reposition(100.0, 50.0, 15.0, None, None), 0.01)  # degE7: 1.1 cm


def test_amsl_altitudes_are_taken_above_home_not_above_the_origin():
    ep, fw, gcs = quiet_setup()
    fw.snap = fw.snap._replace(home_ned_m=(0.0, 0.0, -2.0))  # home 490 m AMSL
    _send(ep, gcs, gcs.command_long(C.MAV_CMD_NAV_TAKEOFF, *([NAN] * 6), 500.0))
    assert fw.commands == [Takeoff(10.0)]


def test_command_int_takeoff_relative_frame():
    ep, fw, gcs = quiet_setup()
    _send(
        ep,
        gcs,
        gcs.command_int(C.MAV_CMD_NAV_TAKEOFF, C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, z=7.0),
    )
    assert fw.commands == [Takeoff(7.0)]


def test_change_speed_minus_one_is_accepted_without_a_command():
    ep, fw, gcs = quiet_setup()
    (ack,) = of_type(
        _send(ep, gcs, gcs.command_long(C.MAV_CMD_DO_CHANGE_SPEED, 1, -1)), "COMMAND_ACK"
    )
    assert ack.result == hgar.MAV_RESULT_ACCEPTED
    assert fw.commands == []


@pytest.mark.parametrize(
    ("result", "wire"),
    [
        (Result.DENIED, hgar.MAV_RESULT_DENIED),
        (Result.TEMPORARILY_REJECTED, hgar.MAV_RESULT_TEMPORARILY_REJECTED),
        (Result.FAILED, hgar.MAV_RESULT_FAILED),
    ],
)
def test_refusal_result_and_reason(result, wire):
    ep, fw, gcs = quiet_setup()
    fw.results[Arm] = CommandResult(result, "Arming denied: arms not locked")
    replies = _send(ep, gcs, gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    (ack,) = of_type(replies, "COMMAND_ACK")
    assert ack.result == wire
    (text,) = of_type(replies, "STATUSTEXT")
    assert text.text == "Arming denied: arms not locked"
    assert text.severity == hgar.MAV_SEVERITY_WARNING


@pytest.mark.parametrize(
    ("command", "params"),
    [
        (C.MAV_CMD_COMPONENT_ARM_DISARM, (2,)),
        (C.MAV_CMD_COMPONENT_ARM_DISARM, (NAN,)),
        (C.MAV_CMD_HGAR_TRANSFORM, (3,)),
        (C.MAV_CMD_HGAR_SET_PAYLOAD, (NAN,)),
        (C.MAV_CMD_DO_SET_MODE, (1, 9, 0)),
        (C.MAV_CMD_DO_SET_MODE, (0, 4, 4)),
        (C.MAV_CMD_DO_CHANGE_ALTITUDE, (math.inf, 3)),
        (C.MAV_CMD_DO_CHANGE_ALTITUDE, (10, 10)),
        (C.MAV_CMD_DO_GRIPPER, (1, 7)),
        (C.MAV_CMD_DO_SET_MISSION_CURRENT, (-2,)),
    ],
)
def test_unusable_parameters_are_denied_with_a_reason(command, params):
    ep, fw, gcs = quiet_setup()
    replies = _send(ep, gcs, gcs.command_long(command, *params))
    (ack,) = of_type(replies, "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_DENIED
    (reason,) = texts(replies)
    assert len(reason) > 10
    assert fw.commands == []


def test_unknown_command_is_unsupported():
    ep, fw, gcs = quiet_setup()
    replies = _send(ep, gcs, gcs.command_long(C.MAV_CMD_DO_FLIGHTTERMINATION, 1))
    (ack,) = of_type(replies, "COMMAND_ACK")
    assert ack.result == hgar.MAV_RESULT_UNSUPPORTED
    assert fw.commands == []


def test_resend_is_answered_again_and_executed_once():
    ep, fw, gcs = quiet_setup()
    fw.results[Arm] = CommandResult(Result.DENIED, "Arming denied: battery critical")
    first = _send(ep, gcs, gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, 1), 1_000)
    # MAVSDK resends after 0.5 s with confirmation + 1; QGC resends with the same confirmation.
    again = _send(
        ep, gcs, gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, 1, confirmation=1), 501_000
    )
    same = _send(ep, gcs, gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, 1), 1_001_000)
    results = [of_type(r, "COMMAND_ACK")[0].result for r in (first, again, same)]
    assert results == [hgar.MAV_RESULT_DENIED] * 3
    assert fw.commands == [Arm(force=False)]
    # Well after the resend train, the same command is a new command.
    _send(ep, gcs, gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, 1), 4_000_000)
    assert len(fw.commands) == 2


def test_a_numbered_resend_after_lost_copies_is_answered_not_executed():
    """Copies 1-3 of a numbered resend train lost (or the client stalled between them): copy 4
    comes 2.0 s after copy 0, beyond one 1.5 s window, and its confirmation says three copies
    were sent in between, so it is the same train."""
    ep, fw, gcs = quiet_setup()
    first = _send(ep, gcs, gcs.command_long(C.MAV_CMD_NAV_LAND), 1_000)
    late = _send(ep, gcs, gcs.command_long(C.MAV_CMD_NAV_LAND, confirmation=4), 2_001_000)
    assert fw.commands == [Land()]
    acks = [of_type(r, "COMMAND_ACK")[0].result for r in (first, late)]
    assert acks == [hgar.MAV_RESULT_ACCEPTED] * 2
    assert ep.stats.command_repeats == 1


def test_a_numbered_copy_too_late_for_its_number_is_a_new_command():
    """Confirmation 1 ten seconds after the last copy: one copy in between cannot span that,
    so this is a new train whose first copy was lost (the vehicle may have landed meanwhile)."""
    ep, fw, gcs = quiet_setup()
    _send(ep, gcs, gcs.command_long(C.MAV_CMD_NAV_LAND), 1_000)
    _send(ep, gcs, gcs.command_long(C.MAV_CMD_NAV_LAND, confirmation=1), 10_001_000)
    assert fw.commands == [Land(), Land()]


def test_a_different_command_in_between_ends_the_resend_window():
    ep, fw, gcs = quiet_setup()
    for t, p1 in ((1000, 1), (200_000, 0), (400_000, 1)):  # arm, disarm, arm again
        _send(ep, gcs, gcs.command_long(C.MAV_CMD_COMPONENT_ARM_DISARM, p1), t)
    assert fw.commands == [Arm(force=False), Disarm(force=False), Arm(force=False)]


def test_resends_are_told_apart_by_sender():
    ep, fw, gcs = quiet_setup()
    other = Gcs(sysid=254, compid=190)
    _send(ep, gcs, gcs.command_long(C.MAV_CMD_NAV_LAND), 1000)
    _send(ep, other, other.command_long(C.MAV_CMD_NAV_LAND), 2000)
    assert fw.commands == [Land(), Land()]


def test_nan_parameters_compare_equal_for_resends():
    ep, fw, gcs = quiet_setup()
    for t in (1000, 400_000):
        _send(ep, gcs, gcs.command_long(C.MAV_CMD_NAV_TAKEOFF, *([NAN] * 7)), t)
    assert fw.commands == [Takeoff(None)]


def _progress_acks(msgs):
    return [(a.result, a.progress) for a in of_type(msgs, "COMMAND_ACK")]


def test_fold_is_in_progress_at_two_hz_then_accepted():
    ep, fw, gcs = quiet_setup()
    fw.results[Transform] = CommandResult(Result.IN_PROGRESS, progress=0)
    first = _send(ep, gcs, gcs.command_long(C.MAV_CMD_HGAR_TRANSFORM, 1), 0)
    assert _progress_acks(first) == [(hgar.MAV_RESULT_IN_PROGRESS, 0)]
    seen = []
    for t in range(10_000, 2_000_001, 10_000):
        fw.snap = fw.snap._replace(transform_progress=t // 25_000)
        for result, progress in _progress_acks(gcs.decode(ep.pump(t))):
            seen.append((t, result, progress))
    times = [t for t, _, _ in seen]
    assert len(seen) == 4  # 0.5, 1.0, 1.5, 2.0 s
    assert all(r == hgar.MAV_RESULT_IN_PROGRESS for _, r, _ in seen)
    assert [p for _, _, p in seen] == [t // 25_000 for t in times]
    fw.events.append(LongCommandFinished(LongCommand.TRANSFORM, Result.ACCEPTED))
    final = _progress_acks(gcs.decode(ep.pump(2_010_000)))
    assert final == [(hgar.MAV_RESULT_ACCEPTED, 0)]
    assert _progress_acks(gcs.decode(ep.pump(3_000_000))) == []  # no progress after the end
    assert fw.of_type(Transform) == [Transform(Configuration.GROUND)]


def test_resend_during_a_long_command_is_not_executed_again():
    ep, fw, gcs = quiet_setup()
    fw.results[Transform] = CommandResult(Result.IN_PROGRESS, progress=0)
    _send(ep, gcs, gcs.command_long(C.MAV_CMD_HGAR_TRANSFORM, 2), 0)
    fw.snap = fw.snap._replace(transform_progress=30)
    again = _send(ep, gcs, gcs.command_long(C.MAV_CMD_HGAR_TRANSFORM, 2, confirmation=1), 300_000)
    assert _progress_acks(again) == [(hgar.MAV_RESULT_IN_PROGRESS, 30)]
    assert len(fw.of_type(Transform)) == 1
    fw.events.append(
        LongCommandFinished(LongCommand.TRANSFORM, Result.FAILED, "Transform failed: lock")
    )
    final = gcs.decode(ep.pump(400_000))
    assert _progress_acks(final) == [(hgar.MAV_RESULT_FAILED, 0)]
    assert [m.text for m in of_type(final, "STATUSTEXT")] == ["Transform failed: lock"]
    # A resend of the finished command gets the final result, still without a second execution.
    late = _send(ep, gcs, gcs.command_long(C.MAV_CMD_HGAR_TRANSFORM, 2, confirmation=2), 900_000)
    assert _progress_acks(late) == [(hgar.MAV_RESULT_FAILED, 0)]
    assert len(fw.of_type(Transform)) == 1


def test_cancel_then_cancelled():
    ep, fw, gcs = quiet_setup()
    fw.results[Transform] = CommandResult(Result.IN_PROGRESS, progress=0)
    _send(ep, gcs, gcs.command_long(C.MAV_CMD_HGAR_TRANSFORM, 1), 0)
    replies = _send(ep, gcs, gcs.command_cancel(C.MAV_CMD_HGAR_TRANSFORM), 100_000)
    assert fw.of_type(CancelTransform) == [CancelTransform()]
    assert of_type(replies, "COMMAND_ACK") == []  # COMMAND_CANCEL itself is not ACKed
    fw.events.append(LongCommandFinished(LongCommand.TRANSFORM, Result.CANCELLED))
    final = _progress_acks(gcs.decode(ep.pump(200_000)))
    assert final == [(MAV_RESULT_CANCELLED, 0)]


def test_cancel_without_a_running_command_is_ignored():
    ep, fw, gcs = quiet_setup()
    _send(ep, gcs, gcs.command_cancel(C.MAV_CMD_HGAR_TRANSFORM), 1000)
    assert fw.commands == []


def test_set_mode_message_is_not_acked():
    ep, fw, gcs = quiet_setup()
    custom = (4 << 16) | (3 << 24)  # PX4 AUTO / LOITER
    frame = gcs.pack(
        hgar.MAVLink_set_mode_message(1, hgar.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom)
    )
    replies = _send(ep, gcs, frame)
    assert fw.commands == [SetMode(ModeId.HOLD)]
    assert of_type(replies, "COMMAND_ACK") == []


def _target_local(frame, mask, pos=(0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0), yaw=0.0, yaw_rate=0.0):
    return hgar.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, frame, mask, *pos, *vel, 0.0, 0.0, 0.0, yaw, yaw_rate
    )


_ACC_RATE = (
    hgar.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | hgar.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
)
IGNORE_VEL_ACC_RATE = 0b111000 | _ACC_RATE  # MAVSDK set_position_ned
IGNORE_POS_ACC_RATE = 0b000111 | _ACC_RATE  # MAVSDK set_velocity_ned


def test_offboard_local_position_and_velocity_honour_type_mask():
    ep, fw, gcs = quiet_setup()
    local = C.MAV_FRAME_LOCAL_NED
    pos_msg = _target_local(local, IGNORE_VEL_ACC_RATE, pos=(1.0, 2.0, -3.0), yaw=0.5)
    vel_msg = _target_local(local, IGNORE_POS_ACC_RATE, vel=(0.5, 0.0, -0.1), yaw=0.5)
    _send(ep, gcs, gcs.pack(pos_msg))
    _send(ep, gcs, gcs.pack(vel_msg))
    pos_sp, vel_sp = fw.of_type(OffboardSetpoint)
    assert pos_sp == OffboardSetpoint(pos_ned_m=(1.0, 2.0, -3.0), yaw_rad=0.5)
    assert vel_sp.pos_ned_m is None and vel_sp.yaw_rad == 0.5
    assert vel_sp.vel_ned_m_s == pytest.approx((0.5, 0.0, -0.1))


def test_offboard_body_velocity_is_rotated_by_yaw():
    ep, fw, gcs = quiet_setup()
    yaw = fw.snap.euler_rad[2]
    msg = _target_local(C.MAV_FRAME_BODY_NED, IGNORE_POS_ACC_RATE, vel=(2.0, 0.0, 0.0))
    _send(ep, gcs, gcs.pack(msg))
    (sp,) = fw.of_type(OffboardSetpoint)
    assert sp.vel_ned_m_s == pytest.approx((2.0 * math.cos(yaw), 2.0 * math.sin(yaw), 0.0))
    assert sp.forward_speed_m_s == pytest.approx(2.0)


def test_offboard_global_int_relative_altitude():
    ep, fw, gcs = quiet_setup()
    lat, lon = round(LAT_100N * 1e7), round(LON_50E * 1e7)
    mask = IGNORE_VEL_ACC_RATE | hgar.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    frame = C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    msg = hgar.MAVLink_set_position_target_global_int_message(
        0, 1, 1, frame, mask, lat, lon, 12.0, 0, 0, 0, 0, 0, 0, 0, 0
    )
    _send(ep, gcs, gcs.pack(msg))
    (sp,) = fw.of_type(OffboardSetpoint)
    assert sp.pos_ned_m == pytest.approx((100.0, 50.0, -12.0), abs=0.02)
    assert sp.yaw_rad is None


def test_manual_control_is_normalised():
    ep, fw, gcs = quiet_setup()
    msg = hgar.MAVLink_manual_control_message(1, 500, -1000, 750, 32767, 0)
    _send(ep, gcs, gcs.pack(msg))
    assert fw.commands == [ManualControl(x=0.5, y=-1.0, z=0.75, r=0.0)]


def test_only_gcs_heartbeats_count_as_gcs():
    ep, fw, gcs = quiet_setup()
    _send(ep, gcs, gcs.heartbeat(hgar.MAV_TYPE_ONBOARD_CONTROLLER))
    assert fw.commands == []
    _send(ep, gcs, gcs.heartbeat())
    assert fw.commands == [GcsHeartbeat()]


def test_cancel_also_works_once_the_dialect_decodes_command_cancel():
    # hgar.xml does not declare COMMAND_CANCEL yet; when it does, pymavlink hands the endpoint a
    # decoded message instead of raw bytes. Feed such a message through the handler table.
    ep, fw, gcs = quiet_setup()
    fw.results[Transform] = CommandResult(Result.IN_PROGRESS, progress=0)
    _send(ep, gcs, gcs.command_long(C.MAV_CMD_HGAR_TRANSFORM, 1), 0)
    decoded = types.SimpleNamespace(command=C.MAV_CMD_HGAR_TRANSFORM, target_system=1,
                                    target_component=1)  # fmt: skip
    handler = ep._handlers[80]
    handler(ep._links["default"], decoded, 1000)
    assert fw.of_type(CancelTransform) == [CancelTransform()]
