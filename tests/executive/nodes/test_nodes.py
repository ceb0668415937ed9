"""Node unit tests against a small fake world (no simulator)."""

import re

import numpy as np
import pytest
from py_trees.common import Status

from executive.bt.blackboard import Blackboard
from executive.bt.loader import instantiate_node
from executive.depth_points import points_in_base
from executive.nodes import (
    AnyDetected,
    ComputeGraspPose,
    ExecuteTrajectory,
    IsPileCleared,
    PlanPick,
    PlanToObserve,
    Release,
    SelectGrasp,
    SelectRandom,
    SelectTarget,
    SelectTopmost,
    VerifyHeld,
    VerifyLiftedAlone,
    VerifyRemoved,
)
from executive.nodes.attempts import remember
from executive.nodes.plan import TRANSIT_RADIUS_M, above_highest_point
from executive.nodes.select_target import risers, set_back_detections
from executive.nodes.verify import box_iou, riser_outside_box, set_back_entry
from perception.types import Detection, GraspRect, StackGraph
from tests.executive.nodes.fake_world import context, frame_with_boxes, pixel_box

BOXES = [(0.0, -0.50, 0.03, 0.02, 0.04), (0.0, -0.50, 0.015, 0.015, 0.07), (0.10, -0.45, 0.02, 0.02, 0.03)]


def _graph(adjacency) -> StackGraph:
    dets = [Detection(pixel_box(*b), "box", 0.9, k) for k, b in enumerate(BOXES)]
    return StackGraph(dets, np.asarray(adjacency, float))


def _node(cls, attrs, ctx, **entries):
    bb = Blackboard()
    for k, v in entries.items():
        bb.root.set(k, v)
    return instantiate_node(cls, attrs, context=ctx, clock=ctx.backend.clock, blackboard=bb), bb


def test_select_target_takes_an_uncovered_object_and_records_its_reasons():
    ctx = context()
    decisions = []
    ctx.events.subscribe(lambda e, d: decisions.append(d) if e == "decision" else None)
    # object 1 rests on object 0; object 2 stands alone
    graph = _graph([[0, 0, 0], [0.9, 0, 0], [0, 0, 0]])
    frame = frame_with_boxes(BOXES)
    node, bb = _node(
        SelectTarget, {"graph": "{graph}", "frame": "{frame}", "target": "{target}"}, ctx, graph=graph, frame=frame
    )
    assert _tick(node) == Status.SUCCESS
    assert bb.root.get("target") == 1  # top of the longest chain first (paper's power rule)
    assert "covered by [1]" in decisions[0]["reasons"]["0"]
    # The next attempt on the same frame skips what was tried.
    assert _tick(node) == Status.SUCCESS and bb.root.get("target") == 2
    assert _tick(node) == Status.FAILURE  # only covered objects remain


def test_select_target_cover_threshold_is_a_port():
    ctx = context()
    graph = _graph([[0, 0, 0], [0.4, 0, 0], [0, 0, 0]])
    frame = frame_with_boxes(BOXES)
    strict, bb = _node(
        SelectTarget,
        {"graph": "{graph}", "frame": "{frame}", "target": "{target}", "cover_threshold": "0.3", "rule": "uncovered"},
        ctx,
        graph=graph,
        frame=frame,
    )
    _tick(strict)
    tried = bb.root.get("tried_targets")["items"]
    assert tried == [1]  # object 0 counts as covered at P = 0.4 > 0.3


def test_select_target_prefer_height_takes_the_highest_uncovered_object():
    # Three separate boxes: tops at 4, 9 and 3 cm; object 2 "rests on" object 1, so 1 is covered.
    boxes = [(0.0, -0.50, 0.02, 0.02, 0.04), (-0.10, -0.45, 0.02, 0.02, 0.09), (0.10, -0.45, 0.02, 0.02, 0.03)]
    dets = [Detection(pixel_box(*b), "box", s, k) for k, (b, s) in enumerate(zip(boxes, (0.8, 0.7, 0.95), strict=True))]
    graph = StackGraph(dets, np.array([[0, 0, 0], [0, 0, 0], [0, 0.9, 0]]))
    picks = {}
    for prefer in ("score", "height"):
        ctx = context()
        decisions: list[dict] = []
        ctx.events.subscribe(lambda e, d, seen=decisions: seen.append(d) if e == "decision" else None)
        attrs = {"graph": "{graph}", "frame": "{frame}", "target": "{target}", "rule": "uncovered", "prefer": prefer}
        node, bb = _node(SelectTarget, attrs, ctx, graph=graph, frame=frame_with_boxes(boxes))
        assert _tick(node) == Status.SUCCESS
        picks[prefer] = bb.root.get("target")
        assert decisions[0]["candidates"] == ([2, 0] if prefer == "score" else [0, 2])  # 1 is never a candidate
    assert picks == {"score": 2, "height": 0}
    assert "top at z=0.040 m" in decisions[0]["reasons"]["0"]


def test_select_target_deadlock_highest_breaks_only_a_contradiction():
    # Three separate boxes (tops 4, 9, 3 cm), each "covered" by the next: no real pile is like that.
    boxes = [(0.0, -0.50, 0.02, 0.02, 0.04), (-0.10, -0.45, 0.02, 0.02, 0.09), (0.10, -0.45, 0.02, 0.02, 0.03)]
    dets = [Detection(pixel_box(*b), "box", 0.9, k) for k, b in enumerate(boxes)]
    cycle = StackGraph(dets, np.array([[0, 0.9, 0], [0, 0, 0.9], [0.9, 0, 0]]))
    attrs = {"graph": "{graph}", "frame": "{frame}", "target": "{target}", "rule": "uncovered", "prefer": "height"}
    frame = frame_with_boxes(boxes)
    decisions: list[dict] = []

    def select(graph, deadlock, **entries):
        ctx = context()
        ctx.events.subscribe(lambda e, d: decisions.append(d) if e == "decision" else None)
        node, bb = _node(SelectTarget, {**attrs, "deadlock": deadlock}, ctx, graph=graph, frame=frame, **entries)
        return _tick(node), bb.root.get("target", None)

    assert select(cycle, "fail")[0] == Status.FAILURE
    assert select(cycle, "highest") == (Status.SUCCESS, 1)  # the highest top, 9 cm
    assert "every object counts as covered" in decisions[-1]["reasons"]["1"]
    tried = remember(None, frame.stamp, 1)
    assert select(cycle, "highest", tried_targets=tried) == (Status.SUCCESS, 0)  # then the next highest
    # Object 2 is uncovered but already tried: that is no contradiction, so nothing else is taken.
    chain = StackGraph(dets, np.array([[0, 0.9, 0], [0, 0, 0], [0.9, 0, 0]]))
    assert select(chain, "highest", tried_targets=remember(None, frame.stamp, 2))[0] == Status.FAILURE
    assert SelectTarget.check_ports({"prefer": "height", "deadlock": "highest"}, 0) == []
    assert SelectTarget.check_ports({"prefer": "score", "deadlock": "highest"}, 0) == [
        "port 'deadlock': highest needs prefer=\"height\" (the tops come from the depth image)"
    ]
    assert SelectTarget.check_ports({"prefer": "height", "deadlock": "any"}, 0) == [
        "port 'deadlock': expected fail or highest, got 'any'"
    ]


STALL_ATTRS = {"graph": "{graph}", "frame": "{frame}", "target": "{target}", "rule": "uncovered", "prefer": "height",
               "deadlock": "highest"}


def _three_boxes_one_free():
    """Three separate boxes (tops 4, 9, 3 cm): 0 "rests on" 1 and 2 "rests on" 0, so only 2 is free. Returns the
    detections, that graph and the frame."""
    boxes = [(0.0, -0.50, 0.02, 0.02, 0.04), (-0.10, -0.45, 0.02, 0.02, 0.09), (0.10, -0.45, 0.02, 0.02, 0.03)]
    dets = [Detection(pixel_box(*b), "box", 0.9, k) for k, b in enumerate(boxes)]
    return dets, StackGraph(dets, np.array([[0, 0.9, 0], [0, 0, 0], [0.9, 0, 0]])), frame_with_boxes(boxes)


