"""executive.on_face and ComputeGraspPose clear_face: what stands on the top face the pads would close under."""

import numpy as np
import pytest
from py_trees.common import Status

from executive.bt.blackboard import Blackboard
from executive.bt.loader import instantiate_node
from executive.nodes.select_grasp import ComputeGraspPose
from executive.on_face import standing_on_face
from perception.types import Detection, GraspRect, StackGraph
from tests.executive.nodes.fake_world import CAMERA_HEIGHT, context, frame_with_boxes, pixel_box

BOOK = (0.0, -0.5, 0.08, 0.025, 0.03)  # x, y, half_x, half_y, height (m)
BLOCK_ON_BOOK = (0.045, -0.5, 0.015, 0.015, 0.05)  # 2 cm above the book's top, off its middle
TALL_NEIGHBOUR = (0.125, -0.5, 0.02, 0.02, 0.07)  # beyond the book's end, higher than it, resting on the table


def _centre(box) -> tuple[float, float]:
    x1, y1, x2, y2 = pixel_box(*box)
    return (x1 + x2) / 2, (y1 + y2) / 2


def _across(box, width_m=0.07) -> GraspRect:
    u, v = _centre(box)
    return GraspRect(u, v, 12, width_m * 600.0 / (CAMERA_HEIGHT - box[4]), 90.0)  # closing across the book


def test_an_object_lying_on_the_face_is_found_and_a_neighbour_beside_it_is_not():
    u, v = _centre(BOOK)
    on = standing_on_face(frame_with_boxes([BOOK, BLOCK_ON_BOOK]), u, v)
    assert on is not None and on.patch_pixels > 300, on  # the block's 3 x 3 cm top: ~480 px at 0.75 m
    assert on.height_m == pytest.approx(0.02, abs=0.003)
    bu, bv = _centre(BLOCK_ON_BOOK)
    assert abs(on.patch_center_uv[0] - bu) < 3 and abs(on.patch_center_uv[1] - bv) < 3
    alone = standing_on_face(frame_with_boxes([BOOK]), u, v)
    assert alone is not None and alone.patch_pixels == 0
    beside = standing_on_face(frame_with_boxes([BOOK, TALL_NEIGHBOUR]), u, v)
    assert beside is not None and beside.patch_pixels == 0


def test_from_the_upper_object_s_own_face_nothing_stands_on_it():
    u, v = _centre(BLOCK_ON_BOOK)
    on = standing_on_face(frame_with_boxes([BOOK, BLOCK_ON_BOOK]), u, v)
    assert on is not None and on.patch_pixels == 0


def _tick(rect, frame, graph=None, **ports):
    ctx, bb = context(), Blackboard()
    bb.root.set("grasp", rect)
    bb.root.set("frame", frame)
    if graph is not None:
        bb.root.set("graph", graph)
        bb.root.set("target", 0)
    attrs = {"grasp": "{grasp}", "frame": "{frame}", "grasp_pose": "{pose}", "widen": "0.025", **ports}
    node = instantiate_node(ComputeGraspPose, attrs, context=ctx, clock=ctx.backend.clock, blackboard=bb)
    node.tick_once()
    return node


def test_clear_face_refuses_a_grasp_under_an_object_and_only_then():
    covered = frame_with_boxes([BOOK, BLOCK_ON_BOOK])
    assert _tick(_across(BOOK), covered).status == Status.SUCCESS  # off by default
    refused = _tick(_across(BOOK), covered, clear_face="60")
    assert refused.status == Status.FAILURE
    assert "where nothing else was detected: something lies on it (clear_face)" in refused.feedback_message
    assert _tick(_across(BOOK), frame_with_boxes([BOOK, TALL_NEIGHBOUR]), clear_face="60").status == Status.SUCCESS
    # a grasp of the block itself, the object on top, is not refused
    assert _tick(_across(BLOCK_ON_BOOK, 0.05), covered, clear_face="60").status == Status.SUCCESS


def _graph(*labelled_boxes) -> StackGraph:
    detections = [Detection(pixel_box(*box), label) for label, box in labelled_boxes]
    return StackGraph(detections, np.zeros((len(detections), len(detections))))


def test_clear_face_leaves_what_another_detection_covers_to_the_relations_and_skips_excepted_labels():
    covered = frame_with_boxes([BOOK, BLOCK_ON_BOOK])
    missed = _graph(("book", BOOK))
    assert _tick(_across(BOOK), covered, missed, clear_face="60").status == Status.FAILURE
    seen = _graph(("book", BOOK), ("box", BLOCK_ON_BOOK))
    assert _tick(_across(BOOK), covered, seen, clear_face="60").status == Status.SUCCESS
    duck = _graph(("duck", BOOK))  # a duck's head stands over its back: its own top is not a face
    assert _tick(_across(BOOK), covered, duck, clear_face="60").status == Status.SUCCESS
    assert _tick(_across(BOOK), covered, duck, clear_face="60", clear_face_except="").status == Status.FAILURE


def test_clear_face_must_be_a_pixel_count():
    assert ComputeGraspPose.check_ports({"clear_face": 60}, 0) == []
    assert ComputeGraspPose.check_ports({"clear_face": -1}, 0) == [
        "port 'clear_face': expected a pixel count ≥ 0 (0: not checked), got -1"
    ]
