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

import numpy as np

from executive.depth_points import camera_points_grid, to_base
from executive.lift_check import ABOVE_FACE_M, largest_patch, near_footprint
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
    above = valid & (points[..., 2] > top + ABOVE_FACE_M) & near_footprint(points, valid, face, 0.0, filled=True)
    pixels, center_uv, height = largest_patch(above, points[..., 2] - top)
    return OnFace(pixels, center_uv, height)
