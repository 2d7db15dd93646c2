"""Test helpers for the MAVLink endpoint: a recording fake firmware facade and a fake GCS.

``FakeFacade`` implements exactly the facade surface the endpoint uses (params, handle_command,
snapshot, drain_events), records every command, answers from a per-type result table and keeps
the uploaded plans in its snapshot, so protocol tests need no firmware. ``Gcs`` packs frames as a
ground station would (its own pymavlink MAVLink object, sysid 255 / compid 190 by default) and
decodes the endpoint's replies, checking CRC (and signatures when it has the key).
"""

from __future__ import annotations

import hashlib
import struct
from collections.abc import Callable, Iterable
from typing import Any

from hgar_fc.firmware.types import (
    Command,
    CommandResult,
    Configuration,
    Event,
    GeoOrigin,
    Health,
    LandedState,
    ModeId,
    PayloadSource,
    Result,
    TelemetrySnapshot,
    UploadPlan,
)
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import EndpointConfig, MavlinkEndpoint
from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.mavlink.streams import MESSAGES
from hgar_fc.params import ParamDef, ParamRegistry, ParamType

COMMAND_CANCEL_CRC_EXTRA = 14
"""CRC extra of COMMAND_CANCEL in upstream common.xml (computed with pymavlink's mavparse)."""

ORIGIN = GeoOrigin(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)

TEST_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("TST_INT", ParamType.INT32, 5, 0, 100, "", "integer under test"),
    ParamDef("TST_REAL", ParamType.REAL32, 1.5, -10.0, 10.0, "m", "real under test"),
    ParamDef("TST_NEG", ParamType.INT32, -1, -100, 100, "", "negative integer (NaN bits)"),
    ParamDef(
        "TST_CHOICE", ParamType.INT32, 0, 0, 2, "", "enumerated", choices=((0, "a"), (2, "b"))
    ),
    ParamDef("MIS_TAKEOFF_ALT", ParamType.REAL32, 2.5, 0.5, 100.0, "m", "takeoff altitude"),
)


def make_registry(extra: Iterable[ParamDef] = ()) -> ParamRegistry:
    return ParamRegistry((*TEST_PARAMS, *LINK_PARAMS, *extra))


def make_snapshot(**overrides: Any) -> TelemetrySnapshot:
    """A plausible snapshot of a vehicle hovering 10 m north-east of home."""
    values: dict[str, Any] = dict(
        t_us=0,
        armed=False,
        mode=ModeId.POSITION,
        configuration=Configuration.AIR,
        landed_state=LandedState.ON_GROUND,
        pos_ned_m=(10.0, 5.0, -3.0),
        vel_ned_m_s=(1.0, -0.5, -0.2),
        euler_rad=(0.05, -0.02, 3.0),
        quat_wxyz=(1.0, 0.0, 0.0, 0.0),
        omega_frd_rad_s=(0.01, 0.02, 0.03),
        origin=ORIGIN,
        home_ned_m=(0.0, 0.0, 0.0),
        home_yaw_rad=0.0,
        gps_lat_deg=47.3978,
        gps_lon_deg=8.5456,
        gps_alt_amsl_m=491.0,
        gps_vel_ned_m_s=(1.0, -0.5, -0.2),
        gps_fix_type=3,
        gps_satellites=12,
        gps_eph_m=0.8,
        gps_epv_m=1.2,
        baro_pressure_pa=95000.0,
        baro_temperature_c=20.0,
        battery_voltage_v=24.6,
        battery_current_a=12.5,
        battery_consumed_ah=0.3,
        battery_remaining_frac=0.87,
        rotor_omega_rad_s=(100.0, 101.0, 102.0, 103.0),
        rotor_omega_cmd_rad_s=(100.0, 101.0, 102.0, 103.0),
        throttle_frac=0.5,
        arm_angle_rad=(0.0, 0.1, 0.2, 0.3),
        arm_rate_rad_s=(0.0, 0.0, 0.0, 0.0),
        arm_locked=(True, True, False, True),
        transform_phase=0,
        transform_phase_name="IDLE",
        transform_progress=0,
        payload_kg=0.1,
        payload_source=PayloadSource.COMMANDED,
        cg_frd_m=(0.03143, -0.00055, 0.00095),
        gripper_closed=False,
        gripper_force_n=0.0,
        health=Health(),
        prearm_ok=True,
        prearm_reason=None,
        mission_current_seq=0,
        mission_count=0,
        mission_active=False,
        mission_finished=False,
        target_pos_ned_m=None,
        failsafe_active=None,
        plans={},
    )
    values.update(overrides)
    return TelemetrySnapshot(**values)


ResultRule = CommandResult | Callable[[Command], CommandResult]


class FakeFacade:
    """Recording stand-in for ``hgar_fc.firmware.Firmware`` (the endpoint's facade)."""

    def __init__(self, registry: ParamRegistry | None = None) -> None:
        self.params = registry if registry is not None else make_registry()
        self.commands: list[Command] = []
        self.results: dict[type, ResultRule] = {}
        self.events: list[Event] = []
        self.snap = make_snapshot()
        self.snapshot_calls = 0

    def handle_command(self, cmd: Command) -> CommandResult:
        self.commands.append(cmd)
        rule = self.results.get(type(cmd), CommandResult(Result.ACCEPTED))
        result = rule(cmd) if callable(rule) else rule
        if isinstance(cmd, UploadPlan) and result.result is Result.ACCEPTED:
            plans = dict(self.snap.plans)
            plans[cmd.mission_type] = cmd.items
            self.snap = self.snap._replace(plans=plans)
        return result

    def snapshot(self) -> TelemetrySnapshot:
        self.snapshot_calls += 1
        return self.snap

    def drain_events(self) -> list[Event]:
        out, self.events = self.events, []
        return out

    def of_type(self, kind: type) -> list[Any]:
        return [c for c in self.commands if isinstance(c, kind)]


