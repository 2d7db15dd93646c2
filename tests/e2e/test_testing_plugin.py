"""The pytest plugin (hgar_fc.testing, docs/testing.md) as a user's project meets it: inner pytest
runs (``pytester``) whose tests use ``hgar_vehicle`` and ``hgar_sim`` and record what they saw;
the outer test checks the recordings, the reports and the machine after the run (processes gone,
ports free). Vehicles run in lockstep unless a test says otherwise."""

from __future__ import annotations

import importlib.util
import json
import os
import re
from pathlib import Path

import pytest

from hgar_fc.mavlink.transport import Address, EndpointSpec, PortPlan
from hgar_fc.testing.process import cli_supports

pytestmark = pytest.mark.e2e

pytest_plugins = ["pytester"]

RECORD = """
import json, os
from pathlib import Path

OUT = Path(os.environ["HGAR_PLUGIN_OUT"])


def record(name, v, **extra):
    data = {"sysid": v.sysid, "ports": v.ports, "pid": v.proc.pid, "banner": v.banner,
            "log_dir": str(v.log_dir), "target": v.client.target_system,
            "urls": [v.gcs_url, v.api_url], **extra}
    (OUT / f"{name}.json").write_text(json.dumps(data))
"""


def _load(out: Path, name: str) -> dict:
    return json.loads((out / f"{name}.json").read_text())


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def _ports_free(ports: dict[str, int]) -> bool:
    specs = tuple(EndpointSpec(n, Address("127.0.0.1", p)) for n, p in ports.items())
    return PortPlan(0, 1, specs).can_bind()


@pytest.fixture(autouse=True)
def _inner_runs_are_not_xdist_workers(monkeypatch: pytest.MonkeyPatch) -> None:
    """The inner pytest runs in this process: without this they would inherit the outer xdist
    worker's PYTEST_XDIST_WORKER and name their kept logs after it."""
    for name in ("PYTEST_XDIST_WORKER", "PYTEST_XDIST_WORKER_COUNT", "PYTEST_XDIST_TESTRUNUID"):
        monkeypatch.delenv(name, raising=False)


