"""``robot-app calibrate-gripper`` against the emulated 2F-85 on a pseudo-terminal: the counts measured on
free jaws, and the refusals (jaws that stop on an object, jaws that hold one, an operator who declines).

The hardware backend's ``drivers.robotiq.port`` points at the emulator, whose jaws end at counts 10
and 220 (not the defaults 3 and 230); ``--backend hil`` calibrates the gripper of its own emulated cell.
"""

from __future__ import annotations

import io
import re
from collections.abc import Iterator

import pytest
import serial
from robotiq_rig import MOTION_TIMEOUT, REPLY_TIMEOUT, Rig, emulated_gripper, until
from test_hardware_backend import SMALL

from drivers.fri.udp_socket import free_port
from drivers.robotiq.gripper import RobotiqGripper
from robot_app.cli import main
from sim.devices.gripper import STROKE

OPEN_COUNT, CLOSED_COUNT = 10, 220
# the manual's example frame "close, full speed and force" and its reply (PROTOCOLS.md)
CLOSE_FULL_SPEED_AND_FORCE = bytes.fromhex("09 10 03 E8 00 03 06 09 00 00 FF FF FF 42 29")
CLOSE_REPLY = bytes.fromhex("09 10 03 E8 00 03 01 30")


@pytest.fixture
def rig() -> Iterator[Rig]:
    with emulated_gripper(open_count=OPEN_COUNT, closed_count=CLOSED_COUNT) as rig:
        yield rig


def calibrate(rig: Rig, *extra: str) -> int:
    timeouts = [f"drivers.robotiq.timeout={REPLY_TIMEOUT}", f"drivers.robotiq.activation_timeout={MOTION_TIMEOUT}"]
    overrides = [f"drivers.robotiq.port={rig.emulator.port}", *timeouts]
    return main(["calibrate-gripper", "--backend", "hardware", *extra, *(a for o in overrides for a in ("--set", o))])


def printed_counts(out: str) -> tuple[int, int]:
    found = re.search(r"--set drivers.robotiq.open_count=(\d+) --set drivers.robotiq.closed_count=(\d+)", out)
    assert found is not None, out
    return int(found[1]), int(found[2])


def test_free_jaws_give_the_counts_at_both_ends(rig: Rig, capsys) -> None:
    assert calibrate(rig, "--yes") == 0
    out = capsys.readouterr().out
    assert "the jaws sweep fully open and closed" in out and "--yes given: starting" in out
    opened, closed = printed_counts(out)
    assert opened == OPEN_COUNT and closed == pytest.approx(CLOSED_COUNT, abs=3)
    assert f"    open_count: {opened}\n    closed_count: {closed}" in out
    assert "(configured 3 and 230)" in out
    assert rig.opening() == pytest.approx(STROKE, abs=0.002)  # the calibration ends open


def test_jaws_that_stop_on_an_object_are_refused(rig: Rig, capsys) -> None:
    with RobotiqGripper(rig.settings()) as gripper:
        gripper.enable()
        gripper.activate()  # so that the command takes it over: no sweep before the object is there
    rig.world.hand_over("cube")
    assert calibrate(rig, "--yes") == 2
    shown = capsys.readouterr()
    assert "calibration: the jaws stopped on contact" in shown.err and "open_count" not in shown.out


def test_jaws_holding_an_object_are_refused_before_anything_moves(rig: Rig, capsys) -> None:
    """Another program left the jaws closed on an object (rGTO set, so gOBJ reports it): nothing is sent."""
    with RobotiqGripper(rig.settings()) as gripper:
        gripper.enable()
        gripper.activate()
    rig.world.hand_over("cube")
    with serial.Serial(rig.emulator.port, 115200, timeout=REPLY_TIMEOUT) as line:
        line.write(CLOSE_FULL_SPEED_AND_FORCE)
        assert line.read(8) == CLOSE_REPLY
    until(lambda: rig.emulator.gripper.read_state().holding, "the jaws to close on the cube")
    written = len(rig.emulator.requests)
    assert calibrate(rig, "--yes") == 2
    shown = capsys.readouterr()
    assert "the jaws hold something (gOBJ 2): take it out, then calibrate" in shown.err
    assert "The calibration moves the jaws" not in shown.out and len(rig.emulator.requests) == written


def test_a_declined_confirmation_moves_nothing(rig: Rig, monkeypatch, capsys) -> None:
    monkeypatch.setattr("sys.stdin", io.StringIO("n\n"))
    assert calibrate(rig) == 1
    shown = capsys.readouterr()
    assert "The calibration moves the jaws; keep them free" in shown.out
    assert "calibration declined: the jaws did not move" in shown.err
    assert rig.emulator.requests == [] and not rig.emulator.gripper.activated


def test_the_hil_backend_calibrates_its_emulated_gripper(capsys) -> None:
    """No confirmation in hil; the emulated cell's jaws end at the configured counts."""
    overrides = [*SMALL, f"drivers.fri.port={free_port()}", "drivers.robotiq.open_count=5"]
    assert main(["calibrate-gripper", "--backend", "hil", *(a for o in overrides for a in ("--set", o))]) == 0
    opened, closed = printed_counts(capsys.readouterr().out)
    assert opened == 5 and closed == pytest.approx(230, abs=3)


def test_the_sim_backend_is_refused(capsys) -> None:
    assert main(["calibrate-gripper", "--set", "backend=sim"]) == 2
    assert "the simulated gripper has no counts" in capsys.readouterr().err
