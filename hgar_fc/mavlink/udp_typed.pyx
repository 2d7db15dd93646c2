# cython: language_level=3, binding=False, boundscheck=False, wraparound=False
"""The typed kernel of ``transport.recv_batch``: many datagrams per system call
(docs/performance.md 2.1).

Role: the compiled path's socket read. ``recv_batch`` in ``transport.py`` is the specification:
up to ``limit`` tries of ``recvfrom_into`` on a non-blocking socket, each giving one datagram
(an empty one is left out) or one error (counted), until the socket has nothing more. This
module gives the same datagrams, with the same ``(host, port)`` addresses, in the same order and
with the same error count, but reads up to 32 datagrams (``HGAR_VLEN``) per system call with
Linux's ``recvmmsg(2)`` (one ``recvfrom(2)`` per try elsewhere), and hands back the same address
tuple object for every datagram of one peer, so that the caller can tell a run of one peer's
datagrams by identity. A flood of small datagrams then costs a system call per 32 of them
instead of one each, and no Python frame per datagram.

Each slot is 64 KiB, more than any UDP payload (65,507 bytes over IPv4), so nothing is ever
truncated. The slots are static: the function never releases the interpreter lock (the socket
is non-blocking, the call returns at once), so no two calls share them. IPv4 only, as the
transport. ``tests/unit/test_udp_typed.py`` compares the two paths.
"""

from cpython.bytes cimport PyBytes_FromStringAndSize

cdef extern from "Python.h":
    int PyErr_CheckSignals() except -1

cdef extern from *:
    """
    #include <errno.h>
    #include <string.h>
    #include <sys/types.h>
    #include <sys/socket.h>
    #include <netinet/in.h>
    #include <arpa/inet.h>

    #define HGAR_VLEN 32
    #define HGAR_SLOT 65536

    static char hgar_slots[HGAR_VLEN][HGAR_SLOT];
    static struct sockaddr_in hgar_names[HGAR_VLEN];
    static unsigned int hgar_lens[HGAR_VLEN];

    #ifdef __linux__
    static struct mmsghdr hgar_msgs[HGAR_VLEN];
    static struct iovec hgar_iov[HGAR_VLEN];

    /* Up to n datagrams into the slots: how many (>= 1), or -1 with errno. */
    static int hgar_recv(int fd, int n) {
        int i, got;
        for (i = 0; i < n; i++) {
            hgar_iov[i].iov_base = hgar_slots[i];
            hgar_iov[i].iov_len = HGAR_SLOT;
            memset(&hgar_msgs[i].msg_hdr, 0, sizeof(struct msghdr));
            hgar_msgs[i].msg_hdr.msg_name = &hgar_names[i];
            hgar_msgs[i].msg_hdr.msg_namelen = sizeof(struct sockaddr_in);
            hgar_msgs[i].msg_hdr.msg_iov = &hgar_iov[i];
            hgar_msgs[i].msg_hdr.msg_iovlen = 1;
        }
        got = recvmmsg(fd, hgar_msgs, (unsigned int)n, MSG_DONTWAIT, NULL);
        for (i = 0; i < got; i++) {
            hgar_lens[i] = hgar_msgs[i].msg_len;
        }
        return got;
    }
    #else
    static int hgar_recv(int fd, int n) {
        socklen_t len = sizeof(struct sockaddr_in);
        ssize_t got = recvfrom(fd, hgar_slots[0], HGAR_SLOT, MSG_DONTWAIT,
                               (struct sockaddr *)&hgar_names[0], &len);
        (void)n;
        if (got < 0) return -1;
        hgar_lens[0] = (unsigned int)got;
        return 1;
    }
    #endif

    static int hgar_would_block(void) {
        return errno == EAGAIN || errno == EWOULDBLOCK;
    }
    static int hgar_interrupted(void) { return errno == EINTR; }
    static unsigned long long hgar_name_key(int i) {
        return ((unsigned long long)hgar_names[i].sin_addr.s_addr << 16)
            | (unsigned long long)ntohs(hgar_names[i].sin_port);
    }
    static int hgar_name_port(int i) { return ntohs(hgar_names[i].sin_port); }
    static void hgar_name_host(int i, char *out) {
        inet_ntop(AF_INET, &hgar_names[i].sin_addr, out, INET_ADDRSTRLEN);
    }
    """
    int HGAR_VLEN
    char hgar_slots[32][65536]
    unsigned int hgar_lens[32]
    int hgar_recv(int fd, int n)
    int hgar_would_block()
    int hgar_interrupted()
    unsigned long long hgar_name_key(int i)
    int hgar_name_port(int i)
    void hgar_name_host(int i, char *out)

_ADDRESSES_MAX = 1024
cdef dict _addresses = {}
"""(IPv4 address << 16 | port) -> the (host, port) tuple handed out for it, so one peer's
datagrams share one tuple; cleared when it grows past ``_ADDRESSES_MAX`` peers."""


cdef object _address(int i):
    cdef unsigned long long key = hgar_name_key(i)
    cdef char host[16]
    got = _addresses.get(key)
    if got is not None:
        return got
    if len(_addresses) >= _ADDRESSES_MAX:
        _addresses.clear()
    hgar_name_host(i, host)
    got = (host.decode("ascii"), hgar_name_port(i))
    _addresses[key] = got
    return got


def recv_batch(sock, view, int limit):
    """``transport.recv_batch``: (datagrams, errors), at most ``limit`` tries; ``view`` (the
    spec's buffer) is not used."""
    cdef int fd = sock.fileno()
    cdef int tries = 0
    cdef int errors = 0
    cdef int got, i, n, asked
    cdef unsigned long long last_key = 0
    cdef bint have_last = False
    cdef unsigned long long key
    out = []
    last = None
    while tries < limit:
        asked = limit - tries
        if asked > HGAR_VLEN:
            asked = HGAR_VLEN
        got = hgar_recv(fd, asked)
        if got < 0:
            if hgar_would_block():
                break
            if hgar_interrupted():
                PyErr_CheckSignals()  # a handler that raises ends the call, as in Python
                continue  # retried, as Python's socket module retries EINTR (PEP 475)
            tries += 1
            errors += 1
            continue
        tries += got
        for i in range(got):
            n = hgar_lens[i]
            if n == 0:
                continue
            key = hgar_name_key(i)
            if not have_last or key != last_key:
                last = _address(i)
                last_key = key
                have_last = True
            out.append((last, PyBytes_FromStringAndSize(hgar_slots[i], n)))
        if got < asked:
            break  # the socket had fewer than asked for: it is empty
    return out, errors
