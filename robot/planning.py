"""Jerk-limited joint trajectories with Ruckig, and the segments of a pick-and-place.

`plan_segment` is one Ruckig offline calculation from rest to rest (phase-synchronised, so the joints
move along a straight line in joint space and arrive together), sampled at the physics rate. Ruckig
community ignores position limits and cannot plan through waypoints offline, so Cartesian moves are
chained rest-to-rest segments between IK points on the straight line, and every trajectory is checked
by robot.validation.

`plan_pick` turns a grasp pose and a drop pose into named, individually validated segments:

  to_pregrasp  joint move from the current configuration to the pre-grasp pose (backed off along the approach);
               with transit_z, to straight above it first where it is lower, then straight down
  approach     straight line along the approach down to the grasp pose       → executive CLOSES the gripper
  test_lift    (only with probe_height > 0) the first probe_height of the lift, so the executive can look
               whether anything else rose with the object before it commits (executive/lift_check.py)
  lift         back out along the approach by lift_height (straight up for a top-down grasp; a leaning
               grasp draws the object out the way the hand came in, and where the arm cannot reach that
               far along a tilted approach, out as far as the pre-grasp or, failing that, a shorter way
               (down to none) and then straight up; see _lift)
  transfer     joint move to the drop (release) pose                          → executive OPENS the gripper;
               with carry_z, the lift rises at least carry_z (a tilted one goes on straight up to it) and
               the joint move goes to straight above the drop at the lift's height, then straight down
               (see plan_pick)
  retreat      straight up by retreat_height; with shake_off > 0, first a turn of the open hand about its
               approach (the wrist roll, joint 6) by that angle, so an object that hangs on a finger after
               the release falls into the tray instead of being carried back over the table

With a test lift the plan also holds one branch off the chain, `set_down`: from the end of test_lift
straight back down to the grasp pose, to put the object back where it was when something rose with it.

`plan_back_out` is the way out of the pile after a failed pick (the hand stopped at the grasp, or on
the way down or up): a straight line back along the hand's approach axis, the way it came in, before
any joint move sweeps it sideways.

Each segment starts exactly where the previous one ends. The executive closes the gripper between
"approach" and "lift" and opens it between "transfer" and "retreat" (`PlannedSegment.gripper_after`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import ruckig

from robot.grasp_pose import offset_along_approach, offset_vertical, prefer_symmetric
from robot.kinematics import Kinematics, rotation_error
from robot.limits import Limits
from robot.types import Pose, Trajectory
from robot.validation import ValidationReport, pad_tip_heights, validate

# MoveIt's policy for a failing Ruckig segment: stretch it by 1.1× at a time, up to 10×.
_STRETCH_STEP = 1.1
_STRETCH_MAX = 10.0
# Between neighbouring IK points of a Cartesian line no joint may turn more than this: a larger step
# means the IK jumped to another branch, not that the arm moves along the line.
MAX_JOINT_STEP_RAD = 0.5
# A Cartesian line whose joint-space chain strays from the line is re-planned with twice the points.
_MAX_CARTESIAN_STEPS = 40
# An approach within this cosine of straight down (~2.6°) lifts straight up: no other way out to try.
LIFT_TILT_COS = 0.999
# A tilted lift whose line along the approach leaves the reach backs out this many shorter ways, from the
# pre-grasp's distance down to none (straight up from the grasp), before the plan gives up.
LIFT_BACK_OUT_TRIES = 5
# A lift that ends less than this short of the height it must reach is taken as reaching it (m).
RISE_TOLERANCE_M = 1e-3
# The wrist roll: joint 6 turns the hand about its approach axis, through the end-effector point.
WRIST_ROLL_JOINT = 5


class PlanError(Exception):
    """Planning failed: which segment, which waypoint, and why (validation reasons when it was rejected)."""

    def __init__(self, message: str, segment: str | None = None, waypoint: str | None = None,
                 reasons: list[str] | None = None) -> None:
        super().__init__(message)
        self.segment = segment
        self.waypoint = waypoint
        self.reasons = list(reasons or [])


@dataclass
class PlannedSegment:
    """One validated trajectory; gripper_after is "close", "open" or None (what the executive does next)."""

    name: str
    trajectory: Trajectory
    report: ValidationReport
    gripper_after: str | None = None


@dataclass
class PickPlan:
    """The segments of one pick-and-place, in execution order, with the key configurations; branches are
    segments off that chain (set_down), run only instead of the rest of it."""

    segments: list[PlannedSegment]
    grasp_pose: Pose
    drop_pose: Pose
    q_grasp: np.ndarray
    q_drop: np.ndarray
    branches: list[PlannedSegment] = field(default_factory=list)

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.segments]

    @property
    def duration(self) -> float:
        return float(sum(s.trajectory.duration for s in self.segments))

    def __getitem__(self, name: str) -> PlannedSegment:
        for s in self.segments + self.branches:
            if s.name == name:
                return s
        raise KeyError(f"no segment {name!r}; the plan has {self.names + [b.name for b in self.branches]}")


# ---------------------------------------------------------------------------------------------- Ruckig
def calculate_segment(q_start: np.ndarray, q_goal: np.ndarray, limits: Limits) -> ruckig.Trajectory:
    """Ruckig offline: rest-to-rest from q_start to q_goal, phase-synchronised, duration a multiple of the
    sample period. A failing calculation is retried with the limits lowered (the motion stretched) by
    1.1× at a time up to 10×, as MoveIt does; if it still fails, PlanError names the Ruckig result."""
    q_start = np.asarray(q_start, dtype=float)
    q_goal = np.asarray(q_goal, dtype=float)
    dof = limits.dof
    if q_start.shape != (dof,) or q_goal.shape != (dof,):
        raise PlanError(f"start and goal must have {dof} joint values, got {q_start.shape} and {q_goal.shape}")
    if not (np.all(np.isfinite(q_start)) and np.all(np.isfinite(q_goal))):
        raise PlanError("start or goal holds a non-finite joint value")
    otg = ruckig.Ruckig(dof, limits.sample_period)
    inp = ruckig.InputParameter(dof)
    inp.current_position = q_start.tolist()
    inp.current_velocity = [0.0] * dof
    inp.current_acceleration = [0.0] * dof
    inp.target_position = q_goal.tolist()
    inp.target_velocity = [0.0] * dof
    inp.target_acceleration = [0.0] * dof
    inp.synchronization = ruckig.Synchronization.Phase
    inp.duration_discretization = ruckig.DurationDiscretization.Discrete
    traj = ruckig.Trajectory(dof)
    stretch = 1.0
    last = None
    while stretch <= _STRETCH_MAX + 1e-9:
        inp.max_velocity = (limits.max_velocity / stretch).tolist()
        inp.max_acceleration = (limits.max_acceleration / stretch**2).tolist()
        inp.max_jerk = (limits.max_jerk / stretch**3).tolist()
        try:
            last = otg.calculate(inp, traj)
        except ruckig.RuckigError as e:
            raise PlanError(f"Ruckig rejected the input: {str(e).strip()}") from e
        # An offline calculation that succeeded reports Working (Finished is for online updates).
        if last in (ruckig.Result.Working, ruckig.Result.Finished):
            return traj
        stretch *= _STRETCH_STEP
    raise PlanError(f"Ruckig failed ({last.name if last is not None else 'no result'}) even stretched 10x")


def sample_segment(traj: ruckig.Trajectory, limits: Limits, name: str = "segment") -> Trajectory:
    """Sample a Ruckig trajectory at k · sample_period, k = 0 … duration / sample_period (inclusive).

    Each joint's profile is seven constant-jerk phases; they are evaluated for all samples at once with
    numpy (`at_time` per sample costs ~5 µs, i.e. milliseconds per segment). Profiles with a brake
    phase (never the case from rest) fall back to `at_time`.
    """
    dt = limits.sample_period
    n = int(round(traj.duration / dt)) + 1
    dof = limits.dof
    ts = np.arange(n) * dt
    profiles = traj.profiles[-1] if len(traj.profiles) == 1 else None
    if profiles is not None and all(pr.brake.duration == 0.0 for pr in profiles):
        pos, vel, acc = np.empty((n, dof)), np.empty((n, dof)), np.empty((n, dof))
        for j, pr in enumerate(profiles):
            pos[:, j], vel[:, j], acc[:, j] = _evaluate_profile(pr, ts)
    else:
        pos, vel, acc = np.empty((n, dof)), np.empty((n, dof)), np.empty((n, dof))
        for k in range(n):
            pos[k], vel[k], acc[k] = traj.at_time(ts[k])
    vel[-1] = 0.0  # the profile ends at rest; remove the last float dust so "end at rest" is exact
    acc[-1] = 0.0
    return Trajectory(ts, pos, vel, acc, [(name, 0, n)])


def _evaluate_profile(profile, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration of one Ruckig profile (7 constant-jerk phases) at times ts."""
    starts = np.concatenate([[0.0], np.cumsum(profile.t)])
    jerk = np.append(np.asarray(profile.j, dtype=float), 0.0)  # after the last phase: hold the final state
    a0, v0, p0 = (np.asarray(x, dtype=float) for x in (profile.a, profile.v, profile.p))
    k = np.clip(np.searchsorted(starts, ts, side="right") - 1, 0, len(starts) - 1)
    h = ts - starts[k]
    j = jerk[k]
    acc = a0[k] + h * j
    vel = v0[k] + h * (a0[k] + h * j / 2.0)
    pos = p0[k] + h * (v0[k] + h * (a0[k] / 2.0 + h * j / 6.0))
    return pos, vel, acc


