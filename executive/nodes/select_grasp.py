"""SelectGrasp (§4.5): of the rectangles that belong to the target (K(o, g) > 0.5), the one nearest
the centre of the target's box (or the best-scoring one); ComputeGraspPose turns it into a 3-D top-down grasp."""

from __future__ import annotations

from dataclasses import dataclass

from py_trees.common import Status

from executive.bt import InoutPort, InputPort, Node, OutputPort
from executive.grasp_geometry import (
    MAX_LEAN_DEG,
    MAX_RECENTRE_M,
    MAX_SHIFT_M,
    MAX_SQUARE_DEG,
    grasp_pose_from_rect,
)
from executive.nodes.attempts import remember, tried_on
from executive.nodes.verify import box_iou
from executive.on_face import standing_on_face
from perception.duplicates import SAME_OBJECT_IOU
from perception.reasoning import GRASP_RANKS, select_grasp
from perception.types import GraspRect, StackGraph
from robot.gripper_geometry import KG2
from robot.types import Pose, RGBDFrame


class SelectGrasp(Node):
    ID = "SelectGrasp"
    DESCRIPTION = (
        "Choose the target's grasp: rectangles with K(o, g) = area(box ∩ g) / area(g) > min_overlap belong to the "
        "object, the one nearest the box centre wins (rank=centre, the paper's rule) or the best-scoring one "
        "(rank=score). Skips rectangles already tried on this frame. With exclusive, a rectangle that lies as much "
        "(or more) inside a smaller detection's box is left to that object."
    )
    PORTS = (
        InputPort("graph", StackGraph, description="detections"),
        InputPort("target", int, description="index of the target object"),
        InputPort("grasps", "GraspRects", description="detected grasp rectangles"),
        InputPort("frame", RGBDFrame, description="the frame the rectangles come from"),
        InputPort("min_overlap", float, default=0.5, description="K(o, g) threshold"),
        InputPort("rank", str, default="centre",
                  description="which rectangle first: centre (nearest the box centre) | score (best-scoring)"),
        InputPort(
            "exclusive",
            bool,
            default=False,
            description="skip rectangles that lie as much inside a smaller detection's box (not a near-duplicate)",
        ),
        InputPort(
            "duplicate_iou",
            float,
            default=SAME_OBJECT_IOU,
            description="exclusive only: detections whose box overlaps the target's by more IoU are the same object",
        ),
        OutputPort("grasp", GraspRect, description="the chosen rectangle"),
        InoutPort("tried", "any", default="{tried_grasps}", description="rectangles already tried on this frame"),
    )

    @classmethod
    def check_ports(cls, values: dict, children: int) -> list[str]:
        problems = []
        iou = values.get("duplicate_iou", SAME_OBJECT_IOU)
        if isinstance(iou, float) and not 0.0 < iou <= 1.0:
            problems.append(f"port 'duplicate_iou': expected a value in (0, 1], got {iou}")
        rank = values.get("rank", "centre")
        if isinstance(rank, str) and rank not in GRASP_RANKS:
            problems.append(f"port 'rank': expected one of {', '.join(GRASP_RANKS)}, got '{rank}'")
        return problems

    def update(self) -> Status:
        graph, target, grasps, frame = (self.get_input(n) for n in ("graph", "target", "grasps", "frame"))
        tried = tried_on(self.get_input("tried") if self.has_input("tried") else None, frame.stamp)
        box = graph.detections[target].box_xyxy
        rivals = self._rivals(graph, target) if self.get_input("exclusive") else []
        choice = select_grasp(
            box, grasps, self.get_input("min_overlap"), exclude=tuple(tried), rivals=[r.box_xyxy for r in rivals],
            rank=self.get_input("rank"),
        )
        reasons = {str(k): f"score {grasps[k].score:.2f}, {choice.distances[k]:.0f} px from the box centre"
                   for k in choice.ranked}
        reasons.update(
            {str(k): f"belongs to object {rivals[i].index} ({rivals[i].label})" for k, i in choice.claimed.items()}
        )
        self.context.events.emit(
            "decision",
            kind="grasp",
            rule=self.ID,
            target=target,
            chosen=choice.grasp,
            candidates=choice.ranked,
            scores={str(k): round(v, 3) for k, v in choice.overlaps.items() if v > 0},
            reasons=reasons,
            rect=None if choice.grasp is None else list(_rect(grasps[choice.grasp])),
        )
        if choice.grasp is None:
            left = f" ({len(choice.claimed)} belong to other objects)" if choice.claimed else ""
            self.feedback_message = f"no untried grasp on object {target}{left}"
            return Status.FAILURE
        self.set_output("grasp", grasps[choice.grasp])
        self.set_output(
            "tried", remember(self.get_input("tried") if self.has_input("tried") else None, frame.stamp, choice.grasp)
        )
        self.feedback_message = f"grasp {choice.grasp} of {len(choice.ranked)} on object {target}"
        return Status.SUCCESS

    def _rivals(self, graph: StackGraph, target: int) -> list[_Rival]:
        """The other detections that may claim a rectangle; a near-duplicate of the target (one object that
        GrRN reported twice) claims nothing from it."""
        box = graph.detections[target].box_xyxy
        limit = self.get_input("duplicate_iou")
        return [
            _Rival(i, d.label, d.box_xyxy)
            for i, d in enumerate(graph.detections)
            if i != target and box_iou(box, d.box_xyxy) <= limit
        ]


