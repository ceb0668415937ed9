"""Planning nodes: a whole pick-and-place (PlanPick) or a way back to the observe pose (PlanToObserve).

Every segment is a Ruckig trajectory that robot.validation accepted; a plan that fails gives FAILURE
with the reason, and nothing moves. The way back from a failed pick first backs the hand out of the
pile along its approach axis: a joint move straight from the grasp pose swings the hand sideways
through the neighbours (the twelfth session's benchmarks: 13 of 77 insecure picks, in all four trees).
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from executive.bt import InputPort, Node, OutputPort
from executive.depth_points import points_in_base
from executive.grasp_geometry import FLOOR_RANK
from robot.grasp_pose import top_down_grasp
from robot.gripper_geometry import KG2
from robot.planning import PickPlan, PlanError, PlannedSegment, concatenate, plan_back_out, plan_pick, plan_segment
from robot.types import Pose, RGBDFrame
from robot.validation import validate

# The hand's body reaches about 12 cm from the grasp point (the wrist and the palm's corners, with the
# fingers open); what stands within this of the grasp can be in its way into the pre-grasp.
TRANSIT_RADIUS_M = 0.15
# What the carried object passes over on its way out of the pile: the transfer sweeps round the arm's base,
# across the neighbours of the grasp first.
CARRY_RADIUS_M = 0.30


def _validated(ctx, traj, q_start: np.ndarray, name: str) -> PlannedSegment:
    report = validate(traj, q_start, ctx.limits, ctx.kinematics)
    if not report.ok:
        raise PlanError(f"{name}: {report}", segment=name, reasons=report.reasons)
    return PlannedSegment(name, traj, report)


def _joint_move_to_observe(ctx, q_start: np.ndarray, name: str):
    q_goal = ctx.kinematics.unwrap_near(np.asarray(ctx.settings.observe_q, dtype=float), q_start)
    return plan_segment(q_start, q_goal, ctx.limits, name)


def observe_segment(ctx, q_start: np.ndarray, name: str) -> PlannedSegment:
    """A joint move from q_start to the observe pose, validated; raises PlanError when rejected."""
    return _validated(ctx, _joint_move_to_observe(ctx, q_start, name), q_start, name)


def backed_out_observe_segment(ctx, q_start: np.ndarray, name: str, clear_z: float) -> tuple[PlannedSegment, str]:
    """Back out along the approach until the hand is clear_z high, then the joint move to the observe
    pose, as one validated segment, and a note of what was done. When the back-out cannot be planned or
    validated, the plain joint move (and the note says why); raises PlanError when that is rejected too."""
    try:
        back = plan_back_out(ctx.kinematics, q_start, ctx.limits, clear_z)
        if back is None:
            return observe_segment(ctx, q_start, name), "the hand is clear of the pile"
        back_traj, q_out = back
        traj = concatenate([back_traj, _joint_move_to_observe(ctx, q_out, name)], name)
        rise = ctx.kinematics.fk(q_out)[2, 3] - ctx.kinematics.fk(np.asarray(q_start, dtype=float))[2, 3]
        segment = _validated(ctx, traj, q_start, name)
        return segment, f"backs out {rise * 100:.0f} cm up along the approach first"
    except PlanError as e:
        return observe_segment(ctx, q_start, name), f"could not back out ({e}); straight back"


class PlanPick(Node):
    ID = "PlanPick"
    DESCRIPTION = (
        "Plan the pick-and-place from the arm's current state: to_pregrasp, approach, lift (test_lift first, and "
        "the branch set_down, when probe_height > 0), transfer to the drop zone, retreat (first turning the open hand "
        "by shake_off about its approach, when shake_off > 0), and back to the observe pose (to_observe); each a "
        "validated Ruckig trajectory."
    )
    PORTS = (
        InputPort("grasp_pose", Pose, description="end-effector pose at the grasp"),
        InputPort("opening", float, default=0.085,
                  description="the gap the hand is pre-shaped to for the approach (m): the fingertips are checked "
                              "against the table at it"),
        InputPort("pregrasp_height", float, default=0.10, description="pre-grasp distance above the grasp (m)"),
        InputPort("lift_height", float, default=0.15, description="lift after closing (m)"),
        InputPort("probe_height", float, default=0.0,
                  description="test lift: the lift's first this-many metres as segment test_lift, with the branch "
                              "set_down back to the grasp (for VerifyLiftedAlone); 0: none"),
        InputPort("shake_off", float, default=0.0,
                  description="after the release, turn the open hand by this many degrees about its approach (the "
                              "wrist roll) before the retreat, so an object hanging on a finger falls into the "
                              "tray; 0: straight up"),
        InputPort("frame", RGBDFrame, default="{frame}",
                  description="the frame the grasp comes from: its depth image gives the height the hand keeps on "
                              "its way to the pre-grasp (optional)"),
        InputPort("transit_clearance", float, default=0.03,
                  description="the pads stay this far above the highest point the depth image shows within "
                              "15 cm of the grasp until the hand is straight above the pre-grasp, then come "
                              "straight down to it (m); 0: a plain joint move to the pre-grasp"),
        InputPort("carry_clearance", float, default=0.0,
                  description="the lift rises at least this far above the highest point the depth image shows "
                              "within 30 cm of the grasp (so the carried object, which stood at or above the "
                              "table, clears the pile by as much), and the transfer keeps the lift's height "
                              "until straight above the drop (m); 0: the plain lift and joint move to the drop"),
        OutputPort("plan", PickPlan, description="the validated segments"),
    )

    @classmethod
    def check_ports(cls, values: dict, children: int) -> list[str]:
        problems = []
        clearance = values.get("transit_clearance", 0.03)
        if isinstance(clearance, float) and not 0.0 <= clearance <= 0.2:
            problems.append(f"port 'transit_clearance': expected metres in [0, 0.2], got {clearance}")
        carry = values.get("carry_clearance", 0.0)
        if isinstance(carry, float) and not 0.0 <= carry <= 0.2:
            problems.append(f"port 'carry_clearance': expected metres in [0, 0.2], got {carry}")
        opening = values.get("opening", KG2.max_opening_m)
        if isinstance(opening, float) and not 0.0 < opening <= KG2.max_opening_m:
            problems.append(f"port 'opening': expected metres in (0, {KG2.max_opening_m}], got {opening}")
        probe = values.get("probe_height", 0.0)
        if isinstance(probe, float) and not 0.0 <= probe <= 0.05:
            problems.append(f"port 'probe_height': expected metres in [0, 0.05], got {probe}")
        shake = values.get("shake_off", 0.0)
        if isinstance(shake, float) and not 0.0 <= shake <= 360.0:
            problems.append(f"port 'shake_off': expected degrees in [0, 360], got {shake}")
        return problems

    def update(self) -> Status:
        ctx = self.context
        transit_z, carry_z = self._heights_over_the_pile()
        note = ""
        try:
            try:
                plan = self._plan(transit_z, carry_z)
            except PlanError as high:
                # Out of reach at the carry height: the plain lift and transfer, rather than no pick at all.
                if carry_z is None or high.segment not in ("lift", "transfer"):
                    raise
                plan = self._plan(transit_z, None)
                note = f"; carried at the plain lift (at the carry height: {high})"
            last = plan.segments[-1].trajectory.positions[-1]
            plan.segments.append(observe_segment(ctx, last, "to_observe"))
        except PlanError as e:
            self.feedback_message = f"plan failed: {e}"
            ctx.events.emit("plan_failed", reason=str(e), segment=e.segment, reasons=e.reasons)
            return Status.FAILURE
        self.set_output("plan", plan)
        ctx.events.emit("planned", plan=plan)
        self.feedback_message = f"{len(plan.segments)} segments, {plan.duration:.1f} s{note}"
        return Status.SUCCESS

    def _plan(self, transit_z: float | None, carry_z: float | None) -> PickPlan:
        ctx = self.context
        return plan_pick(
            ctx.kinematics,
            ctx.backend.arm.joint_state().position,
            self.get_input("grasp_pose"),
            top_down_grasp(ctx.settings.drop_position, 0.0),
            ctx.limits,
            pregrasp_height=self.get_input("pregrasp_height"),
            lift_height=self.get_input("lift_height"),
            probe_height=self.get_input("probe_height"),
            shake_off_rad=float(np.deg2rad(self.get_input("shake_off"))),
            opening_m=self.get_input("opening"),
            transit_z=transit_z,
            carry_z=carry_z,
        )

    def _heights_over_the_pile(self) -> tuple[float | None, float | None]:
        """transit_z and carry_z from the frame's depth image (None where the port is 0 or there is no frame),
        the image deprojected once for both."""
        frame = self.get_input("frame") if self.has_input("frame") else None
        transit, carry = self.get_input("transit_clearance"), self.get_input("carry_clearance")
        if frame is None or max(transit, carry) <= 0:
            return None, None
        cloud, grasp_xyz = points_in_base(frame), self.get_input("grasp_pose").position
        return (
            above_highest_point(cloud, grasp_xyz, transit, TRANSIT_RADIUS_M) if transit > 0 else None,
            above_highest_point(cloud, grasp_xyz, carry, CARRY_RADIUS_M) if carry > 0 else None,
        )


def above_highest_point(cloud: np.ndarray, grasp_xyz, clearance_m: float, radius_m: float) -> float | None:
    """clearance_m above the highest point (the FLOOR_RANK-th highest, so a few noisy pixels do not count) of the
    cloud (N, 3, base frame) within radius_m of the grasp, horizontally: how high the pads travel to the pre-grasp
    (TRANSIT_RADIUS_M), or the carried object's bottom out of the pile (CARRY_RADIUS_M). None when the cloud has
    nothing there."""
    near = np.hypot(cloud[:, 0] - grasp_xyz[0], cloud[:, 1] - grasp_xyz[1]) <= radius_m
    if near.sum() < FLOOR_RANK:
        return None
    return float(np.sort(cloud[near, 2])[-FLOOR_RANK]) + clearance_m


class PlanToObserve(Node):
    ID = "PlanToObserve"
    DESCRIPTION = (
        "Plan a validated way from the current state back to the observe pose (segment 'to_observe'). A hand "
        "lower than clear_height first backs out along its approach axis, the way it came down, to that height; "
        "only then does the joint move begin."
    )
    PORTS = (
        InputPort("clear_height", float, default=0.20,
                  description="back out of the pile along the approach until the end effector is this high (m, "
                              "base frame) before the joint move; 0: straight back"),
        OutputPort("plan", PickPlan, description="a plan with the single segment 'to_observe'"),
    )

    @classmethod
    def check_ports(cls, values: dict, children: int) -> list[str]:
        clear = values.get("clear_height", 0.20)
        if isinstance(clear, float) and not 0.0 <= clear <= 0.6:
            return [f"port 'clear_height': expected metres in [0, 0.6], got {clear}"]
        return []

    def update(self) -> Status:
        ctx = self.context
        q = ctx.backend.arm.joint_state().position
        try:
            seg, how = backed_out_observe_segment(ctx, q, "to_observe", self.get_input("clear_height"))
        except PlanError as e:
            self.feedback_message = f"plan failed: {e}"
            return Status.FAILURE
        here = Pose(np.zeros(3))
        self.set_output("plan", PickPlan([seg], here, here, q, q))
        self.feedback_message = f"back to observe in {seg.trajectory.duration:.1f} s: {how}"
        return Status.SUCCESS
