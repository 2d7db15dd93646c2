"""Parameter protocol over the endpoint: list, read, set, byte-wise encoding, refusals, pacing."""

from __future__ import annotations

import struct

from hgar_fc.mavlink.dialect import hgar
from tests.unit.mavlink_helpers import Gcs, endpoint, of_type, quiet_streams

INT32 = hgar.MAV_PARAM_TYPE_INT32
REAL32 = hgar.MAV_PARAM_TYPE_REAL32


def _setup(**config):
    ep, fw = endpoint(**config)
    gcs = Gcs()
    quiet_streams(ep, gcs)
    return ep, fw, gcs


def _raw_value(msg) -> bytes:
    """The 4 value bytes exactly as they were on the wire (PARAM_VALUE payload offset 0)."""
    buf = msg.get_msgbuf()
    payload = buf[10 : 10 + buf[1]] + bytes(25)
    return bytes(payload[:4])


def _values(msgs):
    return of_type(msgs, "PARAM_VALUE")


def _read(name: str = "", index: int = -1):
    return hgar.MAVLink_param_request_read_message(1, 1, name.encode(), index)


def _set(name: str, raw4: bytes, ptype: int):
    return hgar.MAVLink_param_set_message(1, 1, name.encode(), struct.unpack("<f", raw4)[0], ptype)


def _set_bytes(gcs: Gcs, name: str, raw4: bytes, ptype: int) -> bytes:
    """PARAM_SET with the exact value bytes (a float round trip could alter NaN patterns)."""
    msg = _set(name, raw4, ptype)
    payload = raw4 + struct.pack("<BB16sB", 1, 1, name.encode(), ptype)
    data = msg._pack(gcs.mav, msg.crc_extra, payload)
    gcs.mav.seq = (gcs.mav.seq + 1) % 256
    return data


def test_full_list_is_paced_complete_and_consistent():
    ep, fw, gcs = _setup()
    n = len(fw.params)
    ep.receive(gcs.pack(hgar.MAVLink_param_request_list_message(1, 1)), 10_000)
    per_pump = []
    got = []
    t = 10_000
    while len(got) < n and t < 10_000 + 1_000_000:
        t += 1000
        batch = _values(gcs.decode(ep.pump(t)))
        per_pump.append(len(batch))
        got.extend(batch)
    assert len(got) == n
    assert max(per_pump) < n  # paced, not one burst
    assert sorted(m.param_index for m in got) == list(range(n))
    assert {m.param_count for m in got} == {n}
    names = [d.name for d in fw.params]
    assert [m.param_id for m in got] == names
    t += 1000
    assert _values(gcs.decode(ep.pump(t + 100_000))) == []  # and then it stops


def test_values_are_bytewise_and_typed():
    ep, _fw, gcs = _setup()
    for name, raw, ptype in (
        ("TST_INT", struct.pack("<i", 5), INT32),
        ("TST_NEG", struct.pack("<i", -1), INT32),  # 0xFFFFFFFF: a NaN as a float
        ("TST_REAL", struct.pack("<f", 1.5), REAL32),
    ):
        ep.receive(gcs.pack(_read(name)), 1000)
        (msg,) = _values(gcs.decode(ep.pump(1000)))
        assert (msg.param_id, msg.param_type, _raw_value(msg)) == (name, ptype, raw)


def test_read_by_index_equals_read_by_name():
    ep, fw, gcs = _setup()
    index = fw.params.index_of("TST_REAL")
    ep.receive(gcs.pack(_read(index=index)), 1000)
    ep.receive(gcs.pack(_read("TST_REAL")), 1000)
    by_index, by_name = _values(gcs.decode(ep.pump(1000)))
    assert by_index.param_id == by_name.param_id == "TST_REAL"
    assert by_index.param_index == by_name.param_index == index
    assert _raw_value(by_index) == _raw_value(by_name)


def test_set_int32_bytewise_applies_and_echoes():
    ep, fw, gcs = _setup()
    ep.receive(_set_bytes(gcs, "TST_NEG", struct.pack("<i", -7), INT32), 1000)
    (msg,) = _values(gcs.decode(ep.pump(1000)))
    assert fw.params["TST_NEG"] == -7
    assert _raw_value(msg) == struct.pack("<i", -7)


