"""Exact rotated-rectangle IoU against hand-computed cases and OpenCV; rotated NMS."""

import math

import cv2
import numpy as np
import pytest

from perception.csl_yolo.rotated import box_rect_overlap, polygon_area, rotated_iou, rotated_nms
from perception.grasp_association import grasp_object_overlap, select_grasp_for_object
from perception.grasp_convert import rect_to_cv2
from perception.types import GraspRect


def test_identical_rectangles():
    r = GraspRect(10, 20, 4, 9, 37)
    assert rotated_iou(r, r) == pytest.approx(1.0)


def test_shifted_squares_by_hand():
    # 2×2 squares offset by 1 in x: intersection 2, union 6
    assert rotated_iou(GraspRect(0, 0, 2, 2, 0), GraspRect(1, 0, 2, 2, 0)) == pytest.approx(1 / 3)


def test_cross_by_hand():
    # 10×2 bars crossing at right angles: intersection 2×2 = 4, union 20 + 20 − 4 = 36
    assert rotated_iou(GraspRect(5, 5, 2, 10, 0), GraspRect(5, 5, 2, 10, -90)) == pytest.approx(4 / 36)


def test_square_and_its_45_degree_turn_by_hand():
    # the octagon left of a 2×2 square by the same square turned 45°: area 8√2 − 8
    inter = 8 * math.sqrt(2) - 8
    assert rotated_iou(GraspRect(0, 0, 2, 2, 0), GraspRect(0, 0, 2, 2, 45)) == pytest.approx(inter / (8 - inter))


def test_half_turn_is_the_same_rectangle():
    assert rotated_iou(GraspRect(3, 4, 5, 12, 30), GraspRect(3, 4, 5, 12, -150)) == pytest.approx(1.0)


def test_disjoint_and_touching():
    assert rotated_iou(GraspRect(0, 0, 2, 2, 0), GraspRect(10, 0, 2, 2, 10)) == 0.0
    assert rotated_iou(GraspRect(0, 0, 2, 2, 0), GraspRect(2, 0, 2, 2, 0)) == pytest.approx(0.0, abs=1e-12)


def test_contained():
    assert rotated_iou(GraspRect(0, 0, 10, 10, 0), GraspRect(0, 0, 2, 2, 33)) == pytest.approx(4 / 100)


def test_agrees_with_opencv_on_random_pairs():
    rng = np.random.default_rng(3)
    for _ in range(300):
        a = GraspRect(*rng.uniform(0, 40, 2), *rng.uniform(2, 30, 2), rng.uniform(-90, 90))
        b = GraspRect(a.cx + rng.normal(0, 6), a.cy + rng.normal(0, 6), *rng.uniform(2, 30, 2), rng.uniform(-90, 90))
        kind, pts = cv2.rotatedRectangleIntersection(rect_to_cv2(a), rect_to_cv2(b))
        inter = 0.0 if pts is None else cv2.contourArea(cv2.convexHull(pts))
        cv_iou = inter / (a.w * a.h + b.w * b.h - inter)
        assert rotated_iou(a, b) == pytest.approx(cv_iou, abs=2e-3)


def test_box_overlap_by_hand():
    # a 10×2 rectangle centred on the box's right edge: half of it inside
    assert box_rect_overlap((0, 0, 20, 20), GraspRect(20, 10, 2, 10, 0)) == pytest.approx(0.5)
    assert grasp_object_overlap((0, 0, 20, 20), GraspRect(10, 10, 2, 10, 60)) == pytest.approx(1.0)
    assert grasp_object_overlap((0, 0, 20, 20), GraspRect(40, 40, 2, 10, 0)) == 0.0
    # a diamond (square turned 45°) with its centre on a box corner: a quarter inside
    assert grasp_object_overlap((0, 0, 20, 20), GraspRect(20, 20, 4, 4, 45)) == pytest.approx(0.25)


def test_select_grasp_takes_the_nearest_associated():
    rects = [GraspRect(2, 10, 2, 6, 0), GraspRect(9, 10, 2, 6, 0), GraspRect(25, 10, 2, 6, 0)]
    assert select_grasp_for_object((0, 0, 20, 20), rects) == 1
    assert select_grasp_for_object((100, 100, 120, 120), rects) is None


def test_polygon_area():
    assert polygon_area([(0, 0), (4, 0), (4, 3)]) == pytest.approx(6)
    assert polygon_area([(0, 0), (4, 0)]) == 0


def test_nms_keeps_the_best_of_each_cluster():
    rects = np.array([[10, 10, 4, 12, 0], [10.5, 10, 4, 12, 2], [50, 50, 4, 12, 0], [10, 10, 4, 12, 90]])
    scores = np.array([0.6, 0.9, 0.5, 0.8])
    keep = rotated_nms(rects, scores, iou_threshold=0.4)
    # 1 suppresses 0 (nearly identical); 3 is perpendicular (IoU 16/80), survives; 2 is far away
    assert keep.tolist() == [1, 3, 2]
    assert rotated_nms(rects, scores, iou_threshold=0.1).tolist() == [1, 3, 2][:1] + [2]
    assert rotated_nms(rects, scores, 0.4, max_det=2).tolist() == [1, 3]
    assert rotated_nms(np.zeros((0, 5)), np.zeros(0), 0.5).tolist() == []
    with pytest.raises(ValueError, match="scores"):
        rotated_nms(rects, scores[:2], 0.5)
