"""The HGAR airframe as data: paper Tables I-III, rotor geometry, drag, arms, wheels, battery.

Role: the single description of the robot that both the simulated plant (``hgar_fc.sim``) and the
firmware (``hgar_fc.firmware``) build from. It imports nothing internal.

Every value is the one of ``docs/model.md`` (sections 2, 3, 4.3, 6.2, 7.1), with the corrections of
its
section 9 applied:

* Table I inertia: the garbled I_yx, I_zx entries are the column-shifted I_xz, I_yz; the tensor is
  symmetric with off-diagonals equal to the negated CAD products of inertia P (section 9, 1-2).
* Table II fits take grams and give millimetres and g*mm^2; they are anchored on Table I and the
  I_xx constant's lost exponent sign is restored (9.2e7) (item 3). Outside 0..0.25 kg they are not
  evaluated at all: ``mass_properties`` raises ``ValueError``.
* K_t, K_d units are N*s^2/rad^2, N*m*s^2/rad^2; omega_max = sqrt(T_max / K_t) (item 4).
* The paper's Z-up frame is mapped to FRD exactly once, in ``_paper_to_frd`` (docs/model.md 1.4):
  C = diag(1, -1, -1), so r_cg = (X, -Y, -Z) and I_FRD = C I_paper C.

Inside this module the Table II polynomials work in grams, millimetres and g*mm^2, because that is
what the fits were made in; everything that leaves it is SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

GRAVITY_M_S2 = 9.8
"""Gravitational acceleration of Table I [m/s^2]. NED: gravity is +g along z."""

PAYLOAD_MIN_KG = 0.0
PAYLOAD_MAX_KG = 0.25
"""The range over which the Table II fits were made. They are not extrapolated
(docs/model.md 10)."""

NUM_ROTORS = 4


# --------------------------------------------------------------------------- Table I (paper frame)


@dataclass(frozen=True)
class TableI:
    """Table I of the paper, in the paper's Z-up body frame, SI units (docs/model.md 3.1).

    ``p_xy``, ``p_xz``, ``p_yz`` are the CAD products of inertia +integral(ab dm); the tensor
    off-diagonals are their negatives (docs/model.md 3.1, section 9 item 2).
    """

    robot_mass_kg: float = 3.653
    x_cg_m: float = 0.03143
    y_cg_m: float = 0.00055
    z_cg_m: float = -0.00095
    i_xx_kg_m2: float = 9.281e-2
    i_yy_kg_m2: float = 1.838e-1
    i_zz_kg_m2: float = 1.115e-1
    p_xy_kg_m2: float = -3.435e-3
    p_xz_kg_m2: float = -7.463e-4
    p_yz_kg_m2: float = 1.164e-4
    arm_length_m: float = 0.4116


TABLE_I = TableI()

# Table II polynomial fits, highest power first; payload in grams, CG in mm, inertia in g*mm^2
# (docs/model.md 3.2). Only the change from the constant term is used: q = q_TableI + (p(m) -
# p[-1]).
_TABLE_II: dict[str, tuple[float, ...]] = {
    "x_cg": (7.05e-8, -3.8e-5, 0.035, 31.43),
    "y_cg": (-6.9e-11, 1.7e-6, -0.0071, 0.55),
    "z_cg": (5.4e-10, -1.8e-7, 7.9e-6, -9.1e-6, -0.9502),
    "i_xx": (-0.0024, 1.445, 689.0, 9.2e7),
    "p_xy": (-0.00682, 3.715, -3453.0, -3.4e6),
    "p_xz": (0.000218, -0.0664, 0.838, -249.2, -7.4e5),
    "i_yy": (0.0554, -27.19, 1.6e4, 1.8e8),
    "p_yz": (-5.3e-5, 0.0169, -0.419, 59.59, 1.1e5),
    "i_zz": (0.062, -29.87, 1.7e4, 1.1e8),
}
_MM_TO_M = 1e-3
_G_MM2_TO_KG_M2 = 1e-9


def _fit_delta(name: str, payload_g: float) -> float:
    """Change of a Table II quantity from 0 g to ``payload_g`` grams, in the fit's own units."""
    coeffs = _TABLE_II[name]
    value = 0.0
    for c in coeffs:  # Horner's rule: polyval
        value = value * payload_g + c
    return value - coeffs[-1]


