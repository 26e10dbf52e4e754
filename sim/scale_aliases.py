"""A path of its own for every scale an object file is loaded at.

PyBullet's EGL renderer keeps the visual mesh of a file once per client, found again by the file's
name (and its pose in the link), not by its scale: the same file loaded again at another scale is
drawn at the first one, while its collision shape takes the new scale. The world loads every object
first at scale 1 to measure it, so without aliases every object would be drawn at scale 1 (a mesh
by path would fill the frame). TinyRenderer keeps no such cache.

An alias is a symbolic link to the file's folder, one per (file, scale): the file is loaded under
another name while its neighbours (a mesh's materials and textures, a URDF's meshes) stay where its
relative paths say. Per file, not per folder: two URDFs of one folder may share a mesh at scales
of their own.
"""

from __future__ import annotations

from pathlib import Path


class ScaleAliases:
    def __init__(self, directory: Path) -> None:
        """``directory``: where the links are made (the world's scratch folder, removed with it)."""
        self.directory = directory
        self._links: dict[tuple[Path, float], Path] = {}

    def path(self, file: Path, scale: float) -> Path:
        """``file`` under a name that no load of another scale uses; the same name again for the same scale."""
        key = (file.resolve(), scale)
        if key not in self._links:
            link = self.directory / f"scale_alias_{len(self._links)}"
            link.symlink_to(key[0].parent, target_is_directory=True)
            self._links[key] = link
        return self._links[key] / key[0].name
