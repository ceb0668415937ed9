"""Target selection: the paper's secure rule (SelectTarget) and two baselines (SelectTopmost, SelectRandom)."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from executive.bt import InoutPort, InputPort, Node, OutputPort
from executive.depth_points import camera_points_grid, to_base
from executive.nodes.attempts import remember, tried_on
from executive.nodes.verify import SET_BACK_PORT, box_iou, set_back_entries
from perception.duplicates import SAME_OBJECT_IOU
from perception.reasoning import select_secure_target
from perception.types import StackGraph
from robot.types import RGBDFrame

SET_BACK_REASON = "set back: a test lift raised what rests on it"
TARGET_PORTS = (
    OutputPort("target", int, description="index of the chosen object in graph.detections"),
    InoutPort(
        "tried",
        "any",
        description="objects already tried on this frame (kept by the node's caller)",
        default="{tried_targets}",
    ),
)


class _SelectBase(Node):
    def _finish(self, frame: RGBDFrame, graph: StackGraph, target: int | None, decision: dict) -> Status:
        decision.update(kind="target", rule=self.ID, chosen=target, objects=[d.label for d in graph.detections])
        self.context.events.emit("decision", **decision)
        self.set_output("decision", decision)
        if target is None:
            self.feedback_message = "no candidate left"
            return Status.FAILURE
        self.set_output("target", int(target))
        self.set_output(
            "tried", remember(self.get_input("tried") if self.has_input("tried") else None, frame.stamp, int(target))
        )
        d = graph.detections[target]
        self.feedback_message = f"target {target} ({d.label})"
        return Status.SUCCESS

    def _tried(self, frame: RGBDFrame) -> tuple[int, ...]:
        return tuple(tried_on(self.get_input("tried") if self.has_input("tried") else None, frame.stamp))

    def _set_back_value(self):
        return self.get_input("set_back") if self.has_input("set_back") else None

    def _set_back(self, graph: StackGraph) -> list[int]:
        return set_back_detections(graph, self._set_back_value())


class SelectTarget(_SelectBase):
    ID = "SelectTarget"
    DESCRIPTION = (
        "Choose an object nothing rests on (paper §3.1): edges decided by P(i→j) > edge_threshold and > P(j→i); "
        "rule=power ranks the tops of the longest chains first (adjacency powers), rule=uncovered any uncovered "
        "object; an object is covered when any P(k→i) > cover_threshold. Ties among candidates go to the higher "
        "detection score (prefer=score) or to the object whose top is highest in the depth image (prefer=height). "
        "With rise > 0 (and prefer=height), an object under a detection that overlaps its box and stands more "
        "than rise higher in the depth image counts as covered too. Skips objects tried on this frame, and "
        "objects set back after a test lift (the detection that overlaps a set_back box most, by IoU > 0.5, and its "
        "copies: detections overlapping that one by IoU > 0.7); the "
        "detection under the centre of what rose at that test lift counts as resting on the set-back object, "
        "whatever the network says of the pair. With deadlock=highest, when every object counts as covered (the "
        "relations contradict each other: some object of a real pile has nothing on it), the highest object not "
        "tried or set back is taken, for trees whose picks start with a test lift; with after_set_back=highest as "
        "well, also when the only objects nothing rests on are set back (no other may go, and the scene stands "
        "still, so waiting changes nothing); with after_no_plan=highest, also when every object nothing rests on was "
        "tried on this frame (in the trees: none of its grasps planned) or set back, and at least one was tried "
        "(a last pass, after every grasp search: GrRN's relations likely hide what is free). Objects detected "
        "below min_score are never taken but still cover the others, except as that highest object. With own_top, "
        "an object's top leaves out the pixels inside smaller detections' boxes (what may stand on it)."
    )
    PORTS = (
        InputPort("graph", StackGraph, description="detections and adjacency probabilities"),
        InputPort("frame", RGBDFrame, description="the frame the graph comes from"),
        InputPort("edge_threshold", float, default=0.5, description="probability above which an edge exists"),
        InputPort("cover_threshold", float, default=0.5, description="max P(k→i) for object i to count as uncovered"),
        InputPort("rule", str, default="power", description="power | uncovered"),
        InputPort(
            "prefer", str, default="score", description="tie-break among candidates: score | height (depth image)"
        ),
        InputPort(
            "rise",
            float,
            default=0.0,
            description="covered also when an overlapping detection's top is this much higher (m, depth; 0: off)",
        ),
        InputPort(
            "own_top",
            bool,
            default=False,
            description="with prefer=height, measure each object's top without the pixels inside smaller "
            "detections' boxes (what may stand on it)",
        ),
        InputPort(
            "min_score",
            float,
            default=0.0,
            description="never take an object detected below this score; it still covers the others (the faint "
            "detections DetectStack keeps on top of an object)",
        ),
        InputPort(
            "deadlock",
            str,
            default="fail",
            description="fail | highest: when every object counts as covered, FAILURE, or the highest object "
            "(needs prefer=height; for trees with a test lift, which sets it back if anything rises with it)",
        ),
        InputPort(
            "after_set_back",
            str,
            default="wait",
            description="wait | highest: when every object nothing rests on has been set back, FAILURE (wait for "
            "another to go), or the highest other object as deadlock=highest takes it (needs deadlock=highest)",
        ),
        InputPort(
            "after_no_plan",
            str,
            default="wait",
            description="wait | highest: when every object nothing rests on was tried on this frame (none of its "
            "grasps planned) or set back, FAILURE (the next round looks again), or the highest other object as "
            "deadlock=highest takes it (needs deadlock=highest; for a last pass after the grasp search)",
        ),
        *TARGET_PORTS,
        OutputPort("decision", "any", description="candidates, scores and reasons", default="{target_decision}"),
        SET_BACK_PORT,
    )

    @classmethod
    def check_ports(cls, values: dict, children: int) -> list[str]:
        problems = []
        rise = values.get("rise", 0.0)
        if isinstance(rise, float) and not 0.0 <= rise <= 0.5:
            problems.append(f"port 'rise': expected metres in [0, 0.5], got {rise}")
        if isinstance(rise, float) and rise > 0 and values.get("prefer", "score") != "height":
            problems.append("port 'rise': needs prefer=\"height\" (the tops come from the depth image)")
        rule, prefer = values.get("rule", "power"), values.get("prefer", "score")
        if isinstance(rule, str) and rule not in ("power", "uncovered"):
            problems.append(f"port 'rule': expected power or uncovered, got '{rule}'")
        if isinstance(prefer, str) and prefer not in ("score", "height"):
            problems.append(f"port 'prefer': expected score or height, got '{prefer}'")
        deadlock = values.get("deadlock", "fail")
        if isinstance(deadlock, str) and deadlock not in ("fail", "highest"):
            problems.append(f"port 'deadlock': expected fail or highest, got '{deadlock}'")
        if values.get("own_top") is True and values.get("prefer", "score") != "height":
            problems.append("port 'own_top': needs prefer=\"height\" (the tops come from the depth image)")
        min_score = values.get("min_score", 0.0)
        if isinstance(min_score, float) and not 0.0 <= min_score <= 1.0:
            problems.append(f"port 'min_score': expected a score in [0, 1], got {min_score}")
        if deadlock == "highest" and isinstance(prefer, str) and prefer != "height":
            problems.append("port 'deadlock': highest needs prefer=\"height\" (the tops come from the depth image)")
        after_set_back = values.get("after_set_back", "wait")
        if isinstance(after_set_back, str) and after_set_back not in ("wait", "highest"):
            problems.append(f"port 'after_set_back': expected wait or highest, got '{after_set_back}'")
        if after_set_back == "highest" and deadlock != "highest":
            problems.append("port 'after_set_back': highest needs deadlock=\"highest\"")
        after_no_plan = values.get("after_no_plan", "wait")
        if isinstance(after_no_plan, str) and after_no_plan not in ("wait", "highest"):
            problems.append(f"port 'after_no_plan': expected wait or highest, got '{after_no_plan}'")
        if after_no_plan == "highest" and deadlock != "highest":
            problems.append("port 'after_no_plan': highest needs deadlock=\"highest\"")
        return problems

    def update(self) -> Status:
        graph, frame = self.get_input("graph"), self.get_input("frame")
        set_back = self._set_back(graph)
        tried = self._tried(frame)
        heights = (object_heights(frame, graph, self.get_input("own_top"))
                   if self.get_input("prefer") == "height" else None)
        min_score = self.get_input("min_score")
        faint = tuple(i for i, d in enumerate(graph.detections) if d.score < min_score)
        excluded = tuple(sorted(set(tried) | set(set_back) | set(faint)))
        rests_on = risers(graph, self._set_back_value())

        def choose(exclude: tuple[int, ...]):
            return select_secure_target(
                graph.detections,
                graph.adjacency,
                edge_threshold=self.get_input("edge_threshold"),
                cover_threshold=self.get_input("cover_threshold"),
                rule=self.get_input("rule"),
                exclude=exclude,
                heights=heights,
                rise_m=self.get_input("rise"),
                rests_on=rests_on,
            )

        choice = choose(excluded)
        reasons = {str(k): v for k, v in choice.reasons.items()}
        for i in set_back:
            if i not in tried:
                reasons[str(i)] = SET_BACK_REASON
        for i in faint:
            reasons[str(i)] = f"detected at {graph.detections[i].score:.2f}, below min_score: covers, never taken"
        target, candidates = choice.target, choice.candidates
        if target is None and self.get_input("deadlock") == "highest" and heights is not None:
            # The faint objects may go now: what stands highest is the likeliest to have nothing on it.
            left = [i for i in range(len(graph.detections)) if i not in tried and i not in set_back]
            # Only a contradiction, not objects that were uncovered but tried or set back: those wait. With
            # after_set_back=highest, uncovered objects that are all set back are a contradiction too: the test lift
            # felt something on each, and the network says everything else is covered; nothing will change by waiting.
            # With after_no_plan=highest, so are free objects none of whose grasps planned (pile 3,300,922: GrRN
            # saw a mug lying on its two neighbours, which stood free beside it, and the mug's every grasp put the
            # fingers on them; the next rounds saw the same).
            free = choose(faint).candidates if left else []
            stalled = self.get_input("after_set_back") == "highest" and bool(free) and set(free) <= set(set_back)
            unplanned = (self.get_input("after_no_plan") == "highest" and bool(set(free) & set(tried))
                         and set(free) <= set(tried) | set(set_back))
            if left and (not free or stalled or unplanned):
                target = max(left, key=lambda i: (heights[i], -i))
                candidates = [target]
                why = (f"every object nothing rests on was set back ({sorted(free)})" if stalled
                       else f"no grasp planned on any object nothing rests on ({sorted(free)})" if unplanned
                       else "every object counts as covered")
                reasons[str(target)] += (f"; {why} (the relations contradict each other): "
                                         f"the highest, top at z={heights[target]:.3f} m, with the test lift")
        decision = {
            "candidates": candidates,
            "scores": {str(k): v for k, v in choice.scores.items()},
            "reasons": reasons,
        }
        return self._finish(frame, graph, target, decision)


def set_back_detections(graph: StackGraph, set_back, iou: float = 0.5) -> list[int]:
    """Indices of the set-back objects' detections: for each set-back box, the detection that overlaps it most
    (by more than iou) and the detections that overlap that one by more than SAME_OBJECT_IOU (its copies)."""
    return sorted({i for entry in set_back_entries(set_back) for i in _detections_at(graph, entry["box"], iou)})


def risers(graph: StackGraph, set_back, iou: float = 0.5) -> tuple[tuple[int, int], ...]:
    """(upper, lower) pairs a test lift showed: lower is the set-back detection, upper the smallest other
    detection whose box holds the centre of the patch that rose with it. The patch lies outside lower's box
    (the check leaves that out), so it is the part of upper that stuck out."""
    pairs = []
    for entry in set_back_entries(set_back):
        if entry.get("riser_uv") is None:
            continue
        u, v = entry["riser_uv"]
        lower = _detections_at(graph, entry["box"], iou)
        holding = [
            i for i, d in enumerate(graph.detections)
            if i not in lower and d.box_xyxy[0] <= u <= d.box_xyxy[2] and d.box_xyxy[1] <= v <= d.box_xyxy[3]
        ]
        if lower and holding:
            upper = min(holding, key=lambda i: graph.detections[i].area)
            pairs += [(upper, k) for k in lower]
    return tuple(pairs)


def _detections_at(graph: StackGraph, box: tuple, iou: float) -> list[int]:
    """The object a set-back box stands for: its best-overlapping detection (IoU > iou) and that one's copies.
    Not every detection over iou: another object's box can hold most of the set-back one's (on pile 3,300,029,
    twenty-eighth session, a bar's box overlapped the set-back duck's by IoU 0.54; the bar was left out with it,
    and nothing else was free)."""
    overlaps = [box_iou(d.box_xyxy, box) for d in graph.detections]
    if not overlaps or max(overlaps) <= iou:
        return []
    best = int(np.argmax(overlaps))
    same = graph.detections[best].box_xyxy
    return [i for i, d in enumerate(graph.detections)
            if i == best or (overlaps[i] > iou and box_iou(d.box_xyxy, same) > SAME_OBJECT_IOU)]


def object_heights(frame: RGBDFrame, graph: StackGraph, own_top: bool = False) -> list[float]:
    """Highest point (base z, 95th percentile) of the depth inside the central half of each box. With own_top,
    the pixels inside smaller detections' boxes are left out, and where that leaves nothing of the central half,
    the rest of the whole box counts (the central half as it is where nothing is left of that either): a small
    object standing on the middle of a larger one fills the larger one's central half, whose top would otherwise
    be the small object's."""
    boxes = [d.box_xyxy for d in graph.detections]
    areas = [max(0.0, x2 - x1) * max(0.0, y2 - y1) for x1, y1, x2, y2 in boxes]
    heights = []
    for i, (x1, y1, x2, y2) in enumerate(boxes):
        cx, cy, hw, hh = (x1 + x2) / 2, (y1 + y2) / 2, (x2 - x1) / 4, (y2 - y1) / 4
        central = (int(max(0, cx - hw)), int(max(0, cy - hh)), int(cx + hw + 1), int(cy + hh + 1))
        tries = [(central, [])]
        if own_top:
            smaller = [b for j, b in enumerate(boxes) if j != i and areas[j] < areas[i]]
            whole = (int(max(0, x1)), int(max(0, y1)), int(x2 + 1), int(y2 + 1))
            tries = [(central, smaller), (whole, smaller), *tries]
        for window, left_out in tries:
            cam, valid = _window_points(frame, window, left_out)
            if valid.any():
                break
        heights.append(float(np.percentile(to_base(frame, cam[valid])[:, 2], 95)) if valid.any() else float("-inf"))
    return heights


