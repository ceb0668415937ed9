"""The rectangle metric for grasp detection (Cornell convention, paper §4.4).

A predicted rectangle is correct for a ground-truth rectangle when
  1. their angles differ by at most 30° (≤ 30°), compared modulo 180°, and
  2. their Jaccard index |A ∩ B| / |A ∪ B| is strictly greater than 0.25, computed exactly on
     the rotated polygons (perception.csl_yolo.rotated, no rasterisation).

image_top1 (Cornell's protocol): per image, the highest-scoring prediction is correct if it
matches any ground-truth rectangle of the image.
object_top1: per ground-truth object, the highest-scoring prediction associated with it by
K(o, g) = area(box_o ∩ g) / area(g) > 0.5 is correct if it matches one of that object's
rectangles; an object with no associated prediction counts as a miss.
Images (objects) without ground-truth rectangles are left out of the counts.

GraspScore.outcomes() says why each object scored as it did (see OUTCOMES); by_category() splits the
outcomes by the objects' categories when add() is given them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from perception.csl_yolo.rotated import rotated_iou
from perception.grasp_association import ASSOCIATION_THRESHOLD, grasp_object_overlap
from perception.grasp_convert import angle_diff_deg
from perception.types import GraspRect

ANGLE_TOLERANCE_DEG = 30.0  # inclusive: a difference of exactly 30° passes
JACCARD_THRESHOLD = 0.25  # exclusive: the IoU must exceed it

# Per object, what its best-scoring associated prediction was: correct; a correct grasp of a neighbour
# (whose rectangle lies more than half inside this object's box too); one that would be correct turned to
# the angle of one of this object's rectangles (right place, wrong angle); one in the wrong place (or of
# the wrong size); or none at all.
OUTCOMES = ("correct", "neighbours_grasp", "wrong_angle", "wrong_place", "none")


def rectangle_correct(pred: GraspRect, truth: GraspRect) -> bool:
    """The rectangle metric for one pair."""
    if angle_diff_deg(pred.theta_deg, truth.theta_deg) > ANGLE_TOLERANCE_DEG:
        return False
    return rotated_iou(pred, truth) > JACCARD_THRESHOLD


def matches_any(pred: GraspRect, truths: Sequence[GraspRect]) -> bool:
    return any(rectangle_correct(pred, t) for t in truths)


def object_outcome(preds: Sequence[GraspRect], box_xyxy: Sequence[float], truths: Sequence[GraspRect],
                   neighbour_truths: Sequence[GraspRect]) -> str:
    """One of OUTCOMES for one object (object_top1 is outcome == "correct")."""
    best = _best([p for p in preds if grasp_object_overlap(box_xyxy, p) > ASSOCIATION_THRESHOLD])
    if best is None:
        return "none"
    if matches_any(best, truths):
        return "correct"
    if matches_any(best, neighbour_truths):
        return "neighbours_grasp"
    turned = (rotated_iou(replace(best, theta_deg=t.theta_deg), t) > JACCARD_THRESHOLD for t in truths)
    return "wrong_angle" if any(turned) else "wrong_place"


def _best(preds: Sequence[GraspRect]) -> GraspRect | None:
    return max(preds, key=lambda r: r.score) if preds else None


def image_top1(preds: Sequence[GraspRect], truths: Sequence[GraspRect]) -> bool:
    """Cornell top-1 for one image: the best-scoring prediction matches any ground truth."""
    best = _best(preds)
    return best is not None and matches_any(best, truths)


def object_top1(preds: Sequence[GraspRect], box_xyxy: Sequence[float], truths: Sequence[GraspRect]) -> bool:
    """Top-1 for one object: the best-scoring prediction with K(o, g) > 0.5 matches its rectangles."""
    associated = [p for p in preds if grasp_object_overlap(box_xyxy, p) > ASSOCIATION_THRESHOLD]
    best = _best(associated)
    return best is not None and matches_any(best, truths)


@dataclass
class GraspScore:
    """Accumulates both top-1 accuracies over a dataset."""

    images: int = 0
    image_hits: int = 0
    objects: int = 0
    object_hits: int = 0
    outcome_counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(OUTCOMES, 0))
    category_counts: dict[str, dict[str, int]] = field(default_factory=dict)

    def add(self, preds: Sequence[GraspRect], objects: Sequence[tuple[Sequence[float], Sequence[GraspRect]]],
            categories: Sequence[str] | None = None) -> None:
        """One image: its predictions and its objects as (box_xyxy, ground-truth rectangles), optionally with each
        object's category (for by_category)."""
        if categories is not None and len(categories) != len(objects):
            raise ValueError(f"{len(categories)} categories for {len(objects)} objects")
        all_truths = [r for _, rects in objects for r in rects]
        if all_truths:
            self.images += 1
            self.image_hits += image_top1(preds, all_truths)
        for k, (box, rects) in enumerate(objects):
            if rects:
                others = [r for j, (_, theirs) in enumerate(objects) if j != k for r in theirs]
                outcome = object_outcome(preds, box, rects, others)  # "correct" is object_top1's hit
                self.objects += 1
                self.object_hits += outcome == "correct"
                self.outcome_counts[outcome] += 1
                if categories is not None:
                    self.category_counts.setdefault(categories[k], dict.fromkeys(OUTCOMES, 0))[outcome] += 1

    def outcomes(self) -> dict[str, int]:
        """{outcome: objects} over every object counted (they sum to `objects`)."""
        return dict(self.outcome_counts)

    def by_category(self) -> dict[str, dict]:
        """{category: {"objects": n, "object_top1": share correct, "outcomes": {outcome: objects}}} over the objects
        added with a category, categories in name order."""
        result = {}
        for name in sorted(self.category_counts):
            counts = self.category_counts[name]
            n = sum(counts.values())
            result[name] = {"objects": n, "object_top1": counts["correct"] / n, "outcomes": dict(counts)}
        return result

    def result(self) -> dict:
        return {
            "image_top1": self.image_hits / self.images if self.images else 0.0,
            "object_top1": self.object_hits / self.objects if self.objects else 0.0,
            "images": self.images,
            "objects": self.objects,
        }
