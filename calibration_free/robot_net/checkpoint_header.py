"""What a model file says about itself, read without torch: its format, architecture and network spec.

``network.save_checkpoint`` writes a torch zip archive whose ``data.pkl`` holds the header beside
the weights; the tensors themselves are separate records of the archive. Importing torch and
segmentation-models-pytorch takes seconds, and a check that a model file is there and fits the
configuration should not: this reads ``data.pkl`` with an unpickler that builds nothing but plain
containers (tensors, storages and any other object become inert placeholders, and no code of the
file runs), after the archive's checksums were verified (a truncated or damaged file fails there).
"""

from __future__ import annotations

import pickle
import zipfile
from pathlib import Path
from typing import Any

ARCHITECTURE = "DeepLabV3Plus"
CHECKPOINT_FORMAT = 1
_PLAIN = {("collections", "OrderedDict"), ("builtins", "set"), ("builtins", "frozenset"), ("builtins", "complex")}


class HeaderError(ValueError):
    """A model file that cannot be read as this program's checkpoint; says why."""


class _Placeholder:
    """Stands for any object the header does not need (a tensor, an optimizer's state, an array)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        pass

    def __setstate__(self, state: Any) -> None:
        pass


class _HeaderUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _PLAIN:
            return super().find_class(module, name)
        return _Placeholder

    def persistent_load(self, pid: Any) -> None:
        return None  # a tensor's storage: a record of the archive, not read


def read_header(path: Path) -> dict[str, Any]:
    """The checkpoint's format, architecture and spec (encoder, classes, input_size); ``HeaderError`` if it has none."""
    try:
        with zipfile.ZipFile(path) as archive:
            damaged = archive.testzip()
            if damaged is not None:
                raise HeaderError(f"{path}: damaged (record {damaged} fails its checksum)")
            pickles = [name for name in archive.namelist() if name.endswith("/data.pkl") and name.count("/") == 1]
            if len(pickles) != 1:
                raise HeaderError(f"{path}: not a torch checkpoint (no data.pkl)")
            data = _HeaderUnpickler(archive.open(pickles[0])).load()
    except (OSError, zipfile.BadZipFile, pickle.UnpicklingError, EOFError) as exc:
        raise HeaderError(f"{path}: unreadable ({type(exc).__name__}: {str(exc)[:120]})") from None
    if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT or not isinstance(data.get("spec"), dict):
        raise HeaderError(f"{path}: not a model file of this program (no checkpoint format {CHECKPOINT_FORMAT})")
    if data.get("architecture") != ARCHITECTURE:
        raise HeaderError(f"{path}: a {data.get('architecture')} model, expected {ARCHITECTURE}")
    return {key: data[key] for key in ("format", "architecture", "spec")}
