"""``robot-app calibrate-gripper``: the 2F-85's open and closed counts, measured on the free jaws.

Positions map linearly between the count the jaws report fully open and the one fully closed
(``drivers.robotiq.open_count``, ``closed_count``); each gripper ends somewhere near 3 and 230.
The driver's ``calibrate`` closes and opens the jaws fully and takes the two counts; jaws that stop
on something (gOBJ 1 or 2) are refused, and so are jaws that hold something before they move. It
moves the jaws (and an activation first sweeps them), so on the real cell the operator confirms,
as before any motion. Only the gripper is connected (in hil, with the emulated cell behind it).
The counts are printed as configuration lines and ``--set`` arguments: the configuration file is
the operator's, with its comments, and is not rewritten.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

from drivers.errors import LifecycleError
from drivers.gripper import ObjectStatus
from drivers.robotiq.gripper import RobotiqGripper
from robot_app.config import Config, ConfigError
from robot_app.execution.backends import build_devices
from robot_app.execution.first_motion import Confirm, MotionDeclined


@dataclass(frozen=True)
class GripperCalibration:
    open_count: int
    closed_count: int

    def lines(self, config: Config) -> list[str]:
        """What the operator sets: the configuration's lines, or the same as ``--set`` arguments."""
        r = config.drivers.robotiq
        return [
            f"measured: open {self.open_count} counts, closed {self.closed_count} counts "
            f"(configured {r.open_count} and {r.closed_count})",
            "in the configuration file, under drivers: robotiq:",
            f"    open_count: {self.open_count}",
            f"    closed_count: {self.closed_count}",
            f"or on the command line: --set drivers.robotiq.open_count={self.open_count} "
            f"--set drivers.robotiq.closed_count={self.closed_count}",
        ]


def calibrate_gripper(config: Config, confirm: Confirm | None) -> GripperCalibration:
    """Measure the counts; ``confirm`` (on hardware) is asked before the jaws move."""
    if config.backend == "sim":
        raise ConfigError("backend sim: the simulated gripper has no counts; calibrate with --backend hardware or hil")
    devices = build_devices(config)
    try:
        for device in [*devices.extra, devices.gripper]:  # the emulated cell of a hil run, then the gripper
            device.connect()
        gripper = cast(RobotiqGripper, devices.gripper)  # the hil and hardware backends' gripper
        status = gripper.read_status()
        if status.object_status is ObjectStatus.HOLDING:
            raise LifecycleError(gripper.name, "the jaws hold something (gOBJ 2): take it out, then calibrate")
        if confirm is not None and not confirm(_summary(status.activated)):
            raise MotionDeclined("calibration declined: the jaws did not move")
        gripper.enable()
        gripper.activate()
        scale = gripper.calibrate()  # refused (DeviceError) when the jaws stop on something
    finally:
        devices.close()
    return GripperCalibration(scale.count_a, scale.count_b)


def _summary(activated: bool) -> str:
    steps = [] if activated else ["activate the gripper: the jaws sweep fully open and closed"]
    steps.append("close the jaws fully, then open them fully, at the lowest force")
    lines = ["The calibration moves the jaws; keep them free (nothing between the fingers). The gripper will:"]
    return "\n".join([*lines, *(f"  {number}. {step}" for number, step in enumerate(steps, 1))])
