"""Adjacency from contacts on hand-built stacks, and masks/boxes from the renderer."""

import numpy as np
import pybullet as pb
import pytest

from twin.camera import CameraModel, Lighting, render
from twin.ground_truth import masks_and_boxes, support_adjacency
from twin.objects import ObjectSpec, Shape
from twin.world import PILE_CENTER, World


def _box(world: World, xy, z, half=(0.04, 0.04, 0.02)):
    spec = ObjectSpec("box", 0, Shape("box", half, mass=0.1))
    return world.add_object(spec, np.array([xy[0], xy[1], z]), np.array([0, 0, 0, 1.0]))


@pytest.fixture
def world():
    w = World(with_arm=False)
    yield w
    w.close()


def test_three_high_stack_gives_exactly_a_on_b_on_c(world):
    c = _box(world, PILE_CENTER[:2], 0.02)
    b = _box(world, PILE_CENTER[:2], 0.06, half=(0.035, 0.035, 0.02))
    a = _box(world, PILE_CENTER[:2], 0.10, half=(0.03, 0.03, 0.02))
    world.settle(2.0)
    world.step(1)
    adj = support_adjacency(world.client, [a.body, b.body, c.body])
    expected = np.array([[0, 1, 0], [0, 0, 1], [0, 0, 0]])
    np.testing.assert_array_equal(adj, expected)


def test_side_by_side_objects_have_no_relation(world):
    left = _box(world, PILE_CENTER[:2] + [-0.06, 0], 0.02)
    right = _box(world, PILE_CENTER[:2] + [0.06, 0], 0.02)
    world.settle(1.0)
    world.step(1)
    assert not support_adjacency(world.client, [left.body, right.body]).any()


def test_touching_side_by_side_boxes_have_no_relation(world):
    left = _box(world, PILE_CENTER[:2] + [-0.0401, 0], 0.02)
    right = _box(world, PILE_CENTER[:2] + [0.0401, 0], 0.02)
    world.settle(1.0)
    world.step(1)
    assert not support_adjacency(world.client, [left.body, right.body]).any()


def test_masks_and_boxes_follow_the_segmentation(world):
    box = _box(world, PILE_CENTER[:2], 0.02)
    world.settle(0.5)
    r = render(world.client, CameraModel(), Lighting())
    mask, boxes, counts = masks_and_boxes(r.segmentation, [box.body, 12345])
    assert counts[0] > 500 and counts[1] == 0 and boxes[1] is None
    x1, y1, x2, y2 = boxes[0]
    ys, xs = np.nonzero(mask == 1)
    assert (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1) == (x1, y1, x2, y2)
    # The box's centre projects inside its 2-D box.
    cam = CameraModel()
    p, _ = pb.getBasePositionAndOrientation(box.body, physicsClientId=world.client)
    t = np.linalg.inv(cam.T_base_camera())
    u, v = cam.intrinsics.project(t[:3, :3] @ np.asarray(p) + t[:3, 3])
    assert x1 <= u <= x2 and y1 <= v <= y2
