"""The FRI link over real UDP on 127.0.0.1: a bare controller socket for the protocol rules, then the
FriArm driver against the controller emulator moving the PyBullet arm, with the faults it injects.

No timing is asserted: the cycle runs in its own process, the emulator is the clock, and the
thresholds are generous (link loss after 1 s, 50 misses in a row before monitor mode) except in
the test about that threshold, so a stalled test machine cannot fail a test.
"""

from __future__ import annotations

import contextlib
import itertools
import socket
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pytest

from drivers.device import DeviceState
from drivers.errors import CommunicationError, DeviceError, DeviceFault, LimitViolation, LinkLost, ProtocolError
from drivers.fri.arm import FriArm
from drivers.fri.link import FriLink
from drivers.fri.protocol import CommandFlags, FriQuality, FriState, new_measurement, pack, unpack_command
from drivers.fri.settings import FriSettings
from drivers.fri.udp_socket import free_port
from drivers.joint_guard import JointLimits
from robot_app.config import load_config
from robot_app.execution.simulated import sim_world
from robot_app.planning.robot_model import robot_spec
from sim.devices.arm import SimArm
from sim.devices.joints import joint_limits
from sim.emulators.fri import FriEmulator, FriEmulatorSettings
from sim.realtime_stepper import RealTimeStepper
from sim.world import SimWorld

CYCLE = 0.004  # s
STALL_PROOF_WINDOW = 1250  # cycles of the emulator's quality window (5 s)
CONFIG = load_config(None, ["sim.renderer=tiny", "sim.background.kind=plain"])
ARM_JOINTS = robot_spec("lbr4_robotiq").arm_joints
OFFSETS = np.array([0.3, -0.2, 0.2, 0.3, -0.3, 0.3, 0.4])  # rad, a small motion of every joint
HOLD_TOLERANCE = 2e-3  # rad the PyBullet arm may drift while it holds
REACH_TOLERANCE = 5e-3  # rad between the arm at rest and the last command
STEP_TOLERANCE = 5e-3  # rad the ramp moves in a few cycles (a reading may be that old)


def until(condition: Callable[[], bool], timeout: float = 10.0) -> bool:
    """Poll ``condition`` (a bound for a stalled machine, not a timing requirement)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def ramp(start: np.ndarray, duration: float) -> list[np.ndarray]:
    """One command per cycle along a cosine ramp from ``start`` to ``start + OFFSETS``."""
    n = round(duration / CYCLE)
    return [start + OFFSETS * (1 - np.cos(np.pi * k / n)) / 2 for k in range(1, n + 1)]


def stream(arm: FriArm, commands: list[np.ndarray]) -> None:
    """``command`` paces itself to the cycle: a stalled test slows the ramp down, it never jumps."""
    for q in commands:
        arm.command(q)


def stream_until_fault(arm: FriArm, commands: list[np.ndarray]) -> DeviceError:
    with pytest.raises(DeviceError) as raised:
        stream(arm, commands)
    return raised.value


@pytest.fixture
def world() -> Iterator[SimWorld]:
    world = sim_world(CONFIG)
    yield world
    world.close()


@pytest.fixture(scope="module")
def limits() -> JointLimits:
    """The URDF's limits of the 7 joints, as PyBullet loads them."""
    world = sim_world(CONFIG)
    yield joint_limits(world, ARM_JOINTS)
    world.close()


def link_settings(port: int, **overrides: object) -> FriSettings:
    """Generous thresholds (see the module docstring) unless a test overrides them."""
    values = {"host": "127.0.0.1", "port": port, "cycle": CYCLE, "min_quality": "bad", "link_loss_cycles": 250}
    return FriSettings(**(values | overrides))


# the protocol rules, against a bare controller socket