class Gcs:
    """A ground station: packs frames addressed to the vehicle and decodes the replies."""

    def __init__(
        self, sysid: int = 255, compid: int = 190, key: bytes | None = None, sign: bool = False
    ) -> None:
        """``key``: verify the vehicle's signatures; ``sign``: also sign what this GCS sends."""
        self.mav = hgar.MAVLink(None, sysid, compid)
        self.rx = hgar.MAVLink(None, 254, 1)
        if key is not None:
            self.rx.signing.secret_key = key
            self.rx.signing.allow_unsigned_callback = lambda _m, _i: False
            if sign:
                self.mav.signing.secret_key = key
                self.mav.signing.sign_outgoing = True

    def pack(self, msg: Any) -> bytes:
        data = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        return data

    def command_cancel(self, command: int, target: tuple[int, int] = (1, 1)) -> bytes:
        """COMMAND_CANCEL (id 80), which the dialect lacks: framed by hand (CRC extra 14)."""
        payload = struct.pack("<HBB", command, *target).rstrip(b"\x00") or b"\x00"
        signing = self.mav.signing
        iflags = 1 if signing.sign_outgoing else 0
        head = bytes((0xFD, len(payload), iflags, 0, self.mav.seq, self.mav.srcSystem)) + bytes(
            (self.mav.srcComponent, 80, 0, 0)
        )
        crc = hgar.x25crc(head[1:] + payload)
        crc.accumulate(bytes((COMMAND_CANCEL_CRC_EXTRA,)))
        frame = head + payload + struct.pack("<H", crc.crc)
        if iflags:
            frame += struct.pack("<BQ", signing.link_id, signing.timestamp)[:7]
            frame += hashlib.sha256(signing.secret_key + frame).digest()[:6]
            signing.timestamp += 1
        self.mav.seq = (self.mav.seq + 1) % 256
        return frame

    def decode(self, frames: Iterable[bytes]) -> list[Any]:
        """Decode frames one by one; a frame that fails CRC or signature raises."""
        out = []
        for f in frames:
            out.append(self.rx.decode(bytearray(f)))
        return out

    def command_long(
        self, command: int, *params: float, target: tuple[int, int] = (1, 1), confirmation: int = 0
    ) -> bytes:
        p = [*params, *([0.0] * (7 - len(params)))]
        return self.pack(
            hgar.MAVLink_command_long_message(target[0], target[1], command, confirmation, *p)
        )

    def command_int(
        self,
        command: int,
        frame: int,
        p1: float = 0.0,
        p2: float = 0.0,
        p3: float = 0.0,
        p4: float = 0.0,
        x: int = 0,
        y: int = 0,
        z: float = 0.0,
        target: tuple[int, int] = (1, 1),
    ) -> bytes:
        return self.pack(
            hgar.MAVLink_command_int_message(
                target[0], target[1], frame, command, 0, 0, p1, p2, p3, p4, x, y, z
            )
        )

    def heartbeat(self, mav_type: int = hgar.MAV_TYPE_GCS) -> bytes:
        return self.pack(
            hgar.MAVLink_heartbeat_message(mav_type, hgar.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
        )


def endpoint(facade: FakeFacade | None = None, **config: Any) -> tuple[MavlinkEndpoint, FakeFacade]:
    fw = facade if facade is not None else FakeFacade()
    return MavlinkEndpoint(fw, EndpointConfig(**config)), fw


def exchange(
    ep: MavlinkEndpoint, gcs: Gcs, frames: Iterable[bytes], t_us: int, link: object = "default"
) -> list[Any]:
    """Feed ``frames`` at ``t_us`` and return the decoded replies of the same pump."""
    for f in frames:
        ep.receive(f, t_us, link)
    return gcs.decode(ep.pump(t_us, link))


def of_type(msgs: Iterable[Any], name: str) -> list[Any]:
    return [m for m in msgs if m.get_type() == name]


def texts(msgs: Iterable[Any]) -> list[str]:
    """STATUSTEXT texts, chunked ones (same non-zero id) joined in chunk order."""
    out: list[str] = []
    chunks: dict[int, list[tuple[int, str]]] = {}
    for m in of_type(msgs, "STATUSTEXT"):
        if m.id == 0:
            out.append(m.text)
        else:
            if m.id not in chunks:
                chunks[m.id] = []
                out.append(f"<chunked {m.id}>")
            chunks[m.id].append((m.chunk_seq, m.text))
    return [
        "".join(t for _, t in sorted(chunks[int(x[9:-1])])) if x.startswith("<chunked ") else x
        for x in out
    ]


def quiet_setup() -> tuple[MavlinkEndpoint, Any, Gcs]:
    """A fresh endpoint and firmware double, a ground station, every default stream off and no
    command recorded yet: what a protocol test that looks only at replies starts from."""
    ep, fw = endpoint()
    gcs = Gcs()
    quiet_streams(ep, gcs)
    fw.commands.clear()
    return ep, fw, gcs


def quiet_streams(ep: MavlinkEndpoint, gcs: Gcs, t_us: int = 0, link: object = "default") -> None:
    """Switch every default stream off on ``link`` so protocol tests see only replies."""
    for m in MESSAGES:
        if m.rate is not None:
            ep.receive(
                gcs.command_long(hgar.MAV_CMD_SET_MESSAGE_INTERVAL, m.msg_id, -1), t_us, link
            )
    ep.pump(t_us, link)
