"""``robot-app check``: the cell as a capture would find it, without moving anything.

Each device is connected on its own (a failing one does not hide the others) and never enabled:
no motion command, no homing, no activation. The devices are built by the backend as for a
capture (``hil``: the real drivers against the emulated cell, which is started first); ``sim``
has no devices of its own to check and is refused. Then the files a capture reads: the robot
network and the robot-only session. A FAIL line is something a capture would stop on.
"""

from __future__ import annotations

from collections.abc import Callable

from drivers.fri.protocol import FriQuality
from robot_app.cell_check.arm_check import check_arm
from robot_app.cell_check.axis_check import check_axis
from robot_app.cell_check.camera_check import check_camera
from robot_app.cell_check.check_line import CheckLine
from robot_app.cell_check.gripper_check import check_gripper
from robot_app.cell_check.network_check import check_network
from robot_app.cell_check.robot_session_check import check_session
from robot_app.config import Config, ConfigError
from robot_app.execution.backends import build_devices

KRL_START_QUALITY = FriQuality.PERFECT  # FRI_CAPTURE's START_QUALITY (docs/krl.md)


def check_cell(config: Config, report: Callable[[CheckLine], None]) -> list[CheckLine]:
    """Every line, each handed to ``report`` as soon as it is known."""
    if config.backend == "sim":
        raise ConfigError(
            "backend sim: robot-app check checks a cell's devices; run it with --backend hardware, or --backend hil "
            "for the real drivers against the emulated cell"
        )
    lines: list[CheckLine] = []

    def add(line: CheckLine) -> None:
        lines.append(line)
        report(line)

    devices = build_devices(config)
    try:
        for device in devices.extra:  # the emulated cell of a hil run; none on hardware
            device.connect()
        start = KRL_START_QUALITY if config.backend == "hardware" else FriQuality[config.hil.fri_start_quality.upper()]
        add(check_arm(devices.arm, start))
        if devices.axis is not None:
            add(check_axis(devices.axis))
        add(check_gripper(devices.gripper))
        add(check_camera(devices.camera))
    finally:
        devices.close()
    add(check_network(config))
    add(check_session(config))
    return lines
