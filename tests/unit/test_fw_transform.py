"""The fold/unfold sequencer of firmware/transform.py (docs/model.md 6.1-6.4), closed around a tiny
arm model written here: eq. 46 integrated with 0.2 ms steps, inelastic stops at 0 and beta_lock,
and lock pins that hold (and report locked) only when engaged and seated within the tolerance."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hgar_fc.airframe import ARM, DEFAULT, PAPER, TABLE_I_ROTOR
from hgar_fc.firmware.results import Refusal, RefusalCode
from hgar_fc.firmware.trajectory import Quintic
from hgar_fc.firmware.transform import (
    REST_OUTPUT,
    ArmThrustLaw,
    TransformEventKind,
    TransformPhase,
    TransformSequencer,
    configuration_from_arms,
)
from hgar_fc.firmware.types import Configuration
from hgar_fc.interfaces import ArmSample

LOCK = ARM.beta_lock_rad
TOL = ARM.seat_tolerance_rad
KT = TABLE_I_ROTOR.k_t_n_s2
DT = 0.002
SUBSTEPS = 10
P = TransformPhase


@dataclass
class TinyArms:
    """Four arms of eq. 46 with stops and lock pins; faults can be injected per arm."""

    beta: list[float]
    rate: list[float] = field(default_factory=lambda: [0.0] * 4)
    pin: list[bool] = field(default_factory=lambda: [True] * 4)
    pin_stuck: set[int] = field(default_factory=set)  # the pin never retracts
    switch_dead: set[int] = field(default_factory=set)  # the lock switch never reports locked
    ceiling_rad: float = LOCK  # an obstruction below the upper stop

    def seated(self, i: int) -> bool:
        b = self.beta[i]
        return abs(b) <= TOL or abs(b - LOCK) <= TOL

    def held(self, i: int) -> bool:
        return self.pin[i] and self.seated(i)

    def sample(self) -> ArmSample:
        locked = tuple(self.held(i) and i not in self.switch_dead for i in range(4))
        return ArmSample(tuple(self.beta), tuple(self.rate), locked)  # type: ignore[arg-type]

    def step(self, omegas, pins) -> None:
        j, mg, l1 = ARM.inertia_kg_m2, ARM.gravity_moment_n_m, ARM.l1_m
        h = DT / SUBSTEPS
        for i in range(4):
            self.pin[i] = pins[i] or i in self.pin_stuck
            thrust = KT * omegas[i] ** 2
            for _ in range(SUBSTEPS):
                if self.held(i):
                    self.rate[i] = 0.0
                    break
                self.rate[i] += h * (thrust * l1 - mg * math.cos(self.beta[i])) / j
                self.beta[i] += h * self.rate[i]
                if self.beta[i] < 0.0:
                    self.beta[i], self.rate[i] = 0.0, max(self.rate[i], 0.0)
                elif self.beta[i] > self.ceiling_rad:
                    self.beta[i], self.rate[i] = self.ceiling_rad, min(self.rate[i], 0.0)


@dataclass
class Run:
    seq: TransformSequencer
    arms: TinyArms
    t_s: float = 0.0
    log: list[tuple] = field(default_factory=list)  # (t, phase, progress, betas, out, ref)
    events: list = field(default_factory=list)

    def until_idle(self, limit_s: float = 15.0, cancel_at: float | None = None) -> Run:
        while self.seq.active and self.t_s < limit_s:
            self.t_s += DT
            if cancel_at is not None and self.t_s >= cancel_at:
                assert self.seq.cancel(self.t_s) is None
                cancel_at = None
            betas = tuple(self.arms.beta)
            out = self.seq.update(self.t_s, self.arms.sample())
            ref = (self.seq.arm_ref_rad, self.seq.arm_tracking)
            self.log.append((self.t_s, self.seq.phase, self.seq.progress, betas, out, ref))
            self.arms.step(out.rotor_omega_rad_s, out.arm_lock_engaged)
        self.events += self.seq.drain_events()
        return self

    def max_tracking_error(self) -> float:
        """Largest |beta - beta_d| over the arms the law drives (move, seat and lock)."""
        err = 0.0
        for _, _, _, betas, _, (ref, tracked) in self.log:
            for i in range(4):
                if tracked[i]:
                    err = max(err, abs(betas[i] - ref[i]))
        return err

    def max_thrust(self) -> float:
        return max(KT * w * w for *_, out, _ in self.log for w in out.rotor_omega_rad_s)


def _start(target: Configuration, beta0: float, gains=DEFAULT.gains.arm, **faults) -> Run:
    arms = TinyArms([beta0] * 4, **faults)
    seq = TransformSequencer(ARM, TABLE_I_ROTOR, gains.kp, gains.kd)
    assert seq.start(target, 0.0, arms.sample()) is None
    return Run(seq, arms)


@pytest.fixture(scope="module")
def fold() -> Run:
    return _start(Configuration.GROUND, 0.0).until_idle()


@pytest.fixture(scope="module")
def unfold() -> Run:
    return _start(Configuration.AIR, LOCK).until_idle()


STAGE = ("spin up", "unlock", "move", "seat", "lock", "stop")


def test_fold_ends_in_ground_configuration_with_every_lock(fold: Run) -> None:
    seq, arms = fold.seq, fold.arms
    assert seq.phase is P.DONE and not seq.active and seq.fault is None
    sample = arms.sample()
    assert all(sample.locked)
    assert all(abs(b - LOCK) < TOL for b in sample.angle_rad)
    assert configuration_from_arms(sample) is Configuration.GROUND
    assert seq.configuration is Configuration.GROUND
    assert fold.events[-1].kind == TransformEventKind.DONE
    assert fold.log[-1][4] == REST_OUTPUT


def test_fold_phase_order(fold: Run) -> None:
    texts = [e.text for e in fold.events if e.kind == TransformEventKind.PHASE]
    expected = [f"Transform: stage {s} {p}" for s in "AB" for p in (*STAGE, "park blades")]
    assert texts[1:] == expected
    phases = [k for k, _ in itertools.groupby(entry[1] for entry in fold.log)]
    assert phases == [*FOLD_ORDER, *FOLD_ORDER, P.DONE]


FOLD_ORDER = [P.SPIN_UP, P.UNLOCK, P.MOVE, P.SEAT, P.LOCK, P.STOP, P.PARK]


def test_unfold_phase_order_and_result(unfold: Run) -> None:
    texts = [e.text for e in unfold.events if e.kind == TransformEventKind.PHASE]
    expected = [f"Transform: stage {s} {p}" for s in "AB" for p in ("unpark blades", *STAGE)]
    assert texts[1:] == expected
    sample = unfold.arms.sample()
    assert all(sample.locked) and all(abs(b) < TOL for b in sample.angle_rad)
    assert configuration_from_arms(sample) is Configuration.AIR
    assert unfold.events[-1].kind == TransformEventKind.DONE


def test_fold_stages_move_arms_1_3_then_2_4_with_the_others_stopped(fold: Run) -> None:
    for *_, out, _ in fold.log:
        spinning = {i for i, w in enumerate(out.rotor_omega_rad_s) if w > 0.0}
        assert spinning in (set(), {0, 2}, {1, 3})
    first_b = next(k for k, e in enumerate(fold.log) if e[4].rotor_omega_rad_s[1] > 0.0)
    assert all(abs(b - LOCK) < TOL for b in (fold.log[first_b][3][0], fold.log[first_b][3][2]))


def test_the_law_drives_only_the_moving_pair(fold: Run) -> None:
    tracked = {entry[5][1] for entry in fold.log if entry[1] is P.MOVE}
    assert tracked == {(True, False, True, False), (False, True, False, True)}
    for _, phase, _, betas, _, (ref, flags) in fold.log:
        if phase in (P.SPIN_UP, P.STOP, P.PARK):
            assert not any(flags)
        for i in range(4):
            if not flags[i]:
                assert ref[i] == betas[i]


def test_unfold_moves_arms_2_4_first(unfold: Run) -> None:
    first = next(e for e in unfold.log if any(w > 0.0 for w in e[4].rotor_omega_rad_s))
    assert [w > 0.0 for w in first[4].rotor_omega_rad_s] == [False, True, False, True]


@pytest.mark.parametrize("which", ["fold", "unfold"])
def test_tracking_error_and_thrust_with_default_gains(which: str, request) -> None:
    run: Run = request.getfixturevalue(which)
    assert math.degrees(run.max_tracking_error()) <= 0.1
    assert run.max_thrust() == pytest.approx(2.11, abs=0.01)  # docs/model.md 8: max T = 2.11 N


def test_paper_gains_also_track_an_exact_model() -> None:
    run = _start(Configuration.GROUND, 0.0, PAPER.gains.arm).until_idle()
    assert run.seq.phase is P.DONE
    assert math.degrees(run.max_tracking_error()) <= 0.08  # docs/model.md 8: 0.06 deg


@pytest.mark.parametrize("which", ["fold", "unfold"])
def test_progress_is_monotone_from_0_to_100(which: str, request) -> None:
    run: Run = request.getfixturevalue(which)
    progress = [entry[2] for entry in run.log]
    assert all(b >= a for a, b in itertools.pairwise(progress))
    assert progress[0] <= 1 and progress[-1] == 100
    assert all(p < 100 for p in progress[:-1])
    assert 40 <= progress[len(progress) // 2] <= 60  # tracks time, not phase count


def test_spin_up_uses_the_hold_thrust() -> None:
    run = _start(Configuration.GROUND, 0.0)
    out = run.seq.update(DT, run.arms.sample())
    assert run.seq.phase is P.SPIN_UP
    hold = ARM.gravity_moment_n_m / ARM.l1_m
    assert KT * out.rotor_omega_rad_s[0] ** 2 == pytest.approx(hold)
    assert out.rotor_omega_rad_s[1] == 0.0 and all(out.arm_lock_engaged)
    run = _start(Configuration.AIR, LOCK)
    run.until_idle(limit_s=ARM.blade_park_s + 2 * DT)
    out = run.log[-1][4]
    assert KT * out.rotor_omega_rad_s[1] ** 2 == pytest.approx(hold * math.cos(LOCK))  # 0.17 N


def _assert_fault(run: Run, words: str) -> None:
    seq = run.seq
    assert seq.phase is P.FAULT and not seq.active
    assert seq.fault is not None and words in seq.fault
    assert run.log[-1][4] == REST_OUTPUT  # rotors stopped, every lock engaged
    assert run.events[-1].kind == TransformEventKind.FAULT and words in run.events[-1].text


def test_unlock_that_never_confirms_times_out() -> None:
    run = _start(Configuration.GROUND, 0.0, pin_stuck={2}).until_idle()
    _assert_fault(run, "stage A: unlock not confirmed, arm 3")
    assert run.log[-1][0] == pytest.approx(ARM.stage_timeout_s, abs=2 * DT)


def test_arm_that_cannot_seat_times_out_with_rotors_stopped() -> None:
    run = _start(Configuration.GROUND, 0.0, ceiling_rad=math.radians(60.0)).until_idle()
    _assert_fault(run, "not seated (60.0 deg)")
    assert run.log[-2][4].rotor_omega_rad_s[0] > 0.0  # it was still trying one update before


def test_lock_that_never_confirms_is_a_fault() -> None:
    run = _start(Configuration.GROUND, 0.0).until_idle(limit_s=3.0)
    assert run.seq.phase is P.MOVE and run.seq.stage == 2
    run.arms.switch_dead.add(3)  # arm 4's switch fails while it moves
    run.until_idle()
    _assert_fault(run, "stage B: lock not confirmed, arm 4")


def test_a_dead_lock_switch_at_start_fails_the_lock_check() -> None:
    run = _start(Configuration.GROUND, 0.0, switch_dead={3}).until_idle()
    _assert_fault(run, "lock check: lock not confirmed, arm 4")
    assert all(w == 0.0 for entry in run.log for w in entry[4].rotor_omega_rad_s)


def test_lost_lock_on_a_resting_arm_is_a_fault() -> None:
    run = _start(Configuration.GROUND, 0.0).until_idle(limit_s=1.0)
    run.arms.switch_dead.add(1)  # arm 2 waits for stage B; its switch drops out
    run.until_idle()
    _assert_fault(run, "arm 2 lock lost")


def test_invalid_encoder_reading_is_a_fault() -> None:
    run = _start(Configuration.GROUND, 0.0).until_idle(limit_s=1.0)
    run.arms.rate[0] = math.nan
    run.until_idle()
    _assert_fault(run, "arm 1 encoder reading invalid")


@pytest.mark.parametrize("cancel_at", [0.001, 1.0, 2.4, 3.9, 4.4])
def test_cancel_mid_fold_returns_to_air(cancel_at: float) -> None:
    """Spin-up of stage A, its move, its park, stage B's move, stage B seating."""
    run = _start(Configuration.GROUND, 0.0).until_idle(limit_s=20.0, cancel_at=cancel_at)
    seq = run.seq
    assert not seq.active and seq.fault is None
    assert run.events[-1].kind == TransformEventKind.CANCELLED
    sample = run.arms.sample()
    assert all(sample.locked) and all(abs(b) < TOL for b in sample.angle_rad)
    assert seq.configuration is Configuration.AIR
    progress = [entry[2] for entry in run.log]
    assert all(b >= a for a, b in itertools.pairwise(progress)) and progress[-1] == 100
    assert all(0.0 <= b <= LOCK for entry in run.log for b in entry[3])


