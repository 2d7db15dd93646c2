"""Kernel drops are counted (issue 10 item 6): the receive buffer is enlarged for bursts, and
datagrams the kernel drops for a full buffer are read back, so received + dropped = sent."""

from __future__ import annotations

import socket

import pytest

from hgar_fc.mavlink.transport import Address, EndpointSpec, UdpTransport

pytestmark = pytest.mark.e2e


def test_received_plus_kernel_drops_equals_sent() -> None:
    with UdpTransport([EndpointSpec("gcs", Address("127.0.0.1", 0))]) as t:
        granted = t.receive_buffer_bytes()
        assert granted > 212_992  # larger than the usual Linux default (rmem_default)
        assert t.kernel_drops() == 0
        dest = tuple(t.local_addresses()["gcs"])
        payload = bytes(1400)
        sent = 4 * granted // len(payload) + 1000  # a burst several buffers long, unread
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for _ in range(sent):
                s.sendto(payload, dest)
        received = 0
        while batch := t.receive():
            received += len(batch)
        drops = t.kernel_drops()
        assert drops is not None and drops > 0
        assert received + drops == sent
    assert t.kernel_drops() == drops  # still reported after close (the exit summary)
