"""Grasp-rectangle conversions: hand-made cases and round trips both ways."""

import math

import numpy as np
import pytest

from perception.grasp_convert import (
    angle_diff_deg,
    corners_to_rect,
    format_cornell_cpos,
    format_vmrd_grasp_line,
    parse_cornell_cpos,
    parse_vmrd_grasp_line,
    rect_from_list,
    rect_to_corners,
    rect_to_cv2,
    wrap_angle_deg,
)
from perception.types import GraspRect


def same_rect(a: GraspRect, b: GraspRect, tol: float = 1e-6) -> bool:
    return (
        abs(a.cx - b.cx) < tol
        and abs(a.cy - b.cy) < tol
        and abs(a.h - b.h) < tol
        and abs(a.w - b.w) < tol
        and angle_diff_deg(a.theta_deg, b.theta_deg) < tol
    )


def test_axis_aligned_corners_by_hand():
    # closing axis along +x: w = 20 spans x, h = 10 spans y
    c = rect_to_corners(GraspRect(100, 50, h=10, w=20, theta_deg=0))
    np.testing.assert_allclose(c, [[90, 45], [110, 45], [110, 55], [90, 55]])


def test_vertical_closing_axis_by_hand():
    # θ = 90° wraps to −90°: closing axis along −y, so p0→p1 points up on screen
    r = GraspRect(0, 0, h=4, w=10, theta_deg=-90)
    c = rect_to_corners(r)
    np.testing.assert_allclose(c[1] - c[0], [0, -10], atol=1e-12)
    np.testing.assert_allclose(c[2] - c[1], [4, 0], atol=1e-12)


def test_corners_to_rect_by_hand():
    # a 45° rectangle: closing edge (0,0)→(3,3) (w = 3√2), finger edge (3,3)→(2,4) (h = √2)
    r = corners_to_rect([[0, 0], [3, 3], [2, 4], [-1, 1]])
    assert r.theta_deg == pytest.approx(45.0)
    assert r.w == pytest.approx(3 * math.sqrt(2))
    assert r.h == pytest.approx(math.sqrt(2))
    assert (r.cx, r.cy) == pytest.approx((1.0, 2.0))


def test_corners_opposite_direction_wraps_into_range():
    # closing edge pointing −x (180°) is the same grasp as 0°, θ stays in [−90, 90)
    r = corners_to_rect([[10, 0], [0, 0], [0, 5], [10, 5]])
    assert r.theta_deg == pytest.approx(0.0)
    assert (r.w, r.h) == pytest.approx((10.0, 5.0))


@pytest.mark.parametrize("theta", [-90.0, -89.0, -45.5, -1.0, 0.0, 30.0, 89.0, 89.9])
def test_rect_corners_rect_round_trip(theta):
    r = GraspRect(123.4, 56.7, h=12.5, w=31.0, theta_deg=theta)
    back = corners_to_rect(rect_to_corners(r))
    assert same_rect(r, back)
    assert -90.0 <= back.theta_deg < 90.0


def test_corners_rect_corners_round_trip_up_to_relabelling():
    rng = np.random.default_rng(0)
    for _ in range(200):
        t = math.radians(rng.uniform(-180, 180))
        u, v = np.array([math.cos(t), math.sin(t)]), np.array([-math.sin(t), math.cos(t)])
        c, w, h = rng.uniform(0, 600, 2), rng.uniform(5, 80), rng.uniform(3, 40)
        a, b = u * w / 2, v * h / 2
        pts = np.stack([c - a - b, c + a - b, c + a + b, c - a + b])
        back = rect_to_corners(corners_to_rect(pts))
        ok = np.allclose(back, pts, atol=1e-6) or np.allclose(np.roll(back, 2, axis=0), pts, atol=1e-6)
        assert ok, (pts, back)


def test_wrap_and_angle_difference():
    assert wrap_angle_deg(90) == -90
    assert wrap_angle_deg(-91) == 89
    assert wrap_angle_deg(270) == -90
    assert angle_diff_deg(-90, 89) == pytest.approx(1)
    assert angle_diff_deg(-80, 80) == pytest.approx(20)
    assert angle_diff_deg(0, 90) == pytest.approx(90)
    assert angle_diff_deg(10, 190) == pytest.approx(0)


def test_rect_from_list_wraps_and_checks_length():
    assert rect_from_list([1, 2, 3, 4, 100]).theta_deg == pytest.approx(-80)
    with pytest.raises(ValueError, match="5 numbers"):
        rect_from_list([1, 2, 3])


def test_cv2_rotated_rect_has_the_same_corners():
    import cv2

    r = GraspRect(40, 30, h=8, w=24, theta_deg=33)
    pts = cv2.boxPoints(rect_to_cv2(r)).astype(np.float64)
    mine = rect_to_corners(r)
    for p in pts:  # same point set, whatever order OpenCV lists them in
        assert np.min(np.linalg.norm(mine - p, axis=1)) < 1e-3


def test_vmrd_line_round_trip_and_extra_tokens():
    r = GraspRect(200.5, 100.25, h=15, w=40, theta_deg=-37)
    line = format_vmrd_grasp_line(r, 3)
    assert len(line.split()) == 9 and line.split()[-1] == "3"
    back, idx = parse_vmrd_grasp_line(line)
    assert idx == 3 and same_rect(r, back, tol=2e-3)
    back2, idx2 = parse_vmrd_grasp_line(line + " e")  # VMRD-style trailing flag tolerated
    assert idx2 == 3 and same_rect(back, back2)


@pytest.mark.parametrize(
    "line, match",
    [
        ("1 2 3 4 5 6 7 8", "9 fields|got 8 fields"),
        ("1 2 3 4 5 6 7 x 1", "numbers"),
        ("0 0 10 0 10 5 0 5 one", "object index"),
        ("0 0 10 0 10 5 0 5 1.5", "object index"),
        ("0 0 0 0 0 0 0 0 1", "degenerate"),
    ],
)
def test_vmrd_line_errors_name_the_place(line, match):
    with pytest.raises(ValueError, match=match) as e:
        parse_vmrd_grasp_line(line, where="g.txt:7")
    assert "g.txt:7" in str(e.value)


def test_cornell_text_round_trip_and_nan_rows():
    rects = [GraspRect(10, 20, 5, 12, 0), GraspRect(50, 60, 7, 30, 60)]
    text = format_cornell_cpos(rects)
    assert len(text.splitlines()) == 8
    back = parse_cornell_cpos(text)
    assert len(back) == 2 and all(same_rect(a, b, 2e-3) for a, b in zip(rects, back, strict=True))
    lines = text.splitlines()
    lines[5] = "NaN NaN"  # spoil the second rectangle as Cornell does
    assert len(parse_cornell_cpos("\n".join(lines))) == 1


def test_cornell_text_errors():
    with pytest.raises(ValueError, match="multiple of 4"):
        parse_cornell_cpos("1 2\n3 4\n5 6\n", where="c.txt")
    with pytest.raises(ValueError, match=r"c.txt:2: expected 'x y'"):
        parse_cornell_cpos("1 2\n3\n", where="c.txt")
    with pytest.raises(ValueError, match=r"c.txt:1: coordinates"):
        parse_cornell_cpos("a b\n", where="c.txt")
