"""The composition root in-process (``hgar_fc.app.Emulator``) on real loopback sockets: a command
is handled and answered in the tick it arrives, frames are packed into bounded datagrams, the
learned-peer table stays bounded, and the parameter file / --gains / --payload precedence."""

from __future__ import annotations

import socket

import pytest

from hgar_fc.airframe import PAPER
from hgar_fc.app import DATAGRAM_MAX_BYTES, Emulator, EmulatorConfig, Home
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.framing import split_frames
from hgar_fc.mavlink.transport import MAX_LEARNED_LINKS, Address
from tests.e2e.conftest import INSTANCES

ARRIVAL_GUARD_S = 60.0
"""Hang guard of a datagram's arrival on loopback (there at once; only a stuck test waits)."""

pytestmark = pytest.mark.e2e


@pytest.fixture
def peer():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)
    yield s
    s.close()


def _emulator(**kw) -> Emulator:
    kw.setdefault("sensors", "ideal")  # exact expected values (see conftest.start_vehicle)
    config = EmulatorConfig(instance=INSTANCES.take(), lockstep=True, default_targets=False, **kw)
    return Emulator(config)


def _drain(sock: socket.socket) -> list[bytes]:
    out = []
    while True:
        try:
            out.append(sock.recv(65535))
        except BlockingIOError:
            return out


def _frames(datagrams: list[bytes]) -> list:
    mav = hgar.MAVLink(None)
    return [m for d in datagrams for m in (mav.parse_buffer(d) or ())]


def test_command_is_handled_and_acked_in_the_tick_it_arrives(peer) -> None:
    with _emulator() as emu:
        emu.scheduler.run_lockstep(ticks=20)
        gcs = Address(*emu.transport.local_addresses()["gcs"])
        mav = hgar.MAVLink(None, 255, 190)
        arm = hgar.MAVLink_command_long_message(
            emu.sysid, 1, hgar.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
        )
        peer.sendto(arm.pack(mav), gcs)
        _drain(peer)
        assert emu.transport.wait(ARRIVAL_GUARD_S)
        emu.scheduler.tick()
        acks = [m for m in _frames(_drain(peer)) if m.get_type() == "COMMAND_ACK"]
        assert [(a.command, a.result) for a in acks] == [
            (hgar.MAV_CMD_COMPONENT_ARM_DISARM, hgar.MAV_RESULT_ACCEPTED)
        ]
        assert emu.vehicle.firmware.status.armed


def test_frames_are_packed_into_bounded_datagrams(peer) -> None:
    port = peer.getsockname()[1]
    with _emulator(out=(Address("127.0.0.1", port),)) as emu:
        emu.scheduler.run_lockstep(ticks=1000)
        datagrams = _drain(peer)
    assert datagrams
    counts = []
    for d in datagrams:
        assert len(d) <= DATAGRAM_MAX_BYTES
        frames, used, skipped = split_frames(bytearray(d))
        assert used == len(d) and skipped == 0  # whole frames only
        counts.append(len(frames))
    assert max(counts) > 1  # several frames share a datagram
    names = {m.get_type() for m in _frames(datagrams)}
    assert {"HEARTBEAT", "ATTITUDE", "HGAR_STATUS", "SYS_STATUS"} <= names


def test_learned_peers_stay_bounded() -> None:
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(MAX_LEARNED_LINKS + 4)]
    try:
        with _emulator() as emu:
            configured = len(emu.links)
            gcs = Address(*emu.transport.local_addresses()["gcs"])
            mav = hgar.MAVLink(None, 255, 190)
            hb = hgar.MAVLink_heartbeat_message(hgar.MAV_TYPE_GCS, 8, 0, 0, 4, 3).pack(mav)
            for s in socks:
                s.bind(("127.0.0.1", 0))
                s.sendto(hb, gcs)
            emu.scheduler.run_lockstep(ticks=2000)  # includes the 1 Hz link reconciliation
            assert len(emu.links) == configured + MAX_LEARNED_LINKS
            assert len(emu.endpoint.links()) == len(emu.links)
    finally:
        for s in socks:
            s.close()


def test_parameter_file_gains_and_payload_precedence(tmp_path) -> None:
    path = tmp_path / "p.params"
    path.write_text("HGAR_ROLL_KP 9.5\nSIM_PAYLOAD_KG 0.05\nMIS_TAKEOFF_ALT 4\n")
    with _emulator(params_file=path) as emu:
        assert emu.registry["HGAR_ROLL_KP"] == 9.5  # tuned gains in the file win over a preset
        assert emu.registry["SIM_PAYLOAD_KG"] == pytest.approx(0.05)
        assert emu.vehicle.state.payload_kg == pytest.approx(0.05)
    with _emulator(params_file=path, gains="paper", payload_kg=0.2) as emu:
        assert emu.registry["HGAR_ROLL_KP"] == PAPER.gains.roll.kp
        assert emu.registry["SIM_PAYLOAD_KG"] == pytest.approx(0.2)
        assert emu.registry["MIS_TAKEOFF_ALT"] == 4.0
    with pytest.raises(ValueError, match="SIM_PAYLOAD_KG"):
        _emulator(payload_kg=0.3)


