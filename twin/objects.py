"""The object library: categories of graspable things, their shape instances, and how to build them.

A *category* (box, book, can, …) is a kind of object; an *instance* is one fixed shape of that kind
(its dimensions). Colours and textures are drawn per scene, shapes per instance, so the object-wise
split (`ow-test`) can hold shapes never seen in training: instances 0–7 of each category are for
training and the image-wise test, 8–9 only for the object-wise test.

Every size is chosen so that some horizontal cross-section fits the 2-finger hand (85 mm opening)
with a margin, and masses/frictions are those of light household things.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as pb
import pybullet_data

CATEGORIES = ["box", "book", "plate", "can", "ball", "bar", "mug", "cup", "duck"]
INSTANCES_PER_CATEGORY = 10
TRAIN_INSTANCES = range(0, 8)
OW_TEST_INSTANCES = range(8, 10)

MAX_GRASP_WIDTH_M = 0.068  # widest cross-section a grasp may close on (85 mm opening − 2 × 8.5 mm margin)


@dataclass(frozen=True)
class Shape:
    """The geometry of one instance. `kind` is the collision primitive the twin builds:
    box (half_extents), cylinder (radius, height), sphere (radius), mug/cup (cylinder + handle),
    mesh (file and scale)."""

    kind: str
    half_extents: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    height: float = 0.0
    mesh_file: str = ""
    mesh_scale: float = 1.0
    mass: float = 0.1

    def obb_half_extents(self) -> np.ndarray:
        """Half extents of the oriented bounding box in the body frame."""
        if self.kind == "box":
            return np.asarray(self.half_extents)
        if self.kind in ("cylinder", "cup"):
            return np.array([self.radius, self.radius, self.height / 2])
        if self.kind == "mug":
            return np.array([self.radius + 0.018, self.radius, self.height / 2])
        if self.kind == "sphere":
            return np.array([self.radius] * 3)
        return np.asarray(self.half_extents)  # mesh: the scaled AABB, filled in by instance_shape

    @property
    def is_round(self) -> bool:
        """Round about the body z axis: a grasp may close at any angle around it."""
        return self.kind in ("cylinder", "sphere", "cup", "mug")


@dataclass(frozen=True)
class ObjectSpec:
    category: str
    instance: int
    shape: Shape
    rgba: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 1.0)
    lateral_friction: float = 0.9
    texture: int = -1  # pybullet texture id, or −1 for a flat colour
    name: str = field(default="")

    @property
    def instance_id(self) -> str:
        return f"{self.category}-{self.instance}"


def _instance_rng(category: str, instance: int) -> np.random.Generator:
    # Shapes are a fixed property of (category, instance), independent of any scene seed.
    return np.random.default_rng([CATEGORIES.index(category), instance, 7919])


def instance_shape(category: str, instance: int) -> Shape:
    """The fixed shape of one instance of a category (deterministic)."""
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    if not 0 <= instance < INSTANCES_PER_CATEGORY:
        raise ValueError(f"instance must be in 0..{INSTANCES_PER_CATEGORY - 1}, got {instance}")
    r = _instance_rng(category, instance)
    u = r.uniform
    if category == "box":
        hx, hy, hz = u(0.030, 0.055), u(0.018, 0.030), u(0.015, 0.030)
        return Shape("box", (hx, hy, hz), mass=u(0.08, 0.2))
    if category == "book":
        return Shape("box", (u(0.055, 0.080), u(0.021, 0.027), u(0.012, 0.016)), mass=u(0.15, 0.3))
    if category == "plate":
        return Shape("cylinder", radius=u(0.026, 0.032), height=u(0.022, 0.028), mass=u(0.05, 0.1))
    if category == "can":
        return Shape("cylinder", radius=u(0.022, 0.030), height=u(0.050, 0.080), mass=u(0.08, 0.15))
    if category == "ball":
        return Shape("sphere", radius=u(0.022, 0.030), mass=u(0.04, 0.08))
    if category == "bar":
        return Shape("box", (u(0.060, 0.085), u(0.011, 0.016), u(0.011, 0.016)), mass=u(0.03, 0.08))
    if category == "mug":
        return Shape("mug", radius=u(0.024, 0.030), height=u(0.055, 0.075), mass=u(0.08, 0.15))
    if category == "cup":
        return Shape("cup", radius=u(0.020, 0.026), height=u(0.032, 0.045), mass=u(0.02, 0.05))
    # duck: pybullet_data's VHACD duck mesh at a per-instance scale; its inertia is recomputed below.
    # The mesh is y-up, 1.66 × 1.16 × 1.55 (length, width, height) once stood upright.
    scale = u(0.036, 0.048)
    half = np.array([0.83, 0.58, 0.775]) * scale
    return Shape("mesh", tuple(half), mesh_file="duck_vhacd.obj", mesh_scale=scale, mass=u(0.05, 0.1))


# The duck mesh stood upright (roll +90°) and centred on its bounding box, per unit of scale.
_MESH_UPRIGHT = (np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))
_MESH_CENTER_OFFSET = np.array([0.14, 0.036, -0.87])


def _box_inertia(mass: float, half: np.ndarray) -> list[float]:
    x, y, z = 2 * half
    return [mass / 12 * (y * y + z * z), mass / 12 * (x * x + z * z), mass / 12 * (x * x + y * y)]


def build_object(client: int, spec: ObjectSpec, position: np.ndarray, quaternion: np.ndarray) -> int:
    """Create the object's rigid body in a PyBullet client; returns the body id."""
    s = spec.shape
    kw = {"physicsClientId": client}
    visual_kw = {"rgbaColor": list(spec.rgba), **kw}
    if s.kind == "box":
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=s.half_extents, **kw)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=s.half_extents, **visual_kw)
    elif s.kind in ("cylinder", "mug", "cup"):
        col, vis = _cylinder_like(client, s, visual_kw)
    elif s.kind == "sphere":
        col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=s.radius, **kw)
        vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=s.radius, **visual_kw)
    else:
        path = f"{pybullet_data.getDataPath()}/{s.mesh_file}"
        scale = [s.mesh_scale] * 3
        frame = {"Position": list(_MESH_CENTER_OFFSET * s.mesh_scale), "Orientation": list(_MESH_UPRIGHT)}
        col = pb.createCollisionShape(
            pb.GEOM_MESH,
            fileName=path,
            meshScale=scale,
            collisionFramePosition=frame["Position"],
            collisionFrameOrientation=frame["Orientation"],
            **kw,
        )
        # The VHACD hull has no normals and renders black: draw the original mesh.
        visual_path = path.replace("_vhacd.obj", ".obj")
        vis = pb.createVisualShape(
            pb.GEOM_MESH,
            fileName=visual_path,
            meshScale=scale,
            visualFramePosition=frame["Position"],
            visualFrameOrientation=frame["Orientation"],
            **visual_kw,
        )
    body = pb.createMultiBody(
        baseMass=s.mass,
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=list(position),
        baseOrientation=list(quaternion),
        **kw,
    )
    # Mesh inertia from PyBullet is unrealistic: use the box inertia of the shape's bounding box.
    inertia = _box_inertia(s.mass, s.obb_half_extents())
    pb.changeDynamics(
        body,
        -1,
        lateralFriction=spec.lateral_friction,
        rollingFriction=0.0005,
        spinningFriction=0.001,
        localInertiaDiagonal=inertia,
        restitution=0.0,
        **kw,
    )
    if spec.texture >= 0:
        pb.changeVisualShape(body, -1, textureUniqueId=spec.texture, rgbaColor=list(spec.rgba), **kw)
    return body


