"""Object masks on a recorded simulated session, with the simulator's robot mask as the oracle.

The robot network's errors are taken out: what is left is the method's own (flow, motion mask,
spots, post-processing). Measured on this recording (mug, 12 poses at 736x414, DIS medium,
intersection masks, frame gap 8, 14 cm axis swing): ours 0.67 mIoU post-processed (precision 0.72,
recall 0.94), CD_OF 0.25, CD_RGB 0.15 (the robot-only session was recorded under other light). This plan of 12
views moves the arm fast between views; at a frame gap of 3 ours scores 0.73 here, but the
evaluation's 60-view plan needs the gap of 8 (on four of its objects the oracle scores 64 at
gap 8, 53 at gap 3). The bound below leaves room for the flow's run-to-run noise.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from calibration_free.evaluation.scoring import evaluate_object, predict
from calibration_free.flow.registry import create_flow
from calibration_free.image_checks import ImageFormatError
from calibration_free.masks.motion import grown
from drivers.camera import Label
from robot_app.capture.recorder import record_session
from robot_app.config import load_config
from robot_app.evaluation.scoring import annotated, method_settings, oracle_recordings, pose_recordings
from robot_app.robot_only.cache import DERIVED_DIR
from robot_app.robot_only.learning import label_iou
from robot_app.robot_only.prior import RobotPrior, load_robot_prior, robot_labels
from robot_app.robot_only.reference_frames import ReferenceFrames, reference_role
from robot_app.robot_only.spots import load_spots
from robot_app.robot_only.still_background import capture_background, robot_only_background
from robot_app.robot_only.views import session_robot_samples
from robot_app.segmentation.pose import PoseSegmentation
from robot_app.session.errors import SessionError
from robot_app.session.masks import MASKS_LOG, OBJECT_MASK, OBJECT_MASK_RAW, ROBOT_MASK, read_mask
from robot_app.session.store import ROLES_JAWS, Session, read_png

OURS_BOUND = 0.6  # mIoU, post-processed
# the 14 cm swing: with the default 24 cm one, this fast 12-view plan gives ours 0.60 (recall 0.86)
SWING = "trajectory.axis_offset=0.1"
RECORDING = ["trajectory.n_points=12", "recording.poses=6", "metrics.annotated_fraction=1.0", SWING]


@pytest.fixture(scope="module")
def oracle_scores(tmp_path_factory):
    root = tmp_path_factory.mktemp("oracle")
    config = load_config(None, RECORDING)
    for name in (None, "mug"):
        record_session(config, name, root / (name or "robot_only"), lambda plan, seconds: None)
    capture, robot_only = Session(root / "mug"), Session(root / "robot_only")
    poses = annotated(capture, config.metrics.annotated_fraction)
    oracle = oracle_recordings(capture, robot_only, load_spots(root / "robot_only", config), poses)
    return evaluate_object(oracle, create_flow(config.flow), method_settings(config)), root


def oracle_scores_with(root, config, **backgrounds) -> dict:
    """The oracle's scores on the recording with a still background (``background``: the capture's,
    for Ours-BG; ``reference``: the robot-only session's, for Ours)."""
    capture, robot_only = Session(root / "mug"), Session(root / "robot_only")
    poses = annotated(capture, config.metrics.annotated_fraction)
    oracle = oracle_recordings(capture, robot_only, load_spots(root / "robot_only", config), poses)
    recordings = [replace(r, **backgrounds) for r in oracle]
    return evaluate_object(recordings, create_flow(config.flow), method_settings(config))


def test_ours_with_the_true_robot_mask_beats_the_bound_and_the_baselines(oracle_scores) -> None:
    scores, _ = oracle_scores
    ours = scores["Ours-Flow"].postprocessed
    assert ours.iou > OURS_BOUND and ours.recall > 0.9
    assert ours.iou > scores["CD_OF"].postprocessed.iou + 0.2
    assert ours.iou > scores["CD_RGB"].postprocessed.iou + 0.2


