"""What stands on the top face the pads would close under, seen in the round's depth image before the arm moves.

GrRN misses objects that lie on others, and the test lift (executive/lift_check.py) cannot always catch them: what
lies on the target's top face lies between the fingers and under the palm, and at the test lift the hand hides it
from the fixed camera. In the forty-sixth session's re-runs of the learned tree (piles 3,301,014 and 3,300,973) a
small plate on a book and an object on another book were each hidden that way (450 and 454 of their pixels stood
over the book's top face, every one behind the hand at the test lift), the check saw nothing rise, and the lift
carried them to the tray. The round's frame shows them plainly: points of the face's footprint, seen from above,
standing higher than the face. The face is the one the test lift's check uses (`top_face_mask(sloped=True)` from the
rectangle's centre, executive/top_face.py), its footprint filled across the hole that what stands on it leaves.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from executive.depth_points import camera_points_grid, to_base
from executive.lift_check import ABOVE_FACE_M, FOOTPRINT_CELL_M
from executive.top_face import top_face_mask
from robot.types import RGBDFrame


@dataclass(frozen=True)
class OnFace:
    """The largest 4-connected patch of pixels standing more than ABOVE_FACE_M over the face inside its footprint:
    its size, centre (u, v) and how far its highest point stands over the face's top (m)."""

    patch_pixels: int
    patch_center_uv: tuple[int, int] | None
    height_m: float


def standing_on_face(frame: RGBDFrame, u: float, v: float) -> OnFace | None:
    """What stands on the top face under pixel (u, v); None where no face is found there."""
    face = top_face_mask(frame, u, v, sloped=True)
    if face is None:
        return None
    cam, valid, _ = camera_points_grid(frame)
    points = to_base(frame, cam)
    if not (face & valid).any():
        return None
    top = float(np.percentile(points[..., 2][face & valid], 98))
    above = valid & (points[..., 2] > top + ABOVE_FACE_M) & filled_footprint(points, valid, face)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(above.astype(np.uint8), connectivity=4)
    if count <= 1:
        return OnFace(0, None, 0.0)
    biggest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    cu, cv_ = centroids[biggest]
    height = float(points[..., 2][labels == biggest].max()) - top
    return OnFace(int(stats[biggest, cv2.CC_STAT_AREA]), (int(round(cu)), int(round(cv_))), height)


def filled_footprint(points_base: np.ndarray, valid: np.ndarray, face: np.ndarray) -> np.ndarray:
    """The pixels whose points (H, W, 3, base frame) lie, seen from above, inside the convex hull of the face's
    points (on a FOOTPRINT_CELL_M grid): the face's own footprint and the hole in it where something stands on it
    and hides it from the camera."""
    face_xy = points_base[face & valid][:, :2]
    inside = np.zeros(face.shape, bool)
    if len(face_xy) < 3:
        return inside
    origin = face_xy.min(axis=0) - FOOTPRINT_CELL_M
    ij = np.floor((face_xy - origin) / FOOTPRINT_CELL_M).astype(np.int32)
    grid = np.zeros((ij[:, 1].max() + 2, ij[:, 0].max() + 2), np.uint8)
    cv2.fillConvexPoly(grid, cv2.convexHull(ij.reshape(-1, 1, 2)), 1)
    q = np.floor((points_base[..., :2] - origin) / FOOTPRINT_CELL_M).astype(int)
    ok = valid & (q[..., 0] >= 0) & (q[..., 0] < grid.shape[1]) & (q[..., 1] >= 0) & (q[..., 1] < grid.shape[0])
    inside[ok] = grid[q[..., 1][ok], q[..., 0][ok]] > 0
    return inside
