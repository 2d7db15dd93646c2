"""The pytest plugin: ``hgar_vehicle`` and ``hgar_sim`` fixtures, markers, options, failure logs.

Role: let a user's CI test a mission script or a ground station against a real ``hgar-fc``
over loopback UDP (docs/testing.md). Registered by the ``pytest11`` entry point ``hgar_fc`` of
this distribution, so installing hgar-fc is all a project needs.

* ``hgar_vehicle``: an ``hgar-fc`` subprocess (``hgar_fc.testing.process``: a free instance,
  ``--no-default-targets``, lockstep unless told otherwise) with ``.client``, ``.sysid``,
  ``.gcs_url``, ``.api_url``, ``.banner``. Started and stopped per test, or once per module
  (``scope="module"`` in the marker, or ``--hgar-scope module``) for the module's tests that ask
  for the same configuration.
* ``@pytest.mark.hgar_vehicle(...)``: ``payload`` (kg), ``gains``, ``configuration``,
  ``params`` (name -> value), ``speedup`` (a number, or "lockstep"), ``sensors`` (passed on only
  when this ``hgar-fc`` has ``--sensors``), ``args`` (more ``hgar-fc`` options), ``scope``. The
  closest marker wins per keyword (test over class over module).
* ``hgar_sim``: an in-process ``hgar_fc.Simulation``; ``@pytest.mark.hgar_sim(**kw)`` passes
  Simulation's own keywords.
* A failed test's report carries each of its vehicles' console output and a digest of its tlog
  (``hgar_fc.testing.report``); the files stay in the vehicle's log directory.
* ``--hgar-speedup N|lockstep`` (default for vehicles whose marker names none),
  ``--hgar-keep-logs DIR`` (log directories under DIR, kept), ``--hgar-scope function|module``.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import pytest

from hgar_fc.testing.process import HgarVehicle, cli_supports, command_line, start_vehicle
from hgar_fc.testing.report import client_texts, tail, tlog_digest

MARKER = "hgar_vehicle"
SIM_MARKER = "hgar_sim"
LOCKSTEP = "lockstep"
SCOPES = ("function", "module")
VEHICLE_KEYWORDS = (
    "scope",
    "payload",
    "gains",
    "configuration",
    "params",
    "speedup",
    "sensors",
    "args",
)
TLOG_FILE = "vehicle.tlog"
PARAMS_FILE = "params.txt"
TLOG_FLUSH_MARGIN_S = 0.1
"""Vehicle seconds past one flush period before a failed test's tlog is read."""
_USED = pytest.StashKey[list[HgarVehicle]]()
"""The vehicles a test used, for its report."""


def _speedup(text: Any, where: str) -> float | None:
    """A speedup setting: "lockstep" -> None, else a positive finite number."""
    if text == LOCKSTEP:
        return None
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{where}: speedup must be 'lockstep' or a number > 0, not {text!r}")
    return value


@dataclass(frozen=True)
class VehicleRequest:
    """One vehicle configuration as the markers and options resolve it (hashable: module
    vehicles are shared by the tests that ask for equal requests)."""

    speedup: float | None = None
    """None: lockstep."""
    payload: float | None = None
    gains: str | None = None
    configuration: str | None = None
    params: tuple[tuple[str, float], ...] = ()
    sensors: str | None = None
    args: tuple[str, ...] = ()


def _refuse(message: str) -> NoReturn:
    """A marker the plugin cannot honour: the test errors with this message, no traceback."""
    pytest.fail(message, pytrace=False)


def _resolve(node: pytest.Item, config: pytest.Config) -> tuple[str, VehicleRequest]:
    """Scope and request of a test's vehicle: closest marker per keyword, then the options."""
    kw: dict[str, Any] = {}
    for mark in node.iter_markers(MARKER):
        if mark.args:
            _refuse(f"{node.nodeid}: {MARKER} takes keywords only, not {mark.args}")
        for key, value in mark.kwargs.items():
            kw.setdefault(key, value)
    unknown = sorted(set(kw) - set(VEHICLE_KEYWORDS))
    if unknown:
        _refuse(
            f"{node.nodeid}: unknown {MARKER} keyword(s) {unknown}; known: {list(VEHICLE_KEYWORDS)}"
        )
    scope = kw.get("scope", config.getoption("hgar_scope"))
    if scope not in SCOPES:
        _refuse(f"{node.nodeid}: {MARKER} scope must be one of {SCOPES}, not {scope!r}")
    speedup = kw.get("speedup", config.getoption("hgar_speedup"))
    params = kw.get("params") or {}
    if not isinstance(params, Mapping):
        _refuse(f"{node.nodeid}: {MARKER} params must be a dict name -> value")
    args = kw.get("args", ())
    if isinstance(args, str):
        _refuse(f"{node.nodeid}: {MARKER} args must be a list of strings")
    try:
        speed = _speedup(speedup, f"{node.nodeid}: {MARKER}")
    except ValueError as exc:
        _refuse(str(exc))
    request = VehicleRequest(
        speedup=speed,
        payload=None if kw.get("payload") is None else float(kw["payload"]),
        gains=kw.get("gains"),
        configuration=kw.get("configuration"),
        params=tuple(sorted((str(k), float(v)) for k, v in params.items())),
        sensors=kw.get("sensors"),
        args=tuple(str(a) for a in args),
    )
    return scope, request


