"""Secure-grasp reasoning on hand-made adjacency matrices (paper §3.1)."""

import numpy as np
import pytest

from perception.reasoning import decide_edges, power_rule_candidates, select_secure_target, uncovered
from perception.types import Detection


def test_decision_rule_needs_both_thresholds():
    p = np.array([[0, 0.9, 0.4], [0.2, 0, 0.6], [0.55, 0.7, 0]])
    a = decide_edges(p)
    # 0→1 (0.9 > 0.2), 1→2 loses to 2→1 (0.6 < 0.7), 2→0 (0.55 > 0.4)
    np.testing.assert_array_equal(a, [[0, 1, 0], [0, 0, 0], [1, 1, 0]])


def test_power_rule_finds_the_top_of_the_longest_chain():
    # o1 on o2 on o3, o4 alone: A² ≠ 0, A³ = 0 → the row of A² with a 1 is o1
    a = np.zeros((4, 4), int)
    a[0, 1] = a[1, 2] = 1
    assert power_rule_candidates(a) == [0]
    assert uncovered(a) == [0, 3]
    assert power_rule_candidates(np.zeros((3, 3), int)) == [0, 1, 2]


def test_select_secure_target_never_picks_a_covered_object():
    dets = [Detection((0, 0, 10, 10), "box", s) for s in (0.99, 0.5, 0.8)]
    p = np.array([[0, 0, 0], [0.9, 0, 0], [0, 0, 0]])  # 1 rests on 0
    choice = select_secure_target(dets, p)
    assert choice.target == 1 and 0 not in choice.candidates
    assert "covered" in choice.reasons[0]
    strict = select_secure_target(dets, np.array([[0, 0, 0], [0.4, 0, 0], [0, 0, 0]]), cover_threshold=0.3)
    assert 0 not in strict.candidates


def test_heights_break_ties_but_never_uncover_an_object():
    dets = [Detection((0, 0, 10, 10), "box", s) for s in (0.99, 0.5, 0.8)]
    p = np.array([[0, 0, 0], [0.9, 0, 0], [0, 0, 0]])  # 1 rests on 0: 0 is covered although highest
    assert select_secure_target(dets, p, rule="uncovered").candidates == [2, 1]  # by score
    by_height = select_secure_target(dets, p, rule="uncovered", heights=[0.30, 0.25, 0.20])
    assert by_height.candidates == [1, 2] and by_height.target == 1
    assert 0 not in select_secure_target(dets, p, rule="uncovered", heights=[0.9, 0.1, 0.1]).candidates


def test_heights_must_match_the_detections():
    dets = [Detection((0, 0, 10, 10), "box", 0.9)] * 2
    with pytest.raises(ValueError, match="one per detection"):
        select_secure_target(dets, np.zeros((2, 2)), heights=[0.1])


def test_a_higher_overlapping_detection_covers_an_object_the_network_missed():
    # Pile 3,300,019: a bar with a book and another bar lying across it; GrRN gave both edges P < 0.35.
    dets = [
        Detection((190, 283, 247, 372), "bar", 0.35),  # the low bar underneath
        Detection((206, 294, 324, 438), "bar", 0.34),  # across it, 4 cm higher
        Detection((500, 100, 560, 160), "cup", 0.50),  # apart, lower still
    ]
    heights = [0.039, 0.081, 0.030]
    p = np.zeros((3, 3))
    without = select_secure_target(dets, p, rule="uncovered", heights=heights)
    assert without.candidates == [1, 0, 2]
    with_rise = select_secure_target(dets, p, rule="uncovered", heights=heights, rise_m=0.01)
    assert with_rise.candidates == [1, 2] and with_rise.target == 1
    assert with_rise.reasons[0].startswith("under [1]")
    # A neighbour that overlaps less than rise_overlap of the smaller box, or stands barely higher,
    # does not count.
    assert 0 in select_secure_target(dets, p, heights=heights, rise_m=0.05).candidates
    assert 0 in select_secure_target(dets, p, heights=heights, rise_m=0.01, rise_overlap=0.9).candidates


def test_the_rise_rule_needs_heights():
    dets = [Detection((0, 0, 10, 10), "box", 0.9)] * 2
    with pytest.raises(ValueError, match="heights"):
        select_secure_target(dets, np.zeros((2, 2)), rise_m=0.01)


def test_what_a_test_lift_showed_overrides_the_network_for_that_pair():
    # Modelled on pile 3,300,029: GrRN puts a bar on a plate (P = 0.84), and the test lift of the bar raised the
    # plate, so the plate lies on the bar. With the pair known, the plate is free and the bar covered.
    dets = [Detection((200, 200, 320, 240), "bar", 0.6), Detection((240, 170, 300, 230), "plate", 0.5)]
    p = np.array([[0, 0.84], [0.1, 0]])
    heights = [0.05, 0.03]
    assert select_secure_target(dets, p, rule="uncovered").candidates == [0]
    known = select_secure_target(dets, p, rule="uncovered", rests_on=((1, 0),))
    assert known.candidates == [1] and "covered by [1]" in known.reasons[0]
    assert "rose with [0] at a test lift" in known.reasons[1]
    # The rise rule does not count the lower object as standing over the one that rose with it.
    risen = select_secure_target(dets, p, rule="uncovered", heights=heights, rise_m=0.01, rests_on=((1, 0),))
    assert risen.candidates == [1]
    # The caller's matrix is left as it was.
    assert p[0, 1] == 0.84 and p[1, 0] == 0.1