def test_select_target_after_set_back_highest_breaks_a_stall_on_set_back_objects():
    # Only 2 is free, and a test lift has set it back. Nothing else may go, and waiting changes nothing.
    dets, chain, frame = _three_boxes_one_free()
    attrs = STALL_ATTRS
    decisions: list[dict] = []

    def select(graph, after_set_back, set_back, **entries):
        ctx = context()
        ctx.events.subscribe(lambda e, d: decisions.append(d) if e == "decision" else None)
        node, bb = _node(SelectTarget, {**attrs, "after_set_back": after_set_back}, ctx, graph=graph, frame=frame,
                         set_back=[set_back_entry(dets[k].box_xyxy, None) for k in set_back], **entries)
        return _tick(node), bb.root.get("target", None)

    assert select(chain, "wait", [2])[0] == Status.FAILURE  # the shipped trees' rule: 2 waits, the round fails
    assert select(chain, "highest", [2]) == (Status.SUCCESS, 1)  # the highest of the others, 9 cm
    assert "every object nothing rests on was set back ([2])" in decisions[-1]["reasons"]["1"]
    # Then the next highest, never the set-back object itself.
    assert select(chain, "highest", [2], tried_targets=remember(None, frame.stamp, 1)) == (Status.SUCCESS, 0)
    assert select(chain, "highest", [2], tried_targets=remember(remember(None, frame.stamp, 1), frame.stamp, 0))[
        0] == Status.FAILURE
    # A free object that is not set back (here 1, nothing on it) goes as usual: that is no stall.
    free_one = StackGraph(dets, np.array([[0, 0, 0], [0, 0, 0], [0.9, 0, 0]]))
    assert select(free_one, "highest", [2]) == (Status.SUCCESS, 1)
    assert "set back" not in decisions[-1]["reasons"]["1"]
    # A free object tried on this frame but not set back waits for the tree's next pass: no stall either.
    assert select(free_one, "highest", [2], tried_targets=remember(None, frame.stamp, 1))[0] == Status.FAILURE
    assert SelectTarget.check_ports({"prefer": "height", "deadlock": "highest", "after_set_back": "highest"}, 0) == []
    assert SelectTarget.check_ports({"prefer": "height", "after_set_back": "highest"}, 0) == [
        "port 'after_set_back': highest needs deadlock=\"highest\""
    ]
    assert SelectTarget.check_ports({"prefer": "height", "deadlock": "highest", "after_set_back": "soon"}, 0) == [
        "port 'after_set_back': expected wait or highest, got 'soon'"
    ]


def test_select_target_after_no_plan_highest_takes_another_when_no_free_object_planned():
    # Only 2 is free, and the tree's passes have tried it on this frame without a grasp that planned (pile
    # 3,300,922's stall).
    dets, chain, frame = _three_boxes_one_free()
    attrs = STALL_ATTRS
    decisions: list[dict] = []

    def select(after_no_plan, tried, set_back=()):
        ctx = context()
        ctx.events.subscribe(lambda e, d: decisions.append(d) if e == "decision" else None)
        entries = {"tried_targets": None}
        for k in tried:
            entries["tried_targets"] = remember(entries["tried_targets"], frame.stamp, k)
        node, bb = _node(SelectTarget, {**attrs, "after_no_plan": after_no_plan}, ctx, graph=chain, frame=frame,
                         set_back=[set_back_entry(dets[k].box_xyxy, None) for k in set_back], **entries)
        return _tick(node), bb.root.get("target", None)

    assert select("wait", [2])[0] == Status.FAILURE  # the earlier passes' rule: the round fails, the next looks again
    assert select("highest", [2]) == (Status.SUCCESS, 1)  # the highest of the others, 9 cm
    assert "no grasp planned on any object nothing rests on ([2])" in decisions[-1]["reasons"]["1"]
    assert select("highest", [2, 1]) == (Status.SUCCESS, 0)  # then the next highest
    assert select("highest", [2, 1, 0])[0] == Status.FAILURE
    # Nothing tried yet: the free object goes first, as usual.
    assert select("highest", []) == (Status.SUCCESS, 2)
    # Only set back, never tried: that is after_set_back's stall, not this one.
    assert select("highest", [], set_back=[2])[0] == Status.FAILURE
    assert SelectTarget.check_ports({"prefer": "height", "deadlock": "highest", "after_no_plan": "highest"}, 0) == []
    assert SelectTarget.check_ports({"prefer": "height", "after_no_plan": "highest"}, 0) == [
        "port 'after_no_plan': highest needs deadlock=\"highest\""
    ]
    assert SelectTarget.check_ports({"prefer": "height", "deadlock": "highest", "after_no_plan": "later"}, 0) == [
        "port 'after_no_plan': expected wait or highest, got 'later'"
    ]


def test_own_top_measures_an_object_without_what_stands_on_its_middle():
    from executive.nodes.select_target import object_heights

    # BOXES[1] (top 7 cm) stands on the middle of BOXES[0] (top 4 cm) and fills its central half.
    dets = [Detection(pixel_box(*b), "box", 0.9, k) for k, b in enumerate(BOXES[:2])]
    graph, frame = StackGraph(dets, np.zeros((2, 2))), frame_with_boxes(BOXES[:2])
    assert object_heights(frame, graph) == pytest.approx([0.07, 0.07], abs=2e-3)
    assert object_heights(frame, graph, own_top=True) == pytest.approx([0.04, 0.07], abs=2e-3)
    # So only with own_top does the rise rule see the small box standing over the large one.
    attrs = {"graph": "{graph}", "frame": "{frame}", "target": "{target}", "rule": "uncovered", "prefer": "height",
             "rise": "0.02"}
    reasons = {}
    for own in ("false", "true"):
        ctx = context()
        decisions: list[dict] = []
        ctx.events.subscribe(lambda e, d, seen=decisions: seen.append(d) if e == "decision" else None)
        node, _ = _node(SelectTarget, {**attrs, "own_top": own}, ctx, graph=graph, frame=frame)
        assert _tick(node) == Status.SUCCESS
        reasons[own] = decisions[-1]["reasons"]["0"]
    assert reasons["false"].startswith("top of a chain")
    assert reasons["true"].startswith("under [1]")


def test_select_target_rise_needs_the_depth_heights_and_metres():
    assert SelectTarget.check_ports({"prefer": "height", "rise": 0.01}, 0) == []
    assert SelectTarget.check_ports({"prefer": "score", "rise": 0.01}, 0) == [
        "port 'rise': needs prefer=\"height\" (the tops come from the depth image)"
    ]
    assert SelectTarget.check_ports({"prefer": "height", "rise": -0.01}, 0) == [
        "port 'rise': expected metres in [0, 0.5], got -0.01"
    ]


def test_select_target_rejects_an_unknown_preference():
    assert SelectTarget.check_ports({"rule": "power", "prefer": "tallest"}, 0) == [
        "port 'prefer': expected score or height, got 'tallest'"
    ]
    assert SelectTarget.check_ports({"rule": "uncovered", "prefer": "height"}, 0) == []


def test_select_topmost_picks_the_highest_top():
    ctx = context()
    boxes = [BOXES[0], (-0.10, -0.45, 0.02, 0.02, 0.09), BOXES[2]]
    dets = [Detection(pixel_box(*b), "box", 0.9, k) for k, b in enumerate(boxes)]
    node, bb = _node(
        SelectTopmost,
        {"graph": "{graph}", "frame": "{frame}", "target": "{target}"},
        ctx,
        graph=StackGraph(dets, np.zeros((3, 3))),
        frame=frame_with_boxes(boxes),
    )
    assert _tick(node) == Status.SUCCESS and bb.root.get("target") == 1
    # Set back after a test lift: the next highest goes first.
    set_back, bb = _node(
        SelectTopmost,
        {"graph": "{graph}", "frame": "{frame}", "target": "{target}"},
        ctx,
        graph=StackGraph(dets, np.zeros((3, 3))),
        frame=frame_with_boxes(boxes),
        set_back=[dets[1].box_xyxy],
    )
    assert _tick(set_back) == Status.SUCCESS and bb.root.get("target") == 0


def test_select_random_is_seeded():
    ctx = context()
    picks = []
    for _ in range(2):
        node, bb = _node(
            SelectRandom,
            {"graph": "{graph}", "frame": "{frame}", "target": "{target}", "seed": "3"},
            ctx,
            graph=_graph(np.zeros((3, 3))),
            frame=frame_with_boxes(BOXES),
        )
        _tick(node)
        picks.append(bb.root.get("target"))
    assert picks[0] == picks[1]


def _select_grasp_on_object_2(make_grasps, **ports):
    """A SelectGrasp node on object 2 of _graph, its rectangles made from the box centre: (node, bb, grasps)."""
    graph = _graph(np.zeros((3, 3)))
    x1, y1, x2, y2 = graph.detections[2].box_xyxy
    grasps = make_grasps((x1 + x2) / 2, (y1 + y2) / 2)
    node, bb = _node(
        SelectGrasp,
        {"graph": "{graph}", "target": "{t}", "grasps": "{g}", "frame": "{frame}", "grasp": "{grasp}", **ports},
        context(),
        graph=graph,
        t=2,
        g=grasps,
        frame=frame_with_boxes(BOXES),
    )
    return node, bb, grasps


