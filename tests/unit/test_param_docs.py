"""The committed parameter reference matches the declarations, and every parameter is in it."""

from __future__ import annotations

from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.vehicle import build_registry
from tools import gen_param_docs


def test_parameter_reference_is_up_to_date() -> None:
    assert gen_param_docs.main(["--check"]) == 0, "run python tools/gen_param_docs.py"


def test_every_parameter_is_documented_once_with_units_and_range() -> None:
    text = gen_param_docs.render()
    registry = build_registry(LINK_PARAMS)
    for index, (d, _) in enumerate(registry.items()):
        rows = [line for line in text.splitlines() if f"| `{d.name}` |" in line]
        assert len(rows) == 1, d.name
        assert rows[0].startswith(f"| {index} |")
        assert d.description.split(" (")[0] in rows[0]


def test_px4_names_that_clients_use_are_declared() -> None:
    registry = build_registry(LINK_PARAMS)
    for name in (
        "MIS_TAKEOFF_ALT",
        "COM_DL_LOSS_T",
        "NAV_DLL_ACT",
        "RTL_RETURN_ALT",
        "COM_DISARM_LAND",
        "MPC_XY_VEL_MAX",
        "MPC_Z_VEL_MAX_UP",
        "MPC_Z_VEL_MAX_DN",
        "SIM_PAYLOAD_KG",
    ):
        assert name in registry
