"""ComputeGraspPose's recentre: a rectangle that closes across a book's (or a bar's) top near one end is first
tried moved along the book to its middle; the rectangle as detected only where nothing fits there."""

from __future__ import annotations

import math

import pytest

from executive.grasp_geometry import grasp_pose_from_rect
from executive.nodes.select_grasp import ComputeGraspPose
from executive.top_face import top_face
from perception.types import GraspRect
from tests.executive.nodes.fake_world import CAMERA_HEIGHT, K, frame_with_boxes, pixel_box

BOOK = (0.0, -0.5, 0.075, 0.023, 0.028)  # 150 × 46 mm, 28 mm high, its length along base x


def _rect(x: float, y: float, h: float, axis_deg: float, opening: float) -> GraspRect:
    """A rectangle centred over (x, y) at height h whose closing axis is axis_deg from base x."""
    u, v, _, _ = pixel_box(x, y, 0.0, 0.0, h)
    return GraspRect(u, v, 20.0, opening / (CAMERA_HEIGHT - h) * K.fx, -axis_deg)


def test_the_face_knows_its_middle():
    face = top_face(frame_with_boxes([BOOK]), *pixel_box(0.05, -0.5, 0.0, 0.0, 0.028)[:2])
    assert face.centre == pytest.approx([0.0, -0.5], abs=0.003)


def test_a_grasp_near_a_book_s_end_is_moved_to_its_middle():
    frame = frame_with_boxes([BOOK])
    near_end = _rect(0.05, -0.5, 0.028, 90.0, 0.07)  # across the book, 50 mm from its middle
    as_detected = grasp_pose_from_rect(near_end, frame)
    assert as_detected.ok and as_detected.center[0] == pytest.approx(0.05, abs=0.003)
    moved = grasp_pose_from_rect(near_end, frame, recentre_m=0.015)
    assert moved.ok, moved.reason
    assert moved.center[0] == pytest.approx(0.0, abs=0.003) and moved.center[1] == pytest.approx(-0.5, abs=0.003)
    assert moved.recentred_m == pytest.approx(0.05, abs=0.003)
    assert moved.reason.startswith("centre moved 50 mm along the object to its middle")
    # The closing axis is kept: still across the book.
    assert abs(math.degrees(moved.yaw_rad)) % 180.0 == pytest.approx(90.0, abs=1.0)
    # Within the threshold it stays where it is.
    close = grasp_pose_from_rect(_rect(0.01, -0.5, 0.028, 90.0, 0.07), frame, recentre_m=0.015)
    assert close.ok and close.recentred_m == 0.0 and close.center[0] == pytest.approx(0.01, abs=0.003)


def test_no_move_along_the_length_on_a_square_box_or_onto_something_standing_on_the_middle():
    bar = frame_with_boxes([(0.0, -0.5, 0.03, 0.008, 0.03)])  # 60 × 16 mm, 30 mm high: it fits the hand lengthwise too
    along = grasp_pose_from_rect(_rect(0.004, -0.5, 0.03, 0.0, 0.08), bar, recentre_m=0.002)
    assert along.ok and along.recentred_m == 0.0
    across = grasp_pose_from_rect(_rect(0.004, -0.5, 0.03, 90.0, 0.05), bar, recentre_m=0.002)
    assert across.ok and across.recentred_m == pytest.approx(0.004, abs=0.002)
    cube = frame_with_boxes([(0.0, -0.5, 0.025, 0.025, 0.04)])
    on_cube = grasp_pose_from_rect(_rect(0.018, -0.5, 0.04, 90.0, 0.07), cube, recentre_m=0.005)
    assert on_cube.ok and on_cube.recentred_m == 0.0
    # A box standing on the book's middle: the middle is not on the face under the rectangle.
    loaded = frame_with_boxes([BOOK, (0.0, -0.5, 0.012, 0.012, 0.06)])
    beside_load = grasp_pose_from_rect(_rect(0.05, -0.5, 0.028, 90.0, 0.07), loaded, recentre_m=0.015)
    assert beside_load.ok and beside_load.recentred_m == 0.0


def test_where_the_middle_does_not_fit_the_rectangle_as_detected_is_taken():
    # A tall box beside the book's middle, where a pad would land: the middle fails, the end fits.
    frame = frame_with_boxes([BOOK, (0.0, -0.455, 0.012, 0.01, 0.08)])
    near_end = _rect(0.05, -0.5, 0.028, 90.0, 0.07)
    fit = grasp_pose_from_rect(near_end, frame, recentre_m=0.015)
    assert fit.ok and fit.recentred_m == 0.0 and fit.center[0] == pytest.approx(0.05, abs=0.003)


def test_the_port_takes_metres_up_to_five_centimetres():
    assert ComputeGraspPose.check_ports({"recentre": 0.015}, 0) == []
    assert ComputeGraspPose.check_ports({"recentre": 0.2}, 0) == [
        "port 'recentre': expected metres in [0, 0.05], got 0.2"
    ]
