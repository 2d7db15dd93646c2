"""Parameter registry: typed, ranged, unit-tagged parameters in a stable order.

Role: the one place where a tunable value is declared (``ParamDef``) and held (``ParamRegistry``).
The registry *is* the MAVLink parameter table (names of at most 16 characters, types INT32 and
REAL32, stable indices) and the source of the parameter reference documentation. It imports
nothing internal; the plant declares its ``SIM_*`` parameters and the firmware its own, and the
composition root registers both in one registry.

``set`` never raises for bad input: it refuses unknown names, non-finite and out-of-range values
and values of the wrong kind for INT32 with a ``SetResult`` that carries the reason, so that the
MAVLink layer can echo the unchanged value and explain why in a STATUSTEXT.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from enum import IntEnum

PARAM_NAME_MAX_LEN = 16


class ParamType(IntEnum):
    """Wire types, numbered as MAV_PARAM_TYPE."""

    INT32 = 6
    REAL32 = 9


@dataclass(frozen=True)
class ParamDef:
    """Declaration of one parameter: name, type, default, inclusive range, units, description."""

    name: str
    ptype: ParamType
    default: float
    min_value: float
    max_value: float
    units: str
    description: str
    choices: tuple[tuple[int, str], ...] = ()
    """For enumerated INT32 parameters: (value, meaning) pairs; values outside are refused."""

    def __post_init__(self) -> None:
        if not (1 <= len(self.name) <= PARAM_NAME_MAX_LEN) or not self.name.isascii():
            raise ValueError(f"parameter name {self.name!r} must be 1..16 ASCII characters")
        if not self.name.replace("_", "").isalnum() or self.name.upper() != self.name:
            raise ValueError(f"parameter name {self.name!r} must be upper-case A-Z, 0-9, _")
        if not (self.min_value <= self.default <= self.max_value):
            raise ValueError(f"default of {self.name} outside its range")
        if self.ptype is ParamType.INT32 and any(
            v != int(v) for v in (self.default, self.min_value, self.max_value)
        ):
            raise ValueError(f"INT32 parameter {self.name} needs integer default and range")
        if self.choices and int(self.default) not in {v for v, _ in self.choices}:
            raise ValueError(f"default of {self.name} is not one of its choices")

    def check(self, value: float) -> str | None:
        """Why ``value`` cannot be assigned, or None if it can."""
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            return f"{self.name}: value must be a number"
        if not math.isfinite(value):
            return f"{self.name}: value {value} is not finite"
        if self.ptype is ParamType.INT32 and value != int(value):
            return f"{self.name}: integer parameter, {value:g} is not an integer"
        if not (self.min_value <= value <= self.max_value):
            return (
                f"{self.name}: {value:g} outside range {self.min_value:g}..{self.max_value:g}"
                + (f" {self.units}" if self.units else "")
            )
        if self.choices and int(value) not in {v for v, _ in self.choices}:
            allowed = ", ".join(f"{v}={label}" for v, label in self.choices)
            return f"{self.name}: {int(value)} is not one of {allowed}"
        return None

    def coerce(self, value: float) -> float:
        """The stored form of an accepted value: int for INT32, float32-rounded for REAL32."""
        if self.ptype is ParamType.INT32:
            return int(value)
        return struct.unpack("<f", struct.pack("<f", float(value)))[0]


@dataclass(frozen=True)
class SetResult:
    """Outcome of ``ParamRegistry.set``: the value now held, and a reason when refused."""

    ok: bool
    name: str
    value: float
    reason: str | None = None


ChangeCallback = Callable[[str, float], None]


class ParamRegistry:
    """Holds the current values of a fixed, ordered set of ``ParamDef`` declarations.

    The set and the order never change after construction, so a parameter's index is stable for
    the whole run (MAVLink PARAM_VALUE.param_index).
    """

    def __init__(self, defs: Iterable[ParamDef]) -> None:
        self._defs: list[ParamDef] = list(defs)
        self._index: dict[str, int] = {}
        for i, d in enumerate(self._defs):
            if d.name in self._index:
                raise ValueError(f"parameter {d.name} declared twice")
            self._index[d.name] = i
        self._values: list[float] = [d.coerce(d.default) for d in self._defs]
        self._callbacks: list[tuple[str, ChangeCallback]] = []

    def __len__(self) -> int:
        return len(self._defs)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __iter__(self) -> Iterator[ParamDef]:
        return iter(self._defs)

    def __getitem__(self, name: str) -> float:
        return self._values[self._index[name]]

    def get(self, name: str) -> float:
        """Current value of ``name``; KeyError for an unknown name."""
        return self._values[self._index[name]]

    def definition(self, name: str) -> ParamDef:
        return self._defs[self._index[name]]

    def index_of(self, name: str) -> int | None:
        """Stable index of ``name``, or None if unknown."""
        return self._index.get(name)

    def by_index(self, index: int) -> ParamDef | None:
        """Definition at ``index``, or None when out of range."""
        if 0 <= index < len(self._defs):
            return self._defs[index]
        return None

    def items(self) -> Iterator[tuple[ParamDef, float]]:
        return zip(self._defs, self._values, strict=True)

    def set(self, name: str, value: float) -> SetResult:
        """Assign ``value`` if it is valid; never raises. Callbacks run only on a real change."""
        i = self._index.get(name)
        if i is None:
            return SetResult(False, name, math.nan, f"unknown parameter {name!r}")
        d = self._defs[i]
        reason = d.check(value)
        if reason is not None:
            return SetResult(False, name, self._values[i], reason)
        new = d.coerce(value)
        old = self._values[i]
        self._values[i] = new
        if new != old:
            for prefix, cb in self._callbacks:
                if name.startswith(prefix):
                    cb(name, new)
        return SetResult(True, name, new)

    def set_all(self, values: Mapping[str, float]) -> None:
        """``set`` each of ``values`` in order; ValueError with the first refusal's reason (for
        callers that configure a vehicle from Python, where a bad value is a programming error)."""
        for name, value in values.items():
            result = self.set(name, value)
            if not result.ok:
                raise ValueError(result.reason)

    def subscribe(self, prefix: str, callback: ChangeCallback) -> None:
        """Call ``callback(name, value)`` after any change of a parameter starting with
        ``prefix`` ("" for all)."""
        self._callbacks.append((prefix, callback))

    def unsubscribe(self, callback: ChangeCallback) -> None:
        """Stop calling ``callback`` (every prefix it was subscribed with)."""
        self._callbacks = [(p, cb) for p, cb in self._callbacks if cb != callback]

    def reset_defaults(self) -> None:
        """Return every parameter to its default, with change callbacks."""
        for d in self._defs:
            self.set(d.name, d.default)

    def load_text(self, text: str) -> list[str]:
        """Apply a QGC/MAVProxy-style parameter file ("NAME VALUE" or the QGC tab format).

        Returns the list of problems (unknown names, refused values); valid lines are applied.
        """
        problems: list[str] = []
        for lineno, raw in enumerate(text.splitlines(), 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            fields = line.replace(",", " ").split()
            # QGC format: sysid compid name value type; plain: name value
            if len(fields) >= 5 and fields[0].isdigit():
                name, value_text = fields[2], fields[3]
            elif len(fields) >= 2:
                name, value_text = fields[0], fields[1]
            else:
                problems.append(f"line {lineno}: cannot parse {raw!r}")
                continue
            try:
                value = float(value_text)
            except ValueError:
                problems.append(f"line {lineno}: {value_text!r} is not a number")
                continue
            result = self.set(name, value)
            if not result.ok:
                problems.append(f"line {lineno}: {result.reason}")
        return problems

    def dump_text(self) -> str:
        """All parameters as "NAME VALUE" lines (readable by ``load_text`` and MAVProxy)."""
        lines = []
        for d, v in self.items():
            lines.append(f"{d.name:<16} {int(v) if d.ptype is ParamType.INT32 else repr(v)}")
        return "\n".join(lines) + "\n"
