"""The linear axis on a CiA 402 servo drive over CANopen (python-can, canopen's BaseNode402).

Everything goes by SDO, not PDO. At our rates (statusword, position and velocity polled every
``cycle``, a set-point at most every second cycle) that is a few hundred frames a second, far
below what a CAN bus carries; every SDO is confirmed, so a refused write is an abort code at the
call that made it instead of a PDO the drive silently ignored; and nothing depends on the drive's
PDO mapping, its NMT state or a SYNC producer. (BaseNode402 warns at every SDO access of an object
it expected in a PDO; those warnings are filtered below, since SDO is the design.)

A link thread owns the cyclic traffic. Each cycle it polls the drive, watches for faults, and
turns the newest streamed target into a profile-position set-point: target 0x607A, then
controlword bit 4 (new set-point) rising with bit 5 (change immediately), and bit 4 cleared once
statusword bit 12 acknowledges; a command is a target, so only the newest one is sent. A FAULT
state (with 0x603F's code), an EMCY, or while streaming a following error is stored as a
``DeviceFault``, raised at the application's next call; the link then halts the drive
(controlword bit 8) and sends nothing more until ``reset_fault``. One SDO transaction at a time:
canopen's SDO client is not thread-safe.

A following error is statusword bit 13 in profile position mode (drives report it without leaving
OPERATION ENABLED; the code is 0x603F's, or 0x8611 where the drive leaves 0x603F at 0); or, for
drives that never set bit 13, the carriage trailing the newest set-point sent by more than
``max_lag`` beyond its braking distance at the measured speed (what a profile move trails by
design: the drive plans to stop at the target). Beyond that distance a stream trails by a few
cycles of motion (all told ~15 mm in hardware-in-the-loop runs), so the default 0.1 m trips on a
blocked carriage, and otherwise only on a target that jumps that far ahead after a pause in the
stream, or in hardware-in-the-loop runs on a world lagging the wall clock by that much motion.

A stream starts where the carriage is: the first command after enable, homing, a stop or a fault
reset is guarded as one step from the measured position (``home`` and ``reset_fault`` return
with a reading taken after they finished), so a command from a reference that no longer holds is
refused as too large a step instead of driving the carriage there at full speed.

canopen 2.4.1 facts this works around: setting ``op_mode`` logs and swallows a refused or
timed-out switch (read back here); ``homing()`` busy-polls the statusword, returns False without
the reason and believes the previous homing's "attained" (run here with the same objects, polled
once a cycle, see ``_wait_for_homing``); ``reset_from_fault()`` always waits out its 0.4 s
timeout, can only end in OPERATION ENABLED and says "timeout" for a refused reset (here: the
reset's rising edge, a refusal named by its fault, then the state wanted); the state-machine
timeouts are class attributes, set per node.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Callable, Iterator
from typing import Literal

import can
import canopen
import numpy as np
from canopen.emcy import EmcyError
from canopen.sdo import SdoAbortedError, SdoCommunicationError
from pydantic import Field

from drivers.canopen import cia402
from drivers.device import DeviceState
from drivers.errors import CommunicationError, DeviceError, DeviceFault, LifecycleError, LinkLost, ProtocolError
from drivers.joint_guard import JointLimits
from drivers.joint_state import JointState
from drivers.linear_axis import LinearAxis
from drivers.settings import DriverSettings

log = logging.getLogger(__name__)

NOTIFIER_CYCLE_S = 0.1  # canopen's receive thread wakes at least this often; disconnect waits for it
HOME_TOLERANCE_M = 1e-4  # m: position actual this near the home offset is at home (a servo at rest jitters)


class _SdoByDesign(logging.Filter):
    """Drops BaseNode402's warnings that an object is not mapped to a PDO: we use SDO on purpose."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "PDO" not in record.getMessage()


logging.getLogger("canopen.profiles.p402").addFilter(_SdoByDesign())


class CanopenAxisSettings(DriverSettings):
    """The drive on the bus, its units, homing, and the link's cycle and timeouts."""

    interface: str = Field("socketcan", description="python-can interface: socketcan, pcan, kvaser, virtual, ...")
    channel: str = Field("can0", description="python-can channel: can0, or the name of a virtual bus")
    node_id: int = Field(1, ge=1, le=127, description="CANopen node id of the drive")
    counts_per_metre: float = Field(
        1.0e6, gt=0.0, description="counts/m, position counts (0x6064, 0x607A) per metre of travel"
    )
    sign: Literal[-1, 1] = Field(1, description="+1 | -1, direction of the counts relative to the joint coordinate")
    homing_method: int = Field(
        35,
        ge=-128,
        le=127,
        description="CiA 402 method (0x6098): 35 current position (no motion), 17-30 limit/home switches",
    )
    homing_timeout: float = Field(30.0, gt=0.0, description="s, homing must be attained within this")
    profile_acceleration: float = Field(
        2.0, gt=0.0, description="m/s^2, the drive's profile acceleration and deceleration (0x6083, 0x6084)"
    )
    cycle: float = Field(
        0.01,
        ge=0.001,
        le=0.1,
        description="s, link cycle: poll of state and position; a set-point at most every 2nd cycle",
    )
    sdo_timeout: float = Field(0.3, gt=0.0, description="s, an SDO unanswered this long means the link is lost")
    state_timeout: float = Field(
        1.0, gt=0.0, description="s, for a state or mode change, a set-point acknowledge, a halt, a fault reset"
    )
    max_lag: float = Field(
        0.1,
        gt=0.0,
        description="m the carriage may trail the newest set-point beyond its braking distance before it is a "
        "following error (for drives that never set statusword bit 13)",
    )


