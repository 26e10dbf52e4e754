"""The live view (Rerun): a short simulated capture with ``--view FILE.rrd``, read back with Rerun's own
reader (its dataframe API); the replay of that session by ``robot-app view``; bad targets refused; and
the background logger, which drops rather than blocks.
"""

from __future__ import annotations

import logging
import threading
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from capture_rig import make_rig
from rerun.chunk import ChunkStore, RrdReader

from calibration_free.robot_net.synthesis import OBJECT, ROBOT
from robot_app.cli import main
from robot_app.live_view.background_logger import BackgroundLogger
from robot_app.live_view.layout import blueprint
from robot_app.live_view.live_view import LiveView
from robot_app.live_view.target import ViewSink, ViewTarget
from robot_app.planning.motion_plan import MotionPlan
from robot_app.session.masks import ROBOT_MASK, SegmentedPose, object_mask, read_mask, segmented_poses
from robot_app.session.store import Session

ENTITIES = {
    "/camera/image",
    "/camera/masks",
    "/camera/spot",
    "/view_sphere/planned",
    "/view_sphere/visited",
    "/view_sphere/segmented",
    "/view_sphere/current",
    "/robot/axis",
    "/robot/joints",
    "/gripper/opening",
    "/gripper/object_status",
}


@pytest.fixture(scope="module")
def captured(tmp_path_factory) -> tuple[Path, Path]:
    """A capture of 2 x 3 poses on the simulated cell, shown live into an .rrd file."""
    root = tmp_path_factory.mktemp("live_view")
    sets = [arg for o in make_rig(root) for arg in ("--set", o)]
    out, rrd = root / "cube", root / "live.rrd"
    assert main(["capture", "--object", "cube", "--out", str(out), "--view", str(rrd), *sets]) == 0
    return out, rrd


def store(rrd: Path) -> ChunkStore:
    return RrdReader(rrd).stream().collect()


def by_pose(recording: ChunkStore, entity: str) -> pa.Table:
    return recording.reader(index="pose", contents=entity).to_arrow_table()


def entities(recording: ChunkStore) -> set[str]:
    return {column.split(":")[0] for column in recording.reader(index="pose").to_arrow_table().column_names}


def masks_shown(recording: ChunkStore) -> dict[int, np.ndarray]:
    """The class-id image the view shows over each pose's frame, by pose index."""
    table = by_pose(recording, "/camera/masks")
    images = table.column("/camera/masks:SegmentationImage:buffer").to_pylist()
    formats = table.column("/camera/masks:SegmentationImage:format").to_pylist()
    return {
        index: np.array(buffer[0], np.uint8).reshape(shape[0]["height"], shape[0]["width"])
        for index, buffer, shape in zip(table.column("pose").to_pylist(), images, formats, strict=True)
    }


def labels_on_disk(session: Session, item: SegmentedPose) -> np.ndarray:
    size = session.image(item.pose.key, "pose").shape[:2]
    labels = np.zeros(size, np.uint8)
    labels[read_mask(session, item.pose.key, ROBOT_MASK, size)] = ROBOT
    labels[object_mask(session, item, size)] = OBJECT
    return labels


def test_a_capture_shown_live_has_every_pose_its_masks_and_the_robot(captured: tuple[Path, Path]) -> None:
    out, rrd = captured
    session = Session(out)
    recording = store(rrd)
    assert ENTITIES <= entities(recording)
    indices = sorted(p.index for p in session.poses)
    assert len(indices) == 6
    assert sorted(by_pose(recording, "/camera/image").column("pose").to_pylist()) == indices
    shown = masks_shown(recording)
    assert sorted(shown) == indices
    item = max(segmented_poses(session), key=lambda s: int(object_mask(session, s, shown[s.pose.index].shape).sum()))
    expected = labels_on_disk(session, item)
    assert (expected == OBJECT).sum() > 0 and (expected == ROBOT).sum() > 0
    np.testing.assert_array_equal(shown[item.pose.index], expected)
    axis = by_pose(recording, "/robot/axis")
    at_last_frame = {p.index: p.frames[-1].joints[0] for p in session.poses}  # the axis: the plan's first joint
    drawn = dict(
        zip(axis.column("pose").to_pylist(), axis.column("/robot/axis:Scalars:scalars").to_pylist(), strict=True)
    )
    assert {k: v[0] for k, v in drawn.items()} == pytest.approx(at_last_frame)


