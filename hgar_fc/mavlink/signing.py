"""MAVLink 2 message signing of one vehicle: outgoing stamps, incoming verdicts, replay state.

Role: docs/mavlink.md 3.8 "Signing". With a key configured, every outgoing frame is signed, and
each incoming frame gets a ``Verdict`` from ``SigningGuard.check`` before it is decoded: signed
with the key and fresh (accepted), unsigned but of a message id in
``SigningConfig.accept_unsigned`` (HEARTBEAT and RADIO_STATUS by default, as the signing guide
allows, so that a peer without the key is still seen), or dropped as unsigned, badly signed,
replayed or stale. The drops are counted per reason (``SigningCounters``).

Replay state is one table per vehicle, not per transport link: the last timestamp of every
signing stream (link id, system id, component id of the sender, as the signing specification
defines a stream), so a captured frame is refused whatever UDP port or link it is replayed from,
and forgetting a transport link forgets nothing here. The HMAC is verified first and only then the
timestamp (pymavlink's own ``check_signature`` records a stream's timestamp *before* it compares
the signature, so one forged frame with a far-future stamp would lock the real peer out). Streams
are created only by frames signed with the key, so a peer without the key cannot grow the table.

Units: signing timestamps count 10 us ticks since 2015-01-01 00:00:00 UTC (mavlink.io signing
guide). The specification wants UNIX (wall-clock) time, and real clients (MAVProxy, QGC, MAVSDK,
pymavlink) stamp from their wall clocks, so the vehicle's signing time follows a UNIX clock too:
``unix_clock_us`` when the composition root passes one (the emulator does, in every run mode),
otherwise ``epoch_unix_us + t_us`` (deterministic, for in-process use). A signing clock on
vehicle time would run ahead of every client in ``--lockstep`` or ``--speedup 20`` runs until new
client streams look stale. The vehicle's signing time never goes back and is raised to the newest
accepted stamp (only key holders produce those). A new stream is accepted only with a timestamp
no older than the vehicle's signing time minus one minute (``NEW_STREAM_TOLERANCE_TICKS``).
No docs/model.md equation applies.
"""

from __future__ import annotations

import enum
import hashlib
import hmac
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from hgar_fc.mavlink.framing import IFLAG_SIGNED, SIGNATURE_LEN, STX_V2

UNIX_US_AT_SIGNING_EPOCH = 1_420_070_400_000_000
"""UNIX time of 2015-01-01 00:00:00 UTC [us], the origin of MAVLink signing timestamps."""

SIGNING_TICK_US = 10
"""One signing timestamp unit [us]."""

NEW_STREAM_TOLERANCE_TICKS = 6_000_000
"""A stream seen for the first time may lag the vehicle's signing time by at most one minute."""

SECRET_KEY_LEN = 32
SIGNATURE_BLOCK_LEN = SIGNATURE_LEN
MSG_ID_HEARTBEAT = 0
MSG_ID_RADIO_STATUS = 109

StreamId = tuple[int, int, int]
"""A signing stream: (link id, system id, component id) of the sender."""


class Verdict(enum.Enum):
    """What the signing check decided about one incoming frame."""

    SIGNED = "signed"
    """Signed with the key, fresh on its stream: accepted."""
    UNSIGNED_ALLOWED = "unsigned allowed"
    """Unsigned, of a message id accepted unsigned (HEARTBEAT, RADIO_STATUS): accepted."""
    UNSIGNED = "unsigned"
    """No signature (MAVLink 1 frames included): dropped."""
    BAD_SIGNATURE = "bad signature"
    """Signature does not match the key: dropped."""
    REPLAYED = "replayed"
    """Timestamp not greater than its stream's last: dropped."""
    STALE = "stale"
    """A new stream more than a minute behind the vehicle's signing time: dropped."""

    @property
    def accepted(self) -> bool:
        return self in _ACCEPTED


_ACCEPTED = frozenset((Verdict.SIGNED, Verdict.UNSIGNED_ALLOWED))

DROP_REASONS: tuple[Verdict, ...] = (
    Verdict.UNSIGNED,
    Verdict.BAD_SIGNATURE,
    Verdict.REPLAYED,
    Verdict.STALE,
)
"""The reasons a frame is dropped, in the order the exit summary lists them."""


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


@dataclass
class SigningCounters:
    """Incoming frames by verdict (mutable; the exit summary prints the drops)."""

    by_verdict: dict[Verdict, int] = field(default_factory=lambda: dict.fromkeys(Verdict, 0))

    def dropped(self, reason: Verdict) -> int:
        return self.by_verdict[reason]

    @property
    def dropped_total(self) -> int:
        return sum(self.by_verdict[r] for r in DROP_REASONS)

    def line(self) -> str:
        """``signing drops: unsigned 3, bad signature 0, replayed 1, stale 0``."""
        parts = ", ".join(f"{r.value} {self.by_verdict[r]}" for r in DROP_REASONS)
        return f"signing drops: {parts}"


