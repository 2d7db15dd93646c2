"""What a failed test shows of its vehicle: console output, a tlog digest, the client's texts.

Role: turn a test vehicle's log files into text sections of a pytest report
(docs/testing.md#when-a-test-fails). The console is the tail of ``hgar-fc``'s stdout and stderr; the
tlog digest is the file's path, its message counts and a time line of what is in it: the commands
the vehicle received, its mode and arming changes, and whatever COMMAND_ACK, MISSION_ACK,
MISSION_ITEM_REACHED and STATUSTEXT the log holds. The vehicle logs its telemetry as one dedicated
link sees it, and answers go to the link that asked, so the STATUSTEXTs the fixture's client
received (refusal reasons) are listed from the client. Times are vehicle seconds: since the first
frame of the log (the vehicle stamps it with start time + vehicle time), and the client's
``time_boot_ms``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

CONSOLE_TAIL_LINES = 200
TIMELINE_MAX_EVENTS = 150
"""The last events of a long log; the counts still cover all of it."""


def tail(text: str, lines: int = CONSOLE_TAIL_LINES) -> str:
    """The last ``lines`` lines of ``text``, saying how many were left out."""
    rows = text.splitlines()
    if len(rows) <= lines:
        return "\n".join(rows)
    return "\n".join([f"[... {len(rows) - lines} earlier lines]", *rows[-lines:]])


def _enum_name(mavlink: Any, enum: str, value: int) -> str:
    entry = mavlink.enums.get(enum, {}).get(value)
    return entry.name if entry is not None else str(value)


def _describe(mavlink: Any, mavutil: Any) -> dict[str, Callable[[Any], str | None]]:
    """Message type -> the line it adds to the time line (None: nothing to say)."""

    def command(msg: Any) -> str:
        name = _enum_name(mavlink, "MAV_CMD", msg.command)
        return f"command {name} from sysid {msg.get_srcSystem()}"

    def ack(msg: Any) -> str:
        result = _enum_name(mavlink, "MAV_RESULT", msg.result)
        return f"COMMAND_ACK {_enum_name(mavlink, 'MAV_CMD', msg.command)}: {result}"

    def statustext(msg: Any) -> str:
        severity = _enum_name(mavlink, "MAV_SEVERITY", msg.severity).removeprefix("MAV_SEVERITY_")
        return f"STATUSTEXT {severity}: {msg.text}"

    def mission_ack(msg: Any) -> str:
        return f"MISSION_ACK {_enum_name(mavlink, 'MAV_MISSION_RESULT', msg.type)}"

    return {
        "COMMAND_LONG": command,
        "COMMAND_INT": command,
        "COMMAND_ACK": ack,
        "STATUSTEXT": statustext,
        "MISSION_ACK": mission_ack,
        "MISSION_ITEM_REACHED": lambda msg: f"MISSION_ITEM_REACHED {msg.seq}",
    }


def tlog_digest(path: Path, vehicle_sysid: int) -> str:
    """Counts and time line of a tlog; a readable note instead when it cannot be read."""
    if not path.exists():
        return f"{path}: no tlog was written"
    from hgar_fc.mavlink.mavutil_setup import use_hgar_dialect

    mavutil = use_hgar_dialect()
    mavlink = mavutil.mavlink
    describe = _describe(mavlink, mavutil)
    counts: Counter[str] = Counter()
    events: list[str] = []
    t0: float | None = None
    state: tuple[bool, str] | None = None
    log = mavutil.mavlink_connection(str(path), dialect="hgar")
    try:
        while (msg := log.recv_match()) is not None:
            mtype = msg.get_type()
            if mtype == "BAD_DATA":
                continue
            counts[mtype] += 1
            t = getattr(msg, "_timestamp", 0.0)
            t0 = t if t0 is None else t0
            line = None
            if mtype == "HEARTBEAT" and msg.get_srcSystem() == vehicle_sysid:
                now = (
                    bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED),
                    mavutil.mode_string_v10(msg),
                )
                if now != state:
                    line = f"mode {now[1]}, {'armed' if now[0] else 'disarmed'}"
                    state = now
            elif mtype in describe:
                line = describe[mtype](msg)
            if line is not None:
                events.append(f"t = {t - t0:9.3f} s  {line}")
    except Exception as exc:  # a truncated last frame of a running vehicle, a damaged file
        events.append(f"(reading stopped: {exc!r})")
    finally:
        log.close()
    total = sum(counts.values())
    head = [
        f"{path}: {total} messages over {0.0 if t0 is None else t - t0:.3f} s of vehicle time",
        "counts: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())),
    ]
    if len(events) > TIMELINE_MAX_EVENTS:
        skipped = len(events) - TIMELINE_MAX_EVENTS
        events = [f"[... {skipped} earlier events]", *events[-TIMELINE_MAX_EVENTS:]]
    return "\n".join([*head, *events])


def client_texts(statustexts: list[Any]) -> str:
    """The STATUSTEXTs a ``ground_station.client.Client`` received, one line each."""
    if not statustexts:
        return "(no STATUSTEXT received)"
    rows = [f"t = {t.vehicle_time_s:9.3f} s  severity {t.severity}: {t.text}" for t in statustexts]
    return tail("\n".join(rows), TIMELINE_MAX_EVENTS)
