"""Commands users reach for (issue 9 item 6), in front of the real firmware: reboot, failure
injection gated by SYS_FAILURE_EN, DO_LAND_START, and refusal texts that fit one STATUSTEXT."""

from __future__ import annotations

import dataclasses
import math

import pytest

from hgar_fc.firmware.types import MissionItem, MissionItemKind, MissionType, ModeId, UploadPlan
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import MavlinkEndpoint
from tests.unit.mavlink_helpers import of_type, texts
from tests.unit.test_endpoint_firmware import Rig as FirmwareRig

ARM = hgar.MAV_CMD_COMPONENT_ARM_DISARM
REBOOT = hgar.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
INJECT = hgar.MAV_CMD_INJECT_FAILURE
K = MissionItemKind


class Rig(FirmwareRig):
    """The lockstep rig of test_endpoint_firmware, with the reboot hook wired as the emulator
    wires it."""

    def __init__(self, configuration: str = "air") -> None:
        super().__init__(configuration)
        self.reboots = 0
        self.ep = MavlinkEndpoint(self.vehicle.firmware, reboot=self._reboot)

    def _reboot(self):
        self.reboots += 1
        return self.vehicle.reboot()

    def send(self, frame: bytes) -> list:
        self.ep.receive(frame, self.t_us)
        return self.gcs.decode(self.ep.pump(self.t_us))

    def run(self, seconds: float) -> list:
        return [m for _, m in super().run(seconds)]


def _ack(replies, command):
    (ack,) = [m for m in of_type(replies, "COMMAND_ACK") if m.command == command]
    return ack.result


