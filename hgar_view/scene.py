"""The 3D scene: one drawn HGAR per vehicle, its trail, target, mission and home, on a grid.

Role: docs/viewer.md 2. ``VehicleView`` builds the viser scene nodes of one vehicle once, from
``hgar_view.geometry`` (the airframe data), and ``update`` moves them from a ``VehicleTrack``:

* ``/vehicles/<sysid>``: the FRD body frame, at ``ned_to_scene(p)`` with ``body_to_scene(q)``;
  under it the body box, the four arm frames (``arm_orientation(i, beta_i)`` at the pivots) each
  with its tube, motor and propeller disk (colour and opacity by rotor speed), the four blades as
  one batched mesh (``blade_pose_frd``: on the arms, turning at ``BLADE_VISUAL_GAIN`` x omega,
  parked along the arm when stopped; one message a frame for the four while they spin), the two
  driven wheels and the two casters, the manipulator with its gripper jaws (open/closed) and the
  payload cube (edge from the mass), and a label.
* ``/paths/<sysid>/...``: trail (line through the CG history), target (setpoint or current mission
  item, with a drop line; not drawn while the vehicle is within ``TARGET_AT_M`` of it, holding
  there), mission items (points and their path), home (a ring and "H").

Only what can be seen to change is sent (``hgar_view.outbox``): a pose when the CG moved more
than ``POSITION_EPS_M`` or a body, arm or blade turned more than ``ANGLE_EPS_RAD`` since it was
last sent, every other property when its value changed; the writes are planned into the frame's
``Outbox``. A vehicle whose reported state is the same as at the last frame, with its rotors
stopped (nothing turns), is not recomputed at all -- most vehicles of a fleet stand still most of
the time. Trail, mission and home are looked at every ``PATH_PERIOD_S``. Colours are plain RGB
tuples.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hgar_view import geometry as g
from hgar_view.outbox import Cached, Outbox
from hgar_view.telemetry import VehicleTrack

PATH_PERIOD_S = 0.5
BODY_COLOUR = (70, 78, 92)
ARM_COLOUR = (40, 40, 44)
MOTOR_COLOUR = (25, 25, 25)
BLADE_COLOUR = (20, 20, 20)
WHEEL_COLOUR = (30, 30, 30)
MANIPULATOR_COLOUR = (200, 140, 30)
PAYLOAD_COLOUR = (40, 120, 220)
TRAIL_COLOURS = ((230, 120, 0), (0, 150, 110), (150, 60, 200), (200, 40, 90), (60, 120, 220))
TARGET_COLOUR = (220, 30, 30)
MISSION_COLOUR = (40, 90, 230)
HOME_COLOUR = (20, 160, 60)
GRID_SIZE_M = 40.0
POSITION_EPS_M = 0.001
"""A vehicle's pose is resent when its CG moved more than this (in any scene axis) since the pose
last sent: under a pixel at the default camera distance (1.2 m, 50 deg over 800 px: 1.4 mm)."""
ANGLE_EPS_RAD = 0.002
"""A body, arm or blade orientation is resent when it turned more than this since it was last
sent: a rotor hub 0.33 m from the centre moves 0.7 mm."""
TARGET_AT_M = 0.3
"""Closer to its target than this (about the vehicle's half span), the target is not drawn."""


def _at(pos_ned_m: tuple[float, float, float], target_ned_m: tuple[float, float, float]) -> bool:
    """The vehicle is at its target: within TARGET_AT_M (horizontally only when the target sets
    no height, a ground point)."""
    dn = target_ned_m[0] - pos_ned_m[0]
    de = target_ned_m[1] - pos_ned_m[1]
    dd = target_ned_m[2] - pos_ned_m[2]
    d2 = dn * dn + de * de + (dd * dd if math.isfinite(dd) else 0.0)
    return d2 < TARGET_AT_M * TARGET_AT_M


def _round(v: tuple[float, ...], digits: int = 4) -> tuple[float, ...]:
    return tuple(round(x, digits) if math.isfinite(x) else 0.0 for x in v)


def _finite(v: tuple[float, ...]) -> tuple[float, ...]:
    """Non-finite components as 0 (viser refuses them; the track keeps NaN for "not known")."""
    return (
        v if all(math.isfinite(x) for x in v) else tuple(x if math.isfinite(x) else 0.0 for x in v)
    )


def _box_mesh(dx: float, dy: float, dz: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (8, 3) and triangles (12, 3) of a box of these edges centred on the origin."""
    signs = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    vertices = np.array([(0.5 * dx * x, 0.5 * dy * y, 0.5 * dz * z) for x, y, z in signs])
    # vertex k = 4 (x > 0) + 2 (y > 0) + (z > 0); two triangles per face, wound outwards
    quads = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))
    faces = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], np.uint32)
    return vertices.astype(np.float32), faces


def add_world(scene: Any) -> None:
    """Ground grid (1 m cells, 5 m sections) in the scene's x-y plane (east-north), z up."""
    scene.set_up_direction("+z")
    # No HDR environment map: viser keeps the canvas nearly transparent until the map is decoded,
    # which a software renderer (a headless browser, a machine without GPU) may never finish.
    # The default lights plus a hemisphere light shade the parts plainly.
    scene.configure_environment_map(None)
    scene.add_light_hemisphere("/light", sky_color=(255, 255, 255), ground_color=(90, 90, 90))
    scene.add_grid(
        "/ground",
        width=GRID_SIZE_M,
        height=GRID_SIZE_M,
        plane="xy",
        cell_size=1.0,
        section_size=5.0,
        cell_color=(190, 190, 190),
        section_color=(120, 120, 120),
    )
    scene.add_label("ground_north", "N", position=(0.0, 2.0, 0.0))
    scene.add_label("ground_east", "E", position=(2.0, 0.0, 0.0))


class VehicleView:
    """The scene nodes of one vehicle (see the module docstring)."""

    def __init__(self, scene: Any, sysid: int, outbox: Outbox) -> None:
        self.sysid = sysid
        self.updates = 0
        root = f"/vehicles/{sysid}"
        paths = f"/paths/{sysid}"
        add = scene
        self.body = Cached(add.add_frame(root, show_axes=False), outbox)
        add.add_box(
            f"{root}/body",
            dimensions=(2.0 * g.PIVOT_RADIUS_M, 2.0 * g.PIVOT_RADIUS_M, g.BODY_HEIGHT_M),
            color=BODY_COLOUR,
        )
        add.add_frame(f"{root}/axes", axes_length=0.12, axes_radius=0.004, origin_radius=0.0)
        self.arms: list[Cached] = []
        self.disks: list[Cached] = []
        self.blade_phase = [0.0, 0.0, 0.0, 0.0]
        for i in range(4):
            arm = f"{root}/arm{i + 1}"
            self.arms.append(
                Cached(
                    add.add_frame(
                        arm,
                        show_axes=False,
                        position=g.arm_pivot_frd_m(i),
                        wxyz=g.arm_orientation(i, 0.0),
                    ),
                    outbox,
                )
            )
            t = g.TUBE_SECTION_M
            add.add_box(
                f"{arm}/tube",
                dimensions=(g.ARM_TUBE_M, t, t),
                position=(0.5 * g.ARM_TUBE_M, 0.0, 0.0),
                color=ARM_COLOUR,
            )
            add.add_cylinder(
                f"{arm}/motor",
                radius=g.MOTOR_RADIUS_M,
                height=g.MOTOR_HEIGHT_M,
                position=(g.ARM_TUBE_M, 0.0, -0.5 * g.MOTOR_HEIGHT_M),
                color=MOTOR_COLOUR,
            )
            hub = (g.ARM_TUBE_M, 0.0, -g.PROP_LIFT_M)
            self.disks.append(
                Cached(
                    add.add_cylinder(
                        f"{arm}/disk",
                        radius=g.PROP_RADIUS_M,
                        height=0.003,
                        position=hub,
                        color=g.rotor_colour(0.0),
                        opacity=g.rotor_opacity(0.0),
                        cast_shadow=False,
                        receive_shadow=False,
                    ),
                    outbox,
                )
            )
        vertices, faces = _box_mesh(2.0 * g.PROP_RADIUS_M, 0.025, 0.004)
        poses = [g.blade_pose_frd(i, 0.0, 0.0) for i in range(4)]
        self.blades = Cached(
            add.add_batched_meshes_simple(
                f"{root}/blades",
                vertices,
                faces,
                batched_wxyzs=np.array([q for _, q in poses], np.float32),
                batched_positions=np.array([p for p, _ in poses], np.float32),
                batched_colors=BLADE_COLOUR,
                lod="off",
                side="double",
                cast_shadow=False,
                receive_shadow=False,
            ),
            outbox,
        )
        self._blades_sent: tuple[list[float], list[float]] = ([0.0] * 4, [0.0] * 4)
        """(arm angles, blade phases) [rad] of the blade poses last sent."""
        for wheel in g.WHEELS:
            if wheel.driven:
                add.add_cylinder(
                    f"{root}/wheel_{wheel.name}",
                    radius=wheel.radius_m,
                    height=g.WHEEL_WIDTH_M,
                    position=wheel.centre_frd_m,
                    wxyz=g.Q_WHEEL_AXLE,
                    color=WHEEL_COLOUR,
                )
            else:
                add.add_icosphere(
                    f"{root}/wheel_{wheel.name}",
                    radius=wheel.radius_m,
                    position=wheel.centre_frd_m,
                    color=WHEEL_COLOUR,
                )
        self._add_manipulator(add, root, outbox)
        self.label = Cached(
            add.add_label(
                f"{root}/label",
                f"sysid {sysid}",
                position=(0.0, 0.0, -0.25),
                anchor="bottom-center",
            ),
            outbox,
        )
        colour = TRAIL_COLOURS[(sysid - 1) % len(TRAIL_COLOURS)]
        self._trail_colour = colour
        self.trail = Cached(
            add.add_line_segments(
                f"{paths}/trail", points=np.zeros((1, 2, 3), np.float32), colors=colour
            ),
            outbox,
        )
        self.target = Cached(
            add.add_icosphere(f"{paths}/target", radius=0.06, color=TARGET_COLOUR, visible=False),
            outbox,
        )
        self.target_drop = Cached(
            add.add_line_segments(
                f"{paths}/target_drop",
                points=np.zeros((1, 2, 3), np.float32),
                colors=TARGET_COLOUR,
                visible=False,
            ),
            outbox,
        )
        self.mission_points = Cached(
            add.add_point_cloud(
                f"{paths}/mission_points",
                points=np.zeros((1, 3), np.float32),
                colors=MISSION_COLOUR,
                point_size=0.12,
                point_shape="circle",
                visible=False,
            ),
            outbox,
        )
        self.mission_path = Cached(
            add.add_line_segments(
                f"{paths}/mission_path",
                points=np.zeros((1, 2, 3), np.float32),
                colors=MISSION_COLOUR,
                visible=False,
            ),
            outbox,
        )
        self.home = Cached(add.add_frame(f"{paths}/home", show_axes=False, visible=False), outbox)
        add.add_cylinder(
            f"{paths}/home/pad", radius=0.3, height=0.004, color=HOME_COLOUR, opacity=0.5
        )
        add.add_label(f"{paths}/home/h", "H", position=(0.0, 0.0, 0.02), anchor="center-center")
        self._paths_due_s = -math.inf
        self._trail_len = -1
        self._trail_last: tuple[float, float, float] | None = None
        self._mission_key: tuple[Any, ...] = ()
        self._target_last: tuple[float, ...] | None = None
        self._state_key: tuple[Any, ...] | None = None

    def _add_manipulator(self, add: Any, root: str, outbox: Outbox) -> None:
        bx, _, bz = g.MANIPULATOR_BASE_FRD_M
        gx, _, gz = g.GRIPPER_FRD_M
        length = math.hypot(gx - bx, gz - bz)
        pitch = math.atan2(gz - bz, gx - bx)  # the link slopes forward and down (+z)
        add.add_box(
            f"{root}/manipulator",
            dimensions=(length, 0.018, 0.018),
            position=(0.5 * (bx + gx), 0.0, 0.5 * (bz + gz)),
            wxyz=g.q_axis("y", -pitch),
            color=MANIPULATOR_COLOUR,
        )
        self.jaws = []
        for side, name in ((-1.0, "left"), (1.0, "right")):
            self.jaws.append(
                (
                    side,
                    Cached(
                        add.add_box(
                            f"{root}/gripper_{name}",
                            dimensions=(0.05, 0.008, 0.03),
                            position=(gx + 0.02, side * 0.5 * g.JAW_GAP_OPEN_M, gz),
                            color=MANIPULATOR_COLOUR,
                        ),
                        outbox,
                    ),
                )
            )
        self.payload = Cached(
            add.add_box(
                f"{root}/payload",
                dimensions=(1.0, 1.0, 1.0),
                position=(gx + 0.02, 0.0, gz),
                color=PAYLOAD_COLOUR,
                visible=False,
            ),
            outbox,
        )

    # ------------------------------------------------------------------ per frame

    def update(self, track: VehicleTrack, now_s: float, dt_s: float, alive: bool) -> None:
        """Move the nodes to the track's state; paths at most every ``PATH_PERIOD_S``."""
        self.updates += 1
        visible = track.has_position
        self.body.set("visible", visible)
        if not visible:
            return
        key = (
            track.pos_ned_m,
            track.q_body_ned,
            track.arm_angle_rad,
            track.rotor_rad_s,
            track.gripper_closed,
            track.payload_kg,
            alive,
        )
        still = key == self._state_key and not any(track.rotor_rad_s)
        self._state_key = key
        if not still:
            self._update_body(track, dt_s, alive)
        if now_s >= self._paths_due_s:
            self._paths_due_s = now_s + PATH_PERIOD_S
            self._update_paths(track)

    def _update_body(self, track: VehicleTrack, dt_s: float, alive: bool) -> None:
        """Pose, arms, rotors, gripper, payload and label from the track."""
        self.body.set_near("position", _finite(g.ned_to_scene(track.pos_ned_m)), POSITION_EPS_M)
        self.body.set_rotation("wxyz", g.body_to_scene(track.q_body_ned), ANGLE_EPS_RAD)
        betas = []
        for i in range(4):
            beta = track.arm_angle_rad[i]
            beta = beta if math.isfinite(beta) else 0.0
            betas.append(beta)
            self.arms[i].set_rotation("wxyz", g.arm_orientation(i, beta), ANGLE_EPS_RAD)
            omega = track.rotor_rad_s[i]
            step = g.blade_phase_step(omega, g.ROTOR_SPINS[i], dt_s)
            self.blade_phase[i] = (self.blade_phase[i] + step) % (2.0 * math.pi) if step else 0.0
            level = round(omega / 10.0) * 10.0 if math.isfinite(omega) else 0.0
            self.disks[i].set("color", g.rotor_colour(level))
            self.disks[i].set("opacity", round(g.rotor_opacity(level), 3))
        self._update_blades(betas)
        gap = g.jaw_gap_m(track.gripper_closed)
        gx, _, gz = g.GRIPPER_FRD_M
        for side, jaw in self.jaws:
            jaw.set("position", (gx + 0.02, round(side * 0.5 * gap, 4), gz))
        edge = round(g.payload_cube_m(track.payload_kg), 3)
        self.payload.set("visible", edge > 0.0)
        if edge > 0.0:
            self.payload.set("scale", (edge, edge, edge))
        text = f"sysid {track.sysid}" + ("" if alive else " (lost)")
        self.label.set("text", text)

    def _update_blades(self, betas: list[float]) -> None:
        """The four blades are one batched mesh (one message for all four): resent when an arm or
        a blade turned more than ANGLE_EPS_RAD since the poses last sent, the positions only when
        an arm did."""
        sent_betas, sent_phases = self._blades_sent
        arms_moved = any(abs(b - s) > ANGLE_EPS_RAD for b, s in zip(betas, sent_betas, strict=True))
        spun = any(
            abs(math.remainder(p - s, 2.0 * math.pi)) > ANGLE_EPS_RAD
            for p, s in zip(self.blade_phase, sent_phases, strict=True)
        )
        if not (arms_moved or spun):
            return
        poses = [g.blade_pose_frd(i, betas[i], self.blade_phase[i]) for i in range(4)]
        self.blades.put("batched_wxyzs", np.array([q for _, q in poses], np.float32))
        if arms_moved:
            self.blades.put("batched_positions", np.array([p for p, _ in poses], np.float32))
        self._blades_sent = (list(betas) if arms_moved else sent_betas, list(self.blade_phase))

    def _update_paths(self, track: VehicleTrack) -> None:
        trail = track.trail_ned_m
        last = trail[-1] if trail else None
        if len(trail) >= 2 and (len(trail) != self._trail_len or last != self._trail_last):
            self._trail_len = len(trail)
            self._trail_last = last
            pts = np.array([g.ned_to_scene(p) for p in trail], dtype=np.float32)
            seg = np.stack([pts[:-1], pts[1:]], axis=1)
            self.trail.put("points", seg)
        target = track.target_ned_m()
        if target is not None and _at(track.pos_ned_m, target):
            target = None  # holding where it is: the ball would only hide the vehicle
        self.target.set("visible", target is not None)
        self.target_drop.set("visible", target is not None)
        if target is not None:
            p = _round(g.ned_to_scene(target), 3)
            self.target.set("position", p)
            if p != self._target_last:
                self._target_last = p
                drop = np.array([[p, (p[0], p[1], 0.0)]], dtype=np.float32)
                self.target_drop.put("points", drop)
        items = track.mission_ned_m()
        key = (tuple(items), track.mission_seq)
        if key != self._mission_key:
            self._mission_key = key
            shown = len(items) > 0
            self.mission_points.set("visible", shown)
            self.mission_path.set("visible", len(items) > 1)
            if shown:
                pts = np.array([g.ned_to_scene(p) for _, p in items], dtype=np.float32)
                self.mission_points.put("points", pts)
                colours = np.array(
                    [TARGET_COLOUR if s == track.mission_seq else MISSION_COLOUR for s, _ in items],
                    dtype=np.uint8,
                )
                self.mission_points.put("colors", colours)
                if len(items) > 1:
                    self.mission_path.put("points", np.stack([pts[:-1], pts[1:]], axis=1))
        home = track.home
        self.home.set("visible", home is not None)
        if home is not None:
            self.home.set("position", _round(g.ned_to_scene_ground(home.ned_m), 3))

    def remove(self) -> None:
        for h in (
            self.body,
            self.trail,
            self.target,
            self.target_drop,
            self.mission_points,
            self.mission_path,
            self.home,
        ):
            h.handle.remove()
