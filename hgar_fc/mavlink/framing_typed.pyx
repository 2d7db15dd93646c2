# cython: language_level=3, binding=False, boundscheck=False, wraparound=False
"""The typed kernel of ``framing.restamp``: one link's restamped stream frames in C
(docs/performance.md 2.1).

Role: the compiled path's restamping. ``restamp`` in ``framing.py`` is the specification: each
unsigned MAVLink 2 frame copied with the link's next sequence number and its X.25 CRC
(CRC-16/MCRF4XX, the message's CRC_EXTRA accumulated last) computed again. This module does the
same byte for byte, one C loop a frame instead of a dozen Python operations (a tick in which
every link's streams are due restamps about a hundred frames). The CRC_EXTRA table is the
spec's. ``tests/unit/test_framing_typed.py`` compares the two.
"""

import sys

from cpython.bytes cimport PyBytes_AS_STRING, PyBytes_FromStringAndSize
from libc.string cimport memcpy

cdef enum:
    HEADER_V2 = 10


cdef inline unsigned int _accumulate(unsigned int crc, const unsigned char *buf, Py_ssize_t n):
    """X.25 over ``buf[0:n]`` continued from ``crc`` (pymavlink's ``x25crc.accumulate``)."""
    cdef Py_ssize_t i
    cdef unsigned int tmp
    for i in range(n):
        tmp = (buf[i] ^ (crc & 0xFF)) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def restamp(list frames, int seq):
    """``framing.restamp``: the frames numbered from ``seq`` (modulo 256), CRC recomputed."""
    extras = sys.modules["hgar_fc.mavlink.framing"]._CRC_EXTRAS
    cdef list out = []
    cdef bytes frame, copy
    cdef const unsigned char *src
    cdef unsigned char *dst
    cdef Py_ssize_t end
    cdef unsigned int crc, msg_id
    cdef unsigned char extra
    seq &= 0xFF
    for frame in frames:
        src = <const unsigned char *>PyBytes_AS_STRING(frame)
        if len(frame) < HEADER_V2:
            raise ValueError("not a MAVLink 2 frame")
        end = HEADER_V2 + src[1]
        if len(frame) < end:
            raise ValueError("a frame shorter than its payload length")
        msg_id = src[7] | (src[8] << 8) | (src[9] << 16)
        extra = (<bytes>extras[msg_id])[0]
        copy = PyBytes_FromStringAndSize(NULL, end + 2)
        dst = <unsigned char *>PyBytes_AS_STRING(copy)
        memcpy(dst, src, end)
        dst[0] = 0xFD
        dst[4] = <unsigned char>seq
        crc = _accumulate(0xFFFF, dst + 1, end - 1)
        crc = _accumulate(crc, &extra, 1)
        dst[end] = crc & 0xFF
        dst[end + 1] = crc >> 8
        out.append(copy)
        seq = (seq + 1) & 0xFF
    return out
