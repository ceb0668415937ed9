"""Faint detections are kept only where they stand on a detected object; copies and loners are left out."""

import numpy as np
import pytest

from perception.faint_on_top import faint_on_top, subgraph
from perception.types import Detection, StackGraph

PLATE = (100.0, 100.0, 300.0, 200.0)  # a wide detected object
ON_PLATE = (180.0, 120.0, 230.0, 170.0)  # a small box inside it
ASIDE = (400.0, 100.0, 450.0, 150.0)  # nowhere near it


def _graph(boxes, scores, adjacency=None):
    dets = [Detection(box_xyxy=b, label="box", score=s, object_id=k) for k, (b, s) in enumerate(zip(boxes, scores,
                                                                                                    strict=True))]
    n = len(dets)
    return StackGraph(dets, np.zeros((n, n)) if adjacency is None else np.asarray(adjacency, float))


def test_a_faint_box_standing_on_a_detected_object_is_kept():
    g = _graph([PLATE, ON_PLATE], [0.8, 0.15])
    assert faint_on_top(g, [0.03, 0.10], score_threshold=0.3, rise_m=0.02) == [0, 1]


def test_a_faint_box_lower_than_the_object_it_overlaps_or_not_high_enough_is_left_out():
    g = _graph([PLATE, ON_PLATE], [0.8, 0.15])
    assert faint_on_top(g, [0.10, 0.03], score_threshold=0.3, rise_m=0.02) == [0]
    assert faint_on_top(g, [0.03, 0.045], score_threshold=0.3, rise_m=0.02) == [0]  # 1.5 cm: within the rise


def test_a_faint_box_overlapping_nothing_kept_is_left_out_even_when_high():
    g = _graph([PLATE, ASIDE], [0.8, 0.2])
    assert faint_on_top(g, [0.03, 0.20], score_threshold=0.3, rise_m=0.02) == [0]


def test_a_faint_copy_of_a_kept_object_is_left_out():
    shifted = (104.0, 98.0, 306.0, 204.0)  # IoU about 0.92 with the plate, its top "higher" (a neighbour's pixels)
    g = _graph([PLATE, shifted], [0.8, 0.2])
    assert faint_on_top(g, [0.03, 0.10], score_threshold=0.3, rise_m=0.02) == [0]


def test_of_two_faint_copies_on_an_object_only_the_better_one_stays():
    copy = (181.0, 121.0, 231.0, 171.0)
    g = _graph([PLATE, copy, ON_PLATE], [0.8, 0.12, 0.25])
    assert faint_on_top(g, [0.03, 0.10, 0.10], score_threshold=0.3, rise_m=0.02) == [0, 2]


def test_a_faint_box_on_another_faint_box_is_not_kept_through_it():
    g = _graph([PLATE, ON_PLATE], [0.25, 0.15])  # nothing scores 0.3: nothing to stand on
    assert faint_on_top(g, [0.03, 0.10], score_threshold=0.3, rise_m=0.02) == []


def test_the_heights_must_match_the_detections():
    with pytest.raises(ValueError, match="heights: expected one per detection"):
        faint_on_top(_graph([PLATE], [0.8]), [], score_threshold=0.3, rise_m=0.02)


def test_the_subgraph_keeps_the_kept_objects_relations():
    p = [[0, 0.1, 0.2], [0.9, 0, 0.3], [0.4, 0.5, 0]]
    g = subgraph(_graph([PLATE, ON_PLATE, ASIDE], [0.8, 0.2, 0.1], p), [0, 1])
    assert [d.box_xyxy for d in g.detections] == [PLATE, ON_PLATE]
    np.testing.assert_allclose(g.adjacency, [[0, 0.1], [0.9, 0]])
