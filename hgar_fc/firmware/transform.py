"""Transformation sequencer: folds the arms for driving and unfolds them for flight.

Role: the fold/unfold state machine of docs/model.md 6.4 with the arm law of 6.1 (eq. 47 corrected).
It reads the arm encoders and lock switches (``ArmSample``) and commands the four rotor speeds and
lock solenoids (``TransformOutput``); the firmware runs it instead of the flight controllers.

Per moving arm (eq. 46-47, L1 not L):
    J_arm beta'' = T L1 - M_g cos(beta)
    T = (J_arm U + M_g cos(beta)) / L1,  U = beta_d'' + Kp (beta_d - beta) + Kd (beta_d' - beta')
    T in [0, T_max],  omega = sqrt(T / K_t)      (the idle floor does not apply while transforming)
The reference is the quintic of docs/model.md 5.1, 0 <-> beta_lock in ``ARM.reference_duration_s``.
Thrust cannot pull an arm down: from 90 deg gravity gives no moment and the clamped law gives
T = 0, so the arm never comes down (6.3); hence the lock at 85 deg.

Sequence (6.4). FOLD (AIR -> GROUND): stage A arms 1 and 3, then stage B arms 2 and 4, each
    SPIN_UP (hold thrust M_g cos(beta)/L1) -> UNLOCK -> MOVE (quintic) -> SEAT (|beta - target| <
    0.5 deg and |beta'| < 2 deg/s) -> LOCK (switches confirm) -> STOP -> PARK (blades, 0.5 s).
UNFOLD (GROUND -> AIR): stage A arms 2 and 4, then stage B arms 1 and 3, each
    UNPARK (0.5 s) -> SPIN_UP -> UNLOCK -> MOVE -> SEAT -> LOCK -> STOP.
Rotors of arms outside the moving stage stay stopped and their locks must stay confirmed. A stage
that exceeds ``ARM.stage_timeout_s``, a lock or unlock that never confirms, a lost lock or an
invalid encoder reading is a FAULT: rotors stopped, every lock engaged, the reason kept.
``cancel`` sends every arm back to where the run started (a moving pair reverses along a
rest-to-rest quintic from its current reference angle, so the reference never leaves the stops;
completed stages are undone in reverse order) and the run ends CANCELLED. Plans are built from
the arms' actual state, so after a fault (the unpowered arms fall back onto their stops) a new
``start`` completes whatever is left; arms resting on a stop unlocked get a lock check first.

Events (``drain_events``) are ``TransformEvent(kind, text)`` with ``TransformEventKind.PHASE`` for
progress messages and DONE, CANCELLED or FAULT for the outcome; ``status()`` is the sequencer's
part of the firmware's ``VehicleStatus``. Refusals of ``start`` and ``cancel`` are typed
``Refusal``s. Units: rad, rad/s, N, rad/s for rotor speeds, seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum, IntEnum
from typing import NamedTuple

from hgar_fc.airframe import ARM, ArmMechanism, RotorConstants
from hgar_fc.firmware.results import Refusal, RefusalCode
from hgar_fc.firmware.trajectory import (
    QUINTIC_PEAK_ACCEL,
    QUINTIC_PEAK_RATE,
    Quintic,
    Sample,
    quintic_duration,
)
from hgar_fc.firmware.types import CONFIGURATION_NAMES, Configuration
from hgar_fc.interfaces import ArmSample, Quad, QuadBool

NUM_ARMS = 4
_HALF_PI = 0.5 * math.pi
"""cos(beta) is evaluated as sin(pi/2 - beta), exactly 0 at 90 deg (no round-off thrust there)."""


class TransformPhase(IntEnum):
    """Phase of the sequence; the values are HGAR_TRANSFORM_PHASE on the wire."""

    IDLE = 0
    SPIN_UP = 1
    UNLOCK = 2
    MOVE = 3
    SEAT = 4
    LOCK = 5
    STOP = 6
    PARK = 7
    UNPARK = 8
    DONE = 9
    FAULT = 10


PHASE_NAMES: dict[TransformPhase, str] = {
    TransformPhase.IDLE: "idle",
    TransformPhase.SPIN_UP: "spin up",
    TransformPhase.UNLOCK: "unlock",
    TransformPhase.MOVE: "move",
    TransformPhase.SEAT: "seat",
    TransformPhase.LOCK: "lock",
    TransformPhase.STOP: "stop",
    TransformPhase.PARK: "park blades",
    TransformPhase.UNPARK: "unpark blades",
    TransformPhase.DONE: "done",
    TransformPhase.FAULT: "fault",
}

_P = TransformPhase
FOLD_PHASES = (_P.SPIN_UP, _P.UNLOCK, _P.MOVE, _P.SEAT, _P.LOCK, _P.STOP, _P.PARK)
UNFOLD_PHASES = (_P.UNPARK, _P.SPIN_UP, _P.UNLOCK, _P.MOVE, _P.SEAT, _P.LOCK, _P.STOP)
FOLD_STAGES: tuple[tuple[int, ...], ...] = ((0, 2), (1, 3))
"""Arm indices per stage when folding (stage A arms 1 and 3); unfolding runs them reversed."""
STAGE_LETTERS = ("A", "B")

_QUICK_PHASE_WEIGHT_S = 0.1
"""Progress weight of the phases that last a few updates (spin-up, unlock, seat, lock, stop);
the move and blade phases weigh their nominal durations, so progress tracks time."""


class TransformEventKind(Enum):
    PHASE = "phase"
    """Progress message; the run goes on."""
    DONE = "done"
    CANCELLED = "cancelled"
    FAULT = "fault"


class TransformEvent(NamedTuple):
    """A status message of the sequencer."""

    kind: TransformEventKind
    text: str


class TransformStatus(NamedTuple):
    """What the sequencer reports into the firmware's ``VehicleStatus`` (rebuilt on change)."""

    active: bool
    target: Configuration | None
    heading: Configuration | None
    phase: TransformPhase
    progress: int
    fault: str | None
    cancelling: bool

    @property
    def phase_name(self) -> str:
        return PHASE_NAMES[self.phase]


