"""The typed flight-control kernel against its specification, ``FlightController.update``
(docs/performance.md 4).

``hgar_fc.firmware.flight_typed`` performs the Python fast loop's floating-point operations in
the same order on C doubles and reads and writes the same controller state, so two controllers
built alike -- one updated by the spec, one by the kernel -- must agree bit for bit after every
update: the rotor speeds it returns and every float the controller keeps (thrust, h_r, the
stored references, the tilt filters, the integrators, the last point), compared by
``float.hex`` (so -0.0 differs from 0.0). Over random estimates, gains, targets and setpoints
(hypothesis) and over named cases that each check they reach what they are named after: hover,
a goto with the speed and tilt limits active, the integrators on and clamped, on the ground,
stick attitude and attitude-profile references, the mixer saturated at both ends and yaw
sacrificed, a NaN estimate, a payload change that rebuilds the mixer.

The typed module is loaded from the kernel cache whatever path this process runs; without a
built cache the tests skip, and fail instead when ``HGAR_FC_KERNEL=compiled`` asked for it.
"""

from __future__ import annotations

import copy
import math
import pickle

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hgar_fc import airframe as af
from hgar_fc.firmware import flight
from hgar_fc.firmware.estimate import Estimate
from hgar_fc.firmware.flight import FlightController, FlightGains, FlightLimits
from hgar_fc.firmware.setpoints import AttitudeTo, FlyAttitude, FlyVelocity, HoverAt
from tests.unit.typed_kernel_helpers import bits, load_or_skip

MODULE = "hgar_fc.firmware.flight_typed"
ROTOR = af.HGAR.rotor
OMEGA_LO = ROTOR.omega_idle_rad_s
OMEGA_HI = ROTOR.omega_max_rad_s
DT_S = 0.002
MASS = af.mass_properties(0.0)
WEIGHT_N = MASS.mass_kg * af.HGAR.gravity_m_s2
TILT_RAD = math.radians(30.0)
FILTER_SLOTS = ("_omega", "_dt_s", "_decay", "q", "q_dot")


def _gains(ki_xy: float = 0.0, ki_alt: float = 0.0, ki_att: float = 0.0, **changes) -> FlightGains:
    g = af.DEFAULT.gains
    values = {
        "kp_att": (g.roll.kp, g.pitch.kp, g.yaw.kp),
        "kd_att": (g.roll.kd, g.pitch.kd, g.yaw.kd),
        "kp_alt": g.altitude.kp,
        "kd_alt": g.altitude.kd,
        "kp_xy": g.xy.kp,
        "kd_xy": g.xy.kd,
        "k_f": af.HGAR.drag.k_f_n_s_m,
        "k_fa": af.HGAR.drag.k_fa_n_m_s_rad,
        "ki_xy": ki_xy,
        "ki_alt": ki_alt,
        "ki_att": ki_att,
    }
    values.update(changes)
    return FlightGains(**values)


LIMITS = FlightLimits(2.0, 1.5, 1.0, 2.0, 1.0, 0.5, TILT_RAD)


def _controller(limits: FlightLimits | None = LIMITS) -> FlightController:
    fc = FlightController(MASS, ROTOR, af.HGAR.gravity_m_s2, af.HGAR.rotor_spin)
    if limits is not None:
        fc.set_limits(limits)
    fc.set_filter_bandwidth(15.0)
    fc.reset_at(0.0, 0.0, 0.0, 10.0, 0.0)
    return fc


def _est(
    t_s: float,
    pos=(0.0, 0.0, -10.0),
    vel=(0.0, 0.0, 0.0),
    euler=(0.0, 0.0, 0.0),
    omega=(0.0, 0.0, 0.0),
    on_ground: bool = False,
    wind=(0.0, 0.0, 0.0),
) -> Estimate:
    return Estimate(
        t_s, tuple(pos), tuple(vel), tuple(euler), (1.0, 0.0, 0.0, 0.0), tuple(omega), 0.0, 0.0,
        on_ground, True, tuple(wind),
    )  # fmt: skip


