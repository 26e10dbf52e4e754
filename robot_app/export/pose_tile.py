"""A segmented pose as the report shows it: its frame at the tile width, the masks outlined over a light tint.

The frame is scaled first and the masks with it (nearest neighbour), so every outline is
``contact_sheet.OUTLINE_PX`` wide in the picture a person looks at, whatever the camera's size.
"""

from __future__ import annotations

import cv2
import numpy as np

from calibration_free.robot_net.synthesis import OBJECT, ROBOT
from robot_app.export.contact_sheet import TILE_WIDTH, outlined
from robot_app.session.masks import ROBOT_MASK, SegmentedPose, object_mask, read_mask
from robot_app.session.store import Session


def pose_tile(session: Session, item: SegmentedPose) -> np.ndarray:
    """The pose frame, ``TILE_WIDTH`` wide, with the robot mask and the object mask (empty when flagged) outlined."""
    key = item.pose.key
    frame = session.image(key, "pose")
    label = np.zeros(frame.shape[:2], np.uint8)
    label[read_mask(session, key, ROBOT_MASK, frame.shape[:2])] = ROBOT
    label[object_mask(session, item, frame.shape[:2])] = OBJECT
    size = (TILE_WIDTH, round(frame.shape[0] * TILE_WIDTH / frame.shape[1]))
    shrink = frame.shape[1] > TILE_WIDTH
    frame = cv2.resize(frame, size, interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    return outlined(frame, cv2.resize(label, size, interpolation=cv2.INTER_NEAREST))


def caption(tile: np.ndarray, text: str) -> np.ndarray:
    """``tile`` with ``text`` written in at its top left on a dark band, for a sheet without a page around it."""
    out = tile.copy()
    (width, height), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1)
    out[: height + 10, : width + 8] //= 3
    cv2.putText(out, text, (4, height + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return out
