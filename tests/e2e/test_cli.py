"""The ``hgar-fc`` command line end to end: start-up lines, warnings, refusals of bad options,
port clashes, signals and summary, --home, --configuration, --autopilot, --payload, signing."""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from ground_station.client import CommandError, connect, mavlink
from hgar_fc.dialect import use_hgar_dialect
from tests.e2e.conftest import INSTANCES, hgar_fc_command, start_vehicle

mavutil = use_hgar_dialect()

pytestmark = pytest.mark.e2e

KEY_HEX = "a5" * 32


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    # timeout: a hang guard for a command that should exit at once, not a speed limit
    return subprocess.run(
        [*hgar_fc_command(), *args], capture_output=True, text=True, timeout=120, check=False
    )


def test_startup_prints_each_endpoint_on_one_line(launch) -> None:
    v = launch("--lockstep")
    gcs_lines = [ln for ln in v.banner if ln.startswith("gcs: ")]
    api_lines = [ln for ln in v.banner if ln.startswith("api: ")]
    assert len(gcs_lines) == len(api_lines) == 1
    # Test vehicles run with --no-default-targets: they must never reach 14550 or 14540+N.
    assert (
        gcs_lines[0]
        == f"gcs: udp 127.0.0.1:{v.gcs_port}, replies to its peers (--no-default-targets)"
    )
    assert (
        api_lines[0]
        == f"api: udp 127.0.0.1:{v.api_port}, replies to its peers (--no-default-targets)"
    )
    assert f"sysid {v.sysid} " in v.banner[0]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--home", "47.1,8.5"), "LAT,LON"),
        (("--home", "95,8.5,400"), "latitude"),
        (("--signing-key", "abcd"), "32 bytes"),
        (("--speedup", "0"), "positive"),
        (("--payload", "0.9", "--duration", "0"), "SIM_PAYLOAD_KG"),
        (("--lockstep", "--speedup", "2"), "not allowed"),
        (("--out", "nohost"), "HOST:PORT"),
    ],
)
def test_bad_options_are_refused_with_a_reason(args, message) -> None:
    result = _run("--instance", "254", *args)
    assert result.returncode == 2, result
    assert message in result.stderr


@pytest.mark.parametrize("sysid", ["255", "245"])
def test_ground_station_sysid_warns_and_duration_stops(launch, sysid) -> None:
    v = launch("--lockstep", "--sysid", sysid, "--duration", "2")
    assert v.wait() == 0
    assert f"sysid {sysid}" in v.stderr and "WARNING" in v.stderr
    assert v.summary.startswith("hgar-fc stopped after --duration: sim 2.000 s")


def test_second_vehicle_on_the_same_instance_fails_with_a_hint(launch) -> None:
    v = launch("--lockstep")
    result = _run("--instance", str(v.instance), "--lockstep")
    assert result.returncode == 1
    assert "cannot bind" in result.stderr and "--instance" in result.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_cleanly_with_a_summary(launch, sig) -> None:
    v = launch("--speedup", "2")
    c = v.client()
    c.sleep(1.0)
    assert v.stop(sig) == 0
    line = v.summary
    assert line.startswith(f"hgar-fc stopped on {signal.Signals(sig).name}: sim ")
    for part in ("s wall (x", "jitter p50/p99/max", "overruns", "frames in", "out"):
        assert part in line
    frames_in = int(line.split("frames in ")[1].split()[0])
    assert frames_in >= 2  # at least the client's heartbeats


def test_home_sets_origin_and_initial_heading(launch) -> None:
    v = launch("--lockstep", "--home", "10.5,20.25,100,90")
    c = v.client()
    origin = c.origin()
    assert (origin.lat_deg, origin.lon_deg, origin.alt_amsl_m) == pytest.approx(
        (10.5, 20.25, 100.0), abs=1e-6
    )
    att = c.wait_message("ATTITUDE")
    assert att.yaw == pytest.approx(math.pi / 2, abs=0.01)
    gp = c.wait_message("GLOBAL_POSITION_INT")
    assert gp.hdg == pytest.approx(9000, abs=100)
    assert gp.alt == pytest.approx(100_000, abs=100)


def test_ground_configuration_generic_autopilot_and_payload(launch) -> None:
    v = launch(
        "--lockstep", "--configuration", "ground", "--autopilot", "generic", "--payload", "0.1"
    )
    c = v.client()
    assert c.wait_message("HEARTBEAT").autopilot == mavlink.MAV_AUTOPILOT_GENERIC
    c.wait_configuration("ground", timeout_s=1.0)
    assert c.get_param("SIM_PAYLOAD_KG") == pytest.approx(0.1)
    assert c.wait_message("HGAR_STATUS").payload == pytest.approx(0.1)


