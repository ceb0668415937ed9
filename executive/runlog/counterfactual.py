"""Counterfactual replay: re-decide a logged run under another tree file, offline.

For each decision point of the log (a perception followed by target/grasp decisions), the other
tree is ticked against a replay backend: its camera returns the logged frame, its detectors return
the logged detections, adjacency and grasp rectangles, and its arm reports the logged joint state.
The tree's decision nodes (target and grasp selection, grasp pose, planning) run for real; the
first command that would touch the robot (a trajectory, the gripper) or a second capture ends the
point. The new decisions are compared with the logged ones, point by point. What a tree remembers from
one round to the next on its blackboard (`CARRIED_KEYS`: the objects a test lift set back) is restored
from the log's blackboard activity before each point, so a point re-decides with the memory it was first
decided with.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from executive.runlog.reader import DecisionRecord, PerceptionRecord, RunLog
from perception.types import GraspRect, StackGraph
from robot.types import JointState, RGBDFrame, Trajectory

MAX_TICKS_PER_POINT = 200
# Blackboard entries the shipped trees carry across rounds (everything else is per frame or per round).
CARRIED_KEYS = ("set_back",)


class ReplayStop(Exception):
    """The tree reached something that would act on the world: the decision point is over."""


@dataclass
class RecordedPerception:
    graph: StackGraph
    grasps: list[GraspRect]


@dataclass
class DecisionPoint:
    perception: PerceptionRecord
    decisions: list[DecisionRecord]
    joint_positions: np.ndarray
    memory: dict[str, Any] = field(default_factory=dict)  # CARRIED_KEYS' logged values as the point decided


class _ReplayArm:
    def __init__(self, q: np.ndarray) -> None:
        self.q = q

    def joint_state(self) -> JointState:
        return JointState(self.q.copy(), np.zeros_like(self.q))

    def execute(self, trajectory: Trajectory) -> None:
        raise ReplayStop("execute")

    def progress(self) -> float:
        return 1.0

    def is_moving(self) -> bool:
        return False

    def stop(self) -> None:
        pass


class _ReplayGripper:
    pre_shape_exact = False

    def open(self, width_m: float | None = None) -> None:
        raise ReplayStop("gripper")

    def close(self, force_limit_n: float) -> None:
        raise ReplayStop("gripper")

    def finger_positions(self) -> np.ndarray:
        return np.zeros(2)

    def is_holding(self) -> bool:
        return False

    def is_moving(self) -> bool:
        return False


class _ReplayCamera:
    def __init__(self, frame: RGBDFrame) -> None:
        self.frame = frame
        self.used = False

    def capture(self) -> RGBDFrame:
        if self.used:
            raise ReplayStop("second capture")
        self.used = True
        return self.frame


class _ReplayClock:
    def __init__(self, t: float) -> None:
        self.t = t

    def now(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        pass


def decision_points(log: RunLog) -> list[DecisionPoint]:
    """Perceptions followed by decisions, each with the decisions made on it and the arm's state."""
    perceptions = sorted(log.perceptions, key=lambda p: p.stamp_ns)
    joints = [(m.log_time_ns, m.data) for m in log.topic("/robot/joint_states")]
    memories = _carried_memories(log, [p.tick for p in perceptions])
    points = []
    for k, p in enumerate(perceptions):
        end = perceptions[k + 1].stamp_ns if k + 1 < len(perceptions) else None
        ds = [d for d in log.decisions if d.stamp_ns >= p.stamp_ns and (end is None or d.stamp_ns < end)]
        if not ds:
            continue
        q = _joints_at(joints, p.stamp_ns)
        points.append(DecisionPoint(p, ds, q, memories[p.tick]))
    return points


def _carried_memories(log: RunLog, ticks: list[int]) -> dict[int, dict[str, Any]]:
    """For each of the (sorted) ticks, CARRIED_KEYS' latest logged values up to and including it, in one pass
    over the log: the previous round's last node may clear the memory in that same tick (VerifyRemoved), and
    the decisions' own reads of it are the value they saw."""
    memories: dict[int, dict[str, Any]] = {}
    values: dict[str, Any] = {}
    pending = iter(ticks)
    due = next(pending, None)
    for t in log.ticks:
        while due is not None and t.tick > due:
            memories[due] = dict(values)
            due = next(pending, None)
        if due is None:
            break
        values.update((e["key"], e["value"]) for e in t.blackboard if e["key"] in CARRIED_KEYS)
    while due is not None:
        memories[due] = dict(values)
        due = next(pending, None)
    return memories