def _cylinder_like(client: int, s: Shape, visual_kw: dict) -> tuple[int, int]:
    kw = {"physicsClientId": client}
    if s.kind == "cylinder":
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=s.radius, height=s.height, **kw)
        vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=s.radius, length=s.height, **visual_kw)
        return col, vis
    # A mug/cup: a closed cylinder (a hollow one would need a concave mesh) plus, for a mug, a handle
    # made of three boxes at +x. The cup is a plain short cylinder with a wider rim ring.
    shapes = [pb.GEOM_CYLINDER]
    radii, lengths, halves, frames = [s.radius], [s.height], [[0, 0, 0]], [[0, 0, 0]]
    if s.kind == "mug":
        t = 0.004
        h = s.height * 0.55
        shapes += [pb.GEOM_BOX] * 3
        radii += [0, 0, 0]
        lengths += [0, 0, 0]
        halves += [[t, 0.006, h / 2], [0.008, 0.006, t], [0.008, 0.006, t]]
        frames += [
            [s.radius + 0.016, 0, 0],
            [s.radius + 0.008, 0, h / 2 - t],
            [s.radius + 0.008, 0, -h / 2 + t],
        ]
    else:
        shapes.append(pb.GEOM_CYLINDER)
        radii.append(s.radius + 0.003)
        lengths.append(0.006)
        halves.append([0, 0, 0])
        frames.append([0, 0, s.height / 2 - 0.003])
    col = pb.createCollisionShapeArray(
        shapeTypes=shapes, radii=radii, halfExtents=halves, lengths=lengths, collisionFramePositions=frames, **kw
    )
    vis = pb.createVisualShapeArray(
        shapeTypes=shapes,
        radii=radii,
        halfExtents=halves,
        lengths=lengths,
        visualFramePositions=frames,
        rgbaColors=[visual_kw["rgbaColor"]] * len(shapes),
        **kw,
    )
    return col, vis
