"""``robot-app check`` against the emulated cell: a healthy cell passes, and each failure that can be
provoked there (a device, the robot network, the robot-only session) fails its own line.

As in ``test_hardware_backend.py``, the hardware backend's ``drivers.*`` keys point at one emulated
cell, started once for the module, with a video file as the camera; a fault injected into an
emulator is undone before the next test. ``--backend hil`` builds its own cell once.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from test_hardware_backend import CAMERA, LOADED_MACHINE, SMALL, write_video
from torch import nn

from calibration_free.robot_net.network import NetworkSpec, save_checkpoint
from drivers.canopen.axis import CanopenAxis
from drivers.fri.protocol import FriState
from drivers.fri.udp_socket import free_port
from robot_app.capture.recorder import camera_settings
from robot_app.cli import main
from robot_app.config import load_config
from robot_app.execution.simulated import EmulatedCell, emulated_cell
from robot_app.planning.planner import Planner
from robot_app.session.atomic import write_json_atomic
from robot_app.session.store import FORMAT

SUBJECTS = ("arm", "linear axis", "gripper", "camera", "robot network", "robot-only session")
DRIVE_FAULT = 0x2310  # CiA 301: continuous over-current


def sets(overrides: list[str]) -> list[str]:
    return [arg for override in overrides for arg in ("--set", override)]


def write_robot_session(directory: Path, overrides: list[str]) -> None:
    """A robot-only session's manifest and plan as ``record`` writes them for ``overrides`` (no frames:
    the check reads neither)."""
    config = load_config(None, overrides)
    directory.mkdir(parents=True)
    Planner(config).plan(views_per_pass=config.recording.poses).save(directory / "plan.json")
    manifest = {"format": FORMAT, "kind": "robot_only", "backend": "hil", "camera": camera_settings(config)}
    write_json_atomic(directory / "manifest.json", manifest)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    """The overrides that point the check at a robot network and a robot-only session made for SMALL + CAMERA."""
    root = tmp_path_factory.mktemp("cell_files")
    save_checkpoint(root / "robot.pt", NetworkSpec("mobilenet_v2", 2, (160, 288)), nn.Linear(1, 1))
    write_robot_session(root / "robot_only", [*SMALL, *CAMERA])
    return [f"robot_seg.model={root / 'robot.pt'}", f"capture.robot_session={root / 'robot_only'}"]


@pytest.fixture(scope="module")
def cell(tmp_path_factory: pytest.TempPathFactory, files: list[str]) -> Iterator[tuple[EmulatedCell, list[str]]]:
    """The running cell, and the overrides that point the hardware backend and the check at it."""
    port = free_port()
    video = write_video(tmp_path_factory.mktemp("camera") / "camera.avi", seconds=20.0)
    with emulated_cell(load_config(None, [*SMALL, f"drivers.fri.port={port}"])) as cell:
        yield (
            cell,
            [
                *SMALL,
                *CAMERA,
                *LOADED_MACHINE,
                *files,
                "drivers.fri.host=127.0.0.1",
                f"drivers.fri.port={port}",
                f"drivers.robotiq.port={cell.gripper.port}",
                "drivers.axis.interface=virtual",
                f"drivers.axis.channel={cell.channel}",
                f"drivers.camera.source={video}",
            ],
        )


def check(overrides: list[str], capsys: pytest.CaptureFixture) -> tuple[int, dict[str, str]]:
    """The exit status and the line of each subject."""
    code = main(["check", "--backend", "hardware", *sets(overrides)])
    lines = capsys.readouterr().out.splitlines()
    by_subject = {subject: next(line for line in lines if line[5:].startswith(subject)) for subject in SUBJECTS}
    assert len([line for line in lines if line[:4] in ("OK  ", "WARN", "FAIL")]) == len(SUBJECTS), lines
    return code, by_subject


def test_a_healthy_cell_passes_and_nothing_moves(cell: tuple[EmulatedCell, list[str]], capsys) -> None:
    emulated, overrides = cell
    arm_before, axis_before = emulated.arm.arm.read_state().positions, emulated.axis.axis.read_state().positions
    written = len(emulated.gripper.requests)
    code, lines = check(overrides, capsys)
    assert code == 0, lines
    assert not any(line.startswith("FAIL") for line in lines.values())
    assert "monitor mode" in lines["arm"] and "cycle 4 ms" in lines["arm"] and "KRL handshake served" in lines["arm"]
    assert (
        "CiA 402 SWITCH ON DISABLED" in lines["linear axis"]
        and "not homed (the capture homes it: method 35, no motion)" in lines["linear axis"]
    )
    assert "not activated: the capture activates it" in lines["gripper"]
    assert "(the defaults, not measured) -> run robot-app calibrate-gripper" in lines["gripper"]
    assert "frames 184x104" in lines["camera"]
    assert lines["robot network"].startswith("OK") and "mobilenet_v2" in lines["robot network"]
    assert lines["robot-only session"].startswith("OK") and "planned as the current plan" in lines["robot-only session"]
    assert emulated.arm.fri_state is FriState.MON and not emulated.gripper.gripper.activated
    assert emulated.axis.drive_state == "SWITCH ON DISABLED" and len(emulated.gripper.requests) == written
    np.testing.assert_allclose(emulated.arm.arm.read_state().positions, arm_before, atol=2e-3)
    np.testing.assert_allclose(emulated.axis.axis.read_state().positions, axis_before, atol=1e-4)


def test_failing_devices_fail_their_own_lines(cell: tuple[EmulatedCell, list[str]], capsys) -> None:
    """A faulted drive, a silent gripper, a controller on another cycle, a missing camera: each its line."""
    emulated, overrides = cell
    emulated.axis.inject_fault(DRIVE_FAULT)
    emulated.gripper.go_silent()
    try:
        broken = ["drivers.fri.cycle=0.005", "drivers.camera.source=/nonexistent.avi", "drivers.robotiq.retries=0"]
        code, lines = check([*overrides, *broken], capsys)
    finally:
        emulated.gripper.restore_link()
        reset_drive(emulated, overrides)
    assert code == 1
    assert lines["arm"].startswith("FAIL") and "the controller runs a 4 ms cycle, configured 5 ms" in lines["arm"]
    assert "-> set the same cycle in the KRL program (FRI_CYCLE_MS) and drivers.fri.cycle" in lines["arm"]
    assert lines["linear axis"].startswith("FAIL") and "drive in FAULT 0x2310" in lines["linear axis"]
    assert "reset the drive's fault" in lines["linear axis"]
    assert lines["gripper"].startswith("FAIL") and "-> check the gripper's 24 V supply" in lines["gripper"]
    assert lines["camera"].startswith("FAIL") and "cannot open it" in lines["camera"]
    assert lines["robot network"].startswith("OK") and lines["robot-only session"].startswith("OK")


def reset_drive(emulated: EmulatedCell, overrides: list[str]) -> None:
    """Clear the injected fault as a drive's own tool would: a fault reset, here through the real driver."""
    config = load_config(None, overrides)
    with CanopenAxis(config.drivers.axis, emulated.axis.axis.limits, config.drivers.fri.cycle) as drive:
        drive.reset_fault()