def test_select_grasp_takes_the_associated_rectangle_nearest_the_box_centre():
    node, bb, grasps = _select_grasp_on_object_2(lambda cx, cy: [
        GraspRect(cx + 8, cy, 10, 30, 0),
        GraspRect(cx + 1, cy, 10, 30, 90 - 1e-9 - 90),
        GraspRect(10, 10, 10, 30, 0),
    ])
    assert _tick(node) == Status.SUCCESS and bb.root.get("grasp") == grasps[1]
    assert _tick(node) == Status.SUCCESS and bb.root.get("grasp") == grasps[0]
    assert _tick(node) == Status.FAILURE  # the third lies outside the box


def test_select_grasp_by_score_takes_the_best_scoring_associated_rectangle_first():
    node, bb, grasps = _select_grasp_on_object_2(lambda cx, cy: [
        GraspRect(cx + 1, cy, 10, 30, 0, score=0.3),
        GraspRect(cx + 8, cy, 10, 30, 0, score=0.8),
        GraspRect(10, 10, 10, 30, 0, score=0.99),  # the best score lies outside the box
    ], rank="score")
    assert _tick(node) == Status.SUCCESS and bb.root.get("grasp") == grasps[1]
    assert _tick(node) == Status.SUCCESS and bb.root.get("grasp") == grasps[0]
    assert _tick(node) == Status.FAILURE
    problems = SelectGrasp.check_ports({"rank": "nearest"}, 0)
    assert problems == ["port 'rank': expected one of centre, score, got 'nearest'"]


def test_select_grasp_exclusive_leaves_a_rectangle_to_the_smaller_box_it_lies_in():
    ctx = context()
    decisions = []
    ctx.events.subscribe(lambda e, d: decisions.append(d) if e == "decision" else None)
    graph = _graph(np.zeros((3, 3)))
    # objects 0 and 1 stand at the same spot; 1's box is the smaller, inside 0's
    x1, y1, x2, y2 = graph.detections[1].box_xyxy
    on_1 = GraspRect((x1 + x2) / 2, (y1 + y2) / 2, 4, (x2 - x1) / 2, 0)

    def pick(**ports):
        node, bb = _node(
            SelectGrasp,
            {"graph": "{graph}", "target": "0", "grasps": "{g}", "frame": "{frame}", "grasp": "{grasp}", **ports},
            ctx,
            graph=graph,
            g=[on_1],
            frame=frame_with_boxes(BOXES),
        )
        return _tick(node), node

    assert pick()[0] == Status.SUCCESS  # by default any rectangle inside the box is the target's
    status, node = pick(exclusive="true")
    assert status == Status.FAILURE and "1 belong to other objects" in node.feedback_message
    assert decisions[-1]["reasons"]["0"].startswith("belongs to object 1")
    # a box overlapping the target's this much counts as the same object reported twice: it claims nothing
    iou = box_iou(graph.detections[0].box_xyxy, graph.detections[1].box_xyxy)
    assert pick(exclusive="true", duplicate_iou=str(round(iou - 0.01, 3)))[0] == Status.SUCCESS
    problems = SelectGrasp.check_ports({"duplicate_iou": 0.0}, 0)
    assert problems == ["port 'duplicate_iou': expected a value in (0, 1], got 0.0"]
    assert SelectGrasp.check_ports({"duplicate_iou": 0.7}, 0) == []


def test_compute_grasp_pose_from_rectangle_and_depth():
    ctx = context()
    frame = frame_with_boxes([BOXES[2]])
    x1, y1, x2, y2 = pixel_box(*BOXES[2])
    px_per_m = 600.0 / (0.8 - 0.03)
    rect = GraspRect((x1 + x2) / 2, (y1 + y2) / 2, 12, (0.04 + 0.02) * px_per_m, 0.0)
    node, bb = _node(
        ComputeGraspPose, {"grasp": "{grasp}", "frame": "{frame}", "grasp_pose": "{pose}"}, ctx, grasp=rect, frame=frame
    )
    assert _tick(node) == Status.SUCCESS
    pose = bb.root.get("pose")
    np.testing.assert_allclose(pose.position[:2], [0.10, -0.45], atol=0.003)
    assert 0.016 - 1e-3 <= pose.position[2] <= 0.03 - 0.006  # below the top, fingertips above the table
    assert abs(bb.root.get("opening") - 0.06) < 0.003
    # a rectangle too narrow for the object: the fingers would land on it
    rect_narrow = GraspRect(rect.cx, rect.cy, 12, 0.03 * px_per_m, 0.0)
    node2, _ = _node(
        ComputeGraspPose,
        {"grasp": "{grasp}", "frame": "{frame}", "grasp_pose": "{pose}"},
        ctx,
        grasp=rect_narrow,
        frame=frame,
    )
    assert _tick(node2) == Status.FAILURE and "fingers would land" in node2.feedback_message


def _planned(ctx, grasp, frame, **ports):
    """PlanPick's plan for the grasp pose, planned on `frame` with the given ports (as tree attributes)."""
    node, bb = _node(PlanPick, {"grasp_pose": "{pose}", "plan": "{plan}", **ports}, ctx, pose=grasp, frame=frame)
    assert _tick(node) == Status.SUCCESS, node.feedback_message
    return bb.root.get("plan")


def test_plan_pick_brings_the_hand_to_the_pregrasp_above_a_tall_neighbour():
    from robot.grasp_pose import top_down_grasp
    from robot.validation import pad_tip_heights

    # A can (top 5 cm) and, 10 cm beside it, a book standing 12 cm tall: the pre-grasp's pads would be at 11.8 cm.
    frame = frame_with_boxes([(0.05, -0.5, 0.033, 0.033, 0.05), (0.15, -0.5, 0.015, 0.05, 0.12)])
    grasp = top_down_grasp((0.05, -0.5, 0.03), 0.0)
    assert above_highest_point(points_in_base(frame), grasp.position, 0.03, TRANSIT_RADIUS_M) == pytest.approx(
        0.15, abs=0.003)
    ctx = context(frame)
    lowest = {}
    for clearance in ("0.03", "0"):
        positions = _planned(ctx, grasp, frame, transit_clearance=clearance)["to_pregrasp"].trajectory.positions
        frames = np.array([ctx.kinematics.fk(q) for q in positions])
        # the pads' lowest corner while the hand is more than 1 cm off the vertical through the grasp
        away = np.hypot(frames[:, 0, 3] - 0.05, frames[:, 1, 3] + 0.5) > 0.01
        lowest[clearance] = pad_tip_heights(frames[away]).min()
    assert lowest["0.03"] >= 0.15 - 0.004 and lowest["0"] < 0.13
    # Without a frame on the blackboard the plan is the plain joint move.
    node, bb = _node(PlanPick, {"grasp_pose": "{pose}", "plan": "{plan}"}, ctx, pose=grasp)
    assert _tick(node) == Status.SUCCESS


def test_plan_pick_lifts_clear_of_the_tallest_thing_near_the_grasp_before_the_transfer():
    from robot.grasp_pose import top_down_grasp

    # A can (top 5 cm) and, 25 cm from it, a book standing 20 cm tall: the plain 15 cm lift leaves the can's
    # bottom below the book's top; carry_clearance lifts it 3 cm over it (the can stood on the table).
    frame = frame_with_boxes([(0.05, -0.5, 0.033, 0.033, 0.05), (-0.20, -0.5, 0.015, 0.05, 0.20)])
    grasp = top_down_grasp((0.05, -0.5, 0.03), 0.0)
    ctx = context(frame)
    lift_end = {}
    for clearance in ("0.03", "0"):
        lift = _planned(ctx, grasp, frame, carry_clearance=clearance)["lift"]
        lift_end[clearance] = ctx.kinematics.fk(lift.trajectory.positions[-1])[2, 3]
    assert lift_end["0"] == pytest.approx(0.03 + 0.15, abs=2e-3)
    assert lift_end["0.03"] == pytest.approx(0.03 + 0.20 + 0.03, abs=5e-3)
    assert PlanPick.check_ports({"carry_clearance": 0.5}, 0)


def test_plan_then_execute_runs_until_the_arm_arrives_and_rejects_a_stale_plan():
    from robot.grasp_pose import top_down_grasp

    ctx = context()
    plan_node, bb = _node(
        PlanPick, {"grasp_pose": "{pose}", "plan": "{plan}"}, ctx, pose=top_down_grasp((0.05, -0.5, 0.03), 0.3)
    )
    assert _tick(plan_node) == Status.SUCCESS, plan_node.feedback_message
    plan = bb.root.get("plan")
    assert plan.names == ["to_pregrasp", "approach", "lift", "transfer", "retreat", "to_observe"]
    ex = instantiate_node(
        ExecuteTrajectory,
        {"plan": "{plan}", "segment": "to_pregrasp"},
        context=ctx,
        clock=ctx.backend.clock,
        blackboard=bb,
    )
    assert _tick(ex) == Status.RUNNING
    ticks = 0
    while ex.status == Status.RUNNING and ticks < 2000:
        ctx.backend.clock.advance(0.05)
        _tick(ex)
        ticks += 1
    assert ex.status == Status.SUCCESS and ticks > 10
    # "lift" starts where "approach" ends, not here: validation rejects it and nothing moves.
    executed = len(ctx.backend.arm.executed)
    lift = instantiate_node(
        ExecuteTrajectory, {"plan": "{plan}", "segment": "lift"}, context=ctx, clock=ctx.backend.clock, blackboard=bb
    )
    assert _tick(lift) == Status.FAILURE and "start_continuity" in lift.feedback_message
    assert len(ctx.backend.arm.executed) == executed