@dataclass(frozen=True, slots=True)
class TransformOutput:
    """What the sequencer commands: rotor speeds 1..4 [rad/s] and lock solenoids 1..4."""

    rotor_omega_rad_s: Quad
    arm_lock_engaged: QuadBool


REST_OUTPUT = TransformOutput((0.0, 0.0, 0.0, 0.0), (True, True, True, True))
"""Rotors stopped, every lock engaged: the output when idle, done or faulted."""


@dataclass(frozen=True, slots=True)
class ArmThrustLaw:
    """Eq. 47 (with L1) with the arm's constants bound once (``ArmMechanism`` computes them)."""

    inertia_kg_m2: float
    gravity_moment_n_m: float
    l1_m: float
    thrust_max_n: float

    @staticmethod
    def of(arm: ArmMechanism, thrust_max_n: float) -> ArmThrustLaw:
        return ArmThrustLaw(arm.inertia_kg_m2, arm.gravity_moment_n_m, arm.l1_m, thrust_max_n)

    def thrust(
        self,
        beta_d: float,
        beta_d_dot: float,
        beta_d_ddot: float,
        beta: float,
        beta_rate: float,
        kp: float,
        kd: float,
    ) -> float:
        """Rotor thrust [N] that makes the arm track the reference, clamped to [0, T_max].

        T = (J_arm U + M_g cos(beta)) / L1, U = beta_d'' + Kp (beta_d - beta) + Kd (beta_d' -
        beta'); on the reference at rest it is the hold thrust M_g cos(beta) / L1. A NaN demand
        gives 0 (no thrust) rather than propagating."""
        u = beta_d_ddot + kp * (beta_d - beta) + kd * (beta_d_dot - beta_rate)
        t = (
            self.inertia_kg_m2 * u + self.gravity_moment_n_m * math.sin(_HALF_PI - beta)
        ) / self.l1_m
        if not t > 0.0:
            return 0.0
        return self.thrust_max_n if t > self.thrust_max_n else t


_TOWARDS: dict[Configuration, Configuration] = {
    Configuration.GROUND: Configuration.TO_GROUND,
    Configuration.TO_GROUND: Configuration.TO_GROUND,
    Configuration.AIR: Configuration.TO_AIR,
    Configuration.TO_AIR: Configuration.TO_AIR,
}
"""The in-between configuration of a run heading for a configuration."""


