"""Seeded stacked piles: objects dropped onto the table and onto each other, left to settle, so real
stacks form under real physics. The same seed gives the same pile (and the same labels).

Splits: `train` and `iw-test` draw shape instances from `TRAIN_INSTANCES`, `ow-test` only from
`OW_TEST_INSTANCES`, so the object-wise test holds shapes never used in training.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as pb

from perception.dataset.labels import ObjectLabel, SceneLabel
from twin.camera import CameraModel, Render, render
from twin.grasps import GraspCandidate, grasps_for_object, visible_at_center
from twin.ground_truth import masks_and_boxes, support_adjacency
from twin.objects import CATEGORIES, OW_TEST_INSTANCES, TRAIN_INSTANCES, ObjectSpec, instance_shape
from twin.randomize import Appearance, apply_table, draw_appearance, random_rgba
from twin.world import PILE_CENTER, PILE_RADIUS, World, WorldObject

SPLITS = ("train", "iw-test", "ow-test")
MAX_OBJECTS = 10
STACK_PROBABILITY = 0.75  # chance that a new object is dropped onto an existing one
MIN_VISIBLE_PIXELS = 40  # smaller than this, an object is not labelled (it cannot be seen)


@dataclass
class PileConfig:
    objects: tuple[int, int] = (2, 5)
    split: str = "train"
    categories: tuple[str, ...] = tuple(CATEGORIES)
    randomize: bool = True

    def validate(self) -> None:
        lo, hi = self.objects
        if lo < 1:
            raise ValueError(f"objects: MIN must be at least 1, got {lo}")
        if lo > hi:
            raise ValueError(f"objects: MIN ({lo}) is greater than MAX ({hi})")
        if hi > MAX_OBJECTS:
            raise ValueError(f"objects: MAX must be at most {MAX_OBJECTS}, got {hi}")
        if self.split not in SPLITS:
            raise ValueError(f"split: expected one of {', '.join(SPLITS)}, got {self.split!r}")
        for c in self.categories:
            if c not in CATEGORIES:
                raise ValueError(f"category: unknown {c!r}; expected one of {', '.join(CATEGORIES)}")


@dataclass
class Pile:
    seed: int
    objects: list[WorldObject]
    appearance: Appearance
    settle_s: float = 0.0
    extra: dict = field(default_factory=dict)


def _orientation(rng: np.random.Generator, category: str) -> np.ndarray:
    yaw = rng.uniform(-np.pi, np.pi)
    roll = pitch = 0.0
    if category in ("can", "cup") and rng.random() < 0.3:
        roll = np.pi / 2  # lying on its side
    elif category == "duck":
        pass
    else:
        roll, pitch = rng.normal(0, 0.05, 2)
    return np.asarray(pb.getQuaternionFromEuler([roll, pitch, yaw]))


def _top_z(world: World, obj: WorldObject) -> float:
    lo, hi = pb.getAABB(obj.body, physicsClientId=world.client)
    return float(hi[2])


def _in_pile_area(world: World, obj: WorldObject) -> bool:
    p, _ = world.pose(obj.body)
    return bool(np.linalg.norm(p[:2] - PILE_CENTER[:2]) < PILE_RADIUS + 0.08 and p[2] > -0.01)


def build_pile(world: World, seed: int, config: PileConfig, textures: list[int], base_camera: CameraModel) -> Pile:
    """Drop a seeded pile into an empty world and let it settle."""
    config.validate()
    rng = np.random.default_rng(seed)
    appearance = draw_appearance(rng, base_camera, textures, config.randomize)
    apply_table(world.client, world.table, appearance)
    n = int(rng.integers(config.objects[0], config.objects[1] + 1))
    instances = OW_TEST_INSTANCES if config.split == "ow-test" else TRAIN_INSTANCES
    settle = 0.0
    for _ in range(n):
        category = str(rng.choice(list(config.categories)))
        instance = int(rng.choice(list(instances)))
        spec = ObjectSpec(
            category=category,
            instance=instance,
            shape=instance_shape(category, instance),
            rgba=random_rgba(rng) if config.randomize else (0.8, 0.3, 0.2, 1.0),
            lateral_friction=float(rng.uniform(0.7, 1.0)),
            texture=int(textures[rng.integers(len(textures))])
            if textures and config.randomize and rng.random() < 0.3
            else -1,
        )
        half_h = float(spec.shape.obb_half_extents().max())
        for attempt in range(4):
            if world.objects and attempt < 2 and rng.random() < STACK_PROBABILITY:
                below = world.objects[int(rng.integers(len(world.objects)))]
                p, _ = world.pose(below.body)
                xy = p[:2] + rng.normal(0, 0.012, 2)
                z = _top_z(world, below) + half_h + 0.01
            else:
                r, a = PILE_RADIUS * np.sqrt(rng.random()), rng.uniform(-np.pi, np.pi)
                xy = PILE_CENTER[:2] + r * np.array([np.cos(a), np.sin(a)])
                z = half_h + 0.005
            obj = world.add_object(spec, np.array([xy[0], xy[1], z]), _orientation(rng, category))
            settle += world.settle(max_seconds=1.5)
            if _in_pile_area(world, obj):
                break
            world.remove_object(obj)
    # Objects knocked out of the pile area by later drops leave the scene.
    for obj in [o for o in world.objects if not _in_pile_area(world, o)]:
        world.remove_object(obj)
    settle += world.settle(max_seconds=2.0)
    world.step(1)  # contacts of a resting scene
    return Pile(seed=seed, objects=list(world.objects), appearance=appearance, settle_s=settle)


@dataclass
class LabelledScene:
    render: Render
    mask: np.ndarray
    label: SceneLabel
    grasps: dict[int, list[GraspCandidate]]  # object index → 3-D grasps
    full_adjacency: np.ndarray  # over every object of the pile, seen or not


def label_scene(world: World, pile: Pile, scene_id: str, rng: np.random.Generator | None = None) -> LabelledScene:
    """Render the pile and derive its exact labels."""
    camera = pile.appearance.camera
    rng = rng if rng is not None else np.random.default_rng(pile.seed + 1)
    r = render(world.client, camera, pile.appearance.lighting, rng)
    bodies = [o.body for o in world.objects]
    full = support_adjacency(world.client, bodies)
    mask_all, boxes, counts = masks_and_boxes(r.segmentation, bodies)
    visible = [k for k, c in enumerate(counts) if c >= MIN_VISIBLE_PIXELS]
    mask = np.zeros_like(mask_all)
    objects: list[ObjectLabel] = []
    grasps: dict[int, list[GraspCandidate]] = {}
    for k in visible:
        obj = world.objects[k]
        mask[mask_all == k + 1] = obj.index
        p, q = world.pose(obj.body)
        gs = grasps_for_object(world.client, obj.body, obj.spec.shape, camera, world.table, rng)
        gs = [c for c in gs if visible_at_center(c.rect, r.segmentation, obj.body)]
        grasps[obj.index] = gs
        g = [[c.rect.cx, c.rect.cy, c.rect.h, c.rect.w, c.rect.theta_deg] for c in gs]
        objects.append(
            ObjectLabel(
                index=obj.index,
                category=obj.spec.category,
                box_xyxy=list(boxes[k]),
                instance=obj.spec.instance_id,
                position=[float(x) for x in p],
                quaternion=[float(x) for x in q],
                grasps=g,
            )
        )
    adj = full[np.ix_(visible, visible)]
    k = camera.intrinsics
    label = SceneLabel(
        scene_id=scene_id,
        seed=pile.seed,
        width=k.width,
        height=k.height,
        objects=objects,
        adjacency=adj.tolist(),
        intrinsics={"width": k.width, "height": k.height, "fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
        T_base_camera=camera.T_base_camera().tolist(),
    )
    return LabelledScene(render=r, mask=mask, label=label, grasps=grasps, full_adjacency=full)


def clear_objects(world: World) -> None:
    for obj in list(world.objects):
        world.remove_object(obj)
