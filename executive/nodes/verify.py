"""Verification: the hand holds something (VerifyHeld), the target left the pile and nothing else moved
(VerifyRemoved), and no object is left (IsPileCleared)."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from executive.bt import InputPort, Node
from perception.types import StackGraph
from robot.types import RGBDFrame


class VerifyHeld(Node):
    ID = "VerifyHeld"
    KIND = "Condition"
    DESCRIPTION = "SUCCESS when the fingers stopped short of closed: something is between them."
    PORTS = ()

    def update(self) -> Status:
        gripper = self.context.backend.gripper
        held = gripper.is_holding()
        self.feedback_message = f"holding={held}, fingers {np.round(gripper.finger_positions() * 1000, 1).tolist()} mm"
        self.context.events.emit("verify", check="held", ok=held)
        return Status.SUCCESS if held else Status.FAILURE


def box_iou(a: tuple, b: tuple) -> float:
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


class VerifyRemoved(Node):
    ID = "VerifyRemoved"
    KIND = "Condition"
    DESCRIPTION = (
        "Compare the scene before and after the pick: SUCCESS when no detection of the new frame sits where the "
        "target was (box IoU ≤ iou) and every other object is still found where it was (IoU > iou)."
    )
    PORTS = (
        InputPort("before", StackGraph, description="the scene the pick was planned on"),
        InputPort("target", int, description="the picked object's index in `before`"),
        InputPort("after", StackGraph, description="the scene after the pick"),
        InputPort(
            "iou",
            float,
            default=0.3,
            description="box IoU that counts as the same place (loose: objects the target hid grow)",
        ),
    )

    def update(self) -> Status:
        before, target, after, thr = (self.get_input(n) for n in ("before", "target", "after", "iou"))
        matched = match_boxes([d.box_xyxy for d in before.detections], [d.box_xyxy for d in after.detections], thr)
        target_still_there = target in matched
        moved = [k for k in range(len(before.detections)) if k != target and k not in matched]
        ok = not target_still_there and not moved
        self.feedback_message = (
            "target gone, the rest in place"
            if ok
            else ("target still there" if target_still_there else "") + (f" objects {moved} moved" if moved else "")
        )
        self.context.events.emit("verify", check="removed", ok=ok, target_still_there=target_still_there, moved=moved)
        return Status.SUCCESS if ok else Status.FAILURE


def match_boxes(before: list[tuple], after: list[tuple], threshold: float) -> dict[int, int]:
    """One-to-one matching of boxes by IoU (Hungarian); pairs below the threshold are dropped.
    One-to-one matters: a small object on a large one overlaps it, and must not count as found twice."""
    from scipy.optimize import linear_sum_assignment

    if not before or not after:
        return {}
    iou = np.array([[box_iou(b, a) for a in after] for b in before])
    rows, cols = linear_sum_assignment(-iou)
    return {int(r): int(c) for r, c in zip(rows, cols, strict=True) if iou[r, c] > threshold}


class AnyDetected(Node):
    ID = "AnyDetected"
    KIND = "Condition"
    DESCRIPTION = (
        "SUCCESS when the scene holds at least min_objects detections. With IsPileCleared after it in a Fallback, "
        "it tells 'nothing seen, and nothing there' from 'nothing seen, but the depth image shows something'."
    )
    PORTS = (
        InputPort("graph", StackGraph, description="the latest scene"),
        InputPort("min_objects", int, default=1, description="this many detections count as something seen"),
    )

    def update(self) -> Status:
        n = len(self.get_input("graph").detections)
        self.feedback_message = f"{n} objects detected"
        return Status.SUCCESS if n >= self.get_input("min_objects") else Status.FAILURE


class IsPileCleared(Node):
    ID = "IsPileCleared"
    KIND = "Condition"
    DESCRIPTION = (
        "SUCCESS when fewer than min_objects objects are detected and, given a frame, the depth image shows "
        "nothing higher than max_height above the table inside the pile region (so a detector that misses "
        "objects cannot declare the pile cleared)."
    )
    PORTS = (
        InputPort("graph", StackGraph, description="the latest scene"),
        InputPort("min_objects", int, default=1, description="fewer detections than this counts as cleared"),
        InputPort("frame", RGBDFrame, default="{frame}", description="the frame, for the depth check"),
        InputPort(
            "region_min", "list[float]", default="-0.3;-0.8", description="pile region corner x;y (m, base frame)"
        ),
        InputPort(
            "region_max", "list[float]", default="0.3;-0.2", description="pile region corner x;y (m, base frame)"
        ),
        InputPort("max_height", float, default=0.015, description="depth points higher than this are an object (m)"),
        InputPort("min_points", int, default=40, description="this many such points make an undetected object"),
    )

    def update(self) -> Status:
        n = len(self.get_input("graph").detections)
        if n >= self.get_input("min_objects"):
            self.feedback_message = f"{n} objects left"
            return Status.FAILURE
        if self.has_input("frame"):
            from executive.depth_points import points_in_base

            pts = points_in_base(self.get_input("frame"))
            lo, hi = self.get_input("region_min"), self.get_input("region_max")
            inside = (pts[:, 0] >= lo[0]) & (pts[:, 0] <= hi[0]) & (pts[:, 1] >= lo[1]) & (pts[:, 1] <= hi[1])
            high = int((inside & (pts[:, 2] > self.get_input("max_height"))).sum())
            if high >= self.get_input("min_points"):
                self.feedback_message = f"nothing detected, but {high} depth points stand above the table"
                return Status.FAILURE
        self.feedback_message = f"{n} objects left"
        return Status.SUCCESS
