"""Grasp poses for the j2n6s200's parallel 2-finger hand, in the robot base frame (= the world frame).

The end-effector frame (see robot/kinematics.py): +z approach, +x finger closing axis, origin the
grasp point between the finger pads. A grasp is described by
  - its centre (where the pads' midpoint goes),
  - yaw: the closing direction in the table plane, measured from the base x axis (rad),
  - tilt: a rotation of the approach about the closing axis away from straight down (rad); the
    fingers stay level, and a positive tilt moves the approach's horizontal part towards
    (−sin yaw, cos yaw), i.e. the gripper leans over to the side of yaw − 90°;
  - or lean: a rotation about the other horizontal axis, so the closing axis itself rises or falls and
    the pads stay parallel to the faces of an object that leans (a book lying across two mugs). A
    positive lean approaches along −(sin lean · u + cos lean · z), u = (cos yaw, sin yaw, 0): down the
    normal of a top surface that faces towards +u.

A parallel gripper is symmetric: yaw and yaw + π (with tilt negated) are the same grasp, differing
only by π on joint 6. `prefer_symmetric` picks the one nearer the current wrist.
"""

from __future__ import annotations

import math

import numpy as np

from robot.kinematics import Kinematics, wrap_to_pi
from robot.types import Pose


def _pose(position: np.ndarray, r: np.ndarray) -> Pose:
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = position
    return Pose.from_matrix(t)


def _check_center(center_xyz) -> np.ndarray:
    c = np.asarray(center_xyz, dtype=float).reshape(-1)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"grasp centre must be 3 finite numbers (x, y, z in metres), got {center_xyz!r}")
    return c


def top_down_rotation(yaw_rad: float) -> np.ndarray:
    """End-effector rotation for a straight-down approach with the fingers closing along yaw."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    x = np.array([c, s, 0.0])  # closing axis
    z = np.array([0.0, 0.0, -1.0])  # approach: down
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def top_down_grasp(center_xyz, yaw_rad: float) -> Pose:
    """Straight-down grasp at center_xyz, fingers closing along the in-plane direction yaw (rad, from base x)."""
    return _pose(_check_center(center_xyz), top_down_rotation(float(yaw_rad)))


def tilted_grasp(center_xyz, yaw_rad: float, tilt_rad: float) -> Pose:
    """Like `top_down_grasp`, with the approach tilted by tilt_rad about the closing axis (fingers level)."""
    if not math.isfinite(tilt_rad) or abs(tilt_rad) >= math.pi / 2:
        raise ValueError(f"tilt must lie in (-pi/2, pi/2) rad, got {tilt_rad!r}")
    c, s = math.cos(tilt_rad), math.sin(tilt_rad)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return _pose(_check_center(center_xyz), top_down_rotation(float(yaw_rad)) @ rx)


def leaning_grasp(center_xyz, yaw_rad: float, lean_rad: float) -> Pose:
    """A grasp at center_xyz whose closing axis, yaw_rad in the table plane, is raised by lean_rad: the
    approach runs down the normal of a surface tilted by lean_rad towards +u (see the module docstring).
    lean 0 is `top_down_grasp`."""
    if not math.isfinite(lean_rad) or abs(lean_rad) >= math.pi / 2:
        raise ValueError(f"lean must lie in (-pi/2, pi/2) rad, got {lean_rad!r}")
    u = np.array([math.cos(yaw_rad), math.sin(yaw_rad), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    c, s = math.cos(lean_rad), math.sin(lean_rad)
    x = c * u - s * up  # closing axis: in the tilted surface, across the object
    z = -(s * u + c * up)  # approach: down the surface normal
    return _pose(_check_center(center_xyz), np.column_stack([x, np.cross(z, x), z]))


def approach_direction(pose: Pose) -> np.ndarray:
    """The unit approach vector (the end effector's +z) in the base frame."""
    return pose.matrix()[:3, 2].copy()


def closing_axis(pose: Pose) -> np.ndarray:
    """The unit finger closing axis (the end effector's +x) in the base frame."""
    return pose.matrix()[:3, 0].copy()


def offset_along_approach(pose: Pose, d: float) -> Pose:
    """The pose moved by d metres along its approach; d < 0 backs off (pre-grasp), d > 0 goes deeper."""
    t = pose.matrix()
    t[:3, 3] = t[:3, 3] + d * t[:3, 2]
    return Pose.from_matrix(t)


def offset_vertical(pose: Pose, dz: float) -> Pose:
    """The pose moved by dz metres along the base z axis (a lift or a retreat straight up)."""
    return Pose(np.asarray(pose.position, dtype=float) + np.array([0.0, 0.0, dz]), np.asarray(pose.quaternion))


def flipped(pose: Pose) -> Pose:
    """The same parallel-jaw grasp turned by π about its approach (fingers swapped)."""
    t = pose.matrix()
    t[:3, :3] = t[:3, :3] @ np.diag([-1.0, -1.0, 1.0])
    return Pose.from_matrix(t)


def prefer_symmetric(pose: Pose, q_current: np.ndarray, kinematics: Kinematics) -> Pose:
    """Of `pose` and `flipped(pose)`, the one whose IK solution turns joint 6 less from q_current.

    Joint 6 turns about the approach axis through the grasp point, so the flipped grasp's solution is
    the same configuration with q6 ± π: one IK from q_current decides. An unreachable pose is
    returned unchanged (the planner reports it).
    """
    q_current = np.asarray(q_current, dtype=float)
    result = kinematics.ik(pose.matrix(), q_current)
    if not result.ok:
        return pose
    turn = abs(float(wrap_to_pi(result.q[-1] - q_current[-1])))
    return flipped(pose) if turn > math.pi / 2 else pose


def yaw_nearest(yaw_rad: float, reference_yaw_rad: float) -> float:
    """yaw or yaw + π, whichever is nearer reference_yaw (both wrapped to [−π, π))."""
    a = float(wrap_to_pi(yaw_rad))
    b = float(wrap_to_pi(yaw_rad + math.pi))
    da = abs(float(wrap_to_pi(a - reference_yaw_rad)))
    db = abs(float(wrap_to_pi(b - reference_yaw_rad)))
    return a if da <= db else b
