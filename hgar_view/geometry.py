"""The HGAR as the viewer draws it: parts and kinematics from the airframe data, NED -> scene.

Role: docs/viewer.md 2. Everything that has a number in ``hgar_fc.airframe`` comes from
there: the arm length L and pivot radius r_p = L - L1, the pivot-to-rotor length L1, the rotor
layout and spin directions (docs/model.md 2.1: 1 left, 2 front, 3 right, 4 rear), the fold lock
angle, the wheel radius, the track width and the caster positions (docs/model.md 7.1), the payload
range. What the airframe does not describe (body height, tube and motor sizes, the manipulator's
links) is drawn with the visual constants below, which are not physics.

Frames. The vehicle reports NED positions of its CG and body-to-NED quaternions of the FRD body
(docs/model.md 1.1). The scene is ENU, z up: scene = P ned with P = [[0,1,0],[1,0,0],[0,0,-1]],
a proper rotation (180 deg about (1,1,0)/sqrt 2), so a body part at r_frd is drawn at
P (p_ned + R r_frd) and the body node's orientation is q_P (x) q_body. docs/model.md 1.1 puts the
landed CG at h = 0; the scene lifts every vehicle by ``CG_HEIGHT_M`` so that its wheels stand on
the grid at z = 0.

Arm i pivots at r_p (u_i, 0) in FRD about the horizontal axis perpendicular to it; beta = 0 is
flat (flight) and beta = 85 deg folded upright (docs/model.md 6.1). Its frame is
q_z(psi_i) (x) q_y(beta_i), psi_i = atan2(u_y, u_x): local x runs along the arm to the rotor, and
a positive beta lifts the tip towards -z (up). The rotor hub sits at L1 on local x: at
r_p + L1 cos(beta) from the centre and L1 sin(beta) above the pivot. Plain floats throughout
(this runs at the render rate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hgar_fc.airframe import (
    ARM,
    GROUND,
    HGAR,
    PAYLOAD_MAX_KG,
    ROTOR_POSITION_UNIT_FRD,
    ROTOR_SPIN,
)

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
"""(w, x, y, z), Hamilton convention, as viser and ATTITUDE_QUATERNION use it."""

IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)

ARM_LENGTH_M = HGAR.arm_length_m
"""L: centre to rotor axis with the arms flat (Table I)."""
PIVOT_RADIUS_M = ARM.pivot_radius_m
"""r_p = L - L1 (docs/model.md 6.1)."""
ARM_TUBE_M = ARM.l1_m
"""L1: pivot to rotor axis."""
FOLDED_RAD = ARM.beta_lock_rad
PROP_RADIUS_M = 0.1524
"""12-inch propeller (docs/model.md 3.4: disk area 0.0730 m^2 = pi 0.1524^2)."""
WHEEL_RADIUS_M = GROUND.wheel_radius_m
TRACK_WIDTH_M = GROUND.track_width_m
CASTER_X_M = GROUND.caster_x_m
ROTOR_SPEED_MAX_RAD_S = HGAR.rotor.omega_max_rad_s

# Visual constants: sizes the airframe data do not give (not used by any physics).
BODY_HEIGHT_M = 0.08
TUBE_SECTION_M = 0.02
"""20 x 20 mm square tube (docs/model.md 6.2)."""
MOTOR_RADIUS_M = 0.022
MOTOR_HEIGHT_M = 0.035
PROP_LIFT_M = 0.03
"""Propeller plane above the tube (along the arm's -z)."""
WHEEL_WIDTH_M = 0.03
CASTER_RADIUS_M = 0.025
WHEEL_AXLE_DOWN_M = 0.06
"""Wheel axle below the CG (FRD +z); the contact point is then one wheel radius lower."""
CG_HEIGHT_M = WHEEL_AXLE_DOWN_M + WHEEL_RADIUS_M
"""Height of the landed CG above the ground plane of the scene."""
PAYLOAD_DENSITY_KG_M3 = 1500.0
"""The payload is drawn as a cube of this density: 0.25 kg -> 55 mm."""
MANIPULATOR_BASE_FRD_M: Vec3 = (0.07, 0.0, 0.045)
GRIPPER_FRD_M: Vec3 = (0.16, 0.0, 0.075)
"""The 3-DOF manipulator in its home pose (the only pose it has on the wire), front, under the
body (docs/model.md 1.1: x_b points to the manipulator side)."""
JAW_GAP_OPEN_M = 0.07
JAW_GAP_CLOSED_M = 0.03

BLADE_VISUAL_GAIN = 0.08
"""Drawn blade rate per model rad/s: 140 rad/s (omega_max) turns at 1.8 rev/s on screen, slow
enough not to alias at 20 frames/s, so rotor speed differences stay visible."""
BLADE_PARKED_RAD_S = 1.0
"""Below this the rotor is drawn stopped, its blade parked along the arm (docs/model.md 6.4)."""


# --------------------------------------------------------------------------- quaternions


def q_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a (x) b (rotate by b, then by a)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def q_axis(axis: str, angle_rad: float) -> Quat:
    """Rotation by ``angle_rad`` about the body axis ``"x"``, ``"y"`` or ``"z"``."""
    h = 0.5 * angle_rad
    s = math.sin(h)
    c = math.cos(h)
    if axis == "x":
        return (c, s, 0.0, 0.0)
    if axis == "y":
        return (c, 0.0, s, 0.0)
    return (c, 0.0, 0.0, s)


def q_rotate(q: Quat, v: Vec3) -> Vec3:
    """v rotated by the unit quaternion q (R(q) v)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 (q_vec x v); v' = v + w t + q_vec x t
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def q_normalised(q: Quat) -> Quat:
    """q / |q|; the identity for a zero or non-finite quaternion (nothing received yet)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if not (n > 1e-9 and math.isfinite(n)):
        return IDENTITY
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


_S = math.sqrt(0.5)
Q_NED_TO_SCENE: Quat = (0.0, _S, _S, 0.0)
"""q_P: 180 deg about (1, 1, 0)/sqrt 2, i.e. P = [[0,1,0],[1,0,0],[0,0,-1]] (NED -> ENU)."""


def ned_to_scene(p_ned: Vec3) -> Vec3:
    """Scene point (east, north, up) of a NED point, lifted by ``CG_HEIGHT_M``."""
    n, e, d = p_ned
    return (e, n, CG_HEIGHT_M - d)


def ned_to_scene_ground(p_ned: Vec3) -> Vec3:
    """Scene point of a NED point on the ground plane's scale (no CG lift): home, waypoints."""
    n, e, d = p_ned
    return (e, n, -d)


def body_to_scene(q_body_ned: Quat) -> Quat:
    """Scene orientation of the FRD body node: q_P (x) q_body, normalised."""
    return q_mul(Q_NED_TO_SCENE, q_normalised(q_body_ned))


# --------------------------------------------------------------------------- arms and rotors


def arm_heading_rad(i: int) -> float:
    """psi_i: direction of arm i (0-based) in the FRD x-y plane (docs/model.md 2.1)."""
    ux, uy = ROTOR_POSITION_UNIT_FRD[i]
    return math.atan2(uy, ux)


def arm_pivot_frd_m(i: int) -> Vec3:
    """Pivot of arm i (0-based), FRD from the geometric centre [m]."""
    ux, uy = ROTOR_POSITION_UNIT_FRD[i]
    return (PIVOT_RADIUS_M * ux, PIVOT_RADIUS_M * uy, 0.0)


def arm_orientation(i: int, beta_rad: float) -> Quat:
    """Orientation of arm i's frame in FRD: q_z(psi_i) (x) q_y(beta)."""
    return q_mul(q_axis("z", arm_heading_rad(i)), q_axis("y", beta_rad))


BLADE_HUB_ARM_M: Vec3 = (ARM_TUBE_M, 0.0, -PROP_LIFT_M)
"""The rotor hub (blade centre) in its arm's frame: at the tube's end, PROP_LIFT_M above it."""


def blade_pose_frd(i: int, beta_rad: float, phase_rad: float) -> tuple[Vec3, Quat]:
    """Centre and orientation of rotor i's blade in FRD: the arm frame (at the pivot, rotated by
    ``arm_orientation``) carrying the hub ``BLADE_HUB_ARM_M``, then the spin q_z(phase)."""
    q_arm = arm_orientation(i, beta_rad)
    px, py, pz = arm_pivot_frd_m(i)
    hx, hy, hz = q_rotate(q_arm, BLADE_HUB_ARM_M)
    return (px + hx, py + hy, pz + hz), q_mul(q_arm, q_axis("z", phase_rad))


def rotor_hub_frd_m(i: int, beta_rad: float) -> Vec3:
    """Rotor hub of arm i at fold angle beta, FRD from the geometric centre [m].

    r_hub = pivot + L1 (cos(beta) u_i, -sin(beta)): beta = 0 gives L u_i, the flat layout.
    """
    px, py, pz = arm_pivot_frd_m(i)
    hx, hy, hz = q_rotate(arm_orientation(i, beta_rad), (ARM_TUBE_M, 0.0, 0.0))
    return (px + hx, py + hy, pz + hz)


def blade_phase_step(omega_rad_s: float, spin: int, dt_s: float) -> float:
    """Drawn blade angle increment over dt for a rotor at omega (0 when parked)."""
    if not omega_rad_s > BLADE_PARKED_RAD_S:
        return 0.0
    return -spin * BLADE_VISUAL_GAIN * omega_rad_s * dt_s


def rotor_colour(omega_rad_s: float) -> tuple[int, int, int]:
    """Disk colour by speed: grey stopped, through amber, to red at omega_max."""
    f = omega_rad_s / ROTOR_SPEED_MAX_RAD_S if math.isfinite(omega_rad_s) else 0.0
    f = min(max(f, 0.0), 1.0)
    if f <= 0.0:
        return (150, 150, 150)
    return (int(230 + 25 * f), int(200 - 170 * f), int(40 - 20 * f))


def rotor_opacity(omega_rad_s: float) -> float:
    """Disk opacity by speed: a faint blur at idle, denser as it speeds up."""
    f = omega_rad_s / ROTOR_SPEED_MAX_RAD_S if math.isfinite(omega_rad_s) else 0.0
    f = min(max(f, 0.0), 1.0)
    return 0.08 if f <= 0.0 else 0.2 + 0.5 * f


# --------------------------------------------------------------------------- the rest of the body


@dataclass(frozen=True)
class Wheel:
    """One wheel: centre in FRD [m], radius [m], driven (standard wheel) or caster."""

    name: str
    centre_frd_m: Vec3
    radius_m: float
    driven: bool


WHEELS: tuple[Wheel, ...] = (
    Wheel("left", (0.0, -0.5 * TRACK_WIDTH_M, WHEEL_AXLE_DOWN_M), WHEEL_RADIUS_M, True),
    Wheel("right", (0.0, 0.5 * TRACK_WIDTH_M, WHEEL_AXLE_DOWN_M), WHEEL_RADIUS_M, True),
    Wheel("front_caster", (CASTER_X_M, 0.0, CG_HEIGHT_M - CASTER_RADIUS_M), CASTER_RADIUS_M, False),
    Wheel("rear_caster", (-CASTER_X_M, 0.0, CG_HEIGHT_M - CASTER_RADIUS_M), CASTER_RADIUS_M, False),
)
"""docs/model.md 7.1: driven wheels on an axle along y_b through the GC at y = -+b/2, casters at
x = +-0.15 m; every contact point lies CG_HEIGHT_M below the CG."""

Q_WHEEL_AXLE: Quat = q_axis("x", 0.5 * math.pi)
"""Cylinders are drawn along their local z; a wheel's axle is along y_b."""


def payload_cube_m(payload_kg: float) -> float:
    """Edge of the drawn payload cube [m] (0 for no payload or nonsense)."""
    if not (payload_kg > 1e-3 and math.isfinite(payload_kg)):
        return 0.0
    return (min(payload_kg, 2.0 * PAYLOAD_MAX_KG) / PAYLOAD_DENSITY_KG_M3) ** (1.0 / 3.0)


def jaw_gap_m(closed: bool) -> float:
    return JAW_GAP_CLOSED_M if closed else JAW_GAP_OPEN_M


ROTOR_SPINS: tuple[int, int, int, int] = ROTOR_SPIN
