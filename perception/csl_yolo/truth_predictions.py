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

        others = [o.box_xyxy for o in truth.objects if o is not obj]
        in_other_boxes = [sum(grasp_object_overlap(b, r) > ASSOCIATION_THRESHOLD for b in others) for r in obj.rects]
        k = in_other_boxes.index(min(in_other_boxes))  # the first such rectangle on ties: deterministic
        preds.append(replace(obj.rects[k], score=2.0 if in_other_boxes[k] == 0 else 1.0))
    return preds
