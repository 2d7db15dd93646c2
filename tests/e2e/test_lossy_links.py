"""Lossy links (issue 10 item 3): a ground station talks to hgar-fc through the impairment proxy
(tools/impair.py) and still downloads every parameter, uploads and downloads a 100-item plan
intact, and arms, takes off and lands, with no command executed twice.

Every bound is in vehicle time. The proxy delays in wall time, so against a lockstep vehicle a
delay is worth more vehicle time the faster the vehicle runs: the timed upload runs the vehicle
paced at half speed, where the client's wall-clock latency counts half, and the 30 % link runs
it paced at four times real time, so that a resend the proxy holds back 20 ms (or a starved test
thread longer) still reaches the vehicle within its command-repeat window of vehicle time, as on
a real link; against a lockstep vehicle running 50 times real time the same 20 ms are a vehicle
second, and such a late copy was executed a second time (docs/testing.md, "Lossy links: the
impairment proxy").
"""

from __future__ import annotations

import math
import re
import struct

import pytest

from ground_station.client import WireItem, connect, mavlink
from hgar_fc.dialect import use_hgar_dialect
from hgar_fc.mavlink.transport import Address
from tools.impair import Impairment, ImpairmentProxy

pytestmark = pytest.mark.e2e

LOSSY_30 = Impairment(loss=0.3, duplicate=0.05, reorder=0.1, reorder_s=0.02)
LOSSY_20 = Impairment(loss=0.2, duplicate=0.05, reorder=0.1, reorder_s=0.02)
LOSSY_30_SPEEDUP = 4.0
"""Vehicle speed of the 30 % link test: paced, so wall-time delays are bounded in vehicle time."""
PLAN_ITEMS = 100
UPLOAD_BOUND_S = 15.0
"""Vehicle seconds a 100-item upload may take through 20 % loss each way (issue 10 item 3)."""
COMMAND_TIMEOUT_S = 20.0
"""Vehicle seconds of resends (every 0.5 s) before a command gives up: 40 copies."""
FIRMWARE_COMMANDS = (
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM,
    mavlink.MAV_CMD_NAV_TAKEOFF,
    mavlink.MAV_CMD_NAV_LAND,
)


def _plan(n: int = PLAN_ITEMS) -> list[WireItem]:
    """n waypoints in LOCAL_NED (x, y metres x 1e4, z down), each different, within the range
    rules (10 km from home, 0.5 ... 100 m up)."""
    return [
        WireItem(
            mavlink.MAV_FRAME_LOCAL_NED,
            mavlink.MAV_CMD_NAV_WAYPOINT,
            (float(i % 5), 0.0, 0.0, float(i % 360)),
            x=i * 37_000,
            y=-i * 11_000,
            z=-(2.0 + 0.25 * i),
        )
        for i in range(n)
    ]


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _same(got: WireItem, sent: WireItem) -> bool:
    return (
        (got.frame, got.command, got.x, got.y, got.autocontinue)
        == (sent.frame, sent.command, sent.x, sent.y, sent.autocontinue)
        and got.z == _f32(sent.z)
        and all(a == _f32(b) for a, b in zip(got.params, sent.params, strict=True))
    )


def _proxy(vehicle, imp: Impairment, seed: int) -> ImpairmentProxy:
    return ImpairmentProxy(
        vehicle=Address("127.0.0.1", vehicle.gcs_port), up=imp, down=imp, seed=seed
    ).start()


def _command(client, command: int, *params: float) -> None:
    ack = client.command_long(command, *params, timeout_s=COMMAND_TIMEOUT_S)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack


def _summary_counts(summary: str) -> tuple[int, int]:
    m = re.search(r"commands executed (\d+) \(repeats answered (\d+)\)", summary)
    assert m is not None, summary
    return int(m[1]), int(m[2])


def _received_commands(tlog) -> int:
    """COMMAND_LONGs of the firmware commands the vehicle accepted from the ground station."""
    log = use_hgar_dialect().mavlink_connection(str(tlog), dialect="hgar")
    n = 0
    while (m := log.recv_match(type="COMMAND_LONG")) is not None:
        if m.get_srcSystem() == 255 and m.command in FIRMWARE_COMMANDS:
            n += 1
    return n


def test_30_percent_loss_with_duplicates_and_reordering_loses_and_repeats_nothing(launch, tmp_path):
    tlog = tmp_path / "lossy.tlog"
    v = launch("--speedup", str(LOSSY_30_SPEEDUP), "--tlog", str(tlog))
    direct = v.client()
    reference = direct.fetch_all_params()
    with _proxy(v, LOSSY_30, seed=3) as proxy:
        gcs = connect(f"udpout:{proxy.client_address}", ready_timeout_s=60.0)
        try:
            params = gcs.fetch_all_params(timeout_s=300.0)
            # Every index once, every value the one a lossless link reads.
            assert params.counts_seen == {reference.count}
            assert sorted(params.indices.values()) == list(range(reference.count))
            assert params.values == pytest.approx(reference.values, nan_ok=True)

            plan = _plan()
            assert gcs.upload_mission(plan) == mavlink.MAV_MISSION_ACCEPTED
            got = gcs.download_mission(timeout_s=300.0)
            assert len(got) == PLAN_ITEMS
            assert all(_same(a, b) for a, b in zip(got, plan, strict=True))
            assert direct.download_mission() == got  # what the vehicle holds

            gcs.wait_armable()
            _command(gcs, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            nan = math.nan
            _command(gcs, mavlink.MAV_CMD_NAV_TAKEOFF, nan, 0, 0, nan, nan, nan, nan)
            gcs.wait_for(lambda c: c.altitude_m > 2.0, 60.0, "climbing")
            _command(gcs, mavlink.MAV_CMD_NAV_LAND)
            gcs.wait_disarmed(timeout_s=120.0)
        finally:
            gcs.close()
        lost = proxy.up.stats.lost + proxy.down.stats.lost
        duplicated = proxy.up.stats.duplicated + proxy.down.stats.duplicated
    assert lost > 100 and duplicated > 10  # the link was as bad as asked
    v.stop()
    executed, repeats = _summary_counts(v.summary)
    assert executed == len(FIRMWARE_COMMANDS)  # arm, takeoff, land: each once
    assert _received_commands(tlog) == executed + repeats


def test_100_item_upload_through_20_percent_loss_within_15_vehicle_seconds(launch):
    v = launch("--speedup", "0.5")
    with _proxy(v, LOSSY_20, seed=5) as proxy:
        gcs = connect(f"udpout:{proxy.client_address}", ready_timeout_s=60.0)
        try:
            plan = _plan()
            t0 = gcs.vehicle_time_s
            assert gcs.upload_mission(plan) == mavlink.MAV_MISSION_ACCEPTED
            took_s = gcs.vehicle_time_s - t0
        finally:
            gcs.close()
    got = v.client().download_mission()  # what the vehicle holds, read on a clean link
    assert len(got) == PLAN_ITEMS
    assert all(_same(a, b) for a, b in zip(got, plan, strict=True))
    assert took_s <= UPLOAD_BOUND_S, f"upload took {took_s:.1f} vehicle s"
