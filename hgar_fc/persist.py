"""Nothing lost on a kill: start-time path checks, atomic saves of parameters and plans.

Role: docs/mavlink.md 2.1 (persistence). Three jobs:

* ``check_output_path`` / ``check_input_path``: an unusable ``--params``, ``--params-save`` or
  ``--tlog`` path is refused before the run starts (``StorageError``, one line), not discovered at
  exit after the run's changes are gone. Writability is probed by creating the temporary file the
  atomic save uses, because ``os.access`` says yes to root whatever the mode bits.
* ``atomic_write``: temporary file in the same directory, ``fsync``, ``os.replace``, ``fsync`` of
  the directory, so a reader (or the next start) sees the old file or the new one, never half.
* ``Persister``: a slow scheduler task that saves the parameters when any changed and the
  mission, fence and rally plans when one was replaced (as PX4's dataman keeps them across
  reboots), and restores the plans at start. Plans are kept in NED metres from the origin
  (``MissionItem``), so the file records that origin and is restored only onto the same one.

Time is the scheduler's ``t_us``; nothing here reads a clock. No docs/model.md equation applies.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from hgar_fc.firmware.types import GeoOrigin, MissionItem, MissionItemKind, MissionType
from hgar_fc.params import ParamRegistry

PLANS_SUFFIX = ".plans.json"
"""The plans live beside the parameter file: ``vehicle.params`` -> ``vehicle.plans.json``."""

PLANS_FORMAT = 1

Plans = Mapping[MissionType, tuple[MissionItem, ...]]


class StorageError(ValueError):
    """A path given on the command line cannot be used (the message is one line)."""


def _tmp(path: Path) -> Path:
    return path.with_name(path.name + ".tmp")


def plans_path(params_path: Path) -> Path:
    """Where the plans of ``params_path`` are kept."""
    stem = params_path.name.rsplit(".", 1)[0] if "." in params_path.name else params_path.name
    return params_path.with_name(stem + PLANS_SUFFIX)


def check_input_path(option: str, path: Path) -> None:
    """``--params FILE``: absent is fine (created on save); otherwise a readable text file."""
    try:
        if not path.exists():
            return
        if path.is_dir():
            raise StorageError(f"{option} {path}: is a directory")
        path.read_text()
    except StorageError:
        raise
    except (OSError, ValueError) as exc:  # ValueError: NUL in path, UnicodeDecodeError
        raise StorageError(f"{option} {path}: cannot be read: {_why(exc)}") from None


def check_output_path(option: str, path: Path) -> None:
    """A file this run will write: its directory must exist and take a new file."""
    try:
        if path.is_dir():
            raise StorageError(f"{option} {path}: is a directory")
        parent = path.parent
        if parent.exists() and not parent.is_dir():
            raise StorageError(f"{option} {path}: {parent} is not a directory")
        if not parent.is_dir():
            raise StorageError(f"{option} {path}: directory {parent} does not exist")
        probe = _tmp(path)
        with open(probe, "wb"):
            pass
        probe.unlink()
        if path.exists():
            with open(path, "ab"):
                pass
    except StorageError:
        raise
    except (OSError, ValueError) as exc:
        raise StorageError(f"{option} {path}: cannot be written: {_why(exc)}") from None


def _why(exc: BaseException) -> str:
    return (exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)) or type(
        exc
    ).__name__


def atomic_write(path: Path, text: str) -> None:
    """Replace ``path`` by ``text`` atomically and durably (raises OSError)."""
    tmp = _tmp(path)
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    with contextlib.suppress(OSError):  # some filesystems cannot fsync a directory
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


# --------------------------------------------------------------------------- plans


def plans_to_json(plans: Plans, origin: GeoOrigin) -> str:
    """The plans and the origin their NED positions are measured from, as JSON text."""
    return json.dumps(
        {
            "format": PLANS_FORMAT,
            "origin": dataclasses.asdict(origin),
            "plans": {
                t.name.lower(): [_item_to_json(i) for i in plans.get(t, ())] for t in MissionType
            },
        },
        indent=1,
    )


def _item_to_json(item: MissionItem) -> dict[str, Any]:
    d = dataclasses.asdict(item)
    d["kind"] = item.kind.name
    return d


def plans_from_json(text: str, origin: GeoOrigin) -> dict[MissionType, tuple[MissionItem, ...]]:
    """Plans saved by ``plans_to_json`` for ``origin``; ValueError if unusable or another origin."""
    try:
        doc = json.loads(text)
        if doc.get("format") != PLANS_FORMAT:
            raise ValueError(f"unknown format {doc.get('format')!r}")
        saved = GeoOrigin(**doc["origin"])
        if saved != origin:
            raise ValueError(
                f"saved for home {saved.lat_deg:.7f}, {saved.lon_deg:.7f}, "
                f"{saved.alt_amsl_m:g} m, not this run's"
            )
        out: dict[MissionType, tuple[MissionItem, ...]] = {}
        for t in MissionType:
            out[t] = tuple(_item_from_json(d) for d in doc["plans"].get(t.name.lower(), ()))
        return out
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"malformed: {exc!r}") from None


def _item_from_json(d: dict[str, Any]) -> MissionItem:
    fields = dict(d)
    fields["kind"] = MissionItemKind[fields["kind"]]
    pos = fields.get("pos_ned_m")
    fields["pos_ned_m"] = None if pos is None else tuple(float(v) for v in pos)
    return MissionItem(**fields)


class Persister:
    """Saves parameters and plans soon after they change; restores plans at start.

    ``params_path``: where parameters are saved (None: not saved). ``plans_in``: plans file read
    at start (None: none). ``plans``: the firmware's current plans (None while it has no state).
    ``warn``: one line per problem (a failing save is retried at the next change).
    """

    def __init__(
        self,
        registry: ParamRegistry,
        params_path: Path | None,
        origin: GeoOrigin,
        plans: Callable[[], Plans | None],
        warn: Callable[[str], None],
    ) -> None:
        self._registry = registry
        self._params_path = params_path
        self._plans_path = None if params_path is None else plans_path(params_path)
        self._origin = origin
        self._plans = plans
        self._warn = warn
        self._params_dirty = False
        self._saved_plans: dict[MissionType, tuple[MissionItem, ...]] = {}
        self.saves = 0
        self._failing: str | None = None
        if params_path is not None:
            registry.subscribe("", self._on_param)

    def _on_param(self, name: str, value: float) -> None:
        self._params_dirty = True

    def restore_plans(self, plans_file: Path, upload: Callable[[MissionType, tuple], str | None]):
        """Upload the plans saved in ``plans_file`` (if any); problems are warned, not raised."""
        try:
            if not plans_file.exists():
                return
            plans = plans_from_json(plans_file.read_text(), self._origin)
        except (OSError, ValueError) as exc:
            self._warn(f"plans in {plans_file} not restored: {_why(exc)}")
            return
        for t, items in plans.items():
            if not items:
                continue
            refusal = upload(t, items)
            if refusal is not None:
                self._warn(f"{t.name.lower()} plan in {plans_file} not restored: {refusal}")
            else:
                self._saved_plans[t] = items

    def tick(self, t_us: int) -> None:
        """Scheduler task: save what changed since the last tick."""
        if self._params_path is None:
            return
        if self._params_dirty:
            self._params_dirty = False
            self._save(self._params_path, self._registry.dump_text())
        plans = self._plans()
        if plans is None:
            return
        if any(plans.get(t, ()) is not self._saved_plans.get(t, ()) for t in MissionType):
            current = {t: plans.get(t, ()) for t in MissionType}
            if current != self._saved_plans:
                assert self._plans_path is not None
                self._save(self._plans_path, plans_to_json(current, self._origin))
            self._saved_plans = current

    def flush(self) -> None:
        """Save now whatever is pending (at exit)."""
        self.tick(0)

    def _save(self, path: Path, text: str) -> None:
        try:
            atomic_write(path, text)
        except OSError as exc:
            problem = f"cannot save {path}: {_why(exc)}"
            if problem != self._failing:
                self._warn(problem)
            self._failing = problem
            if path == self._params_path:
                self._params_dirty = True  # retried at the next tick
            return
        self._failing = None
        self.saves += 1
