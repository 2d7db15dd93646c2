"""The sans-IO MAVLink endpoint: bytes in, bytes out, time passed in, one firmware facade.

Role: docs/architecture.md 1, "MavlinkEndpoint.receive(data, t_us) / pump(t_us) -> list[bytes]",
and the
whole wire contract of docs/mavlink.md. It translates and never decides: every vehicle decision is
the
firmware facade's (``FirmwareFacade``, the surface of ``hgar_fc.firmware.Firmware``); every wire
unit is ``convert``'s. Several links (one per peer, as the transport defines them) each have their
own pymavlink ``MAVLink`` object (sequence numbers, signing state), stream intervals, parameter
list cursor and mission transfers; firmware events fan out to every link.

Receiving: bytes are framed by ``framing.split_frames`` (the one CRC-checked framer, the telemetry
log's too), not by pymavlink's parser, so garbage, truncated frames and bad CRCs cost at most the
bad bytes. Signatures are judged next (``SigningGuard``, when signing is on), then the header
pre-filter (``prefilter.HeaderFilter``) counts, without decoding, the frames the vehicle would
decode only to ignore (no handler, addressed to another system, a heartbeat not from a ground
station); the rest are decoded by pymavlink and dispatched through one table of handlers.
``receive`` handles what it is given at once; ``receive_datagrams`` (the composition root's,
once per tick) queues each link's datagrams and serves their framing, pre-filter and handling
within a per-tick budget, round robin between links (``rx_budget.FairQueue``), so a flooding
peer cannot take the tick nor starve the other links (docs/mavlink.md 2, "Load"). Both return
the frames accepted (what a log may record) and never raise.

Sending: ``pump(t_us)`` emits, for one link, the events' messages, mission timeouts, paced
PARAM_VALUEs and the streams due at ``t_us``. The common case -- nothing due -- costs one
comparison per link. Time only ever comes from the ``t_us`` arguments (docs/mavlink.md 3 "Time").
REQUEST_DATA_STREAM is tolerated and ignored, as PX4 does (rates are per message here).
No docs/model.md equation is implemented here; docs/model.md 1.4 conventions hold through
``convert``.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

from hgar_fc.firmware.types import (
    CancelTransform,
    Command,
    CommandResult,
    Event,
    GcsHeartbeat,
    LongCommand,
    LongCommandFinished,
    MissionCurrentChanged,
    MissionItemReached,
    Result,
    Severity,
    StatusEvent,
    TelemetrySnapshot,
)
from hgar_fc.mavlink import commands as cmds
from hgar_fc.mavlink import convert, streams
from hgar_fc.mavlink.dialect import hgar
from hgar_fc.mavlink.failure_injection import inject_failure
from hgar_fc.mavlink.framing import (
    IFLAG_SIGNED,
    STX_V2,
    UnsignedSender,
    is_whole_frame,
    payload,
    restamp_frames,
    split_frames,
)
from hgar_fc.mavlink.ftp import FtpServer
from hgar_fc.mavlink.ftp_files import vehicle_tree
from hgar_fc.mavlink.heartbeat import (
    AUTOPILOTS,
    CAPABILITIES,
    Identity,
    is_gcs_heartbeat,
    stable_uid,
)
from hgar_fc.mavlink.logs import LogService, LogStore
from hgar_fc.mavlink.metadata import ComponentMetadata
from hgar_fc.mavlink.missions import MissionLinkState, MissionService
from hgar_fc.mavlink.params import ParamListCursor, ParamProtocol, ParamRefusal
from hgar_fc.mavlink.prefilter import SKIP_REASONS, HeaderFilter, RxClass
from hgar_fc.mavlink.rx_budget import BudgetCounters, FairQueue
from hgar_fc.mavlink.signing import SigningConfig, SigningGuard, Verdict
from hgar_fc.params import ParamRegistry

LOG = logging.getLogger(__name__)

DEFAULT_LINK = "default"
"""Link key of the single-link calls ``receive(data, t_us)`` / ``pump(t_us)``."""

_MESSAGE_ID_MAX = 0xFFFFFF
"""MAVLink 2 message ids are 24 bits."""
_MESSAGE_INTERVAL_ID_MAX = 0xFFFF
"""MESSAGE_INTERVAL.message_id is a uint16."""

RECENT_COMMAND_FRAMES = 32
"""Command frames remembered per link to recognise network duplicates (same bytes, same
sequence number): a sender's 32 consecutive frames never share a sequence number."""

NOT_GCS_TRAFFIC = frozenset({hgar.MAVLINK_MSG_ID_HEARTBEAT, hgar.MAVLINK_MSG_ID_TIMESYNC})
"""Handled messages that do not make a link a ground station's. Every other handled message
does (commands, parameter and mission transfers, stream requests, control): such links are kept
against heartbeat-only newcomers (docs/mavlink.md 2, "Link table")."""

RX_HANDLE_COST = 4
"""Receive budget units of decoding and handling one frame, beyond the 1 of framing its
datagram: measured with callgrind, a PARAM_REQUEST_READ answered costs about 4 times the
instructions of a frame counted by the pre-filter (docs/performance.md 2.1)."""
_DATAGRAM = 0
_FRAME = 1
_RX_COSTS = (1, RX_HANDLE_COST)
"""Budget cost of a queued item by kind: a datagram to frame, a frame to handle."""

_GCS_SYSIDS = frozenset({245, 255})
"""System ids ground stations use for themselves."""

_REFUSALS = frozenset({Result.DENIED, Result.TEMPORARILY_REJECTED, Result.FAILED})
_FINAL_ACK_STATE = tuple(
    streams.MESSAGES_BY_ID[i]
    for i in (
        hgar.MAVLINK_MSG_ID_HEARTBEAT,
        hgar.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
        hgar.MAVLINK_MSG_ID_HGAR_STATUS,
    )
)
"""The state messages sent just before a long command's final ACK (``_finish_long``)."""
"""Results whose reason is also announced by STATUSTEXT (docs/mavlink.md 3)."""


class FirmwareFacade(Protocol):
    """What the endpoint needs of the firmware (``hgar_fc.firmware.Firmware`` has exactly it)."""

    params: ParamRegistry

    def handle_command(self, cmd: Command) -> CommandResult: ...

    def snapshot(self) -> TelemetrySnapshot: ...

    def drain_events(self) -> list[Event]: ...


COMMAND_DEDUPE_US = 1_500_000
"""A client's resend within this of its previous copy is answered, not executed again: 1.5 s of
the client's time (MAVSDK resends every 0.5 s, QGC every 1.5 s or so). A paced run at xN gets N
times this in vehicle time (``Emulator``), since the clients resend on their wall clocks."""


