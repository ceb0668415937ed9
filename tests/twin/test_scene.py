"""The pile generator: determinism, bad input, and grasp rectangles that lie on their object and fit the hand."""

import numpy as np
import pytest

from perception.types import GraspRect
from robot.gripper_geometry import KG2
from twin.dataset import make_scene
from twin.objects import CATEGORIES, OW_TEST_INSTANCES, TRAIN_INSTANCES, instance_shape
from twin.scene import PileConfig


def _labels(seed, **kw):
    scene, world = make_scene(seed, PileConfig(**kw))
    try:
        return scene
    finally:
        world.close()


def test_same_seed_same_labels_and_pixels():
    a, b = _labels(11), _labels(11)
    assert a.label.to_json() == b.label.to_json()
    assert np.array_equal(a.render.color, b.render.color)
    c = _labels(12)
    assert c.label.to_json() != a.label.to_json()


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"objects": (0, 3)}, "at least 1"),
        ({"objects": (4, 2)}, "greater than MAX"),
        ({"split": "valid"}, "split"),
        ({"categories": ("box", "teapot")}, "unknown 'teapot'"),
    ],
)
def test_bad_config_is_rejected(kw, message):
    with pytest.raises(ValueError, match=message):
        PileConfig(**kw).validate()


def test_object_wise_split_uses_unseen_instances():
    scene = _labels(3, split="ow-test", objects=(4, 5))
    instances = {int(o.instance.split("-")[1]) for o in scene.label.objects}
    assert instances and instances <= set(OW_TEST_INSTANCES)
    assert not set(TRAIN_INSTANCES) & set(OW_TEST_INSTANCES)


def test_every_category_fits_the_hand():
    for c in CATEGORIES:
        for i in range(10):
            shape = instance_shape(c, i)
            half = shape.obb_half_extents()  # lying as built: body z up
            narrowest = 2 * shape.radius if shape.is_round else 2 * min(half[0], half[1])
            assert narrowest <= KG2.max_opening_m - 2 * KG2.clearance_m, (c, i)


def test_grasp_rectangles_lie_on_their_object_and_fit_the_gripper():
    checked = 0
    for seed in range(4):
        scene = _labels(seed)
        for obj in scene.label.objects:
            for g in obj.grasp_rects():
                assert isinstance(g, GraspRect) and -90 <= g.theta_deg < 90
                u, v = int(round(g.cx)), int(round(g.cy))
                assert scene.mask[v, u] == obj.index, "the rectangle's centre is on the object's mask"
                x1, y1, x2, y2 = obj.box_xyxy
                assert x1 - 2 <= g.cx <= x2 + 2 and y1 - 2 <= g.cy <= y2 + 2
            for c in scene.grasps[obj.index]:
                assert c.width_m + 2 * KG2.clearance_m <= KG2.max_opening_m
                checked += 1
    assert checked > 10
