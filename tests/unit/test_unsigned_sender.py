"""``framing.UnsignedSender`` sends what pymavlink's ``MAVLink.send`` sends (docs/performance.md 2).

Every message class of the dialect, with random field values and with every field zero (the
payload cut to its first byte), and the three classes of the project that pack their own
payload (PARAM_VALUE from raw bytes, FILE_TRANSFER_PROTOCOL, LOG_DATA), is sent once through
pymavlink and once through the sender, from two ``MAVLink`` objects with the same sequence
number and ids: the bytes written, the next sequence number and the counters must be the same,
across the sequence number's wrap.
"""

from __future__ import annotations

import random
import struct

import pytest

from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.framing import UnsignedSender
from hgar_fc.mavlink.ftp import FtpMessage
from hgar_fc.mavlink.logs import LogDataMessage
from hgar_fc.mavlink.params import BytewiseParamValue
from tests.fuzz.wire import int_range


class _File:
    def __init__(self) -> None:
        self.written: list[bytes] = []

    def write(self, data: bytes) -> None:
        self.written.append(data)


def _value(rng: random.Random, ftype: str, length: int, zero: bool):
    if ftype == "char":
        if zero:
            return b""
        return bytes(rng.choice(b"abcXYZ019_") for _ in range(rng.randint(0, length)))
    if ftype in ("float", "double"):
        draw = lambda: 0.0 if zero else rng.choice([0.0, -0.0, 1.5, rng.uniform(-1e6, 1e6)])  # noqa: E731
    else:
        lo, hi = int_range(ftype)
        draw = lambda: 0 if zero else rng.choice([0, lo, hi, rng.randint(lo, hi)])  # noqa: E731
    if length:
        return [draw() for _ in range(length)]
    return draw()


def _message(cls, rng: random.Random, zero: bool):
    # the constructor takes the fields in declaration order (``fieldnames``, ``fieldtypes``);
    # ``array_lengths`` is in wire order (``ordered_fieldnames``)
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    args = [
        _value(rng, t, lengths[name], zero)
        for name, t in zip(cls.fieldnames, cls.fieldtypes, strict=True)
    ]
    return cls(*args)


def _pair(seq: int):
    spec = hgar.MAVLink(_File(), 37, 191)
    fast = hgar.MAVLink(_File(), 37, 191)
    spec.seq = fast.seq = seq
    return spec, fast


def _same(spec, fast) -> None:
    assert fast.file.written == spec.file.written
    assert (fast.seq, fast.total_packets_sent, fast.total_bytes_sent) == (
        spec.seq,
        spec.total_packets_sent,
        spec.total_bytes_sent,
    )


@pytest.mark.parametrize("msg_id", sorted(hgar.mavlink_map))
def test_every_message_of_the_dialect_packs_as_pymavlink_packs_it(msg_id: int) -> None:
    cls = hgar.mavlink_map[msg_id]
    rng = random.Random(msg_id)
    spec, fast = _pair(seq=253)
    sender = UnsignedSender(fast)
    for k in range(6):  # across the wrap: 253, 254, 255, 0, 1, 2
        zero = k == 0
        state = rng.getstate()
        spec.send(_message(cls, rng, zero))
        rng.setstate(state)
        sender.send(_message(cls, rng, zero))
        _same(spec, fast)
    assert fast.seq == 3


def test_the_projects_own_payload_packers_pack_as_pymavlink() -> None:
    messages = [
        lambda: BytewiseParamValue("MPC_XY_VEL_MAX", struct.pack("<i", -7), 6, 200, 17),
        lambda: BytewiseParamValue("ZERO", b"\0\0\0\0", 9, 0, 0),
        lambda: FtpMessage(0, 255, 190, bytes(range(200)) + bytes(51)),
        lambda: FtpMessage(0, 0, 0, bytes(251)),
        lambda: LogDataMessage(3, 900, 12, b"abc".ljust(90, b"\0")),
    ]
    spec, fast = _pair(seq=0)
    sender = UnsignedSender(fast)
    for make in messages:
        spec.send(make())
        sender.send(make())
        _same(spec, fast)


def test_a_message_sent_keeps_its_class_packing() -> None:
    """The sender stands in for ``_pack`` during its own send only: the same message object
    sent again by pymavlink (another link) packs as it always did."""
    spec, fast = _pair(seq=9)
    msg = hgar.MAVLink_attitude_message(1, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
    UnsignedSender(fast).send(msg)
    assert "_pack" not in vars(msg)
    spec.send(msg)
    assert spec.file.written == fast.file.written


def test_a_signing_link_is_refused() -> None:
    mav = hgar.MAVLink(_File(), 1, 1)
    mav.signing.sign_outgoing = True
    with pytest.raises(ValueError, match="signing"):
        UnsignedSender(mav)