def state_of(fc: FlightController) -> object:
    """Every value of the controller that an update reads or writes, for a bit comparison."""
    skip = {"update", "_typed", "mixer", "rotor", "mass", "ref", "att_ref", "_roll_f", "_pitch_f"}
    values = {k: v for k, v in vars(fc).items() if k not in skip}
    for name in ("_roll_f", "_pitch_f"):
        f = getattr(fc, name)
        values[name] = tuple(getattr(f, s) for s in FILTER_SLOTS)
    return bits(tuple(sorted(values.items())))


class Pair:
    """Two identical controllers: ``spec`` updated by ``FlightController.update``, ``fast`` by
    the typed kernel; every call is made on both and the results compared bit for bit."""

    def __init__(self, typed, fc: FlightController) -> None:
        self.spec = fc
        self.fast = copy.deepcopy(fc)
        self.kernel = typed.FlightKernel(self.fast, FlightController.update)
        self.history: list[tuple[float, ...]] = []

    def both(self, method: str, *args) -> None:
        """A configuration call or setpoint on both controllers."""
        getattr(self.spec, method)(*args)
        getattr(self.fast, method)(*args)

    def update(self, est: Estimate, gains: FlightGains, dt_s: float = DT_S) -> tuple[float, ...]:
        spec = FlightController.update(self.spec, est, est.t_s, dt_s, gains, OMEGA_LO)
        fast = self.kernel.update(est, est.t_s, dt_s, gains, OMEGA_LO)
        assert type(fast) is tuple
        assert bits(fast) == bits(spec), f"t = {est.t_s}: {fast} (typed) vs {spec} (spec)"
        assert state_of(self.fast) == state_of(self.spec), f"t = {est.t_s}"
        self.history.append(spec)
        return spec


@pytest.fixture(scope="module")
def typed():
    return load_or_skip(MODULE, "flight")


def _wrench(fc: FlightController, omegas) -> tuple[float, ...]:
    return fc.mixer.wrench(omegas)


# ---------------------------------------------------------------------- named cases


