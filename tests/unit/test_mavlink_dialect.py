"""The HGAR dialect: generated module in sync with the XML, ids clash-free, re-declared standard
messages identical to upstream, MAVLink 2 frames with byte-level checks (docs/mavlink.md 5, 8)."""

from __future__ import annotations

import importlib.util
import json
import os
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from pymavlink.generator import mavparse

from hgar_fc.firmware.types import Configuration, PayloadSource
from hgar_fc.mavlink.dialect import XML_PATH, hgar

ROOT = Path(__file__).resolve().parents[2]
PYMAVLINK_V20 = Path(mavparse.__file__).resolve().parents[1] / "dialects" / "v20"

# Upstream CRC extras and payload lengths of the standard messages hgar.xml re-declares.
# Source: mavlink/mavlink message_definitions/v1.0/common.xml (COMMAND_CANCEL 80, ESC_INFO 290,
# ESC_STATUS 291) and minimal.xml (PROTOCOL_VERSION 300), the definitions QGC and MAVSDK compile
# in; the values are the generated C headers' MAVLINK_MSG_ID_<NAME>_CRC and _LEN (COMMAND_CANCEL
# 14/4, ESC_INFO 251/46, ESC_STATUS 10/57, PROTOCOL_VERSION 217/22).
UPSTREAM = {
    "COMMAND_CANCEL": (80, 14, 4),
    "ESC_INFO": (290, 251, 46),
    "ESC_STATUS": (291, 10, 57),
    "PROTOCOL_VERSION": (300, 217, 22),
    "COMPONENT_INFORMATION": (395, 0, 212),
    "COMPONENT_METADATA": (397, 182, 108),
}
HGAR_MESSAGES = {"HGAR_STATUS"}
HGAR_COMMANDS = {"MAV_CMD_HGAR_TRANSFORM", "MAV_CMD_HGAR_SET_PAYLOAD"}
MAV_CMD_USER_RANGE = range(31000, 31015)


def _parse_tree(name: str) -> list[mavparse.MAVXML]:
    """Parse a pymavlink XML and everything it includes."""
    seen: set[str] = set()
    todo = [name]
    out = []
    while todo:
        file = todo.pop()
        if file in seen:
            continue
        seen.add(file)
        xml = mavparse.MAVXML(str(PYMAVLINK_V20 / file), mavparse.PROTOCOL_2_0)
        out.append(xml)
        todo.extend(xml.include)
    return out


@pytest.fixture(scope="module")
def all_xml() -> tuple[dict[int, tuple[str, int]], dict[int, str], set[str]]:
    """Message ids -> (name, crc extra), MAV_CMD values -> name, message names of all.xml."""
    messages: dict[int, tuple[str, int]] = {}
    commands: dict[int, str] = {}
    for xml in _parse_tree("all.xml"):
        for msg in xml.message:
            messages[msg.id] = (msg.name, msg.crc_extra)
        for enum in xml.enum:
            if enum.name == "MAV_CMD":
                commands.update({e.value: e.name for e in enum.entry})
    return messages, commands, {name for name, _ in messages.values()}


