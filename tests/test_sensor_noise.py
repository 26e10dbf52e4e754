"""The camera's noise, measured from the robot-only session's still jaw frames, and the change
thresholds it raises: kept on the default cell (2 grey levels), raised on a noisy one, and then
taken by every reader of the thresholds against that session."""

from __future__ import annotations

import json
import logging
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from calibration_free.evaluation.scoring import evaluate_object
from calibration_free.flow.cache import CachedFlow
from calibration_free.flow.registry import create_flow
from calibration_free.masks.sensor_noise import NoiseError, noise_threshold, pair_noise, sensor_noise
from calibration_free.robot_net.network import build_network, save_checkpoint
from calibration_free.robot_net.samples import background_labels
from drivers.camera import Label
from robot_app.capture.recorder import record_session
from robot_app.config import Config, load_config
from robot_app.evaluation.scoring import annotated, method_settings, oracle_recordings
from robot_app.robot_network import network_spec
from robot_app.robot_only.cache import DERIVED_DIR
from robot_app.robot_only.learning import label_iou
from robot_app.robot_only.prior import RobotPrior, load_robot_prior
from robot_app.robot_only.sensor_noise import noise_adapted, session_noise
from robot_app.robot_only.spots import load_spots
from robot_app.robot_only.still_background import capture_background, robot_only_background
from robot_app.robot_only.views import session_robot_samples
from robot_app.segmentation.pose import PoseSegmentation
from robot_app.session.errors import SessionError
from robot_app.session.store import Session
from tests.robot_scene import robot_view, textured, write_views

# the plan of tests/test_oracle_object_mask.py (12 views), under a camera three times as noisy as the default
NOISY = [
    "trajectory.n_points=12",
    "recording.poses=6",
    "metrics.annotated_fraction=1.0",
    "trajectory.axis_offset=0.1",
    "sim.sensor.noise=6.0",
]


