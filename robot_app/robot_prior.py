"""Where the robot can be at a view: the robot-only session's robot label, limiting the network's mask.

A capture runs the robot-only session's plan with the camera where it was (the spot table relies
on the same), so at a given view the robot covers nearly the same pixels in both: the simulator's
silhouettes of the two agree at 0.90-0.95 IoU per view. The network's mask is cut to the view's
label grown by ``robot_prior.margin``. That removes only what the network claims where the
robot-only session saw no robot at all: mostly the held object between and in front of the jaws,
which a robot-coloured object loses to the network (README, "Results"). A view without a label
(skipped in the robot-only session) keeps the network's mask as it is. The labels are cached as
``robot_prior.npz`` in the robot-only session with the settings they were taken with: other
settings take them anew.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calibration_free.image_checks import check_mask
from calibration_free.motion_mask import grown
from robot_app.config import Config
from robot_app.robot_only_views import Samples, lazy_samples, samples_by_view
from robot_app.session import PoseRecord, Session, SessionError

PRIOR_FILE = "robot_prior.npz"
Labels = dict[tuple[int, int], np.ndarray]  # (pass, view) -> HxW bool


@dataclass(frozen=True)
class RobotPrior:
    regions: Labels  # (pass, view) -> where the robot may be: the label, grown; empty when off

    def limit(self, mask: np.ndarray, pose: PoseRecord) -> np.ndarray:
        """``mask`` (the network's robot at ``pose``) without what lies outside the view's region."""
        region = self.regions.get((pose.pass_index, pose.view_index))
        if region is None:
            return mask
        check_mask(mask, f"robot mask of {pose.key}", region.shape)
        return mask & region


NO_PRIOR = RobotPrior({})  # the network's masks as they are (the oracle's truth, the prior turned off)


def load_robot_prior(robot_session: Path, config: Config, samples: Samples | None = None) -> RobotPrior:
    """The prior of ``config`` from the robot-only session; ``NO_PRIOR`` when ``robot_prior.margin`` is null."""
    margin = config.robot_prior.margin
    if margin is None:
        return NO_PRIOR
    labels = robot_labels(Session(robot_session), config, samples)
    return RobotPrior({view: grown(label, margin) for view, label in labels.items()})


def robot_labels(session: Session, config: Config, samples: Samples | None = None) -> Labels:
    """The robot label of each view of a robot-only session, taken once (from ``samples`` when
    given) and cached in the session."""
    if session.manifest["kind"] != "robot_only":
        raise SessionError(
            f"{session.directory}: robot labels come from a robot-only session, not a {session.manifest['kind']} one"
        )
    cache = session.directory / PRIOR_FILE
    settings = json.dumps(_settings(config), sort_keys=True)
    labels = _cached(cache, settings)
    if labels is None:
        taken = (samples or lazy_samples(session, config))()
        labels = {view: sample.robot for view, sample in samples_by_view(session, taken).items()}
        _write(cache, settings, labels)
    return labels


def _cached(cache: Path, settings: str) -> Labels | None:
    """The cached labels if they were taken with ``settings``; None if absent, stale or unreadable
    (a cache is derived data: it is taken anew, never trusted half-read)."""
    try:
        with np.load(cache) as stored:
            return _unpacked(stored) if str(stored["settings"]) == settings else None
    except (OSError, ValueError, KeyError, zipfile.BadZipFile):
        return None


def _settings(config: Config) -> dict:
    """Everything a label depends on besides the session's frames (the spots decide which views are kept)."""
    include = {
        "seed": True,
        "flow": True,
        "motion_mask": True,
        "gripper_spots": True,
        "still_background": {"threshold"},
        "robot_seg": {"label_mode", "label_min_part"},
    }
    return config.model_dump(mode="json", include=include)


def _write(cache: Path, settings: str, labels: Labels) -> None:
    """Packed bits, via a temporary file and a rename: a reader sees the old table or the new one."""
    views = sorted(labels)
    shape = next(iter(labels.values())).shape if labels else (0, 0)
    packed = np.stack([np.packbits(labels[v], axis=None) for v in views]) if views else np.zeros((0, 0), np.uint8)
    fd, tmp = tempfile.mkstemp(dir=cache.parent, prefix=f".{cache.name}.", suffix=".npz")
    with os.fdopen(fd, "wb") as handle:
        np.savez_compressed(
            handle, settings=settings, views=np.array(views, int).reshape(-1, 2), shape=shape, bits=packed
        )
    os.replace(tmp, cache)


def _unpacked(stored: np.lib.npyio.NpzFile) -> Labels:
    height, width = (int(n) for n in stored["shape"])
    return {
        (int(p), int(v)): np.unpackbits(bits, count=height * width).reshape(height, width).astype(bool)
        for (p, v), bits in zip(stored["views"], stored["bits"], strict=True)
    }
