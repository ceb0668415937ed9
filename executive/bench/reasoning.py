"""One decision's reasoning without the tree, for the speed benchmarks: what SelectTarget, SelectGrasp
and ComputeGraspPose do with one perception (target by the adjacency rule, grasp in its box, 3-D pose)."""

from __future__ import annotations

from executive.grasp_geometry import grasp_pose_from_rect
from perception.reasoning import select_grasp, select_secure_target
from perception.types import GraspRect, StackGraph
from robot.types import RGBDFrame


def reason_once(graph: StackGraph, grasps: list[GraspRect], frame: RGBDFrame) -> None:
    choice = select_secure_target(graph.detections, graph.adjacency)
    if choice.target is not None:
        g = select_grasp(graph.detections[choice.target].box_xyxy, grasps)
        if g.grasp is not None:
            grasp_pose_from_rect(grasps[g.grasp], frame)
