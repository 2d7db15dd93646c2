"""The firmware's state estimator: a cascaded attitude filter and a per-axis navigation filter.

Role: ``Estimator.update(sensors) -> Estimate`` at the firmware rate, from the fields of a
``SensorFrame`` a real autopilot has (IMU, magnetometer, barometer, GPS, wheel odometry, the
weight-on-wheels switch); never ``sensors.ideal``. Equations and the argument for this design are
in docs/estimator.md 4; in short:

* every update (500 Hz): the attitude quaternion integrates the bias-corrected gyroscope,
  q <- q (x) (1, (w_m - b_g) dt / 2), normalised; the accelerometer rotated to NED plus gravity,
  a = R f + g e_z - b, integrates the velocity and position of the three ``kalman`` axes;
* every fusion epoch (``EPOCH_US``, 50 Hz): the three axis covariances are propagated over the
  epoch; the barometer (averaged over the epoch) fuses as height, a new GPS fix as north/east
  position and north/east/down velocity against the state saved at the fix's time of validity
  (EKF_GPS_DELAY before it arrived), the correction carried to now through F(delay); on the
  wheels the odometry speed along the heading fuses as north/east velocity and the vertical
  velocity as 0;
* the horizontal acceleration errors b_N, b_E that the navigation filter finds are the tilt
  error of the attitude (a tilt error d_theta leaks g (d_theta_y, -d_theta_x) into the NED
  acceleration): each epoch a fraction ``TILT_GAIN_1_S`` T of that tilt is moved into the
  quaternion (and out of b), its integral into the gyroscope bias; the magnetometer's heading
  error, tilt-compensated, corrects the yaw and the z gyro bias the same way.

Alignment: the first ``ALIGN_US`` of samples (the vehicle at rest) give roll and pitch from the
mean specific force, the gyroscope bias from the mean rate and the heading from the
tilt-compensated mean field, against the field of
the origin (``hgar_fc.geomag``); the position starts at the first GPS fix, the height at 0 (the
vehicle boots on the ground at home, the NED origin).

Hot path: plain floats held in instance attributes, no arrays, no method calls per update except
``_epoch`` once per 10 updates.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.estimator import kalman
from hgar_fc.firmware.estimator.status import EstimatorFlag, EstimatorStatus
from hgar_fc.frames import euler_to_quat
from hgar_fc.geomag import field_ned_gauss
from hgar_fc.interfaces import SensorFrame

EPOCH_US = 20_000
"""Fusion epoch [us] (50 Hz)."""
ALIGN_US = 1_000_000
"""Stationary alignment from the first samples [us]."""
SETTLE_US = 1_500_000
"""Time after alignment before the estimator may report ready (gyro bias settling) [us]."""
TILT_GAIN_1_S = 1.0
"""Rate at which the navigation filter's horizontal acceleration error moves into the tilt."""
TILT_BIAS_GAIN_1_S2 = 0.2
"""Integral gain of the tilt error into the x/y gyroscope bias [1/s^2]."""
HEADING_GAIN_1_S = 0.5
HEADING_BIAS_GAIN_1_S2 = 0.05
MAG_HEADING_NOISE_RAD = 0.05
"""1-sigma of one epoch's magnetometer heading for its test ratio (bias + disturbance)."""
WIND_GAIN_1_S = 0.5
"""Low-pass rate of the drag-based wind estimate [1/s]."""
GATE_SIGMA = 5.0
"""Innovation gate of GPS and barometer, in standard deviations (PX4 EKF2_*_GATE = 5)."""
MAG_GATE_SIGMA = 3.0
GPS_TIMEOUT_US = 500_000
"""No GPS fused for this long: horizontal position invalid (then the position failsafe)."""
GPS_RESET_US = 1_000_000
"""After this long without GPS, a fix that fails its gate resets the horizontal position."""
POS_ACCURACY_READY_M = 1.0
EARTH_RADIUS_M = 6378137.0
INITIAL_POS_VAR_M2 = 4.0
INITIAL_VEL_VAR = 0.25
INITIAL_BIAS_VAR = 0.1
BIAS_PSD = 1e-4
"""Random walk of the per-axis acceleration error [m^2/s^5]."""
GRAVITY_M_S2 = 9.80665
_FLAGS_ALWAYS = int(
    EstimatorFlag.ATTITUDE | EstimatorFlag.VELOCITY_VERT | EstimatorFlag.POS_VERT_ABS
)
_FLAGS_HORIZONTAL = int(
    EstimatorFlag.VELOCITY_HORIZ
    | EstimatorFlag.POS_HORIZ_REL
    | EstimatorFlag.POS_HORIZ_ABS
    | EstimatorFlag.PRED_POS_HORIZ_REL
    | EstimatorFlag.PRED_POS_HORIZ_ABS
)
_FLAG_GLITCH = int(EstimatorFlag.GPS_GLITCH)
_HISTORY_LEN = 32
"""Epochs of saved navigation state: 640 ms, more than any EKF_GPS_DELAY allowed."""


