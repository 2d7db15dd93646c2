"""Firmware parameters: every tunable of the onboard logic, declared once with units and range.

Role: the firmware's part of the parameter table (the plant declares ``SIM_*`` in
``hgar_fc.sim.params``; the MAVLink layer its stream rates). PX4 names are used where stock clients
read or write them (docs/mavlink.md 7: MIS_TAKEOFF_ALT, COM_DL_LOSS_T, NAV_DLL_ACT, RTL_RETURN_ALT,
COM_DISARM_LAND, MPC_* limits, battery thresholds); HGAR-specific values use the ``HGAR_`` prefix.
Gain defaults come from the DEFAULT preset of docs/model.md 3.3; ``apply_preset`` writes a whole
preset.
"""

from __future__ import annotations

from hgar_fc.airframe import DEFAULT, GROUND, Preset
from hgar_fc.firmware.estimator.params import ESTIMATOR_PARAM_DEFS
from hgar_fc.params import ParamDef, ParamRegistry, ParamType

R = ParamType.REAL32
I = ParamType.INT32

FAILSAFE_CHOICES = ((0, "disabled"), (1, "hold"), (2, "return"), (3, "land"))
LOW_BATTERY_CHOICES = (
    (0, "warning"),
    (2, "land at critical"),
    (3, "return at low, land at critical"),
)
PRESET_CHOICES = ((0, "default"), (1, "paper"))
PRESET_NAMES = {0: "default", 1: "paper"}

# (loop, docs/model.md 3.3 gains attribute): parameter names are HGAR_<LOOP>_KP / _KD.
GAIN_LOOPS = (
    ("ROLL", "roll"),
    ("PITCH", "pitch"),
    ("YAW", "yaw"),
    ("ALT", "altitude"),
    ("XY", "xy"),
    ("ARM", "arm"),
)
GAIN_PARAM_NAMES = tuple(f"HGAR_{loop}_{term}" for loop, _ in GAIN_LOOPS for term in ("KP", "KD"))
"""Every HGAR_<LOOP>_KP/KD name: the parameters a preset writes (``apply_preset``)."""


def _gain_defs() -> list[ParamDef]:
    defs = []
    for loop, attr in GAIN_LOOPS:
        pd = getattr(DEFAULT.gains, attr)
        defs.append(
            ParamDef(
                f"HGAR_{loop}_KP",
                R,
                pd.kp,
                0.0,
                1000.0,
                "1/s^2",
                f"{attr} loop proportional gain (docs/model.md 3.3)",
            )
        )
        defs.append(
            ParamDef(
                f"HGAR_{loop}_KD",
                R,
                pd.kd,
                0.0,
                1000.0,
                "1/s",
                f"{attr} loop derivative gain (docs/model.md 3.3)",
            )
        )
    return defs


ROBUST_PARAM_DEFS: tuple[ParamDef, ...] = (
    ParamDef(
        "HGAR_XY_KI", R, 0.0, 0.0, 1.5, "1/s^3",
        "north/east integral gain, 0 off (docs/payload_estimation.md 6; stable below Kp Kd)",
    ),
    ParamDef(
        "HGAR_ALT_KI", R, 0.0, 0.0, 40.0, "1/s^3",
        "altitude integral gain, 0 off (docs/payload_estimation.md 6; stable below Kp Kd)",
    ),
    ParamDef(
        "HGAR_ATT_KI", R, 0.0, 0.0, 40.0, "1/s^3",
        "roll/pitch integral gain, 0 off (docs/payload_estimation.md 6; stable below Kp Kd)",
    ),
)  # fmt: skip

PAYLOAD_EST_PARAM_DEFS: tuple[ParamDef, ...] = (
    ParamDef(
        "PLD_EST_MODE", I, 0, 0, 2, "",
        "in-flight payload estimator (docs/payload_estimation.md)",
        choices=((0, "off"), (1, "estimate only"), (2, "estimate and use")),
    ),
    ParamDef(
        "PLD_EST_TAU", R, 5.0, 1.0, 60.0, "s",
        "payload estimator memory: forgetting factor 1 - 0.1 s / PLD_EST_TAU",
    ),
    ParamDef(
        "PLD_EST_SIG", R, 0.005, 0.001, 0.05, "kg",
        "payload estimate counts as converged below this 1-sigma",
    ),
    ParamDef(
        "PLD_EST_RATE", R, 0.5, 0.005, 1.0, "kg/s",
        "rate at which PLD_EST_MODE 2 moves the believed payload to the estimate",
    ),
)  # fmt: skip