@dataclass(frozen=True)
class EndpointConfig:
    """Identity and protocol tuning of the endpoint (docs/mavlink.md 1, 3)."""

    sysid: int = 1
    compid: int = hgar.MAV_COMP_ID_AUTOPILOT1
    autopilot: int = AUTOPILOTS["px4"]
    uid: int | None = None
    """AUTOPILOT_VERSION.uid; None: derived from sysid, stable across runs."""
    epoch_unix_us: int | None = None
    """UNIX time [us] at t_us = 0: SYSTEM_TIME and the signing clock. None: unknown."""
    signing: SigningConfig | None = None
    unix_clock_us: Callable[[], int] | None = field(default=None, compare=False)
    """UNIX clock [us] of the signing time (docs/mavlink.md 3.8); None: epoch_unix_us + t_us."""
    mission_timeout_us: int = 5_000_000
    """An upload with no wanted item for this long ends CANCELLED (PX4's protocol timeout)."""
    mission_retry_min_us: int = 100_000
    mission_retry_max_us: int = 250_000
    """Bounds of a link's adaptive re-request timeout (PX4 re-requests after 250 ms)."""
    mission_max_items: int = 1000
    command_dedupe_us: int = COMMAND_DEDUPE_US
    """The resend window in vehicle time (``CommandDeduper``); the app scales it with the speed
    of a paced run."""
    progress_interval_us: int = 500_000
    """IN_PROGRESS re-announcement of a long command: 2 Hz."""
    param_interval_us: int = 1_000
    """A PARAM_REQUEST_LIST answer sends about one PARAM_VALUE per millisecond..."""
    param_burst: int = 5
    """...and at most this many per pump() call."""
    outbox_max: int = 4096
    """Frames kept for a link that is not pumped (oldest dropped)."""
    rx_buffer_max: int = 65536
    rx_budget_frames: int = 6
    """Receive work per tick, all links together (``receive_datagrams``), counted in frames of
    the cheapest kind: framing and pre-filtering a datagram costs 1, decoding and handling a
    frame ``RX_HANDLE_COST`` more (docs/mavlink.md 2, "Load"). 6 serves six frames counted
    without a decode, or a datagram with two frames to handle (a request and a command sent
    together are answered in the same tick; the last item served may overdraw), per tick:
    6,000 or 1,000-2,000 per vehicle second, many times a ground station's traffic. Under a
    flood the served work is then a bounded part of the tick; reading every datagram is what
    still costs (docs/performance.md 2.1)."""
    rx_queue_datagrams: int = 512
    rx_queue_bytes: int = 262_144
    """Datagrams, and their bytes, waiting for the budget per link: a ground station's burst
    (hundreds of parameter requests at once) waits, a flood beyond either bound is dropped on
    its own link and counted. 512 is what the transport reads per socket at once; 256 KiB per
    link keeps the whole table's queues under 10 MB."""

    def __post_init__(self) -> None:
        if not (1 <= self.sysid <= 255 and 1 <= self.compid <= 255):
            raise ValueError("sysid and compid must be 1..255")
        if min(self.rx_budget_frames, self.rx_queue_datagrams, self.rx_queue_bytes) < 1:
            raise ValueError("rx_budget_frames, rx_queue_datagrams and rx_queue_bytes must be >= 1")
        if self.signing is not None and self.epoch_unix_us is None:
            raise ValueError("signing needs epoch_unix_us (signing timestamps are UNIX-based)")

    def warnings(self) -> list[str]:
        """Start-up warnings for an identity clients will mistake (docs/mavlink.md 1)."""
        out = []
        if self.sysid in _GCS_SYSIDS:
            out.append(
                f"sysid {self.sysid} is a ground station's (QGC 255, MAVSDK/MAVProxy 245): "
                "clients may not see this vehicle"
            )
        if self.compid != hgar.MAV_COMP_ID_AUTOPILOT1:
            out.append(f"compid {self.compid}: QGC builds a vehicle only from compid 1")
        return out


@dataclass
class EndpointStats:
    """Counters for diagnostics and tests (mutable)."""

    frames_in: int = 0
    bytes_skipped: int = 0
    """Bytes discarded while resynchronising (garbage, bad CRC, truncated frames)."""
    frames_rejected: int = 0
    """CRC-valid frames refused by decode: bad or missing signature, undecodable payload."""
    handler_errors: int = 0
    """Exceptions contained at the endpoint (all kinds; ``faults`` has them by kind)."""
    faults: dict[str, int] = field(default_factory=dict)
    """Contained exceptions by kind ("<where>: <ExceptionType>")."""
    encode_errors: int = 0
    snapshot_errors: int = 0
    """``snapshot()`` calls that raised (the firmware had no state yet)."""
    frames_out: int = 0
    commands_executed: int = 0
    """COMMAND_LONG / COMMAND_INT handed to the firmware (the endpoint's own requests aside)."""
    command_repeats: int = 0
    """Copies answered from memory, never executed: resends and network duplicates."""
    not_decoded: dict[RxClass, int] = field(default_factory=lambda: dict.fromkeys(SKIP_REASONS, 0))
    """CRC-valid frames counted by the header pre-filter and never decoded, by class."""

    def rx_line(self, budget: BudgetCounters) -> str:
        """``rx not decoded: no handler 3, ...; rx budget deferred 2, dropped (queue full) 0``,
        for the exit summary."""
        parts = ", ".join(f"{SKIP_REASONS[k]} {n}" for k, n in self.not_decoded.items())
        return (
            f"rx not decoded: {parts}; rx budget deferred {budget.deferred}, "
            f"dropped (queue full) {budget.dropped}"
        )


class _Outbox:
    """File-like sink for pymavlink's ``MAVLink.send``: collects packed frames."""

    __slots__ = ("frames",)

    def __init__(self, maxlen: int) -> None:
        self.frames: deque[bytes] = deque(maxlen=maxlen)

    def write(self, data: bytes) -> None:
        self.frames.append(data)


class _Link:
    __slots__ = (
        "command_seqs",
        "gcs",
        "key",
        "last_landed",
        "mav",
        "missions",
        "outbox",
        "param_cursor",
        "recent_commands",
        "rx",
        "send",
        "signed",
        "streams",
    )

    def __init__(self, key: Hashable, mav: Any, outbox: _Outbox, sched: Any, signed: bool) -> None:
        self.key = key
        self.mav = mav
        self.outbox = outbox
        # pymavlink packs what a signature covers; an unsigned link packs the same frames faster
        self.send: Callable[[Any], None] = mav.send if signed else UnsignedSender(mav).send
        self.rx = bytearray()
        self.streams: streams.StreamSchedule = sched
        self.param_cursor = ParamListCursor()
        self.missions = MissionLinkState()
        self.last_landed: int | None = None
        self.signed = signed
        self.gcs = False
        """The link carried GCS traffic (not only ``NOT_GCS_TRAFFIC``): the transport keeps it."""
        self.recent_commands: dict[bytes, tuple[bytes, CommandResult]] = {}
        """The link's last command frames (whole frames, so sequence number included) with
        their dedupe key and answer: a copy of one of them is a network duplicate."""
        self.command_seqs: dict[tuple[int, int], int] = {}
        """Sequence number of each sender's last command frame; -1 once it changed (the sender
        numbers its frames, so a byte-identical copy is a network duplicate)."""


