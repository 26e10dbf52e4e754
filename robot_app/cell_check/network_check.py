"""The robot network's line: ``robot_seg.model`` is there, is an intact checkpoint of this program, and
was made for the configured encoder, read from its header without loading torch (seconds saved;
the weights themselves load when a capture starts its segmentation)."""

from __future__ import annotations

from pathlib import Path

from calibration_free.robot_net.checkpoint_header import HeaderError, read_header
from robot_app.cell_check.check_line import CheckLine, Finding, fail, ok, warn
from robot_app.config import Config

TRAIN = "train it: robot-app learn-robot (after the robot-only session; docs/hardware.md)"
ROBOT_CLASSES = 2  # background, robot


def check_network(config: Config) -> CheckLine:
    path = Path(config.robot_seg.model)
    return CheckLine(f"robot network ({path})", (_finding(path, config),))


def _finding(path: Path, config: Config) -> Finding:
    if not path.is_file():
        found = "no such file (robot_seg.model)"
        if config.capture.online_segmentation:
            return fail(found, TRAIN)
        return warn(f"{found}, not needed while capture.online_segmentation is false", f"{TRAIN} before segment")
    try:
        spec = read_header(path)["spec"]
    except HeaderError as error:
        return fail(str(error), TRAIN)
    wanted = (config.robot_seg.encoder, ROBOT_CLASSES)
    if (spec["encoder"], spec["classes"]) != wanted:
        made = f"made for encoder {spec['encoder']!r} with {spec['classes']} classes"
        return fail(f"{made}, the configuration asks for {wanted[0]!r} with {wanted[1]}", TRAIN)
    return ok(f"checkpoint of a {spec['encoder']} DeepLabV3+ at {spec['input_size'][0]}x{spec['input_size'][1]} px")