def configuration_from_arms(
    arms: ArmSample, arm: ArmMechanism = ARM, heading: Configuration | None = None
) -> Configuration:
    """AIR when all four arms are locked at 0, GROUND when all are locked at beta_lock, else the
    in-between state: towards ``heading`` if known, otherwise TO_AIR when the arms are on
    average nearer the folded position and TO_GROUND when nearer the flight position."""
    tol = arm.seat_tolerance_rad
    lock = arm.beta_lock_rad
    angles, locked = arms.angle_rad, arms.locked
    if all(locked):
        if all(abs(b) < tol for b in angles):
            return Configuration.AIR
        if all(abs(b - lock) < tol for b in angles):
            return Configuration.GROUND
    towards = _TOWARDS.get(heading) if heading is not None else None
    if towards is not None:
        return towards
    mean = sum(angles) / NUM_ARMS
    return Configuration.TO_AIR if mean >= 0.5 * lock else Configuration.TO_GROUND


@dataclass(frozen=True, slots=True)
class _Stage:
    """One step of a plan: a set of arms moved (or checked) together."""

    label: str
    arms: tuple[int, ...]
    beta_from_rad: float
    beta_to_rad: float
    phases: tuple[TransformPhase, ...]
    powered: bool = True
    """False for a lock check of arms resting on a stop: rotors stay stopped."""

    @property
    def moves(self) -> bool:
        return TransformPhase.MOVE in self.phases


def _arm_list(arms: tuple[int, ...]) -> str:
    """Arm numbers for messages, 1-based: "arm 2" or "arms 1 and 3"."""
    numbers = " and ".join(str(i + 1) for i in arms)
    return f"arm {numbers}" if len(arms) == 1 else f"arms {numbers}"


