"""Parameters of the MAVLink layer: the default rate of every telemetry stream, and the switch of
MAV_CMD_INJECT_FAILURE (``SYS_FAILURE_EN``, PX4's name; ``hgar_fc.mavlink.failure_injection``).

Role: docs/mavlink.md 6 ("rates are parameters and SET_MESSAGE_INTERVAL can change them"). Each
stream of ``hgar_fc.mavlink.streams`` takes its default rate from one ``SR_*`` parameter here;
MAV_CMD_SET_MESSAGE_INTERVAL overrides it per link and interval 0 returns to it. The composition
root registers ``LINK_PARAMS`` in the vehicle's one ``ParamRegistry`` together with the firmware's
and the plant's parameters. Units: Hz; 0 switches a stream off. No equation of
docs/model.md applies.
"""

from __future__ import annotations

from hgar_fc.params import ParamDef, ParamType

STREAM_RATE_MAX_HZ = 100.0
"""Upper bound of every stream-rate parameter: 10x the fastest default, below the 1 kHz tick."""


def _rate(name: str, default_hz: float, what: str) -> ParamDef:
    return ParamDef(
        name=name,
        ptype=ParamType.REAL32,
        default=default_hz,
        min_value=0.0,
        max_value=STREAM_RATE_MAX_HZ,
        units="Hz",
        description=f"Default rate of {what} on every link (0: off)",
    )


SR_HEARTBEAT = _rate("SR_HEARTBEAT", 1.0, "HEARTBEAT")
SR_SYS_STATUS = _rate("SR_SYS_STATUS", 1.0, "SYS_STATUS")
SR_EXT_SYS_STATE = _rate("SR_EXT_SYS_STATE", 1.0, "EXTENDED_SYS_STATE (also sent on change)")
SR_ATTITUDE = _rate("SR_ATTITUDE", 20.0, "ATTITUDE")
SR_ATT_QUAT = _rate("SR_ATT_QUAT", 20.0, "ATTITUDE_QUATERNION")
SR_LOCAL_POS = _rate("SR_LOCAL_POS", 10.0, "LOCAL_POSITION_NED")
SR_GLOBAL_POS = _rate("SR_GLOBAL_POS", 10.0, "GLOBAL_POSITION_INT")
SR_GPS_RAW = _rate("SR_GPS_RAW", 5.0, "GPS_RAW_INT")
SR_VFR_HUD = _rate("SR_VFR_HUD", 4.0, "VFR_HUD")
SR_BATTERY = _rate("SR_BATTERY", 1.0, "BATTERY_STATUS")
SR_HOME_POS = _rate("SR_HOME_POS", 0.5, "HOME_POSITION")
SR_ESC_STATUS = _rate("SR_ESC_STATUS", 5.0, "ESC_STATUS")
SR_HGAR_STATUS = _rate("SR_HGAR_STATUS", 10.0, "HGAR_STATUS")
SR_SYSTEM_TIME = _rate("SR_SYSTEM_TIME", 1.0, "SYSTEM_TIME")
SR_CURRENT_MODE = _rate("SR_CURRENT_MODE", 0.5, "CURRENT_MODE")
SR_NAMED_VALUE = _rate(
    "SR_NAMED_VALUE", 2.0, "NAMED_VALUE_FLOAT ARM1..ARM4, PAYLOAD, PLD_EST and PLD_SIG"
)
SR_MISSION_CUR = _rate("SR_MISSION_CUR", 1.0, "MISSION_CURRENT (also sent on change)")
SR_SIM_STATE = _rate("SR_SIM_STATE", 10.0, "SIM_STATE (the simulator's ground truth)")
SR_EST_STATUS = _rate("SR_EST_STATUS", 2.0, "ESTIMATOR_STATUS")
SR_POS_TGT_LOCAL = _rate("SR_POS_TGT_LOCAL", 2.0, "POSITION_TARGET_LOCAL_NED")
SR_POS_TGT_GLOB = _rate("SR_POS_TGT_GLOB", 1.0, "POSITION_TARGET_GLOBAL_INT")

SYS_FAILURE_EN = ParamDef(
    name="SYS_FAILURE_EN",
    ptype=ParamType.INT32,
    default=0,
    min_value=0,
    max_value=1,
    units="",
    description="Enable MAV_CMD_INJECT_FAILURE (PX4's failure injection); 0 refuses it",
    choices=((0, "disabled"), (1, "enabled")),
)

LINK_PARAMS: tuple[ParamDef, ...] = (
    SR_HEARTBEAT,
    SR_SYS_STATUS,
    SR_EXT_SYS_STATE,
    SR_ATTITUDE,
    SR_ATT_QUAT,
    SR_LOCAL_POS,
    SR_GLOBAL_POS,
    SR_GPS_RAW,
    SR_VFR_HUD,
    SR_BATTERY,
    SR_HOME_POS,
    SR_ESC_STATUS,
    SR_HGAR_STATUS,
    SR_SYSTEM_TIME,
    SR_CURRENT_MODE,
    SR_NAMED_VALUE,
    SR_MISSION_CUR,
    SYS_FAILURE_EN,
    SR_SIM_STATE,
    SR_EST_STATUS,
    SR_POS_TGT_LOCAL,
    SR_POS_TGT_GLOB,
)
"""Every parameter of the MAVLink layer, in registry order."""
