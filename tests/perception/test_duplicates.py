"""Duplicate detections of one object are merged; the merged object keeps the cautious relations."""

import numpy as np
import pytest

from perception.duplicates import merge_duplicates
from perception.reasoning import decide_edges, uncovered
from perception.types import Detection, StackGraph


def _graph(boxes, scores, adjacency, labels=None):
    labels = labels or ["book"] * len(boxes)
    dets = [Detection(box_xyxy=b, label=lab, score=s, object_id=k) for k, (b, s, lab) in
            enumerate(zip(boxes, scores, labels, strict=True))]
    return StackGraph(dets, np.array(adjacency, dtype=float))


def test_a_book_seen_twice_stops_covering_itself():
    # Pile 3,300,000 in the learned benchmark: two near-identical boxes, copy 0 "on" copy 1. Copy 0 is
    # uncovered but "rests on" its twin, so the executive grasped shallow and refused every grasp.
    g = _graph([(310.6, 178.6, 409.6, 315.8), (311.6, 175.2, 408.7, 316.0)], [0.64, 0.45], [[0, 0.77], [0.15, 0]])
    assert uncovered(decide_edges(g.adjacency)) == [0]
    merged = merge_duplicates(g, 0.8)
    assert len(merged.detections) == 1 and merged.detections[0].score == 0.64
    assert merged.adjacency.shape == (1, 1) and merged.adjacency[0, 0] == 0.0


def test_the_merged_object_keeps_the_strongest_relation_of_either_copy():
    # 0 and 2 are copies of one box; a plate (1) lies on copy 2 only; copy 0 rests on a can (3).
    boxes = [(100, 100, 200, 160), (110, 60, 190, 110), (102, 101, 199, 162), (300, 100, 360, 170)]
    p = np.zeros((4, 4))
    p[1, 2] = 0.9
    p[0, 3] = 0.7
    merged = merge_duplicates(_graph(boxes, [0.9, 0.8, 0.6, 0.7], p, ["box", "plate", "book", "can"]), 0.8)
    labels = [d.label for d in merged.detections]
    assert labels == ["box", "plate", "can"]  # best copies first; the merged one keeps the best copy's label
    assert [d.object_id for d in merged.detections] == [0, 1, 2]
    box, plate, can = 0, 1, 2
    assert merged.adjacency[plate, box] == pytest.approx(0.9)  # the plate covers the merged box
    assert merged.adjacency[box, can] == pytest.approx(0.7)  # and the merged box rests on the can
    assert uncovered(decide_edges(merged.adjacency)) == [plate]


def test_separate_objects_and_the_switched_off_setting_are_left_alone():
    g = _graph([(0, 0, 50, 50), (60, 0, 110, 50)], [0.9, 0.8], [[0, 0.6], [0.1, 0]])
    assert merge_duplicates(g, 0.8) is g
    same = _graph([(0, 0, 50, 50), (0, 0, 50, 50)], [0.9, 0.8], [[0, 0.6], [0.1, 0]])
    assert merge_duplicates(same, 1.0) is same
    with pytest.raises(ValueError, match="duplicate IoU"):
        merge_duplicates(same, 0.0)
