"""A small fake world for node tests: a flat table with boxes seen by an ideal top-down camera, an arm
that follows trajectories in time, a gripper, and a clock — no simulator."""

from __future__ import annotations

import numpy as np

from executive.context import EventSink, RunContext
from robot.interfaces import Backend
from robot.kinematics import OBSERVE_Q, Kinematics
from robot.limits import load_limits
from robot.types import Intrinsics, JointState, RGBDFrame

K = Intrinsics(640, 480, 600.0, 600.0, 320.0, 240.0)
CAMERA_HEIGHT = 0.8


def top_down_camera(center_xy=(0.0, -0.5)) -> np.ndarray:
    """Camera 0.8 m above the table looking straight down: image x = base x, image y = −base y."""
    t = np.eye(4)
    t[:3, :3] = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
    t[:3, 3] = [center_xy[0], center_xy[1], CAMERA_HEIGHT]
    return t


def frame_with_boxes(boxes: list[tuple[float, ...]], stamp: float = 1.0) -> RGBDFrame:
    """Boxes (x, y, half_x, half_y, height[, yaw]) in the base frame on a table at z = 0; half_x lies along
    the direction yaw (rad, default 0) from the base x axis."""
    t = top_down_camera()
    depth = np.full((K.height, K.width), CAMERA_HEIGHT, dtype=np.float32)
    v, u = np.mgrid[0 : K.height, 0 : K.width]
    for x, y, hx, hy, h, *rest in sorted(boxes, key=lambda b: b[4]):
        # pixels whose ray meets the box top
        d = CAMERA_HEIGHT - h
        bx = t[0, 3] + (u - K.cx) / K.fx * d - x
        by = t[1, 3] - (v - K.cy) / K.fy * d - y
        c, s = np.cos(rest[0] if rest else 0.0), np.sin(rest[0] if rest else 0.0)
        inside = (np.abs(c * bx + s * by) <= hx) & (np.abs(-s * bx + c * by) <= hy)
        depth[inside] = np.minimum(depth[inside], d)
    color = np.zeros((K.height, K.width, 3), dtype=np.uint8)
    return RGBDFrame(color, depth, K, t, stamp)


def pixel_box(x, y, hx, hy, h) -> tuple[float, float, float, float]:
    t = top_down_camera()
    d = CAMERA_HEIGHT - h
    u0 = (x - hx - t[0, 3]) / d * K.fx + K.cx
    u1 = (x + hx - t[0, 3]) / d * K.fx + K.cx
    v0 = -(y + hy - t[1, 3]) / d * K.fy + K.cy
    v1 = -(y - hy - t[1, 3]) / d * K.fy + K.cy
    return (u0, v0, u1, v1)


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t += dt


class FakeArm:
    def __init__(self, clock: FakeClock, q=OBSERVE_Q) -> None:
        self.clock, self.q, self.traj, self.t0, self.executed, self.stopped = (
            clock,
            np.array(q, float),
            None,
            0.0,
            [],
            0,
        )

    def joint_state(self) -> JointState:
        if self.traj is not None:
            k = min(int((self.clock.now() - self.t0) * 240), len(self.traj.positions) - 1)
            self.q = self.traj.positions[k].copy()
            if self.clock.now() - self.t0 >= self.traj.duration:
                self.traj = None
        return JointState(self.q.copy(), np.zeros(6))

    def execute(self, trajectory) -> None:
        self.traj, self.t0 = trajectory, self.clock.now()
        self.executed.append(trajectory)

    def progress(self) -> float:
        return 1.0 if self.traj is None else min(1.0, (self.clock.now() - self.t0) / self.traj.duration)

    def is_moving(self) -> bool:
        self.joint_state()
        return self.traj is not None

    def stop(self) -> None:
        self.traj = None
        self.stopped += 1


class FakeGripper:
    pre_shape_exact = True

    def __init__(self, width_held: float = 0.0) -> None:
        self.closed, self.width_held = False, width_held
        self.opened_to: float | None = None

    def open(self, width_m: float | None = None) -> None:
        self.closed = False
        self.opened_to = width_m

    def close(self, force_limit_n: float) -> None:
        self.closed = True

    def finger_positions(self) -> np.ndarray:
        return np.full(2, 0.0425 - self.width_held / 2 if self.closed else 0.0)

    def is_holding(self) -> bool:
        return self.closed and self.width_held > 0

    def is_moving(self) -> bool:
        return False


class FakeCamera:
    def __init__(self, frame: RGBDFrame) -> None:
        self.frame = frame

    def capture(self) -> RGBDFrame:
        return self.frame


_KIN = []


def context(frame: RGBDFrame | None = None, width_held: float = 0.04) -> RunContext:
    if not _KIN:
        _KIN.append(Kinematics.from_urdf())
    clock = FakeClock()
    backend = Backend("fake", FakeArm(clock), FakeGripper(width_held), FakeCamera(frame or frame_with_boxes([])), clock)
    return RunContext(backend=backend, kinematics=_KIN[0], limits=load_limits(), events=EventSink())
