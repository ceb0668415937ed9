"""The top face under a pixel: its axes and elongation from the depth image, and which closing axes meet
its sides askew; ComputeGraspPose's turned axes keep square to an elongated face."""

from __future__ import annotations

import math

import numpy as np
import pytest

from executive.grasp_geometry import grasp_pose_from_rect
from executive.top_face import top_face, top_face_mask
from perception.types import GraspRect
from tests.executive.nodes.fake_world import CAMERA_HEIGHT, K, frame_with_boxes, pixel_box


def _pixel(x: float, y: float, h: float) -> tuple[float, float]:
    u, v, _, _ = pixel_box(x, y, 0.0, 0.0, h)  # a box of no size: its corner is the point's pixel
    return u, v


def _axis(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg)), 0.0])


@pytest.mark.parametrize("yaw_deg", [0.0, 30.0, -65.0])
def test_a_bar_s_face_has_its_long_axis_and_length(yaw_deg):
    frame = frame_with_boxes([(0.02, -0.48, 0.08, 0.015, 0.03, math.radians(yaw_deg))])
    face = top_face(frame, *_pixel(0.02, -0.48, 0.03))
    assert face is not None and face.elongated
    assert face.long_m == pytest.approx(0.16, abs=0.004) and face.short_m == pytest.approx(0.03, abs=0.004)
    assert face.off_square_deg(_axis(yaw_deg)) < 1.0
    # Square to its sides (along or across) closes flat on them; 30° or 45° off meets two corners.
    for turn, askew in ((0.0, False), (90.0, False), (10.0, False), (30.0, True), (45.0, True), (-60.0, True)):
        assert face.closes_askew(_axis(yaw_deg + turn)) == askew, turn


def test_a_square_face_has_no_direction_and_a_neighbour_of_another_height_is_not_part_of_it():
    frame = frame_with_boxes([(0.0, -0.5, 0.025, 0.025, 0.05), (0.05, -0.5, 0.025, 0.08, 0.03)])
    face = top_face(frame, *_pixel(0.0, -0.5, 0.05))
    assert face.long_m == pytest.approx(0.05, abs=0.004) and not face.elongated
    assert not face.closes_askew(_axis(45.0))
    assert top_face(frame, *_pixel(0.05, -0.5, 0.03)).long_m == pytest.approx(0.16, abs=0.004)


def test_a_face_followed_down_its_slope_still_stops_at_a_neighbour_of_another_height():
    # Level faces: the sloped search fits a level plane and finds the same face, not the lower neighbour's.
    frame = frame_with_boxes([(0.0, -0.5, 0.025, 0.025, 0.05), (0.05, -0.5, 0.025, 0.08, 0.03)])
    level = top_face_mask(frame, *_pixel(0.0, -0.5, 0.05))
    sloped = top_face_mask(frame, *_pixel(0.0, -0.5, 0.05), sloped=True)
    assert level is not None and sloped is not None
    assert sloped.sum() == pytest.approx(level.sum(), rel=0.02)
    assert not (sloped & ~level).any()


def test_no_face_without_depth_or_outside_the_image():
    frame = frame_with_boxes([(0.0, -0.5, 0.08, 0.015, 0.03)])
    frame.depth_m[:] = 0.0
    assert top_face(frame, 320, 240) is None
    assert top_face(frame_with_boxes([]), -5, 240) is None


def _oblique_rect(x, y, h, axis_deg, opening):
    """A rectangle whose closing axis is axis_deg from base x (the image's y runs against base y)."""
    u, v = _pixel(x, y, h)
    w_px = opening / (CAMERA_HEIGHT - h) * K.fx
    return GraspRect(u, v, 20.0, w_px, -axis_deg)


