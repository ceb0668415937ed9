"""Image-space types shared by perception, the twin's labels and the executive.

Pixel coordinates: x to the right, y down, origin at the top-left corner of the full image.
Grasp rectangles use the paper's grasp-side representation (x, y, h, w, θ): h is the length of
the side the fingers close on (finger width direction), w the opening between the fingers, θ the
angle in degrees of the closing axis (the w side) against the image x axis, θ ∈ [−90°, 90°),
positive turning from +x towards +y (clockwise on screen, because y points down).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def wrap_angle_deg(theta_deg: float) -> float:
    """Wrap a grasp angle into [−90°, 90°): a parallel grasp is the same after a half turn."""
    return float((theta_deg + 90.0) % 180.0 - 90.0)


@dataclass(frozen=True)
class Detection:
    """One detected object: an axis-aligned box (x1, y1, x2, y2) in pixels, a category, a score."""

    box_xyxy: tuple[float, float, float, float]
    label: str
    score: float = 1.0
    object_id: int = -1  # stable id within one frame (index into StackGraph.detections)

    @property
    def center(self) -> tuple[float, float]:
        x1, y1, x2, y2 = self.box_xyxy
        return ((x1 + x2) / 2.0, (y1 + y2) / 2.0)

    @property
    def area(self) -> float:
        x1, y1, x2, y2 = self.box_xyxy
        return max(0.0, x2 - x1) * max(0.0, y2 - y1)


@dataclass(frozen=True)
class GraspRect:
    """An oriented grasp rectangle in the grasp-side representation (see the module docstring)."""

    cx: float
    cy: float
    h: float
    w: float
    theta_deg: float
    score: float = 1.0

    def corners(self) -> np.ndarray:
        """The 4 corners (4, 2); edge 0→1 runs along the closing axis (Cornell's convention)."""
        t = np.deg2rad(self.theta_deg)
        close = np.array([np.cos(t), np.sin(t)])  # along w
        side = np.array([-np.sin(t), np.cos(t)])  # along h
        c = np.array([self.cx, self.cy])
        hw, hh = self.w / 2.0, self.h / 2.0
        return np.stack(
            [
                c - close * hw - side * hh,
                c + close * hw - side * hh,
                c + close * hw + side * hh,
                c - close * hw + side * hh,
            ]
        )


@dataclass
class StackGraph:
    """Detections and the adjacency matrix A: A[i, j] = P(object i rests on object j)."""

    detections: list[Detection]
    adjacency: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    def __post_init__(self) -> None:
        self.adjacency = np.asarray(self.adjacency, dtype=np.float64)
        n = len(self.detections)
        if self.adjacency.shape != (n, n):
            raise ValueError(f"adjacency must be {n}x{n} for {n} detections, got {self.adjacency.shape}")
