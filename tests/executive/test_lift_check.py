"""The test lift's check: what rose between the frame after the grip and the frame at the test lift,
leaving out the target, the hand, and the arm in front of the pile."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from executive.lift_check import check_lift
from executive.top_face import top_face_mask
from robot.grasp_pose import top_down_grasp
from tests.executive.nodes.fake_world import CAMERA_HEIGHT, K, frame_with_boxes, pixel_box

LIFT = 0.012
TARGET = (0.0, -0.50, 0.03, 0.03, 0.05)  # x, y, half x, half y, height (m)
NEIGHBOUR = (0.10, -0.50, 0.04, 0.02, 0.03)
# The hand at the test lift: top-down over the target, the fingertips 12 mm below its top, raised by LIFT.
HAND = top_down_grasp((0.0, -0.50, 0.05 - 0.012 + LIFT), 0.0).matrix()
# The open fingers beside the target (along the closing axis x), as boxes of the height their tops reach.
FINGERS = [(-0.045, -0.50, 0.006, 0.01, 0.09), (0.045, -0.50, 0.006, 0.01, 0.09)]


def _raised(target, *extra):
    return (*target[:4], target[4] + LIFT, *extra)


def _check(before, gripped, lifted, hand=HAND, target_box=None, face=None):
    box = target_box if target_box is not None else pixel_box(*TARGET)
    return check_lift(before, gripped, lifted, hand, box, target_face=face)


def test_nothing_rises_when_only_the_target_and_the_hand_go_up():
    before = frame_with_boxes([TARGET, NEIGHBOUR])
    gripped = frame_with_boxes([TARGET, NEIGHBOUR, *FINGERS])
    lifted = frame_with_boxes([_raised(TARGET), NEIGHBOUR, *[_raised(f) for f in FINGERS]])
    result = _check(before, gripped, lifted)
    assert not result.raised(60) and result.patch_pixels == 0
    assert result.compared_pixels > 100_000


def test_a_neighbour_lifted_with_the_target_is_found_where_it_is():
    before = frame_with_boxes([TARGET, NEIGHBOUR])
    gripped = frame_with_boxes([TARGET, NEIGHBOUR, *FINGERS])
    lifted = frame_with_boxes([_raised(TARGET), _raised(NEIGHBOUR), *[_raised(f) for f in FINGERS]])
    result = _check(before, gripped, lifted)
    assert result.raised(60)
    u0, v0, u1, v1 = pixel_box(*NEIGHBOUR)
    u, v = result.patch_center_uv
    assert u0 <= u <= u1 and v0 <= v <= v1
    assert result.patch_rise_m == pytest.approx(LIFT, abs=1e-3)
    # A rise below min_rise is not one.
    assert not check_lift(before, gripped, lifted, HAND, pixel_box(*TARGET), min_rise=0.02).raised(60)


def test_what_the_grip_moved_before_the_lift_does_not_count():
    before = frame_with_boxes([TARGET, NEIGHBOUR])
    bumped = (NEIGHBOUR[0] + 0.01, *NEIGHBOUR[1:4], NEIGHBOUR[4] + 0.01)  # pushed and tipped by the fingers
    gripped = frame_with_boxes([TARGET, bumped, *FINGERS])
    lifted = frame_with_boxes([_raised(TARGET), bumped, *[_raised(f) for f in FINGERS]])
    assert not _check(before, gripped, lifted).raised(60)


def test_the_hand_is_left_out_only_where_the_hand_is():
    slab = (0.06, -0.50, 0.02, 0.03, 0.02)  # a low neighbour against the target, under a finger
    finger = (0.045, -0.50, 0.006, 0.01, 0.045)  # seen from above: its top, 2.5 cm over the slab
    before = frame_with_boxes([TARGET, slab])
    gripped = frame_with_boxes([TARGET, slab, finger])
    lifted = frame_with_boxes([_raised(TARGET), slab, _raised(finger)])
    box = pixel_box(*TARGET)
    # A small margin round the target's box: the finger lies outside it.
    assert not check_lift(before, gripped, lifted, HAND, box, margin_px=4).raised(60)
    # The same pixels rise by LIFT, close above the slab: a rise, unless they are the hand.
    elsewhere = top_down_grasp((0.2, -0.3, 0.05), 0.0).matrix()
    assert check_lift(before, gripped, lifted, elsewhere, box, margin_px=4).raised(60)


def test_something_resting_on_the_target_between_the_fingers_is_found():
    # A small thing lying on the target, beside the grasp's centre: between the fingers, inside the hand's box
    # and the face's margin, but higher than the target's top face. It rides up with the target.
    rider = (0.0, -0.515, 0.012, 0.01, 0.07)
    before = frame_with_boxes([TARGET, rider])
    gripped = frame_with_boxes([TARGET, rider, *FINGERS])
    face = top_face_mask(before, *_box_center(pixel_box(*TARGET)))
    assert face is not None
    fingers_up = [_raised(f) for f in FINGERS]
    alone = frame_with_boxes([_raised(TARGET), rider, *fingers_up])
    assert not _check(before, gripped, alone, face=face).raised(60)
    both = frame_with_boxes([_raised(TARGET), _raised(rider), *fingers_up])
    result = _check(before, gripped, both, face=face)
    assert result.raised(60) and result.patch_rise_m == pytest.approx(LIFT, abs=1e-3)
    u0, v0, u1, v1 = pixel_box(*rider)
    u, v = result.patch_center_uv
    assert u0 <= u <= u1 and v0 <= v <= v1
    # Where the hand stood in front of it in the frame after the grip, it is the hand's.
    over = (0.0, -0.515, 0.014, 0.012, 0.09)  # a finger part right above the rider
    gripped_over = frame_with_boxes([TARGET, rider, *FINGERS, over])
    covered = frame_with_boxes([_raised(TARGET), _raised(rider), *fingers_up, _raised(over)])
    assert not _check(before, gripped_over, covered, face=face).raised(60)


def test_the_arm_in_front_of_the_pile_is_left_out():
    forearm = (-0.12, -0.40, 0.03, 0.06, 0.30)  # far above anything in `before`
    before = frame_with_boxes([TARGET, NEIGHBOUR])
    gripped = frame_with_boxes([TARGET, NEIGHBOUR, *FINGERS, forearm])
    lifted = frame_with_boxes([_raised(TARGET), NEIGHBOUR, *[_raised(f) for f in FINGERS], _raised(forearm)])
    assert not _check(before, gripped, lifted).raised(60)


def test_a_long_target_beyond_its_detection_box_is_left_out_by_its_top_face():
    bar = (0.0, -0.50, 0.10, 0.02, 0.05)
    before = frame_with_boxes([bar])
    gripped = frame_with_boxes([bar, *FINGERS])
    lifted = frame_with_boxes([_raised(bar), *[_raised(f) for f in FINGERS]])
    half_box = pixel_box(0.0, -0.50, 0.03, 0.02, 0.05)  # the detection saw only the bar's middle
    assert _check(before, gripped, lifted, target_box=half_box).raised(60)
    u0, v0, u1, v1 = half_box
    face = top_face_mask(before, (u0 + u1) / 2, (v0 + v1) / 2)
    assert face is not None and face.sum() > 1000
    assert not _check(before, gripped, lifted, target_box=half_box, face=face).raised(60)


def test_an_object_under_the_target_lifted_with_it_is_found_inside_the_targets_box():
    # A bar on a book, one detection box round both (GrRN often misses the lower object): pads that reach
    # down to the book lift it too. The book's top beside the bar rises, inside the box but off the bar.
    book = (0.0, -0.50, 0.06, 0.08, 0.03)  # wider than the hand: its far parts stay in view
    bar = (0.0, -0.50, 0.05, 0.012, 0.055)
    both_box = pixel_box(*book[:4], bar[4])
    before = frame_with_boxes([book, bar])
    gripped = frame_with_boxes([book, bar, *FINGERS])
    face = top_face_mask(before, *_box_center(pixel_box(*bar)))
    assert face is not None
    bar_alone = frame_with_boxes([book, _raised(bar), *[_raised(f) for f in FINGERS]])
    assert not _check(before, gripped, bar_alone, target_box=both_box, face=face).raised(60)
    with_book = frame_with_boxes([_raised(book), _raised(bar), *[_raised(f) for f in FINGERS]])
    result = _check(before, gripped, with_book, target_box=both_box, face=face)
    assert result.raised(60) and result.patch_rise_m == pytest.approx(LIFT, abs=1e-3)
    u0, v0, u1, v1 = both_box
    u, v = result.patch_center_uv
    assert u0 <= u <= u1 and v0 <= v <= v1
    # Without a top face the whole box stands in for the target, and hides the book.
    assert not _check(before, gripped, with_book, target_box=both_box).raised(60)


def test_the_targets_own_sides_beside_its_top_face_are_left_out():
    # A long can lying on its side, seen from above: the top face is the crest; the flanks fall away beside
    # it, within a centimetre, and rise with it. Beyond the hand (its ends) only the footprint leaves them out
    # (a margin of 4 px is under 5 mm here); a neighbour lying 2 cm off the crest and lifted too is found.
    crest = (0.0, -0.50, 0.12, 0.012, 0.06)
    flanks = (0.0, -0.50, 0.12, 0.02, 0.045)
    neighbour = (0.10, -0.465, 0.02, 0.012, 0.03)
    before = frame_with_boxes([neighbour, flanks, crest])
    gripped = frame_with_boxes([neighbour, flanks, crest, *FINGERS])
    face = top_face_mask(before, *_box_center(pixel_box(*crest)))
    assert face is not None
    box = pixel_box(*crest[:3], 0.05, crest[4])  # the detection holds the neighbour too
    raised = [_raised(flanks), _raised(crest), *[_raised(f) for f in FINGERS]]
    alone = frame_with_boxes([neighbour, *raised])
    assert not check_lift(before, gripped, alone, HAND, box, target_face=face, margin_px=4).raised(60)
    both = frame_with_boxes([_raised(neighbour), *raised])
    assert check_lift(before, gripped, both, HAND, box, target_face=face, margin_px=4).raised(60)


def _with_leaning_bar(frame, lift=0.0, x0=-0.08, x1=0.08, half_y=0.015, z0=0.01, z1=0.07):
    """`frame` with a bar added whose top rises from z0 at x0 to z1 at x1 (one end on the table, the other
    on something), raised by `lift`, seen by the fake world's top-down camera."""
    t, slope = frame.T_base_camera, (z1 - z0) / (x1 - x0)
    v, u = np.mgrid[0 : K.height, 0 : K.width]
    k = (u - K.cx) / K.fx
    base = z0 + lift - slope * x0  # top height at x = 0
    x = (t[0, 3] + k * (CAMERA_HEIGHT - base)) / (1 + k * slope)  # where the pixel's ray meets the top
    d = CAMERA_HEIGHT - (base + slope * x)
    y = t[1, 3] - (v - K.cy) / K.fy * d
    on = (x >= x0) & (x <= x1) & (np.abs(y + 0.50) <= half_y)
    depth = frame.depth_m.copy()
    depth[on] = np.minimum(depth[on], d[on])
    return dataclasses.replace(frame, depth_m=depth.astype(np.float32))


