"""MAVLink FTP, component metadata and the log protocol through the sans-IO endpoint, byte by byte
(docs/mavlink.md 3.9-3.11). Payloads are built and read here with ``struct`` from the
specification's layout, never with the server's own packer; the parameter file is decoded by
MAVProxy's decoder and a decoder written here, the CRC by a bitwise CRC written here."""

from __future__ import annotations

import json
import os
import random
import struct
import zlib
from pathlib import Path

import pytest

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.endpoint import EndpointConfig, MavlinkEndpoint
from hgar_fc.mavlink.ftp import FtpMessage
from hgar_fc.mavlink.logs import LogDataMessage, LogStore
from hgar_fc.params import ParamType
from tests.unit.mavlink_helpers import FakeFacade, Gcs, of_type, quiet_streams, texts

HDR = struct.Struct("<HBBBBBBI")
ACK, NAK = 128, 129
OPEN, READ, LIST, TERM, RESET, CRC, BURST, NONE = 4, 5, 3, 1, 2, 14, 15, 0
E_FAIL, E_SESSION, E_NO_SESSIONS, E_EOF, E_UNKNOWN, E_PROTECTED, E_NOT_FOUND = 1, 4, 5, 6, 7, 9, 10
E_DATA_SIZE = 3


def _bitwise_crc(data: bytes, crc: int = 0) -> int:
    """PX4's crc32part written out bit by bit: reflected 0xEDB88320, no inversions."""
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ (0xEDB88320 if crc & 1 else 0)
    return crc


class Client:
    """An FTP client over the endpoint, one request at a time."""

    def __init__(self, ep: MavlinkEndpoint, gcs: Gcs, link: str = "default") -> None:
        self.ep, self.gcs, self.link = ep, gcs, link
        self.seq = 0
        self.t_us = 1_000

    def raw(self, payload: bytes) -> list[bytes]:
        """Send one FTP payload; the FTP payloads of the replies of the next pump."""
        msg = hgar.MAVLink_file_transfer_protocol_message(0, 1, 1, payload.ljust(251, b"\0"))
        self.ep.receive(self.gcs.pack(msg), self.t_us, self.link)
        out = self.gcs.decode(self.ep.pump(self.t_us, self.link))
        self.t_us += 1_000
        return [bytes(m.payload) for m in of_type(out, "FILE_TRANSFER_PROTOCOL")]

    def request(
        self, opcode: int, data: bytes = b"", session: int = 0, offset: int = 0, size=None
    ) -> tuple[tuple[int, ...], bytes]:
        self.seq += 1
        n = len(data) if size is None else size
        payload = HDR.pack(self.seq, session, opcode, n, 0, 0, 0, offset) + data
        (reply,) = self.raw(payload)
        head = HDR.unpack_from(reply)
        return head, reply[12 : 12 + head[3]]

    def read_all(self, path: str) -> bytes:
        head, data = self.request(OPEN, path.encode())
        assert head[2] == ACK, head
        session = head[1]
        (size,) = struct.unpack("<I", data)
        out = b""
        while True:
            head, data = self.request(READ, session=session, offset=len(out), size=239)
            if head[2] == NAK:
                assert data == bytes((E_EOF,))
                break
            assert head[7] == len(out)  # the reply carries the offset it answers
            out += data
        assert self.request(TERM, session=session)[0][2] == ACK
        assert len(out) == size
        return out


@pytest.fixture
def ftp(tmp_path: Path):
    fw = FakeFacade()
    ep = MavlinkEndpoint(fw, EndpointConfig(), logs=LogStore(tmp_path))
    gcs = Gcs()
    quiet_streams(ep, gcs)
    return Client(ep, gcs), fw, tmp_path


def test_header_layout_of_a_reply(ftp) -> None:
    client, _, _ = ftp
    request = HDR.pack(0x1234, 7, NONE, 0, 0, 0, 0, 0xA1B2C3D4)
    (reply,) = client.raw(request)
    assert len(reply) == 251
    # seq + 1 little-endian, session kept, ACK, size 0, req_opcode NONE, burst 0, pad, offset
    assert reply[:12] == bytes((0x35, 0x12, 7, ACK, 0, NONE, 0, 0, 0xD4, 0xC3, 0xB2, 0xA1))
    assert reply[12:] == bytes(239)


