"""Contact sheets: grids of images with mask overlays, for a person to look at."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from calibration_free.robot_net.synthesis import OBJECT, ROBOT, RobotSynthesis

TILE_WIDTH = 368
COLOURS = {ROBOT: (230, 40, 40), OBJECT: (40, 220, 60)}
OUTLINE_PX = 2
LEGEND_LINE = 24  # px per legend entry
Colour = tuple[int, int, int]


def overlay(image: np.ndarray, label: np.ndarray, alpha: float = 0.45) -> np.ndarray:
    """``image`` with each labelled class tinted in its colour."""
    out = image.astype(np.float32)
    for value, colour in COLOURS.items():
        where = label == value
        out[where] = (1 - alpha) * out[where] + alpha * np.array(colour, dtype=np.float32)
    return out.astype(np.uint8)


def outlined(image: np.ndarray, label: np.ndarray, alpha: float = 0.2) -> np.ndarray:
    """``image`` with each labelled class lightly tinted and outlined in its colour, the object's outline
    over the robot's: a tint alone mixes with what it covers (a red object under green looks yellow),
    an outline shows where each mask ends whatever the colours beneath."""
    out = overlay(image, label, alpha)
    for value, colour in COLOURS.items():
        contours, _ = cv2.findContours((label == value).astype(np.uint8), cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(out, contours, -1, colour, OUTLINE_PX)
    return out


def grid(tiles: list[np.ndarray], columns: int) -> np.ndarray:
    """Tiles (RGB, resized to one width) in rows of ``columns``; a short last row is padded black."""
    tiles = [cv2.resize(t, (TILE_WIDTH, round(t.shape[0] * TILE_WIDTH / t.shape[1]))) for t in tiles]
    height = max(t.shape[0] for t in tiles)
    tiles = [np.pad(t, ((0, height - t.shape[0]), (0, 0), (0, 0))) for t in tiles]
    tiles += [np.zeros_like(tiles[0])] * (-len(tiles) % columns)
    return np.vstack([np.hstack(tiles[k : k + columns]) for k in range(0, len(tiles), columns)])


def legend(width: int, entries: list[tuple[Colour | None, str]]) -> np.ndarray:
    """A white band ``width`` wide with a line per entry: a stroke in its colour (None: none) and its text."""
    band = np.full((LEGEND_LINE * len(entries) + 8, width, 3), 255, np.uint8)
    for row, (colour, text) in enumerate(entries):
        y = LEGEND_LINE * (row + 1)
        if colour is not None:
            cv2.line(band, (8, y - 6), (40, y - 6), colour, OUTLINE_PX + 1)
        cv2.putText(band, text, (48, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    return band


def write_sheet(
    tiles: list[np.ndarray], columns: int, path: Path, entries: list[tuple[Colour | None, str]] | None = None
) -> None:
    """The tiles in a grid, under a legend of ``entries`` where given."""
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet = grid(tiles, columns)
    if entries:
        sheet = np.vstack([legend(sheet.shape[1], entries), sheet])
    if not cv2.imwrite(str(path), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {path}")


def synthesis_sheet(train: RobotSynthesis, validation: RobotSynthesis, count: int, path: Path) -> None:
    """``count`` training samples, then a row of validation samples, labels tinted, spot marked."""
    tiles = []
    for dataset, n in ((train, count), (validation, min(4, count))):
        for index in range(n):
            c = dataset.compose(index)
            tile = overlay(c.image, c.label)
            cv2.circle(tile, (round(c.spot[0]), round(c.spot[1])), 4, (255, 255, 0), -1, cv2.LINE_AA)
            tiles.append(tile)
    write_sheet(tiles, 4, path)