@pytest.fixture(scope="module")
def gen_dialect():
    spec = importlib.util.spec_from_file_location("gen_dialect", ROOT / "tools" / "gen_dialect.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ----------------------------------------------------------------------------- drift


def test_committed_module_matches_xml() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "gen_dialect.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr


def test_check_detects_drift(gen_dialect, tmp_path: Path, monkeypatch) -> None:
    stale = tmp_path / "hgar.py"
    stale.write_text(hgar.__doc__ or "stale")
    monkeypatch.setattr(gen_dialect, "MODULE_PATH", stale)
    monkeypatch.setattr(gen_dialect, "ROOT", tmp_path)
    assert gen_dialect.main(["--check"]) == 1


def test_generation_follows_the_xml(gen_dialect, tmp_path: Path) -> None:
    edited = tmp_path / "hgar.xml"
    edited.write_text(XML_PATH.read_text().replace('name="gripper_closed"', 'name="gripper_open"'))
    text = gen_dialect.generate(edited)
    assert "gripper_open" in text and "gripper_closed" not in text


# ----------------------------------------------------------------------------- ids


def test_hgar_ids_clash_with_nothing_in_all_xml(all_xml) -> None:
    messages, commands, names = all_xml
    for name in HGAR_MESSAGES:
        cls = hgar.mavlink_map[getattr(hgar, f"MAVLINK_MSG_ID_{name}")]
        assert cls.id not in messages, f"{name} id {cls.id} used by {messages.get(cls.id)}"
        assert name not in names
    for name in HGAR_COMMANDS:
        value = getattr(hgar, name)
        assert value not in commands, f"{name} = {value} used by {commands.get(value)}"
        assert value not in MAV_CMD_USER_RANGE
        assert 0 < value <= 0xFFFF  # COMMAND_LONG.command is uint16


@pytest.mark.parametrize("name", sorted(UPSTREAM))
def test_redeclared_messages_equal_upstream(name: str, all_xml) -> None:
    msg_id, crc_extra, length = UPSTREAM[name]
    cls = hgar.mavlink_map[msg_id]
    assert cls.msgname == name
    assert cls.crc_extra == crc_extra
    assert cls.unpacker.size == length
    messages, _, _ = all_xml
    if msg_id in messages:  # a future pymavlink that has it must agree
        assert messages[msg_id] == (name, crc_extra)


def test_included_standard_messages_keep_their_crc(all_xml) -> None:
    """Including development.xml changes no standard definition (e.g. AVAILABLE_MODES 435)."""
    messages, _, _ = all_xml
    ours = {cls.id: (cls.msgname, cls.crc_extra) for cls in hgar.mavlink_map.values()}
    shared = set(ours) & set(messages)
    assert {435, 436, 437, 0, 33, 148} <= shared
    assert all(ours[i] == messages[i] for i in shared)
    assert set(ours) - set(messages) == {
        80,
        290,
        291,
        300,
        395,
        397,
        hgar.MAVLINK_MSG_ID_HGAR_STATUS,
    }


def test_enums_equal_firmware_values() -> None:
    wire = set(hgar.enums["HGAR_CONFIGURATION"]) - {hgar.HGAR_CONFIGURATION_ENUM_END}
    assert {c.value for c in Configuration} == wire
    assert hgar.HGAR_CONFIGURATION_GROUND == Configuration.GROUND
    assert hgar.HGAR_CONFIGURATION_AIR == Configuration.AIR
    assert hgar.HGAR_CONFIGURATION_TRANSFORMING_TO_GROUND == Configuration.TO_GROUND
    assert hgar.HGAR_CONFIGURATION_TRANSFORMING_TO_AIR == Configuration.TO_AIR
    assert hgar.HGAR_PAYLOAD_SOURCE_COMMANDED == PayloadSource.COMMANDED
    assert hgar.HGAR_PAYLOAD_SOURCE_GRIPPER == PayloadSource.GRIPPER
    assert hgar.HGAR_PAYLOAD_SOURCE_ESTIMATED == PayloadSource.ESTIMATED
    assert [hgar.enums["HGAR_TRANSFORM_PHASE"][i].name for i in range(11)] == [
        f"HGAR_TRANSFORM_PHASE_{p}"
        for p in "IDLE SPIN_UP UNLOCK MOVE SEAT LOCK STOP PARK UNPARK DONE FAULT".split()
    ]
    assert [hgar.enums["HGAR_ARM_LOCK"][1 << i].name for i in range(4)] == [
        f"HGAR_ARM_LOCK_ARM{i + 1}" for i in range(4)
    ]


def test_every_quantity_field_has_units() -> None:
    root = ET.parse(XML_PATH).getroot()
    status = next(m for m in root.iter("message") if m.get("name") == "HGAR_STATUS")
    for field in status.iter("field"):
        if field.get("enum") is None and field.get("name") != "gripper_closed":
            assert field.get("units"), f"HGAR_STATUS.{field.get('name')} has no units"
    payload = next(e for e in root.iter("entry") if e.get("name") == "MAV_CMD_HGAR_SET_PAYLOAD")
    assert payload.find("param[@index='1']").get("units") == "kg"


def test_commands_are_mission_items_without_location() -> None:
    root = ET.parse(XML_PATH).getroot()
    for name in HGAR_COMMANDS:
        entry = next(e for e in root.iter("entry") if e.get("name") == name)
        assert entry.get("hasLocation") == "false" and entry.get("isDestination") == "false"


# ----------------------------------------------------------------------------- frames


def _mav() -> hgar.MAVLink:
    return hgar.MAVLink(None, srcSystem=1, srcComponent=1)


def _decode(frame: bytes) -> hgar.MAVLink_message:
    parser = _mav()
    msgs = parser.parse_buffer(frame)
    assert msgs is not None and len(msgs) == 1
    return msgs[0]


def test_hgar_status_round_trip_and_bytes() -> None:
    sent = hgar.MAVLink_hgar_status_message(
        time_boot_ms=123456,
        configuration=hgar.HGAR_CONFIGURATION_TRANSFORMING_TO_GROUND,
        transform_phase=hgar.HGAR_TRANSFORM_PHASE_MOVE,
        transform_progress=42,
        arm_angle=[0.5, 0.25, 0.5, 0.0],
        arm_rate=[0.125, 0.0, -0.125, 0.0],
        arm_lock=0b1010,
        rotor_speed=[60.0, 0.0, 61.5, 0.0],
        payload=0.125,
        payload_source=hgar.HGAR_PAYLOAD_SOURCE_GRIPPER,
        cg_offset=[0.03125, -0.0005, 0.001],
        gripper_closed=1,
    )
    frame = sent.pack(_mav())
    # MAVLink 2 header: STX 0xFD, len, incompat, compat, seq, sysid, compid, msgid (3 bytes LE).
    assert frame[0] == 0xFD
    assert frame[1] == 74  # 4 + 3*16 + 4 + 12 bytes of floats/uint32 + 6 uint8 (last one is 1)
    assert frame[5:7] == bytes([1, 1])
    assert int.from_bytes(frame[7:10], "little") == 44700
    assert len(frame) == 10 + 74 + 2
    # wire order sorts by type size: time_boot_ms first, then the float arrays.
    assert struct.unpack_from("<I4f", frame, 10) == (123456, 0.5, 0.25, 0.5, 0.0)
    got = _decode(frame)
    assert got.get_type() == "HGAR_STATUS"
    assert got.configuration == 3 and got.transform_phase == 3 and got.transform_progress == 42
    assert got.arm_lock == 0b1010 and got.payload_source == 1 and got.gripper_closed == 1
    assert got.arm_angle == [0.5, 0.25, 0.5, 0.0] and got.arm_rate == [0.125, 0.0, -0.125, 0.0]
    assert got.rotor_speed == [60.0, 0.0, 61.5, 0.0] and got.payload == 0.125
    assert got.cg_offset == pytest.approx([0.03125, -0.0005, 0.001], rel=1e-7)


def test_corrupted_frame_is_rejected() -> None:
    sent = hgar.MAVLink_hgar_status_message(1, 2, 0, 100, [0.0] * 4, [0.0] * 4, 15, [0.0] * 4,
                                            0.0, 0, [0.0] * 3, 0)  # fmt: skip
    frame = bytearray(sent.pack(_mav()))
    frame[12] ^= 0xFF
    parser = _mav()
    parser.robust_parsing = True
    msgs = parser.parse_buffer(bytes(frame)) or []
    assert all(m.get_type() == "BAD_DATA" for m in msgs)


@pytest.mark.parametrize(
    ("command", "param1"),
    [("MAV_CMD_HGAR_TRANSFORM", 1.0), ("MAV_CMD_HGAR_TRANSFORM", 2.0),
     ("MAV_CMD_HGAR_SET_PAYLOAD", 0.2)],
)  # fmt: skip
def test_commands_round_trip(command: str, param1: float) -> None:
    value = getattr(hgar, command)
    long_frame = hgar.MAVLink_command_long_message(1, 1, value, 0, param1, 0, 0, 0, 0, 0, 0).pack(
        _mav()
    )
    got = _decode(long_frame)
    assert long_frame[0] == 0xFD and got.command == value
    assert got.param1 == pytest.approx(param1, rel=1e-7)
    item = hgar.MAVLink_mission_item_int_message(
        1, 1, 3, hgar.MAV_FRAME_MISSION, value, 0, 1, param1, 0, 0, 0, 0, 0, 0.0, 0
    ).pack(_mav())
    got = _decode(item)
    assert got.command == value and got.seq == 3 and got.frame == hgar.MAV_FRAME_MISSION
    assert hgar.enums["MAV_CMD"][value].name == command


def test_frames_are_mavlink2() -> None:
    assert hgar.WIRE_PROTOCOL_VERSION == "2.0"
    heartbeat = hgar.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(_mav())
    assert heartbeat[0] == 0xFD
    assert _decode(heartbeat).mavlink_version == 3


# ----------------------------------------------------------------------------- tools


def test_qgc_actions_file_sends_the_transform_command() -> None:
    # QGC's MavlinkActionManager: fileType "MavlinkActions", version 1, actions with label,
    # description and mavCmd required, compId and param1..7 optional numbers.
    doc = json.loads((ROOT / "tools" / "qgc" / "hgar_actions.json").read_text())
    assert doc["fileType"] == "MavlinkActions" and doc["version"] == 1
    actions = {a["label"]: a for a in doc["actions"]}
    assert set(actions) == {"Fold for driving", "Unfold for flight"}
    for action, target in zip(
        actions.values(), (hgar.HGAR_CONFIGURATION_GROUND, hgar.HGAR_CONFIGURATION_AIR), strict=True
    ):
        assert action["mavCmd"] == hgar.MAV_CMD_HGAR_TRANSFORM
        assert action["param1"] == target and action["compId"] == 1
        assert isinstance(action["description"], str) and action["description"]
        assert set(action) <= {"label", "description", "mavCmd", "compId"} | {
            f"param{i}" for i in range(1, 8)
        }


MAVUTIL_SCRIPT = """
import os, struct, sys
import ground_station.client  # importing the client registers nothing
assert "pymavlink.dialects.v20.hgar" not in sys.modules and "MAVLINK20" not in os.environ
from hgar_fc.dialect import use_hgar_dialect
mavutil = use_hgar_dialect()
from hgar_fc.mavlink.dialect import hgar
assert mavutil.mavlink is hgar and hgar.WIRE_PROTOCOL_VERSION == "2.0"
assert "MAVLINK20" not in os.environ  # registered, not switched through the environment
msg = hgar.MAVLink_hgar_status_message(7, 1, 7, 55, [1.0] * 4, [0.0] * 4, 5, [0.0] * 4, 0.25, 2,
                                       [0.0] * 3, 0)
frame = msg.pack(hgar.MAVLink(None, 1, 1))
with open(sys.argv[1], "wb") as f:
    f.write(struct.pack(">Q", 1_000_000) + frame)
log = mavutil.mavlink_connection(sys.argv[1], dialect="hgar")
got = log.recv_match(blocking=False)
print(got.get_type(), got.transform_phase, got.payload_source, frame[0])
"""


def test_mavutil_setup_lets_mavutil_decode_hgar(tmp_path: Path) -> None:
    # In a subprocess: it registers the dialect and switches mavutil's global dialect.
    proc = subprocess.run(
        [sys.executable, "-c", MAVUTIL_SCRIPT, str(tmp_path / "hgar.tlog")],
        capture_output=True,
        text=True,
        timeout=60,
        env={k: v for k, v in os.environ.items() if k not in ("MAVLINK20", "MAVLINK_DIALECT")},
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["HGAR_STATUS", "7", "2", "253"]