def test_robot_app_view_replays_the_session_into_the_same_layout(
    captured: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, live = captured
    replayed = tmp_path / "replay.rrd"
    assert main(["view", str(out), "--view", str(replayed)]) == 0
    assert "6 poses (6 segmented)" in capsys.readouterr().out
    recording = store(replayed)
    assert ENTITIES | {"/warnings"} <= entities(recording)
    assert len(by_pose(recording, "/camera/image")) == 6
    theirs = masks_shown(store(live))
    assert {k: v.tolist() for k, v in masks_shown(recording).items()} == {k: v.tolist() for k, v in theirs.items()}


def test_the_runs_warnings_go_into_the_view_of_the_session_being_recorded(
    captured: tuple[Path, Path], tmp_path: Path
) -> None:
    out, _ = captured
    rrd = tmp_path / "warned.rrd"
    with LiveView(ViewTarget.parse(str(rrd))) as view:
        view.session(out, MotionPlan.load(out / "plan.json"), None)
        logging.getLogger("robot_app.capture").warning("the jaws slipped at view %d", 3)
        logging.getLogger("robot_app.capture").info("not a warning")
    table = store(rrd).reader(index="log_time", contents="/warnings").to_arrow_table()
    assert [text[0] for text in table.column("/warnings:TextLog:text").to_pylist()] == ["the jaws slipped at view 3"]
    assert [level[0] for level in table.column("/warnings:TextLog:level").to_pylist()] == ["WARN"]
    assert sorted(masks_shown(store(rrd))) == sorted(p.index for p in Session(out).poses)  # followed from disk


def test_a_view_that_names_no_target_and_a_replay_of_no_session_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        main(["capture", "--object", "cube", "--view", "live.txt"])
    assert "'live.txt' is no view" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["view", str(tmp_path), "--view", "serve:70000"])
    assert "'70000' is not a port" in capsys.readouterr().err
    assert main(["view", str(tmp_path), "--view", str(tmp_path / "replay.rrd")]) == 2
    assert "not a session" in capsys.readouterr().err


def test_a_command_of_several_sessions_writes_one_file_per_session(tmp_path: Path) -> None:
    sink = ViewSink(ViewTarget.parse(str(tmp_path / "dry.rrd")), file_per_session=True)
    recording = rr.RecordingStream("robot-app")
    assert sink.connect(recording, "mug", blueprint()) == str(tmp_path / "dry-mug.rrd")
    recording.log("x", rr.Scalars(1.0))
    recording.disconnect()
    assert [r.recording_id for r in RrdReader(tmp_path / "dry-mug.rrd").recordings()] == [recording.get_recording_id()]


def test_the_background_logger_drops_when_full_never_blocks_and_survives_a_failing_job() -> None:
    busy, release = threading.Event(), threading.Event()
    done: list[int] = []
    periodic: list[int] = []
    logger = BackgroundLogger("test-view", capacity=3, periodic=lambda: periodic.append(1), period_s=3600)
    assert logger.submit(lambda: (busy.set(), release.wait()))
    assert busy.wait(60)  # the thread is held in the first job: nothing leaves the queue now
    accepted = [logger.submit(lambda: 1 / 0)] + [logger.submit(lambda k=k: done.append(k)) for k in range(5)]
    assert accepted == [True, True, True, False, False, False]
    assert logger.dropped == 3
    release.set()
    logger.close()
    assert done == [0, 1]  # queued after the failing job, and drawn
    assert periodic  # once more at close