def plan_segment(q_start: np.ndarray, q_goal: np.ndarray, limits: Limits, name: str = "segment") -> Trajectory:
    """One jerk-limited rest-to-rest joint move, sampled at the physics rate (not yet validated)."""
    return sample_segment(calculate_segment(q_start, q_goal, limits), limits, name)


def concatenate(parts: list[Trajectory], name: str) -> Trajectory:
    """Chain trajectories that meet at rest into one, dropping each join's repeated sample; one segment name."""
    if not parts:
        raise PlanError(f"{name}: nothing to concatenate")
    pos = [parts[0].positions] + [p.positions[1:] for p in parts[1:]]
    vel = [parts[0].velocities] + [p.velocities[1:] for p in parts[1:]]
    acc = [parts[0].accelerations] + [p.accelerations[1:] for p in parts[1:]]
    positions = np.concatenate(pos)
    n = positions.shape[0]
    dt = float(parts[0].times[1] - parts[0].times[0]) if len(parts[0].times) > 1 else _period_of(parts)
    return Trajectory(np.arange(n) * dt, positions, np.concatenate(vel), np.concatenate(acc), [(name, 0, n)])


def _period_of(parts: list[Trajectory]) -> float:
    for p in parts:
        if len(p.times) > 1:
            return float(p.times[1] - p.times[0])
    return 1.0


