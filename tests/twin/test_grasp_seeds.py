"""Seed rectangles for objects the label generator gives no grasp (the oracle's option)."""

import math

import numpy as np
import pybullet as pb
import pytest

from twin.episode import TwinEpisode
from twin.grasp_seeds import seed_rect
from twin.world import DROP_ZONE, PILE_CENTER


def _ellipse(h, w, cx, cy, a, b, angle_deg):
    v, u = np.mgrid[0:h, 0:w]
    t = math.radians(angle_deg)
    x, y = u - cx, v - cy
    along, across = x * math.cos(t) + y * math.sin(t), -x * math.sin(t) + y * math.cos(t)
    return (along / a) ** 2 + (across / b) ** 2 <= 1.0


@pytest.mark.parametrize("angle_deg", [0.0, 30.0, -70.0])
def test_a_seed_closes_across_the_mask_s_narrow_direction_as_wide_as_it_is(angle_deg):
    rect = seed_rect(_ellipse(240, 320, 160.0, 120.0, 60.0, 20.0, angle_deg))
    assert rect.score == 0.0
    assert abs(rect.cx - 160.0) <= 1.0 and abs(rect.cy - 120.0) <= 1.0
    off = (rect.theta_deg - (angle_deg + 90.0)) % 180.0
    assert min(off, 180.0 - off) < 1.0  # the closing axis runs across the long axis
    assert rect.w == pytest.approx(40.0, abs=2.0)


def test_a_seed_lies_on_the_object_even_when_its_centroid_does_not():
    ring = _ellipse(240, 320, 160.0, 120.0, 40.0, 40.0, 0.0) & ~_ellipse(240, 320, 160.0, 120.0, 30.0, 30.0, 0.0)
    rect = seed_rect(ring)
    assert ring[int(round(rect.cy)), int(round(rect.cx))]


def test_too_small_a_mask_gives_no_seed():
    mask = np.zeros((240, 320), bool)
    mask[100:105, 100:105] = True
    assert seed_rect(mask) is None


def test_a_lying_mug_without_grasp_labels_gets_a_seed_only_when_asked():
    episode = TwinEpisode(3_300_005, objects=(3, 6))
    try:
        world = episode.world
        mug = next(o for o in world.objects if o.spec.category == "mug")
        for k, o in enumerate(world.objects):  # everything else into the tray
            if o is not mug:
                position = [DROP_ZONE[0] + 0.05 * (k % 3 - 1), DROP_ZONE[1], 0.05 + 0.06 * k]
                pb.resetBasePositionAndOrientation(o.body, position, [0, 0, 0, 1], physicsClientId=world.client)
        lying = pb.getQuaternionFromEuler([math.pi / 2, 0.0, 0.4])
        pb.resetBasePositionAndOrientation(mug.body, [PILE_CENTER[0], PILE_CENTER[1], 0.06], lying,
                                           physicsClientId=world.client)
        world.settle(1.5)
        episode.backend.camera.capture()
        assert [o.index for o in episode.pile_objects()] == [mug.index]
        assert episode.ground_truth_grasps(uncovered_only=True) == []
        (seed,) = episode.ground_truth_grasps(uncovered_only=True, seeds=True)
        seg = episode.backend.camera.last_segmentation
        assert seg[int(round(seed.cy)), int(round(seed.cx))] == mug.body and seed.score == 0.0
    finally:
        episode.close()
