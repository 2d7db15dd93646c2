"""MAVLink 2 message signing of one link, clocked by the simulation time.

Role: MAVLINK.md 3 "Signing". With a key configured, every outgoing frame is signed, and incoming
frames that are unsigned or badly signed are dropped, except the message ids in
``SigningConfig.accept_unsigned`` (HEARTBEAT and RADIO_STATUS by default, as the signing guide
allows, so that a peer without the key is still seen).

Units: the signing timestamp counts 10 us ticks since 2015-01-01 00:00:00 UTC (mavlink.io signing
guide). It is computed from the ``t_us`` passed in plus ``epoch_unix_us``, the UNIX time of
``t_us == 0`` that the composition root chooses (``EndpointConfig.epoch_unix_us``); this module
never reads the wall clock, so a lockstep run faster than real time still signs with strictly
increasing stamps.

pymavlink's own ``check_signature`` records a stream's timestamp *before* it compares the
signature, so one forged frame with a far-future stamp would lock the real peer out. The check here
verifies the 48-bit HMAC first and only then the per-stream monotonic timestamp. No MODEL.md
equation applies.
"""

from __future__ import annotations

import hashlib
import hmac
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

UNIX_US_AT_SIGNING_EPOCH = 1_420_070_400_000_000
"""UNIX time of 2015-01-01 00:00:00 UTC [us], the origin of MAVLink signing timestamps."""

SIGNING_TICK_US = 10
"""One signing timestamp unit [us]."""

NEW_STREAM_TOLERANCE_TICKS = 6_000_000
"""A stream seen for the first time may lag our clock by at most one minute (as pymavlink)."""

SECRET_KEY_LEN = 32
SIGNATURE_BLOCK_LEN = 13
MSG_ID_HEARTBEAT = 0
MSG_ID_RADIO_STATUS = 109


@dataclass(frozen=True)
class SigningConfig:
    """The shared secret of signed links and the messages let through unsigned."""

    secret_key: bytes
    """32-byte key (MAVProxy and QGC derive it as SHA-256 of a passphrase)."""
    accept_unsigned: frozenset[int] = field(
        default_factory=lambda: frozenset((MSG_ID_HEARTBEAT, MSG_ID_RADIO_STATUS))
    )
    """Message ids accepted without a (valid) signature."""

    def __post_init__(self) -> None:
        if len(self.secret_key) != SECRET_KEY_LEN:
            raise ValueError(f"signing key must be {SECRET_KEY_LEN} bytes")


def signing_timestamp(t_us: int, epoch_unix_us: int) -> int:
    """Signing timestamp [10 us since 2015-01-01] of simulation time ``t_us`` (never negative)."""
    return max(0, (epoch_unix_us + t_us - UNIX_US_AT_SIGNING_EPOCH) // SIGNING_TICK_US)


def enable_signing(mav: Any, config: SigningConfig, link_id: int) -> None:
    """Sign everything ``mav`` packs and check what it decodes (``mav``: a pymavlink MAVLink)."""
    signing = mav.signing
    signing.secret_key = config.secret_key
    signing.sign_outgoing = True
    signing.link_id = link_id & 0xFF
    allowed = config.accept_unsigned
    signing.allow_unsigned_callback = lambda _mav, msg_id: msg_id in allowed
    mav.check_signature = _checker(mav)


def advance_clock(mav: Any, t_us: int, epoch_unix_us: int) -> None:
    """Bring the link's signing clock up to ``t_us``; it never goes back (strictly increasing)."""
    ts = signing_timestamp(t_us, epoch_unix_us)
    signing = mav.signing
    if ts > signing.timestamp:
        signing.timestamp = ts


def _checker(mav: Any) -> Callable[[bytearray, int, int], bool]:
    signing = mav.signing
    unpack_stamp = struct.Struct("<IH").unpack

    def check_signature(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        key = signing.secret_key
        if key is None or len(msgbuf) < SIGNATURE_BLOCK_LEN:
            return False
        expected = hashlib.sha256(key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(expected, bytes(msgbuf[-6:])):
            return False
        low, high = unpack_stamp(bytes(msgbuf[-12:-6]))
        stamp = low | (high << 32)
        stream = (msgbuf[-13], src_system, src_component)
        last = signing.stream_timestamps.get(stream)
        if last is not None:
            if stamp <= last:
                return False
        elif stamp + NEW_STREAM_TOLERANCE_TICKS < signing.timestamp:
            return False
        signing.stream_timestamps[stream] = stamp
        if stamp > signing.timestamp:
            signing.timestamp = stamp
        return True

    return check_signature
