"""The PyBullet world: one physics client per `World`, a table, the Kinova arm, a drop tray, objects.

Frames: the robot base frame is the world frame; the table top is the plane z = 0 and the arm's
base sits on it at the origin. The pile lies around `PILE_CENTER`; the drop tray is out of the
camera's view so dropped objects never look like part of the pile.

Physics runs at 240 Hz. Simulated time advances only in `step()`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb

from twin.objects import ObjectSpec, build_object

PHYSICS_HZ = 240
DT = 1.0 / PHYSICS_HZ
PILE_CENTER = np.array([0.0, -0.50, 0.0])
PILE_RADIUS = 0.12
DROP_ZONE = np.array([0.30, 0.25, 0.0])  # tray centre on the table, outside the camera's view
TABLE_HALF = np.array([0.70, 0.75, 0.02])
TABLE_CENTER = np.array([0.0, -0.35, -0.02])
URDF_PATH = Path(__file__).resolve().parent.parent / "robot" / "description" / "j2n6s200.urdf"


@dataclass
class WorldObject:
    body: int
    spec: ObjectSpec
    index: int  # 1-based, stable for the scene


class World:
    """A PyBullet simulation with its own client (DIRECT unless `gui`)."""

    def __init__(self, gui: bool = False, with_arm: bool = True, urdf_path: Path = URDF_PATH) -> None:
        if gui and not os.environ.get("DISPLAY"):
            # PyBullet's GUI would hang without an X server rather than fail.
            raise RuntimeError("the PyBullet GUI needs a display, and DISPLAY is not set")
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self.client < 0:
            raise RuntimeError(
                "could not start a PyBullet client" + (" with a GUI (is there a display?)" if gui else "")
            )
        self._kw = {"physicsClientId": self.client}
        pb.resetSimulation(**self._kw)
        pb.setGravity(0, 0, -9.81, **self._kw)
        pb.setTimeStep(DT, **self._kw)
        # More solver iterations keep friction grasps and stacks steady at 240 Hz.
        pb.setPhysicsEngineParameter(numSolverIterations=80, deterministicOverlappingPairs=1, **self._kw)
        self.time = 0.0
        self.objects: list[WorldObject] = []
        self.step_hooks: list = []  # called with the time before every physics step (motor control)
        self.table = self._build_table()
        self.tray = self._build_tray()
        self.arm = -1
        if with_arm:
            self.arm = pb.loadURDF(
                str(urdf_path),
                basePosition=[0, 0, 0],
                useFixedBase=True,
                flags=pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT,
                **self._kw,
            )

    # -- construction ---------------------------------------------------------------------
    def _static_box(self, half: np.ndarray, center: np.ndarray, rgba: tuple) -> int:
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half), **self._kw)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba), **self._kw)
        body = pb.createMultiBody(0, col, vis, basePosition=list(center), **self._kw)
        pb.changeDynamics(body, -1, lateralFriction=0.8, **self._kw)
        return body

    def _build_table(self) -> int:
        return self._static_box(TABLE_HALF, TABLE_CENTER, (0.62, 0.55, 0.45, 1))

    def _build_tray(self) -> int:
        """A shallow open tray: a base plate and four low walls."""
        half, wall, h = 0.15, 0.006, 0.07
        shapes, halves, frames = [], [], []
        for hx, hy, cx, cy, cz, hz in [
            (half, half, 0, 0, 0.003, 0.003),
            (half, wall, 0, half, h / 2, h / 2),
            (half, wall, 0, -half, h / 2, h / 2),
            (wall, half, half, 0, h / 2, h / 2),
            (wall, half, -half, 0, h / 2, h / 2),
        ]:
            shapes.append(pb.GEOM_BOX)
            halves.append([hx, hy, hz])
            frames.append([cx, cy, cz])
        col = pb.createCollisionShapeArray(
            shapeTypes=shapes, halfExtents=halves, collisionFramePositions=frames, **self._kw
        )
        vis = pb.createVisualShapeArray(
            shapeTypes=shapes,
            halfExtents=halves,
            visualFramePositions=frames,
            rgbaColors=[[0.2, 0.35, 0.6, 1]] * len(shapes),
            **self._kw,
        )
        return pb.createMultiBody(0, col, vis, basePosition=list(DROP_ZONE), **self._kw)

    # -- objects ----------------------------------------------------------------------------
    def add_object(self, spec: ObjectSpec, position: np.ndarray, quaternion: np.ndarray) -> WorldObject:
        body = build_object(self.client, spec, position, quaternion)
        index = max((o.index for o in self.objects), default=0) + 1
        obj = WorldObject(body=body, spec=spec, index=index)
        self.objects.append(obj)
        return obj

    def remove_object(self, obj: WorldObject) -> None:
        pb.removeBody(obj.body, **self._kw)
        self.objects.remove(obj)

    def pose(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        p, q = pb.getBasePositionAndOrientation(body, **self._kw)
        return np.asarray(p), np.asarray(q)

    def velocity(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        v, w = pb.getBaseVelocity(body, **self._kw)
        return np.asarray(v), np.asarray(w)

    def in_tray(self, body: int) -> bool:
        p, _ = self.pose(body)
        return bool(np.all(np.abs(p[:2] - DROP_ZONE[:2]) < 0.16) and p[2] < 0.2)

    # -- time -----------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        for _ in range(n):
            for hook in self.step_hooks:
                hook(self.time)
            pb.stepSimulation(**self._kw)
            self.time += DT

    def settle(self, max_seconds: float = 2.0, lin_tol: float = 0.005, ang_tol: float = 0.05) -> float:
        """Step until every object is at rest (or the time runs out); returns the seconds simulated."""
        start = self.time
        while self.time - start < max_seconds:
            self.step(12)
            if all(
                np.linalg.norm(v) < lin_tol and np.linalg.norm(w) < ang_tol
                for v, w in (self.velocity(o.body) for o in self.objects)
            ):
                break
        return self.time - start

    def let_resting_objects_sleep(self) -> None:
        """Let Bullet deactivate objects at rest until something touches them or moves beside them.

        PyBullet's friction drifts: a book leaning on a can at rest creeps a quarter of a degree per
        second and topples 20 s later with nothing touching it, where static friction would hold it.
        A sleeping body does not drift; a contact with an awake body (a finger, the object lifted off
        it) wakes its whole island. The pile generator does not use this (its piles are unchanged);
        episodes do, once their pile has settled."""
        for o in self.objects:
            pb.changeDynamics(o.body, -1, activationState=pb.ACTIVATION_STATE_ENABLE_SLEEPING, **self._kw)

    def wake(self, objects: list[WorldObject] | None = None) -> None:
        """Wake sleeping objects (all by default): after a body is moved by hand, its neighbours must feel it."""
        for o in self.objects if objects is None else objects:
            pb.changeDynamics(o.body, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP, **self._kw)

    def close(self) -> None:
        if self.client >= 0:
            pb.disconnect(self.client)
            self.client = -1

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