def test_bulk_messages_pack_to_the_bytes_pymavlink_packs() -> None:
    """The one-step packers of FILE_TRANSFER_PROTOCOL and LOG_DATA against pymavlink's own."""
    rng = random.Random(9)
    for i in range(50):
        payload = bytes(rng.randrange(256) for _ in range(251 if i % 2 else 17)).ljust(251, b"\0")
        data = bytes(rng.randrange(256) for _ in range(90 if i % 2 else 5)).ljust(90, b"\0")
        ours, theirs = hgar.MAVLink(None, 1, 1), hgar.MAVLink(None, 1, 1)
        for mav in (ours, theirs):
            mav.seq = i
        assert FtpMessage(0, 255, 190, payload).pack(ours) == (
            hgar.MAVLink_file_transfer_protocol_message(0, 255, 190, payload).pack(theirs)
        )
        assert LogDataMessage(7, 1000 * i, 90, data).pack(ours) == (
            hgar.MAVLink_log_data_message(7, 1000 * i, 90, data).pack(theirs)
        )


def test_list_root_and_param_directory(ftp) -> None:
    client, _, _ = ftp
    head, data = client.request(LIST, b"/")
    assert head[2] == ACK and head[4] == LIST
    assert data == b"D@PARAM\x00Dmetadata\x00Dlog\x00"
    head, data = client.request(LIST, b"@PARAM")
    name, size = data.rstrip(b"\0").split(b"\t")
    assert name == b"Fparam.pck"
    assert int(size) == len(client.read_all("@PARAM/param.pck"))
    # past the last entry: EOF
    head, data = client.request(LIST, b"/", offset=3)
    assert (head[2], data) == (NAK, bytes((E_EOF,)))


def _decode_pck(data: bytes) -> tuple[int, list[tuple[str, int, float, float | None]]]:
    """The packed format written out here (docs/mavlink.md 3.9): magic, [(name, type, value,
    default)]."""
    magic, num, total = struct.unpack_from("<HHH", data)
    assert num == total
    fmts = {1: "<b", 2: "<h", 3: "<i", 4: "<f"}
    out, pos, last = [], 6, ""
    while pos < len(data):
        ptype, plen = data[pos], data[pos + 1]
        flags, ptype = ptype >> 4, ptype & 0x0F
        name_len, common = (plen >> 4) + 1, plen & 0x0F
        name = last[:common] + data[pos + 2 : pos + 2 + name_len].decode()
        pos += 2 + name_len
        fmt = fmts[ptype]
        size = struct.calcsize(fmt)
        (value,) = struct.unpack_from(fmt, data, pos)
        pos += size
        default = None
        if flags & 1:
            (default,) = struct.unpack_from(fmt, data, pos)
            pos += size
        out.append((name, ptype, value, default))
        last = name
    assert len(out) == num
    return magic, out


def test_param_file_holds_the_parameter_table(ftp) -> None:
    client, fw, _ = ftp
    assert fw.params.set("TST_REAL", -2.25).ok
    assert fw.params.set("TST_NEG", -7).ok
    magic, entries = _decode_pck(client.read_all("@PARAM/param.pck"))
    assert magic == 0x671B
    assert [e[0] for e in entries] == [d.name for d, _ in fw.params.items()]
    for (name, ptype, value, default), (d, held) in zip(entries, fw.params.items(), strict=True):
        assert value == held, name
        assert default is None
        assert (ptype == 4) == (d.ptype is ParamType.REAL32), name
    magic, entries = _decode_pck(client.read_all("@PARAM/param.pck?withdefaults=1"))
    assert magic == 0x671C
    changed = {e[0]: e[3] for e in entries if e[3] is not None}
    assert changed == {"TST_REAL": 1.5, "TST_NEG": -1}


def test_param_file_reads_in_mavproxy_decoder(ftp) -> None:
    param_ftp = pytest.importorskip("MAVProxy.modules.lib.param_ftp")
    client, fw, _ = ftp
    data = client.read_all("@PARAM/param.pck?withdefaults=1")
    pdata = param_ftp.ftp_param_decode(data)
    assert pdata is not None
    got = {n.decode(): v for n, v, _ in pdata.params}
    assert got == {d.name: v for d, v in fw.params.items()}
    defaults = {n.decode(): v for n, v, _ in pdata.defaults}
    assert defaults == {d.name: d.default for d, _ in fw.params.items()}


