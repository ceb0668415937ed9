"""Angles and positions move correctly with flips, quarter turns, small rotations and the letterbox."""

import cv2
import numpy as np
import pytest

from perception.csl_yolo.data import (
    Augment,
    GraspDataset,
    flip_matrix,
    random_matrix,
    rotation_matrix,
    transform_rects,
    warp_image,
)
from perception.csl_yolo.letterbox import Letterbox, letterbox
from perception.grasp_convert import angle_diff_deg
from perception.types import GraspRect
from tests.perception.synth_piles import make_dataset

S = 100
R = GraspRect(30, 20, h=6, w=24, theta_deg=30)


def one(m):
    return transform_rects([R], m)[0]


def test_horizontal_flip_negates_the_angle():
    r = one(flip_matrix(S, horizontal=True))
    assert (r.cx, r.cy, r.h, r.w) == pytest.approx((70, 20, 6, 24))
    assert r.theta_deg == pytest.approx(-30)


def test_vertical_flip_negates_the_angle():
    r = one(flip_matrix(S, horizontal=False))
    assert (r.cx, r.cy) == pytest.approx((30, 80))
    assert r.theta_deg == pytest.approx(-30)


def test_quarter_turn_adds_90_degrees_and_wraps():
    r = one(rotation_matrix(S, 90))
    # clockwise on screen about the centre (50, 50): (x, y) → (100 − y, x)
    assert (r.cx, r.cy, r.h, r.w) == pytest.approx((80, 30, 6, 24))
    assert r.theta_deg == pytest.approx(-60)  # 30 + 90 = 120 ≡ −60
    r2 = one(rotation_matrix(S, 180))
    assert (r2.cx, r2.cy) == pytest.approx((70, 80)) and r2.theta_deg == pytest.approx(30)


def test_small_rotation_and_scale():
    r = one(rotation_matrix(S, 10, scale=1.5, shift=(3, -2)))
    assert r.theta_deg == pytest.approx(40)
    assert (r.h, r.w) == pytest.approx((9, 36))
    r = one(rotation_matrix(S, 65))
    assert r.theta_deg == pytest.approx(-85)  # 95 wraps


def _mask(rect, size):
    m = np.zeros((size, size), np.uint8)
    # OpenCV draws with pixel centres at integers; labels use continuous pixels (pixel i covers [i, i + 1))
    cv2.fillPoly(m, [np.round((rect.corners() - 0.5) * 16).astype(np.int32)], 255, lineType=cv2.LINE_8, shift=4)
    return m > 0


@pytest.mark.parametrize("seed", range(6))
def test_image_and_labels_move_together(seed):
    # draw a rectangle, warp the image with a random augmentation, and compare with the warped label
    rect = GraspRect(48, 52, h=14, w=40, theta_deg=-25)
    img = np.zeros((S, S, 3), np.uint8)
    img[_mask(rect, S)] = 255
    m = random_matrix(np.random.default_rng(seed), S, Augment(degrees=20, translate=0.0))
    warped = warp_image(img, m, S)[..., 0] > 127
    moved = transform_rects([rect], m)[0]
    expect = _mask(moved, S)
    iou = (warped & expect).sum() / (warped | expect).sum()
    assert iou > 0.9, (seed, moved)


def test_letterbox_geometry_and_round_trip():
    img = np.full((480, 640, 3), 200, np.uint8)
    out, lb = letterbox(img, 320)
    assert out.shape == (320, 320, 3)
    assert (lb.scale, lb.pad_x, lb.pad_y) == (0.5, 0, 80)
    assert out[:39].max() == 0 and out[281:].max() == 0 and out[41:279].min() == 200  # zero bands top/bottom
    r = GraspRect(100, 50, 10, 40, -70, score=0.3)
    m = lb.to_model(r)
    assert (m.cx, m.cy, m.h, m.w, m.theta_deg) == pytest.approx((50, 65, 5, 20, -70))
    back = lb.to_image(m)
    assert (back.cx, back.cy, back.h, back.w, back.score) == pytest.approx((100, 50, 10, 40, 0.3))
    tall = Letterbox.fit(100, 300, 96)
    assert tall.pad_x == 100 and tall.pad_y == 0 and tall.scale == pytest.approx(0.32)


def test_dataset_items_deterministic_and_angles_in_range(tmp_path):
    root = make_dataset(tmp_path / "d", n_scenes=2, seed=3)
    ds = GraspDataset(root, 96, Augment(), seed=5)
    a_img, a_t = ds[0]
    b_img, b_t = ds[0]
    assert a_img.shape == (3, 96, 96) and a_t.shape[1] == 5
    assert np.array_equal(a_img.numpy(), b_img.numpy()) and np.array_equal(a_t.numpy(), b_t.numpy())
    ds.set_epoch(1)
    c_img, _ = ds[0]
    assert not np.array_equal(a_img.numpy(), c_img.numpy())  # a new epoch draws new augmentation
    assert ((a_t[:, 4] >= -90) & (a_t[:, 4] < 90)).all()
    plain = GraspDataset(root, 96)
    _, t = plain[0]
    # un-augmented: label angles are the files' angles, sizes scaled by 96/160
    from perception.dataset.labels import SceneLabel

    label = SceneLabel.load(root / "Labels" / "000000.json")
    want = [g for o in label.objects for g in o.grasps]
    assert len(t) == len(want)
    for row, g in zip(t.tolist(), want, strict=True):
        assert angle_diff_deg(row[4], g[4]) < 1e-3
        assert row[2] == pytest.approx(g[3] * 0.6, rel=1e-4) and row[3] == pytest.approx(g[2] * 0.6, rel=1e-4)
