"""Mission protocol for plans of type 0 (mission), 1 (fence) and 2 (rally).

Role: docs/mavlink.md 3 "Mission protocol". Upload: MISSION_COUNT -> MISSION_REQUEST_INT for each
seq ->
MISSION_ITEM_INT -> MISSION_ACK; download: MISSION_REQUEST_LIST -> MISSION_COUNT ->
MISSION_REQUEST_INT -> MISSION_ITEM_INT -> the client's MISSION_ACK. Also MISSION_CLEAR_ALL and
MISSION_SET_CURRENT.

The deprecated float protocol (MISSION_REQUEST / MISSION_ITEM, x and y as float degrees; dronekit
and other pymavlink-era clients speak only it) is served as PX4 serves it: each link remembers
which flavour its peer last used (``MissionLinkState.float_items``), a MISSION_REQUEST is
answered with a MISSION_ITEM and a MISSION_ITEM upload is requested item by item with
MISSION_REQUEST. A peer that never spoke either yet gets the _INT flavour; an upload whose first
item does not come is re-requested in the other flavour, so a float-only client that uploads
before it ever downloaded is not timed out. Float x, y are converted to the _INT form on arrival
(``convert.wire_xy_from_float``), so both flavours store and return one plan.

Upload is atomic: items are converted (``convert.mission_item_from_wire``) as they arrive, so an
unsupported command or frame aborts at once with the matching MAV_MISSION_* result, but the plan is
handed to the firmware (one ``UploadPlan``) only when the last item is in; until then, and after
any failure or timeout, the old plan stays. Converted items are checked against the range rules of
the commands they mirror (``ranges``). The wire items of an accepted upload are kept so a download
returns exactly what was uploaded.

Retry timing (docs/mavlink.md 3.4, PX4's MavlinkMissionManager: 250 ms re-request, 5 s protocol
timeout). A missing item is re-requested after the link's retransmission timeout
``RetryTimer.rto_us``: the round trip from a request to its item is measured on requests sent
once (Karn's rule) and smoothed as TCP does (RFC 6298: ``srtt += (r - srtt) / 8``,
``rttvar += (|r - srtt| - rttvar) / 4``, ``rto = srtt + 4 rttvar``), clamped to
``retry_min_us`` .. ``retry_max_us`` (100 .. 250 ms; 250 ms before any sample, PX4's fixed
value). A slow radio link so keeps PX4's 250 ms, a loopback link re-requests after 100 ms. The
transfer ends with MISSION_ACK OPERATION_CANCELLED when no wanted item came for ``timeout_us``
(5 s). An item other than the one requested (a late or duplicated copy, or the client's resend
of its last item after our request was lost) is ignored, as PX4 ignores it: the timer asks again,
and answering every stray copy at once would keep a duplicate echoing for the rest of the
transfer. A resent last item is answered with the final ACK again, for as long as no new
transfer started (a client whose final MISSION_ACK was lost resends its last item until it
hears it). No docs/model.md equation; positions via ``convert`` (docs/model.md 1.4).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from hgar_fc.firmware.types import (
    Command,
    CommandResult,
    MissionItem,
    MissionType,
    Result,
    SetMissionCurrent,
    Severity,
    TelemetrySnapshot,
    UploadPlan,
)
from hgar_fc.mavlink import convert, ranges
from hgar_fc.mavlink.dialect import hgar

SERVED_TYPES = frozenset(int(t) for t in MissionType)

_RESULT_TO_ACK: dict[Result, int] = {
    Result.ACCEPTED: hgar.MAV_MISSION_ACCEPTED,
    Result.DENIED: hgar.MAV_MISSION_DENIED,
    Result.TEMPORARILY_REJECTED: hgar.MAV_MISSION_DENIED,
    Result.UNSUPPORTED: hgar.MAV_MISSION_UNSUPPORTED,
}
"""MISSION_ACK type of the firmware's answer to an UploadPlan (anything else: ERROR)."""

_RANGE_RESULT = {
    "xy": convert.MissionResult.INVALID_PARAM5_X,
    "z": convert.MissionResult.INVALID_PARAM7,
}
"""MISSION_ACK type of an item out of range, by the field at fault (``ranges``)."""

Emit = Callable[[Any], None]
Notify = Callable[[Severity, str], None]
Submit = Callable[[Command], CommandResult]


