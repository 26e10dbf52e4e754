"""Sessions remember how they were made: ``--resume DIR`` alone continues one, from any folder; a resume
that would mix settings is refused with the flags that match the session; a capture that recorded
nothing is taken over by a retry; ``robot-app status`` says where a session stands and what to run."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from capture_rig import BASE, make_rig

from robot_app.capture.capture import Capture
from robot_app.capture.recorder import RecordingInterrupted
from robot_app.config import load_config
from robot_app.session.errors import SessionError
from robot_app.session.origin import resume_config
from robot_app.session.status import session_status
from robot_app.session.store import Session

ROOT = Path(__file__).resolve().parents[1]
QUICK = ["capture.online_segmentation=false", "still_background.refine=false", "recording.poses=2"]


@pytest.fixture(scope="module")
def rig(tmp_path_factory) -> tuple[Path, list[str]]:
    """The rig's folder and the overrides that point at it."""
    root = tmp_path_factory.mktemp("rig")
    return root, make_rig(root)


@pytest.fixture(scope="module")
def killed(rig: tuple[Path, list[str]], tmp_path_factory) -> Path:
    """A capture made in its own folder with paths relative to it, then cut short as a kill leaves it:
    its last poses' lines and folders never written."""
    cell = tmp_path_factory.mktemp("cell")
    (cell / "rig").symlink_to(rig[0])
    relative = ["capture.robot_session=rig/robot_only", "robot_seg.model=rig/robot.pt"]
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(cell)
        Capture(load_config(None, [*BASE, *relative, *QUICK]), Path("s"), "cube", False, None).run()
    out = cell / "s"
    lines = (out / "poses.jsonl").read_text().splitlines()
    (out / "poses.jsonl").write_text(lines[0] + "\n")
    for key in sorted(p.name for p in (out / "poses").iterdir())[1:]:
        shutil.rmtree(out / "poses" / key)
    return out


def test_a_resume_takes_the_sessions_settings_and_paths_and_refuses_others(killed: Path, tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(elsewhere)
        config = resume_config(killed, None, [])
        assert config.capture.robot_session == str(killed.parent / "rig" / "robot_only")
        assert (config.trajectory.n_points, config.recording.poses, config.backend) == (6, 2, "sim")
        moved = resume_config(killed, None, ["drivers.robotiq.port=/dev/ttyUSB7"])  # the cell's wiring may change
        assert moved.drivers.robotiq.port == "/dev/ttyUSB7" and moved.trajectory.n_points == 6
        with pytest.raises(SessionError, match=r"trajectory.n_points 8 here, 6 in the session.*n_points=6$"):
            resume_config(killed, None, ["trajectory.n_points=8"])
        with pytest.raises(SessionError, match=r"backend hil here, sim in the session.*give --backend sim$"):
            resume_config(killed, None, ["backend=hil"])
        with pytest.raises(SessionError, match=r"recording.poses null here, 2 in the session"):
            resume_config(killed, ROOT / "config.yaml", [])


def test_status_says_how_far_a_session_got_and_resume_alone_completes_it(killed: Path, tmp_path: Path) -> None:
    status = session_status(killed)
    assert (status.kind, status.object_name, status.backend) == ("object", "cube", "sim")
    assert (status.recorded, status.planned, status.segmented) == (1, 4, 0)
    shown = _robot_app(["status", str(killed)], tmp_path)
    assert shown.returncode == 0, shown.stderr
    assert "poses: 1 of 4 recorded, 0 segmented, 0 refined" in shown.stdout
    assert f"resumable: robot-app capture --resume {killed}" in shown.stdout
    resumed = _robot_app(["capture", "--resume", str(killed)], tmp_path)  # from another folder, nothing else
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    status = session_status(killed)
    assert (status.recorded, status.planned) == (4, 4)
    assert status.next_step() == f"recorded, not all segmented: robot-app segment {killed}"


def test_a_capture_that_recorded_nothing_is_taken_over_by_a_retry(rig: tuple[Path, list[str]], tmp_path: Path) -> None:
    """The operator stopped at the first hand-over: the folder holds how the capture began and no pose."""

    def operator(question: str) -> str:
        raise KeyboardInterrupt

    out = tmp_path / "handed"
    config = load_config(None, [*rig[1], *QUICK])
    with pytest.raises(RecordingInterrupted):
        Capture(config, out, "cube", False, operator).run()
    with pytest.raises(SessionError, match="exists and is not empty"):
        Capture(config, out, "duck", False, None).run()  # another object's session is not taken over
    Capture(config, out, "cube", False, None).run()
    assert len(Session(out).poses) == 4
    assert "recorded no pose: this capture takes it over" in (out / "session.log").read_text()


def test_a_capture_planned_otherwise_than_its_robot_only_session_is_told_the_flags_that_match(
    rig: tuple[Path, list[str]], tmp_path: Path
) -> None:
    """The rig's robot-only session was planned with 6 views per pass; a capture of 8 is refused before
    anything connects, with the setting and the flag that plan as the session did."""
    config = load_config(None, [*rig[1], *QUICK, "trajectory.n_points=8"])
    told = r"trajectory.n_points 8 here, 6 in the session\), so .*; give --set trajectory.n_points=6 to plan as it did"
    with pytest.raises(SessionError, match=told):
        Capture(config, tmp_path / "planned", "cube", False, None)
    assert not (tmp_path / "planned").exists()


def _robot_app(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "robot_app.cli", *args]
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=600)