def test_cancel_mid_unfold_returns_to_ground() -> None:
    run = _start(Configuration.AIR, LOCK).until_idle(limit_s=20.0, cancel_at=3.8)
    assert run.events[-1].kind == TransformEventKind.CANCELLED
    sample = run.arms.sample()
    assert all(sample.locked) and all(abs(b - LOCK) < TOL for b in sample.angle_rad)
    assert "Transform: undo stage A park blades" in [e.text for e in run.events]


def test_cancel_refusals() -> None:
    seq = TransformSequencer(ARM, TABLE_I_ROTOR, 100.0, 20.0)
    assert seq.cancel(0.0) == Refusal(RefusalCode.NOT_TRANSFORMING, "no transformation running")
    run = _start(Configuration.GROUND, 0.0).until_idle(limit_s=1.0)
    assert run.seq.cancel(run.t_s) is None
    assert run.seq.cancel(run.t_s) == Refusal(RefusalCode.ALREADY_CANCELLING, "already cancelling")


def test_restart_after_a_fault_finishes_what_is_left() -> None:
    run = _start(Configuration.GROUND, 0.0).until_idle(limit_s=3.5)
    assert run.seq.phase is P.MOVE and run.seq.stage == 2
    run.seq.abort("disarmed")
    run.events += run.seq.drain_events()
    assert run.seq.phase is P.FAULT
    # Unpowered, stage B's arms fall back to the 0 stop; stage A's stay locked at 85 deg.
    for _ in range(1500):
        run.arms.step((0.0, 0.0, 0.0, 0.0), REST_OUTPUT.arm_lock_engaged)
    sample = run.arms.sample()
    assert run.seq.configuration_from_arms(sample) is Configuration.TO_GROUND
    assert run.seq.start(Configuration.GROUND, run.t_s, sample) is None
    run.until_idle(limit_s=run.t_s + 10.0)
    assert run.seq.phase is P.DONE and run.seq.fault is None
    texts = [e.text for e in run.events]
    later = texts[next(k for k, t in enumerate(texts) if t.startswith("Transform failed")) :]
    assert "Transform: stage B move" in later
    assert not any("stage A" in t for t in later)
    assert configuration_from_arms(run.arms.sample()) is Configuration.GROUND