def test_every_view_of_the_robot_only_session_has_its_spot_on_the_gripper(oracle_scores) -> None:
    """Spots are found at the gripper, none on the wall: post-processing keeps what lies within
    max_spot_distance (100 px) of the spot. Measured here: the farthest spot is 41 px off."""
    _, root = oracle_scores
    config = load_config(None, ["trajectory.n_points=12", "recording.poses=6"])
    session = Session(root / "robot_only")
    spots = load_spots(root / "robot_only", config)
    assert len(spots) == 12
    for pose in (p for p in session.poses if p.key.endswith("_jaws")):
        x, y = spots[(pose.pass_index, pose.view_index)]
        rows, cols = np.nonzero(session.labels(pose.key, ROLES_JAWS[0]) == Label.GRIPPER)
        assert np.hypot(cols - x, rows - y).min() < 60, f"{pose.key}: spot ({x:.0f}, {y:.0f}) is off the gripper"


def test_the_spot_table_is_kept_per_settings_read_not_recomputed_and_taken_anew_when_damaged(oracle_scores) -> None:
    _, root = oracle_scores
    overrides = ["trajectory.n_points=12", "recording.poses=6"]
    config = load_config(None, overrides)
    spots = load_spots(root / "robot_only", config)
    (cache,) = _derived(root, "spots")
    table = json.loads(cache.read_text())
    table[0][2] += 500.0  # marks the kept x of the first view
    cache.write_text(json.dumps(table))
    first = min(spots)
    assert load_spots(root / "robot_only", config)[first][0] == spots[first][0] + 500.0  # read, not recomputed
    load_spots(root / "robot_only", load_config(None, [*overrides, "gripper_spots.robot_margin=20.0"]))
    assert len(_derived(root, "spots")) == 2 and cache.is_file()  # other settings: a file of their own
    cache.write_text('[[0, 0, "cut')  # as by a crash
    assert load_spots(root / "robot_only", config) == spots  # taken anew


def _derived(root: Path, product: str) -> list[Path]:
    return sorted((root / "robot_only" / DERIVED_DIR).glob(f"{product}-*"))


def test_background_labels_of_the_robot_only_session_are_near_the_true_robot(oracle_scores) -> None:
    """The robot labels the network learns from, against the simulator's robot. Measured on this
    recording of 12 views: 0.79 IoU (on the evaluation's 120 views 0.93: more views, a better median)."""
    _, root = oracle_scores
    session = Session(root / "robot_only")
    iou = label_iou(session_robot_samples(session, load_config(None))[0], session)
    assert iou > 0.7, iou


def test_against_the_still_background_the_oracle_finds_the_object(oracle_scores) -> None:
    """Ours-BG with the true robot mask: what changed against the capture's still background, minus
    the robot, post-processed. Measured on this recording of 12 views: 0.85 mIoU, ours with the flow
    0.65 (on the evaluation's 120-view captures of the mug and the cube: 0.999 and 0.998)."""
    scores, root = oracle_scores
    config = load_config(None, RECORDING)
    with_background = oracle_scores_with(root, config, background=capture_background(Session(root / "mug"), config))
    assert with_background["Ours-BG"].postprocessed.iou > 0.75 > scores["Ours-Flow"].postprocessed.iou


def test_the_robot_prior_keeps_the_robot_and_cuts_away_the_held_object(oracle_scores) -> None:
    """A network that took the whole frame for robot, corrected by the robot-only session's labels
    and frames at the same view: most of the capture's true robot stays, and most of the held
    object goes, off the robot (no label there) and over it (it looks unlike the robot-only frames).
    Measured on this recording: 0.89 of the robot kept (0.80 at the worst pose), 0.02 of the object
    (0.05 at the worst; at a change threshold of 40 with the whole margin the network's: 0.91 and 0.13;
    the limit alone: 0.37 of it off the robot, all of it over it). This fast
    12-view plan gives poor labels (a median of 12 views) and silhouettes that agree at 0.69-0.97
    IoU between the sessions; the evaluation's 60-view plan: 0.90-0.95."""
    _, root = oracle_scores
    config = load_config(None, RECORDING)
    capture = Session(root / "mug")
    prior = load_robot_prior(root / "robot_only", config)
    kept_robot, kept_object = kept(capture, prior)
    assert np.mean(kept_robot) > 0.85 and np.mean(kept_object) < 0.3, (kept_robot, kept_object)