def signing_timestamp(unix_us: int) -> int:
    """Signing timestamp [10 us since 2015-01-01] of UNIX time ``unix_us`` (never negative)."""
    return max(0, (unix_us - UNIX_US_AT_SIGNING_EPOCH) // SIGNING_TICK_US)


def frame_stream(frame: bytes) -> StreamId | None:
    """The signing stream of a signed MAVLink 2 frame, None for any other frame."""
    if frame[0] != STX_V2 or not frame[2] & IFLAG_SIGNED or len(frame) < 12 + SIGNATURE_BLOCK_LEN:
        return None
    return frame[-SIGNATURE_BLOCK_LEN], frame[5], frame[6]


def frame_stamp(frame: bytes) -> int:
    """The 48-bit timestamp of a signed frame's signature block."""
    return int.from_bytes(frame[-12:-6], "little")


def _msg_id(frame: bytes) -> int:
    if frame[0] == STX_V2:
        return frame[7] | (frame[8] << 8) | (frame[9] << 16)
    return frame[5]


class SigningGuard:
    """The vehicle's signing clock, its replay table and the incoming-frame check.

    ``epoch_unix_us``: UNIX time [us] of ``t_us == 0``; ``unix_clock_us``: a UNIX clock [us]
    passed in by the composition root (None: ``epoch_unix_us + t_us``).
    """

    def __init__(
        self,
        config: SigningConfig,
        epoch_unix_us: int,
        unix_clock_us: Callable[[], int] | None = None,
    ) -> None:
        self.config = config
        self._key = config.secret_key
        self._allowed = config.accept_unsigned
        self._epoch_unix_us = epoch_unix_us
        self._unix_clock_us = unix_clock_us
        self.timestamp = 0
        """The vehicle's signing time [10 us ticks since 2015]."""
        self.streams: dict[StreamId, int] = {}
        """Last accepted timestamp of every signing stream."""
        self.counters = SigningCounters()

    @property
    def secret_key(self) -> bytes:
        return self._key

    def set_key(self, key: bytes, initial_timestamp: int = 0) -> None:
        """Install a new 32-byte key (SETUP_SIGNING); the clock never goes back.

        The replay table is kept: stamps of a stream must still increase under the new key.
        """
        if len(key) != SECRET_KEY_LEN:
            raise ValueError(f"signing key must be {SECRET_KEY_LEN} bytes")
        self._key = key
        self.timestamp = max(self.timestamp, initial_timestamp)

    def setup(self, key: bytes, initial_timestamp: int) -> str | None:
        """SETUP_SIGNING from a key holder (docs/mavlink.md 3.8): the new key, or why not.

        The frame carrying it passed ``check``, so its sender holds the current key. An all-zero
        key (the spec's "disable signing") is refused: a run started with ``--signing-key``
        stays signed. The key lives for this run only (it is not written anywhere).
        """
        if len(key) != SECRET_KEY_LEN:
            return f"SETUP_SIGNING refused: key must be {SECRET_KEY_LEN} bytes"
        if not any(key):
            return "SETUP_SIGNING refused: signing cannot be switched off over the link"
        self.set_key(key, initial_timestamp)
        return None

    def now(self, t_us: int) -> int:
        """The vehicle's signing time at simulation time ``t_us`` (never decreases)."""
        clock = self._unix_clock_us
        unix_us = clock() if clock is not None else self._epoch_unix_us + t_us
        ts = signing_timestamp(unix_us)
        if ts > self.timestamp:
            self.timestamp = ts
        return self.timestamp

    def attach(self, mav: Any, link_id: int) -> None:
        """Sign everything ``mav`` (a pymavlink MAVLink) packs, with link id ``link_id``.

        Incoming frames are judged by ``check`` before ``mav.decode`` sees them, so pymavlink's
        own signature check is switched to accept what ``check`` let through.
        """
        signing = mav.signing
        signing.secret_key = self._key
        signing.sign_outgoing = True
        signing.link_id = link_id & 0xFF
        signing.allow_unsigned_callback = lambda _mav, _msg_id: True
        mav.check_signature = lambda _buf, _sys, _comp: True

    def stamp(self, mav: Any, t_us: int) -> None:
        """Bring ``mav``'s outgoing stamps up to the vehicle's signing time (and its key)."""
        ts = self.now(t_us)
        signing = mav.signing
        signing.secret_key = self._key
        if ts > signing.timestamp:
            signing.timestamp = ts

    def check(self, frame: bytes, t_us: int) -> Verdict:
        """Judge one CRC-valid frame; counts it and, if accepted signed, records its stamp."""
        verdict = self._judge(frame, t_us)
        self.counters.by_verdict[verdict] += 1
        return verdict

    def _judge(self, frame: bytes, t_us: int) -> Verdict:
        stream = frame_stream(frame)
        if stream is None:
            return Verdict.UNSIGNED_ALLOWED if _msg_id(frame) in self._allowed else Verdict.UNSIGNED
        # A signed frame is judged by its signature whatever its id: the unsigned allowance is for
        # peers without the key, not for a wrong key, a forgery or a replay (docs/mavlink.md 3.8).
        return self._signed_verdict(frame, stream, t_us)

    def _signed_verdict(self, frame: bytes, stream: StreamId, t_us: int) -> Verdict:
        expected = hashlib.sha256(self._key + frame[:-6]).digest()[:6]
        if not hmac.compare_digest(expected, frame[-6:]):
            return Verdict.BAD_SIGNATURE
        stamp = frame_stamp(frame)
        last = self.streams.get(stream)
        if last is not None:
            if stamp <= last:
                return Verdict.REPLAYED
        elif stamp + NEW_STREAM_TOLERANCE_TICKS < self.now(t_us):
            return Verdict.STALE
        self.streams[stream] = stamp
        if stamp > self.timestamp:
            self.timestamp = stamp
        return Verdict.SIGNED