def test_signing_drops_unsigned_commands_and_answers_signed_ones(launch) -> None:
    v = launch("--signing-key", KEY_HEX)
    signed = v.client(signing_key=bytes.fromhex(KEY_HEX))
    assert signed.wait_message("HEARTBEAT").get_signed()
    assert signed.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE, 148).accepted
    unsigned = connect(f"udpout:127.0.0.1:{v.api_port}")
    v.clients.append(unsigned)
    with pytest.raises(CommandError, match="no COMMAND_ACK"):
        unsigned.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE, 148, timeout_s=1.0)


def test_start_vehicle_helper_refuses_a_broken_command_line() -> None:
    with pytest.raises(RuntimeError, match="hgar-fc"):
        start_vehicle("--gains", "nonsense", instance=254)


def _gps_track(path) -> list[tuple[int, int, int, int]]:
    log = mavutil.mavlink_connection(str(path), dialect="hgar")
    track = []
    while (msg := log.recv_match(type="GPS_RAW_INT")) is not None:
        track.append((msg.time_usec, msg.lat, msg.lon, msg.alt))
    log.close()
    return track


def test_seed_reproduces_a_noisy_run_exactly(launch, tmp_path) -> None:
    params = tmp_path / "noise.params"
    params.write_text("SIM_NOISE_EN 1\n")
    tracks = []
    for i, seed in enumerate(("7", "7", "8")):
        log = tmp_path / f"run{i}.tlog"
        v = launch(
            "--lockstep",
            "--duration",
            "3",
            "--seed",
            seed,
            "--tlog",
            str(log),
            "--params",
            str(params),
            "--params-save",
            str(tmp_path / "out.params"),
            sensors=None,  # no --sensors: the parameter file's SIM_NOISE_EN applies
        )
        assert v.wait() == 0
        tracks.append(_gps_track(log))
    assert len(tracks[0]) == 15  # GPS_RAW_INT at 5 Hz for 3 s
    assert len({fix[1:] for fix in tracks[0]}) > 1  # the noise is on
    assert tracks[0] == tracks[1]
    assert tracks[0] != tracks[2]


def test_listen_opens_another_endpoint_whose_peers_become_links(launch, tmp_path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    v = launch("--lockstep", "--listen", f"127.0.0.1:{port}")
    assert any(ln.startswith(f"listen1: udp 127.0.0.1:{port}") for ln in v.banner)
    c = connect(f"udpout:127.0.0.1:{port}")
    v.clients.append(c)
    assert c.target_system == v.sysid
    assert c.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE, 148).accepted


_PARENT = """
import subprocess, sys, time
out = open(sys.argv[1], "wb")
proc = subprocess.Popen(sys.argv[2:], stdout=out, stderr=subprocess.STDOUT)
print(proc.pid, flush=True)
time.sleep(3600)
"""
STOP_GUARD_S = 120.0
"""A hang guard for the vehicle's exit, not a speed limit."""


def _gone(pid: int) -> bool:
    """The process ended (a zombie nobody reaped counts as ended)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def test_exit_with_parent_stops_the_vehicle_when_its_parent_is_killed(tmp_path) -> None:
    """A parent that starts ``hgar-fc --exit-with-parent`` and is then SIGKILLed (a test run
    killed by CI) takes the vehicle with it, which stops as on SIGTERM, with its summary."""
    from hgar_fc.cli import RUNNING_LINE

    out = tmp_path / "vehicle.txt"
    n = INSTANCES.take()
    cmd = [*hgar_fc_command(), "--instance", str(n), "--no-default-targets", "--lockstep"]
    parent = subprocess.Popen(
        [sys.executable, "-c", _PARENT, str(out), *cmd, "--exit-with-parent"],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert parent.stdout is not None
        pid = int(parent.stdout.readline())
        deadline = time.monotonic() + STOP_GUARD_S
        while RUNNING_LINE not in out.read_text() and time.monotonic() < deadline:
            assert not _gone(pid), out.read_text()
            time.sleep(0.05)
        assert RUNNING_LINE in out.read_text()
        assert not _gone(pid)
    finally:
        parent.kill()
        parent.wait()
    deadline = time.monotonic() + STOP_GUARD_S
    while not _gone(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    if not _gone(pid):
        os.kill(pid, signal.SIGKILL)
        pytest.fail("the vehicle outlived its parent")
    assert "hgar-fc stopped on SIGTERM: " in out.read_text()
