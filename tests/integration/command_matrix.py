"""The wrong-state matrix: every command in every vehicle state, with its expected answer.

Role: issue 10 item 2, the single table that ``test_wrong_state_matrix.py`` checks against the
vehicle and ``tools/gen_command_matrix.py`` renders into docs/mavlink.md 7.5. Every expectation
is written here by hand from the documented rules -- docs/mavlink.md 3.2 (command protocol, no
state before the first update: TEMPORARILY_REJECTED), 3.5, 4.1-4.3 (modes and the commands the
firmware executes), 5.2 (the transformation), 7.1 (arming, disarming, reboot), 7.2 (failsafes
leave the operator in command) and docs/architecture.md 4 (TEMPORARILY_REJECTED for a state that
ends by itself, DENIED for one a client must change) -- never computed by the code under test.

A row is (command, state, result, reason): ``reason`` is the words the STATUSTEXT that follows a
refusal must contain; they name the state that holds. Accepted commands must also do what they
promise, at once (``EFFECTS``; docs/architecture.md 3: "an immediate ACK comes after the handler
changed the state").
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class R(Enum):
    """The MAV_RESULT a command is answered with (values equal MAV_RESULT)."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5


@dataclass(frozen=True)
class Expect:
    result: R
    reason: str = ""


@dataclass(frozen=True)
class Row:
    command: str
    state: str
    result: R
    reason: str


STATES: tuple[tuple[str, str], ...] = (
    ("booting", "before the firmware's first update: no sensor data, no state yet"),
    ("disarmed", "on the ground, unfolded (AIR configuration), disarmed"),
    ("armed", "on the ground, unfolded, armed"),
    ("folding", "armed, transformation to GROUND running"),
    ("unfolding", "armed, transformation to AIR running"),
    ("cancelling fold", "a fold cancelled by COMMAND_CANCEL, arms going back"),
    ("taking off", "Takeoff mode, climbing"),
    ("hover (Hold)", "flying, Hold mode"),
    ("Position", "flying, Position mode"),
    ("Altitude", "flying, Altitude mode"),
    ("landing", "flying, Land mode, descending"),
    ("failsafe GCS lost", "flying, GCS heartbeat lost, NAV_DLL_ACT 2: Return"),
    ("failsafe battery", "flying, battery below BAT_LOW_THR: Return"),
    ("failsafe GPS lost", "flying, position estimate lost: Land"),
    ("folded", "GROUND configuration, disarmed"),
    ("folded armed", "GROUND configuration, armed, at rest"),
    ("driving", "GROUND configuration, armed, driving to a reposition target"),
    ("mission", "Mission mode, flying the uploaded plan"),
)
"""Every state of the matrix, with what holds in it."""

STATE_NAMES = tuple(name for name, _ in STATES)
TRANSFORMING = ("folding", "unfolding", "cancelling fold")
FLYING = (
    "taking off",
    "hover (Hold)",
    "Position",
    "Altitude",
    "landing",
    "failsafe GCS lost",
    "failsafe battery",
    "failsafe GPS lost",
    "mission",
)
GROUND_CONFIGURATION = ("folded", "folded armed", "driving")
DISARMED_ON_GROUND = ("disarmed", "folded")
ARMED = ("armed", *TRANSFORMING, *FLYING, "folded armed", "driving")

A = Expect(R.ACCEPTED)
IP = Expect(R.IN_PROGRESS)


def deny(reason: str) -> Expect:
    return Expect(R.DENIED, reason)


def later(reason: str) -> Expect:
    return Expect(R.TEMPORARILY_REJECTED, reason)


NO_STATE = later("vehicle state not available yet")
NO_SENSORS = later("no sensor data yet")
TRANSFORM_RUNNING = later("transformation in progress")


def _each(states: tuple[str, ...], expect: Expect) -> dict[str, Expect]:
    return dict.fromkeys(states, expect)


