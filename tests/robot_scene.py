"""A textured robot on a textured wall, moved by a few pixels, and sessions of such views on disk
(not a test module): for the robot prior's tolerance of a robot that stands a little elsewhere."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from calibration_free.masks.alignment import Shift, shifted
from robot_app.session.atomic import write_json_atomic
from robot_app.session.store import ROLES_TRIPLE, FrameRecord, PoseRecord, Session
from robot_app.session.writer import SessionWriter
from sim.lighting import illumination_field, sensed
from tests.session_fixtures import sim_manifest

SIZE = (414, 736)
JOINTS = ["axis_joint", "lbr_joint_1", "lbr_joint_2"]  # the linear axis (m) and two arm joints (rad)


def textured(seed: int) -> np.ndarray:
    """Smooth colour blobs at two scales, as walls and robot links show."""
    rng = np.random.default_rng(seed)
    coarse = cv2.resize(rng.uniform(40, 220, (12, 20, 3)).astype(np.float32), SIZE[::-1], interpolation=cv2.INTER_CUBIC)
    fine = cv2.resize(rng.uniform(-25, 25, (60, 100, 3)).astype(np.float32), SIZE[::-1], interpolation=cv2.INTER_CUBIC)
    return np.clip(coarse + fine, 0, 255).astype(np.uint8)


def robot_region(shift: Shift = (0, 0)) -> np.ndarray:
    """An arm from the top border down to a gripper block, moved by ``shift``."""
    region = np.zeros(SIZE, bool)
    region[:260, 330:390] = True
    region[240:320, 300:420] = True
    return shifted(region, shift)


def robot_view(shift: Shift, session_seed: int, light: float = 0.0) -> np.ndarray:
    """The wall with the robot (its own texture) moved by ``shift``, under a session's light
    (``light``: how far it strays from even) and sensor noise."""
    view = textured(0)
    region = robot_region(shift)
    view[region] = shifted(textured(5), shift)[region]
    field = illumination_field(session_seed, SIZE, light) if light > 0 else None
    return sensed(view, field, 2.0, session_seed)


def write_views(directory: Path, kind: str, views: list[tuple[list[float], np.ndarray]]) -> Session:
    """A session of one pass whose view i stands at joints ``views[i][0]`` (every frame) and shows
    ``views[i][1]`` (every frame of its triple)."""
    height, width = views[0][1].shape[:2]
    manifest = sim_manifest(kind, (width, height), JOINTS, False)
    directory.mkdir(parents=True)
    write_json_atomic(directory / "manifest.json", manifest)
    writer = SessionWriter(directory)
    for view, (joints, image) in enumerate(views):
        frames = [
            FrameRecord(role, 3 * view + k, 1000 * (3 * view + k), joints, 0.04, 2)
            for k, role in enumerate(ROLES_TRIPLE)
        ]
        writer.add(
            PoseRecord(f"p0_v{view:04d}", 0, view, view, float(view), frames), dict.fromkeys(ROLES_TRIPLE, image), None
        )
    writer.close()
    return Session(directory)
