"""The gripper's line: the 2F-85 on its serial line, its status read once, the jaws never moved.

An activation sweeps the jaws fully open and closed, so the check does not activate: a gripper not
activated is reported as such (the capture activates it, after the operator confirmed). The
counts the positions map through (``drivers.robotiq.open_count``, ``closed_count``) are compared
with the defaults, which mean nobody measured them, and, for jaws that stand at an end they were
sent to, with the count they report there.
"""

from __future__ import annotations

from drivers.errors import DeviceError
from drivers.gripper import ObjectStatus
from drivers.robotiq.faults import FIRST_MAJOR, meaning
from drivers.robotiq.gripper import FULLY_CLOSED, FULLY_OPEN, RobotiqGripper
from drivers.robotiq.registers import Status
from drivers.robotiq.settings import RobotiqSettings
from robot_app.cell_check.check_line import CheckLine, Finding, fail, ok, warn

COUNT_TOLERANCE = 2  # counts between the configured end and where the jaws report it
CALIBRATE = "run robot-app calibrate-gripper and set the counts it prints"
DEFAULT = RobotiqSettings()


def check_gripper(gripper: RobotiqGripper) -> CheckLine:
    s = gripper.settings
    subject = f"gripper (2F-85 on {s.port}, slave {s.slave_id})"
    try:
        gripper.connect()
        status = gripper.read_status()
    except DeviceError as error:
        todo = (
            f"check the gripper's 24 V supply and its USB/RS-485 adapter, drivers.robotiq.port {s.port} and slave_id "
            f"{s.slave_id}, and that this user may open the port (docs/hardware.md, the serial port)"
        )
        return CheckLine(subject, (fail(str(error), todo),))
    findings = [_activation(status), ok(f"jaws at {status.position} counts"), *_counts(status, s)]
    if status.fault:
        findings.append(_fault(status.fault))
    if status.object_status is ObjectStatus.HOLDING:
        findings.append(warn("the jaws hold something (gOBJ 2)", "take it out: a capture starts with open jaws"))
    return CheckLine(subject, tuple(findings))


def _activation(status: Status) -> Finding:
    if status.activated:
        return ok("activated")
    return ok("not activated: the capture activates it (the jaws sweep open and closed: keep them free)")


def _counts(status: Status, s: RobotiqSettings) -> list[Finding]:
    counts = f"counts open {s.open_count}, closed {s.closed_count}"
    if (s.open_count, s.closed_count) == (DEFAULT.open_count, DEFAULT.closed_count):
        return [warn(f"{counts} (the defaults, not measured)", CALIBRATE)]
    findings = [ok(counts)]
    at_end = status.activated and status.object_status is ObjectStatus.AT_TARGET
    for name, request, count in (("open", FULLY_OPEN, s.open_count), ("closed", FULLY_CLOSED, s.closed_count)):
        if at_end and status.requested == request and abs(status.position - count) > COUNT_TOLERANCE:
            findings.append(warn(f"fully {name} at {status.position} counts, configured {count}", CALIBRATE))
    return findings


def _fault(code: int) -> Finding:
    found = f"fault 0x{code:02X} ({meaning(code)})"
    if code < FIRST_MAJOR:
        return warn(found, "a minor fault clears with its cause; the capture waits for it")
    return warn(found, "the capture's activation clears it; if it comes back, see the 2F-85 manual's fault table")