def _run_segment(ctx, bb, segment: str) -> ExecuteTrajectory:
    ex = instantiate_node(ExecuteTrajectory, {"plan": "{plan}", "segment": segment}, context=ctx,
                          clock=ctx.backend.clock, blackboard=bb)
    ticks = 0
    while _tick(ex) == Status.RUNNING and ticks < 4000:
        ctx.backend.clock.advance(0.05)
        ticks += 1
    return ex


def test_a_low_leaning_approach_runs_only_with_the_hand_pre_shaped_to_the_planned_opening():
    from robot.grasp_pose import leaning_grasp

    # Fully open, the downhill pad of this grasp would reach into the table; at 60 mm it clears it.
    ctx = context()
    pose = leaning_grasp((0.0, -0.45, 0.040), -np.pi / 2, np.radians(37.0))
    plan_node, bb = _node(PlanPick, {"grasp_pose": "{pose}", "opening": "0.06", "plan": "{plan}"}, ctx, pose=pose)
    assert _tick(plan_node) == Status.SUCCESS, plan_node.feedback_message
    assert _run_segment(ctx, bb, "to_pregrasp").status == Status.SUCCESS
    executed = len(ctx.backend.arm.executed)
    refused = _run_segment(ctx, bb, "approach")  # the hand was never pre-shaped: taken as fully open
    assert refused.status == Status.FAILURE and "fingertip_height" in refused.feedback_message
    assert len(ctx.backend.arm.executed) == executed  # nothing moved
    pre_shape, _ = _node(Release, {"opening": "0.06"}, ctx)
    _tick(pre_shape)
    assert ctx.hand_gap_m == pytest.approx(0.06)
    assert _run_segment(ctx, bb, "approach").status == Status.SUCCESS
    # A hand whose gap is not exactly what open() was given (the KG-2's uncalibrated finger map) is taken
    # as fully open whatever the pre-shape.
    ctx.backend.gripper.pre_shape_exact = False
    _tick(_node(Release, {"opening": "0.06"}, ctx)[0])
    assert ctx.hand_gap_m == pytest.approx(0.085)
    assert PlanPick.check_ports({"opening": 0.0}, 0) == ["port 'opening': expected metres in (0, 0.085], got 0.0"]


def test_release_no_wider_lets_go_at_the_pre_shape_and_opens_fully_only_after_a_full_opening():
    ctx = context()
    gripper = ctx.backend.gripper
    _tick(_node(Release, {"opening": "0.06"}, ctx)[0])  # the approach's pre-shape
    gripper.close(20.0)
    _tick(_node(Release, {"no_wider": "true"}, ctx)[0])  # letting go down in the pile
    assert gripper.opened_to == pytest.approx(0.06) and ctx.hand_gap_m == pytest.approx(0.06)
    _tick(_node(Release, {"opening": "0.04", "no_wider": "true"}, ctx)[0])  # narrower than that: as asked
    assert gripper.opened_to == pytest.approx(0.04)
    _tick(_node(Release, {}, ctx)[0])  # over the tray: fully open
    _tick(_node(Release, {"no_wider": "true"}, ctx)[0])
    assert gripper.opened_to is None and ctx.hand_gap_m == pytest.approx(0.085)
    # On a hand whose pre-shape is only roughly the gap asked for, it still lets go at the pre-shape asked for.
    gripper.pre_shape_exact = False
    _tick(_node(Release, {"opening": "0.05"}, ctx)[0])
    _tick(_node(Release, {"no_wider": "true"}, ctx)[0])
    assert gripper.opened_to == pytest.approx(0.05) and ctx.hand_gap_m == pytest.approx(0.085)


def test_plan_pick_shake_off_turns_the_wrist_in_the_retreat_and_checks_its_range():
    from robot.grasp_pose import top_down_grasp

    pose = top_down_grasp((0.05, -0.5, 0.03), 0.3)
    rolls = {}
    for shake in (0.0, 180.0):
        ctx = context()
        ports = {"grasp_pose": "{pose}", "plan": "{plan}", "shake_off": f"{shake:g}"}
        node, bb = _node(PlanPick, ports, ctx, pose=pose)
        assert _tick(node) == Status.SUCCESS, node.feedback_message
        retreat = bb.root.get("plan")["retreat"].trajectory.positions
        rolls[shake] = float(np.max(np.abs(retreat[:, 5] - retreat[0, 5])))
    assert rolls[0.0] < 0.2 and abs(rolls[180.0] - np.pi) < 0.2  # the straight line up turns the wrist a little
    assert PlanPick.check_ports({"shake_off": 180.0}, 0) == []
    assert PlanPick.check_ports({"shake_off": -90.0}, 0) == [
        "port 'shake_off': expected degrees in [0, 360], got -90.0"
    ]


def test_halting_a_running_execution_stops_the_arm():
    from robot.grasp_pose import top_down_grasp

    ctx = context()
    plan_node, bb = _node(
        PlanPick, {"grasp_pose": "{pose}", "plan": "{plan}"}, ctx, pose=top_down_grasp((0.05, -0.5, 0.03), 0.3)
    )
    _tick(plan_node)
    ex = instantiate_node(
        ExecuteTrajectory,
        {"plan": "{plan}", "segment": "to_pregrasp"},
        context=ctx,
        clock=ctx.backend.clock,
        blackboard=bb,
    )
    assert _tick(ex) == Status.RUNNING
    ex.stop(Status.INVALID)
    assert ctx.backend.arm.stopped == 1


def _hand_path(ctx, plan):
    return ctx.kinematics.frames_batch(plan["to_observe"].trajectory.positions)[:, -1, :3, 3]


def test_plan_to_observe_backs_the_hand_out_of_the_pile_before_swinging_back():
    from robot.grasp_pose import top_down_grasp

    ctx = context()
    grasp = top_down_grasp((0.05, -0.5, 0.03), 0.3)
    ctx.backend.arm.q = ctx.kinematics.ik(grasp.matrix(), ctx.backend.arm.q).q  # a failed grip left it down there
    node, bb = _node(PlanToObserve, {"plan": "{recovery}"}, ctx)
    assert _tick(node) == Status.SUCCESS and "backs out" in node.feedback_message
    plan = bb.root.get("recovery")
    assert plan.names == ["to_observe"]
    np.testing.assert_allclose(plan["to_observe"].trajectory.positions[-1], ctx.settings.observe_q, atol=1e-9)
    pts = _hand_path(ctx, plan)
    low = pts[:, 2] < 0.20 - 1e-3
    # Below the clear height the hand only rises, straight above the grasp: nothing sideways in the pile.
    assert low[0] and not low[-1]
    last_low = int(np.nonzero(low)[0][-1])
    assert np.all(low[: last_low + 1])
    assert np.linalg.norm(pts[: last_low + 1, :2] - grasp.position[:2], axis=1).max() < 0.002
    # Without the back-out (clear_height 0) the joint move sweeps the hand sideways while it is still low.
    node, bb = _node(PlanToObserve, {"plan": "{recovery}", "clear_height": "0"}, ctx)
    assert _tick(node) == Status.SUCCESS and "clear of the pile" in node.feedback_message
    pts = _hand_path(ctx, bb.root.get("recovery"))
    low = pts[:, 2] < 0.20
    assert np.linalg.norm(pts[low, :2] - grasp.position[:2], axis=1).max() > 0.02


def test_plan_to_observe_falls_back_to_the_joint_move_and_says_why_when_the_back_out_has_no_plan(monkeypatch):
    import executive.nodes.plan as plan_module
    from robot.grasp_pose import top_down_grasp
    from robot.planning import PlanError

    def no_line(*args, **kwargs):
        raise PlanError("back_out: waypoint 1/1 has no IK", segment="back_out")

    monkeypatch.setattr(plan_module, "plan_back_out", no_line)
    ctx = context()
    ctx.backend.arm.q = ctx.kinematics.ik(top_down_grasp((0.05, -0.5, 0.03), 0.3).matrix(), ctx.backend.arm.q).q
    node, bb = _node(PlanToObserve, {"plan": "{recovery}"}, ctx)
    assert _tick(node) == Status.SUCCESS
    assert "could not back out (back_out: waypoint 1/1 has no IK); straight back" in node.feedback_message
    np.testing.assert_allclose(bb.root.get("recovery")["to_observe"].trajectory.positions[-1], ctx.settings.observe_q)