def test_crc32_matches_a_bitwise_crc_of_the_bytes_read(ftp) -> None:
    client, _, _ = ftp
    for path in ("metadata/parameters.json", "@PARAM/param.pck"):
        data = client.read_all(path)
        head, reply = client.request(CRC, path.encode())
        assert head[2] == ACK and head[3] == 4
        (crc,) = struct.unpack("<I", reply)
        assert crc == _bitwise_crc(data)
        # zlib's CRC-32 is the same table with both inversions
        assert crc == zlib.crc32(data, 0xFFFFFFFF) ^ 0xFFFFFFFF
        assert crc != zlib.crc32(data)


@pytest.mark.parametrize(
    ("opcode", "data", "session", "size", "code"),
    [
        (OPEN, b"nope.txt", 0, None, E_NOT_FOUND),
        (OPEN, b"@PARAM", 0, None, E_NOT_FOUND),  # a directory
        (OPEN, b".." + b"/outside", 0, None, E_NOT_FOUND),  # leaves the root
        (LIST, b"@PARAM/param.pck", 0, None, E_NOT_FOUND),  # a file
        (LIST, b"log", 0, None, E_EOF),  # no logs yet
        (READ, b"", 9, 239, E_SESSION),
        (TERM, b"", 9, 0, E_SESSION),
        (BURST, b"", 9, 239, E_SESSION),
        (6, b"x.txt", 0, None, E_PROTECTED),  # CreateFile
        (7, b"abc", 0, None, E_PROTECTED),  # WriteFile
        (8, b"@PARAM/param.pck", 0, None, E_PROTECTED),  # RemoveFile
        (9, b"newdir", 0, None, E_PROTECTED),  # CreateDirectory
        (10, b"log", 0, None, E_PROTECTED),  # RemoveDirectory
        (11, b"x.txt", 0, None, E_PROTECTED),  # OpenFileWO
        (12, b"@PARAM/param.pck", 0, None, E_PROTECTED),  # TruncateFile
        (13, b"a\0b", 0, None, E_PROTECTED),  # Rename
        (16, b"/", 0, None, E_UNKNOWN),  # MAVProxy's ListDirectoryWithTime
        (99, b"", 0, None, E_UNKNOWN),
        (OPEN, b"", 0, 240, E_DATA_SIZE),
    ],
)
def test_nak_codes(ftp, opcode, data, session, size, code) -> None:
    client, _, _ = ftp
    head, reply = client.request(opcode, data, session=session, size=size)
    assert head[2] == NAK
    assert head[4] == opcode
    assert head[0] == client.seq + 1
    assert head[3] == 1 and reply == bytes((code,))


def test_sessions_run_out_and_come_back(ftp) -> None:
    client, _, _ = ftp
    sessions = []
    for _ in range(4):
        head, _ = client.request(OPEN, b"@PARAM/param.pck")
        assert head[2] == ACK
        sessions.append(head[1])
    assert len(set(sessions)) == 4
    head, reply = client.request(OPEN, b"@PARAM/param.pck")
    assert (head[2], reply) == (NAK, bytes((E_NO_SESSIONS,)))
    assert client.request(RESET)[0][2] == ACK
    assert client.request(READ, session=sessions[0], size=239)[1] == bytes((E_SESSION,))
    assert client.request(OPEN, b"@PARAM/param.pck")[0][2] == ACK


def test_open_returns_the_session_the_client_chose(ftp) -> None:
    client, _, _ = ftp
    head, _ = client.request(OPEN, b"@PARAM/param.pck", session=156)
    assert head[1] == 156
    head, _ = client.request(OPEN, b"@PARAM/param.pck", session=156)
    assert head[2] == ACK and head[1] != 156  # taken: another one


def test_a_repeated_request_gets_the_same_reply_without_re_executing(ftp) -> None:
    client, _fw, _ = ftp
    open_req = HDR.pack(40, 0, OPEN, 16, 0, 0, 0, 0) + b"@PARAM/param.pck"
    (first,) = client.raw(open_req)
    (again,) = client.raw(open_req)
    assert again == first
    session = first[2]
    # the open was executed once: three more fit before the table (4) is full
    for i in range(3):
        (r,) = client.raw(HDR.pack(41 + i, 0, OPEN, 16, 0, 0, 0, 0) + b"@PARAM/param.pck")
        assert r[3] == ACK
    term = HDR.pack(50, session, TERM, 0, 0, 0, 0, 0)
    (t1,) = client.raw(term)
    (t2,) = client.raw(term)  # the ACK was lost: the resend is ACKed again, not InvalidSession
    assert t1[3] == ACK and t2 == t1
    # a new request with another sequence number is executed: the session is gone now
    (t3,) = client.raw(HDR.pack(51, session, TERM, 0, 0, 0, 0, 0))
    assert (t3[3], t3[12]) == (NAK, E_SESSION)