class MavlinkEndpoint:
    """Sans-IO MAVLink endpoint of one vehicle: ``receive`` bytes, ``pump`` bytes, per link."""

    def __init__(
        self,
        facade: FirmwareFacade,
        config: EndpointConfig | None = None,
        reboot: Callable[[], FirmwareFacade] | None = None,
        logs: LogStore | None = None,
    ) -> None:
        """``logs``: the vehicle's log directory, served by FTP and the log protocol (None:
        no logs)."""
        self._fw = facade
        self._reboot = reboot
        """MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: reboots the vehicle and returns its new facade
        (None: the command is unsupported)."""
        self._reboot_pending = False
        self.config = cfg = config or EndpointConfig()
        self.stats = EndpointStats()
        self._ident = Identity(
            autopilot=cfg.autopilot,
            uid=stable_uid(cfg.sysid) if cfg.uid is None else cfg.uid,
            epoch_unix_us=cfg.epoch_unix_us,
            capabilities=CAPABILITIES | hgar.MAV_PROTOCOL_CAPABILITY_FTP,
        )
        self._registry = facade.params
        # MAVLink FTP, component metadata and the log protocol (docs/mavlink.md 3.9-3.11)
        store = logs or LogStore()
        self._metadata = ComponentMetadata.build(d for d, _ in facade.params.items())
        self._ftp = FtpServer(
            vehicle_tree(facade.params, self._metadata, store), cfg.sysid, cfg.compid
        )
        self._logs = LogService(store, cfg.sysid, cfg.compid)
        self._params = ParamProtocol(facade.params, cfg.param_interval_us, cfg.param_burst)
        self._missions = MissionService(
            self._submit,
            cfg.mission_timeout_us,
            cfg.mission_max_items,
            cfg.mission_retry_min_us,
            cfg.mission_retry_max_us,
        )
        self._dedupe = cmds.CommandDeduper(cfg.command_dedupe_us)
        self._long: dict[LongCommand, cmds.PendingLongCommand] = {}
        self._links: dict[Hashable, _Link] = {}
        self._parked: dict[Hashable, _Link] = {}
        self._new_gcs_links: list[Hashable] = []
        self._link_counter = 0
        self._snap: TelemetrySnapshot | None = None
        self._snap_t: int | None = None
        self._polled_t: int | None = None
        self._rates_dirty = False
        self._chunk_id = 0
        self.signing: SigningGuard | None = None
        """Signing clock, replay table and drop counters (None: signing off)."""
        if cfg.signing is not None:
            self.signing = SigningGuard(cfg.signing, cfg.epoch_unix_us or 0, cfg.unix_clock_us)
        self._signing_announced: set[Verdict] = set()
        self._rx_queue: FairQueue[tuple[int, bytes]] = FairQueue(
            cfg.rx_budget_frames, cfg.rx_queue_datagrams, cfg.rx_queue_bytes
        )
        facade.params.subscribe("SR_", self._on_rate_param)
        self._handlers: dict[int, Callable[[_Link, Any, int], None]] = {
            hgar.MAVLINK_MSG_ID_HEARTBEAT: self._on_heartbeat,
            hgar.MAVLINK_MSG_ID_PARAM_REQUEST_LIST: self._on_param_request_list,
            hgar.MAVLINK_MSG_ID_PARAM_REQUEST_READ: self._on_param_request_read,
            hgar.MAVLINK_MSG_ID_PARAM_SET: self._on_param_set,
            hgar.MAVLINK_MSG_ID_COMMAND_LONG: self._on_command_long,
            hgar.MAVLINK_MSG_ID_COMMAND_INT: self._on_command_int,
            hgar.MAVLINK_MSG_ID_MISSION_COUNT: self._on_mission_count,
            hgar.MAVLINK_MSG_ID_MISSION_ITEM_INT: self._on_mission_item_int,
            hgar.MAVLINK_MSG_ID_MISSION_ITEM: self._on_mission_item,
            hgar.MAVLINK_MSG_ID_MISSION_REQUEST_LIST: self._on_mission_request_list,
            hgar.MAVLINK_MSG_ID_MISSION_REQUEST_INT: self._on_mission_request_int,
            hgar.MAVLINK_MSG_ID_MISSION_REQUEST: self._on_mission_request,
            hgar.MAVLINK_MSG_ID_MISSION_ACK: self._on_mission_ack,
            hgar.MAVLINK_MSG_ID_MISSION_CLEAR_ALL: self._on_mission_clear_all,
            hgar.MAVLINK_MSG_ID_MISSION_SET_CURRENT: self._on_mission_set_current,
            hgar.MAVLINK_MSG_ID_SET_MODE: self._on_set_mode,
            hgar.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED: self._on_target_local,
            hgar.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT: self._on_target_global,
            hgar.MAVLINK_MSG_ID_MANUAL_CONTROL: self._on_manual_control,
            hgar.MAVLINK_MSG_ID_TIMESYNC: self._on_timesync,
            hgar.MAVLINK_MSG_ID_COMMAND_CANCEL: self._on_command_cancel,
            hgar.MAVLINK_MSG_ID_SETUP_SIGNING: self._on_setup_signing,
            hgar.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL: self._on_ftp,
            hgar.MAVLINK_MSG_ID_LOG_REQUEST_LIST: self._on_log_request_list,
            hgar.MAVLINK_MSG_ID_LOG_REQUEST_DATA: self._on_log_request_data,
            hgar.MAVLINK_MSG_ID_LOG_REQUEST_END: self._on_log_request_end,
            hgar.MAVLINK_MSG_ID_LOG_ERASE: self._on_log_erase,
        }
        self._filter = HeaderFilter(cfg.sysid, self._handlers)
        self._metadata_messages: dict[int, Callable[[int], Any]] = {
            hgar.MAVLINK_MSG_ID_COMPONENT_METADATA: self._metadata.component_metadata,
            hgar.MAVLINK_MSG_ID_COMPONENT_INFORMATION: self._metadata.component_information,
        }
        self._local_commands: dict[int, Callable[[_Link, cmds.CommandArgs, int], _Answer]] = {
            hgar.MAV_CMD_REQUEST_MESSAGE: self._cmd_request_message,
            hgar.MAV_CMD_SET_MESSAGE_INTERVAL: self._cmd_set_message_interval,
            hgar.MAV_CMD_GET_MESSAGE_INTERVAL: self._cmd_get_message_interval,
            hgar.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._cmd_autopilot_capabilities,
            hgar.MAV_CMD_REQUEST_PROTOCOL_VERSION: self._cmd_protocol_version,
            hgar.MAV_CMD_GET_HOME_POSITION: self._cmd_get_home_position,
            hgar.MAV_CMD_INJECT_FAILURE: self._cmd_inject_failure,
            hgar.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: self._cmd_reboot,
        }

    # ------------------------------------------------------------------- links

    def add_link(self, link: Hashable, t_us: int = 0) -> None:
        """Create ``link`` (idempotent), or bring back a parked one with what it kept. Links
        also appear on first ``receive``/``pump``."""
        if link in self._links:
            return
        parked = self._parked.pop(link, None)
        if parked is None:
            self._new_link(link, t_us)
        else:
            self._links[link] = parked

    def remove_link(self, link: Hashable, park: bool = False) -> None:
        """Forget ``link``: its transfers are abandoned (an upload leaves the old plan intact).

        ``park``: keep what the peer chose -- stream intervals (SET_MESSAGE_INTERVAL), the
        outgoing sequence and signing state, the mission flavour and round-trip estimate -- until
        ``add_link`` brings the link back (a ground station re-learned after its link was
        forgotten keeps its overrides) or it is removed for good. A parked link gets nothing:
        no events, no streams."""
        lk = self._links.pop(link, None)
        self._parked.pop(link, None)
        self._rx_queue.forget(link)
        self._ftp.forget(link)
        self._logs.forget(link)
        self._dedupe.forget_link(link)
        for name in [n for n, lc in self._long.items() if lc.link == link]:
            del self._long[name]
        if park and lk is not None:
            lk.rx.clear()
            lk.outbox.frames.clear()
            lk.param_cursor = ParamListCursor()
            lk.missions.upload = lk.missions.completed = lk.missions.download = None
            self._parked[link] = lk

    def is_gcs_link(self, link: Hashable) -> bool:
        """True once ``link`` carried GCS traffic (any handled message but ``NOT_GCS_TRAFFIC``)."""
        lk = self._links.get(link) or self._parked.get(link)
        return lk is not None and lk.gcs

    def take_new_gcs_links(self) -> list[Hashable]:
        """Links seen carrying GCS traffic for the first time since the last call."""
        if not self._new_gcs_links:
            return []
        out, self._new_gcs_links = self._new_gcs_links, []
        return out

    def links(self) -> tuple[Hashable, ...]:
        return tuple(self._links)

    def _new_link(self, key: Hashable, t_us: int) -> _Link:
        cfg = self.config
        outbox = _Outbox(cfg.outbox_max)
        mav = hgar.MAVLink(outbox, cfg.sysid, cfg.compid)
        signed = self.signing is not None
        if self.signing is not None:
            self.signing.attach(mav, self._link_counter)
        self._link_counter += 1
        link = _Link(key, mav, outbox, streams.StreamSchedule(self._registry, t_us), signed)
        self._links[key] = link
        return link

    def _link(self, key: Hashable, t_us: int) -> _Link:
        link = self._links.get(key)
        return link if link is not None else self._new_link(key, t_us)

    def _clock(self, link: _Link, t_us: int) -> None:
        if self.signing is not None:
            self.signing.stamp(link.mav, t_us)

    # ------------------------------------------------------------------- receive

    def receive(self, data: bytes, t_us: int, link: Hashable = DEFAULT_LINK) -> list[bytes]:
        """Feed bytes that arrived on ``link`` at ``t_us`` and handle them now, outside the
        per-tick budget (what ``receive_datagrams`` left queued on the link first); replies wait
        for the next ``pump``.

        Returns the frames it accepted (CRC-valid, signature checked when signing is on, then
        decoded or counted by the pre-filter), which is exactly what a telemetry log of the
        traffic may hold. Never raises: undecodable bytes are skipped and counted in ``stats``.
        """
        lk = self._link(link, t_us)
        self._clock(lk, t_us)
        accepted: list[bytes] = []
        for kind, item in [*self._rx_queue.take_all(link), (_DATAGRAM, data)]:
            if kind == _FRAME:
                if self._handle(lk, item, t_us):
                    accepted.append(item)
                continue
            for frame in self._admitted(lk, item, t_us, accepted):
                if self._handle(lk, frame, t_us):
                    accepted.append(frame)
        return accepted

    def receive_datagrams(
        self, datagrams: Iterable[tuple[Hashable, bytes]], t_us: int
    ) -> list[bytes]:
        """Queue the (link, bytes) datagrams that arrived for the tick at ``t_us`` and serve
        what the tick's budget allows (``EndpointConfig.rx_budget_frames``, round robin between
        links): the rest waits in its link's queue for the next calls; call with no datagrams
        while ``rx_backlog`` to serve it. Returns the frames accepted by this call (those
        counted by the pre-filter and those handled), for the log; never raises."""
        queue = self._rx_queue
        # Runs of one link's datagrams (a flood's) are queued in one call each.
        run_key: Hashable = None
        run: list[tuple[int, bytes]] = []
        sizes: list[int] = []
        for key, data in datagrams:
            if key is not run_key:
                if run:
                    queue.push_all(run_key, run, sizes, t_us)
                    run, sizes = [], []
                run_key = key
                self._link(key, t_us)
            run.append((_DATAGRAM, data))
            sizes.append(len(data))
        if run:
            queue.push_all(run_key, run, sizes, t_us)
        accepted: list[bytes] = []
        links = self._links
        for key, (kind, item) in queue.serve(t_us, _rx_cost):
            lk = links.get(key)
            if lk is None:
                continue
            if kind == _FRAME:
                self._clock(lk, t_us)
                if self._handle(lk, item, t_us):
                    accepted.append(item)
            else:
                queue.release(key, len(item))
                frames = self._admitted(lk, item, t_us, accepted)
                queue.push_front(key, [(_FRAME, f) for f in frames], t_us)
        return accepted

    def _admitted(self, lk: _Link, data: bytes, t_us: int, accepted: list[bytes]) -> list[bytes]:
        """Frame ``data`` on ``lk`` and judge each frame (``_admit``): the frames to handle, in
        order; those counted by the pre-filter are appended to ``accepted``."""
        out = []
        for frame in self._frames(lk, data, t_us):
            kind = self._admit(frame, t_us)
            if kind is RxClass.HANDLE:
                out.append(frame)
            elif kind is not None:
                accepted.append(frame)
        return out

    @property
    def rx_backlog(self) -> int:
        """Received datagrams and frames waiting for a tick's budget (``receive_datagrams``)."""
        return len(self._rx_queue)

    @property
    def rx_budget(self) -> BudgetCounters:
        """What the per-tick receive budget served, deferred and dropped."""
        return self._rx_queue.counters

    def _frames(self, lk: _Link, data: bytes, t_us: int) -> list[bytes]:
        """The CRC-valid frames completed by ``data`` on ``lk`` (partial ones kept)."""
        try:
            rx = lk.rx
            if not rx and data and is_whole_frame(data):
                # Nothing held from earlier datagrams and one whole frame: that frame, without
                # the buffer's copies (split_frames would give the same).
                return [bytes(data)]
            rx += data
            overflow = len(rx) - self.config.rx_buffer_max
            if overflow > 0:
                del rx[:overflow]
                self.stats.bytes_skipped += overflow
            frames, consumed, skipped = split_frames(rx)
            del rx[:consumed]
            self.stats.bytes_skipped += skipped
        except Exception as exc:
            self._fault("receive", exc, t_us)
            return []
        return frames

    def _admit(self, frame: bytes, t_us: int) -> RxClass | None:
        """Judge one CRC-valid frame before any decode: None when signing refuses it, else its
        pre-filter class; a frame not to handle is counted here (accepted, never decoded)."""
        stats = self.stats
        if self.signing is not None:
            verdict = self.signing.check(frame, t_us)
            if not verdict.accepted:
                stats.frames_rejected += 1
                self._announce_signing_drop(verdict, frame, t_us)
                return None
        kind = self._filter.classify(frame)
        if kind is not RxClass.HANDLE:
            # CRC-valid (the framer checked it with the message's CRC extra) and nothing the
            # vehicle would do with it: not decoded (docs/mavlink.md 2, "Load").
            stats.frames_in += 1
            stats.not_decoded[kind] += 1
        return kind

    def _handle(self, link: _Link, frame: bytes, t_us: int) -> bool:
        """Decode and handle one admitted frame; False when decoding refused it."""
        stats = self.stats
        msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16) if frame[0] == STX_V2 else frame[5]
        try:
            msg = link.mav.decode(bytearray(frame))
        except Exception:
            stats.frames_rejected += 1
            return False
        stats.frames_in += 1
        try:
            handler = self._handlers.get(msg_id)
            if handler is not None:
                if not link.gcs and msg_id not in NOT_GCS_TRAFFIC:
                    link.gcs = True
                    self._new_gcs_links.append(link.key)
                handler(link, msg, t_us)
        except Exception as exc:
            self._fault(f"{msg.get_type()} handler", exc, t_us)
        if self._reboot_pending:  # after the ACK is queued, as a real autopilot answers first
            self._reboot_pending = False
            self._do_reboot(t_us)
        return True

    def _announce_signing_drop(self, verdict: Verdict, frame: bytes, t_us: int) -> None:
        """The first drop of each reason is announced on every link (docs/mavlink.md 3.8)."""
        if verdict in self._signing_announced:
            return
        self._signing_announced.add(verdict)
        v2 = frame[0] == STX_V2
        msg_id = frame[7] | (frame[8] << 8) | (frame[9] << 16) if v2 else frame[5]
        cls = hgar.mavlink_map.get(msg_id)
        name = cls.msgname if cls is not None else str(msg_id)
        sender = f"{frame[5]}/{frame[6]}" if v2 else f"{frame[3]}/{frame[4]}"
        text = f"Signing: dropped {verdict.value} {name} from {sender}"
        for lk in self._links.values():
            self._clock(lk, t_us)
            self._notify(lk, Severity.WARNING, text)

    def _on_setup_signing(self, link: _Link, msg: Any, t_us: int) -> None:
        """SETUP_SIGNING (256): a new key from a key holder; never enables signing (3.8)."""
        if not self._for_us(msg.target_system, msg.target_component):
            return
        guard = self.signing
        if guard is None:
            self._notify(link, Severity.WARNING, "SETUP_SIGNING ignored: start with --signing-key")
            return
        refusal = guard.setup(bytes(msg.secret_key), msg.initial_timestamp)
        if refusal is not None:
            self._notify(link, Severity.WARNING, refusal)
            return
        sender = f"{msg.get_srcSystem()}/{msg.get_srcComponent()}"
        for lk in self._links.values():
            self._clock(lk, t_us)
            self._notify(lk, Severity.NOTICE, f"Signing key changed by {sender}")

    def _fault(self, where: str, exc: Exception, t_us: int) -> None:
        """Contain an exception raised in ``where``: count it by kind, log its traceback at
        debug level, and announce the first of each kind on every link; the vehicle goes on."""
        self.stats.handler_errors += 1
        kind = f"{where}: {type(exc).__name__}"
        faults = self.stats.faults
        n = faults.get(kind, 0)
        faults[kind] = n + 1
        LOG.debug("contained fault in %s (t_us %d)", where, t_us, exc_info=exc)
        if n == 0:
            text = f"Internal error in {kind}; contained, vehicle continues"
            for lk in self._links.values():
                self._clock(lk, t_us)
                self._notify(lk, Severity.ERROR, text)

    def _do_reboot(self, t_us: int) -> None:
        """Swap in the rebooted vehicle's facade; what belonged to the old firmware is dropped
        (running long commands, remembered results, the snapshot). Plans survive, as PX4's
        storage does: the composition root hands them to the new firmware."""
        assert self._reboot is not None
        try:
            self._fw = self._reboot()
        except Exception as exc:
            self._fault("reboot", exc, t_us)
            return
        self._snap = None
        self._long.clear()
        self._dedupe = cmds.CommandDeduper(self.config.command_dedupe_us)
        for lk in self._links.values():
            lk.last_landed = None

    def _for_us(self, target_system: int, target_component: int) -> bool:
        cfg = self.config
        return target_system in (0, cfg.sysid) and target_component in (0, cfg.compid)

    # ------------------------------------------------------------------- facade access

    def _submit(self, cmd: Command) -> CommandResult:
        self._snap = None
        try:
            return self._fw.handle_command(cmd)
        except Exception as exc:
            self._fault(f"firmware {type(cmd).__name__}", exc, self._polled_t or 0)
            return CommandResult(Result.FAILED, f"internal error: {type(exc).__name__}: {exc}")

    def _snapshot(self, t_us: int) -> TelemetrySnapshot | None:
        """The facade's snapshot, cached for one ``t_us`` (and dropped after any command).

        None while the firmware has no state to report (before its first update the real
        firmware refuses ``snapshot()``): streams pause and requests needing state are refused.
        """
        snap = self._snap
        if snap is None or self._snap_t != t_us:
            try:
                snap = self._fw.snapshot()
            except Exception:
                self.stats.snapshot_errors += 1
                return None
            self._snap = snap
            self._snap_t = t_us
        return snap

    def _progress(self, t_us: int) -> int | None:
        snap = self._snapshot(t_us)
        return None if snap is None else snap.transform_progress

    def _notify(self, link: _Link, severity: Severity, text: str) -> None:
        self._chunk_id = (self._chunk_id + 1) & 0xFFFF
        for m in streams.statustext_messages(severity, text, self._chunk_id):
            link.send(m)

    def announce(self, severity: Severity, text: str, t_us: int) -> None:
        """A STATUSTEXT of the emulator's own (not the firmware's) on every link, at ``t_us``."""
        for lk in self._links.values():
            self._clock(lk, t_us)
            self._notify(lk, severity, text)

    def _on_rate_param(self, name: str, value: float) -> None:
        self._rates_dirty = True

    # ------------------------------------------------------------------- pump

    def pump(self, t_us: int, link: Hashable = DEFAULT_LINK) -> list[bytes]:
        """Frames to send on ``link`` now: replies, events, paced parameters, due streams."""
        lk = self._links.get(link)
        if lk is None:
            lk = self._new_link(link, t_us)
        if self._polled_t != t_us:
            self._poll(t_us)
        return self._pump_link(lk, t_us, {})

    def pump_links(
        self, t_us: int, links: Iterable[Hashable]
    ) -> list[tuple[Hashable, list[bytes]]]:
        """``pump`` each of ``links`` in order, batched: (link, frames) for those with frames.

        The same frames as one ``pump`` per link, for less work per tick: a link with nothing
        queued, no transfer running and no stream due is skipped after a few comparisons, and a
        stream due on several links in this tick is built once from the snapshot and packed
        per link (each link keeps its own sequence numbers and signature).
        """
        if self._polled_t != t_us:
            self._poll(t_us)
        by_key = self._links
        ftp, logs = self._ftp.active, self._logs.active
        built: _Built = {}
        out: list[tuple[Hashable, list[bytes]]] = []
        for key in links:
            lk = by_key.get(key)
            if lk is None:
                lk = self._new_link(key, t_us)
            elif (
                t_us < lk.streams.earliest_us
                and not lk.outbox.frames
                and lk.missions.upload is None
                and lk.param_cursor.next_index < 0
                and key not in ftp
                and key not in logs
            ):
                continue
            frames = self._pump_link(lk, t_us, built)
            if frames:
                out.append((key, frames))
        return out

    def pump_all(self, t_us: int) -> dict[Hashable, list[bytes]]:
        """``pump`` every link; links with nothing to send are left out."""
        return dict(self.pump_links(t_us, list(self._links)))

    def _pump_link(self, lk: _Link, t_us: int, built: _Built) -> list[bytes]:
        """One link's frames at ``t_us`` (the tick's events already polled); ``built`` caches
        the stream messages built in this tick, shared by the links pumped with it."""
        self._clock(lk, t_us)
        send = lk.send
        try:
            if lk.missions.upload is not None:
                self._missions.poll(
                    lk.missions, t_us, send, lambda sev, text: self._notify(lk, sev, text)
                )
            if lk.param_cursor.next_index >= 0:
                for m in self._params.pump(lk.param_cursor, t_us):
                    send(m)
        except Exception as exc:
            self._fault("transfer timers", exc, t_us)
        key = lk.key
        try:
            if key in self._ftp.active:
                self._ftp.pump(key, t_us, send)
            if key in self._logs.active:
                self._logs.pump(key, t_us, send)
        except Exception as exc:
            self._fault("file transfers", exc, t_us)
        sched = lk.streams
        if t_us >= sched.earliest_us:
            snap = self._snapshot(t_us)
            if snap is not None:  # else the due streams wait for the firmware's first state
                self._send_streams(lk, sched.due(t_us), snap, t_us, built)
        frames = lk.outbox.frames
        if not frames:
            return []
        out = list(frames)
        frames.clear()
        self.stats.frames_out += len(out)
        return out

    def _send_streams(
        self,
        link: _Link,
        due: list[int],
        snap: TelemetrySnapshot,
        t_us: int,
        built: _Built,
    ) -> None:
        ident = self._ident
        send = link.send
        table = streams.MESSAGES
        signed = link.signed
        stamp: list[bytes] = []
        """Frames packed for an earlier link, to restamp for this one, in order."""
        for i in due:
            try:
                msgs = built.get(i)
                if msgs is None:
                    # Built from the snapshot and t_us only, so every link due in this tick
                    # sends the same messages: packed by pymavlink on the first unsigned link,
                    # then that frame restamped with each further link's sequence number (a
                    # signed link packs its own: its signature covers the frame).
                    msgs = built[i] = tuple(
                        [m, None] for m in table[i].build(ident, snap, t_us, 0) or ()
                    )
                for entry in msgs:
                    frame = entry[1]
                    if frame is None or signed:
                        if stamp:
                            self._send_restamped(link, stamp)
                            stamp = []
                        send(entry[0])
                        if not signed:
                            last = link.outbox.frames[-1]
                            if last[0] == STX_V2 and not last[2] & IFLAG_SIGNED:
                                entry[1] = last
                    else:
                        stamp.append(frame)
            except Exception as exc:
                self.stats.encode_errors += 1
                self._fault(f"{table[i].name} stream", exc, t_us)
        if stamp:
            self._send_restamped(link, stamp)
        landed = int(snap.landed_state)
        if landed != link.last_landed:
            ess = hgar.MAVLINK_MSG_ID_EXTENDED_SYS_STATE
            if link.last_landed is not None and link.streams.interval_us(ess) > 0:
                for m in streams.extended_sys_state(ident, snap, t_us, 0):
                    send(m)
            link.last_landed = landed

    @staticmethod
    def _send_restamped(link: _Link, frames: list[bytes]) -> None:
        """Queue ``frames`` on ``link`` with the link's next sequence numbers, as ``mav.send``
        would have packed them."""
        mav = link.mav
        out = restamp_frames(frames, mav.seq)
        link.outbox.frames.extend(out)
        mav.seq = (mav.seq + len(out)) % 256
        mav.total_packets_sent += len(out)
        mav.total_bytes_sent += sum(map(len, out))

    def _poll(self, t_us: int) -> None:
        """Once per distinct pump time: firmware events to every link, long-command progress."""
        self._polled_t = t_us
        if self._rates_dirty:
            self._rates_dirty = False
            for lk in self._links.values():
                lk.streams.refresh_defaults(self._registry, t_us)
        try:
            events = self._fw.drain_events()
        except Exception as exc:
            self._fault("firmware events", exc, t_us)
            events = []
        for ev in events:
            try:
                self._on_event(ev, t_us)
            except Exception as exc:
                self._fault(f"{type(ev).__name__} event", exc, t_us)
        interval = self.config.progress_interval_us
        for lc in self._long.values():
            if t_us - lc.last_progress_us >= interval:
                lc.last_progress_us = t_us
                lk = self._links.get(lc.link)
                if lk is not None:
                    progress = self._progress(t_us)
                    self._clock(lk, t_us)
                    lk.send(
                        cmds.ack_message(
                            lc.command,
                            CommandResult(Result.IN_PROGRESS, progress=progress),
                            lc.sender_system,
                            lc.sender_component,
                        )
                    )

    def _on_event(self, ev: Event, t_us: int) -> None:
        links = list(self._links.values())
        for lk in links:
            self._clock(lk, t_us)
        if isinstance(ev, StatusEvent):
            for lk in links:
                self._notify(lk, ev.severity, ev.text)
        elif isinstance(ev, LongCommandFinished):
            self._finish_long(ev, t_us)
        elif isinstance(ev, MissionItemReached):
            for lk in links:
                lk.send(hgar.MAVLink_mission_item_reached_message(ev.seq))
        elif isinstance(ev, MissionCurrentChanged):
            self._broadcast_mission_current(t_us, ev.seq)

    def _broadcast_mission_current(self, t_us: int, seq: int | None = None) -> None:
        snap = self._snapshot(t_us)
        if snap is None:
            return
        (msg,) = streams.mission_current(self._ident, snap, t_us, 0)
        if seq is not None:
            msg.seq = seq
        for lk in self._links.values():
            self._clock(lk, t_us)
            lk.send(msg)

    def _finish_long(self, ev: LongCommandFinished, t_us: int) -> None:
        lc = self._long.pop(ev.command, None)
        if lc is None:
            return
        result = CommandResult(ev.result, ev.reason)
        self._dedupe.finish(lc.link, lc.key, t_us, result)
        lk = self._links.get(lc.link)
        if lk is None:
            return
        recent = lk.recent_commands
        for frame, (key, _) in list(recent.items()):
            if key == lc.key:
                recent[frame] = (key, result)
        # The state the command promised goes out just before its final ACK, so a client's
        # latest HEARTBEAT / EXTENDED_SYS_STATE / HGAR_STATUS already shows it when the ACK
        # arrives (docs/architecture.md 3), not up to one stream period later.
        snap = self._snapshot(t_us)
        if snap is not None:
            for mdef in _FINAL_ACK_STATE:
                for msg in mdef.build(self._ident, snap, t_us, 0) or ():
                    lk.send(msg)
        lk.send(cmds.ack_message(lc.command, result, lc.sender_system, lc.sender_component))
        if ev.result in _REFUSALS and ev.reason:
            self._notify(lk, Severity.WARNING, ev.reason)

    # ------------------------------------------------------------------- heartbeat, time

    def _on_heartbeat(self, link: _Link, msg: Any, t_us: int) -> None:
        if is_gcs_heartbeat(msg):
            self._submit(GcsHeartbeat())

    def _on_timesync(self, link: _Link, msg: Any, t_us: int) -> None:
        if msg.tc1 == 0:
            link.send(hgar.MAVLink_timesync_message(convert.us_to_ns(t_us), msg.ts1))

    # ------------------------------------------------------------------- files and logs

    def _on_ftp(self, link: _Link, msg: Any, t_us: int) -> None:
        self._ftp.handle(link.key, msg, t_us, link.send)

    def _on_log_request_list(self, link: _Link, msg: Any, t_us: int) -> None:
        self._logs.on_request_list(link.key, msg, t_us, link.send)

    def _on_log_request_data(self, link: _Link, msg: Any, t_us: int) -> None:
        self._logs.on_request_data(link.key, msg, t_us, link.send)

    def _on_log_request_end(self, link: _Link, msg: Any, t_us: int) -> None:
        self._logs.on_request_end(link.key, msg, t_us, link.send)

    def _on_log_erase(self, link: _Link, msg: Any, t_us: int) -> None:
        self._logs.on_erase(
            link.key, msg, t_us, lambda text: self._notify(link, Severity.WARNING, text)
        )

    # ------------------------------------------------------------------- parameters

    def _on_param_request_list(self, link: _Link, msg: Any, t_us: int) -> None:
        if self._for_us(msg.target_system, msg.target_component):
            self._params.start_list(link.param_cursor)

    def _on_param_request_read(self, link: _Link, msg: Any, t_us: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            return
        reply = self._params.read(msg.param_id, msg.param_index)
        if isinstance(reply, ParamRefusal):
            self._param_refused(link, msg, reply, Severity.INFO)
        else:
            link.send(reply)

    def _on_param_set(self, link: _Link, msg: Any, t_us: int) -> None:
        if not self._for_us(msg.target_system, msg.target_component):
            return
        raw4 = payload(msg.get_msgbuf(), 4)[:4]
        outcome = self._params.set(msg.param_id, msg.param_type, raw4)
        if outcome.reply is not None:
            link.send(outcome.reply)
            if outcome.changed:
                for other in self._links.values():
                    if other is not link:
                        self._clock(other, t_us)
                        other.send(outcome.reply)
        if outcome.refusal is not None:
            self._param_refused(link, msg, outcome.refusal, Severity.WARNING)

    def _param_refused(
        self, link: _Link, msg: Any, refusal: ParamRefusal, severity: Severity
    ) -> None:
        """PARAM_ERROR to the requester (after the PARAM_VALUE echo, if any), then the reason."""
        link.send(refusal.message(*self._peer(msg)))
        self._notify(link, severity, refusal.reason)

    # ------------------------------------------------------------------- commands

    def _on_command_long(self, link: _Link, msg: Any, t_us: int) -> None:
        if self._for_us(msg.target_system, msg.target_component):
            self._on_command(link, cmds.CommandArgs.from_long(msg), t_us, _frame_key(link, msg))

    def _on_command_int(self, link: _Link, msg: Any, t_us: int) -> None:
        if self._for_us(msg.target_system, msg.target_component):
            self._on_command(link, cmds.CommandArgs.from_int(msg), t_us, _frame_key(link, msg))

    def _on_command(
        self,
        link: _Link,
        args: cmds.CommandArgs,
        t_us: int,
        frame: tuple[bytes, bool] = (b"", False),
    ) -> None:
        """Answer a command; execute it unless it is a copy of one already executed: a resend
        (``CommandDeduper``: the sender's last command, within its window) or a network
        duplicate of any of the link's recent command frames (identical bytes, whatever came
        between: a link that duplicates and reorders must not take off twice)."""
        local = self._local_commands.get(args.command)
        if local is not None:
            # Requests answered here have no side effect: a repeat is a new question (its
            # answer may have changed), so they are executed every time, never deduplicated.
            try:
                result, follow_ups = local(link, args, t_us)
            except cmds.CommandRefusedError as exc:
                result, follow_ups = CommandResult(exc.result, exc.reason), ()
            self._ack(link, args, result)
            for m in follow_ups:
                link.send(m)
            if result.result in _REFUSALS and result.reason:
                self._notify(link, Severity.WARNING, result.reason)
            return
        key = args.dedupe_key()
        cached = self._dedupe.lookup(link.key, key, t_us, args.confirmation)
        raw, numbered = frame
        if cached is None and numbered and raw in link.recent_commands:
            cached = link.recent_commands[raw][1]
        if cached is not None:
            self.stats.command_repeats += 1
            if cached.result is Result.IN_PROGRESS:
                cached = CommandResult(Result.IN_PROGRESS, progress=self._progress(t_us))
            self._ack(link, args, cached)
            return
        result = self._execute(args, t_us)
        self.stats.commands_executed += 1
        self._dedupe.remember(link.key, key, t_us, result, args.confirmation)
        if raw:
            recent = link.recent_commands
            recent[raw] = (key, result)
            if len(recent) > RECENT_COMMAND_FRAMES:
                del recent[next(iter(recent))]
        self._ack(link, args, result)
        if result.result is Result.IN_PROGRESS:
            name = cmds.LONG_COMMANDS.get(args.command)
            if name is not None:
                self._long[name] = cmds.PendingLongCommand(
                    link.key,
                    args.command,
                    name,
                    args.sender_system,
                    args.sender_component,
                    key,
                    t_us,
                )
        if result.result in _REFUSALS and result.reason:
            self._notify(link, Severity.WARNING, result.reason)

    def _ack(self, link: _Link, args: cmds.CommandArgs, result: CommandResult) -> None:
        link.send(cmds.ack_message(args.command, result, args.sender_system, args.sender_component))

    def _execute(self, args: cmds.CommandArgs, t_us: int) -> CommandResult:
        mapper = cmds.FACADE_COMMANDS.get(args.command)
        if mapper is None:
            return CommandResult(Result.UNSUPPORTED, f"command {args.command} unsupported")
        try:
            cmd = mapper(args, self._snapshot(t_us))
        except cmds.CommandRefusedError as exc:
            return CommandResult(exc.result, exc.reason)
        if cmd is None:
            return CommandResult(Result.ACCEPTED)
        return self._submit(cmd)

    def _on_command_cancel(self, link: _Link, msg: Any, t_us: int) -> None:
        """COMMAND_CANCEL (message 80)."""
        self._cancel(link, msg.command, msg.target_system, msg.target_component)

    def _cancel(self, link: _Link, command: int, target_system: int, target_component: int) -> None:
        """Cancel a running long command; its final ACK (CANCELLED) follows the firmware's
        LongCommandFinished. A cancel for nothing running is ignored, as the spec allows."""
        if not self._for_us(target_system, target_component):
            return
        name = cmds.LONG_COMMANDS.get(command)
        if name is None or name not in self._long:
            return
        result = self._submit(CancelTransform())
        if not result.ok and result.reason:
            self._notify(link, Severity.WARNING, result.reason)

    # --------------------------------------------------- commands answered by the endpoint

    def _message_id(self, value: float) -> int:
        msg_id = cmds.required(value, "message id (param1)")
        if msg_id != int(msg_id) or not 0 <= msg_id <= _MESSAGE_ID_MAX:
            raise cmds.CommandRefusedError(f"message id {msg_id!r} invalid")
        return int(msg_id)

    def _one_shot(self, msg_id: int, index: int, t_us: int) -> tuple[Any, ...]:
        mdef = streams.MESSAGES_BY_ID.get(msg_id)
        metadata = self._metadata_messages.get(msg_id)
        if metadata is not None:
            return (metadata(convert.time_boot_ms(t_us)),)
        if mdef is None:
            raise cmds.CommandRefusedError(f"message {msg_id} cannot be produced")
        snap = self._snapshot(t_us)
        if snap is None:
            raise cmds.CommandRefusedError(cmds.NO_STATE, Result.TEMPORARILY_REJECTED)
        msgs = mdef.build(self._ident, snap, t_us, index)
        if msgs is None:
            raise cmds.CommandRefusedError(f"{mdef.name} index {index} out of range")
        return msgs

    def _cmd_request_message(self, link: _Link, a: cmds.CommandArgs, t_us: int) -> _Answer:
        msg_id = self._message_id(a.params[0])
        index = cmds.optional(a.params[1], "index (param2)")
        return _ACCEPTED, self._one_shot(msg_id, 0 if index is None else int(index), t_us)

    def _cmd_set_message_interval(self, link: _Link, a: cmds.CommandArgs, t_us: int) -> _Answer:
        msg_id = self._message_id(a.params[0])
        interval = cmds.required(a.params[1], "interval (param2, us)")
        if interval < 0.0 and interval != -1.0:
            raise cmds.CommandRefusedError(f"interval {interval:g} us invalid (-1 off, 0 default)")
        # A float parameter carries rates as 1e6 / Hz (MAVSDK: 3 Hz -> 333333.34 us): round to
        # the nearest microsecond as PX4 does; a positive fraction is at least 1 us, never 0
        # ("default").
        if interval > 0.0:
            us = max(1, math.floor(interval + 0.5))
        else:
            us = -1 if interval < 0.0 else 0
        if not link.streams.set_interval(msg_id, us, t_us):
            raise cmds.CommandRefusedError(f"message {msg_id} cannot be streamed")
        return _ACCEPTED, ()

    def _cmd_get_message_interval(self, link: _Link, a: cmds.CommandArgs, t_us: int) -> _Answer:
        msg_id = self._message_id(a.params[0])
        if msg_id > _MESSAGE_INTERVAL_ID_MAX:
            # MESSAGE_INTERVAL.message_id is 16 bits: refused before any ACK, never ACCEPTED
            # and then lost in the encoder.
            raise cmds.CommandRefusedError(
                f"message {msg_id} cannot be reported: MESSAGE_INTERVAL carries ids up to "
                f"{_MESSAGE_INTERVAL_ID_MAX}"
            )
        reply = hgar.MAVLink_message_interval_message(msg_id, link.streams.interval_us(msg_id))
        return _ACCEPTED, (reply,)

    def _cmd_autopilot_capabilities(self, link: _Link, a: cmds.CommandArgs, t_us: int) -> _Answer:
        return _ACCEPTED, self._one_shot(hgar.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, t_us)

    def _cmd_protocol_version(self, link: _Link, a: cmds.CommandArgs, t_us: int) -> _Answer:
        return _ACCEPTED, self._one_shot(hgar.MAVLINK_MSG_ID_PROTOCOL_VERSION, 0, t_us)

    def _cmd_get_home_position(self, link: _Link, a: cmds.CommandArgs, t_us: int) -> _Answer:
        return _ACCEPTED, self._one_shot(hgar.MAVLINK_MSG_ID_HOME_POSITION, 0, t_us)

    def _cmd_inject_failure(self, link: _Link, a: cmds.CommandArgs, t_us: int) -> _Answer:
        p = a.params
        return inject_failure(self._registry, p[0], p[1], p[2]), ()

    def _cmd_reboot(self, link: _Link, a: cmds.CommandArgs, t_us: int) -> _Answer:
        """param1 1: reboot the autopilot (firmware and plant to their boot state, on the
        ground); 0: nothing; anything else (shutdown, bootloader) is unsupported. Refused while
        armed, as PX4 refuses it."""
        action = a.params[0]
        if action == 0.0:
            return _ACCEPTED, ()
        if action != 1.0 or self._reboot is None:
            return CommandResult(Result.UNSUPPORTED, "Only autopilot reboot (param1 1)"), ()
        snap = self._snapshot(t_us)
        if snap is None:
            raise cmds.CommandRefusedError(cmds.NO_STATE, Result.TEMPORARILY_REJECTED)
        if snap.armed:
            raise cmds.CommandRefusedError("Reboot refused: vehicle armed")
        self._reboot_pending = True
        return _ACCEPTED, ()

    # ------------------------------------------------------------------- missions

    def _peer(self, msg: Any) -> tuple[int, int]:
        return msg.get_srcSystem(), msg.get_srcComponent()

    def _notifier(self, link: _Link) -> Callable[[Severity, str], None]:
        return lambda sev, text: self._notify(link, sev, text)

    def _on_mission_count(self, link: _Link, msg: Any, t_us: int) -> None:
        if self._for_us(msg.target_system, msg.target_component):
            self._missions.on_count(
                link.missions, msg, self._peer(msg), t_us, link.send, self._notifier(link)
            )

    # Without a snapshot (no origin, no firmware plan yet) a mission message is left unanswered;
    # the client's own timeout resends it.

    def _on_mission_item_int(self, link: _Link, msg: Any, t_us: int) -> None:
        snap = self._snapshot(t_us)
        if snap is not None and self._for_us(msg.target_system, msg.target_component):
            self._missions.on_item(
                link.missions, msg, self._peer(msg), t_us, snap, link.send, self._notifier(link)
            )

    def _on_mission_item(self, link: _Link, msg: Any, t_us: int) -> None:
        snap = self._snapshot(t_us)
        if snap is not None and self._for_us(msg.target_system, msg.target_component):
            self._missions.on_item(
                link.missions,
                msg,
                self._peer(msg),
                t_us,
                snap,
                link.send,
                self._notifier(link),
                float_items=True,
            )

    def _on_mission_request_list(self, link: _Link, msg: Any, t_us: int) -> None:
        snap = self._snapshot(t_us)
        if snap is not None and self._for_us(msg.target_system, msg.target_component):
            self._missions.on_request_list(link.missions, msg, self._peer(msg), snap, link.send)

    def _on_mission_request_int(self, link: _Link, msg: Any, t_us: int) -> None:
        snap = self._snapshot(t_us)
        if snap is not None and self._for_us(msg.target_system, msg.target_component):
            self._missions.on_request(link.missions, msg, self._peer(msg), snap, link.send)

    def _on_mission_request(self, link: _Link, msg: Any, t_us: int) -> None:
        """The deprecated MISSION_REQUEST: answered with a float MISSION_ITEM, as PX4 does."""
        snap = self._snapshot(t_us)
        if snap is not None and self._for_us(msg.target_system, msg.target_component):
            self._missions.on_request(link.missions, msg, self._peer(msg), snap, link.send, True)

    def _on_mission_ack(self, link: _Link, msg: Any, t_us: int) -> None:
        if self._for_us(msg.target_system, msg.target_component):
            self._missions.on_ack(link.missions, msg)

    def _on_mission_clear_all(self, link: _Link, msg: Any, t_us: int) -> None:
        if self._for_us(msg.target_system, msg.target_component):
            self._missions.on_clear_all(
                link.missions, msg, self._peer(msg), link.send, self._notifier(link)
            )

    def _on_mission_set_current(self, link: _Link, msg: Any, t_us: int) -> None:
        if self._for_us(msg.target_system, msg.target_component):
            if self._missions.on_set_current(msg, self._notifier(link)):
                self._broadcast_mission_current(t_us)

    # ------------------------------------------------------------------- streamed control

    def _on_set_mode(self, link: _Link, msg: Any, t_us: int) -> None:
        if msg.target_system not in (0, self.config.sysid):
            return
        cmd = cmds.set_mode_command(msg)
        result = CommandResult(Result.DENIED, cmd) if isinstance(cmd, str) else self._submit(cmd)
        if not result.ok and result.reason:
            self._notify(link, Severity.WARNING, result.reason)

    # Setpoints need the vehicle's position and origin; without a snapshot one is dropped (they
    # stream at 2 Hz or more).

    def _on_target_local(self, link: _Link, msg: Any, t_us: int) -> None:
        snap = self._snapshot(t_us)
        if snap is not None and self._for_us(msg.target_system, msg.target_component):
            self._setpoint(link, cmds.offboard_from_local(msg, snap))

    def _on_target_global(self, link: _Link, msg: Any, t_us: int) -> None:
        snap = self._snapshot(t_us)
        if snap is not None and self._for_us(msg.target_system, msg.target_component):
            self._setpoint(link, cmds.offboard_from_global(msg, snap))

    def _setpoint(self, link: _Link, sp: Any) -> None:
        if isinstance(sp, str):
            self._notify(link, Severity.WARNING, sp)
            return
        self._submit(sp)

    def _on_manual_control(self, link: _Link, msg: Any, t_us: int) -> None:
        if msg.target in (0, self.config.sysid):
            self._submit(cmds.manual_control(msg))


def _rx_cost(item: tuple[int, bytes]) -> int:
    return _RX_COSTS[item[0]]


def _frame_key(link: _Link, msg: Any) -> tuple[bytes, bool]:
    """The command frame's bytes and whether its sender was seen numbering its command frames
    (two with different sequence numbers): only then is a byte-identical copy a network
    duplicate. A script that packs every frame with sequence 0 sends ARM, DISARM, ARM as
    byte-identical ARMs, and must be armed again."""
    sender = (msg.get_srcSystem(), msg.get_srcComponent())
    seqs = link.command_seqs
    last = seqs.get(sender)
    if last != -1:
        seq = msg.get_seq()
        seqs[sender] = seq if last is None or last == seq else -1
    return bytes(msg.get_msgbuf()), seqs[sender] == -1


_Answer = tuple[CommandResult, tuple[Any, ...]]
_Built = dict[int, tuple[list[Any], ...]]
"""Stream messages built in one tick, by message id: [message, its unsigned packed frame or
None until a link has packed it]."""
_ACCEPTED = CommandResult(Result.ACCEPTED)