@dataclass(frozen=True)
class _Rival:
    index: int
    label: str
    box_xyxy: tuple[float, float, float, float]


def _rect(g: GraspRect) -> tuple[float, ...]:
    return (round(g.cx, 1), round(g.cy, 1), round(g.h, 1), round(g.w, 1), round(g.theta_deg, 1))


class ComputeGraspPose(Node):
    ID = "ComputeGraspPose"
    DESCRIPTION = (
        "Rectangle + depth + intrinsics + camera pose → a top-down grasp pose in the base frame, with the opening "
        "and a depth that keeps the fingers above whatever lies under them and the palm and wrist above whatever "
        "stands under the hand (shallow when the graph says the target rests on another object); with widen > 0 a "
        "rectangle too narrow for the object is widened until the pads clear it; with turns, when the rectangle "
        "still does not fit, closing axes turned by those angles about its centre are searched, each at the "
        "narrowest opening the depth image allows, skipping those askew to an elongated top face (the object would "
        "turn in the hand); with lean, a surface leaning along the closing axis is approached "
        "down its normal; with shifts, when nothing fits at the centre, the same search with the centre moved along "
        "the pads by those distances, on the same top face; with square, a closing axis a little off the sides of "
        "the box under the centre is first turned square to them; with recentre, a rectangle that closes across an "
        "elongated box (a book, a bar) more than that far from its middle is first tried moved along it to the "
        "middle; with clear_face > 0, FAILURE when something stands on the top face under the rectangle's centre "
        "(a patch of that many pixels more than 1 cm above it, inside its footprint seen from above) where no other "
        "detection's box lies: GrRN missed it, and at the test lift the hand would hide it from the camera. FAILURE "
        "when no grasp fits."
    )
    PORTS = (
        InputPort("grasp", GraspRect, description="the chosen rectangle"),
        InputPort("frame", RGBDFrame, description="the frame with the depth image"),
        InputPort("graph", StackGraph, default="{graph}", description="detections and relations (optional)"),
        InputPort("target", int, default="{target}", description="index of the target object (optional)"),
        InputPort(
            "support_threshold",
            float,
            default=0.5,
            description="P(target rests on j) above this: grasp shallow, so the pads close above what it rests on",
        ),
        InputPort(
            "widen",
            float,
            default=0.0,
            description="when the fingers would land on something, try openings up to this much wider (m)",
        ),
        InputPort(
            "turns",
            "list[float]",
            default="",
            description="when the rectangle does not fit, try closing axes turned by these angles (°, in [-90, 90])",
        ),
        InputPort(
            "lean",
            float,
            default=0.0,
            description="where the surface at the centre is flat and leans 20° or more along the closing axis, "
            "come down its normal with the closing axis raised, up to this many degrees; 0: always straight down",
        ),
        InputPort(
            "shifts",
            "list[float]",
            default="",
            description="when nothing fits at the centre, move it along the pads by these distances either way (m, "
            "in (0, 0.04]), staying on the top face, and search again",
        ),
        InputPort(
            "square",
            float,
            default=0.0,
            description="where the top face under the centre is a box's (a rectangle seen from above), turn a closing "
            "axis up to this many degrees off its sides square to them, so the pads close flat on two sides (°, in "
            "[0, 45]); 0: the rectangle's axis as it is",
        ),
        InputPort(
            "recentre",
            float,
            default=0.0,
            description="where the top face under the centre is an elongated box's and the rectangle closes across it "
            "more than this far from the face's middle along its length, try the centre moved onto the middle first "
            "(m, in [0, 0.05]); 0: the rectangle's centre as it is",
        ),
        InputPort(
            "defer_lean",
            bool,
            default=False,
            description="FAILURE instead of a leaning grasp (see lean), so that the tree can try the other candidates "
            "first and come back to this one in a later pass",
        ),
        InputPort(
            "clear_face",
            int,
            default=0,
            description="FAILURE when a patch of this many depth pixels stands more than 1 cm above the top face under "
            "the rectangle's centre, inside the face's footprint seen from above and in no other detection's box: "
            "something GrRN missed lies on the object, between the fingers (executive/on_face.py); 0: not checked",
        ),
        InputPort(
            "clear_face_except",
            "list[str]",
            default="duck",
            description="targets of these labels are not checked by clear_face: their own top stands above the face "
            "under the rectangle (a duck's head over its back)",
        ),
        OutputPort("grasp_pose", Pose, description="end-effector pose at the grasp"),
        OutputPort("opening", float, description="finger opening for the approach (m)", default="{opening}"),
    )

    @classmethod
    def check_ports(cls, values: dict, children: int) -> list[str]:
        problems = []
        widen = values.get("widen", 0.0)
        if isinstance(widen, float) and not 0.0 <= widen <= KG2.max_opening_m:
            problems.append(f"port 'widen': expected metres in [0, {KG2.max_opening_m}], got {widen}")
        turns = values.get("turns", [])
        if isinstance(turns, list) and any(not -90.0 <= t <= 90.0 for t in turns):
            problems.append(f"port 'turns': expected angles in [-90, 90] degrees, got {turns}")
        lean = values.get("lean", 0.0)
        if isinstance(lean, float) and not 0.0 <= lean <= MAX_LEAN_DEG:
            problems.append(f"port 'lean': expected degrees in [0, {MAX_LEAN_DEG:g}], got {lean}")
        square = values.get("square", 0.0)
        if isinstance(square, float) and not 0.0 <= square <= MAX_SQUARE_DEG:
            problems.append(f"port 'square': expected degrees in [0, {MAX_SQUARE_DEG:g}], got {square}")
        if values.get("defer_lean") is True and isinstance(lean, float) and lean <= 0.0:  # a blackboard lean may be > 0
            problems.append("port 'defer_lean': defers leaning grasps, which only lean > 0 makes")
        recentre = values.get("recentre", 0.0)
        if isinstance(recentre, float) and not 0.0 <= recentre <= MAX_RECENTRE_M:
            problems.append(f"port 'recentre': expected metres in [0, {MAX_RECENTRE_M:g}], got {recentre}")
        shifts = values.get("shifts", [])
        if isinstance(shifts, list) and any(not 0.0 < d <= MAX_SHIFT_M for d in shifts):
            problems.append(f"port 'shifts': expected metres in (0, {MAX_SHIFT_M:g}], got {shifts}")
        clear_face = values.get("clear_face", 0)
        if isinstance(clear_face, int) and clear_face < 0:
            problems.append(f"port 'clear_face': expected a pixel count ≥ 0 (0: not checked), got {clear_face}")
        return problems

    def _rests_on_something(self) -> bool:
        if not (self.has_input("graph") and self.has_input("target")):
            return False
        graph, target = self.get_input("graph"), self.get_input("target")
        row = graph.adjacency[target] if 0 <= target < len(graph.detections) else []
        return any(p > self.get_input("support_threshold") for j, p in enumerate(row) if j != target)

    def _lying_on_face(self, rect: GraspRect, frame: RGBDFrame) -> str | None:
        """Why the rectangle is refused under clear_face, or None: a patch stands on the face under its centre where
        no other detection's box lies (GrRN saw nothing there), on a target not labelled one of clear_face_except."""
        clear_face = self.get_input("clear_face")
        if clear_face <= 0:
            return None
        graph = self.get_input("graph") if self.has_input("graph") else None
        target = self.get_input("target") if self.has_input("target") else None
        known = graph is not None and target is not None and 0 <= target < len(graph.detections)
        if known and graph.detections[target].label in self.get_input("clear_face_except"):
            return None
        on = standing_on_face(frame, rect.cx, rect.cy)
        if on is None or on.patch_pixels < clear_face:
            return None
        u, v = on.patch_center_uv
        others = [d.box_xyxy for k, d in enumerate(graph.detections) if k != target] if known else []
        if any(x1 <= u <= x2 and y1 <= v <= y2 for x1, y1, x2, y2 in others):
            return None  # a detected object stands there: GrRN's relations and the rise rule decide about it
        return (f"{on.patch_pixels} px around {on.patch_center_uv} stand up to {on.height_m * 1000:.0f} mm above the "
                "top face under the rectangle, where nothing else was detected: something lies on it (clear_face)")

    def update(self) -> Status:
        rect, frame = self.get_input("grasp"), self.get_input("frame")
        lying_on = self._lying_on_face(rect, frame)
        if lying_on:
            self.feedback_message = lying_on
            return Status.FAILURE
        shallow = self._rests_on_something()
        g = grasp_pose_from_rect(
            rect,
            frame,
            shallow=shallow,
            widen_m=self.get_input("widen"),
            turns_deg=tuple(self.get_input("turns")),
            lean_max_deg=self.get_input("lean"),
            shifts_m=tuple(self.get_input("shifts")),
            square_deg=self.get_input("square"),
            recentre_m=self.get_input("recentre"),
        )
        if not g.ok:
            self.feedback_message = g.reason
            return Status.FAILURE
        if g.lean_deg is not None and self.get_input("defer_lean"):
            self.feedback_message = f"a leaning grasp ({g.reason}), left for a later pass (defer_lean)"
            return Status.FAILURE
        self.set_output("grasp_pose", g.pose)
        self.set_output("opening", g.opening_m)
        # The kind of grasp travels with the pick into the run's records, so a benchmark can tell which
        # kinds disturb the pile.
        self.context.events.emit(
            "grasp_pose",
            shallow=shallow,
            widened=g.widened,
            turned=g.turned_deg is not None,
            turned_deg=g.turned_deg,
            lean_deg=g.lean_deg,
            shifted_m=g.shifted_m,
            squared_deg=g.squared_deg,
            recentred_m=g.recentred_m,
            opening_m=g.opening_m,
            node=self.name,
        )
        self.feedback_message = (
            f"grasp at ({g.center[0]:.3f}, {g.center[1]:.3f}, {g.center[2]:.3f}) yaw {g.yaw_rad:.2f}"
            + (" (shallow: the target rests on another object)" if shallow else "")
            + ("" if g.reason == "ok" else f"; {g.reason}")
        )
        return Status.SUCCESS