def test_abort_is_a_fault_with_the_reason() -> None:
    run = _start(Configuration.GROUND, 0.0).until_idle(limit_s=1.0)
    run.seq.abort("disarmed during transformation")
    run.events += run.seq.drain_events()
    assert run.seq.phase is P.FAULT and "disarmed" in (run.seq.fault or "")
    assert run.seq.update(run.t_s + DT, run.arms.sample()) == REST_OUTPUT


def test_start_refusals_carry_reasons() -> None:
    seq = TransformSequencer(ARM, TABLE_I_ROTOR, 100.0, 20.0)
    resting = TinyArms([0.0] * 4).sample()

    def refusal(target: Configuration, sample: ArmSample) -> tuple[RefusalCode, str]:
        r = seq.start(target, 0.0, sample)
        assert r is not None
        return r.code, r.text

    code, text = refusal(Configuration.TO_AIR, resting)
    assert code is RefusalCode.INVALID_TARGET and "ground or air" in text
    between = TinyArms([0.0, 0.5, 0.0, 0.0]).sample()
    assert refusal(Configuration.GROUND, between) == (
        RefusalCode.ARM_NOT_ON_A_STOP,
        "arm 2 is not resting on a stop (28.6 deg)",
    )
    split = TinyArms([0.0, 0.0, LOCK, 0.0]).sample()
    code, text = refusal(Configuration.GROUND, split)
    assert code is RefusalCode.ARM_PAIR_SPLIT and "arms 1 and 3 are on different stops" in text
    nan = ArmSample((math.nan, 0.0, 0.0, 0.0), (0.0,) * 4, (True,) * 4)
    assert refusal(Configuration.GROUND, nan) == (
        RefusalCode.ENCODER_INVALID,
        "arm 1 encoder reading invalid",
    )
    assert not seq.active
    assert seq.start(Configuration.GROUND, 0.0, resting) is None
    assert refusal(Configuration.GROUND, resting) == (
        RefusalCode.TRANSFORM_RUNNING,
        "a transformation is already running",
    )


