"""What a render frame sends (docs/viewer.md 8): a node property goes out only when it changed
beyond what can be seen, a frame with nothing new sends nothing, and the panel shows a stepwise
change (the mode) in the frame that sees it while its continuous values wait for the panel
period. A real ``Viewer`` (its viser server on a free loopback port, no browser) over a fleet fed
with frames packed as the vehicle sends them; ``Outbox``/``Cached`` also on a recording handle.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator, Sequence

import numpy as np
import pytest

from hgar_view import geometry as g
from hgar_view.app import PANEL_PERIOD_S, Viewer
from hgar_view.dialect import hgar
from hgar_view.outbox import Cached, Outbox
from hgar_view.scene import ANGLE_EPS_RAD, POSITION_EPS_M
from hgar_view.telemetry import Fleet
from tests.unit.test_view_telemetry import fed, heartbeat, hgar_status

HOLD = 50593792  # PX4 AUTO.LOITER
POSITION = 196608  # PX4 POSCTL
CUSTOM = hgar.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


class Recorder:
    """A handle that records every property assignment."""

    def __init__(self) -> None:
        self.writes: list[tuple[str, object]] = []

    def __setattr__(self, name: str, value: object) -> None:
        if name != "writes":
            self.writes.append((name, value))
        object.__setattr__(self, name, value)


def test_a_vector_is_resent_only_beyond_its_threshold() -> None:
    box = Outbox()
    h = Recorder()
    c = Cached(h, box)
    eps = 0.001
    assert c.set_near("position", (1.0, 2.0, 3.0), eps)
    assert box.apply() == 1 and h.writes == [("position", (1.0, 2.0, 3.0))]
    # creeping by less than eps at a time does not accumulate unseen: the reference is the
    # value last SENT, so the third step (1.5 eps from it) goes out
    assert not c.set_near("position", (1.0 + 0.5 * eps, 2.0, 3.0), eps)
    assert not c.set_near("position", (1.0 + 0.9 * eps, 2.0, 3.0), eps)
    assert c.set_near("position", (1.0 + 1.5 * eps, 2.0, 3.0), eps)
    assert box.apply() == 1 and h.writes[-1] == ("position", (1.0 + 1.5 * eps, 2.0, 3.0))
    assert not c.set_near("position", (1.0 + 1.5 * eps, 2.0, 3.0 - 0.9 * eps), eps)
    assert len(box) == 0


def test_a_rotation_is_resent_only_beyond_its_angle() -> None:
    box = Outbox()
    h = Recorder()
    c = Cached(h, box)
    eps = 0.002
    assert c.set_rotation("wxyz", g.q_axis("z", 0.3), eps)
    assert not c.set_rotation("wxyz", g.q_axis("z", 0.3 + 0.9 * eps), eps)
    q = g.q_axis("z", 0.3)
    assert not c.set_rotation("wxyz", g.q_mul(g.q_axis("x", 0.9 * eps), q), eps)
    assert not c.set_rotation("wxyz", tuple(-x for x in q), eps)  # -q: the same rotation
    assert c.set_rotation("wxyz", g.q_mul(g.q_axis("x", 1.1 * eps), q), eps)
    assert box.apply() == 2
    assert [n for n, _ in h.writes] == ["wxyz", "wxyz"]


def test_set_sends_a_value_once() -> None:
    box = Outbox()
    h = Recorder()
    c = Cached(h, box)
    assert c.set("visible", False)  # also the first write of a default-looking value
    assert not c.set("visible", False)
    assert c.set("visible", True)
    box.apply()
    assert h.writes == [("visible", False), ("visible", True)]


class FleetSource:
    """A Source over a fleet the test feeds (time: ``t``)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.fleet = Fleet()
        self.t = 10.0

    def now_s(self) -> float:
        return self.t

    def advance(self, dt_wall_s: float) -> None:
        pass

    def close(self) -> None:
        pass


def position(t_ms: int, n: float, e: float = 0.0, d: float = 0.0) -> object:
    return hgar.MAVLink_local_position_ned_message(t_ms, n, e, d, 0.0, 0.0, 0.0)


@pytest.fixture
def viewer() -> Iterator[Viewer]:
    v = Viewer(FleetSource(), "frames test", port=0)
    try:
        yield v
    finally:
        v.close()