def test_set_real32_applies():
    ep, fw, gcs = _setup()
    ep.receive(gcs.pack(_set("TST_REAL", struct.pack("<f", -2.25), REAL32)), 1000)
    (msg,) = _values(gcs.decode(ep.pump(1000)))
    assert fw.params["TST_REAL"] == -2.25
    assert msg.param_value == -2.25


def test_refused_set_echoes_old_value_and_explains():
    ep, fw, gcs = _setup()
    for frame in (
        _set_bytes(gcs, "TST_INT", struct.pack("<i", 500), INT32),  # out of range
        _set_bytes(gcs, "TST_CHOICE", struct.pack("<i", 1), INT32),  # not a choice
        gcs.pack(_set("TST_REAL", struct.pack("<f", float("nan")), REAL32)),
        gcs.pack(_set("TST_INT", struct.pack("<f", 2.5), REAL32)),  # not an integer
    ):
        ep.receive(frame, 1000)
    replies = gcs.decode(ep.pump(1000))
    values = _values(replies)
    assert [(m.param_id, _raw_value(m)) for m in values] == [
        ("TST_INT", struct.pack("<i", 5)),
        ("TST_CHOICE", struct.pack("<i", 0)),
        ("TST_REAL", struct.pack("<f", 1.5)),
        ("TST_INT", struct.pack("<i", 5)),
    ]
    texts = [m.text for m in of_type(replies, "STATUSTEXT")]
    assert len(texts) == 4
    assert "outside range 0..100" in texts[0]
    assert "not one of" in texts[1]
    assert "not finite" in texts[2]
    assert "not an integer" in texts[3]
    assert (fw.params["TST_INT"], fw.params["TST_CHOICE"]) == (5, 0)
    # PARAM_ERROR (development.xml) names each refused set, addressed to the sender
    errors = of_type(replies, "PARAM_ERROR")
    index = {d.name: i for i, d in enumerate(fw.params)}
    assert [(e.param_id, e.param_index, e.error) for e in errors] == [
        (name, index[name], hgar.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE)
        for name in ("TST_INT", "TST_CHOICE", "TST_REAL", "TST_INT")
    ]
    assert {(e.target_system, e.target_component) for e in errors} == {(255, 190)}
    # each PARAM_VALUE echo comes before its PARAM_ERROR, so a client that waits for either
    # sees the unchanged value first
    kinds = [m.get_type() for m in replies if m.get_type() in ("PARAM_VALUE", "PARAM_ERROR")]
    assert kinds == ["PARAM_VALUE", "PARAM_ERROR"] * 4


def test_unknown_name_or_index_gets_no_value_but_a_reason():
    ep, fw, gcs = _setup()
    ep.receive(gcs.pack(_read("NO_SUCH_PARAM")), 1000)
    ep.receive(gcs.pack(_read(index=len(fw.params))), 1000)
    ep.receive(gcs.pack(_set("NO_SUCH_PARAM", struct.pack("<f", 1.0), REAL32)), 1000)
    replies = gcs.decode(ep.pump(1000))
    assert _values(replies) == []
    texts = [m.text for m in of_type(replies, "STATUSTEXT")]
    assert len(texts) == 3 and all("unknown param" in t for t in texts)
    errors = [(e.param_id, e.param_index, e.error) for e in of_type(replies, "PARAM_ERROR")]
    missing = hgar.MAV_PARAM_ERROR_DOES_NOT_EXIST
    assert errors == [
        ("NO_SUCH_PARAM", -1, missing),
        ("", len(fw.params), missing),
        ("NO_SUCH_PARAM", -1, missing),
    ]


def test_changed_value_reaches_every_link():
    ep, _fw, gcs = _setup()
    other = Gcs(sysid=254)
    quiet_streams(ep, other, link="api")
    ep.receive(gcs.pack(_set("TST_REAL", struct.pack("<f", 3.0), REAL32)), 1000)
    mine = _values(gcs.decode(ep.pump(1000)))
    theirs = _values(other.decode(ep.pump(1000, "api")))
    assert [m.param_value for m in mine] == [m.param_value for m in theirs] == [3.0]


def test_stream_rate_parameter_changes_the_default_rate():
    ep, _fw = endpoint()
    gcs = Gcs()
    ep.receive(gcs.pack(_set("SR_ATTITUDE", struct.pack("<f", 5.0), REAL32)), 0)
    count = 0
    for t in range(0, 2_000_000, 1000):
        count += len(of_type(gcs.decode(ep.pump(t)), "ATTITUDE"))
    assert 9 <= count <= 11  # 5 Hz over 2 s
