"""World-space types: what the executive exchanges with any backend (twin or hardware).

Units: metres, radians, seconds. Poses are in the robot base frame unless a name says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class JointState:
    """Arm joint positions (rad) and velocities (rad/s) at a time stamp (s)."""

    position: np.ndarray
    velocity: np.ndarray
    stamp: float = 0.0
    names: tuple[str, ...] = ()


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of an image (pixels); distortion is ignored (D435 colour is near zero)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def deproject(self, u: float, v: float, depth_m: float) -> np.ndarray:
        """Pixel (u, v) with depth along the optical axis → a point in the camera frame (x right, y down, z forward)."""
        return np.array([(u - self.cx) / self.fx * depth_m, (v - self.cy) / self.fy * depth_m, depth_m])

    def project(self, point_cam: np.ndarray) -> tuple[float, float]:
        x, y, z = point_cam
        return (self.fx * x / z + self.cx, self.fy * y / z + self.cy)

    def scaled(self, width: int, height: int) -> Intrinsics:
        sx, sy = width / self.width, height / self.height
        return Intrinsics(width, height, self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy)


@dataclass(frozen=True)
class Pose:
    """A rigid transform: position (3,) in metres and a unit quaternion (x, y, z, w)."""

    position: np.ndarray
    quaternion: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))

    def matrix(self) -> np.ndarray:
        x, y, z, w = self.quaternion
        r = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        t = np.eye(4)
        t[:3, :3] = r
        t[:3, 3] = self.position
        return t

    @staticmethod
    def from_matrix(t: np.ndarray) -> Pose:
        r = t[:3, :3]
        tr = np.trace(r)
        if tr > 0:
            s = np.sqrt(tr + 1.0) * 2
            q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
        elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
            s = np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
            q = [0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s]
        elif r[1, 1] > r[2, 2]:
            s = np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
            q = [(r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s]
        else:
            s = np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
            q = [(r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s, (r[1, 0] - r[0, 1]) / s]
        q = np.asarray(q, dtype=np.float64)
        return Pose(np.asarray(t[:3, 3], dtype=np.float64).copy(), q / np.linalg.norm(q))


@dataclass(frozen=True)
class RGBDFrame:
    """Colour (H, W, 3) uint8 RGB, depth (H, W) float32 metres aligned to colour, intrinsics,
    the camera pose in the robot base frame (4×4, camera frame: x right, y down, z forward), time (s)."""

    color: np.ndarray
    depth_m: np.ndarray
    intrinsics: Intrinsics
    T_base_camera: np.ndarray
    stamp: float


@dataclass
class Trajectory:
    """A sampled joint trajectory: times (T,), positions/velocities/accelerations (T, dof).

    `segments` names each planned segment with its [start, end) sample range, e.g. ("approach", 0, 120).
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    segments: list[tuple[str, int, int]] = field(default_factory=list)

    @property
    def duration(self) -> float:
        return float(self.times[-1]) if len(self.times) else 0.0

    @property
    def dof(self) -> int:
        return int(self.positions.shape[1])
