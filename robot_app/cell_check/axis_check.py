"""The linear axis's line: the CiA 402 drive on the CAN bus, connected but never enabled.

Connecting opens the CAN interface and reads the drive's device type; then the statusword, the mode
shown and the error code are read as they are (SDO reads only: the state machine is not touched).
A drive in FAULT stops a capture, since enabling refuses it. A drive not homed does not: the
capture homes it each time, with ``drivers.axis.homing_method``; the line says whether that moves.
"""

from __future__ import annotations

from drivers.canopen import cia402
from drivers.canopen.axis import CanopenAxis
from drivers.errors import DeviceError, DeviceFault, ProtocolError
from robot_app.cell_check.check_line import CheckLine, Finding, fail, ok, warn
from robot_app.execution.first_motion import NO_MOTION_HOMING

HOMED = cia402.SW_HOMING_ATTAINED | cia402.SW_TARGET_REACHED  # in homing mode (6)
RESET = (
    "remove the cause, then reset the drive's fault (its own software or panel, or a power cycle): "
    "a capture refuses to enable a faulted drive"
)


def check_axis(axis: CanopenAxis) -> CheckLine:
    s = axis.settings
    subject = f"linear axis (node {s.node_id} on {s.interface}:{s.channel})"
    bus = (
        f"bring the CAN interface up (ip link set {s.channel} up type can bitrate <the drive's>), then check the "
        f"drive's power, its node id (drivers.axis.node_id {s.node_id}), the bitrate and the bus termination"
    )
    try:
        axis.connect()
        status = axis.read_object(cia402.STATUSWORD)
        if cia402.state_name(status) == "FAULT":
            code = axis.read_object(cia402.ERROR_CODE)
            return CheckLine(subject, (fail(f"drive in FAULT 0x{code:04X} ({cia402.error_meaning(code)})", RESET),))
        mode = axis.read_object(cia402.MODES_OF_OPERATION_DISPLAY)
        position = float(axis.read_state().positions[0])  # raises a fault stored since connect (an EMCY)
    except DeviceFault as error:
        return CheckLine(subject, (fail(str(error), RESET),))
    except ProtocolError as error:
        return CheckLine(subject, (fail(str(error), f"drivers.axis.node_id {s.node_id} names another node"),))
    except DeviceError as error:
        return CheckLine(subject, (fail(str(error), bus),))
    findings = (ok(f"CiA 402 {cia402.state_name(status)}"), _homing(status, mode, s.homing_method))
    return CheckLine(subject, (*findings, ok(f"at {position:.4f} m")))


def _homing(status: int, mode: int, method: int) -> Finding:
    if mode == cia402.MODE_HOMING and status & HOMED == HOMED:
        return ok("homing attained")
    if method in NO_MOTION_HOMING:
        return ok(f"not homed (the capture homes it: method {method}, no motion)")
    todo = "it travels to its limit or home switch: keep its way clear"
    return warn(f"not homed (the capture homes it: method {method})", todo)