# ---------------------------------------------------------------------------------------------- Cartesian
def _interpolate(t0: np.ndarray, t1: np.ndarray, s: float) -> np.ndarray:
    """Pose s ∈ [0, 1] of the way from t0 to t1: position linear, rotation along the geodesic."""
    w = rotation_error(t1[:3, :3], t0[:3, :3]) * s
    angle = float(np.linalg.norm(w))
    r = np.eye(3)
    if angle > 1e-12:
        k = w / angle
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        r = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx
    out = np.eye(4)
    out[:3, :3] = r @ t0[:3, :3]
    out[:3, 3] = (1 - s) * t0[:3, 3] + s * t1[:3, 3]
    return out


def plan_cartesian(kin: Kinematics, q_start: np.ndarray, goal: Pose, limits: Limits, name: str,
                   steps: int = 1) -> tuple[Trajectory, np.ndarray]:
    """A straight end-effector line from FK(q_start) to goal: IK at `steps` evenly spaced points along it
    (each seeded by the previous), joined by chained rest-to-rest Ruckig segments (each a straight line in
    joint space). While the sampled path strays from the line by more than limits.max_line_deviation,
    the line is re-planned with twice the points (typically 2 for a 10 cm approach at 1 mm), so the
    path is as straight as required with as few stops as possible.
    Returns the trajectory and the final configuration; raises PlanError naming the failing waypoint."""
    q_start = np.asarray(q_start, dtype=float)
    t0 = kin.fk(q_start)
    t1 = goal.matrix()
    p0, p1 = t0[:3, 3], t1[:3, 3]
    n = max(1, int(steps))
    while True:
        qs = [q_start]
        jumped = None
        for k in range(1, n + 1):
            target = _interpolate(t0, t1, k / n)
            res = kin.ik(target, qs[-1])
            if not res.ok:
                raise PlanError(f"{name}: waypoint {k}/{n} at {np.round(target[:3, 3], 3).tolist()} has no IK: "
                                f"{res.reason}", segment=name, waypoint=f"{k}/{n}")
            jump = np.abs(res.q - qs[-1])
            if float(jump.max()) > MAX_JOINT_STEP_RAD:
                j = int(np.argmax(jump))
                jumped = (f"{name}: waypoint {k}/{n}: {kin.joint_names[j]} would turn {jump[j]:.2f} rad between "
                          f"neighbouring points (an IK branch change near a singularity)", f"{k}/{n}")
                break
            qs.append(res.q)
        if jumped is None:
            parts = [plan_segment(a, b, limits, name) for a, b in zip(qs[:-1], qs[1:], strict=True)]
            traj = concatenate(parts, name)
            deviation = _line_deviation(kin, traj.positions, p0, p1)
            if deviation <= limits.max_line_deviation:
                return traj, qs[-1]
        if n * 2 > _MAX_CARTESIAN_STEPS:
            if jumped is not None:
                raise PlanError(jumped[0], segment=name, waypoint=jumped[1])
            raise PlanError(f"{name}: the path strays {deviation * 1000:.1f} mm from the straight line even with "
                            f"{n} waypoints (at most {limits.max_line_deviation * 1000:.1f} mm)", segment=name)
        n *= 2