def test_a_missing_or_damaged_network_and_a_robot_only_session_planned_otherwise_fail(
    cell: tuple[EmulatedCell, list[str]], tmp_path: Path, capsys
) -> None:
    _, overrides = cell
    damaged = tmp_path / "damaged.pt"
    damaged.write_bytes(b"PK\x03\x04 not a whole archive")
    changed = ["trajectory.ellipse.semi_axes=[0.08, 0.05]", f"robot_seg.model={damaged}"]
    code, lines = check([*overrides, *changed, "drivers.fri.realtime_priority=0"], capsys)
    assert code == 1
    assert lines["robot network"].startswith("FAIL") and "damaged.pt: unreadable" in lines["robot network"]
    assert "planned otherwise than this capture" in lines["robot-only session"]
    assert "-> record it: robot-app learn-robot --backend hardware" in lines["robot-only session"]
    assert lines["arm"].startswith("WARN") and "normal priority (drivers.fri.realtime_priority 0)" in lines["arm"]

    code, lines = check([*overrides, f"robot_seg.model={tmp_path / 'none.pt'}", "camera.fps=15"], capsys)
    assert code == 1
    assert "no such file (robot_seg.model) -> train it: robot-app learn-robot" in lines["robot network"]
    assert "recorded with other camera settings" in lines["robot-only session"]
    assert "'fps': 30.0" in lines["robot-only session"] and "'fps': 15.0" in lines["robot-only session"]


def test_a_missing_robot_only_session_fails(cell: tuple[EmulatedCell, list[str]], tmp_path: Path, capsys) -> None:
    _, overrides = cell
    code, lines = check([*overrides, f"capture.robot_session={tmp_path / 'none'}"], capsys)
    assert code == 1 and "not a session (no manifest.json)" in lines["robot-only session"]
    assert [s for s, line in lines.items() if line.startswith("FAIL")] == ["robot-only session"]


def test_the_hil_backend_checks_its_own_emulated_cell(files: list[str], capsys) -> None:
    overrides = [*SMALL, *CAMERA, *files, f"drivers.fri.port={free_port()}", "sim.renderer=tiny"]
    assert main(["check", "--backend", "hil", *sets(overrides)]) == 0
    shown = capsys.readouterr().out
    assert "ready to capture (" in shown and "camera (sim camera): frames 184x104" in shown


def test_the_sim_backend_is_refused(capsys) -> None:
    """The simulated devices are PyBullet's: there is nothing of a cell to check."""
    assert main(["check", "--set", "backend=sim"]) == 2
    assert "run it with --backend hardware, or --backend hil" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["check", "--backend", "sim"])