def test_the_closed_jaw_frame_keeps_the_robot_the_jaws_uncover(oracle_scores) -> None:
    """Where the robot-only pass saw its open jaws and the capture, its jaws closed on the object,
    sees the robot behind them, the pixel looks unlike the pass frame: the closed-jaw frame keeps it
    robot. Measured on this recording, with a network that sees no robot: 1120 of those 1208 pixels
    kept with both frames, none with the pass frame alone."""
    _, root = oracle_scores
    config = load_config(None, RECORDING)
    capture, robot_only = Session(root / "mug"), Session(root / "robot_only")
    prior = load_robot_prior(root / "robot_only", config)
    assert all(len(view.references) == 2 for view in prior.views.values())
    open_only = replace(prior, views={k: replace(v, references=v.references[:1]) for k, v in prior.views.items()})
    counts = {"both": 0, "open": 0, "pixels": 0}
    for pose in annotated(capture, 1.0):
        frame = capture.image(pose.key, "pose")
        jaws_then = robot_only.labels(pose.key, "pose") == Label.GRIPPER
        uncovered = jaws_then & (capture.labels(pose.key, "pose") == Label.ROBOT)
        nothing = np.zeros(uncovered.shape, bool)
        counts["both"] += int((prior.limit(nothing, pose, frame) & uncovered).sum())
        counts["open"] += int((open_only.limit(nothing, pose, frame) & uncovered).sum())
        counts["pixels"] += int(uncovered.sum())
    assert counts["pixels"] > 500 and counts["both"] > 0.6 * counts["pixels"] > counts["open"] * 2, counts


def test_past_the_labels_the_network_adds_robot_only_next_to_robot_seen_in_them(oracle_scores) -> None:
    """Where the held object covers a label, the margin past that label's edge is the object's too:
    with a network claiming the whole frame, what the prior keeps outside the labels lies within the
    margin of the robot it saw in them, and little of the held object in that margin stays robot.
    Measured on this recording: 1465 of the 10442 held-object pixels in the margin kept
    (all of them when the whole margin was the network's)."""
    _, root = oracle_scores
    config = load_config(None, RECORDING)
    capture = Session(root / "mug")
    prior = load_robot_prior(root / "robot_only", config)
    counts = {"held in the margin": 0, "kept": 0}
    for pose in annotated(capture, 1.0):
        frame = capture.image(pose.key, "pose")
        view = prior.views[(pose.pass_index, pose.view_index)]
        seen = prior.limit(np.zeros(frame.shape[:2], bool), pose, frame)
        limited = prior.limit(np.ones(frame.shape[:2], bool), pose, frame)
        assert not (limited & ~view.silhouette & ~grown(seen, config.robot_prior.margin)).any(), pose.key
        margin = grown(view.silhouette, config.robot_prior.margin) & ~view.silhouette
        held = margin & (capture.labels(pose.key, "pose") == Label.OBJECT)
        counts["held in the margin"] += int(held.sum())
        counts["kept"] += int((limited & held).sum())
    assert counts["held in the margin"] > 100 and counts["kept"] < 0.5 * counts["held in the margin"], counts


def kept(capture: Session, prior: RobotPrior) -> tuple[list[float], list[float]]:
    """Per annotated pose, the fractions of the true robot and of the held object that ``prior``
    keeps as robot, with a network claiming the whole frame."""
    kept_robot, kept_object = [], []
    for pose in annotated(capture, 1.0):
        labels = capture.labels(pose.key, "pose")
        limited = prior.limit(np.ones(labels.shape, bool), pose, capture.image(pose.key, "pose"))
        robot, held = np.isin(labels, (Label.ROBOT, Label.GRIPPER)), labels == Label.OBJECT
        kept_robot.append((limited & robot).sum() / robot.sum())
        kept_object.append((limited & held).sum() / held.sum())
    return kept_robot, kept_object


def test_the_robot_labels_are_kept_per_settings_and_taken_anew_when_damaged(oracle_scores) -> None:
    _, root = oracle_scores
    config = load_config(None, RECORDING)
    labels = robot_labels(Session(root / "robot_only"), config)
    assert labels["open"] and labels["closed"].keys() == labels["open"].keys()
    (cache,) = _derived(root, "robot_labels")
    with np.load(cache) as stored:
        marked = {name: stored[name] for name in stored.files}
    marked["open_bits"] = np.zeros_like(marked["open_bits"])  # every kept open-jaw label emptied
    np.savez_compressed(cache, **marked)
    assert not any(m.any() for m in robot_labels(Session(root / "robot_only"), config)["open"].values())  # read
    other = load_config(None, [*RECORDING, "still_background.threshold=12.0"])
    assert robot_labels(Session(root / "robot_only"), other)["open"].keys() == labels["open"].keys()
    assert len(_derived(root, "robot_labels")) == 2
    cache.write_bytes(cache.read_bytes()[:100])  # cut short, as by a crash
    again = robot_labels(Session(root / "robot_only"), config)  # taken anew
    assert all(np.array_equal(again[j][v], labels[j][v]) for j in labels for v in labels[j])