def test_burst_streams_the_file_paced_and_ends_with_eof(ftp) -> None:
    client, _fw, _ = ftp
    expected = client.read_all("metadata/parameters.json")
    head, _ = client.request(OPEN, b"metadata/parameters.json")
    session = head[1]
    seq = client.seq + 1
    payload = HDR.pack(seq, session, BURST, 100, 0, 0, 0, 0)
    replies = client.raw(payload)
    got = {}
    eof = None
    for _ in range(10_000):
        assert len(replies) <= 2  # paced: telemetry keeps flowing
        for r in replies:
            h = HDR.unpack_from(r)
            assert h[0] == seq + 1 and h[1] == session and h[4] == BURST
            seq += 1
            if h[2] == NAK:
                eof = h
            else:
                assert h[2] == ACK and 0 < h[3] <= 100
                got[h[7]] = r[12 : 12 + h[3]]
        if eof is not None:
            break
        replies = [
            bytes(m.payload)
            for m in of_type(
                client.gcs.decode(client.ep.pump(client.t_us, "default")), "FILE_TRANSFER_PROTOCOL"
            )
        ]
        client.t_us += 1_000
    assert eof is not None and eof[7] == len(expected)
    assert b"".join(got[k] for k in sorted(got)) == expected


def test_component_metadata_points_at_files_with_their_crcs(ftp) -> None:
    client, fw, _ = ftp
    for msg_id, name in ((397, "COMPONENT_METADATA"), (395, "COMPONENT_INFORMATION")):
        client.ep.receive(
            client.gcs.command_long(hgar.MAV_CMD_REQUEST_MESSAGE, msg_id), client.t_us
        )
        out = client.gcs.decode(client.ep.pump(client.t_us))
        (ack,) = of_type(out, "COMMAND_ACK")
        assert ack.result == hgar.MAV_RESULT_ACCEPTED
        (msg,) = of_type(out, name)
        uri = msg.uri if msg_id == 397 else msg.general_metadata_uri
        crc = msg.file_crc if msg_id == 397 else msg.general_metadata_file_crc
        assert uri.startswith("mftp://")
        general_bytes = client.read_all(uri.removeprefix("mftp://"))
        assert crc == _bitwise_crc(general_bytes)
    general = json.loads(general_bytes)
    assert general["version"] >= 1
    (entry,) = general["metadataTypes"]
    assert entry["type"] == 1  # COMP_METADATA_TYPE_PARAMETER
    params_bytes = client.read_all(entry["uri"].removeprefix("mftp://"))
    assert entry["fileCrc"] == _bitwise_crc(params_bytes)
    doc = json.loads(params_bytes)
    assert doc["version"] >= 3  # parameter.schema.json minimum
    by_name = {p["name"]: p for p in doc["parameters"]}
    assert list(by_name) == [d.name for d, _ in fw.params.items()]
    for d, _ in fw.params.items():
        p = by_name[d.name]
        assert p["type"] == {ParamType.INT32: "Int32", ParamType.REAL32: "Float"}[d.ptype]
        assert (p["min"], p["max"], p["default"]) == (d.min_value, d.max_value, d.default)
        assert p["units"] == d.units
        assert p["longDesc"] == d.description and p["shortDesc"]
        assert set(p) <= {
            "name", "type", "shortDesc", "longDesc", "units", "default", "decimalPlaces",
            "min", "max", "increment", "rebootRequired", "group", "category", "volatile",
            "values", "bitmask", "readOnly",
        }  # fmt: skip
    choice = by_name["TST_CHOICE"]["values"]
    assert choice == [{"value": 0, "description": "a"}, {"value": 2, "description": "b"}]
    assert by_name["SR_ATTITUDE"]["group"] == "Telemetry rates"


# ----------------------------------------------------------------------------- logs