def _safe_name(nodeid: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", nodeid).strip("_")[:120] or "vehicle"


class VehiclePool:
    """Starts vehicles into their log directories and keeps the module-shared ones."""

    def __init__(self, config: pytest.Config, tmp_path_factory: pytest.TempPathFactory) -> None:
        self._keep = config.getoption("hgar_keep_logs")
        self._tmp = tmp_path_factory
        self._shared: dict[tuple[str, VehicleRequest], HgarVehicle] = {}

    def _log_dir(self, owner: str) -> Path:
        name = _safe_name(owner)
        worker = os.environ.get("PYTEST_XDIST_WORKER")
        if self._keep is None:
            return self._tmp.mktemp(f"hgar-{name[-40:]}", numbered=True)
        base = Path(self._keep) / (f"{name}.{worker}" if worker else name)
        for n in range(1, 1000):
            path = base if n == 1 else base.with_name(f"{base.name}.{n}")
            try:
                path.mkdir(parents=True)
            except FileExistsError:
                continue
            return path
        raise RuntimeError(f"cannot make a log directory under {self._keep}")

    def start(self, owner: str, request: VehicleRequest) -> HgarVehicle:
        if request.sensors is not None and not cli_supports("--sensors"):
            _refuse(
                f"{MARKER}(sensors={request.sensors!r}): this hgar-fc has no --sensors option "
                "(it arrives with the state-estimator work); leave sensors out"
            )
        log_dir = self._log_dir(owner)
        params_file = None
        if request.params:
            params_file = log_dir / PARAMS_FILE
            params_file.write_text("".join(f"{k} {v!r}\n" for k, v in request.params))
        args = command_line(
            speedup=request.speedup,
            payload_kg=request.payload,
            gains=request.gains,
            configuration=request.configuration,
            params_file=params_file,
            sensors=request.sensors,
            tlog=log_dir / TLOG_FILE,
            extra=request.args,
        )
        vehicle = start_vehicle(*args, log_dir=log_dir, cls=HgarVehicle)
        assert isinstance(vehicle, HgarVehicle)
        try:
            vehicle.client = vehicle.connect()
        except BaseException:
            vehicle.stop()
            raise
        return vehicle

    def shared(self, module: pytest.Module, request: VehicleRequest) -> HgarVehicle:
        key = (module.nodeid, request)
        vehicle = self._shared.get(key)
        if vehicle is None:
            vehicle = self._shared[key] = self.start(module.nodeid, request)
            module.addfinalizer(lambda: self.stop_shared(key))
        if not vehicle.running:
            _refuse(_exit_message(vehicle, "module-scoped hgar-fc is no longer running"))
        return vehicle

    def stop_shared(self, key: tuple[str, VehicleRequest]) -> None:
        vehicle = self._shared.pop(key)
        _stop_checked(vehicle)

    def close(self) -> None:
        while self._shared:
            self.stop_shared(next(iter(self._shared)))


def _exit_message(vehicle: HgarVehicle, what: str) -> str:
    return (
        f"{what}: sysid {vehicle.sysid} exit code {vehicle.returncode}, logs in {vehicle.log_dir}\n"
        f"{tail(vehicle.stderr, 40)}"
    )


def _stop_checked(vehicle: HgarVehicle) -> None:
    """Stop; a vehicle that exits with an error fails the teardown (it is news for the test)."""
    if vehicle.stop() != 0:
        pytest.fail(_exit_message(vehicle, "hgar-fc exited with an error"), pytrace=False)


# ---------------------------------------------------------------------- hooks


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("hgar-fc", "hgar-fc test vehicles (docs/testing.md)")
    group.addoption(
        "--hgar-speedup",
        default=LOCKSTEP,
        metavar="N|lockstep",
        help="speed of hgar_vehicle vehicles whose marker names none (default: lockstep)",
    )
    group.addoption(
        "--hgar-keep-logs",
        metavar="DIR",
        help="write each vehicle's tlog, console output and parameters under DIR and keep them",
    )
    group.addoption(
        "--hgar-scope",
        choices=SCOPES,
        default="function",
        help="start a vehicle per test (default) or per module, where the marker names no scope",
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        f"{MARKER}(scope=, payload=, gains=, configuration=, params=, speedup=, sensors=, args=): "
        "configure the hgar_vehicle fixture (docs/testing.md)",
    )
    config.addinivalue_line(
        "markers", f"{SIM_MARKER}(**kw): keywords of hgar_fc.Simulation for the hgar_sim fixture"
    )
    try:
        _speedup(config.getoption("hgar_speedup"), "--hgar-speedup")
    except ValueError as exc:
        raise pytest.UsageError(str(exc)) from None


def _let_the_tlog_catch_up(vehicle: HgarVehicle) -> None:
    """Wait one tlog flush period of vehicle time, so the log covers the moment of failure."""
    client = getattr(vehicle, "client", None)
    if client is None or not vehicle.running:
        return
    from hgar_fc.app import SLOW_TASK_RATE_HZ  # the rate of the emulator's tlog flush task

    with contextlib.suppress(Exception):  # a vehicle that stopped talking: report what there is
        client.sleep(1.0 / SLOW_TASK_RATE_HZ + TLOG_FLUSH_MARGIN_S)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    report = yield
    if report.failed and report.when in ("setup", "call"):
        for vehicle in item.stash.get(_USED, []):
            _let_the_tlog_catch_up(vehicle)
            console = (
                f"log directory: {vehicle.log_dir}\n--- stdout ---\n{tail(vehicle.stdout)}\n"
                f"--- stderr ---\n{tail(vehicle.stderr)}"
            )
            report.sections.append((f"hgar-fc sysid {vehicle.sysid} console", console))
            tlog = vehicle.tlog_path
            if tlog is not None:
                digest = tlog_digest(tlog, vehicle.sysid)
                report.sections.append((f"hgar-fc sysid {vehicle.sysid} tlog", digest))
            client = getattr(vehicle, "client", None)
            if client is not None:
                texts = client_texts(client.statustexts)
                report.sections.append((f"hgar-fc sysid {vehicle.sysid} STATUSTEXT", texts))
    return report


# ---------------------------------------------------------------------- fixtures


@pytest.fixture(scope="session")
def hgar_vehicle_pool(
    pytestconfig: pytest.Config, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[VehiclePool]:
    """The session's vehicle starter (module-shared vehicles live here)."""
    pool = VehiclePool(pytestconfig, tmp_path_factory)
    yield pool
    pool.close()


@pytest.fixture
def hgar_vehicle(
    request: pytest.FixtureRequest, hgar_vehicle_pool: VehiclePool
) -> Iterator[HgarVehicle]:
    """An ``hgar-fc`` on free loopback ports with a connected ``.client`` (docs/testing.md)."""
    item = request.node
    scope, vehicle_request = _resolve(item, request.config)
    module = item.getparent(pytest.Module)
    used = item.stash.setdefault(_USED, [])
    if scope == "module" and module is not None:
        vehicle = hgar_vehicle_pool.shared(module, vehicle_request)
        used.append(vehicle)
        yield vehicle
        return
    vehicle = hgar_vehicle_pool.start(item.nodeid, vehicle_request)
    used.append(vehicle)
    try:
        yield vehicle
    finally:
        _stop_checked(vehicle)


@pytest.fixture
def hgar_sim(request: pytest.FixtureRequest) -> Any:
    """An in-process ``hgar_fc.Simulation`` built with the ``hgar_sim`` marker's keywords."""
    from hgar_fc.simulation import Simulation

    kw: dict[str, Any] = {}
    for mark in request.node.iter_markers(SIM_MARKER):
        for key, value in mark.kwargs.items():
            kw.setdefault(key, value)
    try:
        return Simulation(**kw)
    except TypeError as exc:
        _refuse(f"{SIM_MARKER}{kw}: {exc} (the marker takes Simulation's keywords)")
