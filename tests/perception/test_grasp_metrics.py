"""The rectangle metric: angle ≤ 30° (mod 180°) and exact Jaccard > 0.25; image- and object-wise top-1."""

from dataclasses import replace

import pytest

from perception.metrics.grasp import GraspScore, image_top1, object_top1, rectangle_correct
from perception.types import GraspRect

GT = GraspRect(50, 50, 10, 40, 0)


def test_angle_boundary_is_inclusive_at_30_degrees():
    assert rectangle_correct(GraspRect(50, 50, 10, 40, 30), GT)
    assert not rectangle_correct(GraspRect(50, 50, 10, 40, 30.5), GT)
    assert rectangle_correct(GraspRect(50, 50, 10, 40, -30), GT)


def test_angle_compared_modulo_180():
    g = GraspRect(50, 50, 10, 40, -85)
    assert rectangle_correct(GraspRect(50, 50, 10, 40, 85), g)  # 10° apart across the boundary


def test_jaccard_must_exceed_a_quarter():
    # shifting a 40×10 rectangle along its long side by s gives IoU (40 − s)/(40 + s)
    # IoU = 0.25 exactly at s = 24; slightly less shift passes, slightly more fails
    assert rectangle_correct(GraspRect(50 + 23.9, 50, 10, 40, 0), GT)
    assert not rectangle_correct(GraspRect(50 + 24.0, 50, 10, 40, 0), GT)
    assert not rectangle_correct(GraspRect(50 + 24.1, 50, 10, 40, 0), GT)


def test_image_top1_judges_only_the_best_scoring_prediction():
    good = GraspRect(50, 50, 10, 40, 5, score=0.4)
    bad = GraspRect(150, 50, 10, 40, 0, score=0.9)
    assert not image_top1([good, bad], [GT])
    assert image_top1([replace(good, score=0.95), bad], [GT])
    assert not image_top1([], [GT])


def test_object_top1_uses_association_and_the_objects_own_rectangles():
    box_a, box_b = (20, 30, 80, 70), (120, 30, 180, 70)
    gt_a, gt_b = GT, GraspRect(150, 50, 10, 40, 90)
    pa = GraspRect(51, 50, 10, 38, 3, score=0.5)  # on A, right
    pb = GraspRect(150, 50, 10, 40, 0, score=0.9)  # on B, wrong angle (90° off)
    assert object_top1([pa, pb], box_a, [gt_a])
    assert not object_top1([pa, pb], box_b, [gt_b])
    assert not object_top1([pb], box_a, [gt_a])  # nothing associated with A
    score = GraspScore()
    score.add([pa, pb], [(box_a, [gt_a]), (box_b, [gt_b]), ((0, 0, 5, 5), [])])
    assert score.result() == {"image_top1": 0.0, "object_top1": 0.5, "images": 1, "objects": 2}
    score.add([], [((0, 0, 5, 5), [])])  # an image without rectangles is not counted
    assert score.result()["images"] == 1
    assert score.outcomes() == {"correct": 1, "neighbours_grasp": 0, "wrong_angle": 1, "wrong_place": 0, "none": 0}


def test_each_object_says_why_it_missed():
    from perception.metrics.grasp import object_outcome

    box_a = (0, 0, 100, 100)  # B (x 60-160) overlaps its right side
    gt_a, gt_b = GraspRect(30, 50, 10, 20, 90), GraspRect(85, 50, 10, 20, 0)  # gt_b lies inside both boxes
    assert object_outcome([gt_b], box_a, [gt_a], [gt_b]) == "neighbours_grasp"
    assert object_outcome([replace(gt_a, theta_deg=0)], box_a, [gt_a], [gt_b]) == "wrong_angle"
    assert object_outcome([GraspRect(20, 20, 10, 20, 90)], box_a, [gt_a], [gt_b]) == "wrong_place"
    assert object_outcome([GraspRect(300, 50, 10, 20, 0)], box_a, [gt_a], [gt_b]) == "none"
    assert object_outcome([gt_b, replace(gt_a, score=2.0)], box_a, [gt_a], [gt_b]) == "correct"


def test_empty_score():
    assert GraspScore().result() == {"image_top1": 0.0, "object_top1": 0.0, "images": 0, "objects": 0}


@pytest.mark.parametrize("theta", [-90, -45, 0, 45, 89])
def test_a_rectangle_matches_itself(theta):
    r = GraspRect(10, 10, 5, 20, theta)
    assert rectangle_correct(r, r)


def test_outcomes_split_by_category():
    box_a, box_b, box_c = (20, 30, 80, 70), (120, 30, 180, 70), (220, 30, 280, 70)
    gt_a, gt_b, gt_c = GT, GraspRect(150, 50, 10, 40, 90), GraspRect(250, 50, 10, 40, 90)
    pa = GraspRect(51, 50, 10, 38, 3, score=0.5)  # on A, right
    pb = GraspRect(150, 50, 10, 40, 0, score=0.9)  # on B, 90° off
    pc = GraspRect(250, 50, 10, 40, 85, score=0.7)  # on C, right
    score = GraspScore()
    score.add([pa, pb, pc], [(box_a, [gt_a]), (box_b, [gt_b]), (box_c, [gt_c])], ["mug", "can", "mug"])
    score.add([pb], [(box_b, [gt_b]), ((0, 0, 5, 5), [])], ["can", "mug"])  # the rectangle-less mug is not counted
    by = score.by_category()
    assert list(by) == ["can", "mug"]
    assert by["mug"]["objects"] == 2 and by["mug"]["object_top1"] == 1.0
    assert by["can"] == {"objects": 2, "object_top1": 0.0,
                         "outcomes": {"correct": 0, "neighbours_grasp": 0, "wrong_angle": 2, "wrong_place": 0,
                                      "none": 0}}
    assert sum(p["objects"] for p in by.values()) == score.result()["objects"]


def test_categories_must_match_the_objects():
    with pytest.raises(ValueError, match="1 categories for 2 objects"):
        GraspScore().add([], [((0, 0, 5, 5), [GT]), ((0, 0, 5, 5), [GT])], ["mug"])
