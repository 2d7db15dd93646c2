"""Mission and parameter transfers through a lossy link (issue 10 item 3), at real time.

``hgar-fc --speedup 1`` behind the impairment proxy (tools/impair.py; loss each way, 5 %
duplicates, 10 % reordered by 20 ms), a ``ground_station.client`` on the far side. Figures
(printed by ``tools/bench.py``, not asserted), for 20 % and 30 % loss:

* ``lossy<L>_upload_vehicle_s`` / ``_wall_s``: a 100-item mission upload, MISSION_COUNT to
  the ACCEPTED MISSION_ACK [<= 15 s at 20 %];
* ``lossy<L>_download_vehicle_s`` / ``_wall_s``: the same plan downloaded;
* ``lossy<L>_params_vehicle_s``: the full parameter download.

Run it in a private network namespace (docs/testing.md)::

    unshare -n bash -c 'ip link set lo up; .venv/bin/python tools/bench.py --only lossy_link'
"""

from __future__ import annotations

import time

from ground_station.client import WireItem, connect, mavlink
from hgar_fc.mavlink.transport import GCS_LOCAL_PORT_BASE, Address
from tools.benchmarks.emulator import _start, _summary
from tools.impair import Impairment, ImpairmentProxy

LOSSES = (0.2, 0.3)
ITEMS = 100


def _plan() -> list[WireItem]:
    return [
        WireItem(
            mavlink.MAV_FRAME_LOCAL_NED,
            mavlink.MAV_CMD_NAV_WAYPOINT,
            (0.0, 0.0, 0.0, 0.0),
            x=i * 10_000,
            y=0,
            z=-5.0,
        )
        for i in range(ITEMS)
    ]


def _timed(client, method: str, *args, **kw) -> tuple[float, float]:
    v0, w0 = client.vehicle_time_s, time.perf_counter()
    getattr(client, method)(*args, **kw)
    return client.vehicle_time_s - v0, time.perf_counter() - w0


def bench_lossy() -> dict[str, float]:
    figures: dict[str, float] = {}
    for loss in LOSSES:
        name = f"lossy{round(loss * 100)}"
        proc, n = _start("--no-default-targets", "--sensors", "ideal")
        imp = Impairment(loss=loss, duplicate=0.05, reorder=0.1, reorder_s=0.02)
        proxy = ImpairmentProxy(
            vehicle=Address("127.0.0.1", GCS_LOCAL_PORT_BASE + n), up=imp, down=imp, seed=1
        ).start()
        try:
            gcs = connect(f"udpout:{proxy.client_address}", ready_timeout_s=60.0)
            try:
                up = _timed(gcs, "upload_mission", _plan())
                down = _timed(gcs, "download_mission", timeout_s=300.0)
                params = _timed(gcs, "fetch_all_params", timeout_s=300.0)
            finally:
                gcs.close()
        finally:
            proxy.close()
            _summary(proc, stop=True)
        figures[f"{name}_upload_vehicle_s"], figures[f"{name}_upload_wall_s"] = up
        figures[f"{name}_download_vehicle_s"], figures[f"{name}_download_wall_s"] = down
        figures[f"{name}_params_vehicle_s"] = params[0]
    return figures


BENCHMARKS = {"lossy_link": bench_lossy}
