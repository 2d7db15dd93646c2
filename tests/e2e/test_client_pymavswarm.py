"""Client matrix, pymavswarm 1.2.0 (a swarm library over pymavlink): connect, read the agent's
state from its telemetry (armed flag, attitude, battery), arm through it. pymavswarm's futures and
timeouts are wall-clock, so the vehicle runs paced; every wait is bounded, no speed asserted."""

from __future__ import annotations

import importlib.util
import socket
import time

import pytest

pytestmark = pytest.mark.e2e

WALL_TIMEOUT_S = 60.0
"""Hang guard (wall time: pymavswarm has no vehicle clock to wait on)."""


def _until(check, what: str) -> None:
    end = time.monotonic() + WALL_TIMEOUT_S
    while not check():
        assert time.monotonic() < end, f"pymavswarm: {what} not seen"
        time.sleep(0.05)


def test_pymavswarm_connects_reads_and_arms(launch) -> None:
    if importlib.util.find_spec("pymavswarm") is None:
        pytest.skip("pymavswarm is not installed in this environment")
    from pymavswarm import MavSwarm

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # pymavswarm waits for a heartbeat before it sends one, so it listens (udpin) on a port the
    # vehicle sends to (--out), as a PX4 SITL client on 14540 does
    v = launch("--speedup", "1", "--out", f"127.0.0.1:{port}")
    swarm = MavSwarm()
    try:
        assert swarm.connect(f"udpin:127.0.0.1:{port}", source_system=240)
        _until(lambda: any(a.system_id == v.sysid for a in swarm.agents), "the vehicle agent")
        agent = next(a for a in swarm.agents if a.system_id == v.sysid)
        _until(lambda: agent.battery.voltage > 20.0, "battery voltage from SYS_STATUS")
        assert agent.armed.value is False
        # pymavswarm's own wall-clock defaults (0.5 s per ACK, 1 s to see the state) are shorter
        # than a paced vehicle may lag on a loaded machine: give them the hang guard's scale
        future = swarm.arm(
            agent_ids=[(v.sysid, 1)],
            retry=True,
            message_timeout=WALL_TIMEOUT_S,
            ack_timeout=5.0,
            verify_state=True,
            verify_state_timeout=WALL_TIMEOUT_S / 2,
        )
        _until(future.done, "arm response")
        (response,) = future.result()
        assert response.result, response.code
        _until(lambda: agent.armed.value is True, "armed from HEARTBEAT")
    finally:
        swarm.disconnect()
