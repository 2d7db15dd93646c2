"""The viewer's drawing of the HGAR: arm kinematics against closed forms (docs/model.md 2.1, 6.1),
the NED -> scene map, and the visual rules for rotors and payload."""

from __future__ import annotations

import math

import pytest

from hgar_fc.airframe import ARM, HGAR
from hgar_view import geometry as g

L = HGAR.arm_length_m
L1 = ARM.l1_m
R_P = L - L1
FLAT_HUBS = ((0.0, -L, 0.0), (L, 0.0, 0.0), (0.0, L, 0.0), (-L, 0.0, 0.0))
"""docs/model.md 2.1: rotor 1 left, 2 front, 3 right, 4 rear, at L from the centre (FRD)."""


@pytest.mark.parametrize("i", range(4))
def test_flat_arm_puts_the_rotor_at_the_airframe_layout(i: int) -> None:
    assert g.rotor_hub_frd_m(i, 0.0) == pytest.approx(FLAT_HUBS[i], abs=1e-12)


@pytest.mark.parametrize("i", range(4))
@pytest.mark.parametrize("beta_deg", [30.0, 60.0, 85.0])
def test_folding_lifts_the_rotor_on_a_circle_about_the_pivot(i: int, beta_deg: float) -> None:
    beta = math.radians(beta_deg)
    x, y, z = g.rotor_hub_frd_m(i, beta)
    radial = math.hypot(x, y)
    assert radial == pytest.approx(R_P + L1 * math.cos(beta), abs=1e-12)
    assert z == pytest.approx(-L1 * math.sin(beta), abs=1e-12)  # up is -z in FRD
    # it stays in the arm's vertical plane
    ux, uy, _ = FLAT_HUBS[i]
    assert x * uy - y * ux == pytest.approx(0.0, abs=1e-12)


def test_folded_tip_radius_is_the_model_value() -> None:
    """docs/model.md 6.3: folded tip radius r_p + L1 cos 85 deg = 0.138 m."""
    x, y, _ = g.rotor_hub_frd_m(1, ARM.beta_lock_rad)
    assert math.hypot(x, y) == pytest.approx(0.138, abs=5e-4)


def test_ned_maps_to_an_up_is_up_scene() -> None:
    assert g.ned_to_scene((1.0, 0.0, 0.0)) == pytest.approx((0.0, 1.0, g.CG_HEIGHT_M))
    assert g.ned_to_scene((0.0, 1.0, 0.0)) == pytest.approx((1.0, 0.0, g.CG_HEIGHT_M))
    assert g.ned_to_scene((0.0, 0.0, -2.0)) == pytest.approx((0.0, 0.0, 2.0 + g.CG_HEIGHT_M))


def _yaw(psi: float) -> g.Quat:
    return (math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2))


@pytest.mark.parametrize(
    ("psi_deg", "nose_scene"),
    [(0.0, (0.0, 1.0, 0.0)), (90.0, (1.0, 0.0, 0.0)), (180.0, (0.0, -1.0, 0.0))],
)
def test_body_axes_in_the_scene(psi_deg: float, nose_scene: tuple[float, ...]) -> None:
    """Heading psi (NED yaw) points the nose north at 0, east at 90 deg; FRD down is scene down."""
    q = g.body_to_scene(_yaw(math.radians(psi_deg)))
    assert g.q_rotate(q, (1.0, 0.0, 0.0)) == pytest.approx(nose_scene, abs=1e-12)
    assert g.q_rotate(q, (0.0, 0.0, 1.0)) == pytest.approx((0.0, 0.0, -1.0), abs=1e-12)


def test_roll_right_lowers_the_right_side() -> None:
    phi = math.radians(20.0)
    q = g.body_to_scene((math.cos(phi / 2), math.sin(phi / 2), 0.0, 0.0))
    right = g.q_rotate(q, (0.0, 1.0, 0.0))
    assert right[2] == pytest.approx(-math.sin(phi), abs=1e-12)


def test_bad_quaternion_draws_level() -> None:
    assert g.body_to_scene((0.0, 0.0, 0.0, 0.0)) == pytest.approx(g.Q_NED_TO_SCENE)
    assert g.body_to_scene((math.nan, 0.0, 0.0, 0.0)) == pytest.approx(g.Q_NED_TO_SCENE)


def test_wheels_stand_on_the_ground_when_landed() -> None:
    for w in g.WHEELS:
        assert w.centre_frd_m[2] + w.radius_m == pytest.approx(g.CG_HEIGHT_M)
    driven = [w for w in g.WHEELS if w.driven]
    assert sorted(w.centre_frd_m[1] for w in driven) == pytest.approx([-0.15, 0.15])


def test_blades_turn_with_speed_and_park_when_stopped() -> None:
    assert g.blade_phase_step(0.0, 1, 0.04) == 0.0
    assert g.blade_phase_step(math.nan, 1, 0.04) == 0.0
    fast = g.blade_phase_step(140.0, 1, 0.04)
    slow = g.blade_phase_step(70.0, 1, 0.04)
    assert fast == pytest.approx(2.0 * slow)
    assert g.blade_phase_step(70.0, -1, 0.04) == pytest.approx(-slow)
    # below the aliasing limit at 20 frames/s: less than half a turn of a two-blade prop per frame
    assert abs(g.blade_phase_step(g.ROTOR_SPEED_MAX_RAD_S, 1, 0.05)) < math.pi / 2


def test_rotor_disk_shows_speed() -> None:
    assert g.rotor_opacity(0.0) < g.rotor_opacity(50.0) < g.rotor_opacity(140.0)
    assert g.rotor_colour(0.0) != g.rotor_colour(140.0)


def test_payload_cube_from_mass() -> None:
    assert g.payload_cube_m(0.0) == 0.0
    assert g.payload_cube_m(math.nan) == 0.0
    assert g.payload_cube_m(0.25) == pytest.approx((0.25 / 1500.0) ** (1 / 3))


def test_the_target_is_not_drawn_where_the_vehicle_holds() -> None:
    from hgar_view.scene import TARGET_AT_M, _at

    here = (1.0, 2.0, -3.0)
    assert _at(here, (1.0, 2.0, -3.0))
    assert _at(here, (1.0 + 0.9 * TARGET_AT_M, 2.0, -3.0))
    assert not _at(here, (1.0, 2.0, -3.0 - 1.1 * TARGET_AT_M))
    assert _at(here, (1.0, 2.1, float("nan")))  # a ground point: horizontal distance only
    assert not _at(here, (4.0, -3.0, -4.0))
