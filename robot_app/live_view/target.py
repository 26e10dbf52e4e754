"""Where the view goes (``--view``): a viewer spawned on this machine, a web viewer served to the cell's
network, or an ``.rrd`` file to replay later.

Each session gets a recording of its own (its own timeline). A command's viewer, or its server,
is started once and takes every session's recording; an ``.rrd`` file holds one recording, so a
command that records several sessions (``dry-run``) writes one file per session, named
``FILE-<session>.rrd``.
"""

from __future__ import annotations

import socket
import sys
from dataclasses import dataclass
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from robot_app.live_view.layout import APPLICATION_ID

VIEWER_PORT = 9876  # the spawned viewer's and the relay's gRPC port (Rerun's default)
WEB_PORT = 9090  # the web viewer's HTTP port (Rerun's default)
SPAWN, SERVE, FILE = "spawn", "serve", "file"


class ViewTargetError(ValueError):
    """A ``--view`` value that names no target."""


@dataclass(frozen=True)
class ViewTarget:
    kind: str  # SPAWN, SERVE or FILE
    path: Path | None = None  # the .rrd file
    web_port: int = WEB_PORT

    @classmethod
    def parse(cls, text: str) -> ViewTarget:
        """``spawn``, ``serve``, ``serve:PORT`` or a path ending in ``.rrd``."""
        if text == SPAWN:
            return cls(SPAWN)
        if text == SERVE or text.startswith(f"{SERVE}:"):
            return cls(SERVE, web_port=_port(text, text.partition(":")[2] or str(WEB_PORT)))
        if text.endswith(".rrd"):
            return cls(FILE, path=Path(text))
        raise ViewTargetError(
            f"{text!r} is no view: expected spawn (a viewer on this machine), serve or serve:PORT (a web viewer for "
            "a browser on the network) or a file name ending in .rrd"
        )


class ViewSink:
    """The target, opened: hands each session's recording its sink."""

    def __init__(self, target: ViewTarget, file_per_session: bool) -> None:
        self.target, self.file_per_session = target, file_per_session
        self.url = f"rerun+http://127.0.0.1:{VIEWER_PORT}/relay"
        # the viewer and the relay belong to a recording of their own, without data, which lives as long as the sink
        self._host: rr.RecordingStream | None = None
        if target.kind == SPAWN:
            self._host = rr.RecordingStream(APPLICATION_ID, send_properties=False)
            _spawn_viewer(self._host)
        elif target.kind == SERVE:
            self._host = rr.RecordingStream(APPLICATION_ID, send_properties=False)
            browser = f"http://*:{target.web_port}"  # the page the web viewer is served from, on any address
            self._host.serve_relay(bind_ip="0.0.0.0", grpc_port=VIEWER_PORT, cors_allow_origin=[browser])
            rr.serve_web_viewer(bind_ip="0.0.0.0", web_port=target.web_port, open_browser=False, connect_to=self.url)

    def where(self) -> str:
        """What the operator opens to see the view."""
        if self.target.kind == SERVE:
            host = socket.gethostname()
            return f"http://{host}:{self.target.web_port}/?url=rerun%2Bhttp://{host}:{VIEWER_PORT}/relay"
        if self.target.kind == SPAWN:
            return f"the viewer spawned on this machine (port {VIEWER_PORT})"
        assert self.target.path is not None
        return str(self._file(self.target.path, "<session>"))

    def connect(self, recording: rr.RecordingStream, session: str, layout: rrb.Blueprint) -> str:
        """Send ``recording`` (of the session named ``session``) to the target; returns where it goes."""
        if self.target.kind != FILE:
            recording.connect_grpc(self.url, default_blueprint=layout)
            return self.where()
        assert self.target.path is not None
        path = self._file(self.target.path, session)
        path.parent.mkdir(parents=True, exist_ok=True)
        recording.save(path, default_blueprint=layout)
        return str(path)

    def _file(self, path: Path, session: str) -> Path:
        return path.with_name(f"{path.stem}-{session}{path.suffix}") if self.file_per_session else path

    def close(self) -> None:
        if self._host is not None:
            self._host.disconnect()


def _spawn_viewer(host: rr.RecordingStream) -> None:
    """The viewer that comes with rerun-sdk, found beside this interpreter when its environment is not activated."""
    beside = Path(sys.executable).with_name("rerun")
    try:
        rr.spawn(
            port=VIEWER_PORT, connect=False, recording=host, executable_path=str(beside) if beside.is_file() else None
        )
    except RuntimeError as exc:
        reason = str(exc).splitlines()[0]
        raise ViewTargetError(f"--view spawn: {reason}; serve the view (--view serve) or save it (FILE.rrd)") from None


def _port(text: str, port: str) -> int:
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ViewTargetError(f"{text!r}: {port!r} is not a port (1-65535)")
    return int(port)