# --------------------------------------------------------------------------- mass properties


@dataclass(frozen=True)
class MassProperties:
    """Mass, CG and inertia of the HGAR for one payload, in FRD at the shifted CG
    (docs/model.md 3.2).

    ``cg_frd_m`` is the offset of the CG from the geometric centre (GC), FRD axes [m].
    ``inertia_frd_kg_m2`` is the symmetric 3x3 tensor about the CG, FRD axes [kg*m^2].
    """

    payload_kg: float
    mass_kg: float
    cg_frd_m: tuple[float, float, float]
    inertia_frd_kg_m2: tuple[
        tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]
    ]


def _check_payload(payload_kg: float) -> float:
    value = float(payload_kg)
    if not (PAYLOAD_MIN_KG <= value <= PAYLOAD_MAX_KG):  # also catches NaN
        raise ValueError(
            f"payload {payload_kg!r} kg is outside the fitted range "
            f"{PAYLOAD_MIN_KG:g}..{PAYLOAD_MAX_KG:g} kg"
        )
    return value


def _paper_to_frd(
    x: float,
    y: float,
    z: float,
    i_xx: float,
    i_yy: float,
    i_zz: float,
    p_xy: float,
    p_xz: float,
    p_yz: float,
) -> tuple[tuple[float, float, float], tuple[tuple[float, float, float], ...]]:
    """Map paper-frame CG and CAD inertia to FRD (docs/model.md 1.4 and 3.1).

    r_FRD = (X, -Y, -Z); I_FRD = C I_paper C with I_paper off-diagonals = -P, which gives
    [[Ixx, Pxy, Pxz], [Pxy, Iyy, -Pyz], [Pxz, -Pyz, Izz]].
    """
    cg = (x, -y, -z)
    inertia = (
        (i_xx, p_xy, p_xz),
        (p_xy, i_yy, -p_yz),
        (p_xz, -p_yz, i_zz),
    )
    return cg, inertia


@lru_cache(maxsize=256)
def _mass_properties_cached(payload_kg: float) -> MassProperties:
    t = TABLE_I
    grams = payload_kg * 1000.0
    x = t.x_cg_m + _MM_TO_M * _fit_delta("x_cg", grams)
    y = t.y_cg_m + _MM_TO_M * _fit_delta("y_cg", grams)
    z = t.z_cg_m + _MM_TO_M * _fit_delta("z_cg", grams)

    def inertia(name: str, table_value: float) -> float:
        return table_value + _G_MM2_TO_KG_M2 * _fit_delta(name, grams)

    cg, tensor = _paper_to_frd(
        x,
        y,
        z,
        inertia("i_xx", t.i_xx_kg_m2),
        inertia("i_yy", t.i_yy_kg_m2),
        inertia("i_zz", t.i_zz_kg_m2),
        inertia("p_xy", t.p_xy_kg_m2),
        inertia("p_xz", t.p_xz_kg_m2),
        inertia("p_yz", t.p_yz_kg_m2),
    )
    return MassProperties(
        payload_kg=payload_kg,
        mass_kg=t.robot_mass_kg + payload_kg,
        cg_frd_m=cg,
        inertia_frd_kg_m2=tensor,  # type: ignore[arg-type]
    )


def mass_properties(payload_kg: float) -> MassProperties:
    """Mass, CG offset (FRD, from the GC) and inertia about the CG for a payload in kg.

    Implements docs/model.md 3.2: Table I anchor plus the Table II fitted change, mapped to FRD.
    Raises ``ValueError`` naming the valid range outside 0..0.25 kg or for NaN.
    """
    return _mass_properties_cached(_check_payload(payload_kg))


# --------------------------------------------------------------------------- rotors


@dataclass(frozen=True)
class RotorConstants:
    """Rotor aerodynamic constants and speed limits (docs/model.md 3.1, 3.4).

    Thrust T = k_t * omega^2 [N]; reaction torque magnitude Q = k_d * omega^2 [N*m].
    """

    k_t_n_s2: float
    k_d_n_m_s2: float
    rotor_inertia_kg_m2: float
    omega_max_rad_s: float
    omega_idle_rad_s: float

    @property
    def thrust_max_n(self) -> float:
        return self.k_t_n_s2 * self.omega_max_rad_s**2