@dataclass(frozen=True, slots=True)
class EstimatorConfig:
    """The tunables (firmware parameters ``EKF_*``, docs/estimator.md 4.4)."""

    gps_delay_us: int = 110_000
    gps_pos_noise_m: float = 0.5
    gps_vel_noise_m_s: float = 0.1
    baro_noise_m: float = 0.2
    accel_noise_m_s2_rt_hz: float = 0.1
    """Velocity random walk of the prediction, sqrt of the acceleration PSD."""
    odometry_noise_m_s: float = 0.05
    wheel_radius_m: float = 0.05
    track_m: float = 0.30
    gravity_m_s2: float = GRAVITY_M_S2
    mass_kg: float = 3.65
    """The firmware's believed mass (airframe + payload) for the drag-based wind estimate."""
    drag_k_f_n_s_m: tuple[float, float] = (0.5, 0.5)
    """Horizontal linear drag K_f,x, K_f,y of docs/model.md 4.3; 0 turns the wind estimate off."""


class Estimator:
    """Attitude, velocity, position and IMU biases from raw sensors (module docstring)."""

    def __init__(self, config: EstimatorConfig, lat0_deg: float, lon0_deg: float) -> None:
        self.configure(config)
        self._lat0 = lat0_deg
        self._lon0 = lon0_deg
        self._m_per_deg_n = math.radians(1.0) * EARTH_RADIUS_M
        self._m_per_deg_e = self._m_per_deg_n * math.cos(math.radians(lat0_deg))
        mn, me, _ = field_ned_gauss(lat0_deg, lon0_deg)
        self._ref_heading = math.atan2(me, mn)
        self.reset()

    def configure(self, config: EstimatorConfig) -> None:
        """New tunables from the next epoch on (the state is kept)."""
        self.config = config
        # constants of the fast loop, bound once
        self._g = config.gravity_m_s2
        self._k_speed = 0.5 * config.wheel_radius_m
        self._k_turn = config.wheel_radius_m / config.track_m

    def reset(self) -> None:
        """Back to the unaligned state of boot."""
        self._t_us: int | None = None
        self._boot_us: int | None = None
        self._aligned_us: int | None = None
        self._q = (1.0, 0.0, 0.0, 0.0)
        self._bg = (0.0, 0.0, 0.0)
        self._pn = self._pe = self._pd = 0.0
        self._vn = self._ve = self._vd = 0.0
        self._bn = self._be = self._bd = 0.0
        self._wind = (0.0, 0.0, 0.0)
        cov = (INITIAL_POS_VAR_M2, 0.0, 0.0, INITIAL_VEL_VAR, 0.0, INITIAL_BIAS_VAR)
        self._cov_n = self._cov_e = self._cov_d = cov
        self._f_sum = [0.0, 0.0, 0.0]
        self._m_sum = [0.0, 0.0, 0.0]
        self._g_sum = [0.0, 0.0, 0.0]
        self._baro_sum = 0.0
        self._n = 0
        self._next_epoch_us = 0
        self._epoch_us = 0
        self._baro_ref_m: float | None = None
        self._history: deque[tuple[int, float, float, float, float, float, float]] = deque(
            maxlen=_HISTORY_LEN
        )
        self._last_fix_us: int | None = None
        self._last_gps_fused_us: int | None = None
        self._have_position = False
        self.status = EstimatorStatus()
        self._innov = _Innovations()

    # ------------------------------------------------------------------ the fast loop
    def update(self, s: SensorFrame) -> Estimate:
        """One firmware-rate step; returns the estimate at ``s.t_us``."""
        t_us = s.t_us
        prev = self._t_us
        dt = 0.0 if prev is None else (t_us - prev) * 1e-6
        self._t_us = t_us
        if self._aligned_us is None:
            return self._align(s)
        fx, fy, fz = s.imu.specific_force_frd_m_s2
        bx, by, bz = self._bg
        gx, gy, gz = s.imu.gyro_frd_rad_s
        gx -= bx
        gy -= by
        gz -= bz
        w, x, y, z = self._q
        h = 0.5 * dt
        w, x, y, z = (
            w - h * (x * gx + y * gy + z * gz),
            x + h * (w * gx + y * gz - z * gy),
            y + h * (w * gy - x * gz + z * gx),
            z + h * (w * gz + x * gy - y * gx),
        )
        inv = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w * inv, x * inv, y * inv, z * inv
        self._q = (w, x, y, z)
        xx, yy, zz = x * x, y * y, z * z
        xy, xz, yz = x * y, x * z, y * z
        wx, wy, wz = w * x, w * y, w * z
        r20 = 2.0 * (xz - wy)
        r21 = 2.0 * (yz + wx)
        r22 = 1.0 - 2.0 * (xx + yy)
        an = (1.0 - 2.0 * (yy + zz)) * fx + 2.0 * (xy - wz) * fy + 2.0 * (xz + wy) * fz - self._bn
        ae = 2.0 * (xy + wz) * fx + (1.0 - 2.0 * (xx + zz)) * fy + 2.0 * (yz - wx) * fz - self._be
        ad = r20 * fx + r21 * fy + r22 * fz + self._g - self._bd
        vn, ve, vd = self._vn, self._ve, self._vd
        self._vn, self._ve, self._vd = vn + an * dt, ve + ae * dt, vd + ad * dt
        self._pn += (vn + 0.5 * an * dt) * dt
        self._pe += (ve + 0.5 * ae * dt) * dt
        self._pd += (vd + 0.5 * ad * dt) * dt
        if t_us >= self._next_epoch_us:
            self._epoch(s, t_us)
            w, x, y, z = self._q  # the epoch corrected the attitude: report the corrected one
            xx, yy, zz = x * x, y * y, z * z
            xy, wz = x * y, w * z
            r20 = 2.0 * (x * z - w * y)
            r21 = 2.0 * (y * z + w * x)
            r22 = 1.0 - 2.0 * (xx + yy)
        roll = math.atan2(r21, r22)
        pitch = math.asin(-r20 if -1.0 <= r20 <= 1.0 else (-1.0 if r20 > 0.0 else 1.0))
        yaw = math.atan2(2.0 * (wz + xy), 1.0 - 2.0 * (yy + zz))
        w_left, w_right = s.wheels.omega_rad_s
        return Estimate(
            t_us * 1e-6,
            (self._pn, self._pe, self._pd),
            (self._vn, self._ve, self._vd),
            (roll, pitch, yaw),
            self._q,
            (gx, gy, gz),
            self._k_speed * (w_left + w_right),
            self._k_turn * (w_left - w_right),
            s.ground_contact,
            True,
            self._wind,
        )

    # ------------------------------------------------------------------ alignment
    def _align(self, s: SensorFrame) -> Estimate:
        t_us = s.t_us
        fx, fy, fz = s.imu.specific_force_frd_m_s2
        mx, my, mz = s.mag.field_frd_gauss
        gx, gy, gz = s.imu.gyro_frd_rad_s
        fs, ms, gs = self._f_sum, self._m_sum, self._g_sum
        fs[0] += fx
        fs[1] += fy
        fs[2] += fz
        ms[0] += mx
        ms[1] += my
        ms[2] += mz
        gs[0] += gx
        gs[1] += gy
        gs[2] += gz
        self._baro_sum += s.baro.alt_amsl_m
        self._n += 1
        if self._boot_us is None:
            self._boot_us = t_us
        w_left, w_right = s.wheels.omega_rad_s
        cfg = self.config
        if t_us - self._boot_us >= ALIGN_US:
            self._finish_alignment(s)
        return Estimate(
            t_us * 1e-6,
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0, 0.0),
            s.imu.gyro_frd_rad_s,
            cfg.wheel_radius_m * 0.5 * (w_left + w_right),
            cfg.wheel_radius_m * (w_left - w_right) / cfg.track_m,
            s.ground_contact,
            False,
        )

    def _finish_alignment(self, s: SensorFrame) -> None:
        n = self._n
        fx, fy, fz = (v / n for v in self._f_sum)
        mx, my, mz = (v / n for v in self._m_sum)
        roll = math.atan2(-fy, -fz)
        pitch = math.atan2(fx, math.sqrt(fy * fy + fz * fz))
        # the field in a level frame with yaw 0, then the yaw that puts it on the reference
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        m_n = cp * mx + sp * sr * my + sp * cr * mz
        m_e = cr * my - sr * mz
        yaw = self._ref_heading - math.atan2(m_e, m_n)
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        self._q = euler_to_quat((roll, pitch, yaw))
        # at rest the gyroscope reads its bias (Earth's rate, 7e-5 rad/s, is below the noise)
        self._bg = (self._g_sum[0] / n, self._g_sum[1] / n, self._g_sum[2] / n)
        self._baro_ref_m = self._baro_sum / n
        self._aligned_us = s.t_us
        self._next_epoch_us = s.t_us + EPOCH_US
        self._epoch_us = s.t_us
        self._clear_sums()
        gps = s.gps
        if gps.fix_type >= 3:
            self._pn, self._pe = self._gps_ne(gps.lat_deg, gps.lon_deg)
            self._have_position = True
            self._last_fix_us = gps.t_fix_us
            self._last_gps_fused_us = s.t_us
            cov = (self.config.gps_pos_noise_m**2, 0.0, 0.0, INITIAL_VEL_VAR, 0.0, INITIAL_BIAS_VAR)
            self._cov_n = self._cov_e = cov

    def _clear_sums(self) -> None:
        self._f_sum = [0.0, 0.0, 0.0]
        self._m_sum = [0.0, 0.0, 0.0]
        self._g_sum = [0.0, 0.0, 0.0]
        self._baro_sum = 0.0
        self._n = 0

    def _gps_ne(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        return (
            (lat_deg - self._lat0) * self._m_per_deg_n,
            (lon_deg - self._lon0) * self._m_per_deg_e,
        )

    # ------------------------------------------------------------------ fusion epoch
    def _epoch(self, s: SensorFrame, t_us: int) -> None:
        cfg = self.config
        big_t = (t_us - self._epoch_us) * 1e-6
        self._epoch_us = t_us
        self._next_epoch_us = t_us + EPOCH_US
        mx, my, mz = s.mag.field_frd_gauss
        baro = s.baro.alt_amsl_m
        q_a = cfg.accel_noise_m_s2_rt_hz**2
        self._cov_n = kalman.propagate(self._cov_n, big_t, q_a, BIAS_PSD)
        self._cov_e = kalman.propagate(self._cov_e, big_t, q_a, BIAS_PSD)
        self._cov_d = kalman.propagate(self._cov_d, big_t, q_a, BIAS_PSD)
        self._history.append((t_us, self._pn, self._pe, self._pd, self._vn, self._ve, self._vd))
        innov = self._innov

        # barometer: height above the boot point
        assert self._baro_ref_m is not None
        res = kalman.fuse(
            self._cov_d,
            0,
            -(baro - self._baro_ref_m) - self._pd,
            cfg.baro_noise_m**2,
            GATE_SIGMA,
        )
        self._apply_d(res, 0.0)
        innov.baro = res.innovation
        innov.baro_ratio = res.test_ratio

        gps = s.gps
        aided = False
        if gps.fix_type >= 3 and gps.t_fix_us != self._last_fix_us:
            self._last_fix_us = gps.t_fix_us
            self._fuse_gps(gps, t_us)
        last = self._last_gps_fused_us
        gps_ok = last is not None and t_us - last <= GPS_TIMEOUT_US
        aided = gps_ok
        if s.ground_contact:
            self._fuse_odometry(s)
            aided = True

        # tilt: the horizontal acceleration error is g times the tilt error (earth frame)
        w, x, y, z = self._q
        g = cfg.gravity_m_s2
        if aided:
            k = TILT_GAIN_1_S * big_t
            tilt_x, tilt_y = -self._be / g, self._bn / g
            self._bn -= k * self._bn
            self._be -= k * self._be
        else:
            k = 0.0
            tilt_x = tilt_y = 0.0
        # heading: tilt-compensated field against the reference declination
        r00 = 1.0 - 2.0 * (y * y + z * z)
        r01 = 2.0 * (x * y - w * z)
        r02 = 2.0 * (x * z + w * y)
        r10 = 2.0 * (x * y + w * z)
        r11 = 1.0 - 2.0 * (x * x + z * z)
        r12 = 2.0 * (y * z - w * x)
        m_n = r00 * mx + r01 * my + r02 * mz
        m_e = r10 * mx + r11 * my + r12 * mz
        d_psi = self._ref_heading - math.atan2(m_e, m_n)
        d_psi = math.atan2(math.sin(d_psi), math.cos(d_psi))
        innov.mag_heading = d_psi
        innov.mag_ratio = (d_psi / (MAG_GATE_SIGMA * MAG_HEADING_NOISE_RAD)) ** 2
        kh = HEADING_GAIN_1_S * big_t
        # earth-frame correction vector, then body frame: theta_b = R^T theta_e
        ex, ey, ez = k * tilt_x, k * tilt_y, kh * d_psi
        r20 = 2.0 * (x * z - w * y)
        r21 = 2.0 * (y * z + w * x)
        r22 = 1.0 - 2.0 * (x * x + y * y)
        tb = (
            r00 * ex + r10 * ey + r20 * ez,
            r01 * ex + r11 * ey + r21 * ez,
            r02 * ex + r12 * ey + r22 * ez,
        )
        ha, hb, hc = 0.5 * tb[0], 0.5 * tb[1], 0.5 * tb[2]
        w, x, y, z = (
            w - x * ha - y * hb - z * hc,
            x + w * ha + y * hc - z * hb,
            y + w * hb - x * hc + z * ha,
            z + w * hc + x * hb - y * ha,
        )
        inv = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
        self._q = (w * inv, x * inv, y * inv, z * inv)
        # integral into the gyro bias: the same error, rate-scaled (tilt and heading gains)
        ix = TILT_BIAS_GAIN_1_S2 * big_t * (tilt_x if aided else 0.0)
        iy = TILT_BIAS_GAIN_1_S2 * big_t * (tilt_y if aided else 0.0)
        iz = HEADING_BIAS_GAIN_1_S2 * big_t * d_psi
        bx, by, bz = self._bg
        self._bg = (
            bx - (r00 * ix + r10 * iy + r20 * iz),
            by - (r01 * ix + r11 * iy + r21 * iz),
            bz - (r02 * ix + r12 * iy + r22 * iz),
        )
        if not s.ground_contact:
            self._update_wind(s, big_t, r00, r01, r10, r11)
        self._update_status(t_us, gps_ok, r00, r01, r02, r10, r11, r12, r20, r21, r22)

    def _update_wind(
        self, s: SensorFrame, big_t: float, r00: float, r01: float, r10: float, r11: float
    ) -> None:
        """Wind from the drag the accelerometer feels: with level arms the thrust is along body
        z, so m (f_x, f_y) is the drag in body axes; rotated to NED, D = -K_f (v - w) gives
        w = v + D / K_f, low-passed (PX4 EKF2's multirotor drag fusion, simplified)."""
        cfg = self.config
        k_x, k_y = cfg.drag_k_f_n_s_m
        if not (k_x > 0.0 and k_y > 0.0):
            return
        fx, fy, _ = s.imu.specific_force_frd_m_s2
        m = cfg.mass_kg
        dn = m * (r00 * fx + r01 * fy)
        de = m * (r10 * fx + r11 * fy)
        wn, we, wd = self._wind
        a = min(1.0, WIND_GAIN_1_S * big_t)
        wn += a * (self._vn + dn / k_x - wn)
        we += a * (self._ve + de / k_y - we)
        self._wind = (wn, we, wd)

    def _apply_n(self, res: kalman.Fused, tau: float) -> None:
        self._pn += res.dp + res.dv * tau - 0.5 * res.db * tau * tau
        self._vn += res.dv - res.db * tau
        self._bn += res.db
        self._cov_n = res.cov

    def _apply_e(self, res: kalman.Fused, tau: float) -> None:
        self._pe += res.dp + res.dv * tau - 0.5 * res.db * tau * tau
        self._ve += res.dv - res.db * tau
        self._be += res.db
        self._cov_e = res.cov

    def _apply_d(self, res: kalman.Fused, tau: float) -> None:
        self._pd += res.dp + res.dv * tau - 0.5 * res.db * tau * tau
        self._vd += res.dv - res.db * tau
        self._bd += res.db
        self._cov_d = res.cov

    def _fuse_gps(self, gps, t_us: int) -> None:
        cfg = self.config
        pn_m, pe_m = self._gps_ne(gps.lat_deg, gps.lon_deg)
        vn_m, ve_m, vd_m = gps.vel_ned_m_s
        last = self._last_gps_fused_us
        if not self._have_position or last is None:
            self._reset_horizontal(pn_m, pe_m, vn_m, ve_m, t_us)
            return
        outage = t_us - last > GPS_RESET_US
        t_valid = gps.t_fix_us - cfg.gps_delay_us
        past = self._history[0]
        for entry in self._history:
            if entry[0] > t_valid:
                break
            past = entry
        tau = (t_us - past[0]) * 1e-6
        _, pn, pe, _, vn, ve, vd = past
        pos_var = cfg.gps_pos_noise_m**2
        vel_var = cfg.gps_vel_noise_m_s**2
        innov = self._innov
        vn_fix = kalman.fuse(self._cov_n, 1, vn_m - vn, vel_var, GATE_SIGMA)
        self._apply_n(vn_fix, tau)
        ve_fix = kalman.fuse(self._cov_e, 1, ve_m - ve, vel_var, GATE_SIGMA)
        self._apply_e(ve_fix, tau)
        vd_fix = kalman.fuse(self._cov_d, 1, vd_m - vd, vel_var, GATE_SIGMA)
        self._apply_d(vd_fix, tau)
        vel_ratio = max(vn_fix.test_ratio, ve_fix.test_ratio, vd_fix.test_ratio)
        innov.vel = [vn_fix.innovation, ve_fix.innovation, vd_fix.innovation]
        # positions against the delayed state as the velocity fusion corrected it (sequential)
        rn = kalman.fuse(self._cov_n, 0, pn_m - (pn + vn_fix.dp), pos_var, GATE_SIGMA)
        self._apply_n(rn, tau)
        re = kalman.fuse(self._cov_e, 0, pe_m - (pe + ve_fix.dp), pos_var, GATE_SIGMA)
        self._apply_e(re, tau)
        innov.pos = [rn.innovation, re.innovation]
        innov.vel_ratio = vel_ratio
        innov.pos_ratio = max(rn.test_ratio, re.test_ratio)
        if outage and innov.pos_ratio > 1.0:
            # GPS back after an outage and the dead-reckoned position is off: take the fix
            self._reset_horizontal(pn_m, pe_m, vn_m, ve_m, t_us)
        elif vel_ratio <= 1.0 or innov.pos_ratio <= 1.0:
            self._last_gps_fused_us = t_us

    def _reset_horizontal(self, pn: float, pe: float, vn: float, ve: float, t_us: int) -> None:
        """Horizontal state to a GPS fix: the first fix, or one the dead reckoning disagrees
        with after an outage (as PX4 EKF2 resets to GPS)."""
        cfg = self.config
        self._pn, self._pe = pn, pe
        self._vn, self._ve = vn, ve
        cov = (cfg.gps_pos_noise_m**2, 0.0, 0.0, cfg.gps_vel_noise_m_s**2, 0.0, INITIAL_BIAS_VAR)
        self._cov_n = self._cov_e = cov
        self._have_position = True
        self._last_gps_fused_us = t_us

    def _fuse_odometry(self, s: SensorFrame) -> None:
        cfg = self.config
        w_left, w_right = s.wheels.omega_rad_s
        v = cfg.wheel_radius_m * 0.5 * (w_left + w_right)
        rate = cfg.wheel_radius_m * (w_left - w_right) / cfg.track_m
        w, x, y, z = self._q
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        # the CG is a few cm from the axle midpoint: its turning speed counts as noise
        var = cfg.odometry_noise_m_s**2 + (0.05 * rate) ** 2
        innov = self._innov
        r = kalman.fuse(self._cov_n, 1, v * math.cos(yaw) - self._vn, var, GATE_SIGMA)
        self._apply_n(r, 0.0)
        ratio = r.test_ratio
        r = kalman.fuse(self._cov_e, 1, v * math.sin(yaw) - self._ve, var, GATE_SIGMA)
        self._apply_e(r, 0.0)
        ratio = max(ratio, r.test_ratio)
        r = kalman.fuse(self._cov_d, 1, -self._vd, var, GATE_SIGMA)
        self._apply_d(r, 0.0)
        innov.odometry_ratio = max(ratio, r.test_ratio)

    # ------------------------------------------------------------------ status
    def _update_status(
        self,
        t_us: int,
        gps_ok: bool,
        r00: float, r01: float, r02: float,
        r10: float, r11: float, r12: float,
        r20: float, r21: float, r22: float,
    ) -> None:  # fmt: skip
        assert self._aligned_us is not None
        settled = t_us - self._aligned_us >= SETTLE_US
        pos_acc = math.sqrt(max(self._cov_n[0], self._cov_e[0]))
        vert_acc = math.sqrt(self._cov_d[0])
        innov = self._innov
        horizontal = gps_ok and self._have_position and pos_acc < POS_ACCURACY_READY_M
        flags = _FLAGS_ALWAYS | (_FLAGS_HORIZONTAL if horizontal else 0)
        if innov.pos_ratio > 1.0:
            flags |= _FLAG_GLITCH
        bx, by, bz = self._bn, self._be, self._bd
        self.status = EstimatorStatus(
            t_us=t_us,
            aligned=True,
            settled=settled,
            flags=flags,
            position_valid=horizontal,
            gps_fusing=gps_ok,
            vel_ratio=innov.vel_ratio,
            pos_horiz_ratio=innov.pos_ratio,
            pos_vert_ratio=innov.baro_ratio,
            mag_ratio=innov.mag_ratio,
            pos_horiz_accuracy_m=pos_acc,
            pos_vert_accuracy_m=vert_acc,
            gyro_bias_frd_rad_s=self._bg,
            # NED acceleration error back to body axes: the accelerometer bias estimate
            accel_bias_frd_m_s2=(
                r00 * bx + r10 * by + r20 * bz,
                r01 * bx + r11 * by + r21 * bz,
                r02 * bx + r12 * by + r22 * bz,
            ),
            vel_innov_ned_m_s=tuple(innov.vel),  # type: ignore[arg-type]
            pos_innov_ne_m=tuple(innov.pos),  # type: ignore[arg-type]
            baro_innov_m=innov.baro,
            mag_heading_innov_rad=innov.mag_heading,
        )


class _Innovations:
    """The latest innovation of each measurement (for ESTIMATOR_STATUS and the report)."""

    def __init__(self) -> None:
        self.vel = [0.0, 0.0, 0.0]
        self.pos = [0.0, 0.0]
        self.baro = 0.0
        self.mag_heading = 0.0
        self.vel_ratio = 0.0
        self.pos_ratio = 0.0
        self.baro_ratio = 0.0
        self.mag_ratio = 0.0
        self.odometry_ratio = 0.0
