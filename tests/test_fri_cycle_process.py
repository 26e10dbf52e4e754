"""The FRI cycle process's life: the operator's Ctrl-C does not reach it, its death is a lost link at
once, and it does not outlive the application (which would leave the robot commanded by nobody).

The driver runs against the controller emulator, as in ``test_fri_link``; no timing is asserted.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
from test_fri_link import REACH_TOLERANCE, ramp, rig, stream, stream_until_fault, until, world

from drivers.errors import LinkLost
from drivers.fri.protocol import FriState
from drivers.fri.udp_socket import free_port

__all__ = ["world"]  # the fixture, for the tests below

ROOT = Path(__file__).resolve().parents[1]


def cycle_process() -> multiprocessing.Process:
    (process,) = [p for p in multiprocessing.active_children() if p.name.startswith("fri-cycle-")]
    return process


def test_ctrl_c_and_sigterm_do_not_reach_the_cycle_process(world) -> None:
    with rig(world) as r:
        process = cycle_process()
        for stop_signal in (signal.SIGINT, signal.SIGTERM):
            os.kill(process.pid, stop_signal)
        commands = ramp(r.arm.read_state().positions, 1.0)
        stream(r.arm, commands)
        assert until(lambda: np.max(np.abs(r.sim_arm.read_state().positions - commands[-1])) < REACH_TOLERANCE)
        assert process.is_alive() and r.emulator.fri_state is FriState.CMD
        r.arm.read_state()  # no fault


def test_a_killed_cycle_process_is_a_lost_link_at_the_next_command(world) -> None:
    with rig(world) as r:
        commands = ramp(r.arm.read_state().positions, 1.0)
        stream(r.arm, commands[:50])
        os.kill(cycle_process().pid, signal.SIGKILL)
        error = stream_until_fault(r.arm, commands[50:])
        assert isinstance(error, LinkLost) and "the FRI cycle process ended" in str(error)
        assert until(lambda: r.emulator.fri_state is FriState.MON)  # the controller stops the robot by itself
        assert r.arm.statistics().answered >= 50  # what it measured stays readable


def test_the_cycle_process_ends_with_the_application(tmp_path: Path) -> None:
    """An application killed outright must not leave its cycle process answering the controller."""
    script = textwrap.dedent(f"""
        import multiprocessing, os, sys
        import numpy as np
        from drivers.fri.link import FriLink
        from drivers.fri.settings import FriSettings
        from drivers.joint_guard import JointLimits

        names = tuple(f"a{{k}}" for k in range(1, 8))
        limits = JointLimits(names, -np.ones(7), np.ones(7), np.ones(7))
        link = FriLink(FriSettings(host="127.0.0.1", port={free_port()}), limits, "fri arm")
        link.open()
        print(multiprocessing.active_children()[0].pid, flush=True)
        os._exit(0)
    """)
    printed, errors = tmp_path / "printed.txt", tmp_path / "errors.txt"
    with printed.open("w") as out, errors.open("w") as err:  # files: a surviving process would hold a pipe open
        done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, stdout=out, stderr=err, timeout=120)
    assert done.returncode == 0, errors.read_text()
    pid = int(printed.read_text())
    assert until(lambda: not _alive(pid), timeout=20.0), f"cycle process {pid} still runs"


def _alive(pid: int) -> bool:
    """Running, not ended (a zombie waiting for its new parent to reap it has ended)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"
