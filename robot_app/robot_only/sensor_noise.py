"""The camera's noise, measured once per robot-only session, and the thresholds it raises.

The robot-only session stores each view's still arm twice, jaws open and closed: two frames of one
still scene that differ only at the jaws, the pairs ``calibration_free.masks.sensor_noise``
measures the noise from. The capture runs with the camera of its robot-only session, so the
session's noise is the capture's too. Where the camera is noisier than the one the change
thresholds were chosen on, ``noise_adapted`` raises them, and every reader of the thresholds
against this session (the robot labels, the prior, the online masks, the refinement, the
scoring) takes its configuration from it: the same values everywhere, and the configured ones
on the default simulated cell. The noise is kept with the session's derived data
(robot_app/robot_only/cache.py).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from calibration_free.masks.sensor_noise import NoiseError, noise_threshold, sensor_noise
from robot_app.config import Config, updated
from robot_app.robot_only.cache import derived
from robot_app.session.errors import SessionError
from robot_app.session.masks import JAWS_SUFFIX
from robot_app.session.store import ROLES_JAWS, Session

log = logging.getLogger(__name__)
NOISE_VIEWS = 5  # jaw poses spread over the session: enough for a median, a fraction of a second to read
_ANNOUNCED: set[Path] = set()  # the sessions this process has logged the noise of


def session_noise(robot_only: Session) -> float:
    """Grey levels, the sensor noise of ``robot_only``'s camera, from a few of its jaw poses,
    measured once and kept with the session's derived data."""
    jaws = [pose.key for pose in robot_only.poses if pose.key.endswith(JAWS_SUFFIX)]
    if not jaws:
        raise SessionError(
            f"{robot_only.directory}: no jaw frames to measure the camera's noise from (a robot-only session "
            "records them after its passes; record it again)"
        )
    spread = [jaws[i] for i in np.unique(np.linspace(0, len(jaws) - 1, NOISE_VIEWS).round().astype(int))]

    def write(path: Path) -> None:
        try:
            noise = sensor_noise(tuple(robot_only.image(key, role) for role in ROLES_JAWS) for key in spread)
        except NoiseError as exc:
            raise SessionError(f"{robot_only.directory}: {exc}") from exc
        path.write_text(json.dumps({"noise": noise, "poses": spread}))

    return derived(robot_only, "sensor_noise", ".json", {}, _read, write)


def noise_adapted(config: Config, robot_only: Session) -> Config:
    """``config`` with the change thresholds raised where ``robot_only``'s camera is noisier than
    they allow for (``noise_threshold``); ``config`` itself where it is not. Applying it twice
    changes nothing, so a reader may adapt a configuration it was given adapted. The first
    adaptation to a session in a process logs what was measured and raised (``noise_line``)."""
    still, prior = _raised(config, session_noise(robot_only))
    if robot_only.directory not in _ANNOUNCED:
        _ANNOUNCED.add(robot_only.directory)
        log.info(noise_line(config, robot_only))
    if (still, prior) == (config.still_background.threshold, config.robot_prior.change_threshold):
        return config
    return updated(config, {"still_background": {"threshold": still}, "robot_prior": {"change_threshold": prior}})


def noise_line(config: Config, robot_only: Session) -> str:
    """For the log: ``robot_only``'s noise and what it makes of ``config``'s thresholds."""
    noise = session_noise(robot_only)
    still, prior = _raised(config, noise)
    return (
        f"sensor noise {noise:.1f} grey levels (robot-only session {robot_only.directory}): "
        f"still_background.threshold {_change(config.still_background.threshold, still)}, "
        f"robot_prior.change_threshold {_change(config.robot_prior.change_threshold, prior)}"
    )


def _change(configured: float, raised: float) -> str:
    return f"{configured:g} -> {raised:g}" if raised != configured else f"{configured:g} (kept)"


def _raised(config: Config, noise: float) -> tuple[float, float]:
    """The still background's threshold (a frame against a median) and the prior's (frame against frame)."""
    return (
        noise_threshold(config.still_background.threshold, noise, 1),
        noise_threshold(config.robot_prior.change_threshold, noise, 2),
    )


def _read(path: Path) -> float:
    return float(json.loads(path.read_text())["noise"])