class TransformSequencer:
    """The fold/unfold state machine; ``update`` runs in the 500 Hz loop while ``active``."""

    def __init__(self, arm: ArmMechanism, rotor: RotorConstants, kp: float, kd: float) -> None:
        self._arm = arm
        self._rotor = rotor
        self._kp = kp
        self._kd = kd
        self._law = ArmThrustLaw.of(arm, rotor.thrust_max_n)
        self._kt = rotor.k_t_n_s2
        lock = arm.beta_lock_rad
        duration = arm.reference_duration_s
        # Rate and acceleration peaks of the nominal 0 <-> beta_lock quintic: a shorter move
        # (the way back after a cancel) takes the time these limits need, never longer.
        self._move_limits = (
            QUINTIC_PEAK_RATE * lock / duration,
            QUINTIC_PEAK_ACCEL * lock / (duration * duration),
        )
        self.active = False
        self.phase = TransformPhase.IDLE
        self.stage = 0
        self.progress = 0
        self.fault: str | None = None
        self.target: Configuration | None = None
        """The configuration the current (or last) run was asked for."""
        self.heading: Configuration | None = None
        """Where the arms are going now: the target, or the start configuration after cancel."""
        self.cancelling = False
        self._plan: list[_Stage] = []
        self._done: list[_Stage] = []
        self._stage_i = 0
        self._phase_i = 0
        self._t_stage = 0.0
        self._t_phase = 0.0
        self._ticks = 0
        self._ref: Quintic | None = None
        self._locks = [True] * NUM_ARMS
        self._expect_locked = [False] * NUM_ARMS
        self._cancel_pending = False
        self._progress_base = 0.0
        self._weights: list[tuple[float, ...]] = []
        self._total_weight = 0.0
        self._events: list[TransformEvent] = []
        self._last_arms: ArmSample | None = None
        self._output = REST_OUTPUT
        self.arm_ref_rad: Quad = (0.0, 0.0, 0.0, 0.0)
        """Per arm, the angle the last update drove it to (beta_d for tracked arms, the measured
        angle for arms resting on a stop), for logs and telemetry [rad]."""
        self.arm_tracking: QuadBool = (False, False, False, False)
        """Per arm, whether the last update drove it with the eq. 47 law."""
        self._status: TransformStatus | None = None
        """Cached ``status()``; None whenever something it reports changed."""

    # ------------------------------------------------------------------ public API

    def set_gains(self, kp: float, kd: float) -> None:
        """Arm-loop gains (HGAR_ARM_KP/KD); applied from the next update."""
        self._kp = kp
        self._kd = kd

    def status(self) -> TransformStatus:
        """The sequencer's state as the firmware's ``VehicleStatus`` reports it (cached)."""
        st = self._status
        if st is None:
            st = self._status = TransformStatus(
                self.active,
                self.target,
                self.heading,
                self.phase,
                self.progress,
                self.fault,
                self.cancelling or self._cancel_pending,
            )
        return st

    @property
    def configuration(self) -> Configuration:
        """TO_GROUND/TO_AIR while running, else the configuration the last arm sample shows."""
        if self.active:
            return (
                Configuration.TO_GROUND
                if self.heading is Configuration.GROUND
                else Configuration.TO_AIR
            )
        if self._last_arms is None:
            return Configuration.GROUND
        return self.configuration_from_arms(self._last_arms)

    def configuration_from_arms(self, arms: ArmSample) -> Configuration:
        """``configuration_from_arms`` for this airframe's arm; after a fault the in-between
        state points to where the failed run was going."""
        heading = self.heading if self.phase is TransformPhase.FAULT else None
        return configuration_from_arms(arms, self._arm, heading)

    def drain_events(self) -> list[TransformEvent]:
        """Events since the last call (an empty list, not a new one, when there are none)."""
        events = self._events
        if events:
            self._events = []
        return events

    def start(self, target: Configuration, t_s: float, arms: ArmSample) -> Refusal | None:
        """Begin folding (target GROUND) or unfolding (AIR); returns why not, or None."""
        if self.active:
            return Refusal(RefusalCode.TRANSFORM_RUNNING, "a transformation is already running")
        if target not in (Configuration.GROUND, Configuration.AIR):
            name = CONFIGURATION_NAMES.get(target, str(target))
            return Refusal(
                RefusalCode.INVALID_TARGET,
                f"target must be the ground or air configuration, not {name}",
            )
        bad = _invalid_reading(arms)
        if bad is not None:
            return Refusal(RefusalCode.ENCODER_INVALID, bad)
        plan = self._build_plan(target, arms)
        if isinstance(plan, Refusal):
            return plan
        self._status = None
        self._last_arms = arms
        self.target = self.heading = target
        self.fault = None
        self.cancelling = False
        self._cancel_pending = False
        self.stage = 0
        self.progress = 0
        self._progress_base = 0.0
        self._plan, self._done = plan, []
        self._set_weights()
        self._locks = [True] * NUM_ARMS
        self._expect_locked = list(arms.locked)
        name = CONFIGURATION_NAMES[target]
        verb = "folding" if target is Configuration.GROUND else "unfolding"
        self._emit(TransformEventKind.PHASE, f"Transform: {verb} for the {name} configuration")
        if not plan:
            self._finish()
            return None
        self.active = True
        self._enter_stage(0, t_s)
        return None

    def cancel(self, t_s: float) -> Refusal | None:
        """Return every arm to where the run started; the run then ends CANCELLED."""
        if not self.active:
            return Refusal(RefusalCode.NOT_TRANSFORMING, "no transformation running")
        if self.cancelling or self._cancel_pending:
            return Refusal(RefusalCode.ALREADY_CANCELLING, "already cancelling")
        self._status = None
        origin = Configuration.AIR if self.target is Configuration.GROUND else Configuration.GROUND
        self.heading = origin
        self._progress_base = float(self.progress)
        self._emit(
            TransformEventKind.PHASE,
            f"Transform: cancelling, back to {CONFIGURATION_NAMES[origin]}",
        )
        stage = self._plan[self._stage_i]
        phase = self.phase
        if not stage.moves or phase in (_P.LOCK, _P.STOP, _P.PARK):
            # Let the pair finish seating, locking or parking, then undo from there.
            self._cancel_pending = True
            return None
        self.cancelling = True
        back_to_fold = stage.beta_from_rad > stage.beta_to_rad  # this stage was unfolding
        park = (_P.PARK,) if back_to_fold else ()
        label = f"undo {stage.label}"
        if phase in (_P.UNPARK, _P.SPIN_UP):
            current = _Stage(
                label, stage.arms, stage.beta_from_rad, stage.beta_from_rad, (_P.STOP, *park)
            )
        else:
            beta_d = self._reference(stage, t_s)[0]
            current = _Stage(
                label,
                stage.arms,
                beta_d,
                stage.beta_from_rad,
                (_P.MOVE, _P.SEAT, _P.LOCK, _P.STOP, *park),
            )
        self._replan([current, *self._undo_done()], t_s)
        return None

    def abort(self, reason: str) -> None:
        """Stop at once (e.g. disarmed): a FAULT with ``reason``; nothing if not running."""
        if self.active:
            self._fail(f"aborted, {reason}")

    def update(self, t_s: float, arms: ArmSample) -> TransformOutput:
        """One 500 Hz step: check the current phase against the arm sample, then command."""
        self._last_arms = arms
        if not self.active:
            self._output = REST_OUTPUT
            return REST_OUTPUT
        bad = _invalid_reading(arms)
        if bad is not None:
            return self._fail(bad)
        stage = self._plan[self._stage_i]
        locked = arms.locked
        for i in range(NUM_ARMS):
            if self._expect_locked[i] and not locked[i] and i not in stage.arms:
                return self._fail(f"arm {i + 1} lock lost")
        if t_s - self._t_stage > self._arm.stage_timeout_s:
            return self._fail(self._timeout_reason(stage, arms))
        if self._phase_complete(stage, t_s, arms):
            self._advance(t_s)
            if not self.active:
                return self._output
            stage = self._plan[self._stage_i]
        self._output = self._command(stage, t_s, arms)
        self._ticks += 1
        self._update_progress(t_s)
        return self._output

    # ------------------------------------------------------------------ planning

    def _build_plan(self, target: Configuration, arms: ArmSample) -> list[_Stage] | Refusal:
        arm = self._arm
        lock, tol, rate_tol = arm.beta_lock_rad, arm.seat_tolerance_rad, arm.seat_rate_rad_s
        fold = target is Configuration.GROUND
        goal, origin = (lock, 0.0) if fold else (0.0, lock)
        at_goal = []
        for i in range(NUM_ARMS):
            beta, rate = arms.angle_rad[i], arms.rate_rad_s[i]
            near_goal, near_origin = abs(beta - goal) <= tol, abs(beta - origin) <= tol
            if not (near_goal or near_origin) or abs(rate) > rate_tol:
                return Refusal(
                    RefusalCode.ARM_NOT_ON_A_STOP,
                    f"arm {i + 1} is not resting on a stop ({math.degrees(beta):.1f} deg)",
                )
            at_goal.append(near_goal)
        plan: list[_Stage] = []
        unlocked = tuple(i for i in range(NUM_ARMS) if not arms.locked[i])
        if unlocked:
            plan.append(_Stage("lock check", unlocked, 0.0, 0.0, (_P.LOCK,), powered=False))
        stages = FOLD_STAGES if fold else tuple(reversed(FOLD_STAGES))
        phases = FOLD_PHASES if fold else UNFOLD_PHASES
        for letter, pair in zip(STAGE_LETTERS, stages, strict=True):
            flags = {at_goal[i] for i in pair}
            if len(flags) > 1:
                return Refusal(
                    RefusalCode.ARM_PAIR_SPLIT,
                    f"{_arm_list(pair)} are on different stops; they move as a pair",
                )
            if flags == {False}:  # a pair already at the goal keeps its letter but is skipped
                plan.append(_Stage(f"stage {letter}", pair, origin, goal, phases))
        return plan

    def _undo_done(self) -> list[_Stage]:
        """Stages that reverse every completed move, last first."""
        undo = []
        for s in reversed(self._done):
            if not s.moves:
                continue
            folding_back = s.beta_to_rad < s.beta_from_rad  # undo an unfold by folding
            undo.append(
                _Stage(
                    f"undo {s.label}",
                    s.arms,
                    s.beta_to_rad,
                    s.beta_from_rad,
                    FOLD_PHASES if folding_back else UNFOLD_PHASES,
                )
            )
        return undo

    def _replan(self, plan: list[_Stage], t_s: float) -> None:
        self._plan, self._done = plan, []
        self._set_weights()
        if not plan:
            self._finish()
            return
        self._enter_stage(0, t_s)

    # ------------------------------------------------------------------ phase machine

    def _enter_stage(self, index: int, t_s: float) -> None:
        self._stage_i = index
        self._phase_i = 0
        self._t_stage = t_s
        self.stage += 1
        self._enter_phase(t_s)

    def _enter_phase(self, t_s: float) -> None:
        stage = self._plan[self._stage_i]
        phase = stage.phases[self._phase_i]
        self.phase = phase
        self._status = None
        self._t_phase = t_s
        self._ticks = 0
        if phase is _P.UNLOCK:
            for i in stage.arms:
                self._locks[i] = False
                self._expect_locked[i] = False
        elif phase is _P.LOCK:
            for i in stage.arms:
                self._locks[i] = True
        elif phase is _P.MOVE:
            a, b = stage.beta_from_rad, stage.beta_to_rad
            rate, accel = self._move_limits
            self._ref = Quintic(a, b, t_s, quintic_duration(b - a, rate, accel))
        self._emit(TransformEventKind.PHASE, f"Transform: {stage.label} {PHASE_NAMES[phase]}")

    def _advance(self, t_s: float) -> None:
        stage = self._plan[self._stage_i]
        if stage.phases[self._phase_i] is _P.LOCK:
            for i in stage.arms:
                self._expect_locked[i] = True
        self._phase_i += 1
        if self._phase_i < len(stage.phases):
            self._enter_phase(t_s)
            return
        self._done.append(stage)
        if self._cancel_pending:
            self._cancel_pending = False
            self.cancelling = True
            self._replan(self._undo_done(), t_s)
            return
        if self._stage_i + 1 < len(self._plan):
            self._enter_stage(self._stage_i + 1, t_s)
        else:
            self._finish()

    def _phase_complete(self, stage: _Stage, t_s: float, arms: ArmSample) -> bool:
        phase = self.phase
        if phase is _P.MOVE:
            return self._ref is not None and t_s >= self._ref.end_s
        if phase in (_P.PARK, _P.UNPARK):
            return t_s - self._t_phase >= self._arm.blade_park_s
        if self._ticks < 1:  # the phase's command has not gone out yet
            return False
        if phase is _P.UNLOCK:
            return not any(arms.locked[i] for i in stage.arms)
        if phase is _P.LOCK:
            return all(arms.locked[i] for i in stage.arms)
        if phase is _P.SEAT:
            tol, rate_tol = self._arm.seat_tolerance_rad, self._arm.seat_rate_rad_s
            goal = stage.beta_to_rad
            return all(
                abs(arms.angle_rad[i] - goal) < tol and abs(arms.rate_rad_s[i]) < rate_tol
                for i in stage.arms
            )
        return True  # SPIN_UP and STOP: one update with the command out

    def _reference(self, stage: _Stage, t_s: float) -> Sample:
        """(beta_d, beta_d', beta_d'') of the stage's arms now."""
        phase = self.phase
        if phase is _P.MOVE and self._ref is not None:
            return self._ref.sample(t_s)
        if phase in (_P.SEAT, _P.LOCK):
            return (stage.beta_to_rad, 0.0, 0.0)
        return (stage.beta_from_rad, 0.0, 0.0)

    def _command(self, stage: _Stage, t_s: float, arms: ArmSample) -> TransformOutput:
        phase = self.phase
        omega = [0.0] * NUM_ARMS
        ref = list(arms.angle_rad)
        tracked = [False] * NUM_ARMS
        if stage.powered and phase in (_P.SPIN_UP, _P.UNLOCK, _P.MOVE, _P.SEAT, _P.LOCK):
            law, kt, kp, kd = self._law, self._kt, self._kp, self._kd
            if phase is _P.SPIN_UP:
                # Still locked: the hold thrust of the start angle (the law on its reference at
                # rest), so the pins carry no load when they retract.
                b = stage.beta_from_rad
                w = math.sqrt(law.thrust(b, 0.0, 0.0, b, 0.0, kp, kd) / kt)
                for i in stage.arms:
                    omega[i] = w
            else:
                ref_q, ref_rate, ref_accel = self._reference(stage, t_s)
                for i in stage.arms:
                    thrust = law.thrust(
                        ref_q, ref_rate, ref_accel, arms.angle_rad[i], arms.rate_rad_s[i], kp, kd
                    )
                    omega[i] = math.sqrt(thrust / kt)
                    tracked[i] = True
                    ref[i] = ref_q
        self.arm_ref_rad = (ref[0], ref[1], ref[2], ref[3])
        self.arm_tracking = (tracked[0], tracked[1], tracked[2], tracked[3])
        locks = self._locks
        return TransformOutput(
            (omega[0], omega[1], omega[2], omega[3]), (locks[0], locks[1], locks[2], locks[3])
        )

    def _timeout_reason(self, stage: _Stage, arms: ArmSample) -> str:
        phase = self.phase
        label = stage.label
        if phase is _P.UNLOCK:
            stuck = [i for i in stage.arms if arms.locked[i]]
            return f"{label}: unlock not confirmed, {_arm_list(tuple(stuck))}"
        if phase is _P.LOCK:
            open_ = [i for i in stage.arms if not arms.locked[i]]
            return f"{label}: lock not confirmed, {_arm_list(tuple(open_))}"
        if phase is _P.SEAT:
            goal = stage.beta_to_rad
            worst = max(stage.arms, key=lambda i: abs(arms.angle_rad[i] - goal))
            deg = math.degrees(arms.angle_rad[worst])
            return f"{label}: arm {worst + 1} not seated ({deg:.1f} deg)"
        return f"{label}: {PHASE_NAMES[phase]} timed out"

    # ------------------------------------------------------------------ endings

    def _fail(self, reason: str) -> TransformOutput:
        self._status = None
        self.active = False
        self.cancelling = False
        self._cancel_pending = False
        self.phase = TransformPhase.FAULT
        self.fault = reason
        self.arm_tracking = (False, False, False, False)
        self._locks = [True] * NUM_ARMS
        self._output = REST_OUTPUT
        self._emit(TransformEventKind.FAULT, f"Transform failed: {reason}")
        return REST_OUTPUT

    def _finish(self) -> None:
        self._status = None
        self.active = False
        self.arm_tracking = (False, False, False, False)
        self._locks = [True] * NUM_ARMS
        self._output = REST_OUTPUT
        self.progress = 100
        reached = None if self._last_arms is None else self.configuration_from_arms(self._last_arms)
        if reached in (Configuration.AIR, Configuration.GROUND):
            where = f"{CONFIGURATION_NAMES[reached]} configuration"
        else:  # a run that started between configurations ends where it started
            where = "start position"
        if self.cancelling:
            self.cancelling = False
            self.phase = TransformPhase.IDLE
            self._emit(TransformEventKind.CANCELLED, f"Transform cancelled: back in {where}")
        else:
            self.phase = TransformPhase.DONE
            self._emit(TransformEventKind.DONE, f"Transform done: {where}")

    def _emit(self, kind: TransformEventKind, text: str) -> None:
        self._events.append(TransformEvent(kind, text))

    # ------------------------------------------------------------------ progress

    def _phase_weight(self, phase: TransformPhase) -> float:
        if phase is _P.MOVE:
            return self._arm.reference_duration_s
        if phase in (_P.PARK, _P.UNPARK):
            return self._arm.blade_park_s
        return _QUICK_PHASE_WEIGHT_S

    def _set_weights(self) -> None:
        self._weights = [tuple(self._phase_weight(p) for p in s.phases) for s in self._plan]
        self._total_weight = sum(sum(w) for w in self._weights)

    def _update_progress(self, t_s: float) -> None:
        weights = self._weights
        done = sum(sum(w) for w in weights[: self._stage_i])
        current = weights[self._stage_i]
        done += sum(current[: self._phase_i])
        total = self._total_weight
        phase = self.phase
        if phase is _P.MOVE and self._ref is not None and self._ref.duration_s > 0.0:
            frac = (t_s - self._t_phase) / self._ref.duration_s
        elif phase in (_P.PARK, _P.UNPARK):
            frac = (t_s - self._t_phase) / self._arm.blade_park_s
        else:
            frac = 0.0
        done += current[self._phase_i] * min(max(frac, 0.0), 1.0)
        base = self._progress_base
        value = int(base + (100.0 - base) * done / total) if total > 0.0 else 0
        value = min(value, 99)
        if value > self.progress:
            self.progress = value
            self._status = None


def _invalid_reading(arms: ArmSample) -> str | None:
    for i in range(NUM_ARMS):
        if not (math.isfinite(arms.angle_rad[i]) and math.isfinite(arms.rate_rad_s[i])):
            return f"arm {i + 1} encoder reading invalid"
    return None