COMMANDS: tuple[tuple[str, str, Expect, dict[str, Expect]], ...] = (
    # (command, how it is sent, default answer, answers that differ by state)
    ("arm", "COMPONENT_ARM_DISARM 1", A, {"booting": NO_SENSORS}),
    (
        "disarm",
        "COMPONENT_ARM_DISARM 0",
        A,
        {
            **_each(TRANSFORMING, deny("transformation in progress")),
            **_each(FLYING, deny("vehicle is flying")),
        },
    ),
    ("force disarm", "COMPONENT_ARM_DISARM 0, 21196", A, {}),
    (
        "takeoff",
        "NAV_TAKEOFF, altitude NaN",
        A,
        {
            "booting": NO_SENSORS,
            **_each(DISARMED_ON_GROUND, deny("not armed")),
            **_each(TRANSFORMING, TRANSFORM_RUNNING),
            **_each(GROUND_CONFIGURATION, deny("folded (ground configuration)")),
        },
    ),
    ("land", "NAV_LAND", A, {"booting": NO_SENSORS, **_each(TRANSFORMING, TRANSFORM_RUNNING)}),
    (
        "return",
        "NAV_RETURN_TO_LAUNCH",
        A,
        {"booting": NO_SENSORS, **_each(TRANSFORMING, TRANSFORM_RUNNING)},
    ),
    (
        "mode Position",
        "DO_SET_MODE 1, 3, 0",
        A,
        {"booting": NO_SENSORS, **_each(TRANSFORMING, TRANSFORM_RUNNING)},
    ),
    # Hold is the current mode in every state that is not flying another mode, and selecting
    # the current mode is no mode change (4.1), so it is accepted even during a transformation.
    ("mode Hold", "DO_SET_MODE 1, 4, 3", A, {}),
    (
        "standard mode Altitude",
        "DO_SET_STANDARD_MODE ALTITUDE_HOLD",
        A,
        {
            "booting": NO_SENSORS,
            **_each(TRANSFORMING, TRANSFORM_RUNNING),
            **_each(GROUND_CONFIGURATION, deny("not available in ground configuration")),
        },
    ),
    (
        "reposition 3 m north, 2 m up",
        "COMMAND_INT DO_REPOSITION, relative altitude 2 m",
        A,
        {
            "booting": NO_STATE,
            **_each(DISARMED_ON_GROUND, deny("not armed")),
            "armed": deny("on the ground; take off first"),
            **_each(TRANSFORMING, later("transformation in progress")),
        },
    ),
    (
        "reposition 3 m north on the ground",
        "COMMAND_INT DO_REPOSITION, relative altitude 0 m",
        A,
        {
            "booting": NO_STATE,
            **_each(DISARMED_ON_GROUND, deny("not armed")),
            # Unfolded on the ground the vehicle flies or stays: a ground-level target is
            # not driven in AIR configuration (4.1 Hold), so it is refused, not held idle.
            "armed": deny("on the ground; take off first"),
            **_each(TRANSFORMING, later("transformation in progress")),
        },
    ),
    (
        "change altitude 3 m",
        "DO_CHANGE_ALTITUDE, AMSL",
        deny("not flying"),
        {"booting": NO_STATE, **_each(FLYING, A)},
    ),
    ("change speed 1 m/s", "DO_CHANGE_SPEED 1, 1 m/s", A, {}),
    ("gripper grab", "DO_GRIPPER 1, grab", A, _each(FLYING, deny("only on the ground"))),
    (
        "mission start",
        "MISSION_START 0",
        A,
        {"booting": deny("no mission uploaded"), **_each(TRANSFORMING, TRANSFORM_RUNNING)},
    ),
    (
        "set mission current 1",
        "DO_SET_MISSION_CURRENT 1",
        A,
        {"booting": deny("mission item 1 does not exist")},
    ),
    (
        "land start",
        "DO_LAND_START",
        A,
        {"booting": NO_STATE, **_each(TRANSFORMING, TRANSFORM_RUNNING)},
    ),
    (
        "fold",
        "HGAR_TRANSFORM 1",
        deny("vehicle is flying; land first"),
        {
            "booting": NO_SENSORS,
            **_each(DISARMED_ON_GROUND, deny("disarmed; arm first")),
            "armed": IP,
            "folding": IP,
            "unfolding": later("another one is running"),
            "cancelling fold": later("cancelling the running one"),
            "folded armed": A,
            "driving": A,
        },
    ),
    (
        "unfold",
        "HGAR_TRANSFORM 2",
        deny("vehicle is flying; land first"),
        {
            "booting": NO_SENSORS,
            **_each(DISARMED_ON_GROUND, deny("disarmed; arm first")),
            "armed": A,
            "folding": later("another one is running"),
            "unfolding": IP,
            "cancelling fold": later("cancelling the running one"),
            "folded armed": IP,
            "driving": later("vehicle is moving"),
        },
    ),
    ("set payload 0.1 kg", "HGAR_SET_PAYLOAD 0.1", A, {}),
    ("request HEARTBEAT", "REQUEST_MESSAGE 0", A, {"booting": NO_STATE}),
    ("set ATTITUDE interval", "SET_MESSAGE_INTERVAL 30, 100000 us", A, {}),
    ("get ATTITUDE interval", "GET_MESSAGE_INTERVAL 30", A, {}),
    ("autopilot capabilities", "REQUEST_AUTOPILOT_CAPABILITIES", A, {"booting": NO_STATE}),
    ("protocol version", "REQUEST_PROTOCOL_VERSION", A, {"booting": NO_STATE}),
    ("get home position", "GET_HOME_POSITION", A, {"booting": NO_STATE}),
    (
        "inject GPS failure",
        "INJECT_FAILURE GPS OFF (SYS_FAILURE_EN 0)",
        deny("Failure injection off (SYS_FAILURE_EN 0)"),
        {},
    ),
    (
        "reboot",
        "PREFLIGHT_REBOOT_SHUTDOWN 1",
        deny("Reboot refused: vehicle armed"),
        {"booting": NO_STATE, **_each(DISARMED_ON_GROUND, A)},
    ),
)
"""Every command the vehicle accepts: the firmware's (``FACADE_COMMANDS``, docs/mavlink.md 4.3)
and the endpoint's own (3.2, 3.5), arming and disarming both ways, both transform targets."""


