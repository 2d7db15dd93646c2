"""Import boundaries of docs/architecture.md 5, enforced by scanning every module's imports."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("hgar_fc", "ground_station", "hgar_view", "tools")


def _modules() -> list[Path]:
    files: list[Path] = []
    for pkg in PACKAGES:
        files.extend(p for p in (ROOT / pkg).rglob("*.py") if "dialect" not in p.parts)
    return files


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _starts(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


LEAF_MODULES = (
    "hgar_fc/interfaces.py",
    "hgar_fc/params.py",
    "hgar_fc/airframe.py",
    "hgar_fc/frames.py",
    "hgar_fc/version.py",
    "hgar_fc/geomag.py",
    "hgar_fc/typed_kernel.py",
)
ALLOWED_FOR_CORE = (
    "hgar_fc.interfaces",
    "hgar_fc.params",
    "hgar_fc.airframe",
    "hgar_fc.frames",
    "hgar_fc.geomag",
    "hgar_fc.typed_kernel",
)
CLIENT_FACE = ("hgar_fc.dialect",)
"""All that ground_station (a client) may import of hgar_fc."""


@pytest.mark.parametrize("path", _modules(), ids=_rel)
def test_module_respects_boundaries(path: Path) -> None:
    rel = _rel(path)
    imports = _imports(path)
    internal = {n for n in imports if _starts(n, "hgar_fc")}
    if rel in LEAF_MODULES:
        assert not internal, f"{rel} must import nothing internal, imports {internal}"
    if rel.startswith("hgar_fc/sim/"):
        bad = {
            n
            for n in internal
            if not _starts(n, "hgar_fc.sim") and not any(_starts(n, a) for a in ALLOWED_FOR_CORE)
        }
        assert not bad, f"{rel} (sim) imports {bad}"
    if rel.startswith("hgar_fc/firmware/"):
        bad = {
            n
            for n in internal
            if not _starts(n, "hgar_fc.firmware")
            and not any(_starts(n, a) for a in ALLOWED_FOR_CORE)
        }
        assert not bad, f"{rel} (firmware) imports {bad}"
    if rel.startswith("hgar_fc/mavlink/"):
        bad = {n for n in internal if _starts(n, "hgar_fc.sim")}
        assert not bad, f"{rel} (mavlink) imports the plant: {bad}"
    if rel.startswith("hgar_fc/") and rel != "hgar_fc/__init__.py":
        assert "hgar_fc" not in imports, f"{rel} imports the package face"
    if rel.startswith("ground_station/"):
        bad = internal - set(CLIENT_FACE)
        assert not bad, f"{rel} (a client) imports hgar_fc internals {bad}; use hgar_fc.dialect"
    uses_pymavlink = any(_starts(n, "pymavlink") for n in imports)
    if uses_pymavlink:
        assert rel.startswith(("hgar_fc/mavlink/", "ground_station/", "hgar_view/", "tools/")), (
            f"{rel} imports pymavlink outside mavlink/, ground_station/, hgar_view/ and tools/"
        )
    touches_io = {n for n in imports if n in ("socket", "selectors", "asyncio")}
    if touches_io:
        assert rel in ("hgar_fc/scheduler.py", "hgar_fc/mavlink/transport.py") or rel.startswith(
            ("ground_station/", "hgar_view/", "tools/")
        ), f"{rel} touches sockets ({touches_io})"
    if rel.startswith("hgar_view/"):
        # A ground-side client: the vehicle only from the wire, the geometry from the airframe,
        # the dialect through its one adapter module (hgar_view/dialect.py).
        allowed = ("hgar_fc.airframe",) + (
            ("hgar_fc.mavlink.mavutil_setup",) if rel == "hgar_view/dialect.py" else ()
        )
        bad = {n for n in internal if n not in allowed}
        assert not bad, f"{rel} (viewer) imports {bad}"


CAMPAIGN_MAY_IMPORT = (
    "hgar_fc.campaign",
    "hgar_fc.simulation",
    "hgar_fc.params",
    "hgar_fc.airframe",
    "hgar_fc.firmware.types",
    "hgar_fc.mavlink.convert",
    "hgar_fc.version",
)
"""The campaign layer builds on Simulation's public surface (and the wire conversion of plans)."""
CAMPAIGN_CLOCK = ("engine.py", "worker.py", "progress.py")
"""Where a campaign may read the wall clock: the engine's side, never the runs' scenarios."""


@pytest.mark.parametrize("path", _modules(), ids=_rel)
def test_campaign_layer(path: Path) -> None:
    rel = _rel(path)
    imports = _imports(path)
    if not rel.startswith("hgar_fc/campaign/"):
        if rel.startswith("hgar_fc/"):
            assert not any(_starts(n, "hgar_fc.campaign") for n in imports), (
                f"{rel} imports the campaign layer, which sits above it"
            )
        return
    internal = {n for n in imports if _starts(n, "hgar_fc") and n != "hgar_fc"}
    bad = {n for n in internal if not any(_starts(n, a) for a in CAMPAIGN_MAY_IMPORT)}
    assert not bad, f"{rel} (campaign) reaches below Simulation: {bad}"
    clock = {n for n in imports if n in ("time", "datetime")}
    if clock:
        assert path.name in CAMPAIGN_CLOCK, f"{rel} reads the wall clock ({clock})"
    if any(_starts(n, "distributed") for n in imports):
        assert path.name in ("engine.py", "cli.py"), f"{rel} imports distributed"


def test_scan_sees_the_packages() -> None:
    rels = {_rel(p) for p in _modules()}
    assert "hgar_fc/airframe.py" in rels and "hgar_fc/params.py" in rels


def test_the_version_leaf_matches_pyproject() -> None:
    from hgar_fc.version import __version__

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["version"] == __version__


FACADE_SURFACE = frozenset(
    {"update", "handle_command", "status", "snapshot", "drain_events", "references"}
    | {"hold_reference", "params", "origin", "t_us", "payload_estimate"}
)
"""The public surface of hgar_fc.firmware.Firmware."""


def test_simulation_uses_only_the_firmware_facade() -> None:
    """``Simulation`` reaches the firmware only through its facade (no fw.flight, fw.sequencer)."""
    tree = ast.parse((ROOT / "hgar_fc" / "simulation.py").read_text())
    used = set()
    for node in ast.walk(tree):
        if not isinstance(node, ast.Attribute):
            continue
        base = node.value
        if isinstance(base, ast.Attribute) and base.attr == "firmware":
            used.add(node.attr)
        elif isinstance(base, ast.Name) and base.id == "fw":
            used.add(node.attr)
    assert used, "the scan found no firmware access at all"
    assert used <= FACADE_SURFACE, f"Simulation reaches past the facade: {used - FACADE_SURFACE}"
    from hgar_fc.firmware.firmware import Firmware

    assert {n for n in FACADE_SURFACE if n not in ("params", "origin")} <= set(dir(Firmware))