def test_plan_to_observe_from_the_observe_pose_does_not_back_out():
    ctx = context()
    node, bb = _node(PlanToObserve, {"plan": "{recovery}"}, ctx)
    assert _tick(node) == Status.SUCCESS and "clear of the pile" in node.feedback_message
    assert PlanToObserve.check_ports({"clear_height": 0.2}, 0) == []
    assert PlanToObserve.check_ports({"clear_height": -0.1}, 0) == [
        "port 'clear_height': expected metres in [0, 0.6], got -0.1"
    ]


@pytest.mark.parametrize("width, expected", [(0.04, Status.SUCCESS), (0.0, Status.FAILURE)])
def test_verify_held(width, expected):
    ctx = context(width_held=width)
    ctx.backend.gripper.close(20.0)
    node, _ = _node(VerifyHeld, {}, ctx)
    assert _tick(node) == expected


def test_verify_removed_and_pile_cleared():
    ctx = context()
    before = _graph(np.zeros((3, 3)))
    gone = StackGraph([before.detections[0], before.detections[1]], np.zeros((2, 2)))
    moved = StackGraph([before.detections[0], Detection((0, 0, 5, 5), "box")], np.zeros((2, 2)))
    attrs = {"before": "{b}", "target": "{t}", "after": "{a}"}
    ok, _ = _node(VerifyRemoved, attrs, ctx, b=before, t=2, a=gone)
    assert _tick(ok) == Status.SUCCESS
    still, _ = _node(VerifyRemoved, attrs, ctx, b=before, t=2, a=before)
    assert _tick(still) == Status.FAILURE and "target still there" in still.feedback_message
    shifted, _ = _node(VerifyRemoved, attrs, ctx, b=before, t=2, a=moved)
    assert _tick(shifted) == Status.FAILURE and "moved" in shifted.feedback_message
    empty, _ = _node(IsPileCleared, {"graph": "{g}"}, ctx, g=StackGraph([], np.zeros((0, 0))))
    assert _tick(empty) == Status.SUCCESS
    full, _ = _node(IsPileCleared, {"graph": "{g}"}, ctx, g=before)
    assert _tick(full) == Status.FAILURE


def test_pile_cleared_ignores_detections_on_the_bare_table_only_when_asked():
    # Pile 3,300,961 (forty-fifth session): the table bare, GrRN still scored a patch of it 0.31 as a box, and the
    # tree tried it for 24 rounds, then reported FAILURE on a cleared pile.
    ctx = context()
    real = (0.0, -0.50, 0.03, 0.02, 0.04)
    on_real = Detection(pixel_box(*real), "box", 0.8, 0)
    phantom = Detection(pixel_box(0.15, -0.35, 0.03, 0.02, 0.0), "box", 0.31, 1)
    attrs = {"graph": "{g}", "frame": "{f}"}

    def cleared(detections, boxes, **ports):
        graph = StackGraph(detections, np.zeros((len(detections), len(detections))))
        node, _ = _node(IsPileCleared, {**attrs, **ports}, ctx, g=graph, f=frame_with_boxes(boxes))
        return _tick(node), node.feedback_message

    assert cleared([phantom], [])[0] == Status.FAILURE  # the default: every detection counts
    status, message = cleared([phantom], [], ignore_empty="true")
    assert status == Status.SUCCESS and "1 detections on the bare table ignored" in message
    assert cleared([on_real, phantom], [real], ignore_empty="true") == (Status.FAILURE, "1 objects left")
    # The phantom ignored, an object nobody detected still shows in the depth image: not cleared.
    status, message = cleared([phantom], [real], ignore_empty="true")
    assert status == Status.FAILURE and "depth points stand above the table" in message


LIFTED_ATTRS = {"before": "{b}", "gripped": "{g}", "lifted": "{l}", "graph": "{graph}", "target": "{t}",
                "grasp": "{grasp}"}


def _lift_frames(neighbour_rises: bool):
    """The round's frame, the one after the grip and the one at a 12 mm test lift of BOXES[2]; BOXES[0]
    (with BOXES[1] on it) rises too when neighbour_rises."""
    lower, upper, target = BOXES
    up = [(*b[:4], b[4] + 0.012) for b in BOXES]
    lifted = [up[0], up[1], up[2]] if neighbour_rises else [lower, upper, up[2]]
    return frame_with_boxes(BOXES), frame_with_boxes(BOXES, stamp=2.0), frame_with_boxes(lifted, stamp=3.0)


def test_verify_lifted_alone_sets_the_target_back_when_a_neighbour_rose_with_it():
    ctx = context()
    graph = _graph(np.zeros((3, 3)))
    x1, y1, x2, y2 = graph.detections[2].box_xyxy
    grasp = GraspRect((x1 + x2) / 2, (y1 + y2) / 2, 20, 40, 0.0)
    before, gripped, lifted = _lift_frames(neighbour_rises=False)
    alone, bb = _node(VerifyLiftedAlone, LIFTED_ATTRS, ctx, b=before, g=gripped, l=lifted, graph=graph, t=2,
                      grasp=grasp)
    assert _tick(alone) == Status.SUCCESS and "nothing rose" in alone.feedback_message
    assert not bb.root.contains("set_back")
    before, gripped, lifted = _lift_frames(neighbour_rises=True)
    carried, bb = _node(VerifyLiftedAlone, LIFTED_ATTRS, ctx, b=before, g=gripped, l=lifted, graph=graph, t=2,
                        grasp=grasp)
    assert _tick(carried) == Status.FAILURE and "set it back" in carried.feedback_message
    (entry,) = bb.root.get("set_back")
    assert entry["box"] == tuple(graph.detections[2].box_xyxy)
    u, v = entry["riser_uv"]  # the centre of what rose: on the neighbours, outside the target's box
    x1, y1, x2, y2 = graph.detections[0].box_xyxy
    assert x1 <= u <= x2 and y1 <= v <= y2

    # SelectTarget leaves the set-back object, with the reason, until VerifyRemoved sees a pick succeed.
    decisions = []
    ctx.events.subscribe(lambda e, d: decisions.append(d) if e == "decision" else None)
    select = instantiate_node(SelectTarget, {"graph": "{graph}", "frame": "{b}", "target": "{target}",
                                             "rule": "uncovered"}, context=ctx, clock=ctx.backend.clock, blackboard=bb)
    assert _tick(select) == Status.SUCCESS and bb.root.get("target") == 0
    assert decisions[-1]["reasons"]["2"].startswith("set back")
    gone = StackGraph(graph.detections[1:], np.zeros((2, 2)))
    removed = instantiate_node(VerifyRemoved, {"before": "{graph}", "target": "0", "after": "{gone}"}, context=ctx,
                               clock=ctx.backend.clock, blackboard=bb)
    bb.root.set("gone", gone)
    assert _tick(removed) == Status.SUCCESS and bb.root.get("set_back") == []


def test_verify_lifted_alone_sets_the_target_back_when_a_neighbour_sank_as_it_rose():
    # BOXES[0] (with BOXES[1] on it) leans on the target and sinks 8 mm as the target rises 12 mm.
    ctx = context()
    graph = _graph(np.zeros((3, 3)))
    x1, y1, x2, y2 = graph.detections[2].box_xyxy
    grasp = GraspRect((x1 + x2) / 2, (y1 + y2) / 2, 20, 40, 0.0)
    lower, upper, target = BOXES
    sunk = [(*b[:4], b[4] - 0.008) for b in (lower, upper)] + [(*target[:4], target[4] + 0.012)]
    frames = dict(b=frame_with_boxes(BOXES), g=frame_with_boxes(BOXES, stamp=2.0), l=frame_with_boxes(sunk, stamp=3.0))
    leaner, bb = _node(VerifyLiftedAlone, LIFTED_ATTRS, ctx, **frames, graph=graph, t=2, grasp=grasp)
    assert _tick(leaner) == Status.FAILURE and "sank up to 8 mm" in leaner.feedback_message
    (entry,) = bb.root.get("set_back")
    u, v = entry["riser_uv"]  # the centre of what sank: on the neighbour, which goes first
    x1, y1, x2, y2 = graph.detections[0].box_xyxy
    assert x1 <= u <= x2 and y1 <= v <= y2
    unchecked, bb = _node(VerifyLiftedAlone, {**LIFTED_ATTRS, "min_sunk_pixels": "0"}, ctx, **frames, graph=graph,
                          t=2, grasp=grasp)
    assert _tick(unchecked) == Status.SUCCESS and not bb.root.contains("set_back")
    assert VerifyLiftedAlone.check_ports({"min_sunk_pixels": -1}, 0)


