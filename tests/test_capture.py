"""Capture sessions end to end: sim and hil, online segmentation, the refinement against the
capture's still background, export, resume, a lost object, an unreadable frame met by the segmentation.

The robot network here is untrained (the mechanics are under test, not its quality, which the
benchmarks measure); the robot-only session is recorded by the tests themselves.
"""

from __future__ import annotations

import logging
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from capture_rig import make_rig
from pycocotools.coco import COCO
from terminal import CTRL_C, Terminal

from robot_app.capture.capture import Capture
from robot_app.capture.recorder import RecordingInterrupted
from robot_app.config import Config, load_config
from robot_app.execution.backends import build_devices
from robot_app.export.coco import export_coco
from robot_app.segmentation.online_worker import segment_session
from robot_app.segmentation.refinement import refine_session
from robot_app.session.errors import SessionError
from robot_app.session.masks import MASKS_LOG, capture_poses, refined_keys, segmented_poses
from robot_app.session.runs import read_runs
from robot_app.session.store import Session


@pytest.fixture(scope="module")
def rig(tmp_path_factory) -> list[str]:
    return make_rig(tmp_path_factory.mktemp("rig"))


def config_for(rig: list[str], *more: str) -> Config:
    return load_config(None, [*rig, *more])


def check_complete(out: Path, views: int) -> Session:
    session = Session(out)
    keys = [p.key for p in session.poses]
    assert sorted(keys) == sorted(set(keys)) and len(keys) == views
    assert len(segmented_poses(session)) == views
    assert not list((out / "poses").glob(".*"))  # no partial pose left behind
    assert all(f.gripper_status == 2 for p in session.poses for f in p.frames)  # held in every frame
    return session


@pytest.mark.parametrize("backend", ["sim", "hil"])
def test_capture_end_to_end_and_export(rig: list[str], tmp_path: Path, backend: str) -> None:
    out = tmp_path / "cube"
    config = config_for(rig, f"backend={backend}")
    result = Capture(config, out, "cube", resume=False, ask=None).run()
    assert (result.recorded, result.segmented) == (6, 6)
    session = check_complete(out, 6)
    assert {p.pass_index for p in session.poses} == {0, 1}
    assert refined_keys(session) == {p.key for p in session.poses}  # the dataset's masks: against the background
    kept = "still_background.threshold 10 (kept), robot_prior.change_threshold 20 (kept)"  # the camera's noise
    assert kept in (out / "session.log").read_text()
    summary = export_coco(session, tmp_path / "coco")
    dataset = COCO(str(summary.out / "annotations.json"))
    assert len(dataset.getImgIds()) == 6
    assert [c["name"] for c in dataset.loadCats(dataset.getCatIds())] == ["cube", "robot"]