def test_reboot_returns_plant_and_firmware_to_boot_state_and_keeps_params_and_plans():
    rig = Rig()
    rig.run(0.5)
    fw0 = rig.vehicle.firmware
    plan = (MissionItem(0, K.TAKEOFF, (0.0, 0.0, -2.0)), MissionItem(1, K.LAND))
    assert fw0.handle_command(UploadPlan(MissionType.MISSION, plan)).ok
    rig.send(rig.gcs.pack(hgar.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", 2.0, 9)))
    rig.send(rig.gcs.command_long(hgar.MAV_CMD_DO_SET_MODE, 1, 3))  # POSCTL
    rig.run(0.2)
    assert fw0.status.mode is ModeId.POSITION
    boot = rig.vehicle.plant.initial_state("air", 0.0)
    # the plant somewhere else: a reboot puts it back where it booted
    rig.vehicle.state = dataclasses.replace(rig.vehicle.state, pos_ned_m=(3.0, 4.0, 0.0))
    replies = rig.send(rig.gcs.command_long(REBOOT, 1))
    assert _ack(replies, REBOOT) == hgar.MAV_RESULT_ACCEPTED
    assert rig.reboots == 1
    fw1 = rig.vehicle.firmware
    assert fw1 is not fw0
    replies = rig.run(1.0)
    assert of_type(replies, "HEARTBEAT")  # the rebooted firmware streams again
    assert fw1.status.mode is ModeId.HOLD and not fw1.status.armed  # boot state
    assert rig.vehicle.state.pos_ned_m == pytest.approx(boot.pos_ned_m, abs=1e-3)
    assert rig.vehicle.registry["MIS_TAKEOFF_ALT"] == 2.0  # parameters persist
    assert fw1.store.get(MissionType.MISSION) == plan  # so does the stored plan
    # the old firmware no longer follows parameter changes
    rig.send(rig.gcs.pack(hgar.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", 3.0, 9)))
    assert rig.vehicle.registry["MIS_TAKEOFF_ALT"] == 3.0


def test_reboot_is_refused_while_armed_and_other_actions_are_unsupported():
    rig = Rig()
    rig.run(0.5)
    assert _ack(rig.send(rig.gcs.command_long(ARM, 1)), ARM) == hgar.MAV_RESULT_ACCEPTED
    rig.run(0.1)
    replies = rig.send(rig.gcs.command_long(REBOOT, 1))
    assert _ack(replies, REBOOT) == hgar.MAV_RESULT_DENIED
    assert "Reboot refused: vehicle armed" in texts(replies)
    assert rig.reboots == 0
    for action in (2.0, 3.0):  # shutdown, bootloader
        assert _ack(rig.send(rig.gcs.command_long(REBOOT, action)), REBOOT) == (
            hgar.MAV_RESULT_UNSUPPORTED
        )
    assert _ack(rig.send(rig.gcs.command_long(REBOOT, 0)), REBOOT) == hgar.MAV_RESULT_ACCEPTED
    assert rig.reboots == 0


def test_failure_injection_is_refused_until_sys_failure_en():
    rig = Rig()
    rig.run(0.3)
    gps = (INJECT, hgar.FAILURE_UNIT_SENSOR_GPS, hgar.FAILURE_TYPE_OFF, 0)
    replies = rig.send(rig.gcs.command_long(*gps))
    assert _ack(replies, INJECT) == hgar.MAV_RESULT_DENIED
    assert "Failure injection off (SYS_FAILURE_EN 0)" in texts(replies)
    assert rig.vehicle.registry["SIM_GPS_FAIL"] == 0
    rig.vehicle.registry.set("SYS_FAILURE_EN", 1)
    assert _ack(rig.send(rig.gcs.command_long(*gps)), INJECT) == hgar.MAV_RESULT_ACCEPTED
    assert rig.vehicle.registry["SIM_GPS_FAIL"] == 1
    raw = of_type(rig.run(1.5), "GPS_RAW_INT")[-1]
    assert raw.fix_type < hgar.GPS_FIX_TYPE_3D_FIX  # the plant's receiver lost its fix
    ok = (INJECT, hgar.FAILURE_UNIT_SENSOR_GPS, hgar.FAILURE_TYPE_OK, 0)
    assert _ack(rig.send(rig.gcs.command_long(*ok)), INJECT) == hgar.MAV_RESULT_ACCEPTED
    assert rig.vehicle.registry["SIM_GPS_FAIL"] == 0


@pytest.mark.parametrize(
    ("unit", "ftype", "instance", "result", "param_value"),
    [
        (hgar.FAILURE_UNIT_SYSTEM_MOTOR, hgar.FAILURE_TYPE_OFF, 3, hgar.MAV_RESULT_ACCEPTED, 3),
        (hgar.FAILURE_UNIT_SYSTEM_MOTOR, hgar.FAILURE_TYPE_OFF, 0, hgar.MAV_RESULT_DENIED, 0),
        (
            hgar.FAILURE_UNIT_SYSTEM_MOTOR,
            hgar.FAILURE_TYPE_STUCK,
            1,
            hgar.MAV_RESULT_UNSUPPORTED,
            0,
        ),
        (
            hgar.FAILURE_UNIT_SYSTEM_BATTERY,
            hgar.FAILURE_TYPE_WRONG,  # battery OFF/STUCK are served (test_failure_injection_faults)
            0,
            hgar.MAV_RESULT_UNSUPPORTED,
            0,
        ),
        (hgar.FAILURE_UNIT_SENSOR_GPS, math.nan, 0, hgar.MAV_RESULT_DENIED, 0),
    ],
)
def test_motor_failure_maps_to_sim_mot_fail(unit, ftype, instance, result, param_value):
    rig = Rig()
    rig.vehicle.registry.set("SYS_FAILURE_EN", 1)
    rig.run(0.1)
    assert _ack(rig.send(rig.gcs.command_long(INJECT, unit, ftype, instance)), INJECT) == result
    assert rig.vehicle.registry["SIM_MOT_FAIL"] == param_value


def test_do_land_start_continues_the_mission_from_its_landing_or_is_refused():
    rig = Rig()
    rig.run(0.5)
    replies = rig.send(rig.gcs.command_long(hgar.MAV_CMD_DO_LAND_START))
    assert _ack(replies, hgar.MAV_CMD_DO_LAND_START) == hgar.MAV_RESULT_DENIED
    assert "No landing in the mission; use Land mode" in texts(replies)
    fw = rig.vehicle.firmware
    plan = (
        MissionItem(0, K.TAKEOFF, (0.0, 0.0, -2.0)),
        MissionItem(1, K.WAYPOINT, (5.0, 0.0, -2.0)),
        MissionItem(2, K.LAND),
    )
    assert fw.handle_command(UploadPlan(MissionType.MISSION, plan)).ok
    rig.send(rig.gcs.command_long(ARM, 1))
    rig.send(rig.gcs.command_long(hgar.MAV_CMD_NAV_TAKEOFF, *[math.nan] * 7))
    rig.run(6.0)
    assert fw.snapshot().pos_ned_m[2] < -1.0  # flying
    replies = rig.send(rig.gcs.command_long(hgar.MAV_CMD_DO_LAND_START))
    assert _ack(replies, hgar.MAV_CMD_DO_LAND_START) == hgar.MAV_RESULT_ACCEPTED
    after = rig.run(0.1)
    snap = fw.snapshot()
    assert (snap.mode, snap.mission_current_seq) == (ModeId.MISSION, 2), texts(replies + after)


def test_common_refusals_fit_one_statustext():
    """Refusal texts of at most 50 characters go out as one STATUSTEXT (id 0): older clients
    show the chunks of a longer one as separate messages."""
    rig = Rig(configuration="ground")
    rig.run(0.5)
    g = rig.gcs
    frames = [
        g.command_long(hgar.MAV_CMD_NAV_TAKEOFF, *[math.nan] * 7),  # folded
        g.command_long(hgar.MAV_CMD_DO_SET_MODE, 0, 3),  # no custom-mode flag
        g.command_long(hgar.MAV_CMD_DO_SET_MODE, 216, 3),
        g.command_long(hgar.MAV_CMD_DO_SET_MODE, 1, 4, 6),  # Land
        g.command_long(ARM, 1),  # arming in Land mode
        g.command_long(INJECT, hgar.FAILURE_UNIT_SENSOR_GPS, 1, 0),
        g.command_long(hgar.MAV_CMD_DO_LAND_START),
        g.command_long(hgar.MAV_CMD_DO_CHANGE_ALTITUDE, 5, 2),  # frame 2: unsupported
        g.command_long(hgar.MAV_CMD_SET_MESSAGE_INTERVAL, 30, -7),
        g.pack(hgar.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", 5000.0, 9)),
        g.pack(hgar.MAVLink_param_set_message(1, 1, b"NO_SUCH_PARAMETR", 1.0, 9)),
    ]
    statustexts = []
    for frame in frames:
        statustexts += of_type(rig.send(frame), "STATUSTEXT")
        statustexts += of_type(rig.run(0.05), "STATUSTEXT")
    assert len(statustexts) >= len(frames) - 1, [m.text for m in statustexts]
    too_long = [m.text for m in statustexts if m.id != 0]
    assert too_long == []
