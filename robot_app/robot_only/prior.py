"""Where the robot is at a view: the robot-only session's labels and frames of the same view.

A capture runs the robot-only session's plan with the camera where it was (the spot table relies
on the same), so at a given view the robot covers nearly the same pixels in both, in the same
colours. The robot-only session saw each view twice: in its pass, with the jaws open, and still,
with the jaws closed (the gripper-spot frames). Inside either frame's robot label, a capture's
pixel is robot where it looks as in that frame (light matched, calibration_free/masks/reference_change.py;
the frame and its label first shifted onto the capture's robot, which stands a few mm elsewhere,
and each pixel compared with the frame's robot within ``robot_prior.tolerance`` of it:
calibration_free/masks/alignment.py); where it differs from both, something covers the robot
there: mostly the held object, which the network takes for robot when it looks like a part of the
robot (docs/evaluation.md, "Where ours loses"). Past the labels the network decides only within
``robot_prior.margin`` of the robot seen in them (the jaws, which stand at the object's width,
between open and closed): where the object covers a label's edge, it covers the margin beyond it
too. At views without a label the network decides alone; elsewhere there is no robot.
The labels are kept with the robot-only session's derived data (robot_app/robot_only/cache.py);
the frames are decoded once (robot_app/robot_only/reference_frames.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calibration_free.image_checks import check_image, check_mask
from calibration_free.masks.alignment import best_shift, changed_near, shifted
from calibration_free.masks.motion import grown
from calibration_free.masks.reference_change import LIGHT_EXCLUSION, relit
from robot_app.config import Config
from robot_app.robot_only.cache import derived
from robot_app.robot_only.reference_frames import ReferenceFrames
from robot_app.robot_only.sensor_noise import noise_adapted
from robot_app.robot_only.views import Samples, lazy_samples, samples_by_view
from robot_app.session.errors import SessionError
from robot_app.session.store import PoseRecord, Session, pose_key

Labels = dict[tuple[int, int], np.ndarray]  # (pass, view) -> HxW bool
JAWS = {"open": "", "closed": "_jaws"}  # label -> the robot-only pose's key suffix


@dataclass(frozen=True)
class Reference:
    """A robot-only frame of a view, named by its pose key, and its robot label."""

    key: str
    label: np.ndarray


@dataclass(frozen=True)
class ViewPrior:
    """What the prior knows of one view, taken once when loaded: the comparison per pose is the only cost."""

    references: tuple[Reference, ...]  # the open-jaw pass frame; the closed-jaw still frame where labelled
    silhouette: np.ndarray  # HxW bool, the union of their labels
    unlit: np.ndarray  # the silhouette grown by LIGHT_EXCLUSION and the reach: left out of the light's ratio


@dataclass(frozen=True)
class RobotPrior:
    """The robot-only session's knowledge of every view, applied to a capture's network masks."""

    views: dict[tuple[int, int], ViewPrior]  # empty when off
    frames: ReferenceFrames | None = None  # the robot-only session's frames the references name; None when off
    change_threshold: float = 0.0  # grey levels, inside a label a pixel differing more from its frame is not robot
    margin: float = 0.0  # px at 736x414, how far past the robot seen in the labels the network may add robot
    reach: float = 0.0  # px at 736x414, how far a reference frame and its label may be shifted onto the frame
    tolerance: float = 0.0  # px at 736x414, how far from a pixel, once shifted, the reference may match it

    def limit(self, mask: np.ndarray, pose: PoseRecord, frame: np.ndarray) -> np.ndarray:
        """The robot at ``pose``: ``mask`` (the network's, on ``frame``) where the robot-only
        session cannot tell, the robot-only labels where ``frame`` looks as they do, each label
        and its frame first shifted to where the capture's robot stands."""
        view = self.views.get((pose.pass_index, pose.view_index))
        if view is None or self.frames is None:
            return mask
        check_mask(mask, f"robot mask of {pose.key}", view.silhouette.shape)
        check_image(frame, f"frame of {pose.key}", view.silhouette.shape)
        seen = np.zeros_like(view.silhouette)
        silhouette = np.zeros_like(view.silhouette)
        for ref in view.references:
            reference = relit(frame, self.frames.frame(ref.key), view.unlit)
            shift = best_shift(frame, reference, ref.label, self.reach)
            label = shifted(ref.label, shift)
            change = changed_near(frame, shifted(reference, shift), label, self.change_threshold, self.tolerance)
            seen |= label & ~change
            silhouette |= label
        return seen | (mask & grown(seen, self.margin) & ~silhouette)


NO_PRIOR = RobotPrior({})  # the network's masks as they are (the oracle's truth, the prior turned off)


def load_robot_prior(robot_session: Path, config: Config, samples: Samples | None = None) -> RobotPrior:
    """The prior of ``config``, its change threshold as the session's noise asks, from the robot-only session."""
    session = Session(robot_session)
    labels = robot_labels(session, config, samples)
    prior = noise_adapted(config, session).robot_prior
    views = {view: _view_prior(view, labels, prior.reach) for view in labels["open"]}
    frames = ReferenceFrames(session)
    return RobotPrior(views, frames, prior.change_threshold, prior.margin, prior.reach, prior.tolerance)


def _view_prior(view: tuple[int, int], labels: dict[str, Labels], reach: float) -> ViewPrior:
    references = tuple(
        Reference(pose_key(*view) + suffix, labels[jaws][view]) for jaws, suffix in JAWS.items() if view in labels[jaws]
    )
    silhouette = np.logical_or.reduce([ref.label for ref in references])
    return ViewPrior(references, silhouette, grown(silhouette, LIGHT_EXCLUSION + reach))


def robot_labels(session: Session, config: Config, samples: Samples | None = None) -> dict[str, Labels]:
    """The robot labels of each view of a robot-only session, jaws ``open`` (the pass) and ``closed``
    (the still frame), taken once (from
    ``samples`` when given) and kept with the session's derived data."""
    if session.manifest["kind"] != "robot_only":
        raise SessionError(
            f"{session.directory}: robot labels come from a robot-only session, not a {session.manifest['kind']} one"
        )
    config = noise_adapted(config, session)  # the same threshold, and file, whichever configuration comes in

    def write(path: Path) -> None:
        by_view = samples_by_view(session, (samples or lazy_samples(session, config))())
        open_jaws = {view: s.robot for view, s in by_view.items()}
        closed = {view: s.closed_robot for view, s in by_view.items() if s.closed_robot is not None}
        _write(path, {"open": open_jaws, "closed": closed})

    return derived(session, "robot_labels", ".npz", _depends_on(config), _read, write)


def _depends_on(config: Config) -> dict:
    """Everything a label depends on besides the session's frames."""
    include: dict = {
        "seed": True,
        "flow": True,
        "motion_mask": True,
        "gripper_spots": True,
        "still_background": {"threshold"},
    }
    return config.model_dump(mode="json", include=include)


def _read(path: Path) -> dict[str, Labels]:
    with np.load(path) as stored:
        return _unpacked(stored)


def _write(path: Path, labels: dict[str, Labels]) -> None:
    """Packed bits: a label per view and jaw state."""
    shape = next(iter(labels["open"].values())).shape if labels["open"] else (0, 0)
    arrays: dict[str, np.ndarray] = {}
    for jaws, table in labels.items():
        views = sorted(table)
        arrays[f"{jaws}_views"] = np.array(views, int).reshape(-1, 2)
        arrays[f"{jaws}_bits"] = (
            np.stack([np.packbits(table[v], axis=None) for v in views]) if views else np.zeros((0, 0), np.uint8)
        )
    np.savez_compressed(path, shape=shape, **arrays)


def _unpacked(stored: np.lib.npyio.NpzFile) -> dict[str, Labels]:
    height, width = (int(n) for n in stored["shape"])
    return {
        jaws: {
            (int(p), int(v)): np.unpackbits(bits, count=height * width).reshape(height, width).astype(bool)
            for (p, v), bits in zip(stored[f"{jaws}_views"], stored[f"{jaws}_bits"], strict=True)
        }
        for jaws in JAWS
    }