FIRMWARE_PARAM_DEFS: tuple[ParamDef, ...] = (
    ParamDef(
        "HGAR_GAIN_PRESET",
        I,
        0,
        0,
        1,
        "",
        "gain preset; writing it loads all HGAR_*_KP/KD",
        choices=PRESET_CHOICES,
    ),
    *_gain_defs(),
    ParamDef("MIS_TAKEOFF_ALT", R, 2.5, 0.5, 100.0, "m", "takeoff altitude above home"),
    ParamDef("MPC_XY_VEL_MAX", R, 2.0, 0.1, 10.0, "m/s", "maximum horizontal speed (references)"),
    ParamDef("MPC_Z_VEL_MAX_UP", R, 1.0, 0.1, 5.0, "m/s", "maximum climb rate"),
    ParamDef("MPC_Z_VEL_MAX_DN", R, 0.8, 0.1, 5.0, "m/s", "maximum descent rate"),
    ParamDef("MPC_ACC_HOR", R, 1.0, 0.1, 5.0, "m/s^2", "maximum horizontal reference accel"),
    ParamDef("MPC_ACC_VERT", R, 1.0, 0.1, 5.0, "m/s^2", "maximum vertical reference accel"),
    ParamDef("MPC_LAND_SPEED", R, 0.5, 0.1, 2.0, "m/s", "final descent speed when landing"),
    ParamDef(
        "HGAR_YAW_ACC_MAX",
        R,
        0.025,
        0.001,
        1.0,
        "rad/s^2",
        "yaw reference acceleration limit: half the yaw authority (docs/model.md 3.5)",
    ),
    ParamDef("HGAR_TILT_MAX", R, 30.0, 5.0, 45.0, "deg", "tilt limit of the position loop"),
    ParamDef("HGAR_TILT_FILT", R, 15.0, 1.0, 100.0, "rad/s", "tilt reference filter bandwidth"),
    ParamDef("NAV_ACC_RAD", R, 0.5, 0.05, 10.0, "m", "waypoint acceptance radius in flight"),
    ParamDef("RTL_RETURN_ALT", R, 10.0, 1.0, 100.0, "m", "return altitude above home"),
    ParamDef("COM_DISARM_LAND", R, 2.0, -1.0, 20.0, "s", "auto-disarm delay after landing, -1 off"),
    ParamDef("COM_DL_LOSS_T", I, 10, 1, 300, "s", "GCS heartbeat loss time before failsafe"),
    ParamDef("NAV_DLL_ACT", I, 0, 0, 3, "", "action on GCS link loss", choices=FAILSAFE_CHOICES),
    ParamDef("COM_RC_LOSS_T", R, 0.5, 0.1, 35.0, "s", "manual control loss time before failsafe"),
    ParamDef(
        "NAV_RCL_ACT", I, 2, 0, 3, "", "action on manual control loss", choices=FAILSAFE_CHOICES
    ),
    ParamDef("COM_OF_LOSS_T", R, 1.0, 0.1, 60.0, "s", "offboard setpoint loss time, then Hold"),
    ParamDef("BAT_LOW_THR", R, 0.15, 0.05, 0.5, "", "battery low threshold (state of charge)"),
    ParamDef(
        "BAT_CRIT_THR", R, 0.07, 0.01, 0.3, "", "battery critical threshold (state of charge)"
    ),
    ParamDef(
        "COM_LOW_BAT_ACT",
        I,
        3,
        0,
        3,
        "",
        "action on low/critical battery",
        choices=LOW_BATTERY_CHOICES,
    ),
    ParamDef("HGAR_GND_VMAX", R, GROUND.speed_max_m_s, 0.05, 1.0, "m/s", "ground speed limit"),
    ParamDef(
        "HGAR_GND_RMAX", R, GROUND.yaw_rate_max_rad_s, 0.1, 3.0, "rad/s", "ground yaw-rate limit"
    ),
    ParamDef("HGAR_GND_ACC", R, GROUND.accel_max_m_s2, 0.1, 3.0, "m/s^2", "ground accel limit"),
    ParamDef(
        "HGAR_GND_ACC_RAD",
        R,
        GROUND.waypoint_radius_m,
        0.02,
        5.0,
        "m",
        "ground waypoint acceptance radius",
    ),
    ParamDef("HGAR_STILL_V", R, 0.02, 0.001, 0.5, "m/s", "max speed counted as at rest"),
    ParamDef("HGAR_STILL_R", R, 0.02, 0.001, 0.5, "rad/s", "max yaw rate counted as at rest"),
    ParamDef(
        "HGAR_DRAG_COMP",
        I,
        1,
        0,
        1,
        "",
        "cancel the modelled drag K_f, K_fa (docs/model.md 4.3)",
        choices=((0, "off"), (1, "on")),
    ),
    ParamDef("HGAR_TF_TILT_MAX", R, 10.0, 1.0, 30.0, "deg", "max tilt allowed to transform"),
    *ESTIMATOR_PARAM_DEFS,
    *ROBUST_PARAM_DEFS,
    *PAYLOAD_EST_PARAM_DEFS,
)


def apply_preset(registry: ParamRegistry, preset: Preset) -> None:
    """Write every HGAR_<LOOP>_KP/KD of ``preset`` into ``registry``.

    The integral gains HGAR_*_KI are not part of a preset: they default to 0 (off), so the PAPER
    and DEFAULT presets fly without them unless a user turns them on
    (docs/payload_estimation.md 6)."""
    for loop, attr in GAIN_LOOPS:
        pd = getattr(preset.gains, attr)
        registry.set(f"HGAR_{loop}_KP", pd.kp)
        registry.set(f"HGAR_{loop}_KD", pd.kd)