def test_turned_axes_askew_to_a_bar_are_not_tried_and_square_ones_are():
    # A bar along base x; the detector's axis 30° off it and too narrow to close around it.
    frame = frame_with_boxes([(0.0, -0.5, 0.08, 0.015, 0.03)])
    rect = _oblique_rect(0.0, -0.5, 0.03, 120.0, 0.02)  # 30° off the bar's short axis (90°)
    square = grasp_pose_from_rect(rect, frame, turns_deg=(0.0, -30.0))
    assert square.ok and square.turned_deg == -30.0  # 0° is askew and skipped; -30° is square across it
    assert abs(square.yaw_rad) % math.pi == pytest.approx(math.pi / 2, abs=0.02)
    refused = grasp_pose_from_rect(rect, frame, turns_deg=(0.0, 30.0))  # 30° and 60° off the bar's axes
    assert not refused.ok and "turns 0°, 30° not tried: askew to the" in refused.reason
    # A square box has no direction: the same oblique turn closes on it.
    cube = frame_with_boxes([(0.0, -0.5, 0.02, 0.02, 0.03)])
    oblique = grasp_pose_from_rect(rect, cube, turns_deg=(0.0,))
    assert oblique.ok and oblique.turned_deg == 0.0


def _with_disc(frame, x, y, radius, h):
    """The frame with a can's flat top (a disc of `radius`, `h` high) drawn in, as frame_with_boxes draws a box."""
    t = frame.T_base_camera
    v, u = np.mgrid[0 : K.height, 0 : K.width]
    d = CAMERA_HEIGHT - h
    inside = np.hypot(t[0, 3] + (u - K.cx) / K.fx * d - x, t[1, 3] - (v - K.cy) / K.fy * d - y) <= radius
    frame.depth_m[inside] = d
    return frame


def test_a_box_s_face_is_rectangular_and_a_can_s_is_not():
    frame = _with_disc(frame_with_boxes([(0.0, -0.5, 0.023, 0.016, 0.06, math.radians(20.0))]), 0.1, -0.5, 0.033, 0.06)
    box = top_face(frame, *_pixel(0.0, -0.5, 0.06))
    can = top_face(frame, *_pixel(0.1, -0.5, 0.06))
    assert box.rectangular and box.fill > 0.95
    assert not can.rectangular and can.fill == pytest.approx(math.pi / 4, abs=0.04)
    # The turn onto the nearer of the box's axes, signed counter-clockwise.
    assert box.turn_to_square(_axis(8.0)) == pytest.approx(12.0, abs=1.0)
    assert box.turn_to_square(_axis(100.0)) == pytest.approx(10.0, abs=1.0)
    assert box.turn_to_square(_axis(-50.0)) == pytest.approx(-20.0, abs=1.0)


def test_square_turns_a_rectangle_s_axis_onto_the_sides_of_a_box_and_leaves_a_can_alone():
    # A book standing on end, 46 × 32 mm, its sides 20° from base x; the detector's axis 8° from base x.
    frame = _with_disc(frame_with_boxes([(0.0, -0.5, 0.023, 0.016, 0.06, math.radians(20.0))]), 0.1, -0.5, 0.033, 0.06)
    rect = _oblique_rect(0.0, -0.5, 0.06, 8.0, 0.07)
    as_detected = grasp_pose_from_rect(rect, frame)
    assert as_detected.ok and as_detected.squared_deg == 0.0
    assert math.degrees(as_detected.yaw_rad) % 180.0 == pytest.approx(8.0, abs=1.0)
    squared = grasp_pose_from_rect(rect, frame, square_deg=20.0)
    assert squared.ok and squared.squared_deg == pytest.approx(12.0, abs=1.0), squared.reason
    assert math.degrees(squared.yaw_rad) % 180.0 == pytest.approx(20.0, abs=1.0)
    assert squared.reason.startswith("closing axis squared to the box's side by +12°")
    # Not past the limit: 12° off is more than 10°.
    assert grasp_pose_from_rect(rect, frame, square_deg=10.0).squared_deg == 0.0
    # A can's top has no sides: the axis stays the detector's.
    on_can = grasp_pose_from_rect(_oblique_rect(0.1, -0.5, 0.06, 8.0, 0.085), frame, square_deg=20.0)
    assert on_can.ok and on_can.squared_deg == 0.0, on_can.reason
    assert math.degrees(on_can.yaw_rad) % 180.0 == pytest.approx(8.0, abs=1.0)
