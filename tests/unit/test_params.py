"""Parameter registry: ranges, types, ordering, refusals with reasons, callbacks."""

from __future__ import annotations

import math

import pytest

from hgar_fc.params import ParamDef, ParamRegistry, ParamType

DEFS = [
    ParamDef("SIM_PAYLOAD_KG", ParamType.REAL32, 0.0, 0.0, 0.25, "kg", "true payload"),
    ParamDef(
        "NAV_DLL_ACT",
        ParamType.INT32,
        0,
        0,
        3,
        "",
        "link loss action",
        choices=((0, "off"), (1, "hold"), (2, "return"), (3, "land")),
    ),
    ParamDef("MPC_XY_VEL_MAX", ParamType.REAL32, 2.0, 0.1, 10.0, "m/s", "max horizontal speed"),
]


def test_stable_order_and_lookup() -> None:
    reg = ParamRegistry(DEFS)
    assert [d.name for d in reg] == ["SIM_PAYLOAD_KG", "NAV_DLL_ACT", "MPC_XY_VEL_MAX"]
    assert reg.index_of("NAV_DLL_ACT") == 1 and reg.by_index(2).name == "MPC_XY_VEL_MAX"
    assert reg.by_index(3) is None and reg.index_of("NOPE") is None


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    [
        ("SIM_PAYLOAD_KG", 0.3, "outside range 0..0.25 kg"),
        ("SIM_PAYLOAD_KG", math.nan, "not finite"),
        ("SIM_PAYLOAD_KG", math.inf, "not finite"),
        ("NAV_DLL_ACT", 1.5, "not an integer"),
        ("NAV_DLL_ACT", 4, "outside range"),
        ("NOPE", 1.0, "unknown parameter"),
    ],
)
def test_refused_sets_keep_value_and_say_why(name, value, reason) -> None:
    reg = ParamRegistry(DEFS)
    before = reg.get(name) if name in reg else None
    result = reg.set(name, value)
    assert not result.ok and reason in result.reason
    if before is not None:
        assert reg.get(name) == before == result.value


def test_choices_are_enforced() -> None:
    defs = [ParamDef("X_MODE", ParamType.INT32, 0, 0, 5, "", "d", choices=((0, "a"), (2, "b")))]
    reg = ParamRegistry(defs)
    assert not reg.set("X_MODE", 1).ok and reg.set("X_MODE", 2).ok


def test_real32_values_are_float32_rounded_and_callbacks_fire_on_change() -> None:
    reg = ParamRegistry(DEFS)
    seen: list[tuple[str, float]] = []
    reg.subscribe("SIM_", lambda n, v: seen.append((n, v)))
    result = reg.set("SIM_PAYLOAD_KG", 0.1)
    assert result.ok and result.value != 0.1 and abs(result.value - 0.1) < 1e-8
    reg.set("SIM_PAYLOAD_KG", 0.1)  # no change, no callback
    reg.set("MPC_XY_VEL_MAX", 3.0)  # other prefix
    assert seen == [("SIM_PAYLOAD_KG", result.value)]


def test_definitions_are_validated() -> None:
    with pytest.raises(ValueError):
        ParamDef("THIS_NAME_IS_TOO_LONG", ParamType.REAL32, 0, 0, 1, "", "")
    with pytest.raises(ValueError):
        ParamDef("lower", ParamType.REAL32, 0, 0, 1, "", "")
    with pytest.raises(ValueError):
        ParamDef("BAD_DEFAULT", ParamType.REAL32, 2, 0, 1, "", "")
    with pytest.raises(ValueError):
        ParamRegistry(DEFS + DEFS[:1])


def test_text_round_trip_and_problems() -> None:
    reg = ParamRegistry(DEFS)
    reg.set("MPC_XY_VEL_MAX", 4.5)
    text = reg.dump_text()
    other = ParamRegistry(DEFS)
    assert other.load_text(text) == []
    assert other.get("MPC_XY_VEL_MAX") == 4.5
    problems = other.load_text("NOPE 1\nSIM_PAYLOAD_KG 9\n1 1 NAV_DLL_ACT 2 6\n")
    assert len(problems) == 2 and other.get("NAV_DLL_ACT") == 2
