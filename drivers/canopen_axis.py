"""The linear axis on a CiA 402 servo drive over CANopen (python-can, canopen's BaseNode402).

Everything goes by SDO, not PDO. At our rates (statusword, position and velocity polled every
``cycle_s``, a set-point at most every second cycle) that is a few hundred frames a second, far
below what a CAN bus carries; every SDO is confirmed, so a refused write is an abort code at the
call that made it instead of a PDO the drive silently ignored; and nothing depends on the drive's
PDO mapping, its NMT state or a SYNC producer. (BaseNode402 warns at every SDO access of an object
it expected in a PDO; those warnings are filtered below, since SDO is the design.)

A link thread owns the cyclic traffic. Each cycle it polls the drive, watches for faults, and
turns the newest streamed target into a profile-position set-point: target 0x607A, then
controlword bit 4 (new set-point) rising with bit 5 (change immediately), and bit 4 cleared once
statusword bit 12 acknowledges; a command is a target, so only the newest one is sent. A FAULT
state (with 0x603F's code) or an EMCY is stored as a ``DeviceFault``, raised at the application's
next call; the link then halts the drive (controlword bit 8) and sends nothing more until
``reset_fault``. One SDO transaction at a time: canopen's SDO client is not thread-safe.

canopen 2.4.1 facts this works around: setting ``op_mode`` logs and swallows a refused or
timed-out switch (read back here); ``homing()`` busy-polls the statusword and returns False
without the reason (run here with the same objects, polled once a cycle); ``reset_from_fault()``
always waits out its 0.4 s timeout and can only end in OPERATION ENABLED (here: the reset's rising
edge, then the state wanted); the state-machine timeouts are class attributes, set per node.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass

import can
import canopen
import numpy as np
from canopen.emcy import EmcyError
from canopen.sdo import SdoAbortedError, SdoCommunicationError

from drivers import cia402
from drivers.device import DeviceState
from drivers.errors import CommunicationError, DeviceError, DeviceFault, LifecycleError, LinkLost, ProtocolError
from drivers.joint_guard import JointLimits
from drivers.joint_state import JointState
from drivers.linear_axis import LinearAxis

log = logging.getLogger(__name__)

NOTIFIER_CYCLE_S = 0.1  # canopen's receive thread wakes at least this often; disconnect waits for it


class _SdoByDesign(logging.Filter):
    """Drops BaseNode402's warnings that an object is not mapped to a PDO: we use SDO on purpose."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "PDO" not in record.getMessage()


logging.getLogger("canopen.profiles.p402").addFilter(_SdoByDesign())


@dataclass(frozen=True)
class CanopenAxisSettings:
    interface: str  # python-can interface: socketcan, pcan, kvaser, virtual, ...
    channel: str  # python-can channel: can0, or the name of a virtual bus
    node_id: int  # CANopen node id of the drive, 1..127
    counts_per_metre: float  # position counts (0x6064, 0x607A) per metre of travel
    command_period_s: float  # s between two streamed commands: the guard's per-cycle step
    sign: int = 1  # +1: counts grow with the joint coordinate, -1: they fall
    homing_method: int = 35  # 0x6098 (35: the current position is home, no motion)
    homing_timeout_s: float = 30.0
    profile_acceleration: float = 2.0  # m/s^2, also the deceleration (0x6083, 0x6084)
    cycle_s: float = 0.01  # s between two polls of the drive
    sdo_timeout_s: float = 0.3  # s without an SDO answer: the link is lost
    state_timeout_s: float = 1.0  # s for a state or mode change, a set-point acknowledge, a halt

    def __post_init__(self) -> None:
        if not 1 <= self.node_id <= 127:
            raise ValueError(f"CanopenAxisSettings.node_id must be 1..127, got {self.node_id}")
        if self.sign not in (1, -1):
            raise ValueError(f"CanopenAxisSettings.sign must be +1 or -1, got {self.sign}")
        if not -128 <= self.homing_method <= 127:
            raise ValueError(f"CanopenAxisSettings.homing_method must fit 0x6098 (INTEGER8), got {self.homing_method}")
        for name in _POSITIVE_SETTINGS:
            if not getattr(self, name) > 0:
                raise ValueError(f"CanopenAxisSettings.{name} must be > 0, got {getattr(self, name)}")


_POSITIVE_SETTINGS = (
    "counts_per_metre",
    "command_period_s",
    "homing_timeout_s",
    "profile_acceleration",
    "cycle_s",
    "sdo_timeout_s",
    "state_timeout_s",
)


