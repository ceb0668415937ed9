"""Verification: the hand holds something (VerifyHeld), nothing rose with the object at the test lift
(VerifyLiftedAlone), the target left the pile and nothing else moved (VerifyRemoved), and no object is
left (IsPileCleared)."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from executive.bt import InoutPort, InputPort, Node
from executive.depth_points import camera_points_grid, to_base
from executive.lift_check import check_lift
from executive.top_face import top_face_mask
from perception.types import GraspRect, StackGraph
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


SET_BACK_PORT = InoutPort(
    "set_back",
    "any",
    default="{set_back}",
    description="objects set back down after a test lift raised a neighbour: each {box, riser_uv}, the object's box "
    "and the centre of the patch that rose (None when unknown); cleared once a target has left the pile",
)


def set_back_entry(box: tuple, riser_uv: tuple[int, int] | None) -> dict:
    """One set_back item: the set-back object's box, and where in the image what rose with it was."""
    return {"box": tuple(float(c) for c in box), "riser_uv": None if riser_uv is None else tuple(riser_uv)}


def set_back_entries(value) -> list[dict]:
    """The set_back port's items, a bare box read as an entry without a riser."""
    entries = []
    for item in value if isinstance(value, list) else []:
        entries.append(item if isinstance(item, dict) else set_back_entry(item, None))
    return entries


class VerifyLiftedAlone(Node):
    ID = "VerifyLiftedAlone"
    KIND = "Condition"
    DESCRIPTION = (
        "The test lift's check (executive/lift_check.py): compare the frame after the grip with the one at the "
        "test lift (PlanPick's test_lift) along the same camera rays, leaving out the arm (found against the "
        "round's frame), the hand, and the target: its top face, level or leaning (grown by margin_px), and "
        "whatever lies within 1 cm of that face seen from above (its detection box, grown by margin_px, only "
        "where no face is found: a box also holds what lies beside and under the target); what stands more than "
        "1 cm above the face is compared even there and inside the hand's box, where the hand is not in front of "
        "it (something lying on the target, between the fingers). SUCCESS when no patch "
        "of min_pixels pixels rose by min_rise to max_rise: nothing rests or leans on the object, and the pads "
        "pinched nothing under it; and no patch of min_sunk_pixels pixels sank by as much, staying above the "
        "table (a neighbour leaning on the target's side, losing its support). Otherwise FAILURE, and the target's "
        "box is added to set_back, so that SelectTarget and SelectTopmost leave it until something else has been "
        "removed; when the patch that rose (or sank) lies outside the target's box, its centre goes with it, and "
        "SelectTarget takes the detection under that centre to rest on it. Needs a camera fixed in the base frame; "
        "the arm must be at the test lift."
    )
    PORTS = (
        InputPort("before", RGBDFrame, default="{frame}", description="the round's frame (the arm out of view)"),
        InputPort("gripped", RGBDFrame, description="the frame after the grip, before the test lift"),
        InputPort("lifted", RGBDFrame, description="the frame at the test lift"),
        InputPort("graph", StackGraph, default="{graph}", description="the scene the pick was planned on"),
        InputPort("target", int, default="{target}", description="the picked object's index in graph"),
        InputPort("grasp", GraspRect, default="{grasp}",
                  description="the grasp rectangle picked: its centre finds the target's top face"),
        InputPort("min_rise", float, default=0.004, description="a pixel this much higher (m) has risen"),
        InputPort("max_rise", float, default=0.04, description="higher than this is the arm in front (m)"),
        InputPort("min_pixels", int, default=60, description="a patch of this many risen pixels is something lifted"),
        InputPort("margin_px", int, default=20, description="the target's box grown by this many pixels"),
        InputPort("min_sunk_pixels", int, default=300,
                  description="a patch of this many pixels that sank by min_rise to max_rise, staying above the "
                              "table, is a neighbour leaning on the target (0: not checked)"),
        SET_BACK_PORT,
    )

    @classmethod
    def check_ports(cls, values: dict, children: int) -> list[str]:
        lo, hi = values.get("min_rise", 0.004), values.get("max_rise", 0.04)
        if isinstance(lo, float) and isinstance(hi, float) and not 0.0 < lo < hi:
            return [f"ports 'min_rise', 'max_rise': expected 0 < min_rise < max_rise (m), got {lo} and {hi}"]
        sunk = values.get("min_sunk_pixels", 300)
        if isinstance(sunk, int) and sunk < 0:
            return [f"port 'min_sunk_pixels': expected a pixel count ≥ 0 (0: not checked), got {sunk}"]
        return []

    def update(self) -> Status:
        ctx = self.context
        graph, target = self.get_input("graph"), self.get_input("target")
        box = graph.detections[target].box_xyxy
        T_ee = ctx.kinematics.fk(ctx.backend.arm.joint_state().position)
        before, grasp = self.get_input("before"), self.get_input("grasp")
        try:
            result = check_lift(
                before, self.get_input("gripped"), self.get_input("lifted"), T_ee, box,
                target_face=top_face_mask(before, grasp.cx, grasp.cy, sloped=True), min_rise=self.get_input("min_rise"),
                max_rise=self.get_input("max_rise"), margin_px=self.get_input("margin_px"),
            )
        except ValueError as e:
            self.feedback_message = f"cannot check the test lift: {e}"
            ctx.events.emit("verify", check="lifted_alone", ok=False, reason=str(e))
            return Status.FAILURE
        min_sunk = self.get_input("min_sunk_pixels")
        rose, sank = result.raised(self.get_input("min_pixels")), min_sunk > 0 and result.sank(min_sunk)
        ok = not (rose or sank)
        label = graph.detections[target].label
        if ok:
            self.feedback_message = (f"nothing rose or sank with it (largest risen patch {result.patch_pixels} px, "
                                     f"sunk {result.sunk_pixels} px)")
        else:
            entries = set_back_entries(self.get_input("set_back") if self.has_input("set_back") else None)
            # What rose rests or leans on the target; what sank leans on it too: either way it goes first.
            centre = result.patch_center_uv if rose else result.sunk_center_uv
            riser = riser_outside_box(centre, box, self.get_input("margin_px"))
            self.set_output("set_back", entries + [set_back_entry(box, riser)])
            if rose:
                what = (f"{result.patch_pixels} px around {result.patch_center_uv} rose up to "
                        f"{result.patch_rise_m * 1000:.0f} mm")
            else:
                what = (f"{result.sunk_pixels} px around {result.sunk_center_uv} sank up to "
                        f"{result.sunk_m * 1000:.0f} mm")
            self.feedback_message = (f"{what} with target {target} ({label}): something rests or leans on it; "
                                     "set it back")
        ctx.events.emit(
            "verify", check="lifted_alone", ok=ok, patch_pixels=result.patch_pixels,
            patch_center_uv=result.patch_center_uv, patch_rise_m=result.patch_rise_m,
            sunk_pixels=result.sunk_pixels, sunk_center_uv=result.sunk_center_uv, sunk_m=result.sunk_m,
        )
        return Status.SUCCESS if ok else Status.FAILURE