def test_home_heading_is_the_initial_plant_yaw() -> None:
    with _emulator(home=Home(10.0, 20.0, 50.0, -135.0), configuration="ground") as emu:
        yaw = emu.vehicle.state.euler_rad[2]
        assert yaw == pytest.approx(-2.356194490192345, abs=1e-9)
        assert emu.vehicle.state.arm_angle_rad[0] > 1.0  # folded
        assert emu.vehicle.firmware.origin.lat_deg == 10.0


def test_close_saves_parameters_once(tmp_path) -> None:
    path = tmp_path / "saved.params"
    emu = _emulator(params_save=path)
    emu.registry.set("MIS_TAKEOFF_ALT", 7.0)
    assert emu.close() == []
    assert "MIS_TAKEOFF_ALT  7.0" in path.read_text()
    path.unlink()
    assert emu.close() == []
    assert not path.exists()


def test_tlog_holds_only_frames_the_endpoint_accepted(peer, tmp_path) -> None:
    """A CRC-corrupted frame and an unsigned command (the vehicle signs) reach the socket but never
    the log; the GCS heartbeat (accepted unsigned, MAVLink 2 signing rules) does."""
    path = tmp_path / "signed.tlog"
    key = bytes(range(32))
    emu = _emulator(tlog=path, signing_key=key, epoch_unix_us=1_767_225_600_000_000)
    with emu:
        emu.scheduler.run_lockstep(ticks=10)
        gcs = Address(*emu.transport.local_addresses()["gcs"])
        mav = hgar.MAVLink(None, 255, 190)
        arm = hgar.MAVLink_command_long_message(
            emu.sysid, 1, hgar.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
        ).pack(mav)
        corrupted = bytearray(arm)
        corrupted[14] ^= 0x01
        heartbeat = hgar.MAVLink_heartbeat_message(hgar.MAV_TYPE_GCS, 8, 0, 0, 4, 3).pack(mav)
        peer.sendto(bytes(arm) + bytes(corrupted) + heartbeat, gcs)
        assert emu.transport.wait(ARRIVAL_GUARD_S)
        emu.scheduler.run_lockstep(ticks=5)
        assert not emu.vehicle.firmware.status.armed
    data = path.read_bytes()
    from_gcs, i = [], 0
    while i < len(data):
        frame_start = i + 8
        size = 12 + data[frame_start + 1] + (13 if data[frame_start + 2] & 0x01 else 0)
        frame = data[frame_start : frame_start + size]
        if frame[5] == 255:
            from_gcs.append(frame)
        i = frame_start + size
    assert from_gcs == [heartbeat]


@pytest.mark.parametrize(("speedup", "executed"), [(1.0, 2), (4.0, 1)])
def test_the_resend_window_is_wall_time_at_the_requested_speed(peer, speedup, executed) -> None:
    """Clients resend on their wall clocks. The same ARM again 3 s of vehicle time after the
    first is 3 s of the client's time at x1 (beyond the 1.5 s window: a new command) but 0.75 s
    at x4 (a resend, answered and not executed again). Ticks are stepped, not paced."""
    config = EmulatorConfig(
        instance=INSTANCES.take(), speedup=speedup, default_targets=False, sensors="ideal"
    )
    with Emulator(config) as emu:
        emu.scheduler.run_lockstep(ticks=20)
        gcs = Address(*emu.transport.local_addresses()["gcs"])
        mav = hgar.MAVLink(None, 255, 190)
        for _ in range(2):
            arm = hgar.MAVLink_command_long_message(
                emu.sysid, 1, hgar.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
            )
            peer.sendto(arm.pack(mav), gcs)  # a new sequence number: no network duplicate
            assert emu.transport.wait(ARRIVAL_GUARD_S)
            emu.mark_readable()
            emu.scheduler.tick()
            emu.scheduler.run_lockstep(ticks=3000)
        acks = [m for m in _frames(_drain(peer)) if m.get_type() == "COMMAND_ACK"]
        assert [a.result for a in acks] == [hgar.MAV_RESULT_ACCEPTED] * 2
        assert emu.endpoint.stats.commands_executed == executed
        assert emu.endpoint.stats.command_repeats == 2 - executed
