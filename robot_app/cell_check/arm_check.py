"""The arm's line: the FRI link to the KRC as the PC side finds it, connected but never enabled.

Connected, the cycle process answers the controller's measurements in monitor mode (mirroring),
so a second of them tells the state, the quality the controller judges, the cycle, whether the
cycle process got SCHED_FIFO, and how well it kept up. Nothing is commanded.
"""

from __future__ import annotations

import time

from drivers.errors import DeviceError, LinkLost, ProtocolError
from drivers.fri.arm import FriArm
from drivers.fri.handshake import handshake_ready
from drivers.fri.link_statistics import LinkStatistics
from drivers.fri.protocol import FriQuality, FriState
from robot_app.cell_check.check_line import CheckLine, Finding, fail, ok, warn

LISTEN_S = 1.0  # s of cycles answered before the statistics are read
# s the quality may take to reach the KRL program's start quality after the first answers: the controller
# judges it over its last cycles (100 on a KRC, 0.4 s at 4 ms; 2.5 s in hil runs)
QUALITY_SETTLE_S = 3.0
POLL_S = 0.05
NETWORK = (
    "check the KRC's FRI network: a direct cable, the KRC sending to this PC's address and UDP port drivers.fri.port "
    "(docs/hardware.md)"
)
START_KRL = "load and start FRI_CAPTURE on the KRC (docs/krl.md)"


def check_arm(arm: FriArm, start_quality: FriQuality) -> CheckLine:
    """``start_quality``: the quality the KRL program waits for before friStart (its START_QUALITY)."""
    subject = f"arm (FRI on UDP {arm.settings.host}:{arm.settings.port})"
    try:
        arm.connect()
        time.sleep(LISTEN_S)
        _settle(arm, start_quality)
        arm.check()
    except LinkLost as error:
        return CheckLine(subject, (fail(str(error), f"{START_KRL}; {NETWORK}"),))
    except ProtocolError as error:
        todo = "set the same cycle in the KRL program (FRI_CYCLE_MS) and drivers.fri.cycle, or the same port"
        return CheckLine(subject, (fail(str(error), todo),))
    except DeviceError as error:
        todo = f"drivers.fri.host must be an address of this PC, its port held by no other program; {NETWORK}"
        return CheckLine(subject, (fail(str(error), todo),))
    measurement = arm.measurement()
    findings = [
        _state(FriState(int(measurement["state"]))),
        _quality(FriQuality(int(measurement["quality"])), arm.settings.quality_floor, start_quality),
        ok(f"cycle {float(measurement['desiredMsrSampleTime']) * 1e3:g} ms"),
        ok("KRL handshake served") if handshake_ready(measurement) else fail("KRL handshake not served", START_KRL),
        _priority(arm.statistics().realtime, arm.settings.realtime_priority),
        _link(arm.statistics()),
    ]
    return CheckLine(subject, tuple(findings))


def _settle(arm: FriArm, start_quality: FriQuality) -> None:
    """Give the controller's quality time to reach ``start_quality`` (answers before the first did not count)."""
    deadline = time.monotonic() + QUALITY_SETTLE_S
    while FriQuality(int(arm.measurement()["quality"])) < start_quality and time.monotonic() < deadline:
        time.sleep(POLL_S)


def _state(state: FriState) -> Finding:
    if state is FriState.OFF:
        return fail("FRI state OFF", START_KRL)
    return ok("monitor mode" if state is FriState.MON else "command mode")


def _quality(quality: FriQuality, floor: FriQuality, start: FriQuality) -> Finding:
    found = f"quality {quality.name}"
    if quality < floor:
        return fail(f"{found}, commands need {floor.name} (drivers.fri.min_quality)", NETWORK)
    if quality < start:
        return warn(f"{found}, the KRL program starts command mode at {start.name}", NETWORK)
    return ok(found)


def _priority(realtime: bool, priority: int) -> Finding:
    if realtime:
        return ok(f"SCHED_FIFO {priority}")
    if priority == 0:
        return warn("normal priority (drivers.fri.realtime_priority 0)", "set drivers.fri.realtime_priority to 20")
    return warn(
        "SCHED_FIFO not granted",
        "run with CAP_SYS_NICE or an rtprio limit (docs/hardware.md, real-time priority)",
    )


def _link(s: LinkStatistics) -> Finding:
    found = (
        f"{s.answered} cycles answered, {s.missed} missed ({s.lost} lost, {s.late} late), {s.malformed} malformed, "
        f"latency p99 {s.latency_p99_ms:.2f} ms"
    )
    if s.missed or s.malformed:
        return warn(found, f"missed cycles lower the quality: {NETWORK}, SCHED_FIFO for the cycle, a quiet PC")
    return ok(found)