def test_select_target_takes_what_rose_at_a_test_lift_to_rest_on_the_set_back_object():
    ctx = context()
    # The network says 2 rests on 0 (0 covered); the test lift of 2 raised a patch inside 0's box.
    adjacency = np.zeros((3, 3))
    adjacency[2, 0] = 0.9
    graph = _graph(adjacency)
    x1, y1, x2, y2 = graph.detections[0].box_xyxy
    riser = (int(x1 + 2), int((y1 + y2) / 2))
    attrs = {"graph": "{graph}", "frame": "{frame}", "target": "{target}", "rule": "uncovered"}
    decisions = []
    ctx.events.subscribe(lambda e, d: decisions.append(d) if e == "decision" else None)
    plain, bb = _node(SelectTarget, attrs, ctx, graph=graph, frame=frame_with_boxes(BOXES),
                      set_back=[set_back_entry(graph.detections[2].box_xyxy, None)])
    assert _tick(plain) == Status.SUCCESS and bb.root.get("target") == 1
    assert decisions[-1]["reasons"]["0"].startswith("covered by [2]")
    known, bb = _node(SelectTarget, attrs, ctx, graph=graph, frame=frame_with_boxes(BOXES),
                      set_back=[set_back_entry(graph.detections[2].box_xyxy, riser)])
    assert risers(graph, bb.root.get("set_back")) == ((0, 2),)
    assert _tick(known) == Status.SUCCESS and bb.root.get("target") == 0
    reasons = decisions[-1]["reasons"]
    assert "rose with [2] at a test lift" in reasons["0"] and reasons["2"].startswith("set back")
    # A point inside two boxes (1 lies on 0, inside its outline) goes to the smaller one; none without a point.
    bx1, by1, bx2, by2 = graph.detections[1].box_xyxy
    u1, v1 = (bx1 + bx2) / 2, (by1 + by2) / 2
    assert risers(graph, [set_back_entry(graph.detections[2].box_xyxy, (u1, v1))]) == ((1, 2),)
    assert risers(graph, [set_back_entry(graph.detections[2].box_xyxy, None)]) == ()


def test_a_set_back_box_stands_for_one_object_and_its_copies():
    set_back_box = (100.0, 100.0, 200.0, 160.0)
    dets = [
        Detection((101.0, 101.0, 199.0, 161.0), "duck", 0.5, 0),  # the set-back object, seen again
        Detection((103.0, 99.0, 201.0, 158.0), "duck", 0.4, 1),  # a copy of it
        Detection((85.0, 92.0, 215.0, 168.0), "bar", 0.6, 2),  # a larger object holding most of it: IoU 0.6
        Detection((300.0, 100.0, 360.0, 160.0), "can", 0.9, 3),
    ]
    graph = StackGraph(dets, np.zeros((4, 4)))
    assert box_iou(dets[2].box_xyxy, set_back_box) > 0.5
    assert set_back_detections(graph, [set_back_entry(set_back_box, None)]) == [0, 1]
    loose = (80.0, 95.0, 215.0, 170.0)  # overlaps 2 best, 0 and 1 by less than 0.7 with 2
    assert set_back_detections(graph, [set_back_entry(loose, None)]) == [2]
    assert set_back_detections(graph, [set_back_entry((500.0, 400.0, 540.0, 440.0), None)]) == []


def test_what_rose_inside_the_targets_own_box_names_no_riser():
    # Outside the box (grown by the margin) what rose stuck out of an object on top; inside it, it may be an
    # object under the target that the pads lifted too, so no relation is taken from it.
    box = (100.0, 100.0, 200.0, 160.0)
    assert riser_outside_box((250, 130), box, margin_px=20) == (250, 130)
    assert riser_outside_box((215, 130), box, margin_px=20) is None
    assert riser_outside_box((150, 130), box, margin_px=20) is None
    assert riser_outside_box(None, box, margin_px=20) is None


def test_verify_removed_empties_set_back_once_the_target_is_gone_even_when_a_neighbour_moved():
    ctx = context()
    before = _graph(np.zeros((3, 3)))
    nudged = StackGraph(
        [Detection(tuple(c + 40 for c in before.detections[0].box_xyxy), "box", 0.9, 0), before.detections[1]],
        np.zeros((2, 2)),
    )
    attrs = {"before": "{b}", "target": "2", "after": "{a}"}
    entry = set_back_entry(before.detections[0].box_xyxy, None)
    moved, bb = _node(VerifyRemoved, attrs, ctx, b=before, a=nudged, set_back=[entry])
    assert _tick(moved) == Status.FAILURE and "moved" in moved.feedback_message
    assert bb.root.get("set_back") == []
    still, bb = _node(VerifyRemoved, attrs, ctx, b=before, a=before, set_back=[entry])
    assert _tick(still) == Status.FAILURE and bb.root.get("set_back") == [entry]


def test_verify_lifted_alone_checks_its_rise_ports():
    problems = VerifyLiftedAlone.check_ports({"min_rise": 0.05, "max_rise": 0.04}, 0)
    assert problems and "min_rise" in problems[0]
    assert VerifyLiftedAlone.check_ports({}, 0) == []


def test_any_detected_needs_min_objects_detections():
    ctx = context()
    graph = _graph(np.zeros((3, 3)))
    nothing = StackGraph([], np.zeros((0, 0)))
    assert _tick(_node(AnyDetected, {"graph": "{g}"}, ctx, g=graph)[0]) == Status.SUCCESS
    assert _tick(_node(AnyDetected, {"graph": "{g}"}, ctx, g=nothing)[0]) == Status.FAILURE
    assert _tick(_node(AnyDetected, {"graph": "{g}", "min_objects": "4"}, ctx, g=graph)[0]) == Status.FAILURE


def _tick(node) -> Status:
    node.tick_once()
    return node.status


def _pose_for(boxes, target_box, ctx, clearance_m=0.01, ports=None, **extra):
    """ComputeGraspPose on a rectangle across target_box, as wide as the box plus clearance_m per side."""
    frame = frame_with_boxes(boxes)
    x1, y1, x2, y2 = pixel_box(*target_box)
    px_per_m = 600.0 / (0.8 - target_box[4])
    rect = GraspRect((x1 + x2) / 2, (y1 + y2) / 2, 12, (2 * target_box[2] + 2 * clearance_m) * px_per_m, 0.0)
    attrs = {"grasp": "{grasp}", "frame": "{frame}", "grasp_pose": "{pose}", **(ports or {})}
    node, bb = _node(ComputeGraspPose, attrs, ctx, grasp=rect, frame=frame, **extra)
    return _tick(node), bb.root.get("pose", None), node


def test_compute_grasp_pose_widens_a_rectangle_that_is_too_narrow_only_when_asked():
    target = (0.10, -0.45, 0.02, 0.02, 0.06)  # 40 mm wide; the rectangle spans exactly that, no clearance
    status, _, node = _pose_for([target], target, context(), clearance_m=0.0)
    assert status == Status.FAILURE and "fingers would land on something" in node.feedback_message
    ctx = context()
    events = []
    ctx.events.subscribe(lambda event, data: events.append((event, data)))
    status, pose, node = _pose_for([target], target, ctx, clearance_m=0.0, ports={"widen": "0.025"})
    widened = re.search(r"widened from 40 to (\d+) mm", node.feedback_message)
    assert status == Status.SUCCESS and widened, node.feedback_message
    assert 50 <= int(widened.group(1)) <= 65  # just wide enough for the pads to clear the box's sides
    grasp_events = [data for event, data in events if event == "grasp_pose"]
    assert len(grasp_events) == 1 and grasp_events[0]["widened"] and not grasp_events[0]["shallow"]
    assert grasp_events[0]["opening_m"] == pytest.approx(int(widened.group(1)) / 1000, abs=0.001)
    assert pose.position[2] == pytest.approx(0.06 - 0.02, abs=0.002)  # the usual depth: pads beside the box


def test_compute_grasp_pose_checks_its_lean_port():
    from executive.nodes.select_grasp import ComputeGraspPose

    assert ComputeGraspPose.check_ports({"lean": 40.0}, 0) == []
    assert ComputeGraspPose.check_ports({"lean": 60.0}, 0) == ["port 'lean': expected degrees in [0, 45], got 60.0"]
    from executive.nodes.detect_grasps import DetectGrasps

    assert DetectGrasps.check_ports({"leaning": 40.0}, 0) == []
    assert DetectGrasps.check_ports({"leaning": 90.0}, 0) == ["port 'leaning': expected degrees in [0, 90), got 90.0"]


def test_compute_grasp_pose_does_not_widen_onto_a_neighbour():
    # A taller box 8 mm beside the target along the closing axis: no wider opening keeps a pad off it.
    target, neighbour = (0.10, -0.45, 0.02, 0.02, 0.06), (0.148, -0.45, 0.02, 0.02, 0.08)
    status, _, node = _pose_for([target, neighbour], target, context(), clearance_m=0.0, ports={"widen": "0.025"})
    assert status == Status.FAILURE and "fingers would land on something 0.0" in node.feedback_message