def test_start_in_the_target_configuration_is_done_at_once() -> None:
    seq = TransformSequencer(ARM, TABLE_I_ROTOR, 100.0, 20.0)
    assert seq.start(Configuration.AIR, 0.0, TinyArms([0.0] * 4).sample()) is None
    assert not seq.active and seq.phase is P.DONE and seq.progress == 100
    assert seq.drain_events()[-1].kind == TransformEventKind.DONE


def test_unlocked_resting_arms_get_a_lock_check_first() -> None:
    arms = TinyArms([0.0] * 4)
    arms.pin = [True, False, True, True]
    seq = TransformSequencer(ARM, TABLE_I_ROTOR, 100.0, 20.0)
    assert seq.start(Configuration.GROUND, 0.0, arms.sample()) is None
    run = Run(seq, arms).until_idle()
    texts = [e.text for e in run.events]
    assert texts[1] == "Transform: lock check lock"
    assert run.seq.phase is P.DONE


@pytest.mark.parametrize(
    ("angles", "locked", "expected"),
    [
        ((0.0,) * 4, (True,) * 4, Configuration.AIR),
        ((LOCK,) * 4, (True,) * 4, Configuration.GROUND),
        ((0.001, 0.0, LOCK - 0.001, 0.0), (True,) * 4, Configuration.TO_GROUND),
        ((LOCK, 0.0, LOCK, LOCK), (True,) * 4, Configuration.TO_AIR),
        ((0.0,) * 4, (True, True, False, True), Configuration.TO_GROUND),
        ((LOCK,) * 4, (True, False, True, True), Configuration.TO_AIR),
    ],
)
def test_configuration_from_arms(angles, locked, expected) -> None:
    assert configuration_from_arms(ArmSample(angles, (0.0,) * 4, locked)) is expected


