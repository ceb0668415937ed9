"""The network's input transform (paper §3.3): zero-pad the image to a square, then resize.

Coordinates are continuous pixels (pixel i covers [i, i + 1)), the convention of the labels.
Padding is centred (YOLOv5's letterbox); the scale is uniform, so angles are unchanged:

    x_model = scale · (x_image + pad_x),   y_model = scale · (y_image + pad_y),
    scale = size / max(W, H),  pad_x = (M − W) // 2,  pad_y = (M − H) // 2,  M = max(W, H).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from perception.types import GraspRect, wrap_angle_deg


@dataclass(frozen=True)
class Letterbox:
    """The mapping between image pixels and model-input pixels for one image size."""

    scale: float
    pad_x: int
    pad_y: int
    size: int

    @staticmethod
    def fit(width: int, height: int, size: int) -> Letterbox:
        side = max(width, height)
        return Letterbox(size / side, (side - width) // 2, (side - height) // 2, size)

    def matrix(self) -> np.ndarray:
        """2×3 affine, image → model pixels."""
        s = self.scale
        return np.array([[s, 0.0, s * self.pad_x], [0.0, s, s * self.pad_y]])

    def to_model(self, rect: GraspRect) -> GraspRect:
        s = self.scale
        return GraspRect(s * (rect.cx + self.pad_x), s * (rect.cy + self.pad_y), s * rect.h, s * rect.w,
                         wrap_angle_deg(rect.theta_deg), rect.score)

    def to_image(self, rect: GraspRect) -> GraspRect:
        s = self.scale
        return GraspRect(rect.cx / s - self.pad_x, rect.cy / s - self.pad_y, rect.h / s, rect.w / s,
                         wrap_angle_deg(rect.theta_deg), rect.score)


def letterbox(rgb: np.ndarray, size: int) -> tuple[np.ndarray, Letterbox]:
    """(size, size, 3) uint8 model input and the transform that made it."""
    h, w = rgb.shape[:2]
    lb = Letterbox.fit(w, h, size)
    side = max(w, h)
    canvas = np.zeros((side, side, 3), dtype=np.uint8)
    canvas[lb.pad_y : lb.pad_y + h, lb.pad_x : lb.pad_x + w] = rgb
    if side != size:
        interp = cv2.INTER_AREA if side > size else cv2.INTER_LINEAR
        canvas = cv2.resize(canvas, (size, size), interpolation=interp)
    return canvas, lb
