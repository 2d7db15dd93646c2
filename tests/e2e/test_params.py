"""Parameter protocol end to end (docs/mavlink.md 3) and ``--params FILE`` load/save."""

from __future__ import annotations

import pytest

from ground_station.client import PARAM_TYPE_INT32, PARAM_TYPE_REAL32, CommandError
from hgar_fc.mavlink.link_params import LINK_PARAMS
from hgar_fc.params import ParamType
from hgar_fc.vehicle import build_registry

pytestmark = pytest.mark.e2e

WIRE_TYPES = {ParamType.INT32: PARAM_TYPE_INT32, ParamType.REAL32: PARAM_TYPE_REAL32}


def test_full_download_has_consistent_count_and_indices(gcs) -> None:
    expected = build_registry(LINK_PARAMS)
    plist = gcs.fetch_all_params()
    assert plist.counts_seen == {len(expected)}
    assert sorted(plist.indices.values()) == list(range(len(expected)))
    by_index = sorted(plist.indices, key=plist.indices.__getitem__)
    assert by_index == [d.name for d in expected]
    for d, value in expected.items():
        assert plist.types[d.name] == WIRE_TYPES[d.ptype], d.name
        assert plist.values[d.name] == pytest.approx(value, rel=1e-6, abs=1e-9), d.name


def test_set_read_back_and_refusal_keeps_value(gcs) -> None:
    assert gcs.set_param("MIS_TAKEOFF_ALT", 3.25) == 3.25
    assert gcs.get_param("MIS_TAKEOFF_ALT") == 3.25
    assert gcs.set_param("NAV_DLL_ACT", 2) == 2
    assert gcs.get_param("NAV_DLL_ACT") == 2
    with pytest.raises(CommandError) as refused:
        gcs.set_param("MIS_TAKEOFF_ALT", 500.0)
    assert "MIS_TAKEOFF_ALT" in (refused.value.reason or "")
    assert "range" in (refused.value.reason or "")
    assert gcs.get_param("MIS_TAKEOFF_ALT") == 3.25
    with pytest.raises(KeyError):
        gcs.get_param("NO_SUCH_PARAM", timeout_s=1.0)


def test_params_file_is_loaded_and_saved_back_on_exit(launch, tmp_path) -> None:
    path = tmp_path / "vehicle.params"
    path.write_text(
        "# a QGC file line and a plain one\n"
        "1\t1\tMIS_TAKEOFF_ALT\t4.5\t9\n"
        "MPC_XY_VEL_MAX 1.5\n"
        "NOT_A_PARAM 3\n"
    )
    v = launch("--lockstep", "--params", str(path))
    c = v.client()
    assert c.get_param("MIS_TAKEOFF_ALT") == 4.5
    assert c.get_param("MPC_XY_VEL_MAX") == 1.5
    c.set_param("COM_DL_LOSS_T", 42)
    assert v.stop() == 0
    assert "NOT_A_PARAM" in v.stderr
    saved = dict(line.split() for line in path.read_text().splitlines())
    assert float(saved["MIS_TAKEOFF_ALT"]) == 4.5
    assert saved["COM_DL_LOSS_T"] == "42"
    assert "NOT_A_PARAM" not in saved
    again = launch("--lockstep", "--params", str(path))
    assert again.client().get_param("COM_DL_LOSS_T") == 42


def test_params_save_elsewhere_leaves_the_input_alone(launch, tmp_path) -> None:
    source = tmp_path / "in.params"
    source.write_text("MIS_TAKEOFF_ALT 3.0\n")
    target = tmp_path / "out.params"
    v = launch("--lockstep", "--params", str(source), "--params-save", str(target))
    v.client().set_param("MIS_TAKEOFF_ALT", 6.0)
    assert v.stop() == 0
    assert source.read_text() == "MIS_TAKEOFF_ALT 3.0\n"
    assert "MIS_TAKEOFF_ALT  6.0" in target.read_text()
