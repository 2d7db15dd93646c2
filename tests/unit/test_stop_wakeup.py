"""A stop ends the paced runner's wait at once (issue 10 item 6: SIGTERM within 100 ms at any
speed): the transport's wait returns when its wake-up pipe is written, by ``wake()`` (what
``Emulator.stop()`` calls) or by the C-level signal handler of ``signal.set_wakeup_fd``.

Each wait is asked for far longer than a test may take; a broken mechanism fails the assertion
after that long instead of passing (no wall-clock figure is asserted)."""

from __future__ import annotations

import os
import signal

from hgar_fc.app import Emulator, EmulatorConfig
from hgar_fc.mavlink.transport import Address, EndpointSpec, UdpTransport
from hgar_fc.testing.process import INSTANCES

LONG_S = 120.0


def test_wake_ends_a_wait_and_is_consumed():
    with UdpTransport([EndpointSpec("gcs", Address("127.0.0.1", 0))]) as t:
        t.wake()
        assert t.wait(LONG_S) is False and t.woken
        assert t.wait(0.0) is False and not t.woken  # drained: the next wait is a plain one


def test_a_signal_ends_a_wait_through_the_wakeup_fd():
    received = []
    with UdpTransport([EndpointSpec("gcs", Address("127.0.0.1", 0))]) as t:
        old_fd = signal.set_wakeup_fd(t.wakeup_fd, warn_on_full_buffer=False)
        old_handler = signal.signal(signal.SIGUSR1, lambda signum, frame: received.append(signum))
        try:
            os.kill(os.getpid(), signal.SIGUSR1)
            assert t.wait(LONG_S) is False and t.woken
        finally:
            signal.signal(signal.SIGUSR1, old_handler)
            signal.set_wakeup_fd(old_fd)
    assert received == [signal.SIGUSR1]


def test_emulator_stop_wakes_its_paced_wait():
    config = EmulatorConfig(instance=INSTANCES.take(), default_targets=False, speedup=0.001)
    emu = Emulator(config)
    try:
        emu.stop()
        # The paced runner's wait, for the longest tick gap there is (1 s at x0.001) and more.
        assert emu._wait(LONG_S) is False and emu.transport.woken
        assert emu.run() == 0  # and the runner returns without a tick
    finally:
        emu.close()
