"""Mode management: which mode runs, entering and leaving modes, and a mode's own requests.

Role: owns the modes of the registry and the current one. ``enter`` is the checked way in (a
command: the mode's ``can_enter`` may refuse), ``switch`` the forced one (a failsafe, a mode
handing over, a disarm). ``run`` runs the current mode for one tick with a ``ModeActions`` whose
mode switches are applied after the mode returned and whose commands wait in ``pending_commands``
until the firmware has published the tick's status (docs/architecture.md "One tick").
"""

from __future__ import annotations

from collections.abc import Callable

from hgar_fc.firmware.modes.base import Mode, ModeInputs, ModeRequest
from hgar_fc.firmware.results import Refusal
from hgar_fc.firmware.setpoints import Setpoint
from hgar_fc.firmware.types import Command, CommandResult, Event, ModeId, Severity


class _Actions:
    """The ``ModeActions`` of one mode run: switches and commands are collected, not done."""

    __slots__ = ("commands", "notify", "post", "switches")

    def __init__(
        self, notify: Callable[[Severity, str], None], post: Callable[[Event], None]
    ) -> None:
        self.notify = notify
        self.post = post
        self.switches: list[tuple[ModeId, str, ModeRequest | None]] = []
        self.commands: list[Command] = []

    def switch(self, mode: ModeId, reason: str, request: ModeRequest | None = None) -> None:
        self.switches.append((mode, reason, request))

    def command(self, cmd: Command) -> None:
        self.commands.append(cmd)


class ModeManager:
    """The modes and the current one."""

    def __init__(
        self,
        modes: dict[ModeId, Mode],
        notify: Callable[[Severity, str], None],
        post: Callable[[Event], None],
        initial: ModeId = ModeId.HOLD,
    ) -> None:
        self._modes = modes
        self._notify = notify
        self.current_id = initial
        self.current = modes[initial]
        self.current_name = self.current.name
        self.current_arming_allowed = self.current.arming_allowed
        """The current mode's class attributes, copied at each switch: the status reads them
        every tick, and a class attribute read through an instance is not a cheap lookup."""
        self._actions = _Actions(notify, post)
        self.pending_commands: list[tuple[ModeId, Command]] = []
        """Commands the current mode issued this tick, with the mode that issued them."""

    def __getitem__(self, mode_id: ModeId) -> Mode:
        return self._modes[mode_id]

    def refusal(self, mode_id: ModeId, inp: ModeInputs) -> Refusal | None:
        """Why ``mode_id`` cannot be entered now, or None."""
        return self._modes[mode_id].can_enter(inp)

    def switch(
        self, mode_id: ModeId, inp: ModeInputs | None, request: ModeRequest | None = None
    ) -> None:
        """Leave the current mode and enter ``mode_id``, unchecked. Before the first sensor data
        (``inp`` None) only the choice is recorded: there is nothing to enter with."""
        new = self._modes[mode_id]
        if inp is not None:
            self.current.exit(inp)
        self.current_id = mode_id
        self.current = new
        self.current_name = new.name
        self.current_arming_allowed = new.arming_allowed
        if inp is not None:
            new.enter(inp, request)

    def enter(
        self, mode_id: ModeId, inp: ModeInputs, request: ModeRequest | None = None
    ) -> Refusal | None:
        """Enter ``mode_id`` if its checks allow. Asked for the mode that already runs, the mode
        gets the request -- or, with none, starts over if its ``reselect_restarts`` says so."""
        if mode_id is self.current_id:
            if request is not None or self.current.reselect_restarts:
                self.current.request(inp, request)
            return None
        refusal = self._modes[mode_id].can_enter(inp)
        if refusal is None:
            self.switch(mode_id, inp, request)
        return refusal

    def run(self, inp: ModeInputs, dt_s: float) -> Setpoint:
        """Run the current mode; then apply the switches it asked for (with their reasons)."""
        act = self._actions
        setpoint = self.current.run(inp, act, dt_s)
        if act.commands:
            self.pending_commands.extend((self.current_id, c) for c in act.commands)
            act.commands.clear()
        if act.switches:
            for mode_id, reason, request in act.switches:
                if mode_id is not self.current_id:
                    self._notify(Severity.INFO, reason)
                    self.switch(mode_id, inp, request)
            act.switches.clear()
        return setpoint

    def deliver(self, issuer: ModeId, cmd: Command, result: CommandResult) -> None:
        """Hand the answer of a pending command to the mode that issued it, if it still runs."""
        if issuer is self.current_id:
            self.current.on_command_result(cmd, result)
