"""Mode contract: every mode file defines one Mode registered once, and every ModeId has a mode."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import hgar_fc.firmware.modes as modes_pkg
from hgar_fc.firmware.modes.base import Mode
from hgar_fc.firmware.modes.mission import MissionExecutor
from hgar_fc.firmware.modes.registry import build_modes
from hgar_fc.firmware.plans import MissionStore
from hgar_fc.firmware.types import Configuration, ModeId

NOT_MODE_FILES = {"base", "registry", "manager", "mission_items"}


def _mode_classes() -> dict[str, list[type[Mode]]]:
    found: dict[str, list[type[Mode]]] = {}
    for info in pkgutil.iter_modules(modes_pkg.__path__):
        if info.name in NOT_MODE_FILES:
            continue
        module = importlib.import_module(f"{modes_pkg.__name__}.{info.name}")
        found[info.name] = [
            cls
            for _, cls in inspect.getmembers(module, inspect.isclass)
            if issubclass(cls, Mode) and cls is not Mode and cls.__module__ == module.__name__
        ]
    return found


def test_each_mode_file_defines_exactly_one_registered_mode() -> None:
    registry = build_modes(MissionExecutor(MissionStore(), lambda e: None))
    registered = {type(m) for m in registry.values()}
    for filename, classes in _mode_classes().items():
        assert len(classes) == 1, f"modes/{filename}.py should define one Mode, has {classes}"
        assert classes[0] in registered, f"{classes[0].__name__} is not in modes/registry.py"


def test_every_mode_id_has_a_mode_with_complete_class_attributes() -> None:
    registry = build_modes(MissionExecutor(MissionStore(), lambda e: None))
    assert set(registry) == set(ModeId)
    names = set()
    for mode_id, mode in registry.items():
        assert mode.mode_id is mode_id
        assert mode.name and mode.name not in names
        names.add(mode.name)
        assert mode.configurations <= {Configuration.AIR, Configuration.GROUND}
        assert mode.configurations, f"{mode.name} can be entered nowhere"
        assert isinstance(mode.arming_allowed, bool)
