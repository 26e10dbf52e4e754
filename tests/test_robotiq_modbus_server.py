"""The driver against an independent Modbus RTU server, so the emulator and the driver cannot share a mistake.

pymodbus's serial server holds the gripper's register map: holding registers at 0x03E8 (written with
function 16) and input registers at 0x07D0 (read with function 4). Nothing moves when the driver
writes: the test reads back every write it made and sets the status registers itself, all as
literal numbers. In pymodbus 3.16 the register map is a SimDevice of SimData blocks
(ModbusDeviceContext and the data blocks are deprecated there). The server opens one pty and the
driver another; a thread copies bytes between the two masters, as a null-modem cable would.
"""

from __future__ import annotations

import asyncio
import os
import select
import threading
import tty
from collections.abc import Coroutine, Iterator
from typing import Any

import pytest
from pymodbus.server import ModbusSerialServer
from pymodbus.simulator import DataType, SimData, SimDevice

from drivers.errors import CommunicationError
from drivers.gripper import ObjectStatus
from drivers.robotiq_faults import RobotiqFault
from drivers.robotiq_gripper import RobotiqGripper
from drivers.robotiq_settings import RobotiqSettings

SLAVE = 9
REQUESTS, STATUS = 0x03E8, 0x07D0
ACTIVATED = [0x3100, 0x0000, 0x0300]  # gACT, gSTA 3; no fault; gPR 0; gPO 3 (open)
HOLDING_AT_189 = [0xB900, 0x00FF, 0xBD00]  # the manual's example: object held while closing at gPO 189
OVERCURRENT = [0xB900, 0x0EFF, 0xBD00]  # the same with gFLT 0x0E


class NullModem:
    """Two pseudo-terminals whose masters are joined: what one side writes, the other reads."""

    def __init__(self) -> None:
        self._fds = [os.openpty(), os.openpty()]
        for _, slave in self._fds:
            tty.setraw(slave)
        self.ends = [os.ttyname(slave) for _, slave in self._fds]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._copy, daemon=True)
        self._thread.start()

    def _copy(self) -> None:
        a, b = self._fds[0][0], self._fds[1][0]
        while not self._stop.is_set():
            ready, _, _ = select.select([a, b], [], [], 0.05)
            for fd in ready:
                os.write(b if fd == a else a, os.read(fd, 512))

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        for master, slave in self._fds:
            os.close(master)
            os.close(slave)


class RegisterServer:
    """pymodbus's RTU server for slave 9 on its own event loop; records every function-16 write."""

    def __init__(self, port: str, status_address: int) -> None:
        self.writes: list[list[int]] = []
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, daemon=True)
        self._thread.start()
        self._server: ModbusSerialServer = self._run(self._start(port, status_address))

    async def _start(self, port: str, status_address: int) -> ModbusSerialServer:
        bit = [SimData(0, values=False, datatype=DataType.BITS)]  # coils and discrete inputs: unused
        holding = [SimData(REQUESTS, count=3, values=0, datatype=DataType.REGISTERS)]
        inputs = [SimData(status_address, values=ACTIVATED, datatype=DataType.REGISTERS)]
        device = SimDevice(id=SLAVE, simdata=(bit, bit, holding, inputs), action=self._record)
        server = ModbusSerialServer(device, port=port, baudrate=115200)
        await server.serve_forever(background=True)
        return server

    async def _record(self, function: int, start: int, address: int, count: int, registers, values) -> None:
        if function == 16:
            self.writes.append(list(values))

    def set_status(self, registers: list[int]) -> None:
        self._run(self._server.async_setValues(SLAVE, 4, STATUS, registers))

    def requests(self) -> list[int]:
        return self._run(self._server.async_getValues(SLAVE, 3, REQUESTS, 3))

    def close(self) -> None:
        self._run(self._server.shutdown())
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join()
        self._loop.close()

    def _run(self, coroutine: Coroutine[Any, Any, Any]) -> Any:
        return asyncio.run_coroutine_threadsafe(coroutine, self._loop).result(10.0)


def serve(status_address: int) -> Iterator[tuple[RegisterServer, RobotiqSettings]]:
    cable = NullModem()
    server = RegisterServer(cable.ends[0], status_address)
    try:
        yield server, RobotiqSettings(cable.ends[1], timeout=1.0)
    finally:
        server.close()
        cable.close()


@pytest.fixture
def server() -> Iterator[tuple[RegisterServer, RobotiqSettings]]:
    yield from serve(STATUS)


@pytest.fixture
def misplaced_server() -> Iterator[tuple[RegisterServer, RobotiqSettings]]:
    yield from serve(STATUS + 8)  # no status registers where the driver reads: pymodbus answers with an exception


def test_the_driver_writes_the_manual_request_bytes(server) -> None:
    registers, settings = server
    with RobotiqGripper(settings) as gripper:
        gripper.enable()
        gripper.activate()
        assert registers.writes == [[0x0000, 0, 0], [0x0100, 0, 0]]  # clear rACT, then set it: the rising edge
        gripper.close(0.15, 235.0)
        assert registers.writes[-1] == [0x0900, 0x00FF, 0xFFFF]  # the manual's close frame: rACT + rGTO, 255s
        gripper.open(0.15, 235.0)
        assert registers.writes[-1] == [0x0900, 0x0000, 0xFFFF]  # the manual's open frame
        gripper.go_to(0.040, 0.050, 100.0)
        # rPR 230 - 227 * 40/85 = 123.2 -> 0x7B; rSP 255 * 30/130 = 58.8 -> 0x3B; rFR 255 * 80/215 = 94.9 -> 0x5F
        assert registers.writes[-1] == [0x0900, 0x007B, 0x3B5F]
    assert registers.requests() == [0x0100, 0x007B, 0x3B5F]  # disable stopped the jaws: rGTO cleared, rest kept


def test_the_driver_reads_the_status_the_server_holds(server) -> None:
    registers, settings = server
    with RobotiqGripper(settings) as gripper:
        gripper.enable()
        gripper.activate()
        registers.set_status(HOLDING_AT_189)
        state = gripper.read_state()
        assert state.activated and state.holding and state.object_status is ObjectStatus.HOLDING
        assert state.opening == pytest.approx(0.085 * (230 - 189) / 227)  # default map: 3 open .. 230 closed
        assert state.target_opening == 0.0  # gPR 255: fully closed
        assert tuple(gripper.read_position()) == pytest.approx((189, 85 * 41 / 227))


def test_a_reported_fault_is_refused_until_the_rising_edge(server) -> None:
    registers, settings = server
    with RobotiqGripper(settings) as gripper:
        gripper.enable()
        gripper.activate()
        registers.set_status(HOLDING_AT_189)
        good = gripper.read_state()
        registers.set_status(OVERCURRENT)
        with pytest.raises(RobotiqFault, match="fault 0x0E: over-current triggered") as error:
            gripper.read_state()
        assert error.value.code == 0x0E and error.value.major
        written = len(registers.writes)
        with pytest.raises(RobotiqFault):
            gripper.go_to(0.04, 0.1, 60.0)
        assert len(registers.writes) == written
        assert gripper.last_state == good
        registers.set_status(ACTIVATED)  # what the gripper reports once the fault is cleared
        gripper.reset_fault()
        assert registers.writes[written:] == [[0x0000, 0, 0], [0x0100, 0, 0]]
        assert gripper.read_state().activated


def test_an_exception_reply_is_a_link_error(misplaced_server) -> None:
    _, settings = misplaced_server
    with pytest.raises(CommunicationError, match=r"read status on .*: no valid reply in 3 tries"):
        RobotiqGripper(settings).connect()
