"""The rectangle metric's ceiling: ground-truth rectangles scored as predictions, on a hand-made pile where a
neighbour's rectangle lies inside the object's box (the answers are worked out in the comments)."""

from pathlib import Path

import pytest

from perception.csl_yolo.data import ObjectTruth, SceneTruth
from perception.csl_yolo.truth_predictions import truth_predictions
from perception.metrics.grasp import GraspScore
from perception.types import GraspRect

# B (x 60-160) overlaps A (x 0-100). B's rectangle b1 (x 75-95) lies wholly inside both boxes; b2 only in B.
# A's only rectangle a1 closes vertically at x 30, far from b1 and 90° from it.
A = ObjectTruth(1, (0.0, 0.0, 100.0, 100.0), [GraspRect(30, 50, 10, 20, 90.0)])
B = ObjectTruth(0, (60.0, 0.0, 160.0, 100.0), [GraspRect(85, 50, 10, 20, 0.0), GraspRect(130, 50, 10, 20, 0.0)])
PILE = SceneTruth("s", Path("s.png"), 200, 100, [B, A])


def _score(preds):
    score = GraspScore()
    score.add(preds, [(o.box_xyxy, o.rects) for o in PILE.objects])
    return score.result()


def test_every_rectangle_at_equal_scores_loses_an_object_to_its_neighbours_grasp():
    preds = truth_predictions(PILE, "all")
    assert len(preds) == 3 and all(p.score == 1.0 for p in preds)
    # A's associated predictions are b1 and a1 at equal scores; the first, b1, is B's grasp: A misses.
    assert _score(preds) == {"image_top1": 1.0, "object_top1": 0.5, "images": 1, "objects": 2}


def test_one_rectangle_per_object_in_no_other_box_reaches_every_object():
    preds = truth_predictions(PILE, "one-per-object")
    assert [(p.cx, p.score) for p in preds] == [(130, 2.0), (30, 2.0)]  # b2, not b1; a1 lies in no other box
    assert _score(preds)["object_top1"] == 1.0


def test_an_unknown_mode_is_refused():
    with pytest.raises(ValueError, match="'best': expected one of all, one-per-object"):
        truth_predictions(PILE, "best")
