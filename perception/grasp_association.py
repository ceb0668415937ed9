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
    target_overlap: float | None = None,
) -> int | None:
    """The index of the rival box that rectangle `rect` belongs to rather than to `target_box`, else None.
    `target_overlap`: K(target_box, rect), when the caller has it already.

    A rectangle inside two boxes (a mug's box inside a bar's, the camera looking obliquely) belongs to the
    smaller box when that holds about as much of it (within `tie`) or more: the more specific claim. A
    bigger box never claims: a box drawn round a whole pile holds every rectangle in it, a duck's among
    them. Among several rivals the one holding most of it wins, then the smallest.
    """
    k_target = grasp_object_overlap(target_box, rect) if target_overlap is None else target_overlap
    area_target = _area(target_box)
    best: tuple[float, float, int] | None = None
    for i, box in enumerate(rival_boxes):
        k = grasp_object_overlap(box, rect)
        if _area(box) < area_target and k >= k_target - tie and (best is None or (k, -_area(box)) > best[:2]):
            best = (k, -_area(box), i)
    return None if best is None else best[2]


def _area(box: Sequence[float]) -> float:
    return max(0.0, float(box[2]) - float(box[0])) * max(0.0, float(box[3]) - float(box[1]))