THRUST_MAX_N = 21.56
"""2200 g per motor, the rated maximum thrust (docs/model.md 3.1)."""

TABLE_I_ROTOR = RotorConstants(
    k_t_n_s2=1.08e-3,
    k_d_n_m_s2=2.09e-7,
    rotor_inertia_kg_m2=4.5e-5,
    omega_max_rad_s=math.sqrt(THRUST_MAX_N / 1.08e-3),  # 141.3 rad/s
    omega_idle_rad_s=0.1 * math.sqrt(THRUST_MAX_N / 1.08e-3),  # 14.1 rad/s
)

PHYSICAL_ROTOR_CONSTANTS = RotorConstants(
    k_t_n_s2=2.736e-5,
    k_d_n_m_s2=5.29e-7,
    rotor_inertia_kg_m2=4.5e-5,
    omega_max_rad_s=math.sqrt(THRUST_MAX_N / 2.736e-5),  # 887.8 rad/s
    omega_idle_rad_s=0.1 * math.sqrt(THRUST_MAX_N / 2.736e-5),
)

# Rotor positions from the GC (FRD, metres, scaled by L) and spin about +z_b (docs/model.md 2.1):
# 1 left, 2 front, 3 right, 4 rear; s = +1 is CW seen from above.
ROTOR_POSITION_UNIT_FRD: tuple[tuple[float, float], ...] = (
    (0.0, -1.0),
    (1.0, 0.0),
    (0.0, 1.0),
    (-1.0, 0.0),
)
ROTOR_SPIN: tuple[int, int, int, int] = (1, -1, 1, -1)
ROTOR_DISK_AREA_M2 = 0.0730
"""12-inch propeller disk area (docs/model.md 3.4)."""


def rotor_positions_frd_m(mp: MassProperties) -> tuple[tuple[float, float], ...]:
    """Rotor hub positions relative to the CG, FRD (x, y) [m] (docs/model.md 2.1, table)."""
    length = TABLE_I.arm_length_m
    xc, yc, _ = mp.cg_frd_m
    return tuple((ux * length - xc, uy * length - yc) for ux, uy in ROTOR_POSITION_UNIT_FRD)


def allocation_matrix(
    mp: MassProperties, rotor: RotorConstants
) -> tuple[tuple[float, float, float, float], ...]:
    """The 4x4 map A from rotor omega^2 to (T, tau_x, tau_y, tau_z) about the CG
    (docs/model.md 2.2).

    Thrust acts along -z_b, so tau_x = -sum(y_rel T_i), tau_y = +sum(x_rel T_i) and
    tau_z = -sum(s_i K_d omega_i^2).
    """
    kt, kd = rotor.k_t_n_s2, rotor.k_d_n_m_s2
    pos = rotor_positions_frd_m(mp)
    return (
        (kt, kt, kt, kt),
        tuple(-kt * y for _, y in pos),  # type: ignore[misc]
        tuple(kt * x for x, _ in pos),  # type: ignore[misc]
        tuple(-s * kd for s in ROTOR_SPIN),  # type: ignore[misc]
    )


def hover_rotor_speeds(
    payload_kg: float, rotor: RotorConstants = TABLE_I_ROTOR
) -> tuple[float, float, float, float]:
    """Rotor speeds [rad/s] that hold the HGAR level in hover: T = m g, zero torque about the CG.

    Solves A omega^2 = (m g, 0, 0, 0) (docs/model.md 2.2, 3.5); at 0 g this gives
    (91.15, 97.74, 90.91, 83.79) rad/s with the Table I constants.
    """
    mp = mass_properties(payload_kg)
    a = np.array(allocation_matrix(mp, rotor))
    omega_sq = np.linalg.solve(a, np.array([mp.mass_kg * GRAVITY_M_S2, 0.0, 0.0, 0.0]))
    return tuple(float(math.sqrt(w)) for w in omega_sq)  # type: ignore[return-value]


# --------------------------------------------------------------------------- drag, gains, presets