class Effect(Enum):
    """What an accepted command has changed by the time its ACK is sent."""

    ARMED = "armed"
    DISARMED = "disarmed"
    MODE_TAKEOFF = "mode Takeoff"
    MODE_LAND = "mode Land"
    MODE_RETURN = "mode Return"
    MODE_POSITION = "mode Position"
    MODE_HOLD = "mode Hold"
    MODE_ALTITUDE = "mode Altitude"
    MODE_MISSION = "mode Mission"
    TARGET_SET = "Hold with the new target"
    PAYLOAD = "payload 0.1 kg"
    GRAB_STARTED = "grab started"
    MISSION_ITEM_1 = "current item 1"
    TRANSFORMING_TO_GROUND = "transforming to GROUND"
    TRANSFORMING_TO_AIR = "transforming to AIR"
    GROUND = "GROUND configuration"
    AIR = "AIR configuration"
    REBOOTED = "rebooted"


EFFECTS: dict[str, tuple[Effect, ...]] = {
    "arm": (Effect.ARMED,),
    "disarm": (Effect.DISARMED,),
    "force disarm": (Effect.DISARMED,),
    "takeoff": (Effect.MODE_TAKEOFF,),
    "land": (Effect.MODE_LAND,),
    "return": (Effect.MODE_RETURN,),
    "mode Position": (Effect.MODE_POSITION,),
    "mode Hold": (Effect.MODE_HOLD,),
    "standard mode Altitude": (Effect.MODE_ALTITUDE,),
    "reposition 3 m north, 2 m up": (Effect.MODE_HOLD, Effect.TARGET_SET),
    "reposition 3 m north on the ground": (Effect.MODE_HOLD, Effect.TARGET_SET),
    "change altitude 3 m": (Effect.MODE_HOLD, Effect.TARGET_SET),
    "gripper grab": (Effect.GRAB_STARTED,),
    "mission start": (Effect.MODE_MISSION,),
    "set mission current 1": (Effect.MISSION_ITEM_1,),
    "land start": (Effect.MODE_MISSION,),
    "set payload 0.1 kg": (Effect.PAYLOAD,),
    "reboot": (Effect.REBOOTED,),
}
"""What each command promises when ACCEPTED (IN_PROGRESS for a transformation: it runs)."""

TRANSFORM_EFFECTS: dict[str, dict[R, Effect]] = {
    "fold": {R.IN_PROGRESS: Effect.TRANSFORMING_TO_GROUND, R.ACCEPTED: Effect.GROUND},
    "unfold": {R.IN_PROGRESS: Effect.TRANSFORMING_TO_AIR, R.ACCEPTED: Effect.AIR},
}


def rows() -> tuple[Row, ...]:
    """The whole matrix, command by command, state by state (len(COMMANDS) x len(STATES))."""
    out = []
    for command, _how, default, by_state in COMMANDS:
        unknown = set(by_state) - set(STATE_NAMES)
        assert not unknown, (command, unknown)
        for state in STATE_NAMES:
            e = by_state.get(state, default)
            out.append(Row(command, state, e.result, e.reason))
    return tuple(out)


TABLE: tuple[Row, ...] = rows()