def test_a_leaning_targets_whole_top_face_is_left_out():
    # A bar with one end on the table: the level band round the grasp's centre covers its middle only, and
    # its ends rise with it beyond the hand. The face as it leans covers it all.
    before = _with_leaning_bar(frame_with_boxes([]))
    gripped = _with_leaning_bar(frame_with_boxes(FINGERS))
    lifted = _with_leaning_bar(frame_with_boxes([_raised(f) for f in FINGERS]), lift=LIFT)
    centre = pixel_box(0.0, -0.50, 0.0, 0.0, 0.04)[:2]
    level = top_face_mask(before, *centre)
    face = top_face_mask(before, *centre, sloped=True)
    assert level is not None and face is not None and face.sum() > 2 * level.sum()
    box = pixel_box(0.0, -0.50, 0.03, 0.015, 0.04)  # a detection of the bar's middle
    assert check_lift(before, gripped, lifted, HAND, box, target_face=level, margin_px=4).raised(60)
    assert not check_lift(before, gripped, lifted, HAND, box, target_face=face, margin_px=4).raised(60)


def _box_center(box):
    u0, v0, u1, v1 = box
    return (u0 + u1) / 2, (v0 + v1) / 2


def test_frames_from_a_moved_camera_or_of_another_size_are_refused():
    before = frame_with_boxes([TARGET])
    t = np.array(before.T_base_camera)
    t[0, 3] += 0.01
    moved = dataclasses.replace(before, T_base_camera=t)
    with pytest.raises(ValueError, match="camera moved"):
        _check(before, before, moved)
    small = dataclasses.replace(before, depth_m=before.depth_m[:100, :100])
    with pytest.raises(ValueError, match="differ in size"):
        _check(before, small, before)