@dataclass(frozen=True)
class Drag:
    """Linear drag at the CG (docs/model.md 4.3). Forces -K_f v (earth), torques -K_fa omega
    (body)."""

    k_f_n_s_m: tuple[float, float, float] = (0.5, 0.5, 1.5)
    k_fa_n_m_s_rad: tuple[float, float, float] = (0.10, 0.10, 0.005)


DRAG = Drag()
NO_DRAG = Drag(k_f_n_s_m=(0.0, 0.0, 0.0), k_fa_n_m_s_rad=(0.0, 0.0, 0.0))


@dataclass(frozen=True)
class PdGains:
    """A proportional-derivative pair: U = Kp e + Kd de/dt."""

    kp: float
    kd: float


@dataclass(frozen=True)
class Gains:
    """Controller gains of Table III plus the loops the paper lacks (docs/model.md 3.3)."""

    roll: PdGains
    pitch: PdGains
    yaw: PdGains
    altitude: PdGains
    arm: PdGains
    xy: PdGains


@dataclass(frozen=True)
class Preset:
    """A selectable set of gains and rotor constants (docs/model.md 3.3, 3.4)."""

    name: str
    gains: Gains
    rotor: RotorConstants


_PAPER_GAINS = Gains(
    roll=PdGains(11.0, 5.0),
    pitch=PdGains(10.0, 7.0),
    yaw=PdGains(0.5, 0.003),
    altitude=PdGains(10.0, 5.0),
    arm=PdGains(10.0, 25.0),
    xy=PdGains(1.0, 1.6),
)
_DEFAULT_GAINS = Gains(
    roll=PdGains(11.0, 5.0),
    pitch=PdGains(10.0, 7.0),
    yaw=PdGains(0.5, 1.0),
    altitude=PdGains(10.0, 5.0),
    arm=PdGains(100.0, 20.0),
    xy=PdGains(1.0, 1.6),
)

PAPER = Preset("paper", _PAPER_GAINS, TABLE_I_ROTOR)
DEFAULT = Preset("default", _DEFAULT_GAINS, TABLE_I_ROTOR)
PHYSICAL_ROTOR = Preset("physical_rotor", _DEFAULT_GAINS, PHYSICAL_ROTOR_CONSTANTS)
PRESETS: dict[str, Preset] = {p.name: p for p in (PAPER, DEFAULT, PHYSICAL_ROTOR)}


def preset(name: str) -> Preset:
    """Look up a preset by name ("paper", "default", "physical_rotor"), case-insensitive."""
    try:
        return PRESETS[name.lower()]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}") from None


TILT_LIMIT_RAD = math.radians(30.0)
"""Controller tilt limit (docs/model.md 3.1, 5.3)."""


# --------------------------------------------------------------------------- arm mechanism


@dataclass(frozen=True)
class ArmMechanism:
    """One folding arm (all four identical), docs/model.md 6.1-6.4.

    J_arm beta'' = T L1 - M_g cos(beta); beta = 0 flight, beta = beta_lock folded.
    The weights W_i act at L_i from the pivot; M_g = sum(W_i L_i).
    """

    l1_m: float = 0.30
    pivot_radius_m: float = TABLE_I.arm_length_m - 0.30
    masses_kg: tuple[float, float, float, float] = (0.15, 0.09, 0.03, 0.03)
    lever_arms_m: tuple[float, float, float, float] = (0.30, 0.15, 0.03, 0.06)
    beta_lock_rad: float = math.radians(85.0)
    reference_duration_s: float = 2.0
    seat_tolerance_rad: float = math.radians(0.5)
    seat_rate_rad_s: float = math.radians(2.0)
    stage_timeout_s: float = 5.0
    blade_park_s: float = 0.5

    @property
    def inertia_kg_m2(self) -> float:
        """J_arm = m1 L1^2 + m2 L1^2/3 + m3 L3^2 + m4 L4^2 (the tube as a rod about its end)."""
        m1, m2, m3, m4 = self.masses_kg
        _, _, l3, l4 = self.lever_arms_m
        return m1 * self.l1_m**2 + m2 * self.l1_m**2 / 3.0 + m3 * l3**2 + m4 * l4**2

    @property
    def gravity_moment_n_m(self) -> float:
        """M_g = sum(W_i L_i) with W_i = m_i g [N*m]."""
        return sum(
            m * GRAVITY_M_S2 * l for m, l in zip(self.masses_kg, self.lever_arms_m, strict=True)
        )

    def hold_thrust_n(self, beta_rad: float) -> float:
        """Thrust that balances gravity at beta: T = M_g cos(beta) / L1 (eq. 47 at rest)."""
        return self.gravity_moment_n_m * math.cos(beta_rad) / self.l1_m


