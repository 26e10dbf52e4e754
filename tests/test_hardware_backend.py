"""``backend: hardware`` as an operator runs it, against the emulated cell standing in for the real one.

The hardware backend builds the real drivers from ``drivers.*``; here those keys point at the
emulated cell (FRI on 127.0.0.1, the gripper's pseudo-terminal, python-can's virtual bus) and the
camera at a video file, so the backend meets a cell with no simulator in the application: what
the operator sees before the first motion, a refused confirmation, a confirmed recording, and an
unattended capture, which needs a simulated hand-over and is refused before anything connects.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest

from drivers.fri.protocol import FriState
from drivers.fri.udp_socket import free_port
from robot_app.cli import main
from robot_app.config import load_config
from robot_app.execution.simulated import EmulatedCell, emulated_cell
from robot_app.session.runs import read_runs
from robot_app.session.store import Session

SMALL = ["trajectory.n_points=6", "trajectory.second_pass=false", "recording.poses=2"]
CAMERA = ["camera.width=184", "camera.height=104", "drivers.camera.zed_side_by_side=false"]
# a loaded test machine stalls: the link settings of hil runs, not the real cell's
LOADED_MACHINE = ["drivers.fri.link_loss_cycles=1000", "drivers.fri.min_quality=bad"]


@pytest.fixture
def cell(tmp_path: Path) -> Iterator[tuple[EmulatedCell, list[str]]]:
    """The running cell, and the --set arguments that point the hardware backend at it."""
    port = free_port()
    with emulated_cell(load_config(None, [*SMALL, f"drivers.fri.port={port}"])) as cell:
        overrides = [
            *SMALL,
            *CAMERA,
            *LOADED_MACHINE,
            "drivers.fri.host=127.0.0.1",
            f"drivers.fri.port={port}",
            f"drivers.robotiq.port={cell.gripper.port}",
            "drivers.axis.interface=virtual",
            f"drivers.axis.channel={cell.channel}",
            f"drivers.camera.source={write_video(tmp_path / 'camera.avi')}",
        ]
        yield cell, [arg for o in overrides for arg in ("--set", o)]


def write_video(path: Path, seconds: float = 120.0, fps: int = 30) -> Path:
    """A grey 184x104 MJPG file with a moving bar: the camera of the cell (its end is the camera unplugged)."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (184, 104))
    for k in range(round(seconds * fps)):
        frame = np.full((104, 184, 3), 128, np.uint8)
        frame[:, k % 184] = 255
        writer.write(frame)
    writer.release()
    return path


def test_a_declined_confirmation_leaves_every_device_disabled_and_nothing_moved(
    cell: tuple[EmulatedCell, list[str]], tmp_path: Path, monkeypatch, capsys
) -> None:
    emulated, sets = cell
    arm_before = emulated.arm.arm.read_state().positions
    axis_before = emulated.axis.axis.read_state().positions
    monkeypatch.setattr("sys.stdin", io.StringIO("n\n"))
    out = tmp_path / "declined"
    assert main(["record", "--backend", "hardware", "--object", "cube", "--out", str(out), *sets]) == 1
    shown = capsys.readouterr()
    assert "Before the first view the robot will:" in shown.out
    assert "home the linear axis (CiA 402 method 35" in shown.out
    assert "activate the gripper: the jaws sweep fully open and closed" in shown.out
    assert "move from where it stands to the start of pass 1" in shown.out
    assert "nothing was enabled and nothing moved" in shown.err and "Traceback" not in shown.err
    assert emulated.arm.fri_state is FriState.MON  # never commanded
    assert not emulated.gripper.gripper.activated
    assert emulated.axis.drive_state == "SWITCH ON DISABLED"
    np.testing.assert_allclose(emulated.arm.arm.read_state().positions, arm_before, atol=2e-3)
    np.testing.assert_allclose(emulated.axis.axis.read_state().positions, axis_before, atol=1e-4)
    assert not out.exists()


def test_a_confirmed_recording_runs_on_the_hardware_backend(
    cell: tuple[EmulatedCell, list[str]], tmp_path: Path, capsys
) -> None:
    """The robot-only recording (no hand-over), confirmed by --yes: the real drivers drive the cell."""
    emulated, sets = cell
    out = tmp_path / "robot_only"
    assert main(["record", "--backend", "hardware", "--yes", "--out", str(out), *sets]) == 0
    shown = capsys.readouterr().out
    assert "Before the first view the robot will:" in shown and "--yes given: starting" in shown
    session = Session(out)
    assert session.manifest["backend"] == "hardware" and not session.has_labels()
    assert len(session.poses) == 4  # two views, each with its jaw frames
    runs = read_runs(out)
    assert len(runs) == 1 and runs[0].stopped is None and runs[0].fri is not None and runs[0].fri.answered > 0
    assert runs[0].camera.delivered_fps is not None
    log = (out / "session.log").read_text()
    assert "session started (robot only, backend hardware)" in log
    assert "the controller is back in monitor mode" in log
    assert emulated.arm.fri_state is FriState.MON and emulated.axis.drive_state == "SWITCH ON DISABLED"


def test_an_unattended_capture_on_hardware_is_refused_before_anything_connects(tmp_path: Path, capsys) -> None:
    """No cell runs here: a connection attempt would fail differently (no FRI measurement, no serial port)."""
    out = tmp_path / "unattended"
    code = main(["capture", "--backend", "hardware", "--unattended", "--object", "mug", "--out", str(out)])
    shown = capsys.readouterr()
    assert code == 2
    assert "without --unattended" in shown.err and "Traceback" not in shown.err
    assert not out.exists()
