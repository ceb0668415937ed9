"""A small synthetic run written with RunLogger: a tree that perceives, picks a target, moves
and finishes, with every topic used. Shared by the run-log tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from executive.runlog import RunLogger
from perception.types import Detection, GraspRect
from robot.types import Intrinsics, RGBDFrame

K = Intrinsics(160, 120, 150.0, 150.0, 80.0, 60.0)
JOINTS = [f"j{i}" for i in range(1, 7)]
TREE_XML = '<root BTCPP_format="4"><BehaviorTree ID="Main"><Sequence/></BehaviorTree></root>'


def make_frame(seed: int = 0, stamp: float = 0.1) -> RGBDFrame:
    """A smooth colour image (JPEG-friendly) and a depth ramp with a hole, deterministic in seed."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0 : K.height, 0 : K.width]
    color = np.stack([xx * 255 // K.width, yy * 255 // K.height, np.full_like(xx, 90 + seed)], axis=-1).astype(np.uint8)
    depth = (0.5 + 0.001 * xx + rng.uniform(0, 1e-4, xx.shape)).astype(np.float32)
    depth[:5, :5] = 0.0  # no reading
    T = np.eye(4)
    T[:3, 3] = [0.5, 0.0, 0.8]
    T[:3, :3] = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    return RGBDFrame(color, depth, K, T, stamp)


DETECTIONS = [
    Detection((10.0, 20.0, 60.0, 70.0), "box", 0.91, 0),
    Detection((50.0, 30.0, 110.0, 90.0), "can", 0.83, 1),
    Detection((90.0, 10.0, 150.0, 60.0), "cup", 0.77, 2),
]
GRASPS = [GraspRect(35.0, 45.0, 10.0, 30.0, 30.0, 0.8), GraspRect(120.0, 35.0, 8.0, 25.0, -45.0, 0.6)]
ADJACENCY = np.array([[0.0, 0.92, 0.01], [0.03, 0.0, 0.02], [0.0, 0.1, 0.0]])


def nodes(tick: int, picking: str, root: str) -> list[dict[str, Any]]:
    """Root Sequence → PileCleared? (condition, fails), Perceive, SelectTarget, Pick (RUNNING or done)."""
    return [
        {"uid": 1, "parent_uid": None, "name": "root", "node_id": "Sequence", "status": root, "message": "",
         "duration_s": 0.002, "kind": "control"},
        {"uid": 2, "parent_uid": 1, "name": "PileCleared", "node_id": "IsPileCleared", "status": "FAILURE",
         "message": "3 objects left", "duration_s": 1e-5, "kind": "condition"},
        {"uid": 3, "parent_uid": 1, "name": "Unstack", "node_id": "Sequence", "status": picking, "message": "",
         "duration_s": 0.0019, "kind": "control"},
        {"uid": 4, "parent_uid": 3, "name": "SelectTarget", "node_id": "SelectTarget", "status": "SUCCESS",
         "message": "target 2", "duration_s": 3e-4, "kind": "action"},
        {"uid": 5, "parent_uid": 3, "name": "Pick", "node_id": "PickObject", "status": picking,
         "message": f"step {tick}", "duration_s": 1e-3, "kind": "action"},
    ]


def write_synthetic_log(path: Path, **logger_options: Any) -> dict[str, Any]:
    """Ticks 0..9 (Pick RUNNING at 0..8, SUCCESS at 9), a perception and decisions at tick 1, and
    every continuous topic. Returns what was written, for comparison."""
    frame = make_frame()
    ms = 1_000_000
    with RunLogger(path, {"tree": {"file": "trees/unstack.xml", "text": TREE_XML}, "seeds": {"scene": 7, "net": 1},
                          "config": {"backend": "twin", "speed": 0.5}}, **logger_options) as log:
        for tick in range(10):
            stamp = 100 * ms * (tick + 1)
            if tick == 1:
                log.perception(stamp, frame, DETECTIONS, GRASPS, ADJACENCY, None, 2, chosen_grasp=1)
                log.decision(stamp, "target", 2, [0, 1, 2], [0.0, 0.0, 0.9],
                             ["covered by 1", "supports 0", "nothing on it"])
                log.decision(stamp, "grasp", 1, [0, 1], [0.1, 0.6], "nearest rectangle to the box centre, K > 0.5")
                log.trajectory(stamp, np.array([[0.4, 0.0, 0.3], [0.45, 0.05, 0.2], [0.5, 0.1, 0.05]]))
            picking = "SUCCESS" if tick == 9 else "RUNNING"
            root = "SUCCESS" if tick == 9 else "RUNNING"
            q = np.linspace(0.0, 0.5, 6) + 0.01 * tick
            log.joint_state(stamp, JOINTS, q, np.full(6, 0.1))
            log.gripper(stamp, [0.01 * tick, 0.01 * tick], holding=tick >= 6)
            T_ee = np.eye(4)
            T_ee[:3, 3] = [0.4, 0.0, 0.3 - 0.01 * tick]
            log.transforms(stamp, frame.T_base_camera, T_ee)
            objects = [{"id": "box_0", "shape": "box", "size": [0.05, 0.05, 0.1], "position": [0.4, 0.0, 0.05],
                        "color": [1, 0, 0, 1], "label": "box"},
                       {"id": "can_1", "shape": "cylinder", "size": [0.06, 0.06, 0.12], "position": [0.5, 0.1, 0.06]}]
            if tick < 9:
                objects.append({"id": "ball_2", "shape": "sphere", "size": [0.04, 0.04, 0.04],
                                "position": [0.5, 0.1, 0.14]})
            log.scene_objects(stamp, objects)
            log.tick(tick, stamp, nodes(tick, picking, root),
                     [{"key": "target_id", "access": "write" if tick == 1 else "read", "value": 2, "client": "Pick"},
                      {"key": "depth", "access": "read", "value": frame.depth_m}] if tick >= 1 else [],
                     root)
        log.log(100 * ms * 10, "warning", "gripper slipped, retrying")
        log.close("SUCCESS")
    return {"frame": frame}
