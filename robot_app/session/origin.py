"""How a capture session was made, kept in its manifest, so that ``--resume DIR`` alone continues it.

The manifest holds the whole resolved configuration (``config``: backend, every override, the
robot-only session and the network) and ``origin``: whether the capture was attended and the
working directory its relative paths are relative to. A resume runs with that configuration.
``--set`` and ``--config`` given with ``--resume`` may change only what does not change what is
recorded or how it is segmented (the sections in ``FREE_SECTIONS``: the cell's device addresses,
the evaluation's jobs); any other difference is refused, naming the flags that would match the
session, because one session holds one cell's poses of one plan.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path
from typing import Any

from robot_app.config import Config, ConfigError, load_config
from robot_app.session.errors import SessionError
from robot_app.session.store import Session

FREE_SECTIONS = frozenset({"drivers", "dry_run", "evaluation", "metrics"})
PATH_KEYS = ("capture.robot_session", "robot_seg.model")  # read from disk by a capture: relative to where it ran
SHOWN_DIFFERENCES = 8


def origin(unattended: bool) -> dict[str, Any]:
    """What the manifest keeps of how the capture was started, beside its configuration."""
    return {"unattended": unattended, "working_directory": str(Path.cwd().resolve())}


def made_unattended(session: Session) -> bool:
    return bool(session.manifest.get("origin", {}).get("unattended", False))


def resume_config(session_dir: Path, path: Path | None, overrides: list[str]) -> Config:
    """The configuration a resume of ``session_dir`` runs with: the session's, changed only where allowed.

    ``path`` (``--config``) and ``overrides`` (``--set``, ``--backend``, ``--poses``) are what the
    resume was given; without them this is the session's own configuration.
    """
    session = Session(session_dir)
    theirs = stored_config(session)
    if theirs is None:  # a session without its configuration: the resume checks camera, plan and backend
        return load_config(path, overrides)
    if path is None and not overrides:
        return theirs
    given = load_config(path, overrides, None if path is not None else theirs.model_dump(mode="json"))
    ours = load_config(None, [], _absolute(given.model_dump(mode="json"), Path.cwd()))
    _refuse_differences(session_dir, theirs, ours)
    return ours


def _absolute(config: dict[str, Any], base: Path) -> dict[str, Any]:
    """``config`` with its ``PATH_KEYS`` made absolute against ``base``."""
    config = json.loads(json.dumps(config))
    for key in PATH_KEYS:
        section, name = key.split(".")
        value = config.get(section, {}).get(name)
        if isinstance(value, str) and not Path(value).is_absolute():
            config[section][name] = str(base / value)
    return config


def _refuse_differences(session_dir: Path, theirs: Config, ours: Config) -> None:
    differing = [d for d in config_differences(ours, theirs) if d[0].split(".")[0] not in FREE_SECTIONS]
    if not differing:
        return
    raise SessionError(
        f"{session_dir}: this resume differs from how the session was made ({listed_differences(differing)}); one "
        f"session is one cell and one plan: resume with `robot-app capture --resume {session_dir}` alone, or give "
        f"{matching_flags(differing)}"
    )


Difference = tuple[str, Any, Any]  # dotted key, its value here, its value in the session


def config_differences(ours: Config, theirs: Config) -> list[Difference]:
    """Every leaf key whose value differs between ``ours`` and a session's ``theirs``, sorted."""
    return _differences(ours.model_dump(mode="json"), theirs.model_dump(mode="json"))


def listed_differences(differing: list[Difference]) -> str:
    """The first ``SHOWN_DIFFERENCES`` of ``differing`` as the operator reads them."""
    shown = [f"{key} {_text(mine)} here, {_text(stored)} in the session" for key, mine, stored in differing]
    more = len(shown) - SHOWN_DIFFERENCES
    return "; ".join(shown[:SHOWN_DIFFERENCES]) + (f"; and {more} more" if more > 0 else "")


def matching_flags(differing: list[Difference]) -> str:
    """The command-line flags that give the session's values of ``differing``."""
    return shlex.join(word for key, _, stored in differing for word in _flag(key, stored))


def stored_config(session: Session) -> Config | None:
    """The configuration ``session`` was made with, its paths absolute; None for a session without one."""
    stored = session.manifest.get("config")
    if stored is None:
        return None
    made_in = Path(session.manifest.get("origin", {}).get("working_directory", Path.cwd()))
    try:
        return load_config(None, [], _absolute(stored, made_in))
    except ConfigError as exc:
        raise SessionError(f"{session.directory}: its stored configuration is no longer valid ({exc})") from None


def _differences(ours: Any, theirs: Any, prefix: str = "") -> list[tuple[str, Any, Any]]:
    if isinstance(ours, dict) and isinstance(theirs, dict):
        return [
            found
            for key in sorted(ours.keys() | theirs.keys())
            for found in _differences(ours.get(key), theirs.get(key), f"{prefix}{key}.")
        ]
    return [] if ours == theirs else [(prefix.rstrip("."), ours, theirs)]


def _flag(key: str, value: Any) -> list[str]:
    """The command-line words that set ``key`` to ``value``."""
    if key == "backend":
        return ["--backend", str(value)]
    return ["--set", f"{key}={_text(value)}"]


def _text(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value)
