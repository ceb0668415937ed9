"""Depth pixels as points in the robot's base frame: the one deprojection the grasp geometry, the top-face
finder and the pile-cleared check share."""

from __future__ import annotations

import numpy as np

from robot.types import RGBDFrame


def camera_points_grid(
    frame: RGBDFrame, stride: int = 1, window: tuple[int, int, int, int] | None = None
) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    """Every `stride`-th pixel of the window (u0, v0, u1, v1; clipped to the image; the whole image if None)
    deprojected into the camera frame, kept on the pixel grid: (h, w, 3) points, the (h, w) mask of pixels
    with a depth reading, and the window's clipped top-left pixel (u0, v0)."""
    k = frame.intrinsics
    h, w = frame.depth_m.shape
    u0, v0, u1, v1 = window if window is not None else (0, 0, w, h)
    u0, v0, u1, v1 = max(0, u0), max(0, v0), min(w, u1), min(h, v1)
    z = frame.depth_m[v0:v1:stride, u0:u1:stride]
    v, u = np.mgrid[v0:v1:stride, u0:u1:stride]
    cam = np.stack([(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z], axis=-1)
    return cam, z > 0, (u0, v0)


def to_base(frame: RGBDFrame, points_camera: np.ndarray) -> np.ndarray:
    """Camera-frame points (…, 3) in the base frame."""
    t = frame.T_base_camera
    return points_camera @ t[:3, :3].T + t[:3, 3]


def points_in_base(frame: RGBDFrame, stride: int = 2, window: tuple[int, int, int, int] | None = None) -> np.ndarray:
    """Deproject every `stride`-th valid depth pixel (of the window u0, v0, u1, v1 if given) into the
    base frame: (N, 3)."""
    cam, valid, _ = camera_points_grid(frame, stride, window)
    return to_base(frame, cam[valid])
