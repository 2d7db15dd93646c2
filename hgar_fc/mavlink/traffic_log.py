"""What the telemetry log records: every frame received, one copy of the telemetry, every reply.

Role: the policy between the endpoint's per-link output and the ``.tlog`` writer (``tlog.py``,
the format). The log gets (1) every frame received and accepted, from any peer; (2) everything
the dedicated log link (the default streams and every event) sends: one copy of the telemetry,
whatever the number of clients; (3) every other frame sent on a client's link -- COMMAND_ACK,
MISSION_ACK and the mission transfer, PARAM_VALUE / PARAM_ERROR answers, refusal STATUSTEXTs,
REQUEST_MESSAGE answers -- except the streamed messages (the log link has them at the default
rates) and except a frame whose message and payload were already logged in the same tick (an
event or a parameter change fanned out to every link is logged once). So the log tells the whole
exchange without multiplying the telemetry by the number of peers (PX4's port plan sends to two
peers even before any client connects). No docs/model.md equation; times are UNIX microseconds.
"""

from __future__ import annotations

from collections.abc import Iterable

from hgar_fc.mavlink.tlog import TlogWriter

_STX_V2 = 0xFD
_HEADER_V2 = 10
_HEADER_V1 = 6


def _body(frame: bytes) -> tuple[int, bytes]:
    """(message id, message id bytes + payload) of a frame: its identity, without the
    per-link sequence number and signature."""
    plen = frame[1]
    if frame[0] == _STX_V2:
        msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16)
        return msg_id, bytes(frame[7 : _HEADER_V2 + plen])
    return frame[5], bytes(frame[5 : _HEADER_V1 + plen])


class TrafficRecorder:
    """Feeds a ``TlogWriter`` by the rule above; call ``begin_tick`` once per I/O tick."""

    def __init__(self, writer: TlogWriter, streamed_ids: Iterable[int]) -> None:
        self.writer = writer
        self._streamed = frozenset(streamed_ids)
        self._seen: set[bytes] = set()

    def begin_tick(self) -> None:
        self._seen.clear()

    def received(self, frames: list[bytes], stamp_us: int) -> None:
        """Frames the endpoint accepted from a peer: all of them."""
        self.writer.write_frames(frames, stamp_us)

    def sent(self, frames: list[bytes], log_link: bool, stamp_us: int) -> None:
        """Frames the endpoint sent on one link (``log_link``: the dedicated log link)."""
        seen = self._seen
        streamed = self._streamed
        kept = []
        for frame in frames:
            if len(frame) < _HEADER_V2:
                continue
            msg_id, body = _body(frame)
            if (not log_link and msg_id in streamed) or body in seen:
                continue
            seen.add(body)
            kept.append(frame)
        if kept:
            self.writer.write_frames(kept, stamp_us)