def test_frames_send_only_what_moved_beyond_a_visible_threshold(viewer: Viewer) -> None:
    fleet = viewer.source.fleet
    fed(heartbeat(base=CUSTOM, cm=HOLD), hgar_status(omega=(0, 0, 0, 0)), fleet=fleet)
    fed(position(1000, 1.0), fleet=fleet)
    viewer.frame(0.0)
    body = viewer.views[1].body.handle
    assert tuple(body.position) == pytest.approx(g.ned_to_scene((1.0, 0.0, 0.0)))
    writes = viewer.stats.writes
    viewer.frame(0.04)  # nothing new, rotors stopped: nothing at all goes out
    assert viewer.stats.writes == writes
    fed(position(1100, 1.0 + 0.5 * POSITION_EPS_M), fleet=fleet)
    viewer.frame(0.08)  # moved, but by less than a pixel: not resent
    assert viewer.stats.writes == writes
    assert tuple(body.position) == pytest.approx(g.ned_to_scene((1.0, 0.0, 0.0)))
    fed(position(1200, 1.0 + 3.0 * POSITION_EPS_M), fleet=fleet)
    viewer.frame(0.12)
    assert viewer.stats.writes == writes + 1  # the position, and nothing else
    assert tuple(body.position) == pytest.approx(g.ned_to_scene((1.0 + 3 * POSITION_EPS_M, 0, 0)))
    # an arm that turns beyond the angle threshold is resent; the others are not
    angles = (1.0, 1.0 + 0.5 * ANGLE_EPS_RAD, 1.0, 1.0)
    fed(hgar_status(angles=(1.0,) * 4), fleet=fleet)
    viewer.frame(0.16)
    writes = viewer.stats.writes
    fed(hgar_status(angles=angles), fleet=fleet)
    viewer.frame(0.20)
    assert viewer.stats.writes == writes
    fed(hgar_status(angles=(1.0, 1.0 + 2.0 * ANGLE_EPS_RAD, 1.0, 1.0)), fleet=fleet)
    viewer.frame(0.24)
    assert viewer.stats.writes == writes + 3  # the arm, and the blades' orientations and positions
    arm = viewer.views[1].arms[1].handle
    assert tuple(arm.wxyz) == pytest.approx(g.arm_orientation(1, 1.0 + 2.0 * ANGLE_EPS_RAD))


def _angle(q: Sequence[float], r: Sequence[float]) -> float:
    return 2.0 * math.acos(min(1.0, abs(sum(a * b for a, b in zip(q, r, strict=True)))))


def test_spinning_rotors_turn_the_blades_every_frame(viewer: Viewer) -> None:
    fleet = viewer.source.fleet
    omega = (100.0, 80.0, 100.0, 60.0)
    fed(heartbeat(), hgar_status(angles=(0.0,) * 4, omega=omega), position(1000, 0.0), fleet=fleet)
    viewer.frame(0.0)
    blades = viewer.views[1].blades.handle  # one batched mesh: four blades, one message
    before = np.array(blades.batched_wxyzs)
    writes = viewer.stats.writes
    viewer.frame(0.04)  # the same reported state, but the blades turn
    after = np.array(blades.batched_wxyzs)
    assert viewer.stats.writes == writes + 1  # the four orientations; the positions stay
    for i in range(4):
        step = abs(g.blade_phase_step(omega[i], g.ROTOR_SPINS[i], 0.04))
        assert _angle(before[i], after[i]) == pytest.approx(step, abs=1e-5)
        assert step > ANGLE_EPS_RAD


@pytest.mark.parametrize("beta_deg", [0.0, 40.0, 85.0])
def test_the_blades_ride_on_the_arms(viewer: Viewer, beta_deg: float) -> None:
    """Hub at r_p + L1 cos(beta) - lift sin(beta) from the centre, L1 sin(beta) + lift cos(beta)
    above the pivot plane (the arm frame q_z(psi) q_y(beta), the hub lift above the tube)."""
    beta = math.radians(beta_deg)
    fleet = viewer.source.fleet
    fed(heartbeat(), hgar_status(angles=(0.0,) * 4), position(1000, 0.0), fleet=fleet)
    viewer.frame(0.0)
    fed(hgar_status(angles=(beta,) * 4), fleet=fleet)
    viewer.frame(0.04)
    lift, arm = g.PROP_LIFT_M, g.ARM_TUBE_M
    for x, y, z in np.array(viewer.views[1].blades.handle.batched_positions):
        radial = g.PIVOT_RADIUS_M + arm * math.cos(beta) - lift * math.sin(beta)
        assert math.hypot(x, y) == pytest.approx(radial, abs=1e-6)
        assert -z == pytest.approx(arm * math.sin(beta) + lift * math.cos(beta), abs=1e-6)


def test_a_new_mode_shows_at_once_and_numbers_at_the_panel_period(viewer: Viewer) -> None:
    fleet = viewer.source.fleet
    fed(heartbeat(base=CUSTOM, cm=HOLD), hgar_status(), position(1000, 0.0, d=-1.0), fleet=fleet)
    viewer.frame(0.0)
    status = viewer.panel.status
    assert "| mode | Hold |" in status.content and "| altitude | 1.00 m |" in status.content
    fed(position(1100, 0.0, d=-2.0), fleet=fleet)
    viewer.frame(0.04)  # a continuous value: shown at the next panel period
    assert "| altitude | 1.00 m |" in status.content
    fed(heartbeat(base=CUSTOM, cm=POSITION), fleet=fleet)
    viewer.frame(0.08)  # a new mode: shown in this frame, with the numbers of now
    assert "| mode | Position |" in status.content and "| altitude | 2.00 m |" in status.content
    fed(position(1200, 0.0, d=-3.0), fleet=fleet)
    viewer.frame(0.5 * PANEL_PERIOD_S)
    assert "| altitude | 2.00 m |" in status.content
    viewer.frame(PANEL_PERIOD_S)
    assert "| altitude | 3.00 m |" in status.content
