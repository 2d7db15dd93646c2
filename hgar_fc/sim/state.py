"""The simulated plant's true state (``PlantState``).

Role: the frozen boundary type of ``Plant.step``. Inside the step everything is plain floats and
tuples; this dataclass is built once per step. Frames and units (docs/model.md 1): position and
velocity of the CG in NED [m, m/s], attitude as the unit quaternion (w, x, y, z) that maps FRD
body components to NED, body rates in FRD [rad/s]. ``euler_rad`` gives the ZYX angles of
docs/model.md 1.2, yaw wrapped to (-pi, pi] (``hgar_fc.frames``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hgar_fc.frames import quat_to_euler
from hgar_fc.interfaces import Quad, QuadBool, Quat, Vec3


@dataclass(frozen=True, slots=True)
class PlantState:
    """Ground truth of the simulated HGAR at time ``t_s``; rotor and arm tuples are 1..4."""

    t_s: float
    """Simulation time [s]."""
    pos_ned_m: Vec3
    """CG position in NED from the take-off point [m]; z = 0 while landed."""
    vel_ned_m_s: Vec3
    """CG velocity in NED [m/s]."""
    quat_wxyz: Quat
    """Attitude, unit quaternion mapping FRD to NED."""
    omega_frd_rad_s: Vec3
    """Body rates (p, q, r) in FRD [rad/s]."""
    rotor_omega_rad_s: Quad
    """Actual rotor speeds [rad/s] (after the lag, the clamp and any injected motor failure)."""
    arm_angle_rad: Quad
    """Fold angle beta [rad]: 0 = flight, beta_lock = folded (docs/model.md 6.1)."""
    arm_rate_rad_s: Quad
    """Fold rate [rad/s]."""
    arm_locked: QuadBool
    """Lock pin engaged and the arm seated at a stop, so the arm is held."""
    landed: bool
    """On the wheels: the flight dynamics are replaced by ground contact (docs/model.md 4.4,
    7.2)."""
    hard_landing: bool
    """Latched: a touchdown happened faster than the airframe's hard-landing speed."""
    touchdown_speed_m_s: float
    """Vertical speed at the latest touchdown [m/s] (0 before the first)."""
    ground_speed_m_s: float
    """Forward speed v of the axle midpoint P while landed [m/s] (docs/model.md 7.2)."""
    ground_yaw_rate_rad_s: float
    """Yaw rate r while landed [rad/s], > 0 turns right."""
    wheel_angle_rad: tuple[float, float]
    """Driven-wheel angles (left, right) [rad]."""
    wheel_omega_rad_s: tuple[float, float]
    """Driven-wheel speeds (left, right) [rad/s], positive rolls forward."""
    battery_soc: float
    """Pack state of charge, 0..1."""
    consumed_ah: float
    """Charge drawn since the start [Ah]."""
    voltage_v: float
    """Pack terminal voltage [V]."""
    current_a: float
    """Pack current [A]."""
    payload_kg: float
    """Mass actually carried by the gripper [kg] (0 while open)."""
    gripper_closed: bool
    """Gripper state as last commanded."""
    specific_force_frd_m_s2: Vec3
    """Non-gravitational acceleration a - g in FRD [m/s^2], what an ideal accelerometer reads."""

    _euler_rad: Vec3 | None = field(default=None, init=False, repr=False, compare=False)
    """``euler_rad`` once computed, at its first read (on the compiled path the typed sensor
    kernel computes it in C, the same operations, when it samples the state). Not an
    ``__init__`` argument, so ``dataclasses.replace`` never carries it over to a changed
    attitude."""

    @property
    def euler_rad(self) -> Vec3:
        """(roll, pitch, yaw) [rad], ZYX order, yaw in (-pi, pi] (``frames.quat_to_euler``)."""
        euler = self._euler_rad
        if euler is None:
            euler = quat_to_euler(self.quat_wxyz)
            object.__setattr__(self, "_euler_rad", euler)  # frozen: a cache, not a change
        return euler