class CanopenAxis(LinearAxis):
    def __init__(self, settings: CanopenAxisSettings, limits: JointLimits, command_period: float) -> None:
        """``command_period`` (s): the time between two streamed commands, the guard's per-cycle step."""
        if not command_period > 0:
            raise ValueError(f"CanopenAxis command_period must be > 0, got {command_period}")
        if len(limits.names) != 1:
            raise ValueError(f"a linear axis has one joint, got limits for {limits.names}")
        super().__init__(f"axis drive {settings.node_id} on {settings.interface}:{settings.channel}")
        self.settings = settings
        self.limits = limits
        self.command_period = command_period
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
        node.sdo.RESPONSE_TIMEOUT = self.settings.sdo_timeout
        node.TIMEOUT_SWITCH_OP_MODE = self.settings.state_timeout
        node.TIMEOUT_SWITCH_STATE_SINGLE = self.settings.state_timeout
        node.TIMEOUT_SWITCH_STATE_FINAL = self.settings.state_timeout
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
        self._restart_from_here(streaming=self.homed)

    def _on_disable(self) -> None:
        """Halt, wait for standstill, then remove power whatever the wait found; a drive in FAULT stays there.

        A blocked carriage (following error) or a halt not done in time is exactly when power must
        come off: the wait's error is raised only after the switch-off; a switch-off that fails
        raises its own error, with the wait's as its context.
        """
        self._streaming = False
        try:
            self._halt_to_standstill()
        finally:
            self._power_off()

    def _halt_to_standstill(self) -> None:
        if cia402.state_name(self._read(cia402.STATUSWORD)) != "OPERATION ENABLED":
            return
        self._halt()
        timeout_s = self.settings.state_timeout
        if not self._poll_until(self._standstill, timeout_s):
            raise CommunicationError(self.name, f"standstill after halt not reached within {timeout_s} s")

    def _standstill(self, status: int) -> bool:
        self._raise_errors(status, "following error at the halt", cia402.FOLLOWING_ERROR)
        return bool(status & cia402.SW_TARGET_REACHED)

    def _power_off(self) -> None:
        """SWITCH ON DISABLED (the power stage off), unless the drive is there or in FAULT."""
        if cia402.state_name(self._read(cia402.STATUSWORD)) not in ("FAULT", "SWITCH ON DISABLED"):
            self._switch("SWITCH ON DISABLED")

    def _on_disconnect(self) -> None:
        self._stop_link.set()
        if self._link is not None:
            self._link.join()
        network, self._network, self._node = self._network, None, None
        if network is not None:
            network.disconnect()

    # --- the LinearAxis interface --------------------------------------------------------------

    def home(self) -> None:
        """Run the drive's homing method (mode 6), then return to profile position.

        Returns with a reading taken after the homing (the new reference); the stream starts
        afresh from it. ``homed`` is set only once this homing was attained.
        """
        self.require_enabled("home")
        self._streaming = False
        self.homed = False
        method = self.settings.homing_method
        try:
            self._write(cia402.HOMING_METHOD, method)
            home = self._read(cia402.HOME_OFFSET)
            self._set_mode("HOMING")
            self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION)  # bit 4 low: the start is a rising edge
            self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION | cia402.CW_NEW_SETPOINT)
            self._wait_for_homing(method, home)
        except BaseException:
            with contextlib.suppress(DeviceError):
                self._halt()
            raise
        self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION)  # bit 4 falls only now: it would interrupt
        self._set_mode("PROFILED POSITION")
        self._restart_from_here(streaming=True)
        self.homed = True

    def read_state(self) -> JointState:
        """The newest reading of the link (one per cycle), stamped when the position was read."""
        self.check()
        if self.state is DeviceState.DISCONNECTED or self._reading is None:
            raise LifecycleError(self.name, "state read while disconnected")
        return self._reading

    def command(self, position: float) -> None:
        """Guard ``position`` and make it the target the link sends next; never blocks on the bus.

        The guard's step is from the previous command, or, for the first command of a stream,
        from the measured position over one command period.
        """
        self.require_enabled("command")
        if not self.homed:
            raise LifecycleError(self.name, "command before homing")
        now = time.monotonic_ns()
        with self._lock:
            if self._last_position is None:
                previous, period = float(self._reading.positions[0]), self.command_period
            else:
                previous = self._last_position
                period = max((now - self._last_ns) / 1e9, self.command_period)
            self.limits.check(self.name, np.array([position]), np.array([previous]), period)
            self._target = self._counts(position)
            self._last_position, self._last_ns = float(position), now

    def stop(self) -> None:
        """Halt (controlword bit 8): the drive brakes at its profile deceleration and holds; a new stream follows."""
        if self.state is not DeviceState.ENABLED:
            return
        with self._bus:
            self._restart_stream()
            self._halt()

    def read_object(self, index: int) -> int:
        """One object of the drive as it reads now (statusword, mode display, error code), by SDO.

        For diagnostics that must leave the drive as it is (``robot-app check``): nothing is written.
        """
        if self.state is DeviceState.DISCONNECTED:
            raise LifecycleError(self.name, f"object 0x{index:04X} read while disconnected")
        return self._read(index)

    def reset_fault(self) -> None:
        """Fault reset on the drive (controlword bit 7 rising edge) and the stored fault forgotten.

        An enabled axis returns to OPERATION ENABLED, homing kept (the drive keeps counting); a
        connected one to SWITCH ON DISABLED; either returns with a fresh reading, the stream
        restarted from it. A drive that stays in FAULT raises a ``DeviceFault`` naming its fault.
        """
        if self.state is DeviceState.DISCONNECTED:
            raise LifecycleError(self.name, "fault reset while disconnected")
        enabled = self.state is DeviceState.ENABLED
        with self._bus:
            if cia402.state_name(self._read(cia402.STATUSWORD)) == "FAULT":
                self._reset_drive()
            self._switch("OPERATION ENABLED" if enabled else "SWITCH ON DISABLED")
            self._node.emcy.reset()
            self.clear_fault()
            self._restart_from_here(streaming=enabled and self.homed)

    def _reset_drive(self) -> None:
        """Controlword bit 7 rising (from 0): the drive leaves FAULT within the state timeout, or the fault stays."""
        self._write(cia402.CONTROLWORD, cia402.CW_DISABLE_VOLTAGE)
        self._write(cia402.CONTROLWORD, cia402.CW_FAULT_RESET)
        if not self._poll_until(lambda status: cia402.state_name(status) != "FAULT", self.settings.state_timeout):
            raise self._drive_fault("fault reset refused, drive still in FAULT")

    # --- the link thread -----------------------------------------------------------------------

    def _run_link(self) -> None:
        while not self._stop_link.wait(self.settings.cycle):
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
            fault = None if self._faulted() else self._fault_in(status)
            if fault is not None:
                self.store_fault(fault)
            if self._faulted():
                self._halt_for_fault(status)
            elif self._streaming:
                self._step_setpoint(status)

    def _fault_in(self, status: int) -> DeviceFault | None:
        """A drive in FAULT; while streaming also a following error: bit 13, or the carriage over ``max_lag`` behind."""
        if cia402.state_name(status) == "FAULT":
            return self._drive_fault()
        if not self._streaming:
            return None
        if status & cia402.SW_FOLLOWING_ERROR:
            return self._bit13_fault("following error while streaming", cia402.FOLLOWING_ERROR)
        lag = self._lag()
        if lag <= self.settings.max_lag:
            return None
        return DeviceFault(
            self.name,
            cia402.FOLLOWING_ERROR,
            f"carriage {lag * 1000:.1f} mm further behind the newest set-point than its braking distance "
            f"(max_lag {self.settings.max_lag * 1000:.1f} mm; statusword bit 13 not set): "
            f"{cia402.error_meaning(cia402.FOLLOWING_ERROR)}",
        )

    def _lag(self) -> float:
        """How far the carriage trails the newest set-point sent beyond what a profile move trails by design, m.

        In profile position mode the drive plans to stop at the target, so a moving carriage trails
        a moving target by about its braking distance at the profile deceleration; a blocked one
        stands still, and its whole distance to the set-point counts.
        """
        if self._sent is None:
            return 0.0
        position, speed = float(self._reading.positions[0]), float(self._reading.velocities[0])
        braking = speed**2 / (2 * self.settings.profile_acceleration)
        return abs(self._metres(self._sent) - position) - braking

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
                    self.name, f"set-point {self._sent} not acknowledged within {self.settings.state_timeout} s"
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
            self._sent, self._ack_due = target, time.monotonic() + self.settings.state_timeout

    def _on_emcy(self, error: EmcyError) -> None:
        """canopen's receive thread: store the fault; the link halts the drive at its next cycle."""
        if error.code & 0xFF00 == 0:
            return  # error reset / no error
        meaning = f"EMCY {cia402.error_meaning(error.code)} (error register 0x{error.register:02X})"
        self.store_fault(DeviceFault(self.name, error.code, meaning))

    # --- helpers -------------------------------------------------------------------------------

    def _restart_stream(self) -> None:
        """Forget the stream: the next command is guarded from the measured position and sent as a new set-point."""
        with self._lock:
            self._target = self._last_position = None
        self._sent = self._ack_due = None

    def _restart_from_here(self, streaming: bool) -> None:
        """Restart the stream from a reading taken now, after whatever changed the reference or the state."""
        with self._bus:
            self._restart_stream()
            self._poll()
            self._streaming = streaming

    def _faulted(self) -> bool:
        try:
            self.check()
        except DeviceError:
            return True
        return False

    def _drive_fault(self, what: str = "drive in FAULT") -> DeviceFault:
        code = self._read(cia402.ERROR_CODE)
        return DeviceFault(self.name, code, f"{what}: {cia402.error_meaning(code)}")

    def _bit13_fault(self, what: str, fallback: int | None) -> DeviceFault:
        """Statusword bit 13 as a fault with 0x603F's code, or ``fallback`` where the drive leaves 0x603F at 0."""
        code = self._read(cia402.ERROR_CODE) or fallback
        if code is None:
            return DeviceFault(self.name, 0, f"{what} (statusword bit 13; 0x603F reads 0)")
        return DeviceFault(self.name, code, f"{what} (statusword bit 13): {cia402.error_meaning(code)}")

    def _write_profile(self) -> None:
        """Profile velocity = the guard's velocity limit: the drive may move as fast as the stream may ask."""
        cpm = self.settings.counts_per_metre
        acceleration = round(self.settings.profile_acceleration * cpm)
        self._write(cia402.PROFILE_VELOCITY, round(float(self.limits.velocity[0]) * cpm))
        self._write(cia402.PROFILE_ACCELERATION, acceleration)
        self._write(cia402.PROFILE_DECELERATION, acceleration)

    def _halt(self) -> None:
        self._write(cia402.CONTROLWORD, cia402.CW_ENABLE_OPERATION | cia402.CW_HALT)

    def _wait_for_homing(self, method: int, home: int) -> None:
        """Wait until the drive shows *this* homing attained (bits 12 and 10), not the previous one.

        A drive may still show the previous homing's bits after the start's rising edge, until its
        own cycle starts. The evidence that it took the start: bit 12 seen low since the edge (a
        later "attained" is this homing's); or, for a method without motion (35, 37), which a drive
        may finish faster than one poll so that bit 12 is never seen low, position actual reading
        the home offset (``home``, counts), which is that method's whole outcome. A carriage that
        still stands where the previous such homing left it reads the home offset before the start
        already: it is referenced exactly as this homing would leave it.
        """
        started = False
        tolerance = HOME_TOLERANCE_M * self.settings.counts_per_metre

        def attained(status: int) -> bool:
            nonlocal started
            self._raise_errors(status, f"homing error (method {method})", None)
            started = started or not status & cia402.SW_HOMING_ATTAINED
            if status & _ATTAINED != _ATTAINED:
                return False
            return started or (method in cia402.HOMING_HERE and self._at(home, tolerance))

        timeout_s = self.settings.homing_timeout
        if not self._poll_until(attained, timeout_s):
            stuck = "" if started else " (the drive kept showing the previous homing's bits: it never started)"
            raise CommunicationError(self.name, f"homing (method {method}) not attained within {timeout_s} s{stuck}")

    def _at(self, counts: int, tolerance: float) -> bool:
        return abs(self._read(cia402.POSITION_ACTUAL) - counts) <= tolerance

    def _poll_until(self, done: Callable[[int], bool], timeout_s: float) -> bool:
        """Read the statusword once a cycle until ``done(statusword)``; False after ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while not done(self._read(cia402.STATUSWORD)):
            if time.monotonic() > deadline:
                return False
            time.sleep(self.settings.cycle)
        return True

    def _raise_errors(self, status: int, bit13: str, fallback: int | None) -> None:
        """A FAULT, or statusword bit 13 (``bit13``: following error or homing error by the mode), ends a wait."""
        if cia402.state_name(status) == "FAULT":
            raise self._drive_fault()
        if status & cia402.SW_FOLLOWING_ERROR:
            raise self._bit13_fault(bit13, fallback)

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


_ATTAINED = cia402.SW_HOMING_ATTAINED | cia402.SW_TARGET_REACHED  # homing mode: homing completed
