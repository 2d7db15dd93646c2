"""Persistence (hgar_fc/persist.py): start-time path checks, atomic saves, plans beside the
parameters restored only onto the same origin, saves triggered by changes."""

from __future__ import annotations

from pathlib import Path

import pytest

from hgar_fc.cli import main
from hgar_fc.firmware.types import GeoOrigin, MissionItem, MissionItemKind, MissionType
from hgar_fc.persist import (
    Persister,
    StorageError,
    atomic_write,
    check_input_path,
    check_output_path,
    plans_from_json,
    plans_path,
    plans_to_json,
)
from tests.unit.mavlink_helpers import make_registry

ORIGIN = GeoOrigin(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)
MISSION = (
    MissionItem(0, MissionItemKind.TAKEOFF, (0.0, 0.0, -5.0)),
    MissionItem(1, MissionItemKind.WAYPOINT, (10.0, -3.5, -5.0), yaw_rad=1.25),
    MissionItem(2, MissionItemKind.LAND, None, autocontinue=False),
)
FENCE = (MissionItem(0, MissionItemKind.FENCE_CIRCLE_INCLUSION, (0.0, 0.0, 0.0), value=80.0),)


def test_output_path_checks_name_the_problem(tmp_path: Path) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("x")
    cases = {
        tmp_path / "missing" / "p.params": "directory",
        tmp_path: "is a directory",
        a_file / "p.params": "is not a directory",
    }
    for path, words in cases.items():
        with pytest.raises(StorageError, match=words) as err:
            check_output_path("--params-save", path)
        assert "\n" not in str(err.value) and str(err.value).startswith("--params-save ")
    check_output_path("--tlog", tmp_path / "ok.tlog")
    assert list(tmp_path.iterdir()) == [a_file]  # the probe leaves nothing behind


def test_input_path_may_be_absent_but_not_a_directory_or_binary(tmp_path: Path) -> None:
    check_input_path("--params", tmp_path / "new.params")
    with pytest.raises(StorageError, match="is a directory"):
        check_input_path("--params", tmp_path)
    binary = tmp_path / "b.params"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(StorageError, match="cannot be read"):
        check_input_path("--params", binary)


def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "p.params"
    atomic_write(path, "A 1\n")
    atomic_write(path, "A 2\n")
    assert path.read_text() == "A 2\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.params"]


def test_plans_round_trip_and_refuse_another_origin() -> None:
    text = plans_to_json({MissionType.MISSION: MISSION, MissionType.FENCE: FENCE}, ORIGIN)
    back = plans_from_json(text, ORIGIN)
    assert back == {MissionType.MISSION: MISSION, MissionType.FENCE: FENCE, MissionType.RALLY: ()}
    elsewhere = GeoOrigin(lat_deg=47.0, lon_deg=8.545594, alt_amsl_m=488.0)
    with pytest.raises(ValueError, match="not this run's"):
        plans_from_json(text, elsewhere)
    with pytest.raises(ValueError):
        plans_from_json('{"format": 1}', ORIGIN)


def test_plans_path_sits_beside_the_parameters() -> None:
    d = Path("/", "d")  # a made-up directory, never touched
    assert plans_path(d / "vehicle.params") == d / "vehicle.plans.json"
    assert plans_path(d / "vehicle") == d / "vehicle.plans.json"


class _Plans:
    def __init__(self) -> None:
        self.current: dict[MissionType, tuple[MissionItem, ...]] | None = None

    def __call__(self):
        return self.current


def test_persister_saves_a_parameter_change_at_its_next_tick(tmp_path: Path) -> None:
    registry = make_registry()
    path = tmp_path / "v.params"
    plans = _Plans()
    warnings: list[str] = []
    p = Persister(registry, path, ORIGIN, plans, warnings.append)
    p.tick(0)
    assert not path.exists()  # nothing changed: nothing written
    assert registry.set("TST_INT", 42).ok
    p.tick(100_000)
    reloaded = make_registry()
    assert reloaded.load_text(path.read_text()) == []
    assert reloaded["TST_INT"] == 42
    saves = p.saves
    p.tick(200_000)
    assert p.saves == saves  # no change, no write
    assert warnings == []


def test_persister_saves_replaced_plans_and_restores_them(tmp_path: Path) -> None:
    path = tmp_path / "v.params"
    plans = _Plans()
    p = Persister(make_registry(), path, ORIGIN, plans, print)
    plans.current = {MissionType.MISSION: MISSION, MissionType.FENCE: (), MissionType.RALLY: ()}
    p.tick(0)
    saved = plans_path(path)
    assert plans_from_json(saved.read_text(), ORIGIN)[MissionType.MISSION] == MISSION
    uploads: list[tuple[MissionType, tuple]] = []
    q = Persister(make_registry(), path, ORIGIN, _Plans(), print)
    q.restore_plans(saved, lambda t, items: uploads.append((t, items)))
    assert uploads == [(MissionType.MISSION, MISSION)]


def test_persister_warns_once_and_retries_a_failing_save(tmp_path: Path) -> None:
    registry = make_registry()
    folder = tmp_path / "gone"
    folder.mkdir()
    path = folder / "v.params"
    warnings: list[str] = []
    p = Persister(registry, path, ORIGIN, _Plans(), warnings.append)
    folder.rmdir()
    registry.set("TST_INT", 7)
    p.tick(0)
    p.tick(1)
    assert len(warnings) == 1 and "cannot save" in warnings[0]
    folder.mkdir()
    p.tick(2)
    assert "TST_INT" in path.read_text()


@pytest.mark.parametrize(
    ("option", "make", "words"),
    [
        ("--params", lambda d: d, "is a directory"),
        ("--params-save", lambda d: d / "no" / "v.params", "does not exist"),
        ("--tlog", lambda d: d / "f" / "x.tlog", "is not a directory"),
        ("--tlog", lambda d: d, "is a directory"),
    ],
)
def test_the_command_refuses_unusable_paths_before_opening_sockets(
    tmp_path: Path, capsys, option, make, words
) -> None:
    (tmp_path / "f").write_text("a file")
    path = make(tmp_path)
    assert main(["--instance", "254", "--duration", "0", option, str(path)]) == 2
    err = capsys.readouterr()
    lines = err.err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"hgar-fc: error: {option} {path}: ") and words in lines[0]
    assert "running" not in err.out
