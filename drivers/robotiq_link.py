"""The Modbus RTU link to the gripper: one blocking transaction at a time, retried a bounded number of times.

minimalmodbus frames each request and checks the reply (CRC, slave id, function, length, the echo
of a write): a small synchronous master over a pyserial port we open ourselves, which is all a
polled single-slave line needs, and a framing independent of both the emulator's and pymodbus's
(the independent server in the tests). The gripper never sends Modbus exception replies, so
anything unexpected is a link error like a timeout or a CRC error: retried, and after the last try
raised as CommunicationError. A port that fails (adapter unplugged, writes not accepted within the
timeout) is LinkLost at once: retrying cannot help.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import TypeVar

import minimalmodbus
import serial

from drivers.errors import CommunicationError, LinkLost
from drivers.robotiq_registers import INPUT_ADDRESS, OUTPUT_ADDRESS, REGISTER_COUNT
from drivers.robotiq_settings import RobotiqSettings

log = logging.getLogger(__name__)

READ_INPUT_REGISTERS = 4

T = TypeVar("T")


def _registers(data: bytes) -> list[int]:
    return [int.from_bytes(data[i : i + 2], "big") for i in range(0, len(data), 2)]


def _bytes(registers: list[int]) -> bytes:
    return b"".join(r.to_bytes(2, "big") for r in registers)


class RobotiqLink:
    """Reads the status block and writes the request block; thread-safe (one transaction at a time)."""

    def __init__(self, device: str, settings: RobotiqSettings) -> None:
        self.device = device
        self.settings = settings
        self._lock = threading.Lock()
        try:
            timeout = settings.timeout
            port = serial.Serial(settings.port, settings.baudrate, 8, "N", 1, timeout, write_timeout=timeout)
        except serial.SerialException as exc:
            raise LinkLost(device, f"cannot open {settings.port}: {exc}") from exc
        self._instrument = minimalmodbus.Instrument(port, settings.slave_id)

    def read_status(self) -> bytes:
        """The 6 status bytes (function 4 at 0x07D0)."""
        return self._transact(
            "read status",
            lambda: _bytes(self._instrument.read_registers(INPUT_ADDRESS, REGISTER_COUNT, READ_INPUT_REGISTERS)),
        )

    def write_request(self, data: bytes) -> None:
        """Write the 6 request bytes (function 16 at 0x03E8)."""
        self._transact("write request", lambda: self._instrument.write_registers(OUTPUT_ADDRESS, _registers(data)))

    def close(self) -> None:
        with self._lock:
            self._instrument.serial.close()

    def _transact(self, what: str, call: Callable[[], T]) -> T:
        tries = self.settings.retries + 1
        with self._lock:
            for attempt in range(1, tries + 1):
                try:
                    return call()
                except minimalmodbus.ModbusException as exc:
                    log.debug("%s: %s, try %d of %d: %s", self.device, what, attempt, tries, exc)
                    error = exc
                except serial.SerialException as exc:
                    raise LinkLost(self.device, f"{what} on {self.settings.port}: {exc}") from exc
        raise CommunicationError(
            self.device, f"{what} on {self.settings.port}: no valid reply in {tries} tries (last: {error})"
        ) from error
