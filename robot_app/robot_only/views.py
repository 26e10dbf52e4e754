"""The robot-only session's views as robot samples: each view's robot mask and gripper spot.

Both the robot network's training (robot_app/robot_only/learning.py) and the capture's spot table
(robot_app/robot_only/spots.py) read them, so the spot of a view is found the same way for both: from
its jaw frames, on its motion mask. The robot label is what differs from the session's still
background. Views whose flow showed too little motion are skipped with the reason, never
turned into bad data; a view whose jaws showed none keeps its label without a spot (the robot
prior needs every view it can get; training and the spot table take the views with a spot).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np
from tqdm import tqdm

from calibration_free.flow.registry import create_flow, create_jaw_flow
from calibration_free.masks.gripper_spots import NoGripperMotionError
from calibration_free.masks.still_background import BackgroundError
from calibration_free.robot_net.samples import RobotSample, UnusableViewError, background_labels, robot_sample
from robot_app.config import Config
from robot_app.robot_only.sensor_noise import noise_adapted
from robot_app.session.errors import SessionError
from robot_app.session.store import ROLES_JAWS, ROLES_TRIPLE, Session


def session_robot_samples(session: Session, config: Config) -> tuple[list[RobotSample], list[str]]:
    """A robot sample per view that has its triple and its jaw frames; the reasons for the others."""
    if session.manifest["kind"] != "robot_only":
        raise SessionError(
            f"{session.directory}: a {session.manifest['kind']} session; the robot is learnt from a robot-only one"
        )
    flows = create_flow(config.flow), create_jaw_flow(config.flow)
    settings, jaw = config.motion_mask, config.gripper_spots
    rng = np.random.default_rng(config.seed)
    keys = {p.key for p in session.poses}
    samples, skipped = [], []
    triples = [p for p in session.poses if not p.key.endswith("_jaws")]
    for pose in tqdm(triples, desc="robot masks and gripper spots", unit="view"):
        if f"{pose.key}_jaws" not in keys:
            skipped.append(f"{pose.key}: no jaw frames recorded")
            continue
        try:
            triple = tuple(session.image(pose.key, role) for role in ROLES_TRIPLE)
            jaws = tuple(session.image(f"{pose.key}_jaws", role) for role in ROLES_JAWS)
            samples.append(robot_sample(pose.key, flows, triple, jaws, settings, jaw, rng))  # type: ignore[arg-type]
        except (UnusableViewError, NoGripperMotionError) as exc:
            skipped.append(str(exc))
    try:
        return background_labels(samples, noise_adapted(config, session).still_background), skipped
    except BackgroundError as exc:
        raise SessionError(f"{session.directory}: {exc} (the robot labels need more views: record more)") from exc


def samples_line(samples: list[RobotSample], skipped: list[str]) -> str:
    """What a robot-only session gave, for the operator."""
    spotted = sum(s.spot is not None for s in samples)
    return f"{len(samples)} views give robot masks, {spotted} with a gripper spot for training; {len(skipped)} skipped"


Samples = Callable[[], list[RobotSample]]  # the session's samples, taken on the first call only


def lazy_samples(session: Session, config: Config) -> Samples:
    """The per-view tables of a robot-only session (spots, robot labels) share one pass over its
    views, and need none when all of them are cached."""
    return cache(lambda: session_robot_samples(session, config)[0])


def samples_by_view(session: Session, samples: list[RobotSample]) -> dict[tuple[int, int], RobotSample]:
    """Each sample under its (pass, view)."""
    index = {p.key: (p.pass_index, p.view_index) for p in session.poses}
    return {index[sample.key]: sample for sample in samples}