ARM = ArmMechanism()


# --------------------------------------------------------------------------- ground mode


@dataclass(frozen=True)
class GroundParams:
    """Differential-drive ground platform (docs/model.md 7.1)."""

    wheel_radius_m: float = 0.05
    track_width_m: float = 0.30
    caster_x_m: float = 0.15
    wheel_torque_max_n_m: float = 0.6
    wheel_speed_max_rad_s: float = 20.0
    speed_max_m_s: float = 0.8
    yaw_rate_max_rad_s: float = 1.5
    accel_max_m_s2: float = 1.0
    damping_v_n_s_m: float = 1.0
    damping_r_n_m_s: float = 0.2
    k_v_1_s: float = 4.0
    k_r_1_s: float = 6.0
    waypoint_gain_1_s: float = 0.8
    bearing_gain_1_s: float = 2.0
    waypoint_radius_m: float = 0.05


GROUND = GroundParams()


# --------------------------------------------------------------------------- battery


@dataclass(frozen=True)
class BatteryPack:
    """Proposed flight pack: 6S 5.0 Ah LiPo (not in the paper).

    Open-circuit cell voltage is a piecewise-linear curve of state of charge; the terminal voltage
    drops by I * R_internal. Electrical power from momentum theory (docs/model.md 3.4):
    P_rotor = T^1.5 / (FM sqrt(2 rho A)), divided by the ESC/motor efficiency.
    """

    cells: int = 6
    capacity_ah: float = 5.0
    internal_resistance_ohm: float = 0.018
    soc_points: tuple[float, ...] = (0.0, 0.05, 0.10, 0.20, 0.40, 0.60, 0.80, 0.95, 1.0)
    cell_ocv_points_v: tuple[float, ...] = (3.27, 3.50, 3.61, 3.70, 3.78, 3.86, 3.99, 4.12, 4.20)
    figure_of_merit: float = 0.65
    air_density_kg_m3: float = 1.225
    drive_efficiency: float = 0.80
    avionics_power_w: float = 8.0
    wheel_drive_efficiency: float = 0.70
    # The low and critical thresholds are the firmware's (BAT_LOW_THR, BAT_CRIT_THR): the pack
    # itself knows only its physics.

    def open_circuit_voltage_v(self, soc: float) -> float:
        """Pack open-circuit voltage [V] at a state of charge in [0, 1] (linear interpolation)."""
        s = min(max(soc, 0.0), 1.0)
        pts, vs = self.soc_points, self.cell_ocv_points_v
        for i in range(1, len(pts)):
            if s <= pts[i]:
                f = (s - pts[i - 1]) / (pts[i] - pts[i - 1])
                return self.cells * (vs[i - 1] + f * (vs[i] - vs[i - 1]))
        return self.cells * vs[-1]


BATTERY = BatteryPack()


# --------------------------------------------------------------------------- the whole airframe


@dataclass(frozen=True)
class Airframe:
    """Everything that describes one HGAR: the plant and the firmware both read this."""

    table_i: TableI = TABLE_I
    rotor: RotorConstants = TABLE_I_ROTOR
    drag: Drag = DRAG
    arm: ArmMechanism = ARM
    ground: GroundParams = GROUND
    battery: BatteryPack = BATTERY
    gravity_m_s2: float = GRAVITY_M_S2
    rotor_spin: tuple[int, int, int, int] = ROTOR_SPIN
    tilt_limit_rad: float = TILT_LIMIT_RAD
    hard_landing_speed_m_s: float = 1.0

    @property
    def arm_length_m(self) -> float:
        return self.table_i.arm_length_m


HGAR = Airframe()
