"""The camera's line: the frames it delivers, their size and their rate measured over about a second.

The rate is what reaches the application (distinct frames between the first and the last one
seen), not what the device was asked for: a V4L backend may ignore the request, and a ZED on a
USB 2 port delivers less than its mode.
"""

from __future__ import annotations

import time

from drivers.camera import Camera, Frame
from drivers.errors import DeviceError
from robot_app.cell_check.check_line import CheckLine, Finding, fail, ok, warn

MEASURE_S = 1.0  # s the frames are counted over
MIN_RATE = 0.9  # of the nominal rate, below which the rate is worth a look
POLLS_PER_FRAME = 4
SOURCE = (
    "check drivers.camera.source and the cable (the ZED needs a USB 3 port); camera.width and camera.height "
    "must be a mode the camera has, or set drivers.camera.resize (docs/hardware.md, the camera)"
)


def check_camera(camera: Camera) -> CheckLine:
    subject = f"camera ({camera.name})"
    try:
        camera.connect()
        frames = _frames(camera)
    except DeviceError as error:
        return CheckLine(subject, (fail(str(error), SOURCE),))
    height, width = frames[-1].image.shape[:2]
    return CheckLine(subject, (ok(f"frames {width}x{height}"), _rate(frames, camera.fps)))


def _frames(camera: Camera) -> list[Frame]:
    """The distinct frames delivered over ``MEASURE_S``, in order; a frame older than that is a failure."""
    frames: list[Frame] = []
    end = time.monotonic() + MEASURE_S
    while time.monotonic() < end:
        frame = camera.latest(MEASURE_S)
        if not frames or frame.index != frames[-1].index:
            frames.append(frame)
        time.sleep(1.0 / (POLLS_PER_FRAME * camera.fps))
    return frames


def _rate(frames: list[Frame], nominal: float) -> Finding:
    span_s = (frames[-1].timestamp_ns - frames[0].timestamp_ns) / 1e9
    if len(frames) < 2 or span_s <= 0:
        return fail(f"one frame in {MEASURE_S:g} s (nominal {nominal:g} frames/s)", SOURCE)
    rate = (len(frames) - 1) / span_s
    found = f"{rate:.1f} frames/s (nominal {nominal:g})"
    if rate < MIN_RATE * nominal:
        return warn(found, "set camera.fps to what it delivers (a ZED needs a USB 3 port for its full rate)")
    return ok(found)