def test_the_reference_frames_are_decoded_once_and_written_anew_when_damaged(oracle_scores) -> None:
    _, root = oracle_scores
    session = Session(root / "robot_only")
    frames = ReferenceFrames(session)
    for pose in session.poses:
        assert np.array_equal(frames.frame(pose.key), session.image(pose.key, reference_role(pose.key)))
    (path,) = _derived(root, "reference_frames")
    written = path.stat().st_mtime_ns
    ReferenceFrames(session)
    assert path.stat().st_mtime_ns == written  # mapped, not decoded again
    path.write_bytes(path.read_bytes()[:1000])  # cut short, as by a crash
    last = session.poses[-1].key
    assert np.array_equal(ReferenceFrames(session).frame(last), session.image(last, reference_role(last)))
    session.poses.pop()  # a session of other poses (one resumed, say) has frames of its own
    assert len(ReferenceFrames(session).frames) == len(session.poses) and len(_derived(root, "reference_frames")) == 2


def test_the_robot_prior_refuses_a_mask_of_another_size_and_leaves_unlabelled_views_alone(oracle_scores) -> None:
    _, root = oracle_scores
    capture = Session(root / "mug")
    pose = annotated(capture, 1.0)[0]
    frame = capture.image(pose.key, "pose")
    mask = np.ones(frame.shape[:2], bool)
    prior = load_robot_prior(root / "robot_only", load_config(None, RECORDING))
    with pytest.raises(ImageFormatError, match=f"robot mask of {pose.key}"):
        prior.limit(mask[:-2], pose, frame)
    with pytest.raises(ImageFormatError, match=f"frame of {pose.key}"):
        prior.limit(mask, pose, frame[:, :-2])
    unlabelled = replace(pose, view_index=10_000)  # a view the robot-only session has no label for
    assert prior.limit(mask, unlabelled, frame) is mask


def test_the_online_segmentation_writes_the_robot_mask_the_prior_gives(oracle_scores, tmp_path) -> None:
    """The segmentation the capture runs takes the prior: with a network claiming the whole frame,
    the robot mask written is the prior's, and the object mask stays off it."""
    _, root = oracle_scores
    config = load_config(None, RECORDING)
    capture = Session(shutil.copytree(root / "mug", tmp_path / "mug"))
    prior = load_robot_prior(root / "robot_only", config)
    poses = annotated(capture, 1.0)[:2]
    everywhere = lambda frame: np.ones(frame.shape[:2], bool)  # noqa: E731
    segmentation = PoseSegmentation(config, everywhere, {}, prior=prior)
    assert [p.key for p in segmentation.segment(capture, poses)] == [p.key for p in poses]
    for pose in poses:
        frame = capture.image(pose.key, "pose")
        robot = prior.limit(everywhere(frame), pose, frame)
        assert np.array_equal(read_mask(capture, pose.key, ROBOT_MASK, robot.shape), robot)
        assert not (read_mask(capture, pose.key, OBJECT_MASK_RAW, robot.shape) & robot).any()


def test_online_against_the_robot_only_background_the_oracle_finds_the_object(oracle_scores) -> None:
    """Ours, the capture's online form, with the true robot mask: what differs from the robot-only
    session's still background in the frame's light, minus the robot, post-processed. The two
    sessions were recorded under other light. Measured on this recording of 12 views: 0.87 mIoU
    (recall 1.00; vanilla 0.49, where a median of 12 views leaves robot in the background), ours
    with the flow 0.68."""
    scores, root = oracle_scores
    config = load_config(None, RECORDING)
    capture = Session(root / "mug")
    online = oracle_scores_with(root, config, reference=robot_only_background(Session(root / "robot_only"), config))
    assert online["Ours"].postprocessed.iou > 0.75 > scores["Ours-Flow"].postprocessed.iou
    with pytest.raises(SessionError, match="kind 'object'; the online masks need a robot-only one"):
        robot_only_background(capture, config)


