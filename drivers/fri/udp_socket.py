"""UDP sockets for FRI that stamp each datagram with the kernel's arrival time.

The time a datagram arrived, not the time a busy process got round to reading it, decides
whether an answer came within the cycle. Linux stamps datagrams on arrival (SO_TIMESTAMPNS),
on the realtime clock; elsewhere the stamp falls back to the time of reading.
"""

from __future__ import annotations

import contextlib
import socket
import struct
import sys
import time

# Linux's SO_TIMESTAMPNS (= SCM_TIMESTAMPNS) from asm-generic/socket.h; Python's socket module
# does not export it
SO_TIMESTAMPNS = 35
TIMESPEC = struct.Struct("@qq")
MAX_DATAGRAM = 2048  # larger than both FRI datagrams, so a wrong size shows as its real length


def open_socket(host: str, port: int) -> socket.socket:
    """A UDP socket bound to ``host:port`` (port 0: any free port) with arrival stamps where available."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind((host, port))
        if sys.platform == "linux":
            sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    except OSError:
        sock.close()
        raise
    return sock


def free_port(host: str = "127.0.0.1") -> int:
    """A UDP port of ``host`` that nothing is bound to now: for two ends that both run here (hil, tests)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


def _arrival_ns(ancillary: list[tuple[int, int, bytes]]) -> int:
    for level, kind, data in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(data) >= TIMESPEC.size:
            seconds, nanoseconds = TIMESPEC.unpack_from(data)
            return seconds * 1_000_000_000 + nanoseconds
    return time.time_ns()


def receive_all(sock: socket.socket, timeout: float) -> list[tuple[bytes, int, tuple[str, int]]]:
    """Every datagram waiting, or arriving within ``timeout`` s, as (data, arrival realtime ns, sender)."""
    received = []
    with contextlib.suppress(TimeoutError, BlockingIOError):
        sock.settimeout(timeout)
        while True:
            data, ancillary, _, sender = sock.recvmsg(MAX_DATAGRAM, socket.CMSG_SPACE(TIMESPEC.size))
            received.append((data, _arrival_ns(ancillary), sender))
            sock.settimeout(0.0)  # the rest only if already waiting
    return received
