"""Planning nodes: a whole pick-and-place (PlanPick) or a way back to the observe pose (PlanToObserve).

Every segment is a Ruckig trajectory that robot.validation accepted; a plan that fails gives FAILURE
with the reason, and nothing moves.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from executive.bt import InputPort, Node, OutputPort
from robot.grasp_pose import top_down_grasp
from robot.planning import PickPlan, PlanError, PlannedSegment, plan_pick, plan_segment
from robot.types import Pose
from robot.validation import validate


def observe_segment(ctx, q_start: np.ndarray, name: str) -> PlannedSegment:
    """A joint move from q_start to the observe pose, validated; raises PlanError when rejected."""
    q_goal = np.asarray(ctx.settings.observe_q, dtype=float)
    q_goal = ctx.kinematics.unwrap_near(q_goal, q_start)
    traj = plan_segment(q_start, q_goal, ctx.limits, name)
    report = validate(traj, q_start, ctx.limits, ctx.kinematics)
    if not report.ok:
        raise PlanError(f"{name}: {report}", segment=name, reasons=report.reasons)
    return PlannedSegment(name, traj, report)


class PlanPick(Node):
    ID = "PlanPick"
    DESCRIPTION = (
        "Plan the pick-and-place from the arm's current state: to_pregrasp, approach, lift, transfer to the drop "
        "zone, retreat, and back to the observe pose (to_observe); each a validated Ruckig trajectory."
    )
    PORTS = (
        InputPort("grasp_pose", Pose, description="end-effector pose at the grasp"),
        InputPort("opening", float, default=0.085, description="finger opening needed (m); informs the log"),
        InputPort("pregrasp_height", float, default=0.10, description="pre-grasp distance above the grasp (m)"),
        InputPort("lift_height", float, default=0.15, description="lift after closing (m)"),
        OutputPort("plan", PickPlan, description="the validated segments"),
    )

    def update(self) -> Status:
        ctx = self.context
        q = ctx.backend.arm.joint_state().position
        drop = top_down_grasp(ctx.settings.drop_position, 0.0)
        try:
            plan = plan_pick(
                ctx.kinematics,
                q,
                self.get_input("grasp_pose"),
                drop,
                ctx.limits,
                pregrasp_height=self.get_input("pregrasp_height"),
                lift_height=self.get_input("lift_height"),
            )
            last = plan.segments[-1].trajectory.positions[-1]
            plan.segments.append(observe_segment(ctx, last, "to_observe"))
        except PlanError as e:
            self.feedback_message = f"plan failed: {e}"
            ctx.events.emit("plan_failed", reason=str(e), segment=e.segment, reasons=e.reasons)
            return Status.FAILURE
        self.set_output("plan", plan)
        ctx.events.emit("planned", plan=plan)
        self.feedback_message = f"{len(plan.segments)} segments, {plan.duration:.1f} s"
        return Status.SUCCESS


class PlanToObserve(Node):
    ID = "PlanToObserve"
    DESCRIPTION = "Plan a validated joint move from the current state back to the observe pose (segment 'to_observe')."
    PORTS = (OutputPort("plan", PickPlan, description="a plan with the single segment 'to_observe'"),)

    def update(self) -> Status:
        ctx = self.context
        q = ctx.backend.arm.joint_state().position
        try:
            seg = observe_segment(ctx, q, "to_observe")
        except PlanError as e:
            self.feedback_message = f"plan failed: {e}"
            return Status.FAILURE
        here = Pose(np.zeros(3))
        self.set_output("plan", PickPlan([seg], here, here, q, q))
        self.feedback_message = f"back to observe in {seg.trajectory.duration:.1f} s"
        return Status.SUCCESS