def noisy_pair(noise: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A textured view twice with ``noise`` grey levels each, the second with a block (the jaws,
    1.6 % of the pixels) showing something else."""
    rng = np.random.default_rng(seed)
    first, second = textured(0), textured(0)
    second[250:310, 340:420] = textured(5)[250:310, 340:420]
    return tuple(np.clip(f + rng.normal(0.0, noise, f.shape), 0, 255).round().astype(np.uint8) for f in (first, second))


@pytest.mark.parametrize("noise", [2.0, 4.0, 6.0])
def test_the_noise_of_a_still_pair_is_recovered_despite_what_moved(noise: float) -> None:
    """Measured: 2.08, 4.09, 6.11 (without the block 2.04 and 6.00: the rounding to whole grey levels
    adds 1 % at 2, the block 1.5-2 %)."""
    assert pair_noise(*noisy_pair(noise, 1)) == pytest.approx(noise, rel=0.05)


def test_clipped_pixels_and_a_flickering_pair_do_not_decide() -> None:
    """Pixels saturated in both frames show no noise; a pair whose light changed between its frames
    looks far noisier: the median over pairs takes the others."""
    first, second = noisy_pair(4.0, 2)
    first[:200], second[:200] = 255, 255  # half the view saturated
    assert pair_noise(first, second) == pytest.approx(4.0, rel=0.05)
    flicker = noisy_pair(4.0, 3)
    flicker = flicker[0], np.clip(flicker[1].astype(int) + 12, 0, 255).astype(np.uint8)
    assert pair_noise(*flicker) > 8.0
    assert sensor_noise([noisy_pair(4.0, 4), flicker, noisy_pair(4.0, 5)]) == pytest.approx(4.0, rel=0.05)
    with pytest.raises(NoiseError, match="no pair"):
        sensor_noise([])
    with pytest.raises(NoiseError, match="clipped"):
        pair_noise(np.zeros_like(first), np.zeros_like(first))


def test_the_thresholds_hold_at_the_default_noise_and_rise_with_more() -> None:
    assert noise_threshold(10.0, 2.0, 1) == 10.0 and noise_threshold(20.0, 2.0, 2) == 20.0
    assert noise_threshold(10.0, 2.8, 1) == 10.0  # 3.5 x 2.8 = 9.8
    assert noise_threshold(10.0, 6.0, 1) == 21.0 and noise_threshold(20.0, 6.0, 2) == 29.7


@pytest.fixture(scope="module")
def quiet(tmp_path_factory) -> tuple[Session, Config]:
    """A small robot-only session of the default cell (2 grey levels)."""
    config = load_config(None, ["trajectory.n_points=6", "recording.poses=3"])
    directory = tmp_path_factory.mktemp("quiet") / "robot_only"
    record_session(config, None, directory, lambda plan, seconds: None)
    return Session(directory), config


@pytest.fixture(scope="module")
def noisy(tmp_path_factory) -> tuple[Path, Config]:
    """A robot-only session and a capture of the mug under a camera of 6 grey levels."""
    root = tmp_path_factory.mktemp("noisy")
    config = load_config(None, NOISY)
    for name in (None, "mug"):
        record_session(config, name, root / (name or "robot_only"), lambda plan, seconds: None)
    return root, config


def test_the_default_cell_keeps_the_configured_thresholds(quiet, caplog) -> None:
    """Measured there: 2.06 grey levels."""
    session, config = quiet
    caplog.set_level(logging.INFO, logger="robot_app.robot_only.sensor_noise")
    assert session_noise(session) == pytest.approx(2.0, rel=0.1)
    assert noise_adapted(config, session) is config
    (line,) = [r.getMessage() for r in caplog.records]
    assert "still_background.threshold 10 (kept), robot_prior.change_threshold 20 (kept)" in line


def test_a_noisy_camera_raises_the_thresholds_once_measured_and_kept(noisy, tmp_path, caplog) -> None:
    """Measured there: 6.03 grey levels, thresholds 21.1 and 29.9; a second adaptation changes nothing."""
    root, config = noisy
    session = Session(shutil.copytree(root / "robot_only", tmp_path / "robot_only"))  # not yet adapted to
    caplog.set_level(logging.INFO, logger="robot_app.robot_only.sensor_noise")
    adapted = noise_adapted(config, session)
    assert session_noise(session) == pytest.approx(6.0, rel=0.1)
    assert 19.0 < adapted.still_background.threshold < 23.0 and 27.0 < adapted.robot_prior.change_threshold < 33.0
    assert noise_adapted(adapted, session) == adapted
    (line,) = [r.getMessage() for r in caplog.records]  # logged once for the session
    assert (
        f"sensor noise 6.0 grey levels (robot-only session {session.directory}): still_background.threshold 10 ->"
        in line
    )
    (kept,) = (session.directory / DERIVED_DIR).glob("sensor_noise-*.json")
    kept.write_text(json.dumps({"noise": 2.0}))  # marks the kept value: read, not measured again
    assert noise_adapted(config, session) is config
    kept.unlink()
    assert noise_adapted(config, session) == adapted


def test_a_session_without_jaw_frames_has_no_noise_to_measure(tmp_path) -> None:
    session = write_views(tmp_path / "robot_only", "robot_only", [([0.0, 0.0, 0.0], robot_view((0, 0), 1))])
    with pytest.raises(SessionError, match="no jaw frames to measure the camera's noise"):
        noise_adapted(Config(), session)


def test_against_a_noisy_camera_the_adapted_thresholds_keep_the_masks_free_of_speckle(noisy) -> None:
    """Ours and Ours-BG with the true robot mask on the noisy capture. With the configured 10 grey
    levels the noise passes it at a quarter of the pixels: both raw masks are speckle (precision
    0.04 and 0.05, mIoU 0.57 and 0.57; where the speckle makes the robot-only background look
    mismatched, Ours takes the flow's mask instead, 0.46). At the adapted 21.1: precision 0.64 and
    0.65, mIoU 0.68 and 0.65 (at the default noise: 0.78 and 0.77, mIoU 0.81 and 0.80)."""
    root, config = noisy
    capture, robot_only = Session(root / "mug"), Session(root / "robot_only")
    poses = annotated(capture, 1.0)
    oracle = oracle_recordings(capture, robot_only, load_spots(root / "robot_only", config), poses)
    backgrounds = {"background": capture_background(capture, config)}
    backgrounds["reference"] = robot_only_background(robot_only, config)
    recordings = [replace(r, **backgrounds) for r in oracle]
    flow = CachedFlow(create_flow(config.flow))
    configured = evaluate_object(recordings, flow, method_settings(config))
    adapted = evaluate_object(recordings, flow, method_settings(noise_adapted(config, robot_only)))
    for form in ("Ours", "Ours-BG"):
        assert adapted[form].vanilla.precision > 0.5 > configured[form].vanilla.precision, form
        assert adapted[form].postprocessed.iou > configured[form].postprocessed.iou + 0.05, form


def test_against_a_noisy_camera_the_robot_labels_and_the_prior_keep_the_robot(noisy) -> None:
    """The robot labels with the configured threshold take speckle for robot: well under 0.4 IoU
    against the simulator's robot, above 0.7 adapted (0.79 on the default cell). The prior, a
    network claiming the whole frame, keeps 0.91 of the robot at 20 grey levels and 0.92 at the
    adapted 29.9, with as little of the held object."""
    root, config = noisy
    capture, robot_only = Session(root / "mug"), Session(root / "robot_only")
    samples = session_robot_samples(robot_only, config)[0]
    speckled = background_labels(samples, config.still_background)
    assert label_iou(samples, robot_only) > 0.7 > 0.4 > label_iou(speckled, robot_only)
    prior = load_robot_prior(root / "robot_only", config)
    assert prior.change_threshold == noise_adapted(config, robot_only).robot_prior.change_threshold
    robot, held = kept(capture, prior)
    robot_configured, held_configured = kept(capture, replace(prior, change_threshold=20.0))
    assert robot >= robot_configured > 0.85 and held < held_configured + 0.05


def kept(capture: Session, prior: RobotPrior) -> tuple[float, float]:
    """The share of the true robot and of the held object that ``prior`` keeps as robot, with a
    network claiming the whole frame, pixels pooled over the poses."""
    robot = held = robot_kept = held_kept = 0
    for pose in annotated(capture, 1.0):
        labels = capture.labels(pose.key, "pose")
        limited = prior.limit(np.ones(labels.shape, bool), pose, capture.image(pose.key, "pose"))
        truth_robot, truth_held = np.isin(labels, (Label.ROBOT, Label.GRIPPER)), labels == Label.OBJECT
        robot, held = robot + truth_robot.sum(), held + truth_held.sum()
        robot_kept, held_kept = robot_kept + (limited & truth_robot).sum(), held_kept + (limited & truth_held).sum()
    return robot_kept / robot, held_kept / held


def test_the_segmentation_takes_the_adapted_thresholds(noisy, tmp_path) -> None:
    """What the online worker and the refinement build from the configuration: its change
    threshold and its prior's are the noisy session's."""
    root, config = noisy
    spec = network_spec(config, object_class=False)
    save_checkpoint(tmp_path / "robot.pt", spec, build_network(spec))
    overrides = [f"capture.robot_session={root / 'robot_only'}", f"robot_seg.model={tmp_path / 'robot.pt'}"]
    segmentation = PoseSegmentation.from_config(load_config(None, [*NOISY, *overrides]))
    adapted = noise_adapted(config, Session(root / "robot_only"))
    assert segmentation.still_background.threshold == adapted.still_background.threshold > 10.0
    assert segmentation.prior.change_threshold == adapted.robot_prior.change_threshold > 20.0