@dataclass
class RetryTimer:
    """A link's mission retransmission timeout [us] from measured round trips (RFC 6298 2, with
    the PX4 bounds; see the module docstring). Mutable, one per link."""

    retry_min_us: int
    retry_max_us: int
    srtt_us: float | None = None
    rttvar_us: float = 0.0

    def sample(self, rtt_us: int) -> None:
        """A round trip of a request answered without a re-request [us]."""
        if self.srtt_us is None:
            self.srtt_us = float(rtt_us)
            self.rttvar_us = rtt_us / 2.0
            return
        self.rttvar_us += (abs(rtt_us - self.srtt_us) - self.rttvar_us) / 4.0
        self.srtt_us += (rtt_us - self.srtt_us) / 8.0

    @property
    def rto_us(self) -> int:
        if self.srtt_us is None:
            return self.retry_max_us
        rto = self.srtt_us + 4.0 * self.rttvar_us
        return int(min(max(rto, self.retry_min_us), self.retry_max_us))


@dataclass
class _Upload:
    mission_type: int
    count: int
    peer: tuple[int, int]
    wire: list[convert.MissionItemWire] = field(default_factory=list)
    items: list[MissionItem] = field(default_factory=list)
    requested_us: int = 0
    """When the wanted item was first requested (the round-trip sample starts here)."""
    deadline_us: int = 0
    """When the wanted item is requested again."""
    progress_us: int = 0
    """When the last wanted item (or the count) arrived; the transfer times out from here."""
    rerequested: bool = False
    """The wanted item was requested more than once (its round trip is ambiguous: no sample)."""


@dataclass(frozen=True)
class _Completed:
    """The last finished upload, so that a resent last item gets its ACK again."""

    mission_type: int
    peer: tuple[int, int]
    last_seq: int
    ack_type: int


@dataclass
class MissionLinkState:
    """One link's transfers (mutable)."""

    upload: _Upload | None = None
    completed: _Completed | None = None
    download: tuple[int, tuple[convert.MissionItemWire, ...]] | None = None
    float_items: bool = False
    """The peer speaks the float protocol (MISSION_REQUEST / MISSION_ITEM): learnt from the last
    request or item it sent."""
    timer: RetryTimer | None = None
    """The link's retransmission timeout (made by the service on the first upload)."""


