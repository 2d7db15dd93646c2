"""Estimator parameters (``EKF_*``, as PX4's ``EKF2_*``) and the position-loss failsafe action.

Role: declares the estimator's tunables once (units, range, one line each) and turns a parameter
registry into the ``EstimatorConfig`` the filter reads (docs/estimator.md 4.4).
"""

from __future__ import annotations

from hgar_fc.airframe import GroundParams
from hgar_fc.firmware.estimator.navigator import EstimatorConfig
from hgar_fc.params import ParamDef, ParamRegistry, ParamType

_R = ParamType.REAL32
_I = ParamType.INT32

POSITION_LOSS_CHOICES = ((0, "altitude hold"), (1, "land"))

ESTIMATOR_PARAM_DEFS: tuple[ParamDef, ...] = (
    ParamDef(
        "EKF_EN", _I, 0, 0, 1, "",
        "1: fly on the estimator (raw sensors); 0: on the ground truth (the paper's full-state "
        "feedback)",
        choices=((0, "ground truth"), (1, "estimator")),
    ),
    ParamDef("EKF_GPS_DELAY", _R, 110.0, 0.0, 300.0, "ms", "GPS measurement delay"),
    ParamDef("EKF_GPS_P_NOISE", _R, 0.5, 0.01, 10.0, "m", "GPS position noise for fusion"),
    ParamDef("EKF_GPS_V_NOISE", _R, 0.1, 0.01, 5.0, "m/s", "GPS velocity noise for fusion"),
    ParamDef("EKF_BARO_NOISE", _R, 0.2, 0.01, 15.0, "m", "barometric height noise for fusion"),
    ParamDef(
        "EKF_ACC_NOISE", _R, 0.1, 0.001, 5.0, "m/s/sqrt(s)",
        "velocity random walk of the inertial prediction",
    ),
    ParamDef("EKF_ODO_NOISE", _R, 0.05, 0.001, 2.0, "m/s", "wheel odometry speed noise"),
    ParamDef(
        "COM_POSCTL_NAVL", _I, 1, 0, 1, "",
        "action when the position estimate is lost in flight",
        choices=POSITION_LOSS_CHOICES,
    ),
)  # fmt: skip


def estimator_config(
    params: ParamRegistry,
    ground: GroundParams,
    mass_kg: float,
    drag_k_f_n_s_m: tuple[float, float],
) -> EstimatorConfig:
    """The ``EstimatorConfig`` of the current ``EKF_*`` values, the believed mass and the
    modelled drag (zero when the firmware does not compensate drag, HGAR_DRAG_COMP = 0)."""
    return EstimatorConfig(
        gps_delay_us=round(params["EKF_GPS_DELAY"] * 1000.0),
        gps_pos_noise_m=params["EKF_GPS_P_NOISE"],
        gps_vel_noise_m_s=params["EKF_GPS_V_NOISE"],
        baro_noise_m=params["EKF_BARO_NOISE"],
        accel_noise_m_s2_rt_hz=params["EKF_ACC_NOISE"],
        odometry_noise_m_s=params["EKF_ODO_NOISE"],
        wheel_radius_m=ground.wheel_radius_m,
        track_m=ground.track_width_m,
        mass_kg=mass_kg,
        drag_k_f_n_s_m=drag_k_f_n_s_m,
    )
