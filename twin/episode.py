"""One seeded unstacking episode in the twin: the pile, the arm at its observe pose, the backend,
and the ground truth the oracle tree and the scoring use (never the learned policy).

Safety scoring: a pick is *insecure* when, while it lasts, any other object moves more than 2 cm or
tips over by more than 20° (`PickMonitor`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pybullet as pb

from perception.types import Detection, GraspRect, StackGraph
from twin.backend import OBSERVE_Q, TwinBackend
from twin.camera import CameraModel, Lighting
from twin.grasp_seeds import seed_rect
from twin.grasps import grasps_for_object, visible_at_center
from twin.ground_truth import masks_and_boxes, support_adjacency
from twin.randomize import load_textures
from twin.scene import MIN_VISIBLE_PIXELS, PileConfig, build_pile
from twin.world import PILE_CENTER, World, WorldObject

INSECURE_MOVE_M = 0.02
INSECURE_TILT_RAD = np.deg2rad(20.0)
LEFT_PLACES = ("pile", "hand", "table", "floor")  # where an object not in the tray can be (objects_left)


def tilt_between(q0: np.ndarray, q1: np.ndarray) -> float:
    """Angle between the body z axes of two orientations (how far an object tipped)."""
    z0 = np.asarray(pb.getMatrixFromQuaternion(list(q0))).reshape(3, 3)[:, 2]
    z1 = np.asarray(pb.getMatrixFromQuaternion(list(q1))).reshape(3, 3)[:, 2]
    return float(np.arccos(np.clip(z0 @ z1, -1.0, 1.0)))


def disturbed_too_much(move_m: float, tilt_rad: float) -> bool:
    """The insecure-pick rule for one object: moved more than 2 cm or tipped more than 20°."""
    return move_m > INSECURE_MOVE_M or tilt_rad > INSECURE_TILT_RAD


def carried_farthest(pinched: list[int], moves: dict[int, tuple[float, float]]) -> int:
    """Of the objects pinched during a pick, the one that moved farthest (the one the hand
    carried away); moves within a millimetre of each other go to the lowest index (a grasp that
    carried nothing away)."""
    farthest = max(moves.get(i, (0.0, 0.0))[0] for i in pinched)
    return min(i for i in pinched if moves.get(i, (0.0, 0.0))[0] >= farthest - 1e-3)


@dataclass
class PickRecord:
    target_index: int | None
    disturbed: dict[int, tuple[float, float]] = field(default_factory=dict)  # index → (move m, tilt rad)
    # Ground truth when the pick began (the arm set off for the pre-grasp): the objects resting on the one
    # the fingers pinched. Not empty means the policy picked a covered object (a perception or choice
    # mistake), as opposed to a free object whose removal or approach disturbed a neighbour.
    resting_on_picked: list[int] = field(default_factory=list)
    picked_label: str | None = None
    # index → the phase (the tree's running leaf) at the first observation that found the object past the
    # rule: which step of the pick disturbed it (the touch, the grip, the lift, a set-back …).
    crossed_during: dict[int, str] = field(default_factory=dict)

    @property
    def insecure(self) -> bool:
        return any(disturbed_too_much(m, t) for m, t in self.disturbed.values())


class PickMonitor:
    """Watches every pile object but the picked one from the start of a pick to its end.

    The picked object is the one pinched between both fingers while the hand is commanded shut. When the
    fingers pinch two during the pick (pads that close on a book also touch the plate it lies on), it is
    the one the hand carried farthest by the end of the pick: the other stays watched, and makes the pick
    insecure only if it moved too. An object the open fingers merely bump (or fling away) on the way
    down stays watched, and so does a second object lifted along with the first: both make the pick
    insecure.
    """

    def __init__(
        self,
        world: World,
        pile_objects,
        finger_links: tuple[int, ...] = (),
        hand_shut: Callable[[], bool] = lambda: True,
    ) -> None:
        self.world = world
        self.pile_objects = pile_objects
        self.finger_links = finger_links
        self.hand_shut = hand_shut
        self._pinched: list[int] = []  # every object pinched at some moment while the hand was shut
        self._start: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._resting_on: dict[int, list[int]] = {}  # object index → indices resting on it, at begin
        self._record: PickRecord | None = None

    @property
    def active(self) -> bool:
        return self._record is not None

    def begin(self, target_index: int | None = None) -> None:
        """Start watching; the picked object is recognised as the one the closing fingers pinch."""
        self._record = PickRecord(target_index)
        self._pinched = []
        # Only the pile is watched: objects in (or dropped near) the tray are done with.
        pile = list(self.pile_objects())
        self._start = {o.index: self.world.pose(o.body) for o in pile}
        adjacency = support_adjacency(self.world.client, [o.body for o in pile]) if pile else np.zeros((0, 0))
        self._resting_on = {
            lower.index: [pile[i].index for i in np.nonzero(adjacency[:, j])[0]] for j, lower in enumerate(pile)
        }

    def _fingers_touching(self, body: int) -> int:
        kw = {"physicsClientId": self.world.client}
        return sum(bool(pb.getContactPoints(self.world.arm, body, linkIndexA=link, **kw)) for link in self.finger_links)

    def observe(self, phase: str = "") -> None:
        """Compare every watched object with its pose when the pick began; phase (the tree's running leaf)
        is remembered for each object the first time it is past the rule."""
        if self._record is None:
            return
        if self.hand_shut():
            self._pinched += [
                o.index
                for o in self.world.objects
                if o.index in self._start
                and o.index not in self._pinched
                and self._fingers_touching(o.body) == len(self.finger_links)
            ]
        for o in self.world.objects:
            if o.index not in self._start:
                continue
            p0, q0 = self._start[o.index]
            p, q = self.world.pose(o.body)
            move, tilt = float(np.linalg.norm(p - p0)), tilt_between(q0, q)
            old = self._record.disturbed.get(o.index, (0.0, 0.0))
            self._record.disturbed[o.index] = (max(old[0], move), max(old[1], tilt))
            if disturbed_too_much(move, tilt):
                self._record.crossed_during.setdefault(o.index, phase)

    def end(self, phase: str = "") -> PickRecord | None:
        self.observe(phase)
        record, self._record = self._record, None
        if record is not None and self._pinched:
            picked = carried_farthest(self._pinched, record.disturbed)
            record.disturbed.pop(picked, None)
            record.crossed_during.pop(picked, None)
            record.target_index = picked
            record.resting_on_picked = list(self._resting_on.get(picked, []))
            record.picked_label = next(o.spec.category for o in self.world.objects if o.index == picked)
        return record


class TwinEpisode:
    """A world with a seeded pile and the arm ready, its backend, and its ground truth."""

    def __init__(
        self,
        seed: int,
        objects: tuple[int, int] = (3, 5),
        gui: bool = False,
        split: str = "iw-test",
        camera: CameraModel | None = None,
    ) -> None:
        self.seed = seed
        self.world = World(gui=gui, with_arm=True)
        textures = load_textures(self.world.client)
        base_camera = camera or CameraModel()
        self.backend = TwinBackend(self.world, base_camera, Lighting(), seed)
        # The arm holds its observe pose (motors on) while the pile is dropped and settles.
        self.backend.arm.reset(OBSERVE_Q)
        self.backend.gripper.open()
        self.pile = build_pile(self.world, seed, PileConfig(objects=objects, split=split), textures, base_camera)
        self.backend.camera.model = self.pile.appearance.camera
        self.backend.camera.lighting = self.pile.appearance.lighting
        self.world.let_resting_objects_sleep()  # no solver drift while the robot works elsewhere
        self.backend.clock.advance(0.25)
        self.initial_objects = len(self.world.objects)
        gripper = self.backend.gripper
        self.monitor = PickMonitor(
            self.world, self.pile_objects, tuple(gripper.joints), hand_shut=lambda: gripper.commanded_shut
        )
        self._rng = np.random.default_rng(seed + 17)

    # -- ground truth -------------------------------------------------------------------------
    def pile_objects(self) -> list[WorldObject]:
        """Objects still on the table in the pile area (not in the tray, not fallen off)."""
        out = []
        for o in self.world.objects:
            p, _ = self.world.pose(o.body)
            if self.world.in_tray(o.body) or p[2] < -0.05:
                continue
            if np.linalg.norm(p[:2] - PILE_CENTER[:2]) < 0.35:
                out.append(o)
        return out

    def removed_count(self) -> int:
        return sum(self.world.in_tray(o.body) for o in self.world.objects)

    def objects_left(self) -> dict[str, int]:
        """Where the objects not in the tray are: {"pile": …, "hand": …, "table": …, "floor": …}. "hand":
        touching the arm (hanging on a finger after the hand opened); "pile": in the pile area the camera
        watches; "table": elsewhere on the table (dropped on the way, knocked out of the pile area); "floor":
        fallen off the table. A run can end SUCCESS with objects on the hand or the table: the camera sees
        only the pile area."""
        left = dict.fromkeys(LEFT_PLACES, 0)
        in_pile = {o.body for o in self.pile_objects()}
        fallen = {o.body for o in self.fallen_off()}
        for o in self.world.objects:
            if self.world.in_tray(o.body):
                continue
            if o.body in fallen:
                place = "floor"
            elif pb.getContactPoints(bodyA=self.world.arm, bodyB=o.body, physicsClientId=self.world.client):
                place = "hand"
            else:
                place = "pile" if o.body in in_pile else "table"
            left[place] += 1
        return left

    def fallen_off(self) -> list[WorldObject]:
        return [o for o in self.world.objects if self.world.pose(o.body)[0][2] < -0.05]

    def cleared(self) -> bool:
        """Every object of the pile is in the tray (none left on the table, none dropped elsewhere)."""
        return self.removed_count() == len(self.world.objects)

    def ground_truth_stack(self, segmentation: np.ndarray) -> tuple[StackGraph, list[int]]:
        """Detections from the segmentation of the last frame and contact adjacency; also the object
        index of each detection."""
        objs = self.pile_objects()
        _, boxes, counts = masks_and_boxes(segmentation, [o.body for o in objs])
        keep = [k for k, c in enumerate(counts) if c >= MIN_VISIBLE_PIXELS]
        # Contacts are those of the last physics step (the clock's); stepping here would move time.
        adj = support_adjacency(self.world.client, [objs[k].body for k in keep])
        dets = [Detection(tuple(boxes[k]), objs[k].spec.category, 1.0, object_id=n) for n, k in enumerate(keep)]
        return StackGraph(dets, adj.astype(float)), [objs[k].index for k in keep]

    def ground_truth_grasps(
        self, uncovered_only: bool = False, max_lean_rad: float = 0.0, seeds: bool = False
    ) -> list[GraspRect]:
        """Geometric grasps of every pile object whose centre the last frame shows on that object; with
        uncovered_only, only of the objects nothing rests on (a perfect detector of secure grasps); with
        max_lean_rad, also across the faces of boxes leaning up to that much (see twin.grasps); with seeds,
        a seed rectangle (twin.grasp_seeds) for each of those objects that gets no grasp."""
        rects: list[GraspRect] = []
        camera = self.backend.camera.model
        seg = self.backend.camera.last_segmentation
        objects = self.pile_objects()
        if uncovered_only and objects:
            covered = support_adjacency(self.world.client, [o.body for o in objects]).any(axis=0)
            objects = [o for o, c in zip(objects, covered, strict=True) if not c]
        for o in objects:
            own = [
                c.rect
                for c in grasps_for_object(
                    self.world.client, o.body, o.spec.shape, camera, self.world.table, self._rng,
                    max_lean_rad=max_lean_rad,
                )
                if seg is None or visible_at_center(c.rect, seg, o.body)
            ]
            seed = seed_rect(seg == o.body) if seeds and not own and seg is not None else None
            rects += own + ([seed] if seed is not None else [])
        return rects

    def object_states(self) -> list[dict]:
        """Every object's pose, shape and size, for the log's 3-D scene (foxglove.SceneUpdate)."""
        out = []
        for o in self.world.objects:
            p, q = self.world.pose(o.body)
            kind = o.spec.shape.kind
            shape = {"box": "box", "sphere": "sphere", "mesh": "box"}.get(kind, "cylinder")
            out.append(
                {
                    "id": f"object-{o.index}",
                    "label": f"{o.index} {o.spec.category}",
                    "shape": shape,
                    "size": [float(2 * x) for x in o.spec.shape.obb_half_extents()],
                    "position": [float(x) for x in p],
                    "orientation": [float(x) for x in q],
                    "color": [float(c) for c in o.spec.rgba],
                }
            )
        return out

    def close(self) -> None:
        self.world.close()
