"""What the estimator reports about itself: MAVLink-style flags, test ratios, accuracies, biases.

Role: the value ``Estimator.status`` holds after every fusion epoch, read by the arming checks
("estimator not ready"), the health flags and failsafe (position lost), and the telemetry
(ESTIMATOR_STATUS, SYS_STATUS health bits; docs/estimator.md 6).
"""

from __future__ import annotations

from enum import IntFlag
from typing import NamedTuple

from hgar_fc.interfaces import Vec3


class EstimatorFlag(IntFlag):
    """ESTIMATOR_STATUS_FLAGS of the MAVLink common set (same bit values)."""

    ATTITUDE = 1
    VELOCITY_HORIZ = 2
    VELOCITY_VERT = 4
    POS_HORIZ_REL = 8
    POS_HORIZ_ABS = 16
    POS_VERT_ABS = 32
    POS_VERT_AGL = 64
    CONST_POS_MODE = 128
    PRED_POS_HORIZ_REL = 256
    PRED_POS_HORIZ_ABS = 512
    GPS_GLITCH = 1024
    ACCEL_ERROR = 2048


_ZERO3 = (0.0, 0.0, 0.0)


class EstimatorStatus(NamedTuple):
    """The estimator's own view of its health; the default is "booting, not aligned".

    A NamedTuple (like ``Estimate``): it is rebuilt at every 50 Hz fusion epoch."""

    t_us: int = 0
    aligned: bool = False
    settled: bool = False
    """Aligned long enough for the gyroscope bias to settle."""
    flags: int = 0
    """``EstimatorFlag`` bits."""
    position_valid: bool = False
    """Horizontal position fit to fly on (GPS fused recently, accuracy within bounds)."""
    gps_fusing: bool = False
    vel_ratio: float = 0.0
    """Largest GPS velocity test ratio of the last fix (innovation^2 / (gate^2 S))."""
    pos_horiz_ratio: float = 0.0
    pos_vert_ratio: float = 0.0
    mag_ratio: float = 0.0
    pos_horiz_accuracy_m: float = 1e3
    pos_vert_accuracy_m: float = 1e3
    gyro_bias_frd_rad_s: Vec3 = _ZERO3
    accel_bias_frd_m_s2: Vec3 = _ZERO3
    vel_innov_ned_m_s: Vec3 = _ZERO3
    pos_innov_ne_m: tuple[float, float] = (0.0, 0.0)
    baro_innov_m: float = 0.0
    mag_heading_innov_rad: float = 0.0

    @property
    def ready(self) -> bool:
        """Converged: attitude aligned and settled, horizontal position valid."""
        return self.aligned and self.settled and self.position_valid

    @property
    def attitude_ready(self) -> bool:
        return self.aligned and self.settled