def _joints_at(joints: list[tuple[int, Any]], stamp_ns: int) -> np.ndarray:
    """The arm's state logged at (or last before) the stamp; the first one after if none came before."""
    if not joints:
        raise ValueError("the log has no joint states: cannot re-plan its decisions")
    best = joints[0][1]
    for t, msg in joints:
        if t > stamp_ns:
            break
        best = msg
    return np.array([j.position for j in best.joints], dtype=float)


def redecide(tree_path: Path, point: DecisionPoint) -> list[dict]:
    """Tick `tree_path` on one decision point; returns the decisions it makes, in order."""
    from executive.bt.loader import load_tree
    from executive.bt.registry import default_registry
    from executive.context import RunContext
    from robot.interfaces import Backend
    from robot.kinematics import Kinematics
    from robot.limits import load_limits

    frame = point.perception.frame()
    if frame is None:
        raise ValueError(f"perception at t={point.perception.frame_stamp_s:.3f}s has no complete frame in the log")
    adjacency = point.perception.adjacency
    n = len(point.perception.detections)
    graph = StackGraph(point.perception.detections, adjacency if adjacency is not None else np.zeros((n, n)))
    clock = _ReplayClock(frame.stamp)
    backend = Backend("replay", _ReplayArm(point.joint_positions), _ReplayGripper(), _ReplayCamera(frame), clock)
    ctx = RunContext(backend=backend, kinematics=_kinematics(Kinematics), limits=load_limits())
    ctx.recorded = RecordedPerception(graph, point.perception.grasps)
    made: list[dict] = []
    ctx.events.subscribe(lambda event, data: made.append(data) if event == "decision" else None)
    tree = load_tree(str(tree_path), default_registry(), ctx, clock)
    for key, value in point.memory.items():
        tree.blackboard.root.set(key, value)
    tree.setup()
    try:
        for _ in range(MAX_TICKS_PER_POINT):
            status = tree.tick()
            if status.value in ("SUCCESS", "FAILURE"):
                break
    except ReplayStop:
        pass
    return made


_KIN: list = []


def _kinematics(cls: Any) -> Any:
    if not _KIN:
        _KIN.append(cls.from_urdf())
    return _KIN[0]


@dataclass
class PointComparison:
    stamp_s: float
    logged: list[tuple[str, Any]]
    replayed: list[tuple[str, Any]]
    differs: bool = field(init=False)

    def __post_init__(self) -> None:
        self.differs = self.logged != self.replayed


def compare(log: RunLog, tree_path: Path) -> list[PointComparison]:
    out = []
    for point in decision_points(log):
        logged = [(d.kind, d.chosen) for d in point.decisions]
        replayed = [(d.get("kind"), d.get("chosen")) for d in redecide(tree_path, point)]
        out.append(PointComparison(point.perception.frame_stamp_s, logged, replayed))
    return out


def counterfactual(log: RunLog, tree_path: Path, out: TextIO | None = None) -> int:
    """Print, decision point by decision point, where the other tree decides differently."""
    out = out or sys.stdout
    rows = compare(log, tree_path)
    differing = sum(r.differs for r in rows)
    print(f"counterfactual: {tree_path} on {log.path}: {len(rows)} decision points, {differing} differ", file=out)
    for k, r in enumerate(rows):
        mark = "DIFFERS" if r.differs else "same"
        print(
            f"  #{k:<3} t={r.stamp_s:8.3f}s  {mark:7}  logged {_fmt(r.logged)}  |  "
            f"{tree_path.name}: {_fmt(r.replayed)}",
            file=out,
        )
    return 0


def _fmt(decisions: list[tuple[str, Any]]) -> str:
    return ", ".join(f"{kind}={chosen}" for kind, chosen in decisions) or "no decision"