def _write_logs(tmp_path: Path) -> list[bytes]:
    old = bytes(range(256)) * 3 + b"tail"  # 772 bytes: a short last LOG_DATA
    new = bytes((i * 7) & 0xFF for i in range(180))  # 180 = 2 x 90: ends with a count-0 frame
    (tmp_path / "a.tlog").write_bytes(old)
    (tmp_path / "b.tlog").write_bytes(new)
    (tmp_path / "notes.txt").write_text("not a log")
    os.utime(tmp_path / "a.tlog", (1_700_000_000, 1_700_000_000))
    os.utime(tmp_path / "b.tlog", (1_700_000_500, 1_700_000_500))
    return [old, new]


def _log_request(client: Client, msg) -> list:
    client.ep.receive(client.gcs.pack(msg), client.t_us)
    out = []
    for _ in range(100_000):
        got = client.gcs.decode(client.ep.pump(client.t_us))
        client.t_us += 1_000
        mine = [m for m in got if m.get_type() in ("LOG_ENTRY", "LOG_DATA", "STATUSTEXT")]
        assert len(of_type(mine, "LOG_DATA")) <= 2  # paced
        out += mine
        if not mine and out:
            return out
    raise AssertionError("transfer never ended")


def test_log_list_and_download_reassemble_the_files(ftp) -> None:
    client, _, tmp_path = ftp
    files = _write_logs(tmp_path)
    entries = _log_request(client, hgar.MAVLink_log_request_list_message(1, 1, 0, 0xFFFF))
    assert [(e.id, e.num_logs, e.last_log_num) for e in entries] == [(1, 2, 2), (2, 2, 2)]
    assert [e.size for e in entries] == [len(f) for f in files]
    assert [e.time_utc for e in entries] == [1_700_000_000, 1_700_000_500]
    for log_id, expected in ((1, files[0]), (2, files[1])):
        frames = _log_request(
            client, hgar.MAVLink_log_request_data_message(1, 1, log_id, 0, 0xFFFFFFFF)
        )
        data = bytearray()
        for m in frames:
            assert m.id == log_id and m.ofs == len(data) and m.count <= 90
            data += bytes(m.data[: m.count])
        assert bytes(data) == expected
        assert frames[-1].count < 90  # the end is marked: a short chunk or a count-0 frame
    assert frames[-1].count == 0 and frames[-1].ofs == 180
    # a range inside the file
    part = _log_request(client, hgar.MAVLink_log_request_data_message(1, 1, 1, 100, 200))
    assert b"".join(bytes(m.data[: m.count]) for m in part) == files[0][100:300]
    # past the end and an unknown id: one count-0 frame
    (end,) = _log_request(client, hgar.MAVLink_log_request_data_message(1, 1, 1, 5000, 90))
    assert (end.count, end.ofs) == (0, 5000)
    (none,) = _log_request(client, hgar.MAVLink_log_request_data_message(1, 1, 9, 0, 90))
    assert none.count == 0


def test_log_request_end_stops_and_erase_is_refused(ftp) -> None:
    client, _, tmp_path = ftp
    files = _write_logs(tmp_path)
    client.ep.receive(
        client.gcs.pack(hgar.MAVLink_log_request_data_message(1, 1, 1, 0, 0xFFFFFFFF)), 1
    )
    first = of_type(client.gcs.decode(client.ep.pump(2)), "LOG_DATA")
    assert first and first[0].ofs == 0
    client.ep.receive(client.gcs.pack(hgar.MAVLink_log_request_end_message(1, 1)), 3)
    assert not of_type(client.gcs.decode(client.ep.pump(4)), "LOG_DATA")
    out = _log_request(client, hgar.MAVLink_log_erase_message(1, 1))
    assert texts(out) == ["Log erase refused: logs are read-only"]
    assert (tmp_path / "a.tlog").read_bytes() == files[0]


def test_no_logs_is_one_empty_entry(ftp) -> None:
    client, _, _ = ftp
    (entry,) = _log_request(client, hgar.MAVLink_log_request_list_message(1, 1, 0, 0xFFFF))
    assert (entry.id, entry.num_logs, entry.last_log_num, entry.size) == (0, 0, 0, 0)


def test_ftp_log_directory_serves_the_same_files(ftp) -> None:
    client, _, tmp_path = ftp
    files = _write_logs(tmp_path)
    _head, data = client.request(LIST, b"/log")
    listed = sorted(data.rstrip(b"\0").split(b"\0"))
    assert listed == [b"Fa.tlog\t772", b"Fb.tlog\t180"]
    assert client.read_all("/" + "log/a.tlog") == files[0]  # leading slash as QGC sends
