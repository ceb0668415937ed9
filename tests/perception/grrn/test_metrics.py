"""The paper's relationship metrics on hand-made images whose answers are worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from perception.metrics.relationship import (
    I_ON_J,
    J_ON_I,
    NONE,
    UNDECIDED,
    RelationshipMetrics,
    evaluate_image,
    match_detections,
    predicted_relation,
)
from perception.types import Detection, StackGraph

# Three objects: a rests on b, b rests on c.
GT_BOXES = np.array([[10, 10, 50, 50], [30, 30, 90, 90], [60, 60, 150, 150]], dtype=float)
GT_LABELS = ["a", "b", "c"]
GT_ADJ = np.array([[0, 1, 0], [0, 0, 1], [0, 0, 0]])


def graph(order, labels=None, scores=None, adjacency=None, extra=()):
    """Detections of the ground-truth objects in `order` (+ extra (box, label) detections), with the
    true relations as probabilities 0.9 / 0.1 unless an adjacency is given."""
    labels = labels or [GT_LABELS[g] for g in order]
    dets = [
        Detection(tuple(GT_BOXES[g]), labels[k], 0.9 if scores is None else scores[k], k) for k, g in enumerate(order)
    ]
    dets += [Detection(tuple(b), lab, 0.8, len(dets) + k) for k, (b, lab) in enumerate(extra)]
    if adjacency is None:
        n = len(dets)
        adjacency = np.full((n, n), 0.1)
        for a, ga in enumerate(order):
            for b, gb in enumerate(order):
                if GT_ADJ[ga, gb]:
                    adjacency[a, b] = 0.9
        np.fill_diagonal(adjacency, 0)
    return StackGraph(dets, np.asarray(adjacency, dtype=float))


def summary(*graphs_and_gt):
    m = RelationshipMetrics()
    for g, (boxes, labels, adj) in graphs_and_gt:
        m.add(evaluate_image(g, boxes, labels, adj))
    return m.summary()


GT = (GT_BOXES, GT_LABELS, GT_ADJ)


def test_perfect_prediction_in_another_order_scores_one():
    s = summary((graph([2, 0, 1]), GT))
    assert s == {"OR": 1.0, "OP": 1.0, "RR": 1.0, "RP": 1.0, "IA": 1.0, "IA_by_count": {"3": [1, 1]}, "images": 1}


def test_a_wrong_class_loses_the_object_and_its_pairs():
    s = summary((graph([0, 1, 2], labels=["a", "b", "a"]), GT))
    # 2 of 3 objects matched; of 3 detected pairs only (a, b) has both matched and is right.
    assert s["OR"] == pytest.approx(2 / 3) and s["OP"] == pytest.approx(2 / 3)
    assert s["RR"] == pytest.approx(1 / 3) and s["RP"] == pytest.approx(1 / 3)
    assert s["IA"] == 0.0


def test_a_false_detection_costs_precision_not_recall():
    s = summary((graph([0, 1, 2], extra=[((200, 200, 260, 260), "a")]), GT))
    assert s["OR"] == 1.0 and s["OP"] == pytest.approx(3 / 4)
    assert s["RR"] == 1.0 and s["RP"] == pytest.approx(3 / 6)  # 6 detected pairs, 3 right
    assert s["IA"] == 0.0


def test_a_missed_object_and_a_reversed_relation():
    missed = summary((graph([0, 1]), GT))
    assert missed["OR"] == pytest.approx(2 / 3) and missed["OP"] == 1.0
    assert missed["RR"] == pytest.approx(1 / 3) and missed["RP"] == 1.0 and missed["IA"] == 0.0
    adj = np.array([[0, 0.2, 0.1], [0.9, 0, 0.9], [0.1, 0.1, 0]])  # says b on a: wrong; b on c: right
    reversed_ = summary((graph([0, 1, 2], adjacency=adj), GT))
    assert reversed_["RR"] == pytest.approx(2 / 3) and reversed_["RP"] == pytest.approx(2 / 3)


def test_the_papers_decision_rule():
    p = np.array([[0, 0.6], [0.7, 0]])
    assert predicted_relation(p, 0, 1) == J_ON_I and predicted_relation(p, 1, 0) == I_ON_J
    assert predicted_relation(np.array([[0, 0.7], [0.7, 0]]), 0, 1) == UNDECIDED  # tie above 0.5
    assert predicted_relation(np.array([[0, 0.4], [0.49, 0]]), 0, 1) == NONE
    assert predicted_relation(np.array([[0, 0.5], [0.3, 0]]), 0, 1) == UNDECIDED  # not > 0.5, not < 0.5
    # An undecided pair is a false positive even though the truth is "none".
    gt = (GT_BOXES[:2], ["a", "c"], np.zeros((2, 2)))
    dets = [Detection(tuple(GT_BOXES[0]), "a", 0.9), Detection(tuple(GT_BOXES[1]), "c", 0.9)]
    s = summary((StackGraph(dets, np.array([[0, 0.7], [0.7, 0]])), gt))
    assert s["RR"] == 0.0 and s["RP"] == 0.0


def test_matching_needs_iou_above_half_same_class_best_score_first():
    gt = np.array([[0, 0, 100, 100]], dtype=float)
    half = np.array([[0, 0, 100, 50]], dtype=float)  # IoU exactly 0.5: not matched
    assert match_detections(half, ["a"], np.array([0.9]), gt, ["a"]) == [-1]
    assert match_detections(gt, ["b"], np.array([0.9]), gt, ["a"]) == [-1]
    two = np.array([[0, 0, 100, 90], [0, 0, 100, 100]], dtype=float)
    assert match_detections(two, ["a", "a"], np.array([0.6, 0.95]), gt, ["a"]) == [-1, 0]


def test_score_threshold_and_ia_by_count():
    low = graph([0, 1, 2], scores=[0.9, 0.9, 0.3])  # the third is dropped at 0.5
    two_objects = (GT_BOXES[:2], GT_LABELS[:2], GT_ADJ[:2, :2])
    s = summary((graph([0, 1, 2]), GT), (low, GT), (graph([1, 0]), two_objects))
    assert s["IA_by_count"] == {"2": [1, 1], "3": [1, 2]}
    assert s["IA"] == pytest.approx(2 / 3) and s["images"] == 3
    assert s["OR"] == pytest.approx(7 / 8)


def test_empty_dataset_reports_zeros():
    assert RelationshipMetrics().summary() == {
        "OR": 0.0,
        "OP": 0.0,
        "RR": 0.0,
        "RP": 0.0,
        "IA": 0.0,
        "IA_by_count": {},
        "images": 0,
    }


def test_each_object_gets_the_reason_it_is_or_is_not_found():
    from perception.metrics.object_outcomes import object_outcomes

    boxes = np.array([[0, 0, 40, 40], [100, 0, 140, 40], [200, 0, 240, 40], [300, 0, 340, 40], [400, 0, 440, 40]],
                     dtype=float)
    labels = ["can", "mug", "cup", "box", "ball"]
    dets = [
        Detection((1, 1, 41, 41), "can", 0.8),  # found
        Detection((100, 0, 140, 40), "mug", 0.4),  # right box and class, below the threshold
        Detection((100, 0, 141, 40), "cup", 0.9),  # (a confident duplicate of the wrong class: mug still low_score)
        Detection((200, 0, 240, 40), "plate", 0.9),  # only the wrong class on the cup
        Detection((300, 0, 352, 40), "box", 0.9),  # IoU 40/52 ≈ 0.77: found
        Detection((420, 0, 470, 40), "ball", 0.9),  # IoU 20/70 ≈ 0.29 on the ball: missed
    ]
    pred = StackGraph(dets, np.zeros((len(dets), len(dets))))
    assert object_outcomes(pred, boxes, labels, score_threshold=0.5) == [
        "found", "low_score", "wrong_class", "found", "missed"]
    assert object_outcomes(pred, boxes, labels, score_threshold=0.5, loose_iou=0.25)[4] == "loose_box"
    assert object_outcomes(pred, boxes, labels, score_threshold=0.3)[1] == "found"
    assert object_outcomes(StackGraph([], np.zeros((0, 0))), boxes[:1], labels[:1]) == ["missed"]