def test_configuration_from_arms_follows_a_known_heading() -> None:
    sample = ArmSample((LOCK, 0.0, LOCK, 0.0), (0.0,) * 4, (True,) * 4)
    assert configuration_from_arms(sample, heading=Configuration.GROUND) is Configuration.TO_GROUND
    assert configuration_from_arms(sample, heading=Configuration.AIR) is Configuration.TO_AIR


T_MAX = TABLE_I_ROTOR.thrust_max_n
LAW = ArmThrustLaw.of(ARM, T_MAX)


@given(
    st.floats(-1, 3),
    st.floats(-3, 3),
    st.floats(-50, 50),
    st.floats(-1, 3),
    st.floats(-3, 3),
    st.floats(0, 1000),
    st.floats(0, 100),
)
def test_arm_thrust_is_within_zero_and_t_max(b_d, b_d_dot, b_d_ddot, beta, rate, kp, kd) -> None:
    t = LAW.thrust(b_d, b_d_dot, b_d_ddot, beta, rate, kp, kd)
    assert 0.0 <= t <= T_MAX


@given(st.floats(0.0, math.radians(85.0)))
def test_arm_thrust_on_the_reference_at_rest_is_the_hold_thrust(beta: float) -> None:
    t = LAW.thrust(beta, 0.0, 0.0, beta, 0.0, 100.0, 20.0)
    assert t == pytest.approx(ARM.hold_thrust_n(beta), abs=1e-12)
    assert LAW.thrust(math.nan, 0.0, 0.0, beta, 0.0, 100.0, 20.0) == 0.0


@settings(max_examples=25)
@given(st.floats(0.5, 5.0), st.floats(0.0, math.radians(80.0)), st.sampled_from([PAPER, DEFAULT]))
def test_from_90_deg_the_arm_never_comes_down(duration, target, preset) -> None:
    """docs/model.md 6.3: the law asks for T <= 0 all the way, clamps to 0, and gravity gives no
    moment at 90 deg, so the integrated arm stays at (or above) 90 deg."""
    kp, kd = preset.gains.arm.kp, preset.gains.arm.kd
    ref = Quintic(math.pi / 2, target, 0.0, duration)
    beta, rate = math.pi / 2, 0.0
    j, mg, l1 = ARM.inertia_kg_m2, ARM.gravity_moment_n_m, ARM.l1_m
    t = 0.0
    while t < duration + 0.5:
        b_d, b_d_dot, b_d_ddot = ref.sample(t)
        thrust = LAW.thrust(b_d, b_d_dot, b_d_ddot, beta, rate, kp, kd)
        assert thrust == 0.0
        for _ in range(SUBSTEPS):
            rate += DT / SUBSTEPS * (thrust * l1 - mg * math.sin(math.pi / 2 - beta)) / j
            beta += DT / SUBSTEPS * rate
        assert beta >= math.pi / 2
        t += DT
