"""The inputs of a campaign run: which spec keys exist, what each one sets, and its valid values.

Role: the one table between a campaign spec and ``hgar_fc.Simulation``. A run's inputs are a flat
mapping of spec keys to values (docs/campaigns.md, "Keys"); each key is one of four kinds:

* a ``Simulation`` keyword, by the same name (``payload_kg``, ``believed_payload_kg``, ``gains``,
  and for ``module:function`` scenarios ``configuration`` and ``log_rate_hz``): ``KEYWORDS``;
* a parameter by its registry name, upper case (``SIM_ARM_J_SCL``, ``HGAR_YAW_KP``): checked
  against the registry that ``Simulation`` itself builds, so a parameter that a later release
  declares (``SIM_WIND_SPD``) is accepted as soon as it exists, and only then;
* an initial error, ``initial.roll_deg`` / ``initial.pitch_deg`` / ``initial.yaw_deg``: the
  attitude at the start of a free-hover scenario minus the held attitude (docs/model.md 8);
* a scenario option, ``scenario.NAME`` (checked by the scenario's own table).

Units are those in the key names (kg, deg, Hz). No docs/model.md equation is implemented here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from enum import Enum
from functools import lru_cache
from typing import Any

from hgar_fc.airframe import PAYLOAD_MAX_KG, PAYLOAD_MIN_KG, PRESETS
from hgar_fc.params import ParamDef

INITIAL_PREFIX = "initial."
SCENARIO_PREFIX = "scenario."

Check = Callable[[Any], str | None]
"""Why a value is refused (a sentence without the key's name), or None when it is valid."""


class KeyKind(Enum):
    """What a spec key sets."""

    KEYWORD = "keyword"
    PARAM = "parameter"
    INITIAL = "initial error"
    SCENARIO = "scenario option"


def is_number(value: Any) -> bool:
    """A finite int or float (bools, which TOML keeps apart, are not numbers here)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def number_in(low: float, high: float, units: str = "") -> Check:
    """Check for a finite number in ``low..high`` (inclusive)."""

    def check(value: Any) -> str | None:
        if not is_number(value):
            return f"{value!r} is not a finite number"
        if not low <= value <= high:
            return f"{value:g} is outside {low:g}..{high:g}{' ' + units if units else ''}"
        return None

    return check


def one_of(choices: tuple[str, ...]) -> Check:
    """Check for one of the strings ``choices``."""

    def check(value: Any) -> str | None:
        if value not in choices:
            return f"{value!r} is not one of {', '.join(repr(c) for c in choices)}"
        return None

    return check


@dataclass(frozen=True)
class Keyword:
    """A ``Simulation`` keyword that a spec sets under the same name.

    ``bounds`` is the numeric range a distribution must stay inside (None: not numeric);
    ``param`` the registry parameter the keyword writes, which a spec may not set beside it;
    ``scenario_owned`` keywords are chosen by the built-in scenarios themselves.
    """

    check: Check
    bounds: tuple[float, float] | None = None
    param: str | None = None
    scenario_owned: bool = False
    doc: str = ""


PAYLOAD_RANGE = (PAYLOAD_MIN_KG, PAYLOAD_MAX_KG)

KEYWORDS: dict[str, Keyword] = {
    "payload_kg": Keyword(
        number_in(*PAYLOAD_RANGE, "kg"),
        PAYLOAD_RANGE,
        param="SIM_PAYLOAD_KG",
        doc="true payload carried by the plant [kg]",
    ),
    "believed_payload_kg": Keyword(
        number_in(*PAYLOAD_RANGE, "kg"),
        PAYLOAD_RANGE,
        doc="the firmware's payload belief [kg]; omitted: the firmware knows the payload",
    ),
    "gains": Keyword(one_of(tuple(PRESETS)), doc="controller gain preset"),
    "configuration": Keyword(
        one_of(("air", "ground")),
        scenario_owned=True,
        doc="start configuration (module:function scenarios; built-ins choose their own)",
    ),
    "log_rate_hz": Keyword(
        number_in(1.0, 1000.0, "Hz"),
        (1.0, 1000.0),
        scenario_owned=True,
        doc="log sample rate (module:function scenarios; built-ins choose their own)",
    ),
}
"""Spec key -> Simulation keyword of the same name. A new Simulation keyword is one line here."""

INITIAL_ERRORS: dict[str, tuple[float, float]] = {
    "roll_deg": (-180.0, 180.0),
    "pitch_deg": (-89.0, 89.0),
    "yaw_deg": (-180.0, 180.0),
}
"""Initial attitude errors [deg] and their ranges (pitch stays clear of the Euler singularity)."""


def kind_of(key: str) -> KeyKind | None:
    """The kind of a flat spec key, or None when it names nothing a run can set."""
    if key in KEYWORDS:
        return KeyKind.KEYWORD
    if key.startswith(INITIAL_PREFIX):
        return KeyKind.INITIAL if key[len(INITIAL_PREFIX) :] in INITIAL_ERRORS else None
    if key.startswith(SCENARIO_PREFIX):
        return KeyKind.SCENARIO if len(key) > len(SCENARIO_PREFIX) else None
    if key and key == key.upper() and key.replace("_", "").isalnum() and key[0].isalpha():
        return KeyKind.PARAM
    return None


@lru_cache(maxsize=1)
def parameter_table() -> Mapping[str, ParamDef]:
    """Every parameter of the registry that ``Simulation`` builds, by name.

    Built from a throwaway ``Simulation`` so that the table is the real one of this release."""
    from hgar_fc.simulation import Simulation

    return {d.name: d for d in Simulation().params}


def bounds_of(key: str) -> tuple[float, float] | None:
    """Numeric range of a keyword, parameter or initial error (None: not numeric or unknown)."""
    kind = kind_of(key)
    if kind is KeyKind.KEYWORD:
        return KEYWORDS[key].bounds
    if kind is KeyKind.INITIAL:
        return INITIAL_ERRORS[key[len(INITIAL_PREFIX) :]]
    if kind is KeyKind.PARAM:
        d = parameter_table().get(key)
        return None if d is None else (d.min_value, d.max_value)
    return None


def check_value(key: str, value: Any) -> str | None:
    """Why ``value`` is refused for a keyword, parameter or initial error (None: valid).

    Parameters are checked by their own ``ParamDef.check``, the rule ``Simulation.set_param``
    applies; scenario options are checked by their scenario."""
    kind = kind_of(key)
    if kind is KeyKind.KEYWORD:
        keyword = KEYWORDS[key]
        reason = keyword.check(value)
        if reason is None and keyword.param is not None:
            reason = check_value(keyword.param, value)
        return reason
    if kind is KeyKind.INITIAL:
        return number_in(*INITIAL_ERRORS[key[len(INITIAL_PREFIX) :]], "deg")(value)
    if kind is KeyKind.PARAM:
        table = parameter_table()
        if key not in table:
            return f"no parameter named {key} in this release (docs/parameters.md lists them)"
        if not is_number(value):
            return f"{value!r} is not a finite number"
        reason = table[key].check(value)
        return None if reason is None else reason.removeprefix(f"{key}: ")
    return None


@dataclass(frozen=True)
class SimulationInputs:
    """A run's inputs sorted by what they set: ``Simulation`` keywords, parameters, initial
    errors [deg] and scenario options."""

    keywords: dict[str, Any]
    params: dict[str, float]
    initial_deg: dict[str, float]
    options: dict[str, Any]


def split_inputs(inputs: Mapping[str, Any]) -> SimulationInputs:
    """Sort flat run inputs by kind (keys are assumed valid: the spec checked them)."""
    keywords: dict[str, Any] = {}
    params: dict[str, float] = {}
    initial: dict[str, float] = {}
    options: dict[str, Any] = {}
    for key, value in inputs.items():
        kind = kind_of(key)
        if kind is KeyKind.KEYWORD:
            keywords[key] = value
        elif kind is KeyKind.PARAM:
            params[key] = value
        elif kind is KeyKind.INITIAL:
            initial[key[len(INITIAL_PREFIX) :]] = float(value)
        elif kind is KeyKind.SCENARIO:
            options[key[len(SCENARIO_PREFIX) :]] = value
        else:
            raise ValueError(f"{key!r} is not a campaign input")
    return SimulationInputs(keywords, params, initial, options)