def riser_outside_box(center_uv: tuple[int, int] | None, box: tuple, margin_px: int) -> tuple[int, int] | None:
    """The centre of what rose, kept only outside the target's box grown by margin_px: there it is the part of an
    object on top that stuck out (SelectTarget takes the detection there to rest on the target). Inside the box
    it may as well be an object under the target that the pads pinched too (a book under a bar, in one box),
    and who rests on whom is not known."""
    if center_uv is None:
        return None
    u, v = center_uv
    x1, y1, x2, y2 = box
    inside = x1 - margin_px <= u <= x2 + margin_px and y1 - margin_px <= v <= y2 + margin_px
    return None if inside else center_uv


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
        "target was (box IoU ≤ iou) and every other object is still found where it was (IoU > iou). Once the "
        "target has left its place (whether or not others moved) set_back is emptied: the pile changed, and what a "
        "test lift left may be free now."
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
        SET_BACK_PORT,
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
        # The pile changed, so what was set back may be free now. Not only on SUCCESS: a removal that nudged a
        # neighbour (or a detector that found a neighbour's box a little elsewhere) fails the check, and a set-back
        # object kept for good leaves a pile that nothing else can be taken from.
        if not target_still_there and self.has_input("set_back") and self.get_input("set_back"):
            self.set_output("set_back", [])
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
        "objects cannot declare the pile cleared). With ignore_empty, a detection whose box holds fewer than "
        "min_points such depth points does not count: the detector's phantoms on the empty table (GrRN "
        "scores some patches of a bare table 0.3 under some lights), which no grasp can take."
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
        InputPort(
            "ignore_empty",
            bool,
            default=False,
            description="detections whose box holds fewer than min_points depth points higher than max_height do "
            "not count (phantoms on the empty table; needs the frame)",
        ),
    )

    def update(self) -> Status:
        detections = self.get_input("graph").detections
        frame = self.get_input("frame") if self.has_input("frame") else None
        max_height, min_points = self.get_input("max_height"), self.get_input("min_points")
        n, phantoms, raised = len(detections), 0, None
        if self.get_input("ignore_empty") and n and frame is not None:
            raised = RaisedPixels(frame, max_height)
            phantoms = sum(raised.count_in_box(d.box_xyxy) < min_points for d in detections)
            n -= phantoms
        if n >= self.get_input("min_objects"):
            self.feedback_message = f"{n} objects left"
            return Status.FAILURE
        if frame is not None:
            raised = raised if raised is not None else RaisedPixels(frame, max_height)
            high = raised.count_in_region(self.get_input("region_min"), self.get_input("region_max"))
            if high >= min_points:
                self.feedback_message = f"nothing detected, but {high} depth points stand above the table"
                return Status.FAILURE
        self.feedback_message = f"{n} objects left" + (
            f" ({phantoms} detections on the bare table ignored)" if phantoms else "")
        return Status.SUCCESS


class RaisedPixels:
    """Every second depth pixel of a frame, deprojected once into the base frame, and which of them stand higher than
    max_height above the table: counted inside the pile region or inside a detection's box."""

    STRIDE = 2

    def __init__(self, frame: RGBDFrame, max_height: float) -> None:
        cam, valid, _ = camera_points_grid(frame, self.STRIDE)
        self.base = to_base(frame, cam)
        self.mask = valid & (self.base[..., 2] > max_height)

    def count_in_region(self, lo: list[float], hi: list[float]) -> int:
        x, y = self.base[..., 0], self.base[..., 1]
        return int((self.mask & (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1])).sum())

    def count_in_box(self, box_xyxy: tuple) -> int:
        x1, y1, x2, y2 = (max(0.0, c) for c in box_xyxy)
        s = self.STRIDE
        return int(self.mask[int(np.ceil(y1 / s)) : int(y2 // s) + 1, int(np.ceil(x1 / s)) : int(x2 // s) + 1].sum())