def test_a_killed_capture_resumes_from_its_last_complete_pose(rig: list[str], tmp_path: Path) -> None:
    out = tmp_path / "killed"
    sets = [arg for o in [*rig, "recording.poses=4", "sim.realtime=true"] for arg in ("--set", o)]
    command = [sys.executable, "-m", "robot_app.cli", "capture", "--object", "cube", "--out", str(out), *sets]
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and _lines(out / "poses.jsonl") < 2:
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    assert 2 <= _lines(out / "poses.jsonl") < 8, "killed too late: the capture had finished"
    with pytest.raises(SessionError, match="views left to record; resume it before refining"):
        refine_session(out, config_for(rig, "recording.poses=4"))
    resumed = subprocess.run(
        [*command[:4], "--resume", str(out), *sets], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert "resuming 'cube'" in resumed.stdout
    assert refined_keys(check_complete(out, 8)) == {p.key for p in capture_poses(Session(out))}


def test_a_refinement_cut_short_goes_on_with_the_poses_it_had_not_done(rig: list[str], tmp_path: Path) -> None:
    """A crash during the refinement leaves the poses it finished refined (their lines in
    masks.jsonl, written last); the next run refines only the rest, and a third finds nothing to do."""
    out = tmp_path / "refined"
    config = config_for(rig)
    Capture(config, out, "cube", resume=False, ask=None).run()
    log = out / MASKS_LOG
    lines = log.read_text().splitlines()
    log.write_text("\n".join(lines[:-2]) + "\n")  # the last two refined poses' lines never written
    poses = capture_poses(Session(out))
    assert refined_keys(Session(out)) == {p.key for p in poses[:-2]}
    assert refine_session(out, config) == 2
    assert refined_keys(Session(out)) == {p.key for p in poses}
    assert refine_session(out, config) == 0


def _lines(path: Path) -> int:
    return len(path.read_text().splitlines()) if path.exists() else 0


@pytest.mark.timeout(900)  # a check, two hil runs, status and export in subprocesses, on a loaded machine
def test_an_operator_captures_in_a_terminal_stops_with_ctrl_c_and_resumes_as_printed(
    rig: list[str], tmp_path: Path
) -> None:
    """In hil, as an operator at a terminal, attended: the cell is checked, the first motion is confirmed, each
    hand-over prompt answered; Ctrl-C mid-pass reaches every process of the command (the FRI cycle, the render
    server, the segmentation worker) and only the application acts on it. The robot brakes within its limits
    (the emulated controller never drops out of command mode on its own: it would refuse a step beyond them),
    the FRI link stays up until the controller is back in monitor mode, a second Ctrl-C changes nothing, nothing
    prints a traceback. ``status`` says the session is resumable and how; the printed resume command, pasted as
    printed, asks for the hand-over again (each hil run starts a new emulated cell, its jaws empty), then for
    the re-grasp, and completes the session, which exports."""
    out = tmp_path / "stopped"
    sets = [arg for o in [*rig, "recording.poses=4", "still_background.refine=false"] for arg in ("--set", o)]
    cli = [sys.executable, "-m", "robot_app.cli"]
    checked = subprocess.run(
        [*cli, "check", "--backend", "hil", *sets], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert checked.returncode == 0, checked.stdout + checked.stderr
    subjects = [line.split(":")[0][5:] for line in checked.stdout.splitlines() if line[:4] in ("OK  ", "WARN")]
    assert [s.split(" (")[0] for s in subjects] == [
        *("arm", "linear axis", "gripper", "camera", "robot network", "robot-only session")
    ], checked.stdout
    assert "ready to capture" in checked.stdout and "FAIL" not in checked.stdout
    terminal = Terminal([*cli, "capture", "--backend", "hil", "--object", "cube", "--out", str(out), *sets], tmp_path)
    _answer(terminal, "Press Enter to start moving", 1)
    _answer(terminal, "Hold the cube between the open jaws (attempt 1); press Enter.", 1)
    terminal.wait_for(lambda: _lines(out / "poses.jsonl") >= 2, "pose recorded in the first pass", 300)
    terminal.press(CTRL_C)
    terminal.wait_for(lambda: "stopping" in terminal.output(), "reaction to Ctrl-C", 60)
    terminal.press(CTRL_C)
    assert terminal.wait(180) == 130, terminal.tail()
    shown = terminal.output()
    assert "Traceback" not in shown and "KeyboardInterrupt" not in shown, shown[-3000:]
    assert "stopped: the robot braked to rest within its limits" in shown and "the gripper holds the cube" in shown
    assert "FRI link: answer rate" in shown
    assert f"or let the simulator hand the object over: robot-app capture --resume {out} --unattended" in shown
    log = (out / "session.log").read_text()
    assert "braked to rest" in log and "already stopping" in log
    assert "the controller is back in monitor mode" in log
    assert "emulated FRI controller left command mode" not in log  # no drop: no refused step, no lost link
    runs = read_runs(out)
    assert len(runs) == 1 and runs[0].stopped is not None and runs[0].fri is not None
    hint = next(line for line in shown.splitlines() if line.startswith("continue with: "))
    resume = shlex.split(hint.removeprefix("continue with: "))
    assert resume == ["robot-app", "capture", "--resume", str(out)]

    status = subprocess.run([*cli, "status", str(out)], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert status.returncode == 0, status.stderr
    assert "capture of 'cube', backend hil" in status.stdout and f"resumable: {shlex.join(resume)}" in status.stdout
    assert f"last run ended early: {runs[0].stopped}" in status.stdout

    terminal = Terminal([*cli, *resume[1:]], tmp_path)
    _answer(terminal, "Press Enter to start moving", 1)
    _answer(terminal, "Hold the cube between the open jaws (attempt 1); press Enter.", 1)  # a new emulated cell
    _answer(terminal, "Take the cube out of the open jaws; press Enter.", 1)
    _answer(terminal, "Hold the cube, turned 180 degrees", 1)
    assert terminal.wait(600) == 0, terminal.tail()
    check_complete(out, 8)
    assert len(read_runs(out)) == 2 and read_runs(out)[1].stopped is None
    exported = subprocess.run([*cli, "export", str(out)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert exported.returncode == 0, exported.stderr
    assert "8 images" in exported.stdout


def _answer(terminal: Terminal, prompt: str, times: int) -> None:
    """Press Enter once the terminal shows ``prompt`` for the ``times``-th time."""
    terminal.wait_for(lambda: terminal.output().count(prompt) >= times, f"prompt {prompt!r}", 300)
    terminal.press(b"\r")


def test_ctrl_c_at_a_hand_over_prompt_says_nothing_was_held_and_leaves_a_resumable_session(
    rig: list[str], tmp_path: Path
) -> None:
    """Attended, the operator presses Ctrl-C at the first hand-over prompt (``input`` raises then)."""
    asked: list[str] = []

    def operator(question: str) -> str:
        asked.append(question)
        raise KeyboardInterrupt

    out = tmp_path / "at_prompt"
    capture = Capture(config_for(rig, "capture.online_segmentation=false"), out, "cube", resume=False, ask=operator)
    with pytest.raises(RecordingInterrupted) as stopped:
        capture.run()
    assert asked and asked[0].startswith("Hold the cube")
    assert str(stopped.value) == "the arm and the axis were at rest (no motion in progress); the gripper holds nothing"
    assert read_runs(out)[0].stopped == str(stopped.value)
    Capture(config_for(rig, "capture.online_segmentation=false"), out, None, resume=True, ask=None).run()
    check_complete(out, 6)


def test_a_resume_is_refused_when_backend_camera_or_plan_differ(rig: list[str], tmp_path: Path) -> None:
    out = tmp_path / "done"
    Capture(config_for(rig, "capture.online_segmentation=false"), out, "cube", resume=False, ask=None).run()
    with pytest.raises(SessionError, match="camera settings differ"):
        Capture(config_for(rig, "camera.fps=15"), out, None, resume=True, ask=None)
    with pytest.raises(SessionError, match="the plan differs"):
        Capture(config_for(rig, "trajectory.ellipse.semi_axes=[0.08, 0.05]"), out, None, resume=True, ask=None)
    with pytest.raises(SessionError, match="captures 'cube', not 'duck'"):
        Capture(config_for(rig), out, "duck", resume=True, ask=None)
    with pytest.raises(SessionError, match="recorded on backend sim, this run is on hil: resume it with --backend sim"):
        Capture(config_for(rig, "backend=hil"), out, None, resume=True, ask=None)


def test_a_lost_object_pauses_asks_and_the_pass_goes_on(rig: list[str], tmp_path: Path, caplog) -> None:
    config = config_for(rig, "recording.poses=6", "trajectory.second_pass=false", "capture.online_segmentation=false")
    out = tmp_path / "lost"
    capture = Capture(config, out, "cube", resume=False, ask=None)
    with build_devices(config) as devices:

        def drop_after_two_poses() -> None:  # the object slips out of the jaws mid-pass
            while _lines(out / "poses.jsonl") < 2:
                time.sleep(0.01)
            with devices.world.lock:
                devices.world.remove_object()

        threading.Thread(target=drop_after_two_poses, daemon=True).start()
        with caplog.at_level(logging.WARNING):
            result = capture.run(devices)
    assert any("was lost" in r.message for r in caplog.records)
    assert result.recorded == 6
    session = Session(out)
    assert [p.view_index for p in session.poses] == sorted(p.view_index for p in session.poses)
    assert all(f.gripper_status == 2 for p in session.poses for f in p.frames)  # nothing recorded while lost


def test_capture_refuses_without_a_robot_network(rig: list[str], tmp_path: Path) -> None:
    with pytest.raises(SessionError, match="run `robot-app learn-robot` first"):
        Capture(config_for(rig, f"robot_seg.model={tmp_path / 'none.pt'}"), tmp_path / "x", "cube", False, None)
    assert not os.path.exists(tmp_path / "x")


def test_segmentation_stops_at_an_unreadable_frame_and_keeps_what_it_did(rig: list[str], tmp_path: Path) -> None:
    """Poses are read ahead of the one being segmented; the failure still comes at the bad pose,
    with every earlier pose's masks written, and a later run does the rest."""
    out = tmp_path / "unreadable"
    config = config_for(rig, "capture.online_segmentation=false", "still_background.refine=false")
    Capture(config, out, "cube", resume=False, ask=None).run()
    poses = capture_poses(Session(out))
    bad = out / "poses" / poses[3].key / "next.png"
    intact = bad.read_bytes()
    bad.write_bytes(intact[:100])
    with pytest.raises(SessionError, match=f"{bad}: missing or not an image"):
        segment_session(out, config)
    assert [s.pose.key for s in segmented_poses(Session(out))] == [p.key for p in poses[:3]]
    bad.write_bytes(intact)
    assert segment_session(out, config) == len(poses) - 3
    check_complete(out, len(poses))


def test_capture_refuses_a_robot_only_session_planned_otherwise(rig: list[str], tmp_path: Path) -> None:
    """Its spots and robot labels are per view: another trajectory would give them to other poses."""
    with pytest.raises(SessionError, match=r"planned otherwise than this capture \(6 of the 6 views they share differ"):
        Capture(config_for(rig, "trajectory.ellipse.semi_axes=[0.08, 0.05]"), tmp_path / "x", "cube", False, None)
    assert not os.path.exists(tmp_path / "x")


def test_an_unknown_object_is_refused_before_anything_connects(rig: list[str], tmp_path: Path) -> None:
    """A misspelt name in simulation: refused at once, attended or not, with no session left behind."""
    out = tmp_path / "mugg"
    for ask in (None, lambda question: ""):
        with pytest.raises(SessionError, match=r"object 'mugg': not a known model .* cannot hand it over"):
            Capture(config_for(rig), out, "mugg", resume=False, ask=ask)
    assert not out.exists()


def test_an_attended_capture_in_a_simulated_cell_gets_the_object_when_the_operator_answers(
    rig: list[str], tmp_path: Path
) -> None:
    """As at the cell: each prompt answered (Enter), the simulator does what was asked, so the jaws close on
    the object at every hand-over and the capture completes."""
    asked: list[str] = []

    def operator(question: str) -> str:
        asked.append(question)
        return ""

    out = tmp_path / "attended"
    Capture(config_for(rig, "capture.online_segmentation=false"), out, "cube", resume=False, ask=operator).run()
    check_complete(out, 6)
    assert [q.split(" ")[0] for q in asked] == ["Hold", "Take", "Hold"]
