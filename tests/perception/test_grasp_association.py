"""Which object a grasp rectangle belongs to when it lies inside several boxes."""

import pytest

from perception.grasp_association import claimed_by_other
from perception.reasoning import select_grasp
from perception.types import GraspRect

BAR = (0.0, 0.0, 120.0, 80.0)  # a long bar's box
MUG = (20.0, 30.0, 60.0, 70.0)  # a mug whose box lies inside the bar's (the camera looks obliquely)
ON_MUG = GraspRect(40.0, 50.0, 8.0, 20.0, 0.0)
ON_BAR_ONLY = GraspRect(95.0, 40.0, 8.0, 20.0, 90.0)


def test_a_rectangle_inside_a_smaller_box_belongs_to_that_object():
    assert claimed_by_other(BAR, [MUG], ON_MUG) == 0
    assert claimed_by_other(BAR, [MUG], ON_BAR_ONLY) is None
    # seen from the mug, the bar's bigger box does not claim the mug's rectangle
    assert claimed_by_other(MUG, [BAR], ON_MUG) is None


def test_a_bigger_box_never_claims_a_rectangle():
    duck = (40.0, 0.0, 80.0, 40.0)
    pile = (0.0, 0.0, 200.0, 100.0)  # a box round the whole pile
    across = GraspRect(60.0, 38.0, 20.0, 30.0, 90.0)  # on the duck, spilling over its lower edge
    assert claimed_by_other(duck, [pile], across) is None
    left, right = (0.0, 0.0, 50.0, 50.0), (46.0, 0.0, 100.0, 50.0)  # the right box is the bigger
    between = GraspRect(47.0, 25.0, 8.0, 40.0, 0.0)  # 23 px of its 40 inside the left box, 21 inside the right
    assert claimed_by_other(left, [right], between) is None
    assert claimed_by_other(right, [left], between) == 0  # the smaller box holds as much of it, and more
    assert claimed_by_other(right, [(0.0, 0.0, 30.0, 50.0)], between) is None  # a smaller box holding a little


def test_select_grasp_leaves_rectangles_claimed_by_rivals_and_says_by_whom():
    plain = select_grasp(BAR, [ON_MUG, ON_BAR_ONLY])
    assert plain.grasp == 0  # nearest the bar's centre: the fingers would close on the mug
    choice = select_grasp(BAR, [ON_MUG, ON_BAR_ONLY], rivals=[MUG])
    assert choice.grasp == 1 and choice.ranked == [1] and choice.claimed == {0: 0}
    assert select_grasp(MUG, [ON_MUG, ON_BAR_ONLY], rivals=[BAR]).grasp == 0


def test_select_grasp_ranks_by_centre_or_by_score():
    near = GraspRect(62.0, 40.0, 8.0, 20.0, 0.0, score=0.2)  # 2 px from the bar's centre, scoring low
    far = GraspRect(95.0, 40.0, 8.0, 20.0, 90.0, score=0.9)
    also_far = GraspRect(28.0, 40.0, 8.0, 20.0, 90.0, score=0.9)  # as good as `far` (35 px off), 32 px off
    assert select_grasp(BAR, [near, far, also_far]).ranked == [0, 2, 1]
    assert select_grasp(BAR, [near, far, also_far], rank="score").ranked == [2, 1, 0]  # the tie to the nearer
    assert select_grasp(BAR, [near, far, also_far], rank="score", exclude=(2,)).grasp == 1


def test_select_grasp_refuses_an_unknown_rank():
    with pytest.raises(ValueError, match="rank 'nearest': expected one of centre, score"):
        select_grasp(BAR, [ON_BAR_ONLY], rank="nearest")
