"""Which grasp rectangles belong to which object (paper §4.5).

K(o, g) = area(box_o ∩ g) / area(g): the share of grasp rectangle g inside object box o. A grasp
is associated with an object when K(o, g) > 0.5; among those, the robot takes the one whose
centre is nearest the box centre (the executive's SelectGrasp), while the object-wise metric
takes the best-scoring one (perception.metrics.grasp).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from perception.csl_yolo.rotated import box_rect_overlap
from perception.types import GraspRect

ASSOCIATION_THRESHOLD = 0.5


def grasp_object_overlap(box_xyxy: Sequence[float], rect: GraspRect) -> float:
    """K(o, g) = area(box ∩ rect) / area(rect) ∈ [0, 1], exact polygon clipping."""
    return box_rect_overlap(box_xyxy, rect)


def grasps_of_object(
    box_xyxy: Sequence[float], rects: Sequence[GraspRect], threshold: float = ASSOCIATION_THRESHOLD
) -> list[int]:
    """Indices of the rectangles with K(o, g) > threshold, in their original order."""
    return [k for k, r in enumerate(rects) if grasp_object_overlap(box_xyxy, r) > threshold]


def select_grasp_for_object(
    box_xyxy: Sequence[float], rects: Sequence[GraspRect], threshold: float = ASSOCIATION_THRESHOLD
) -> int | None:
    """The paper's choice: among the associated rectangles, the index of the one nearest the box
    centre (ties: the earlier, i.e. better-scoring if `rects` is sorted by score); None if none."""
    x1, y1, x2, y2 = (float(v) for v in box_xyxy)
    cx, cy = (x1 + x2) / 2, (y1 + y2) / 2
    candidates = grasps_of_object(box_xyxy, rects, threshold)
    if not candidates:
        return None
    return min(candidates, key=lambda k: math.hypot(rects[k].cx - cx, rects[k].cy - cy))


def claimed_by_other(
    target_box: Sequence[float],
    rival_boxes: Sequence[Sequence[float]],
    rect: GraspRect,
    tie: float = 0.05,
) -> int | None:
    """The index of the rival box that rectangle `rect` belongs to more than to `target_box`, else None.

    A rectangle inside two boxes (a cup's box drawn over a mug's, the camera looking obliquely) belongs to
    the box holding more of it; when both hold about as much (within `tie`), to the smaller box, the more
    specific claim: a grasp on a mug that sits inside a bar's box is the mug's. Among several rivals the
    strongest claim wins, so the answer names the object the fingers would most likely close on.
    """
    k_target = grasp_object_overlap(target_box, rect)
    area_target = _area(target_box)
    best: tuple[float, float, int] | None = None
    for i, box in enumerate(rival_boxes):
        k = grasp_object_overlap(box, rect)
        stronger = k > k_target + tie or (k >= k_target - tie and _area(box) < area_target)
        if stronger and (best is None or (k, -_area(box)) > best[:2]):
            best = (k, -_area(box), i)
    return None if best is None else best[2]


def _area(box: Sequence[float]) -> float:
    return max(0.0, float(box[2]) - float(box[0])) * max(0.0, float(box[3]) - float(box[1]))