@pytest.fixture
def out(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    path = tmp_path / "recorded"
    path.mkdir()
    monkeypatch.setenv("HGAR_PLUGIN_OUT", str(path))
    return path


def test_vehicles_per_test_and_per_module_and_logs_on_failure(pytester, out: Path) -> None:
    pytester.makepyfile(
        record=RECORD,
        test_user="""
import pytest
from ground_station.client import CommandError
from record import record


@pytest.mark.hgar_vehicle(payload=0.2, params={"MIS_TAKEOFF_ALT": 3.25}, configuration="ground")
def test_configured(hgar_vehicle):
    c = hgar_vehicle.client
    record("configured", hgar_vehicle,
           payload=c.get_param("SIM_PAYLOAD_KG"), takeoff_alt=c.get_param("MIS_TAKEOFF_ALT"))
    c.wait_configuration("ground", timeout_s=1.0)


def test_fails_on_a_refusal(hgar_vehicle):
    record("failing", hgar_vehicle)
    hgar_vehicle.client.takeoff(2.0)  # not armed: the vehicle refuses, the test fails
""",
        test_shared="""
import pytest
from record import record

pytestmark = pytest.mark.hgar_vehicle(scope="module")


def test_first(hgar_vehicle):
    hgar_vehicle.client.set_param("MIS_TAKEOFF_ALT", 4.5)
    record("shared1", hgar_vehicle)


def test_second_sees_the_first_ones_vehicle(hgar_vehicle):
    record("shared2", hgar_vehicle, alt=hgar_vehicle.client.get_param("MIS_TAKEOFF_ALT"))


@pytest.mark.hgar_vehicle(payload=0.1)
def test_other_configuration_gets_its_own(hgar_vehicle):
    record("shared_other", hgar_vehicle, alt=hgar_vehicle.client.get_param("MIS_TAKEOFF_ALT"))
""",
    )
    result = pytester.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(passed=4, failed=1)
    configured, failing = _load(out, "configured"), _load(out, "failing")
    shared = [_load(out, n) for n in ("shared1", "shared2", "shared_other")]
    everyone = [configured, failing, *shared]

    # The configuration reached the vehicle, and every vehicle kept off the default GCS ports.
    assert (configured["payload"], configured["takeoff_alt"]) == pytest.approx((0.2, 3.25))
    assert "ground configuration, lockstep" in configured["banner"][0]
    for v in everyone:
        assert v["target"] == v["sysid"]
        assert v["urls"] == [
            f"udpout:127.0.0.1:{v['ports']['gcs']}",
            f"udpout:127.0.0.1:{v['ports']['api']}",
        ]
        endpoints = [ln for ln in v["banner"] if ln.startswith(("gcs:", "api:"))]
        assert len(endpoints) == 2
        assert all(ln.endswith("replies to its peers (--no-default-targets)") for ln in endpoints)
    # One vehicle per module and configuration: the second test saw the first one's parameter.
    assert shared[0]["pid"] == shared[1]["pid"] != shared[2]["pid"]
    assert shared[1]["alt"] == pytest.approx(4.5)
    assert shared[2]["alt"] == pytest.approx(2.5)  # MIS_TAKEOFF_ALT's default
    assert len({v["pid"] for v in everyone}) == 4

    # The failure carries the vehicle's console and tlog, up to the refusal.
    text = result.stdout.str()
    sysid = failing["sysid"]
    assert f"hgar-fc sysid {sysid} console" in text and f"hgar-fc sysid {sysid} tlog" in text
    assert "replies to its peers (--no-default-targets)" in text
    assert f"hgar-fc sysid {sysid} STATUSTEXT" in text
    assert "command MAV_CMD_NAV_TAKEOFF from sysid 255" in text
    assert "mode LOITER, disarmed" in text
    assert re.search(r"t = +[0-9.]+ s  severity 4: Takeoff refused: not armed", text)
    assert f"hgar-fc sysid {configured['sysid']} console" not in text  # it passed

    # After the run: every process is gone and every port can be bound again.
    for v in everyone:
        assert _gone(v["pid"]), v
        assert _ports_free(v["ports"]), v


@pytest.mark.skipif(importlib.util.find_spec("xdist") is None, reason="pytest-xdist not installed")
def test_two_parallel_vehicles_under_xdist(pytester, out: Path) -> None:
    """Two xdist workers, each with its own vehicle, alive at the same time (a file barrier):
    distinct sysids and ports, and arming one leaves the other disarmed."""
    pytester.makepyfile(
        record=RECORD,
        test_parallel="""
import time
import pytest
from record import OUT, record

GUARD_S = 120.0  # wall-clock guard: the other worker's vehicle must come up meanwhile


def _wait_file(name):
    end = time.monotonic() + GUARD_S
    while not (OUT / name).exists():
        assert time.monotonic() < end, f"{name} never appeared: the tests did not run in parallel"
        time.sleep(0.05)


@pytest.mark.hgar_vehicle(sensors="ideal")  # ready to arm at once: the test is about ports
@pytest.mark.parametrize("me, other", [("a", "b"), ("b", "a")])
def test_side_by_side(hgar_vehicle, me, other):
    (OUT / f"{me}.up").touch()
    _wait_file(f"{other}.up")
    if me == "a":
        hgar_vehicle.client.arm()
        hgar_vehicle.client.wait_for(lambda c: c.armed, 2.0, "armed")
        (OUT / "a.armed").touch()
        _wait_file("b.checked")
    else:
        _wait_file("a.armed")
        hgar_vehicle.client.sleep(1.0)
        assert not hgar_vehicle.client.armed
        (OUT / "b.checked").touch()
    record(me, hgar_vehicle, worker=__import__("os").environ.get("PYTEST_XDIST_WORKER"))
""",
    )
    result = pytester.runpytest_subprocess("-n", "2", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=2)
    a, b = _load(out, "a"), _load(out, "b")
    assert a["worker"] != b["worker"]
    assert a["sysid"] != b["sysid"] and a["target"] == a["sysid"] and b["target"] == b["sysid"]
    assert set(a["ports"].values()).isdisjoint(b["ports"].values())
    for v in (a, b):
        assert _gone(v["pid"]) and _ports_free(v["ports"])


def test_keep_logs_speedup_option_sensors_bad_keywords_and_hgar_sim(pytester, out: Path) -> None:
    logs = pytester.path / "kept"
    sensors_ok = cli_supports("--sensors")
    pytester.makepyfile(
        record=RECORD,
        test_options="""
import pytest
from record import record


def test_runs_at_the_option_speed(hgar_vehicle):
    hgar_vehicle.client.sleep(1.5)
    record("speed", hgar_vehicle)


@pytest.mark.hgar_vehicle(sensors="ideal", speedup="lockstep")
def test_sensors(hgar_vehicle):
    record("sensors", hgar_vehicle)


@pytest.mark.hgar_vehicle(payloed=0.1)
def test_misspelt_keyword(hgar_vehicle):
    pass


@pytest.mark.hgar_sim(payload_kg=0.1, configuration="ground")
def test_sim(hgar_sim):
    hgar_sim.run_for(0.5)
    assert hgar_sim.state.payload_kg == pytest.approx(0.1)
    assert hgar_sim.state.configuration == "ground"
    assert hgar_sim.state.t_s >= 0.5
""",
    )
    result = pytester.runpytest(
        "-p", "no:cacheprovider", "--hgar-speedup", "5", "--hgar-keep-logs", str(logs)
    )
    text = result.stdout.str()
    if sensors_ok:
        result.assert_outcomes(passed=3, errors=1)
        assert "lockstep" in _load(out, "sensors")["banner"][0]
    else:
        result.assert_outcomes(passed=2, errors=2)
        assert "this hgar-fc has no --sensors option" in text
    assert "unknown hgar_vehicle keyword(s) ['payloed']" in text

    speed = _load(out, "speed")
    assert "speedup x5" in speed["banner"][0]
    kept = Path(speed["log_dir"])
    assert kept.parent == logs and kept.name.endswith("test_runs_at_the_option_speed")
    stdout = (kept / "stdout.txt").read_text()
    assert "hgar-fc stopped on SIGTERM" in stdout  # the log was written to the end
    from hgar_fc.dialect import use_hgar_dialect

    tlog = use_hgar_dialect().mavlink_connection(str(kept / "vehicle.tlog"), dialect="hgar")
    beats = 0
    while (msg := tlog.recv_match(type="HEARTBEAT")) is not None:
        beats += msg.get_srcSystem() == speed["sysid"]
    tlog.close()
    assert beats >= 2  # 1 Hz heartbeats over the 1.5 s the test slept


def test_bad_speedup_option_is_a_usage_error(pytester) -> None:
    pytester.makepyfile(test_nothing="def test_nothing():\n    pass\n")
    result = pytester.runpytest("-p", "no:cacheprovider", "--hgar-speedup", "fast")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "speedup must be 'lockstep' or a number > 0, not 'fast'" in result.stderr.str()
