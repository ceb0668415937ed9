"""robot: the hardware abstraction, the j2n6s200 description, kinematics, Ruckig planning and validation."""

from robot.grasp_pose import (
    flipped,
    leaning_grasp,
    offset_along_approach,
    offset_vertical,
    prefer_symmetric,
    tilted_grasp,
    top_down_grasp,
)
from robot.kinematics import DEFAULT_URDF, HOME_Q, OBSERVE_Q, IKResult, Kinematics
from robot.limits import DEFAULT_LIMITS, Limits, LimitsError, load_limits
from robot.planning import PickPlan, PlanError, PlannedSegment, plan_cartesian, plan_pick, plan_segment
from robot.types import Intrinsics, JointState, Pose, RGBDFrame, Trajectory
from robot.validation import ValidationReport, validate

__all__ = [
    "DEFAULT_LIMITS",
    "DEFAULT_URDF",
    "HOME_Q",
    "OBSERVE_Q",
    "IKResult",
    "Intrinsics",
    "JointState",
    "Kinematics",
    "Limits",
    "LimitsError",
    "PickPlan",
    "PlanError",
    "PlannedSegment",
    "Pose",
    "RGBDFrame",
    "Trajectory",
    "ValidationReport",
    "flipped",
    "leaning_grasp",
    "load_limits",
    "offset_along_approach",
    "offset_vertical",
    "plan_cartesian",
    "plan_pick",
    "plan_segment",
    "prefer_symmetric",
    "tilted_grasp",
    "top_down_grasp",
    "validate",
]
