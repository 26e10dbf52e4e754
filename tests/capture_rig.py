"""A robot-only session and an untrained robot network for capture tests (not a test module).

The network is untrained: the tests that use the rig test the mechanics, not the masks' quality.
"""

from __future__ import annotations

from pathlib import Path

from calibration_free.robot_net.network import build_network, save_checkpoint
from robot_app.capture.recorder import record_session
from robot_app.config import load_config
from robot_app.robot_network import network_spec

BASE = ["trajectory.n_points=6", "recording.poses=3", "robot_seg.input_size=[64, 112]", "robot_seg.threads=1"]


def make_rig(root: Path) -> list[str]:
    """Overrides pointing at a robot-only session and a robot network made in ``root``."""
    config = load_config(None, BASE)
    record_session(config, None, root / "robot_only", lambda plan, seconds: None)
    spec = network_spec(config, object_class=False)
    save_checkpoint(root / "robot.pt", spec, build_network(spec))
    return [*BASE, f"capture.robot_session={root / 'robot_only'}", f"robot_seg.model={root / 'robot.pt'}"]
