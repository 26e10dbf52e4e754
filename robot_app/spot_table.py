"""Gripper spots per view, from the robot-only session, for the capture's post-processing.

The spot of a view (where the held object sits in the image) was found once, with the jaws moved
at that very pose during the robot-only recording (paper, section 3.3: "these spots are now being
used as estimation of the object's position"). A capture runs the same plan with the camera where
it was, so the view's spot holds there too. The table is cached as ``spots.json`` in the
robot-only session.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from calibration_free.gripper_spots import NoGripperMotionError, jaw_spot
from robot_app.config import Config
from robot_app.method_settings import motion_mask_settings, optical_flow
from robot_app.session import ROLES_JAWS, Session, SessionError, write_json_atomic

SPOTS_FILE = "spots.json"
Spots = dict[tuple[int, int], tuple[float, float]]  # (pass, view) -> (x, y) px


def spot_table(session: Session, config: Config) -> Spots:
    """The spots of a robot-only session's views, computed once and cached in the session."""
    if session.manifest["kind"] != "robot_only":
        raise SessionError(
            f"{session.directory}: gripper spots come from a robot-only session, not a {session.manifest['kind']} one"
        )
    cache = session.directory / SPOTS_FILE
    if cache.exists():
        return {(int(p), int(v)): (float(x), float(y)) for p, v, x, y in json.loads(cache.read_text())}
    spots = _compute(session, config)
    write_json_atomic(cache, [[p, v, x, y] for (p, v), (x, y) in sorted(spots.items())])
    return spots


def _compute(session: Session, config: Config) -> Spots:
    flow, settings = optical_flow(config), motion_mask_settings(config)
    spots: Spots = {}
    for pose in tqdm([p for p in session.poses if p.key.endswith("_jaws")], desc="gripper spots", unit="view"):
        opened, closed = (session.image(pose.key, role) for role in ROLES_JAWS)
        rng = np.random.default_rng((config.seed, pose.pass_index, pose.view_index))
        try:
            spot = jaw_spot(flow, opened, closed, settings, rng, config.gripper_spots.min_part_area)
        except NoGripperMotionError:
            continue  # this view's jaws moved out of sight: its captures keep all near components
        spots[(pose.pass_index, pose.view_index)] = spot.point
    return spots


def load_spots(robot_session: Path, config: Config) -> Spots:
    return spot_table(Session(robot_session), config)


def nearest_spot(spots: Spots, pass_index: int, view_index: int) -> tuple[float, float] | None:
    """The view's spot, else that of the nearest view of the same pass with one (neighbouring views
    differ by a few degrees and centimetres), else None."""
    if (pass_index, view_index) in spots:
        return spots[(pass_index, view_index)]
    same_pass = [v for p, v in spots if p == pass_index]
    if not same_pass:
        return None
    return spots[(pass_index, min(same_pass, key=lambda v: abs(v - view_index)))]