def test_a_neighbour_that_sinks_as_the_target_rises_is_found_and_the_table_coming_into_view_is_not():
    # A neighbour leaning on the target's side sinks a little as the target rises out from under it (in the
    # learned benchmark by 7-9 mm at the test lift, before it fell during the lift). Nothing rises.
    leaner = (0.08, -0.50, 0.03, 0.03, 0.04)
    sunk = (*leaner[:4], leaner[4] - 0.008)
    before = frame_with_boxes([TARGET, leaner])
    gripped = frame_with_boxes([TARGET, leaner, *FINGERS])
    face = top_face_mask(before, *_box_center(pixel_box(*TARGET)))
    fingers_up = [_raised(f) for f in FINGERS]
    steady = _check(before, gripped, frame_with_boxes([_raised(TARGET), leaner, *fingers_up]), face=face)
    assert steady.sunk_pixels == 0 and not steady.sank(300)
    result = _check(before, gripped, frame_with_boxes([_raised(TARGET), sunk, *fingers_up]), face=face)
    assert not result.raised(60) and result.sank(300)
    assert result.sunk_m == pytest.approx(0.008, abs=1e-3)
    u0, v0, u1, v1 = pixel_box(*leaner)
    u, v = result.sunk_center_uv
    assert u0 <= u <= u1 and v0 <= v <= v1
    # A surface that drops by more than the test lift is something behind coming into view, not a neighbour
    # losing its support.
    behind = (*leaner[:4], leaner[4] - 0.02)
    assert _check(before, gripped, frame_with_boxes([_raised(TARGET), behind, *fingers_up]), face=face).sunk_pixels == 0
    # A low thing that vanishes (the table comes into view where it stood) sank to the table: not counted.
    low = (0.08, -0.50, 0.03, 0.03, 0.012)
    before = frame_with_boxes([TARGET, low])
    gripped = frame_with_boxes([TARGET, low, *FINGERS])
    gone = _check(before, gripped, frame_with_boxes([_raised(TARGET), *fingers_up]), face=face)
    assert gone.sunk_pixels == 0