def test_compute_grasp_pose_turns_the_closing_axis_away_from_a_neighbour_only_when_asked():
    # The neighbour of the test above blocks the rectangle's axis (x) at every opening; closing along y
    # the pads land on the table beside the target.
    target, neighbour = (0.10, -0.45, 0.02, 0.02, 0.06), (0.148, -0.45, 0.02, 0.02, 0.08)
    ports = {"widen": "0.025", "turns": "0;90;45"}
    status, _, node = _pose_for([target, neighbour], target, context(), clearance_m=0.0, ports={"widen": "0.025"})
    assert status == Status.FAILURE
    ctx = context()
    events = []
    ctx.events.subscribe(lambda event, data: events.append((event, data)))
    status, pose, node = _pose_for([target, neighbour], target, ctx, clearance_m=0.0, ports=ports)
    turned = re.search(r"turned by (-?\d+)°, opening (\d+) mm", node.feedback_message)
    assert status == Status.SUCCESS and turned, node.feedback_message
    assert turned.group(1) == "90"  # in the order given: at 0° no opening clears the neighbour
    assert 45 <= int(turned.group(2)) <= 65  # the narrowest opening whose pads clear the 40 mm box
    (grasp,) = [data for event, data in events if event == "grasp_pose"]
    assert grasp["turned"] and not grasp["widened"]
    closing = pose.matrix()[:3, 0]  # the end effector's +x is the closing axis
    assert abs(closing[0]) < 0.05  # closing along y, not towards the neighbour on +x


def test_compute_grasp_pose_finds_no_turn_for_an_object_wider_than_the_hand_every_way():
    target = (0.10, -0.45, 0.05, 0.05, 0.06)  # 100 mm square: no axis fits the 85 mm hand
    status, _, node = _pose_for([target], target, context(), clearance_m=0.0, ports={"turns": "0;45;90"})
    assert status == Status.FAILURE


def test_compute_grasp_pose_keeps_the_pads_above_a_neighbour_in_their_closing_sweep():
    # A 60 mm box on a 30 mm box that sticks out 7 mm on each side across the closing axis: outside
    # the open fingers' footprints, but inside the space the pads sweep while closing.
    target, lower = (0.10, -0.45, 0.02, 0.02, 0.06), (0.10, -0.45, 0.027, 0.05, 0.03)
    status, pose, _ = _pose_for([lower, target], target, context())
    assert status == Status.SUCCESS
    pad_bottom = pose.position[2] - 0.012
    assert pad_bottom >= 0.03, f"the pads reach {pad_bottom:.3f} m, into the box under the target (top 0.03 m)"


def test_compute_grasp_pose_grasps_shallow_when_the_target_rests_on_something():
    target = (0.10, -0.45, 0.02, 0.02, 0.06)
    ctx = context()
    status, deep, _ = _pose_for([target], target, ctx)
    assert status == Status.SUCCESS and deep.position[2] == pytest.approx(0.06 - 0.02, abs=0.002)
    graph = StackGraph(
        [Detection(pixel_box(*target), "box", 1.0, 0), Detection((0, 0, 5, 5), "box", 1.0, 1)],
        np.array([[0.0, 0.9], [0.0, 0.0]]),
    )
    status, shallow, node = _pose_for([target], target, ctx, graph=graph, target=0)
    assert status == Status.SUCCESS and "shallow" in node.feedback_message
    # The pads overlap the object's side by the minimum only (15 mm), so they stay clear of its support.
    assert shallow.position[2] - 0.012 == pytest.approx(0.06 - 0.015, abs=0.002)


class _ScoredGrrn:
    """Stands in for GrRN: three detections scoring 0.9, 0.4 and 0.2; honours the threshold it is given."""

    def __init__(self) -> None:
        self.thresholds: list[float | None] = []

    def predict(self, rgb, score_threshold=None):
        self.thresholds.append(score_threshold)
        t = 0.5 if score_threshold is None else score_threshold
        scores = (0.9, 0.4, 0.2)
        dets = [Detection(pixel_box(*b), "box", s, k) for k, (b, s) in enumerate(zip(BOXES, scores, strict=True))]
        keep = [k for k, d in enumerate(dets) if d.score >= t]
        return StackGraph([dets[k] for k in keep], np.zeros((len(keep), len(keep))))


def test_detect_stack_passes_its_score_threshold_to_the_network():
    from executive.nodes.detect_stack import DetectStack, weights_path

    ctx = context()
    fake = _ScoredGrrn()
    ctx.models._models[("GrRN", str(weights_path("grrn-twin-small.safetensors")))] = fake
    node, bb = _node(
        DetectStack,
        {"frame": "{frame}", "graph": "{graph}", "score_threshold": "0.3"},
        ctx,
        frame=frame_with_boxes(BOXES),
    )
    assert _tick(node) == Status.SUCCESS
    assert fake.thresholds == [0.3]
    assert [d.score for d in bb.root.get("graph").detections] == [0.9, 0.4]  # 0.4 survives a 0.3 threshold


class _ScoredCslYolo:
    """Stands in for CSL-YOLO: three rectangles scoring 0.9, 0.2 and 0.05; records the thresholds asked for."""

    def __init__(self):
        self.thresholds = []
        self.flip_average = []

    def predict(self, rgb, conf_threshold=None, flip_average=False):
        self.thresholds.append(conf_threshold)
        self.flip_average.append(flip_average)
        t = 0.25 if conf_threshold is None else conf_threshold
        rects = [GraspRect(100.0 + 40 * k, 120.0, 20.0, 60.0, 0.0, s) for k, s in enumerate((0.9, 0.2, 0.05))]
        return [r for r in rects if r.score > t]


@pytest.mark.parametrize(("ports", "scores"), [({}, [0.9]), ({"conf_threshold": "0.1"}, [0.9, 0.2])])
def test_detect_grasps_passes_its_confidence_threshold_to_the_network(ports, scores):
    from executive.nodes.detect_grasps import DetectGrasps
    from executive.nodes.detect_stack import weights_path

    ctx = context()
    fake = _ScoredCslYolo()
    ctx.models._models[("CSL-YOLO", str(weights_path("csl-yolo-twin.safetensors")))] = fake
    ports = {"frame": "{frame}", "grasps": "{grasps}", **ports}
    node, bb = _node(DetectGrasps, ports, ctx, frame=frame_with_boxes(BOXES))
    assert _tick(node) == Status.SUCCESS
    assert fake.thresholds == [float(ports.get("conf_threshold", "0.25"))]
    assert fake.flip_average == [False]
    assert [g.score for g in bb.root.get("grasps")] == scores


def test_detect_grasps_asks_the_network_for_flip_averaging_when_its_port_says_so():
    from executive.nodes.detect_grasps import DetectGrasps
    from executive.nodes.detect_stack import weights_path

    ctx = context()
    fake = _ScoredCslYolo()
    ctx.models._models[("CSL-YOLO", str(weights_path("csl-yolo-twin.safetensors")))] = fake
    ports = {"frame": "{frame}", "grasps": "{grasps}", "flip_average": "true"}
    node, _ = _node(DetectGrasps, ports, ctx, frame=frame_with_boxes(BOXES))
    assert _tick(node) == Status.SUCCESS
    assert fake.flip_average == [True]


def test_detect_grasps_rejects_a_confidence_threshold_outside_0_1():
    from executive.nodes.detect_grasps import DetectGrasps

    assert DetectGrasps.check_ports({"conf_threshold": 1.0}, 0) == [
        "port 'conf_threshold': expected a value in [0, 1), got 1.0"
    ]
    assert DetectGrasps.check_ports({"conf_threshold": 0.1}, 0) == []


class _TwiceSeenGrrn:
    """Stands in for GrRN reporting one object twice, the first copy "resting on" the second."""

    def predict(self, rgb, score_threshold=None):
        box = pixel_box(*BOXES[2])
        near = (box[0] + 1.0, box[1], box[2], box[3] + 1.0)
        dets = [Detection(box, "box", 0.8, 0), Detection(near, "box", 0.6, 1)]
        return StackGraph(dets, np.array([[0.0, 0.9], [0.1, 0.0]]))


@pytest.mark.parametrize(("duplicate_iou", "objects"), [("0.8", 1), ("1.0", 2)])
def test_detect_stack_merges_duplicates_only_when_its_port_says(duplicate_iou, objects):
    from executive.nodes.detect_stack import DetectStack, weights_path

    ctx = context()
    ctx.models._models[("GrRN", str(weights_path("grrn-twin-small.safetensors")))] = _TwiceSeenGrrn()
    node, bb = _node(
        DetectStack,
        {"frame": "{frame}", "graph": "{graph}", "duplicate_iou": duplicate_iou},
        ctx,
        frame=frame_with_boxes(BOXES),
    )
    assert _tick(node) == Status.SUCCESS
    assert len(bb.root.get("graph").detections) == objects


# A long box with a small one standing on its end (off its centre, so the long one's own top is seen) and one aside.
FAINT_SCENE = [(0.0, -0.50, 0.04, 0.02, 0.04), (0.032, -0.50, 0.008, 0.008, 0.07), (0.10, -0.45, 0.02, 0.02, 0.03)]