def _window_points(frame: RGBDFrame, window: tuple[int, int, int, int], left_out: list[tuple]):
    """The window's camera-frame points and which to use: those with a depth reading outside every box left out."""
    cam, valid, (u0, v0) = camera_points_grid(frame, window=window)
    if left_out:
        v, u = np.mgrid[v0 : v0 + valid.shape[0], u0 : u0 + valid.shape[1]]
        for a1, b1, a2, b2 in left_out:
            valid &= ~((u >= a1) & (u <= a2) & (v >= b1) & (v <= b2))
    return cam, valid


class SelectTopmost(_SelectBase):
    ID = "SelectTopmost"
    DESCRIPTION = (
        "Baseline without GrRN's relations: choose the object whose top is highest, measured in the depth image. "
        "Skips objects tried on this frame and objects set back after a test lift."
    )
    PORTS = (
        InputPort("graph", StackGraph, description="detections (the adjacency is ignored)"),
        InputPort("frame", RGBDFrame, description="the frame with the depth image"),
        *TARGET_PORTS,
        OutputPort("decision", "any", description="candidates, heights and reasons", default="{target_decision}"),
        SET_BACK_PORT,
    )

    def update(self) -> Status:
        graph, frame = self.get_input("graph"), self.get_input("frame")
        tried, set_back = self._tried(frame), self._set_back(graph)
        heights = object_heights(frame, graph)
        left = [i for i in range(len(heights)) if i not in tried and i not in set_back]
        ranked = sorted(left, key=lambda i: (-heights[i], i))
        reasons = {}
        for i in range(len(heights)):
            reasons[str(i)] = (
                "tried already" if i in tried
                else SET_BACK_REASON if i in set_back
                else f"top at z={heights[i]:.3f} m"
            )
        decision = {"candidates": ranked, "scores": {str(i): h for i, h in enumerate(heights)}, "reasons": reasons}
        return self._finish(frame, graph, ranked[0] if ranked else None, decision)


class SelectRandom(_SelectBase):
    ID = "SelectRandom"
    DESCRIPTION = "Baseline: choose any detected object at random (seeded by the port and the frame time)."
    PORTS = (
        InputPort("graph", StackGraph, description="detections"),
        InputPort("frame", RGBDFrame, description="the frame the graph comes from"),
        InputPort("seed", int, default=0, description="random seed"),
        *TARGET_PORTS,
        OutputPort("decision", "any", description="candidates and reasons", default="{target_decision}"),
    )

    def update(self) -> Status:
        graph, frame = self.get_input("graph"), self.get_input("frame")
        tried = self._tried(frame)
        left = [i for i in range(len(graph.detections)) if i not in tried]
        # Seeded by the port and the frame's time: the same run makes the same choices, and replay too.
        rng = np.random.default_rng([self.get_input("seed"), int(round(frame.stamp * 1000))])
        target = int(rng.choice(left)) if left else None
        decision = {"candidates": left, "scores": {}, "reasons": {str(i): "random" for i in left}}
        return self._finish(frame, graph, target, decision)
