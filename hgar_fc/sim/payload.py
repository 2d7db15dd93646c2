"""The carried payload and the jump of the CG state when it changes (docs/model.md 3.2).

Role: the true payload is the SIM_PAYLOAD_KG object while the gripper is closed and 0 while it is
open (the object was set down). The state's position is that of the CG, which sits at r_cg(m_l)
from the geometric centre; when m_l changes, the body does not move but its CG does, so the CG
position state moves by R * delta_r_cg (R body to NED). While landed the CG stays at z = 0 by
definition (docs/model.md 1.1), so only the horizontal part of the shift applies there.
"""

from __future__ import annotations

from hgar_fc.interfaces import Quat, Vec3


def carried_payload_kg(object_kg: float, gripper_closed: bool) -> float:
    """Mass the vehicle carries [kg]: the object while the gripper holds it, else nothing."""
    return object_kg if gripper_closed else 0.0


def shifted_cg_position(
    pos_ned_m: Vec3,
    quat_wxyz: Quat,
    cg_old_frd_m: Vec3,
    cg_new_frd_m: Vec3,
    landed: bool,
) -> Vec3:
    """CG position after the CG offset changes from ``cg_old`` to ``cg_new``: p + R (new - old)."""
    dx = cg_new_frd_m[0] - cg_old_frd_m[0]
    dy = cg_new_frd_m[1] - cg_old_frd_m[1]
    dz = cg_new_frd_m[2] - cg_old_frd_m[2]
    w, x, y, z = quat_wxyz
    ex = (
        (1.0 - 2.0 * (y * y + z * z)) * dx + 2.0 * (x * y - w * z) * dy + 2.0 * (x * z + w * y) * dz
    )
    ey = (
        2.0 * (x * y + w * z) * dx + (1.0 - 2.0 * (x * x + z * z)) * dy + 2.0 * (y * z - w * x) * dz
    )
    ez = (
        2.0 * (x * z - w * y) * dx + 2.0 * (y * z + w * x) * dy + (1.0 - 2.0 * (x * x + y * y)) * dz
    )
    px, py, pz = pos_ned_m
    return (px + ex, py + ey, 0.0 if landed else pz + ez)