def test_hover_holds_the_weight(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains()
    for k in range(500):
        t = k * DT_S
        wobble = 0.01 * math.sin(7.0 * t)
        est = _est(t, pos=(wobble, -wobble, -10.0 + wobble), euler=(wobble, -wobble, 0.02))
        pair.update(est, gains)
    assert pair.spec.thrust_n == pytest.approx(WEIGHT_N, rel=0.05)
    assert all(OMEGA_LO < w < OMEGA_HI for w in pair.history[-1])


def test_goto_with_the_speed_and_tilt_limits_active(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains()
    pair.both("go_to", HoverAt((4.0, -3.0, -12.0), 1.0), 0.0)  # 5 m: the speed limit sets T
    speeds, tilts = [], []
    for k in range(4000):
        t = k * DT_S
        # the vehicle lags far behind the reference: the position loop asks for more than the
        # tilt limit
        est = _est(t, pos=(-20.0, 20.0, -10.0), vel=(0.0, 0.0, 0.2), euler=(0.0, 0.0, 0.3))
        pair.update(est, gains)
        r = pair.spec.ref.sample(t)
        speeds.append(math.hypot(r.n_d, r.e_d))
        tilts.append(max(abs(pair.spec._roll_f.q), abs(pair.spec._pitch_f.q)))
    assert max(speeds) == pytest.approx(LIMITS.speed_xy_m_s, rel=1e-4)  # peak rate at the limit
    assert max(tilts) == pytest.approx(TILT_RAD, rel=1e-3)  # the filter settled on the clamp
    assert pair.spec.ref_euler_rad[2] != 0.0  # the yaw quintic ran too


def test_integrators_run_clamp_and_hold_on_the_ground(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains(ki_xy=0.3, ki_alt=0.5, ki_att=0.8)
    # a steady offset below, behind and tilted: every integrator winds up to its clamp
    offset = _est(0.0, pos=(-1.0, 2.0, -8.0), euler=(0.05, -0.04, 0.0))
    for k in range(6000):
        pair.update(offset._replace(t_s=k * DT_S), gains)
    fc = pair.spec
    assert fc._i_h == pytest.approx(3.0 / 0.5)  # ALT_LIMIT_M_S2 / ki_alt
    assert abs(fc._i_n) == pytest.approx(1.5 / 0.3) and abs(fc._i_e) == pytest.approx(1.5 / 0.3)
    assert fc._i_roll != 0.0 and fc._i_pitch != 0.0
    held = (fc._i_n, fc._i_e, fc._i_h, fc._i_roll, fc._i_pitch)
    grounded = offset._replace(on_ground=True, pos_ned_m=(0.0, 0.0, -9.0))
    for k in range(6000, 6100):
        pair.update(grounded._replace(t_s=k * DT_S), gains)
    assert (fc._i_n, fc._i_e, fc._i_h, fc._i_roll, fc._i_pitch) == held


def test_small_integrators_inside_their_clamps(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains(ki_xy=0.05, ki_alt=0.1, ki_att=0.2)
    for k in range(300):
        t = k * DT_S
        pair.update(_est(t, pos=(0.1, -0.1, -9.9), euler=(0.01, 0.02, 0.0)), gains)
    fc = pair.spec
    assert 0.0 < abs(fc._i_h) < 3.0 / 0.1 and 0.0 < abs(fc._i_n) < 1.5 / 0.05


def test_stick_attitude_and_velocity_ramps(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains()
    pair.both("fly_attitude", FlyAttitude(0.2, -0.9, 0.3, 0.5), 0.0)  # pitch beyond the limit
    for k in range(600):
        pair.update(_est(k * DT_S, vel=(0.0, 0.0, -0.2)), gains)
    fc = pair.spec
    assert fc._att_cmd == (0.2, -TILT_RAD)
    assert fc._pitch_f.q == pytest.approx(-TILT_RAD, rel=1e-3)
    assert fc.ref_euler_rad[2] > 0.0  # the yaw-rate ramp turned the reference
    pair.both("fly_velocity", FlyVelocity((1.0, -0.5, -0.3), -0.2), 600 * DT_S)
    for k in range(600, 2000):
        pair.update(_est(k * DT_S), gains)
    r = fc.ref.sample(2000 * DT_S)
    assert (r.n_d, r.e_d, r.h_d) == pytest.approx((1.0, -0.5, 0.3))


def test_attitude_profile_and_back_to_position(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains()
    for k in range(5):
        pair.update(_est(k * DT_S, euler=(0.01, 0.0, 3.1)), gains)
    pair.both("attitude_to", AttitudeTo(11.0, 0.2, -0.1, -3.0, 2.0), 5 * DT_S)
    for k in range(5, 1200):
        pair.update(_est(k * DT_S, euler=(0.01, 0.0, 3.1)), gains)
    fc = pair.spec
    assert fc._att_profile is not None
    assert fc.ref_euler_rad == pytest.approx((0.2, -0.1, -3.0))  # the quintics arrived
    assert fc.ref_pos_ned_m[2] == pytest.approx(-11.0)
    # without a duration the limits set the quintics' durations (plan_quintics)
    pair.both("attitude_to", AttitudeTo(10.0, -0.1, 0.1, 2.0), 1200 * DT_S)
    for k in range(1200, 1300):
        pair.update(_est(k * DT_S), gains)
    pair.both("go_to", HoverAt((1.0, 1.0, -10.0), 0.0), 1300 * DT_S)
    for k in range(1300, 1400):
        pair.update(_est(k * DT_S), gains)
    assert fc._att_profile is None


def test_mixer_saturates_at_both_ends_and_sacrifices_yaw(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains()
    low = _est(0.0, pos=(0.0, 0.0, -30.0), vel=(0.0, 0.0, -5.0))  # far above, climbing
    omegas = pair.update(low, gains)
    assert omegas == (OMEGA_LO,) * 4
    high = _est(DT_S, pos=(0.0, 0.0, 5.0), vel=(0.0, 0.0, 5.0))  # far below, sinking
    omegas = pair.update(high, gains)
    assert omegas == (OMEGA_HI,) * 4
    # a large yaw error near full collective: yaw is scaled down so thrust, roll and pitch are
    # produced exactly, with one rotor on its upper bound
    yawing = _est(2 * DT_S, pos=(0.0, 0.0, -9.3), euler=(0.0, 0.0, 2.5), omega=(0.0, 0.0, -2.0))
    omegas = pair.update(yawing, gains)
    fc = pair.spec
    assert max(omegas) == pytest.approx(OMEGA_HI, rel=1e-12) and min(omegas) < 0.99 * OMEGA_HI
    assert _wrench(fc, omegas)[0] == pytest.approx(fc.thrust_n, rel=1e-9)


def test_nan_estimate_keeps_the_rotors_in_bounds(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains(ki_xy=0.1, ki_alt=0.1, ki_att=0.1)
    nan = math.nan
    for k, est in enumerate(
        (
            _est(0.0, pos=(nan, 0.0, -10.0)),
            _est(DT_S, euler=(nan, 0.0, 0.0)),
            _est(2 * DT_S, vel=(0.0, 0.0, nan), omega=(nan, nan, nan)),
            _est(3 * DT_S, euler=(0.0, 0.0, nan), wind=(nan, 0.0, 0.0)),
        )
    ):
        omegas = pair.update(est, gains)
        assert all(OMEGA_LO <= w <= OMEGA_HI for w in omegas), k
        if k == 1:  # a NaN roll: a NaN thrust, every rotor clipped to the lower bound
            assert math.isnan(pair.spec.thrust_n) and omegas == (OMEGA_LO,) * 4
    assert not math.isnan(pair.spec._roll_f.q)  # the filters held their state


def test_infinite_angle_raises_as_the_spec_does(typed) -> None:
    pair = Pair(typed, _controller())
    est = _est(0.0, euler=(math.inf, 0.0, 0.0))
    with pytest.raises(ValueError):
        FlightController.update(pair.spec, est, 0.0, DT_S, _gains(), OMEGA_LO)
    with pytest.raises(ValueError):
        pair.kernel.update(est, 0.0, DT_S, _gains(), OMEGA_LO)
    assert state_of(pair.fast) == state_of(pair.spec)


def test_payload_change_rebuilds_the_mixer(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains()
    for k in range(100):
        pair.update(_est(k * DT_S), gains)
    before = pair.spec.thrust_n
    columns = pair.fast.mixer._col_x
    pair.both("set_mass", af.mass_properties(0.25))
    assert pair.fast.mixer._col_x != columns  # the CG moved: a new allocation
    for k in range(100, 200):
        omegas = pair.update(_est(k * DT_S), gains)
    assert pair.spec.thrust_n > before * 1.05  # the heavier vehicle needs more thrust
    assert _wrench(pair.spec, omegas)[0] == pytest.approx(pair.spec.thrust_n, rel=1e-9)


def test_no_limits_set_uses_the_default_tilt(typed) -> None:
    pair = Pair(typed, _controller(limits=None))
    for k in range(50):
        pair.update(_est(k * DT_S, pos=(-20.0, 0.0, -10.0)), _gains())
    assert abs(pair.spec._pitch_f.q) > 0.0


def test_filter_bandwidth_and_step_changes(typed) -> None:
    pair = Pair(typed, _controller())
    gains = _gains()
    pair.both("go_to", HoverAt((3.0, 0.0, -10.0), 0.0), 0.0)
    for k, dt in enumerate((DT_S, DT_S, 0.004, 0.0, -0.001, DT_S)):
        pair.update(_est(k * DT_S, pos=(0.0, 0.2, -10.0)), gains, dt_s=dt)
    pair.both("set_filter_bandwidth", 40.0)
    pair.both("step_reference", 0.02, 1.0, 2.0, 9.0, 3.14)
    for k in range(10, 40):
        pair.update(_est(k * DT_S, pos=(1.0, 2.0, -9.0)), gains)
    assert pair.spec._roll_f.omega_f_rad_s == 40.0


# ---------------------------------------------------------------------- binding


@pytest.fixture
def bound(typed, monkeypatch):
    """Controllers built as on the compiled path (the module finds its kernel)."""
    monkeypatch.setattr(flight, "_typed_kernel", typed)


def test_a_controller_binds_the_kernel_and_copies_bind_their_own(bound) -> None:
    fc = _controller()
    assert fc.typed
    gains = _gains()
    fc.update(_est(0.0), 0.0, DT_S, gains, OMEGA_LO)
    for clone in (copy.deepcopy(fc), pickle.loads(pickle.dumps(fc))):
        assert clone.typed and clone._typed is not fc._typed
        before = state_of(fc)
        clone.update(_est(DT_S, pos=(1.0, 0.0, -10.0)), DT_S, DT_S, gains, OMEGA_LO)
        assert state_of(fc) == before  # the copy's kernel updates the copy only
        assert clone.last_omega_rad_s != fc.last_omega_rad_s


def test_the_python_path_has_no_kernel(monkeypatch) -> None:
    monkeypatch.setattr(flight, "_typed_kernel", None)
    fc = _controller()
    assert not fc.typed and "update" not in vars(fc)


# ---------------------------------------------------------------------- random


finite = st.floats(-50.0, 50.0, allow_nan=False)
angle = st.floats(-1.4, 1.4, allow_nan=False)
rate = st.floats(-5.0, 5.0, allow_nan=False)
vec3 = st.tuples(finite, finite, finite)
gain = st.floats(0.0, 30.0, allow_nan=False)


@st.composite
def scenarios(draw):
    gains = _gains(
        kp_att=(draw(gain), draw(gain), draw(gain)),
        kd_att=(draw(gain), draw(gain), draw(gain)),
        kp_alt=draw(gain),
        kd_alt=draw(gain),
        kp_xy=draw(gain),
        kd_xy=draw(gain),
        ki_xy=draw(st.sampled_from((0.0, 0.2))),
        ki_alt=draw(st.sampled_from((0.0, 0.4))),
        ki_att=draw(st.sampled_from((0.0, 1.0))),
    )
    setpoint = draw(
        st.one_of(
            st.builds(HoverAt, vec3, st.floats(-7.0, 7.0), st.none() | st.floats(0.1, 5.0)),
            st.builds(FlyVelocity, st.tuples(rate, rate, rate), rate),
            st.builds(FlyAttitude, angle, angle, rate, rate),
            st.builds(
                AttitudeTo,
                finite,
                angle,
                angle,
                st.floats(-7.0, 7.0),
                st.none() | st.floats(0.0, 3.0),
            ),
        )
    )
    rates = st.tuples(rate, rate, rate)
    euler = st.tuples(angle, angle, st.floats(-7.0, 7.0))
    sample = st.tuples(vec3, rates, euler, rates, st.booleans(), rates)
    estimates = draw(st.lists(sample, min_size=1, max_size=8))
    return gains, setpoint, estimates, draw(st.floats(0.0, 0.02))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario=scenarios(), warmup=st.integers(0, 250))
def test_random_estimates_gains_and_setpoints(typed, scenario, warmup) -> None:
    gains, setpoint, estimates, dt = scenario
    pair = Pair(typed, _controller())
    take = {
        HoverAt: "go_to",
        FlyVelocity: "fly_velocity",
        FlyAttitude: "fly_attitude",
        AttitudeTo: "attitude_to",
    }[type(setpoint)]
    t = 0.0
    pair.both(take, setpoint, t)
    for k in range(warmup):  # into the references' motion
        t = k * DT_S
        pair.update(_est(t), gains)
    for pos, vel, euler, omega, on_ground, wind in estimates:
        t += dt
        pair.both(take, setpoint, t)
        pair.update(_est(t, pos, vel, euler, omega, on_ground, wind), gains, dt_s=dt)
