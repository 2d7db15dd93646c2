"""Benchmark of the UDP transport's timed wait: how soon ``UdpTransport.wait`` wakes up.

Figures: ``transport_wait_200us_us`` (median wall time of ``wait(0.0002)`` on an idle socket, in
microseconds) and ``transport_wait_200us_min_us`` (the fastest of the calls). The paced runner
waits fractions of a millisecond between ticks; a wait that rounds up to whole milliseconds
(epoll/poll) could never be faster than 1000 us, select(2) takes microseconds. The unit test
checks the timeout the kernel is given (tests/unit/test_transport.py); how soon the machine wakes
the process is this figure.
"""

from __future__ import annotations

import statistics
import time

from hgar_fc.mavlink.transport import Address, EndpointSpec, UdpTransport

_CALLS = 200
_TIMEOUT_S = 0.0002


def bench_transport_wait() -> dict[str, float]:
    """``wait(0.0002)`` repeated on an idle loopback socket."""
    with UdpTransport([EndpointSpec("gcs", Address("127.0.0.1", 0))]) as t:
        elapsed = []
        for _ in range(_CALLS):
            t0 = time.perf_counter_ns()
            t.wait(_TIMEOUT_S)
            elapsed.append((time.perf_counter_ns() - t0) / 1e3)
    return {
        "transport_wait_200us_us": statistics.median(elapsed),
        "transport_wait_200us_min_us": min(elapsed),
    }


BENCHMARKS = {"transport_wait": bench_transport_wait}
