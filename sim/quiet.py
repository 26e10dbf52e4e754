"""Silencing what PyBullet's C code prints on the process's stdout and stderr.

The EGL plugin and the first OpenGL render print driver banners ("GL_VENDOR=...", "ven = ...")
straight to the file descriptors, past Python, in the middle of an operator's progress bars.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator

_LIBC = ctypes.CDLL(None)


@contextlib.contextmanager
def quiet_c_output() -> Iterator[None]:
    """Point file descriptors 1 and 2 at /dev/null for the duration (Python's own streams are flushed first)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
    try:
        yield
    finally:
        _LIBC.fflush(None)  # C stdio buffers what it printed; out with it before the descriptors return
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)