class Controller:
    """A bare socket playing the controller: one measurement out, its answer back."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(5.0)
        self.pc = ("127.0.0.1", port)

    def exchange(self, seq: int, cmd_position: np.ndarray, offset: np.ndarray) -> np.ndarray:
        m = new_measurement()
        m["sendSeqCount"], m["state"], m["desiredMsrSampleTime"] = seq, FriState.MON, CYCLE
        m["cmdJntPos"], m["cmdJntPosFriOffset"] = cmd_position, offset
        self.sock.sendto(pack(m), self.pc)
        return unpack_command(self.sock.recv(2048), "controller")


@pytest.fixture
def link_and_port(limits) -> Iterator[tuple[FriLink, int]]:
    port = free_port()
    link = FriLink(link_settings(port), limits, "fri arm")
    link.open()
    yield link, port
    link.close()


def test_every_measurement_is_answered_to_its_sender_echoing_its_sequence_and_mirroring(link_and_port) -> None:
    link, port = link_and_port
    controllers = [Controller(port), Controller(port)]
    rng = np.random.default_rng(1)
    own = []
    for k in range(60):
        seq = (65510 + k) & 0xFFFF  # the counters wrap
        position, offset = rng.uniform(-1, 1, 7), rng.uniform(-0.1, 0.1, 7)
        answer = controllers[k % 2].exchange(seq, position, offset)  # the answer comes back to its sender
        assert int(answer["reflSeqCount"]) == seq
        np.testing.assert_allclose(answer["jntPos"], position + offset, atol=1e-6)
        assert int(answer["cmdFlags"]) == CommandFlags.JNTPOS and int(answer["intData"][0]) == 0
        own.append(int(answer["sendSeqCount"]))
    assert all((b - a) & 0xFFFF == 1 for a, b in itertools.pairwise(own))
    stats = link.statistics()
    assert stats.answered == 60 and stats.lost == 0 and stats.malformed == 0  # late answers: bench/fri_link.py
    assert stats.missed == stats.late


def test_sequence_gaps_count_as_missed_cycles(link_and_port) -> None:
    link, port = link_and_port
    controller = Controller(port)
    for seq in (1, 2, 5, 6):
        controller.exchange(seq, np.zeros(7), np.zeros(7))
    stats = link.statistics()
    assert stats.answered == 4 and stats.lost == 2 and stats.missed == 2 + stats.late
    assert stats.answer_rate == pytest.approx((4 - stats.late) / 6)


# the driver against the emulated controller and the PyBullet arm


@dataclass
class Rig:
    sim_arm: SimArm
    emulator: FriEmulator
    arm: FriArm

    def holds(self, seconds: float = 0.3) -> bool:
        """Once settled on its last target, the PyBullet arm stays there for ``seconds``."""
        time.sleep(seconds)  # the position motors lag the last command a little
        before = self.sim_arm.read_state().positions
        time.sleep(seconds)
        return bool(np.max(np.abs(self.sim_arm.read_state().positions - before)) < HOLD_TOLERANCE)


@contextlib.contextmanager
def rig(world: SimWorld, max_missed: int = 100, **link: object) -> Iterator[Rig]:
    """World stepped in wall-clock time, emulator playing the controller, FriArm enabled (command mode).

    The quality window (5 s) and ``max_missed`` (0.4 s) outlast the stalls of a shared test machine
    (up to ~170 ms, 42 cycles, and more under steal time): a stall must not look like the faults these
    tests inject (10 % loss each way misses 19 % of the cycles; stalls on top of it dropped the link
    once with a 1 s window and once with 2 s, in a clean-clone run beside other work). The
    emulated program starts at OK: a loaded machine may not answer a whole second in time (PERFECT).
    """
    sim_arm = SimArm(world, ARM_JOINTS)
    port = free_port()
    settings = FriEmulatorSettings(
        pc_port=port, cycle=CYCLE, max_missed=max_missed, window=STALL_PROOF_WINDOW, start_quality=FriQuality.OK
    )
    emulator = FriEmulator(sim_arm, settings)
    arm = FriArm(link_settings(port, handshake_timeout=10.0, **link), sim_arm.limits)
    with RealTimeStepper(world), emulator, arm:
        arm.enable()
        yield Rig(sim_arm, emulator, arm)


def test_a_streamed_motion_moves_the_pybullet_arm(world) -> None:
    with rig(world) as r:
        assert r.emulator.fri_state is FriState.CMD
        start = r.arm.read_state().positions
        commands = ramp(start, 1.0)
        stream(r.arm, commands)
        target = commands[-1]
        assert until(lambda: np.allclose(r.emulator.commanded, target, atol=1e-6))  # float32 on the wire
        assert until(lambda: np.max(np.abs(r.sim_arm.read_state().positions - target)) < REACH_TOLERANCE)
        state = r.arm.read_state()
        np.testing.assert_allclose(state.positions, r.sim_arm.read_state().positions, atol=REACH_TOLERANCE)
        assert state.timestamp_ns > 0 and r.arm.statistics().answered > len(commands)
        r.arm.disable()
        assert r.emulator.fri_state is FriState.MON and r.emulator.drop_reason == "friStop on request"


def test_stop_mid_motion_holds_at_the_measured_position(world) -> None:
    with rig(world) as r:
        stream(r.arm, ramp(r.arm.read_state().positions, 1.0)[:120])
        measured = r.arm.read_state().positions
        r.arm.stop()
        moved = r.arm.statistics().answered
        assert until(lambda: r.arm.statistics().answered > moved + 2)  # the hold has reached the controller
        np.testing.assert_allclose(r.emulator.commanded, measured, atol=STEP_TOLERANCE)
        assert r.holds()
        r.arm.command(r.emulator.commanded)  # no fault: the stream may start again from there


def test_ten_percent_packet_loss_is_survived_and_counted(world) -> None:
    with rig(world) as r:
        r.emulator.set_packet_loss(0.1)
        commands = ramp(r.arm.read_state().positions, 1.0)
        stream(r.arm, commands)
        assert until(lambda: np.max(np.abs(r.sim_arm.read_state().positions - commands[-1])) < REACH_TOLERANCE)
        r.arm.read_state()  # no fault
        link, controller = r.arm.statistics(), r.emulator.statistics()
        assert link.missed > 0 and link.answer_rate < 0.99
        assert controller.missed > 0 and r.emulator.fri_state is FriState.CMD


def test_a_cut_link_raises_link_lost_and_the_arm_holds(world) -> None:
    with rig(world, link_loss_cycles=25) as r:
        commands = ramp(r.arm.read_state().positions, 1.0)
        stream(r.arm, commands[:100])
        r.emulator.cut_link()
        error = stream_until_fault(r.arm, commands[100:])
        assert isinstance(error, LinkLost) and "no measurement for" in str(error)
        assert until(lambda: r.emulator.fri_state is FriState.MON)  # the controller noticed too
        assert r.emulator.drop_reason != "friStop on request"
        assert r.holds()
        with pytest.raises(LinkLost):
            r.arm.read_state()
        assert r.arm.statistics().answered >= 100 and r.arm.measurement() is not None  # recorded data intact


@pytest.mark.parametrize(("kind", "message"), [("size", "912 bytes, expected 916"), ("id", "id 0x1005")])
def test_a_malformed_measurement_raises_protocol_error_and_the_arm_holds(world, kind: str, message: str) -> None:
    with rig(world) as r:
        commands = ramp(r.arm.read_state().positions, 1.0)
        stream(r.arm, commands[:100])
        r.emulator.send_malformed(kind)
        error = stream_until_fault(r.arm, commands[100:])
        assert isinstance(error, ProtocolError) and message in str(error)
        held = r.emulator.commanded.copy()
        assert r.holds()
        np.testing.assert_array_equal(r.emulator.commanded, held)  # the link answers with the last valid command
        assert r.emulator.fri_state is FriState.CMD
        assert r.arm.statistics().malformed == 1 and r.arm.measurement() is not None


@pytest.mark.parametrize(
    ("joint", "jump", "message"),
    [(0, 0.1, "lbr_joint_1 step 0.10000 in 4.0 ms exceeds"), (1, 2.5, r"lbr_joint_2 commanded to 2\.5")],
)
def test_a_guard_violation_is_refused_not_sent_and_the_arm_holds(world, joint: int, jump: float, message: str) -> None:
    with rig(world) as r:
        here = r.arm.read_state().positions
        r.arm.command(here)
        assert until(lambda: np.allclose(r.emulator.commanded, here, atol=1e-6))
        bad = here.copy()
        bad[joint] += jump
        with pytest.raises(LimitViolation, match=message):
            r.arm.command(bad)
        with pytest.raises(LimitViolation):  # latched: the stream stays stopped
            r.arm.command(here)
        assert r.holds()
        np.testing.assert_allclose(r.emulator.commanded, here, atol=1e-6)  # nothing of it was sent
        assert r.arm.statistics().answered > 0
        r.arm.clear_fault()
        r.arm.command(here)  # the stream may go on from where the arm holds


def test_a_drop_to_monitor_mode_raises_device_fault_and_the_arm_holds(world) -> None:
    with rig(world, max_missed=10) as r:
        commands = ramp(r.arm.read_state().positions, 1.0)
        stream(r.arm, commands[:100])
        r.emulator.delay_answers(3 * CYCLE)  # every answer late: the controller drops to monitor mode
        error = stream_until_fault(r.arm, commands[100:])
        assert isinstance(error, DeviceFault) and "dropped to MON" in str(error)
        assert r.emulator.fri_state is FriState.MON and "missed in a row" in r.emulator.drop_reason
        assert r.holds()
        assert r.arm.statistics().answered >= 100
        r.emulator.delay_answers(0.0)
        r.arm.disable()  # the handshake goes back to 0 ...
        r.arm.clear_fault()
        r.arm.enable()  # ... before the controller starts again
        assert r.emulator.fri_state is FriState.CMD


def test_a_program_waiting_for_perfect_quality_does_not_start_on_a_lossy_link(world) -> None:
    """5 % of datagrams lost each way: about 10 % of the cycles missed, a quality of OK at best."""
    sim_arm = SimArm(world, ARM_JOINTS)
    port = free_port()
    emulator = FriEmulator(sim_arm, FriEmulatorSettings(pc_port=port, cycle=CYCLE, window=STALL_PROOF_WINDOW))
    arm = FriArm(link_settings(port, handshake_timeout=1.0), sim_arm.limits)
    with RealTimeStepper(world), emulator, arm:
        emulator.set_packet_loss(0.05)
        assert until(lambda: emulator.statistics().missed > 0)  # the window holds a missed cycle
        with pytest.raises(CommunicationError, match=r"did not enter command mode within 1\.0 s \(state MON"):
            arm.enable()
        assert emulator.fri_state is FriState.MON and arm.state is DeviceState.CONNECTED


def test_connect_without_a_controller_raises_link_lost(limits) -> None:
    arm = FriArm(link_settings(free_port(), handshake_timeout=0.3), limits)
    with pytest.raises(LinkLost, match=r"no FRI measurement on UDP 127\.0\.0\.1"):
        arm.connect()


def test_a_controller_on_another_cycle_is_refused_at_connect(world) -> None:
    port = free_port()
    sim_arm = SimArm(world, ARM_JOINTS)
    with FriEmulator(sim_arm, FriEmulatorSettings(pc_port=port, cycle=0.01)):
        arm = FriArm(link_settings(port, handshake_timeout=10.0), sim_arm.limits)
        with pytest.raises(ProtocolError, match="the controller runs a 10 ms cycle, configured 4 ms"):
            arm.connect()