class CanopenAxis(LinearAxis):
    def __init__(self, settings: CanopenAxisSettings, limits: JointLimits) -> None:
        if len(limits.names) != 1:
            raise ValueError(f"a linear axis has one joint, got limits for {limits.names}")
        super().__init__(f"axis drive {settings.node_id} on {settings.interface}:{settings.channel}")
        self.settings = settings
        self.limits = limits
        self.homed = False
        self._network: canopen.Network | None = None
        self._node: canopen.BaseNode402 | None = None
        self._bus = threading.RLock()  # one SDO transaction at a time; a link cycle is one unit
        self._lock = threading.Lock()  # the streamed target, shared with command()
        self._stop_link = threading.Event()
        self._link: threading.Thread | None = None
        self._reading: JointState | None = None
        self._streaming = False  # whether the link turns targets into set-points
        self._target: int | None = None  # counts, the newest streamed command
        self._last_position: float | None = None  # m, the last accepted command (the guard's previous)
        self._last_ns = 0
        self._sent: int | None = None  # counts, the last set-point sent
        self._ack_due: float | None = None  # monotonic s by which bit 12 must acknowledge ``_sent``

    # --- lifecycle -------------------------------------------------------------------------------

    def _on_connect(self) -> None:
        network = canopen.Network()
        network.NOTIFIER_CYCLE = NOTIFIER_CYCLE_S
        try:
            network.connect(interface=self.settings.interface, channel=self.settings.channel)
        except (can.CanError, OSError) as exc:
            raise LinkLost(self.name, f"cannot open the CAN interface: {exc}") from exc
        try:
            self._node = self._attach(network)
            self._check_device_type()
            self._cycle()
        except BaseException:
            self._node = None
            network.disconnect()
            raise
        self._network = network
        self.homed = False
        self._stop_link.clear()
        self._link = threading.Thread(target=self._run_link, name=f"canopen-axis-{self.settings.node_id}", daemon=True)
        self._link.start()

    def _attach(self, network: canopen.Network) -> canopen.BaseNode402:
        node = canopen.BaseNode402(self.settings.node_id, cia402.object_dictionary())
        network.add_node(node)
        node.sdo.RESPONSE_TIMEOUT = self.settings.sdo_timeout_s
        node.TIMEOUT_SWITCH_OP_MODE = self.settings.state_timeout_s
        node.TIMEOUT_SWITCH_STATE_SINGLE = self.settings.state_timeout_s
        node.TIMEOUT_SWITCH_STATE_FINAL = self.settings.state_timeout_s
        node.setup_402_state_machine(read_pdos=False)  # finds no PDO: every access goes by SDO
        node.emcy.add_callback(self._on_emcy)
        return node

    def _check_device_type(self) -> None:
        device_type = self._read(cia402.DEVICE_TYPE)
        if device_type & 0xFFFF != cia402.DRIVE_PROFILE:
            raise ProtocolError(self.name, f"device type 0x{device_type:08X} (0x1000) is not a CiA 402 drive")

    def _on_enable(self) -> None:
        if cia402.state_name(self._read(cia402.STATUSWORD)) == "FAULT":
            raise self._drive_fault()  # enabling would reset it unseen
        self._write_profile()
        self._set_mode("PROFILED POSITION")
        self._switch("OPERATION ENABLED")
        with self._bus:
            self._restart_stream()
            self._streaming = self.homed

    def _on_disable(self) -> None:
        """Halt, wait for standstill, remove power; a drive in FAULT stays there.

        A failure is stored and logged, not raised, so that disconnect still closes the link.
        """
        self._streaming = False
        try:
            state = cia402.state_name(self._read(cia402.STATUSWORD))
            if state == "OPERATION ENABLED":
                self._halt()
                self._wait_for(cia402.SW_TARGET_REACHED, "standstill after halt", self.settings.state_timeout_s)
            if state not in ("FAULT", "SWITCH ON DISABLED"):
                self._switch("SWITCH ON DISABLED")
        except DeviceError as exc:
            log.warning("disabling %s failed: %s", self.name, exc)
            self.store_fault(exc)

    def _on_disconnect(self) -> None:
        self._stop_link.set()
        if self._link is not None:
            self._link.join()
        network, self._network, self._node = self._network, None, None
        if network is not None:
            network.disconnect()

    # --- the LinearAxis interface --------------------------------------------------------------

    def home(self) -> None:
        """Run the drive's homing method (mode 6), then return to profile position; the stream starts afresh."""
        self.require_enabled("home")
        self._streaming = False
        self.homed = False
        method = self.settings.homing_method
        try:
            self._write(cia402.HOMING_METHOD, method)
            self._set_mode("HOMING")
            self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION)  # bit 4 low: the start is a rising edge
            self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION | cia402.CW_NEW_SETPOINT)
            attained = cia402.SW_SETPOINT_ACKNOWLEDGE | cia402.SW_TARGET_REACHED
            self._wait_for(attained, f"homing (method {method})", self.settings.homing_timeout_s)
        except BaseException:
            with contextlib.suppress(DeviceError):
                self._halt()
            raise
        self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION)
        self._set_mode("PROFILED POSITION")
        with self._bus:
            self._restart_stream()
            self.homed = self._streaming = True

    def read_state(self) -> JointState:
        """The newest reading of the link (one per cycle), stamped when the position was read."""
        self.check()
        if self.state is DeviceState.DISCONNECTED or self._reading is None:
            raise LifecycleError(self.name, "state read while disconnected")
        return self._reading

    def command(self, position: float) -> None:
        """Guard ``position`` and make it the target the link sends next; never blocks on the bus."""
        self.require_enabled("command")
        if not self.homed:
            raise LifecycleError(self.name, "command before homing")
        now = time.monotonic_ns()
        with self._lock:
            period = max((now - self._last_ns) / 1e9, self.settings.command_period_s)
            previous = None if self._last_position is None else np.array([self._last_position])
            self.limits.check(self.name, np.array([position]), previous, period)
            self._target = self._counts(position)
            self._last_position, self._last_ns = float(position), now

    def stop(self) -> None:
        """Halt (controlword bit 8): the drive brakes at its profile deceleration and holds; the stream restarts."""
        if self.state is not DeviceState.ENABLED:
            return
        with self._bus:
            self._restart_stream()
            self._halt()

    def reset_fault(self) -> None:
        """Fault reset on the drive (controlword bit 7 rising edge) and the stored fault forgotten.

        An enabled axis returns to OPERATION ENABLED, homing kept (the drive keeps counting); a
        connected one to SWITCH ON DISABLED. Raises if the drive stays in FAULT.
        """
        if self.state is DeviceState.DISCONNECTED:
            raise LifecycleError(self.name, "fault reset while disconnected")
        enabled = self.state is DeviceState.ENABLED
        with self._bus:
            if cia402.state_name(self._read(cia402.STATUSWORD)) == "FAULT":
                self._write(cia402.CONTROLWORD, cia402.CW_DISABLE_VOLTAGE)  # bit 7 low: the reset is a rising edge
            self._switch("OPERATION ENABLED" if enabled else "SWITCH ON DISABLED")
            self._node.emcy.reset()
            self._restart_stream()
            self._streaming = enabled and self.homed
            self.clear_fault()

    # --- the link thread -----------------------------------------------------------------------

    def _run_link(self) -> None:
        while not self._stop_link.wait(self.settings.cycle_s):
            try:
                self._cycle()
            except DeviceError as exc:
                self.store_fault(exc)
            except Exception as exc:  # a bug must not freeze the readings unseen
                log.exception("link cycle of %s failed", self.name)
                self.store_fault(CommunicationError(self.name, f"link cycle failed: {exc!r}"))

    def _cycle(self) -> None:
        """One poll: the reading, fault detection, then one step of the set-point handshake."""
        with self._bus:
            status = self._poll()
            if cia402.state_name(status) == "FAULT" and not self._faulted():
                self.store_fault(self._drive_fault())
            if self._faulted():
                self._halt_for_fault(status)
            elif self._streaming:
                self._step_setpoint(status)

    def _poll(self) -> int:
        status = self._read(cia402.STATUSWORD)
        counts = self._read(cia402.POSITION_ACTUAL)
        stamp = time.monotonic_ns()
        speed = self._read(cia402.VELOCITY_ACTUAL)
        self._reading = JointState(np.array([self._metres(counts)]), np.array([self._metres(speed)]), stamp)
        return status

    def _halt_for_fault(self, status: int) -> None:
        """Stop a drive that still moves (an EMCY leaves it enabled); no set-point until the reset."""
        if self._streaming and cia402.state_name(status) == "OPERATION ENABLED":
            self._halt()
        self._streaming = False

    def _step_setpoint(self, status: int) -> None:
        """Bit 4 up with a new target; once bit 12 acknowledges, bit 4 down; then the next target."""
        acknowledged = bool(status & cia402.SW_SETPOINT_ACKNOWLEDGE)
        if self._ack_due is not None:
            if acknowledged:
                self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION | cia402.CW_CHANGE_IMMEDIATELY)
                self._ack_due = None
            elif time.monotonic() > self._ack_due:
                raise CommunicationError(
                    self.name, f"set-point {self._sent} not acknowledged within {self.settings.state_timeout_s} s"
                )
            return
        with self._lock:
            target = self._target
        if target is not None and target != self._sent and not acknowledged:
            self._write(cia402.TARGET_POSITION, target)
            self._write(
                cia402.CONTROLWORD,
                cia402.CW_ENABLE_OPERATION | cia402.CW_CHANGE_IMMEDIATELY | cia402.CW_NEW_SETPOINT,
            )
            self._sent, self._ack_due = target, time.monotonic() + self.settings.state_timeout_s

    def _on_emcy(self, error: EmcyError) -> None:
        """canopen's receive thread: store the fault; the link halts the drive at its next cycle."""
        if error.code & 0xFF00 == 0:
            return  # error reset / no error
        meaning = f"EMCY {cia402.error_meaning(error.code)} (error register 0x{error.register:02X})"
        self.store_fault(DeviceFault(self.name, error.code, meaning))

    # --- helpers -------------------------------------------------------------------------------

    def _restart_stream(self) -> None:
        """Forget the stream: the next command is checked against the limits only and sent as a new set-point."""
        with self._lock:
            self._target = self._last_position = None
        self._sent = self._ack_due = None

    def _faulted(self) -> bool:
        try:
            self.check()
        except DeviceError:
            return True
        return False

    def _drive_fault(self) -> DeviceFault:
        code = self._read(cia402.ERROR_CODE)
        return DeviceFault(self.name, code, f"drive in FAULT: {cia402.error_meaning(code)}")

    def _write_profile(self) -> None:
        """Profile velocity = the guard's velocity limit: the drive may move as fast as the stream may ask."""
        cpm = self.settings.counts_per_metre
        acceleration = round(self.settings.profile_acceleration * cpm)
        self._write(cia402.PROFILE_VELOCITY, round(float(self.limits.velocity[0]) * cpm))
        self._write(cia402.PROFILE_ACCELERATION, acceleration)
        self._write(cia402.PROFILE_DECELERATION, acceleration)

    def _halt(self) -> None:
        self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION | cia402.CW_HALT)

    def _wait_for(self, bits: int, what: str, timeout_s: float) -> None:
        """Poll the statusword until ``bits`` are all set; a FAULT or bit 13 (homing/following error) ends it."""
        deadline = time.monotonic() + timeout_s
        while True:
            status = self._read(cia402.STATUSWORD)
            if cia402.state_name(status) == "FAULT":
                raise self._drive_fault()
            if status & cia402.SW_HOMING_ERROR:
                code = self._read(cia402.ERROR_CODE)
                raise DeviceFault(self.name, code, f"{what}: homing or following error (statusword bit 13)")
            if status & bits == bits:
                return
            if time.monotonic() > deadline:
                raise CommunicationError(self.name, f"{what} not reached within {timeout_s} s")
            time.sleep(self.settings.cycle_s)

    def _set_mode(self, mode: str) -> None:
        with self._bus, self._talking(f"selecting mode {mode}"):
            if not self._node.is_op_mode_supported(mode):
                raise ProtocolError(self.name, f"drive does not support mode {mode} (0x6502)")
            self._node.op_mode = mode  # canopen logs and swallows a refusal or a timeout: read back below
            shown = self._node.op_mode
        if shown != mode:
            raise CommunicationError(self.name, f"drive shows mode {shown} (0x6061) after selecting {mode}")

    def _switch(self, state: str) -> None:
        with self._bus, self._talking(f"switching to {state}"):
            self._node.state = state

    def _read(self, index: int) -> int:
        with self._bus, self._talking(f"reading 0x{index:04X}"):
            return self._node.sdo[index].raw

    def _write(self, index: int, value: int) -> None:
        with self._bus, self._talking(f"writing {value} to 0x{index:04X}"):
            self._node.sdo[index].raw = value

    @contextlib.contextmanager
    def _talking(self, what: str) -> Iterator[None]:
        """canopen's exceptions as typed faults that say what was being done."""
        try:
            yield
        except DeviceError:
            raise
        except SdoCommunicationError as exc:
            raise LinkLost(self.name, f"no answer {what}: {exc}") from exc
        except SdoAbortedError as exc:
            raise ProtocolError(self.name, f"drive refused {what}: {exc}") from exc
        except ValueError as exc:  # BaseNode402: an illegal state transition
            raise ProtocolError(self.name, f"{what}: {exc}") from exc
        except RuntimeError as exc:  # BaseNode402: a state not reached in time
            raise CommunicationError(self.name, f"{what}: {exc}") from exc

    def _counts(self, metres: float) -> int:
        return round(self.settings.sign * metres * self.settings.counts_per_metre)

    def _metres(self, counts: int) -> float:
        return self.settings.sign * counts / self.settings.counts_per_metre