class MissionService:
    """The vehicle's stored wire plans and the protocol state machines of every link."""

    def __init__(
        self,
        submit: Submit,
        timeout_us: int,
        max_items: int,
        retry_min_us: int = 100_000,
        retry_max_us: int = 250_000,
    ) -> None:
        if not 0 < retry_min_us <= retry_max_us <= timeout_us:
            raise ValueError("need 0 < retry_min_us <= retry_max_us <= timeout_us")
        self._submit = submit
        self._timeout_us = timeout_us
        self._retry_min_us = retry_min_us
        self._retry_max_us = retry_max_us
        self._max_items = max_items
        self._stored: dict[int, tuple[convert.MissionItemWire, ...]] = {}

    # ------------------------------------------------------------------- upload

    def on_count(
        self,
        st: MissionLinkState,
        msg: Any,
        peer: tuple[int, int],
        t_us: int,
        emit: Emit,
        notify: Notify,
    ) -> None:
        mtype, count = msg.mission_type, msg.count
        st.upload = None
        st.completed = None  # a new transfer: the last one's ACK is no longer repeated
        if mtype not in SERVED_TYPES:
            emit(_ack(peer, hgar.MAV_MISSION_UNSUPPORTED, mtype))
            notify(Severity.WARNING, f"Mission type {mtype} not supported")
            return
        if count > self._max_items:
            emit(_ack(peer, hgar.MAV_MISSION_NO_SPACE, mtype))
            notify(Severity.WARNING, f"Plan of {count} items too large (max {self._max_items})")
            return
        if count == 0:
            self._commit(st, mtype, peer, [], [], -1, t_us, emit, notify)
            return
        st.upload = up = _Upload(mtype, count, peer, progress_us=t_us)
        self._request(st, up, t_us, emit)

    def on_item(
        self,
        st: MissionLinkState,
        msg: Any,
        peer: tuple[int, int],
        t_us: int,
        snap: TelemetrySnapshot,
        emit: Emit,
        notify: Notify,
        float_items: bool = False,
    ) -> None:
        """MISSION_ITEM_INT of an upload, or (``float_items``) the deprecated MISSION_ITEM with
        x, y as floats, converted to the _INT form first."""
        st.float_items = float_items
        if not float_items:
            self._on_item(st, _wire_of(msg, msg.x, msg.y), peer, t_us, snap, emit, notify)
            return
        xy = convert.wire_xy_from_float(msg.frame, msg.x, msg.y)
        if isinstance(xy, convert.MissionRefusal):
            up = st.upload
            if up is not None and up.peer == peer and up.mission_type == msg.mission_type:
                st.upload = None
                emit(_ack(peer, int(xy.result), msg.mission_type))
                notify(Severity.WARNING, f"Plan item {msg.seq} refused: {xy.reason}")
            return
        self._on_item(st, _wire_of(msg, *xy), peer, t_us, snap, emit, notify)

    def _on_item(
        self,
        st: MissionLinkState,
        wire: convert.MissionItemWire,
        peer: tuple[int, int],
        t_us: int,
        snap: TelemetrySnapshot,
        emit: Emit,
        notify: Notify,
    ) -> None:
        up = st.upload
        mtype, seq = wire.mission_type, wire.seq
        if up is None or up.peer != peer or up.mission_type != mtype:
            done = st.completed
            if (
                done is not None
                and done.peer == peer
                and done.mission_type == mtype
                and done.last_seq == seq
            ):
                emit(_ack(peer, done.ack_type, mtype))
            return
        if seq != len(up.wire):
            return  # a stray copy: the retry timer asks for the wanted item (module docstring)
        if not up.rerequested:
            self._timer(st).sample(t_us - up.requested_us)
        item = convert.mission_item_from_wire(
            seq,
            wire.frame,
            wire.command,
            wire.param1,
            wire.param2,
            wire.param3,
            wire.param4,
            wire.x,
            wire.y,
            wire.z,
            snap.origin,
            autocontinue=wire.autocontinue,
            mission_type=mtype,
        )
        if not isinstance(item, convert.MissionRefusal):
            out_of_range = ranges.mission_item_refusal(item, snap.home_ned_m)
            if out_of_range is not None:
                which, why = out_of_range
                result = _RANGE_RESULT[which]
                item = convert.MissionRefusal(result, why)
        if isinstance(item, convert.MissionRefusal):
            st.upload = None
            emit(_ack(peer, int(item.result), mtype))
            notify(Severity.WARNING, f"Plan item {seq} refused: {item.reason}")
            return
        up.wire.append(wire)
        up.items.append(item)
        up.progress_us = t_us
        if len(up.wire) < up.count:
            self._request(st, up, t_us, emit)
            return
        st.upload = None
        self._commit(st, mtype, peer, up.wire, up.items, seq, t_us, emit, notify)

    def _commit(
        self,
        st: MissionLinkState,
        mtype: int,
        peer: tuple[int, int],
        wire: list[convert.MissionItemWire],
        items: list[MissionItem],
        last_seq: int,
        t_us: int,
        emit: Emit,
        notify: Notify,
    ) -> None:
        result = self._submit(UploadPlan(MissionType(mtype), tuple(items)))
        ack_type = _RESULT_TO_ACK.get(result.result, hgar.MAV_MISSION_ERROR)
        if result.result is Result.ACCEPTED:
            self._stored[mtype] = tuple(wire)
        elif result.reason:
            notify(Severity.WARNING, f"Plan refused: {result.reason}")
        emit(_ack(peer, ack_type, mtype))
        st.completed = _Completed(mtype, peer, last_seq, ack_type)

    def _timer(self, st: MissionLinkState) -> RetryTimer:
        if st.timer is None:
            st.timer = RetryTimer(self._retry_min_us, self._retry_max_us)
        return st.timer

    def _request(self, st: MissionLinkState, up: _Upload, t_us: int, emit: Emit) -> None:
        """First request of the next wanted item."""
        up.requested_us = t_us
        up.rerequested = False
        up.deadline_us = t_us + self._timer(st).rto_us
        emit(_request(up.peer, len(up.wire), up.mission_type, st.float_items))

    def poll(self, st: MissionLinkState, t_us: int, emit: Emit, notify: Notify) -> None:
        """Timers: re-request the wanted item after the link's timeout, or give up when no
        wanted item came for ``timeout_us``."""
        up = st.upload
        if up is None or t_us < up.deadline_us:
            return
        if t_us - up.progress_us >= self._timeout_us:
            st.upload = None
            emit(_ack(up.peer, hgar.MAV_MISSION_OPERATION_CANCELLED, up.mission_type))
            notify(
                Severity.WARNING,
                f"Plan upload timed out at item {len(up.wire)}; old kept",
            )
            return
        up.rerequested = True
        up.deadline_us = t_us + self._timer(st).rto_us
        if not up.wire:
            # Nothing came yet: perhaps the peer speaks only the other flavour; alternate.
            st.float_items = not st.float_items
        emit(_request(up.peer, len(up.wire), up.mission_type, st.float_items))

    # ------------------------------------------------------------------- download

    def wire_items(
        self, mtype: int, snap: TelemetrySnapshot
    ) -> tuple[convert.MissionItemWire, ...]:
        """The plan as the wire sees it: as uploaded, or converted from the firmware's plan when
        it did not come over MAVLink."""
        stored = self._stored.get(mtype)
        if stored is not None:
            return stored
        plan = snap.plans.get(MissionType(mtype), ())
        return tuple(convert.mission_item_to_wire(item, snap.origin) for item in plan)

    def on_request_list(
        self,
        st: MissionLinkState,
        msg: Any,
        peer: tuple[int, int],
        snap: TelemetrySnapshot,
        emit: Emit,
    ) -> None:
        mtype = msg.mission_type
        if mtype not in SERVED_TYPES:
            emit(_ack(peer, hgar.MAV_MISSION_UNSUPPORTED, mtype))
            return
        items = self.wire_items(mtype, snap)
        st.download = (mtype, items)
        emit(hgar.MAVLink_mission_count_message(peer[0], peer[1], len(items), mtype))

    def on_request(
        self,
        st: MissionLinkState,
        msg: Any,
        peer: tuple[int, int],
        snap: TelemetrySnapshot,
        emit: Emit,
        float_items: bool = False,
    ) -> None:
        """MISSION_REQUEST_INT, answered with MISSION_ITEM_INT, or the deprecated MISSION_REQUEST
        (``float_items``), answered with MISSION_ITEM (x, y float degrees or metres)."""
        st.float_items = float_items
        mtype, seq = msg.mission_type, msg.seq
        if mtype not in SERVED_TYPES:
            emit(_ack(peer, hgar.MAV_MISSION_UNSUPPORTED, mtype))
            return
        dl = st.download
        items = dl[1] if dl is not None and dl[0] == mtype else self.wire_items(mtype, snap)
        if not 0 <= seq < len(items):
            emit(_ack(peer, hgar.MAV_MISSION_INVALID_SEQUENCE, mtype))
            return
        w = items[seq]
        current = int(mtype == MissionType.MISSION and seq == snap.mission_current_seq)
        if float_items:
            x, y = convert.float_xy_of_wire(w.frame, w.x, w.y)
            build = hgar.MAVLink_mission_item_message
        else:
            x, y = w.x, w.y
            build = hgar.MAVLink_mission_item_int_message
        emit(
            build(
                peer[0],
                peer[1],
                seq,
                w.frame,
                w.command,
                current,
                w.autocontinue,
                w.param1,
                w.param2,
                w.param3,
                w.param4,
                x,
                y,
                w.z,
                mtype,
            )
        )

    def on_ack(self, st: MissionLinkState, msg: Any) -> None:
        """The client's MISSION_ACK ends a download."""
        dl = st.download
        if dl is not None and dl[0] == msg.mission_type:
            st.download = None

    # ------------------------------------------------------------------- plan edits

    def on_clear_all(
        self, st: MissionLinkState, msg: Any, peer: tuple[int, int], emit: Emit, notify: Notify
    ) -> None:
        mtype = msg.mission_type
        if mtype == hgar.MAV_MISSION_TYPE_ALL:
            types = sorted(SERVED_TYPES)
        elif mtype in SERVED_TYPES:
            types = [mtype]
        else:
            emit(_ack(peer, hgar.MAV_MISSION_UNSUPPORTED, mtype))
            return
        ack_type = hgar.MAV_MISSION_ACCEPTED
        for t in types:
            result = self._submit(UploadPlan(MissionType(t), ()))
            if result.result is Result.ACCEPTED:
                self._stored[t] = ()
            else:
                ack_type = _RESULT_TO_ACK.get(result.result, hgar.MAV_MISSION_ERROR)
                if result.reason:
                    notify(Severity.WARNING, f"Plan clear refused: {result.reason}")
        emit(_ack(peer, ack_type, mtype))

    def on_set_current(self, msg: Any, notify: Notify) -> bool:
        """MISSION_SET_CURRENT; True when accepted (the caller then sends MISSION_CURRENT)."""
        result = self._submit(SetMissionCurrent(msg.seq))
        if not result.ok:
            notify(Severity.WARNING, result.reason or f"Mission item {msg.seq} not accepted")
        return result.ok


def _ack(peer: tuple[int, int], ack_type: int, mtype: int) -> Any:
    return hgar.MAVLink_mission_ack_message(peer[0], peer[1], ack_type, mtype)


def _request(peer: tuple[int, int], seq: int, mtype: int, float_items: bool) -> Any:
    if float_items:
        return hgar.MAVLink_mission_request_message(peer[0], peer[1], seq, mtype)
    return hgar.MAVLink_mission_request_int_message(peer[0], peer[1], seq, mtype)


def _wire_of(msg: Any, x: int, y: int) -> convert.MissionItemWire:
    """The stored form of a MISSION_ITEM_INT, or of a MISSION_ITEM with x, y converted."""
    return convert.MissionItemWire(
        seq=msg.seq,
        frame=msg.frame,
        command=msg.command,
        param1=msg.param1,
        param2=msg.param2,
        param3=msg.param3,
        param4=msg.param4,
        x=x,
        y=y,
        z=msg.z,
        autocontinue=msg.autocontinue,
        mission_type=msg.mission_type,
    )
