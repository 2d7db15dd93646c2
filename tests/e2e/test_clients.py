"""Real clients against the emulator: MAVProxy (driven through its console, non-interactively,
with the HGAR dialect registered by ``hgar_fc.mavlink.mavutil_setup``) and MAVSDK-Python 4 (the
native ``libcmavsdk`` binding; it needs no ``mavsdk_server``). Both keep wall-clock timeouts and
send their heartbeats on the wall clock, so the vehicle runs paced here, not in lockstep."""

from __future__ import annotations

import importlib.util
import queue
import re
import socket
import subprocess
import sys
import threading
import time

import pytest

from ground_station.client import mavlink

pytestmark = pytest.mark.e2e

WALL_TIMEOUT_S = 60.0
"""Hang guard of the waits on MAVProxy's and MAVSDK's output (wall time: they have no vehicle
clock to wait on); a passing test never waits this long."""


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _Console:
    """A MAVProxy process fed commands on stdin; its output lines are collected."""

    def __init__(self, master: str, cwd: str) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "hgar_fc.mavlink.mavutil_setup", "mavproxy", master],
            cwd=cwd,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def send(self, command: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float = WALL_TIMEOUT_S) -> re.Match[str]:
        regex = re.compile(pattern)
        end = time.monotonic() + timeout_s
        for line in self.seen:
            if (m := regex.search(line)) is not None:
                return m
        while time.monotonic() < end:
            try:
                line = self.lines.get(timeout=0.1)
            except queue.Empty:
                continue
            self.seen.append(line)
            if (m := regex.search(line)) is not None:
                return m
        raise AssertionError(
            f"MAVProxy never printed {pattern!r}; output:\n" + "\n".join(self.seen)
        )

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def test_mavproxy_arms_changes_mode_and_reads_a_parameter(launch, tmp_path) -> None:
    if importlib.util.find_spec("MAVProxy") is None:
        pytest.skip("MAVProxy is not installed in this environment")
    params = tmp_path / "v.params"
    params.write_text("MIS_TAKEOFF_ALT 3.75\n")
    v = launch("--speedup", "2", "--params", str(params))
    observer = v.client()
    console = _Console(f"--master=udpout:127.0.0.1:{v.gcs_port}", str(tmp_path))
    try:
        console.expect(rf"Detected vehicle {v.sysid}:1")
        console.send("param fetch MIS_TAKEOFF_ALT")
        value = console.expect(r"MIS_TAKEOFF_ALT = ([0-9.]+)")
        assert float(value.group(1)) == pytest.approx(3.75)
        console.send("arm throttle")
        console.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED")
        observer.wait_for(lambda c: c.armed, 5.0, "armed by MAVProxy")
        # MAVProxy 1.8.75's "mode POSCTL" passes PX4's mode tuple as a float and fails;
        # DO_SET_MODE with PX4's main mode (3 = POSCTL) is what its PX4 users type instead.
        console.send("long DO_SET_MODE 1 3 0")
        console.expect(r"COMMAND_ACK: DO_SET_MODE: ACCEPTED")
        observer.wait_mode("Position", timeout_s=5.0)
        console.send("status HGAR_STATUS")
        status = console.expect(r"HGAR_STATUS \{.*configuration : (\d+)")
        assert int(status.group(1)) == mavlink.HGAR_CONFIGURATION_AIR
        console.send("disarm")
        observer.wait_disarmed(timeout_s=5.0)
    finally:
        console.close()


def test_mavsdk_connects_reads_telemetry_arms_takes_off_and_lands(launch) -> None:
    try:  # the native library may fail to load (LibraryNotFoundError is no ImportError)
        import mavsdk
        from mavsdk.plugins.action import Action
        from mavsdk.plugins.telemetry import LandedState, Telemetry
    except Exception as exc:
        pytest.skip(f"MAVSDK-Python cannot be loaded here: {exc!r}")

    port = _free_udp_port()
    v = launch("--speedup", "4", "--out", f"127.0.0.1:{port}")
    sdk = mavsdk.Mavsdk(
        mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION)
    )
    try:
        assert (
            sdk.add_any_connection(f"udpin://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
        )
        system = sdk.first_autopilot(WALL_TIMEOUT_S)
        assert system is not None
        assert system.get_system_id() == v.sysid
        assert system.autopilot_type() == mavsdk.Autopilot.PX4
        telemetry, action = Telemetry(system), Action(system)

        def until(check, what: str, timeout_s: float = WALL_TIMEOUT_S) -> None:
            end = time.monotonic() + timeout_s
            while not check():
                assert time.monotonic() < end, f"MAVSDK: {what} not seen"
                time.sleep(0.05)

        until(telemetry.health_all_ok, "health_all_ok")
        position = telemetry.position()
        assert position.latitude_deg == pytest.approx(47.397742, abs=1e-6)
        assert position.relative_altitude_m == pytest.approx(0.0, abs=0.05)
        action.set_takeoff_altitude(3.0)
        assert action.get_takeoff_altitude() == pytest.approx(3.0)
        action.arm()
        until(telemetry.armed, "armed")
        action.takeoff()
        until(lambda: telemetry.position().relative_altitude_m > 2.9, "climb to 3 m")
        until(telemetry.in_air, "in air")
        v.client().sleep(2.0)  # settle for 2 s of vehicle time (MAVSDK has no vehicle clock)
        assert telemetry.position().relative_altitude_m == pytest.approx(3.0, abs=0.1)
        action.land()
        until(lambda: telemetry.landed_state() == LandedState.ON_GROUND, "on ground")
        until(lambda: not telemetry.armed(), "auto-disarm")
    finally:
        sdk.destroy()
