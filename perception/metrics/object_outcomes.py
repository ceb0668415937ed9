"""Why each ground-truth object is, or is not, found by a detector: the box, the class or the score.

OR alone does not say what to fix. For every ground-truth object, the detections overlapping it by
IoU ≥ iou_threshold (at any score) decide:

  found        one of them has the object's class and scores ≥ score_threshold
  low_score    one has its class, but all of those score below the threshold
  wrong_class  none has its class
  loose_box    no detection overlaps that much, the best by at least loose_iou
  missed       nothing overlaps it by loose_iou

"found" is per object, without OR's one-to-one matching, so found / objects can exceed OR slightly
when one detection covers two objects.
"""

from __future__ import annotations

import numpy as np

from perception.metrics.relationship import iou_matrix
from perception.types import StackGraph

OUTCOMES = ("found", "low_score", "wrong_class", "loose_box", "missed")


def object_outcomes(
    pred: StackGraph,
    gt_boxes: np.ndarray,
    gt_labels: list[str],
    score_threshold: float = 0.5,
    iou_threshold: float = 0.5,
    loose_iou: float = 0.3,
) -> list[str]:
    """One outcome (see OUTCOMES) per ground-truth object, in gt order; pred holds detections at every score."""
    dets = pred.detections
    ious = iou_matrix(np.asarray(gt_boxes, dtype=np.float64).reshape(-1, 4),
                      np.array([d.box_xyxy for d in dets]).reshape(-1, 4))
    outcomes = []
    for g, label in enumerate(gt_labels):
        overlapping = [dets[k] for k in np.flatnonzero(ious[g] >= iou_threshold)]
        same_class = [d for d in overlapping if d.label == label]
        if same_class:
            outcome = "found" if max(d.score for d in same_class) >= score_threshold else "low_score"
        elif overlapping:
            outcome = "wrong_class"
        else:
            outcome = "loose_box" if ious[g].max(initial=0.0) >= loose_iou else "missed"
        outcomes.append(outcome)
    return outcomes