def test_the_online_masks_are_the_ones_the_evaluation_scores_as_ours(oracle_scores, tmp_path, caplog) -> None:
    """The capture's segmentation, given the robot-only session's still background, writes at each
    pose the object mask the evaluation scores as Ours (the same robot mask, spot and change)."""
    _, root = oracle_scores
    config = load_config(None, RECORDING)
    capture, robot_only = Session(shutil.copytree(root / "mug", tmp_path / "mug")), Session(root / "robot_only")
    spots, prior = load_spots(root / "robot_only", config), load_robot_prior(root / "robot_only", config)
    reference = robot_only_background(robot_only, config)
    poses = annotated(capture, 1.0)[:3]
    everywhere = lambda frame: np.ones(frame.shape[:2], bool)  # noqa: E731
    list(PoseSegmentation(config, everywhere, spots, prior=prior, reference=reference).segment(capture, poses))
    recordings = pose_recordings(capture, robot_only, spots, poses, everywhere, (None, reference), prior)
    for pose, recording in zip(poses, recordings, strict=True):
        ours = predict(recording, create_flow(config.flow), method_settings(config))["Ours"]
        written = read_mask(capture, pose.key, OBJECT_MASK, ours.postprocessed.shape)
        assert np.array_equal(written, ours.postprocessed), pose.key
        assert ours.postprocessed.any(), pose.key
    assert "record the robot-only session again" not in caplog.text


def test_poses_the_robot_only_background_does_not_match_take_the_flows_masks(oracle_scores, tmp_path, caplog) -> None:
    """A robot-only background that is not this scene (here: mirrored) makes most of every view
    differ: each pose takes the flow's motion mask, so the capture writes the masks of the flow's
    form and the evaluation scores Ours as Ours-Flow; masks.jsonl marks the poses, the segmentation
    warns once, at the first, with what to do, and counts them at the end."""
    _, root = oracle_scores
    config = load_config(None, RECORDING)
    capture, robot_only = Session(shutil.copytree(root / "mug", tmp_path / "mug")), Session(root / "robot_only")
    flow_form = Session(shutil.copytree(root / "mug", tmp_path / "flow"))
    other = np.ascontiguousarray(robot_only_background(robot_only, config)[:, ::-1])
    poses = annotated(capture, 1.0)[:3]
    nothing = lambda frame: np.zeros(frame.shape[:2], bool)  # noqa: E731
    segmentation = PoseSegmentation(config, nothing, {}, reference=other, reference_source="mirrored")
    assert len(list(segmentation.segment(capture, poses))) == len(poses)
    segmentation.report_fallbacks(len(poses))
    list(PoseSegmentation(config, nothing, {}).segment(flow_form, poses))
    for pose in poses:
        size = capture.image(pose.key, "pose").shape[:2]
        written = read_mask(capture, pose.key, OBJECT_MASK, size)
        assert np.array_equal(written, read_mask(flow_form, pose.key, OBJECT_MASK, size)), pose.key
    assert all(json.loads(line)["fallback"] for line in (capture.directory / MASKS_LOG).read_text().splitlines())
    warnings = [r.getMessage() for r in caplog.records if r.name == "robot_app.segmentation.pose"]
    assert len(warnings) == 2, warnings
    assert f"mirrored no longer matches pose {poses[0].key}" in warnings[0]
    assert "record the robot-only session again" in warnings[0]
    assert warnings[1].startswith("3 of 3 poses took the flow's motion mask")
    recording = pose_recordings(capture, robot_only, {}, poses[:1], nothing, (None, other))[0]
    predictions = predict(recording, create_flow(config.flow), method_settings(config))
    assert np.array_equal(predictions["Ours"].postprocessed, predictions["Ours-Flow"].postprocessed)


def test_the_robot_only_background_is_kept_per_settings_and_taken_anew_when_damaged(oracle_scores) -> None:
    """Every capture, segment run and scoring needs it: taken once per settings, a damaged file taken anew."""
    _, root = oracle_scores
    session, config = Session(root / "robot_only"), load_config(None, RECORDING)
    first = robot_only_background(session, config)
    (cache,) = _derived(root, "still_background")
    assert np.array_equal(read_png(cache, rgb=True), first)
    other = load_config(None, [*RECORDING, "still_background.views=4"])
    assert not np.array_equal(robot_only_background(session, other), first)
    assert len(_derived(root, "still_background")) == 2 and cache.is_file()
    cache.write_bytes(b"not a png")
    assert np.array_equal(robot_only_background(session, config), first)
    assert np.array_equal(read_png(cache, rgb=True), first)
