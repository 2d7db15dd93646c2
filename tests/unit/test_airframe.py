"""Airframe data against the tables of docs/model.md 3.1-3.5 and physical invariants."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hgar_fc import airframe as af

# docs/model.md 3.2 table, paper frame: m_l [g], X, Y, Z [mm], Ixx, Iyy, Izz, Pxy, Pxz, Pyz [kg m^2]
TABLE_3_2 = [
    (0, 31.430, 0.550, -0.950, 0.09281, 0.18380, 0.11150, -3.435e-3, -7.463e-4, 1.164e-4),
    (50, 33.094, 0.199, -0.950, 0.09285, 0.18454, 0.11228, -3.599e-3, -7.636e-4, 1.201e-4),
    (100, 34.620, -0.143, -0.998, 0.09289, 0.18518, 0.11296, -3.750e-3, -8.074e-4, 1.298e-4),
    (150, 36.063, -0.477, -1.108, 0.09294, 0.18578, 0.11359, -3.892e-3, -8.786e-4, 1.461e-4),
    (200, 37.474, -0.803, -1.212, 0.09299, 0.18636, 0.11420, -4.032e-3, -9.450e-4, 1.620e-4),
    (250, 38.907, -1.120, -1.162, 0.09304, 0.18697, 0.11485, -4.173e-3, -9.422e-4, 1.621e-4),
]


@pytest.mark.parametrize("row", TABLE_3_2, ids=lambda r: f"{r[0]}g")
def test_mass_properties_match_table_3_2_in_frd(row) -> None:
    grams, x, y, z, ixx, iyy, izz, pxy, pxz, pyz = row
    mp = af.mass_properties(grams / 1000.0)
    assert mp.mass_kg == pytest.approx(3.653 + grams / 1000.0)
    # FRD = (X, -Y, -Z) of the paper frame
    assert np.allclose(np.array(mp.cg_frd_m) * 1e3, (x, -y, -z), atol=6e-4)
    inertia = np.array(mp.inertia_frd_kg_m2)
    expect = np.array([[ixx, pxy, pxz], [pxy, iyy, -pyz], [pxz, -pyz, izz]])
    assert np.allclose(inertia, expect, rtol=6e-4, atol=6e-8)


@given(st.floats(0.0, 0.25))
def test_inertia_is_symmetric_positive_definite_and_physical(payload_kg: float) -> None:
    inertia = np.array(af.mass_properties(payload_kg).inertia_frd_kg_m2)
    assert np.array_equal(inertia, inertia.T)
    eig = np.linalg.eigvalsh(inertia)
    assert eig.min() > 0.0
    a, b, c = sorted(eig)
    assert a + b >= c  # triangle inequality of principal moments


def test_table_i_eigenvalues() -> None:
    eig = np.linalg.eigvalsh(np.array(af.mass_properties(0.0).inertia_frd_kg_m2))
    assert np.allclose(eig, (0.09265, 0.11153, 0.18393), atol=1e-5)


@pytest.mark.parametrize("bad", [-0.001, 0.2501, math.nan, math.inf, -math.inf])
def test_payload_outside_fitted_range_raises_with_range(bad: float) -> None:
    with pytest.raises(ValueError, match=r"0\.\.0\.25 kg"):
        af.mass_properties(bad)


@pytest.mark.parametrize(
    ("payload_kg", "expected"),
    [(0.0, (91.15, 97.74, 90.91, 83.79)), (0.25, (93.84, 102.61, 94.35, 84.74))],
)
def test_hover_rotor_speeds_match_table_3_5(payload_kg, expected) -> None:
    assert np.allclose(af.hover_rotor_speeds(payload_kg), expected, atol=0.006)


@given(st.floats(0.0, 0.25))
def test_hover_speeds_give_weight_and_zero_torque(payload_kg: float) -> None:
    mp = af.mass_properties(payload_kg)
    a = np.array(af.allocation_matrix(mp, af.TABLE_I_ROTOR))
    w = np.array(af.hover_rotor_speeds(payload_kg))
    wrench = a @ (w**2)
    assert wrench[0] == pytest.approx(mp.mass_kg * af.GRAVITY_M_S2, rel=1e-12)
    assert np.allclose(wrench[1:], 0.0, atol=1e-12)
    # Closed form of docs/model.md 3.5: T2,4 = (mg/4)(1 +- 2 X_cg / L)
    mg4 = mp.mass_kg * af.GRAVITY_M_S2 / 4
    x_c = mp.cg_frd_m[0]
    t = af.TABLE_I_ROTOR.k_t_n_s2 * w**2
    assert t[1] == pytest.approx(mg4 * (1 + 2 * x_c / af.TABLE_I.arm_length_m), rel=1e-9)
    assert t[3] == pytest.approx(mg4 * (1 - 2 * x_c / af.TABLE_I.arm_length_m), rel=1e-9)


def test_allocation_equals_paper_matrix_mapped_to_frd() -> None:
    """A_FRD = diag(1, 1, -1, -1) * paper eq. (21)-(23) (docs/model.md 2.2)."""
    mp = af.mass_properties(0.1)
    kt, kd, length = 1.08e-3, 2.09e-7, af.TABLE_I.arm_length_m
    xcg, ycg = mp.cg_frd_m[0], -mp.cg_frd_m[1]  # paper-frame X_cg, Y_cg
    paper = np.array(
        [
            [kt, kt, kt, kt],
            [kt * (length - ycg), -kt * ycg, -kt * (length + ycg), -kt * ycg],
            [kt * xcg, -kt * (length - xcg), kt * xcg, kt * (length + xcg)],
            [kd, -kd, kd, -kd],
        ]
    )
    frd = np.diag([1, 1, -1, -1]) @ paper
    assert np.allclose(np.array(af.allocation_matrix(mp, af.TABLE_I_ROTOR)), frd, atol=1e-15)


def test_yaw_direction_is_neutral_in_thrust_roll_pitch() -> None:
    a = np.array(af.allocation_matrix(af.mass_properties(0.25), af.TABLE_I_ROTOR))
    y = np.linalg.solve(a, [0, 0, 0, 1.0])
    assert np.allclose(y / np.abs(y).max(), [-1, 1, -1, 1], atol=1e-12)


def test_rotor_limits_and_arm_mechanism() -> None:
    rotor = af.TABLE_I_ROTOR
    assert rotor.omega_max_rad_s == pytest.approx(141.3, abs=0.01)
    assert rotor.thrust_max_n == pytest.approx(21.56)
    assert rotor.omega_idle_rad_s == pytest.approx(14.13, abs=0.01)
    assert af.PHYSICAL_ROTOR.rotor.omega_max_rad_s == pytest.approx(887.8, abs=0.1)
    assert af.ARM.inertia_kg_m2 == pytest.approx(0.0163, abs=1e-4)
    assert af.ARM.gravity_moment_n_m == pytest.approx(0.600, abs=1e-3)
    assert af.ARM.hold_thrust_n(0.0) == pytest.approx(2.0, abs=0.01)
    assert af.ARM.hold_thrust_n(af.ARM.beta_lock_rad) == pytest.approx(0.17, abs=0.005)
    assert math.degrees(af.ARM.beta_lock_rad) == pytest.approx(85.0)


def test_presets_keep_paper_gains_selectable() -> None:
    assert af.preset("PAPER").gains.yaw.kd == 0.003
    assert af.preset("default").gains.yaw.kd == 1.0
    assert af.PAPER.gains.arm == af.PdGains(10.0, 25.0)
    assert af.DEFAULT.gains.arm == af.PdGains(100.0, 20.0)
    with pytest.raises(ValueError, match="paper"):
        af.preset("nope")


def test_battery_voltage_curve_is_monotone() -> None:
    volts = [af.BATTERY.open_circuit_voltage_v(s / 100) for s in range(101)]
    assert all(b >= a for a, b in itertools.pairwise(volts))
    assert volts[-1] == pytest.approx(25.2) and volts[0] == pytest.approx(6 * 3.27)
