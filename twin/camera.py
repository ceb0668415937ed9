"""The twin's eye-to-hand RGB-D camera, modelled on an Intel RealSense D435 colour stream.

Intrinsics and extrinsics are data (`CameraModel`), not constants in the renderer: the projection
matrix is built from fx, fy, cx, cy so that a rendered pixel deprojects with the same pinhole model a
real RealSense frame uses. Depth is z-depth along the optical axis in metres, aligned to colour.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import lru_cache

import numpy as np
import pybullet as pb

from robot.types import Intrinsics, RGBDFrame

# D435 colour at 640×480: fx ≈ fy ≈ 615 px gives the 42.6° vertical field of view.
D435_640x480 = Intrinsics(width=640, height=480, fx=615.0, fy=615.0, cx=320.0, cy=240.0)


@dataclass
class CameraModel:
    intrinsics: Intrinsics = D435_640x480
    eye: tuple[float, float, float] = (0.0, -0.88, 0.55)
    target: tuple[float, float, float] = (0.0, -0.47, 0.0)
    near: float = 0.1
    far: float = 2.0
    depth_noise_m: float = 0.0  # std of additive Gaussian depth noise (domain randomisation)

    def T_base_camera(self) -> np.ndarray:
        """Camera pose in the base frame; camera axes x right, y down, z forward (OpenCV). A copy: the
        caller may change it."""
        eye, target = tuple(float(v) for v in self.eye), tuple(float(v) for v in self.target)
        return _look_at(eye, target).copy()

    def view_matrix(self) -> list[float]:
        t = self.T_base_camera()
        up = -t[:3, 1]
        return list(pb.computeViewMatrix(list(self.eye), list(self.target), list(up)))

    def projection_matrix(self) -> list[float]:
        k, n, f = self.intrinsics, self.near, self.far
        w, h = k.width, k.height
        m = np.array(
            [
                [2 * k.fx / w, 0.0, 1 - 2 * k.cx / w, 0.0],
                [0.0, 2 * k.fy / h, 2 * k.cy / h - 1, 0.0],
                [0.0, 0.0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                [0.0, 0.0, -1.0, 0.0],
            ]
        )
        return list(m.T.reshape(-1))  # OpenGL is column-major

    def to_dict(self) -> dict:
        d = asdict(self)
        d["intrinsics"] = asdict(self.intrinsics)
        return d

    @staticmethod
    def from_dict(d: dict) -> CameraModel:
        d = dict(d)
        d["intrinsics"] = Intrinsics(**d["intrinsics"])
        return CameraModel(**d)


@dataclass
class Lighting:
    """Light for the TinyRenderer (domain randomisation draws these per scene)."""

    direction: tuple[float, float, float] = (0.4, -0.6, 1.0)
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = 0.55
    diffuse: float = 0.45
    specular: float = 0.05
    shadow: bool = False


@dataclass
class Render:
    color: np.ndarray  # (H, W, 3) uint8
    depth_m: np.ndarray  # (H, W) float32
    segmentation: np.ndarray  # (H, W) int32 body id, −1 = nothing
    extra: dict = field(default_factory=dict)


@lru_cache(maxsize=64)
def _look_at(eye: tuple[float, float, float], target: tuple[float, float, float]) -> np.ndarray:
    """The pose of a camera at eye looking at target, image x level (see CameraModel.T_base_camera). Cached:
    the run loop logs the camera's pose every tick, and working it out took about 38 µs (1 µs cached) of a tick's
    0.2 ms median log write."""
    eye_v = np.asarray(eye)
    z = np.asarray(target) - eye_v
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-6:  # looking straight down: image x along base x
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = x, y, z, eye_v
    t.setflags(write=False)
    return t


def render(client: int, camera: CameraModel, lighting: Lighting, rng: np.random.Generator | None = None) -> Render:
    """Render colour, depth (m) and body segmentation with the CPU TinyRenderer (no display needed)."""
    k = camera.intrinsics
    _, _, rgba, depth_buf, seg = pb.getCameraImage(
        k.width,
        k.height,
        viewMatrix=camera.view_matrix(),
        projectionMatrix=camera.projection_matrix(),
        renderer=pb.ER_TINY_RENDERER,
        lightDirection=list(lighting.direction),
        lightColor=list(lighting.color),
        lightAmbientCoeff=lighting.ambient,
        lightDiffuseCoeff=lighting.diffuse,
        lightSpecularCoeff=lighting.specular,
        shadow=int(lighting.shadow),
        physicsClientId=client,
    )
    rgba = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)
    d = np.asarray(depth_buf, dtype=np.float64).reshape(k.height, k.width)
    n, f = camera.near, camera.far
    depth = (f * n / (f - (f - n) * d)).astype(np.float32)
    depth[d >= 1.0] = 0.0  # nothing hit: no reading, like a RealSense hole
    if rng is not None and camera.depth_noise_m > 0:
        depth = depth + rng.normal(0.0, camera.depth_noise_m, depth.shape).astype(np.float32) * (depth > 0)
    seg = np.asarray(seg, dtype=np.int64).reshape(k.height, k.width)
    seg = np.where(seg >= 0, seg & ((1 << 24) - 1), -1).astype(np.int32)
    return Render(color=np.ascontiguousarray(rgba[:, :, :3]), depth_m=depth, segmentation=seg)


def to_frame(r: Render, camera: CameraModel, stamp: float) -> RGBDFrame:
    return RGBDFrame(
        color=r.color,
        depth_m=r.depth_m,
        intrinsics=camera.intrinsics,
        T_base_camera=camera.T_base_camera(),
        stamp=stamp,
    )
