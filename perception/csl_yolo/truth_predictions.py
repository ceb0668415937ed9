"""Ground-truth rectangles fed to the rectangle metric as if a detector had predicted them: the metric's
ceiling on a dataset, i.e. what a perfect grasp detector could score there (`executive eval csl-yolo
--ground-truth MODE`).

The object-wise protocol gives each object the best-scoring prediction lying more than half inside its
box (K(o, g) > 0.5). In a pile, a neighbour's rectangle often lies that much inside the object's box too,
so feeding every labelled rectangle ("all", equal scores) loses objects to their neighbours' grasps. A
detector that puts one rectangle on each object, chosen to lie in as few other boxes as possible, and
scores the rectangles that lie in no other box highest ("one-per-object") shows what is reachable.
"""

from __future__ import annotations

from dataclasses import replace

from perception.csl_yolo.data import SceneTruth
from perception.grasp_association import ASSOCIATION_THRESHOLD, grasp_object_overlap
from perception.types import GraspRect

MODES = ("all", "one-per-object")


def truth_predictions(truth: SceneTruth, mode: str) -> list[GraspRect]:
    """The scene's ground-truth rectangles as predictions, by mode (see the module docstring)."""
    if mode == "all":
        return [replace(r, score=1.0) for r in truth.all_rects()]
    if mode != "one-per-object":
        raise ValueError(f"ground-truth mode {mode!r}: expected one of {', '.join(MODES)}")
    preds = []
    for obj in truth.objects:
        if not obj.rects:
            continue

        def other_boxes(rect: GraspRect, obj=obj) -> int:
            return sum(grasp_object_overlap(o.box_xyxy, rect) > ASSOCIATION_THRESHOLD
                       for o in truth.objects if o is not obj)

        best = min(obj.rects, key=other_boxes)  # the first such rectangle on ties: deterministic
        preds.append(replace(best, score=2.0 if other_boxes(best) == 0 else 1.0))
    return preds