def _line_deviation(kin: Kinematics, positions: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> float:
    pts = kin.frames_batch(positions)[:, -1, :3, 3]
    d = p1 - p0
    length2 = float(d @ d)
    if length2 < 1e-18:
        return float(np.max(np.linalg.norm(pts - p0, axis=1)))
    s = np.clip((pts - p0) @ d / length2, 0.0, 1.0)
    return float(np.max(np.linalg.norm(pts - (p0 + s[:, None] * d), axis=1)))


# ---------------------------------------------------------------------------------------------- back out
# Backing out along the approach axis needs it to point down at least this much (cos of 60° from
# vertical); a flatter hand backs out straight up instead.
_BACK_OUT_MIN_DOWN = 0.5


def plan_back_out(kin: Kinematics, q_start: np.ndarray, limits: Limits, clear_z: float, max_travel: float = 0.30,
                  name: str = "back_out") -> tuple[Trajectory, np.ndarray] | None:
    """A straight end-effector line out of the pile: back along the hand's approach axis (the way it came
    down) until the end effector is clear_z high in the base frame, at most max_travel. None when it is
    already that high. A hand pointing less than 60° below the horizontal backs out straight up.
    Raises PlanError when the line has no IK (see plan_cartesian); not yet validated."""
    q_start = np.asarray(q_start, dtype=float)
    t = kin.fk(q_start)
    z = float(t[2, 3])
    if z >= clear_z:
        return None
    here = Pose.from_matrix(t)
    down = -float(t[2, 2])  # how much the approach axis points down
    if down >= _BACK_OUT_MIN_DOWN:
        goal = offset_along_approach(here, -min((clear_z - z) / down, max_travel))
    else:
        goal = offset_vertical(here, min(clear_z - z, max_travel))
    return plan_cartesian(kin, q_start, goal, limits, name)


# ---------------------------------------------------------------------------------------------- pick
def _checked(name: str, traj: Trajectory, q_before: np.ndarray, limits: Limits, kin: Kinematics,
             gripper_after: str | None = None, pad_gap_m: float | None = None) -> PlannedSegment:
    report = validate(traj, q_before, limits, kin, pad_gap_m=pad_gap_m)
    if not report.ok:
        raise PlanError(f"{name}: trajectory rejected: {report}", segment=name, reasons=report.reasons)
    return PlannedSegment(name, traj, report, gripper_after)


def _retreat(kin: Kinematics, q_drop: np.ndarray, drop_pose: Pose, limits: Limits, height: float,
             shake_off_rad: float, cartesian_steps: int) -> Trajectory:
    """Straight up from the drop by `height`, after turning the open hand by shake_off_rad about its approach.

    Why the turn: in isolated twin trials (a can or a plate gripped, carried to the tray, released), 3 of
    200 objects stayed hanging on one open finger (PyBullet clamps them between two contacts of opposite
    normals) and would fall on the table on the way back; in the fifteenth session's benchmark that lost 4
    of the learned tree's 100 piles. Half a turn of the wrist shook off those 3 and the one of each of two
    shorter trial runs (a quarter turn 2 of the 3, an eighth none). The turn goes towards joint 6's zero, so
    repeated picks do not wind the continuous joint up."""
    if shake_off_rad <= 0:
        traj, _ = plan_cartesian(kin, q_drop, offset_vertical(drop_pose, height), limits, "retreat", cartesian_steps)
        return traj
    q_turned = np.array(q_drop, dtype=float)
    q_turned[WRIST_ROLL_JOINT] -= math.copysign(shake_off_rad, q_drop[WRIST_ROLL_JOINT])
    turn = plan_segment(q_drop, q_turned, limits, "retreat")
    turned_pose = Pose.from_matrix(kin.fk(q_turned))
    up, _ = plan_cartesian(kin, q_turned, offset_vertical(turned_pose, height), limits, "retreat", cartesian_steps)
    return concatenate([turn, up], "retreat")


def _lift(kin: Kinematics, q_start: np.ndarray, grasp_pose: Pose, limits: Limits, lift_height: float,
          pregrasp_height: float, cartesian_steps: int, min_rise: float = 0.0) -> tuple[Trajectory, np.ndarray]:
    """Back out along the approach by lift_height. Where a tilted (leaning) approach's line leaves the arm's
    reach that far out, back out along it a shorter way — as far as the pre-grasp first (the arm came in
    that way), then shorter and shorter, down to not at all — and then straight up until the grasp point is
    lift_height above the grasp. The farther along the approach, the cleaner the object leaves what it
    leaned on; near the edge of the reach only a short way is left (pile 3,300,048: a book leaning 38° on a
    duck half a metre out, whose lift the arm reached only after backing out 5 cm, not 10).
    min_rise: the grasp point ends at least this much above the grasp. Backed out all the way along a tilted
    approach it rose only cos(tilt) of lift_height (77 % at 40°): it then goes on straight up by the rest, where
    the arm reaches that high."""
    try:
        traj, q_end = plan_cartesian(kin, q_start, offset_along_approach(grasp_pose, -lift_height), limits, "lift",
                                     cartesian_steps)
    except PlanError as straight:
        if grasp_pose.matrix()[2, 2] < -LIFT_TILT_COS:  # straight down: no other way out
            raise
        longest = min(pregrasp_height, lift_height)
        for back_out in np.linspace(longest, 0.0, LIFT_BACK_OUT_TRIES):
            out = offset_along_approach(grasp_pose, -back_out)
            # back_out ≤ lift_height on a tilted approach, so there is always some way left to rise
            rise = grasp_pose.position[2] + lift_height - out.position[2]
            parts, q_out = [], q_start
            try:
                if back_out > 0:
                    along, q_out = plan_cartesian(kin, q_start, out, limits, "lift", cartesian_steps)
                    parts.append(along)
                up, q_up = plan_cartesian(kin, q_out, offset_vertical(out, rise), limits, "lift", cartesian_steps)
            except PlanError:
                continue
            return concatenate(parts + [up], "lift"), q_up
        raise straight from None
    end = Pose.from_matrix(kin.fk(q_end))
    short = float(grasp_pose.position[2]) + min_rise - float(end.position[2])
    if short <= RISE_TOLERANCE_M:
        return traj, q_end
    try:
        up, q_up = plan_cartesian(kin, q_end, offset_vertical(end, short), limits, "lift", cartesian_steps)
    except PlanError:  # the rest is beyond the arm: the lift ends where the tilted line does, short of min_rise
        return traj, q_end
    return concatenate([traj, up], "lift"), q_up


def _to_pregrasp(kin: Kinematics, q_current: np.ndarray, pregrasp: Pose, limits: Limits, transit_z: float | None,
                 opening_m: float | None, cartesian_steps: int) -> tuple[Trajectory, np.ndarray]:
    """The joint move to the pre-grasp; where the pads there would be below transit_z, to the point straight
    above it with the pads at transit_z, and then straight down.

    Why: a joint move sweeps the hand sideways into the pre-grasp, its pads 10 cm above the grasp. Beside a
    can on pile 3,300,043 stood a book 12 cm tall: the finger caught its top on the way in and dragged it
    5 cm (nineteenth session), before the approach had even begun. Coming down from above, the hand enters
    the space over the grasp the way the approach goes on, through the column ComputeGraspPose checked."""
    rise = 0.0 if transit_z is None else transit_z - float(pad_tip_heights(pregrasp.matrix(), opening_m))
    if rise <= 0:
        q_pre = _ik_or_raise(kin, pregrasp, q_current, "to_pregrasp", "pregrasp")
        return plan_segment(q_current, q_pre, limits, "to_pregrasp"), q_pre
    above = offset_vertical(pregrasp, rise)
    q_above = _ik_or_raise(kin, above, q_current, "to_pregrasp", "above the pre-grasp")
    down, q_pre = plan_cartesian(kin, q_above, pregrasp, limits, "to_pregrasp", cartesian_steps)
    return concatenate([plan_segment(q_current, q_above, limits, "to_pregrasp"), down], "to_pregrasp"), q_pre


def _transfer(kin: Kinematics, q_lift: np.ndarray, drop_pose: Pose, limits: Limits, level: bool,
              cartesian_steps: int) -> tuple[Trajectory, np.ndarray]:
    """The joint move to the drop; with `level`, where the lift ends higher than the drop, to straight above the
    drop at the lift's height first, then straight down to it."""
    rise = float(kin.fk(q_lift)[2, 3]) - float(drop_pose.position[2]) if level else 0.0
    if rise <= 0:
        q_drop = _ik_or_raise(kin, drop_pose, q_lift, "transfer", "drop")
        return plan_segment(q_lift, q_drop, limits, "transfer"), q_drop
    q_above = _ik_or_raise(kin, offset_vertical(drop_pose, rise), q_lift, "transfer", "above the drop")
    down, q_drop = plan_cartesian(kin, q_above, drop_pose, limits, "transfer", cartesian_steps)
    return concatenate([plan_segment(q_lift, q_above, limits, "transfer"), down], "transfer"), q_drop


def _ik_or_raise(kin: Kinematics, pose: Pose, q_seed: np.ndarray, segment: str, waypoint: str) -> np.ndarray:
    res = kin.ik(pose.matrix(), q_seed)
    if not res.ok:
        raise PlanError(f"{segment}: {waypoint} pose at {np.round(pose.position, 3).tolist()} has no IK: {res.reason}",
                        segment=segment, waypoint=waypoint)
    return res.q


def plan_pick(
    kin: Kinematics,
    q_current: np.ndarray,
    grasp_pose: Pose,
    drop_pose: Pose,
    limits: Limits,
    pregrasp_height: float = 0.10,
    lift_height: float = 0.15,
    retreat_height: float = 0.10,
    cartesian_steps: int = 1,
    symmetric: bool = True,
    probe_height: float = 0.0,
    shake_off_rad: float = 0.0,
    opening_m: float | None = None,
    transit_z: float | None = None,
    carry_z: float | None = None,
) -> PickPlan:
    """Plan to_pregrasp, approach, lift, transfer, retreat (see the module docstring); every segment
    validated against the end of the one before. With probe_height > 0 the lift's first probe_height is a
    segment of its own, test_lift, and the branch set_down leads from its end back to the grasp pose.
    With symmetric=True the grasp and the drop pose may
    be turned by π about their approach (same parallel-jaw grasp) to spare the wrist a half turn.
    cartesian_steps is the first number of IK points tried on each straight line (see plan_cartesian).
    shake_off_rad > 0: the retreat starts with the open hand turned by this angle about its approach.
    opening_m: the gap the hand is pre-shaped to for the approach (and at most holds the object at until
    the release), for the fingertip rule of every segment before the retreat; the full opening when not
    given. The retreat starts from the fully opened hand.
    transit_z: the height the pads' lowest corner keeps until the hand is above the pre-grasp (see
    `_to_pregrasp`); None: a plain joint move.
    carry_z: the height (base frame, the table at 0) the carried object's lowest point must keep over the pile.
    The object's bottom was at or above the table, so a lift of at least carry_z raises it above carry_z; the
    transfer then keeps the lift's height to straight above the drop (a joint move between two poses at one height,
    within 0.1 mm of it for 32 random grasps over the pile) and comes straight down to it. Why: the
    plain joint move to the drop sags 2–3 cm in its first 30 cm, and a 15 cm lift carried a can into a tall
    neighbour on piles 3,300,054 and 3,300,128 (twenty-ninth and thirtieth sessions). A leaning grasp backs out
    along its tilted approach, which rises only cos(tilt) of the way (77 % at 40°), and then goes on straight up
    to carry_z (`_lift` min_rise). None: the plain lift and transfer.
    Raises PlanError naming the segment and waypoint at fault."""
    q_current = np.asarray(q_current, dtype=float)
    if symmetric:
        grasp_pose = prefer_symmetric(grasp_pose, q_current, kin)
    pregrasp = offset_along_approach(grasp_pose, -pregrasp_height)
    traj, q_pre = _to_pregrasp(kin, q_current, pregrasp, limits, transit_z, opening_m, cartesian_steps)
    segments = [_checked("to_pregrasp", traj, q_current, limits, kin, pad_gap_m=opening_m)]

    traj, q_grasp = plan_cartesian(kin, q_pre, grasp_pose, limits, "approach", cartesian_steps)
    segments.append(_checked("approach", traj, q_pre, limits, kin, gripper_after="close", pad_gap_m=opening_m))

    branches = []
    q_lift_start = q_grasp
    if probe_height > 0:
        if probe_height >= lift_height:
            raise PlanError(f"test_lift: probe_height {probe_height} m must be below lift_height {lift_height} m",
                            segment="test_lift")
        traj, q_lift_start = plan_cartesian(kin, q_grasp, offset_along_approach(grasp_pose, -probe_height), limits,
                                            "test_lift", cartesian_steps)
        segments.append(_checked("test_lift", traj, q_grasp, limits, kin, pad_gap_m=opening_m))
        traj, _ = plan_cartesian(kin, q_lift_start, grasp_pose, limits, "set_down", cartesian_steps)
        branches.append(_checked("set_down", traj, q_lift_start, limits, kin, gripper_after="open",
                                 pad_gap_m=opening_m))

    if carry_z is not None:
        lift_height = max(lift_height, carry_z)
    traj, q_lift = _lift(kin, q_lift_start, grasp_pose, limits, lift_height, pregrasp_height, cartesian_steps,
                         min_rise=0.0 if carry_z is None else carry_z)
    segments.append(_checked("lift", traj, q_lift_start, limits, kin, pad_gap_m=opening_m))

    if symmetric:
        drop_pose = prefer_symmetric(drop_pose, q_lift, kin)
    traj, q_drop = _transfer(kin, q_lift, drop_pose, limits, carry_z is not None, cartesian_steps)
    segments.append(_checked("transfer", traj, q_lift, limits, kin, gripper_after="open", pad_gap_m=opening_m))

    segments.append(_checked("retreat", _retreat(kin, q_drop, drop_pose, limits, retreat_height, shake_off_rad,
                                                 cartesian_steps), q_drop, limits, kin))
    return PickPlan(segments, grasp_pose, drop_pose, q_grasp, q_drop, branches)