class _FaintGrrn:
    """Stands in for GrRN: the wide box 0 at 0.9, box 1 (standing on its end, 3 cm higher) at 0.2, box 2 (aside,
    lower) at 0.15 and a faint copy of box 0 at 0.12; records the thresholds asked for."""

    def __init__(self):
        self.thresholds = []

    def predict(self, rgb, score_threshold=None):
        self.thresholds.append(score_threshold)
        b0 = pixel_box(*FAINT_SCENE[0])
        copy = (b0[0] + 2.0, b0[1] + 1.0, b0[2] + 2.0, b0[3])
        boxes = [b0, pixel_box(*FAINT_SCENE[1]), pixel_box(*FAINT_SCENE[2]), copy]
        dets = [Detection(b, "box", s, k) for k, (b, s) in enumerate(zip(boxes, (0.9, 0.2, 0.15, 0.12), strict=True))]
        keep = [k for k, d in enumerate(dets) if d.score >= score_threshold]
        p = np.array([[0, 0.1, 0, 0], [0.45, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])[np.ix_(keep, keep)]
        return StackGraph([dets[k] for k in keep], p)


@pytest.mark.parametrize(("ports", "asked", "scores"), [
    ({}, 0.3, [0.9]),
    ({"faint_threshold": "0.1"}, 0.1, [0.9, 0.2]),  # only the faint box standing on the kept one comes in
    ({"faint_threshold": "0.1", "faint_rise": "0.05"}, 0.1, [0.9]),  # it stands only 3 cm higher
])
def test_detect_stack_keeps_faint_detections_only_on_top_of_a_kept_one(ports, asked, scores):
    from executive.nodes.detect_stack import DetectStack, weights_path

    ctx = context()
    fake = _FaintGrrn()
    ctx.models._models[("GrRN", str(weights_path("grrn-twin-small.safetensors")))] = fake
    node, bb = _node(
        DetectStack,
        {"frame": "{frame}", "graph": "{graph}", "score_threshold": "0.3", **ports},
        ctx,
        frame=frame_with_boxes(FAINT_SCENE),
    )
    assert _tick(node) == Status.SUCCESS
    assert fake.thresholds == [asked]
    graph = bb.root.get("graph")
    assert [d.score for d in graph.detections] == scores
    if len(scores) == 2:
        assert graph.adjacency[1, 0] == pytest.approx(0.45)  # GrRN's own relation comes with it


def _select_in_faint_scene(scores, min_score, **entries):
    boxes = FAINT_SCENE[: len(scores)]
    dets = [Detection(pixel_box(*b), "box", sc, k) for k, (b, sc) in enumerate(zip(boxes, scores, strict=True))]
    graph = StackGraph(dets, np.zeros((len(dets), len(dets))))  # GrRN saw no relation at all
    attrs = {"graph": "{graph}", "frame": "{frame}", "target": "{target}", "rule": "power", "prefer": "height",
             "rise": "0.02", "deadlock": "highest", "min_score": str(min_score)}
    ctx = context()
    decisions: list[dict] = []
    ctx.events.subscribe(lambda e, d: decisions.append(d) if e == "decision" else None)
    node, bb = _node(SelectTarget, attrs, ctx, graph=graph, frame=frame_with_boxes(boxes), **entries)
    return _tick(node), bb.root.get("target", None), decisions[-1]


def test_select_target_never_takes_a_detection_below_min_score_but_lets_it_cover():
    # The faint box 1 stands on the end of box 0: box 0 waits, box 2 goes, and box 1 is no candidate.
    status, target, decision = _select_in_faint_scene((0.9, 0.2, 0.9), 0.3)
    assert (status, target) == (Status.SUCCESS, 2)
    assert decision["candidates"] == [2]
    assert "below min_score" in decision["reasons"]["1"]
    assert "under [1]" in decision["reasons"]["0"]
    # Without min_score the faint box is an object like any other, and the highest.
    assert _select_in_faint_scene((0.9, 0.2, 0.9), 0.0)[1] == 1


def test_select_target_takes_the_faint_object_on_top_when_it_covers_everything_left():
    # Only box 0 and the faint box standing on it: a deadlock, and the highest object, the faint one, goes.
    status, target, decision = _select_in_faint_scene((0.9, 0.2), 0.3)
    assert (status, target) == (Status.SUCCESS, 1)
    assert "every object counts as covered" in decision["reasons"]["1"]
    # Box 2 untaken but tried: it waits; that is no deadlock, so the faint box is not taken.
    tried = remember(None, 1.0, 2)
    assert _select_in_faint_scene((0.9, 0.2, 0.9), 0.3, tried_targets=tried)[0] == Status.FAILURE
    assert SelectTarget.check_ports({"min_score": 1.5}, 0) == ["port 'min_score': expected a score in [0, 1], got 1.5"]


class _MiddleGrrn:
    """Stands in for GrRN: BOXES[0] at 0.9 and BOXES[1], standing on its middle, at 0.2."""

    def predict(self, rgb, score_threshold=None):
        dets = [Detection(pixel_box(*b), "box", sc, k) for k, (b, sc) in enumerate(zip(BOXES[:2], (0.9, 0.2),
                                                                                        strict=True))]
        keep = [k for k, d in enumerate(dets) if d.score >= score_threshold]
        return StackGraph([dets[k] for k in keep], np.zeros((len(keep), len(keep))))


@pytest.mark.parametrize(("own_top", "objects"), [("false", 1), ("true", 2)])
def test_detect_stack_sees_a_faint_box_on_the_middle_of_a_kept_one_only_with_own_top(own_top, objects):
    from executive.nodes.detect_stack import DetectStack, weights_path

    ctx = context()
    ctx.models._models[("GrRN", str(weights_path("grrn-twin-small.safetensors")))] = _MiddleGrrn()
    ports = {"frame": "{frame}", "graph": "{graph}", "score_threshold": "0.3", "faint_threshold": "0.1",
             "own_top": own_top}
    node, bb = _node(DetectStack, ports, ctx, frame=frame_with_boxes(BOXES[:2]))
    assert _tick(node) == Status.SUCCESS
    assert len(bb.root.get("graph").detections) == objects


def test_detect_stack_checks_its_faint_ports():
    from executive.nodes.detect_stack import DetectStack

    assert DetectStack.check_ports({"score_threshold": 0.3, "faint_threshold": 0.3}, 0) == [
        "port 'faint_threshold': expected 0 (off) or a score below score_threshold 0.3, got 0.3"
    ]
    assert DetectStack.check_ports({"faint_rise": -0.01}, 0) == [
        "port 'faint_rise': expected metres in [0, 0.5], got -0.01"
    ]
    assert DetectStack.check_ports({"score_threshold": 0.3, "faint_threshold": 0.1, "faint_rise": 0.02}, 0) == []
    assert DetectStack.check_ports({"own_top": True}, 0) == [
        "port 'own_top': only measures the tops for faint_threshold, which is off"
    ]
    assert SelectTarget.check_ports({"own_top": True, "prefer": "score"}, 0) == [
        "port 'own_top': needs prefer=\"height\" (the tops come from the depth image)"
    ]
    assert SelectTarget.check_ports({"own_top": True, "prefer": "height"}, 0) == []


def test_detect_stack_rejects_a_duplicate_iou_outside_0_1():
    from executive.nodes.detect_stack import DetectStack

    assert DetectStack.check_ports({"duplicate_iou": 1.5}, 0) == [
        "port 'duplicate_iou': expected a value in (0, 1], got 1.5"
    ]
    assert DetectStack.check_ports({"duplicate_iou": 0.8}, 0) == []


def test_compute_grasp_pose_rejects_a_negative_or_huge_widening():
    problems = ComputeGraspPose.check_ports({"widen": -0.01}, 0)
    assert problems == ["port 'widen': expected metres in [0, 0.085], got -0.01"]
    assert ComputeGraspPose.check_ports({"widen": 0.025}, 0) == []
    assert ComputeGraspPose.check_ports({"turns": [90.0, 120.0]}, 0) == [
        "port 'turns': expected angles in [-90, 90] degrees, got [90.0, 120.0]"
    ]
    assert ComputeGraspPose.check_ports({"turns": [-90.0, 45.0]}, 0) == []
    assert ComputeGraspPose.check_ports({"shifts": [0.01, 0.02]}, 0) == []
    assert ComputeGraspPose.check_ports({"shifts": [0.0, 0.05]}, 0) == [
        "port 'shifts': expected metres in (0, 0.04], got [0.0, 0.05]"
    ]
    assert ComputeGraspPose.check_ports({"square": 20.0}, 0) == []
    assert ComputeGraspPose.check_ports({"square": 50.0}, 0) == ["port 'square': expected degrees in [0, 45], got 50.0"]
