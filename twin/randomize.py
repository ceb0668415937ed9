"""Domain randomisation, drawn from a seed: light, colours, textures, camera jitter, depth noise."""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
import pybullet as pb

from twin.camera import CameraModel, Lighting

N_TEXTURES = 6


@dataclass
class Appearance:
    lighting: Lighting
    camera: CameraModel
    table_rgba: tuple[float, float, float, float]
    table_texture: int


def _texture_image(kind: int, rng: np.random.Generator) -> np.ndarray:
    size = 256
    y, x = np.mgrid[0:size, 0:size]
    if kind % 3 == 0:  # stripes
        img = ((x // rng.integers(3, 9)) % 2) * 255
    elif kind % 3 == 1:  # checker
        c = rng.integers(4, 12)
        img = (((x // c) + (y // c)) % 2) * 255
    else:  # smooth noise (wood / fabric like)
        img = cv2.resize(rng.integers(0, 255, (8, 8)).astype(np.uint8), (size, size), interpolation=cv2.INTER_CUBIC)
    img = np.asarray(img, dtype=np.uint8)
    tint = rng.uniform(0.5, 1.0, 3)
    return np.clip(np.stack([img * t + (1 - t) * 128 for t in tint], axis=-1), 0, 255).astype(np.uint8)


def load_textures(client: int, seed: int = 0) -> list[int]:
    """A fixed set of procedural textures loaded into a client (the same for every scene)."""
    rng = np.random.default_rng(seed)
    folder = Path(tempfile.mkdtemp(prefix="twin-textures-"))
    ids = []
    for k in range(N_TEXTURES):
        path = folder / f"texture{k}.png"
        cv2.imwrite(str(path), _texture_image(k, rng))
        ids.append(pb.loadTexture(str(path), physicsClientId=client))
    return ids


def random_rgba(rng: np.random.Generator) -> tuple[float, float, float, float]:
    hue = rng.uniform(0, 180)
    sat = rng.uniform(80, 255)
    val = rng.uniform(90, 255)
    bgr = cv2.cvtColor(np.uint8([[[hue, sat, val]]]), cv2.COLOR_HSV2BGR)[0, 0]
    return (bgr[2] / 255.0, bgr[1] / 255.0, bgr[0] / 255.0, 1.0)


def draw_appearance(
    rng: np.random.Generator, base_camera: CameraModel, textures: list[int], enabled: bool = True
) -> Appearance:
    if not enabled:
        return Appearance(Lighting(), base_camera, (0.62, 0.55, 0.45, 1.0), -1)
    direction = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.6, 1.5))
    warm = rng.uniform(-0.15, 0.15)
    lighting = Lighting(
        direction=direction,
        color=(1.0, 1.0 - abs(warm) / 2, 1.0 - warm),
        ambient=rng.uniform(0.4, 0.7),
        diffuse=rng.uniform(0.3, 0.6),
        specular=rng.uniform(0.0, 0.15),
        shadow=bool(rng.random() < 0.5),
    )
    jitter = rng.normal(0, 0.01, 3)
    target_jitter = rng.normal(0, 0.01, 3) * np.array([1, 1, 0])
    camera = replace(
        base_camera,
        eye=tuple(np.asarray(base_camera.eye) + jitter),
        target=tuple(np.asarray(base_camera.target) + target_jitter),
        depth_noise_m=float(rng.uniform(0.0005, 0.002)),
    )
    grey = rng.uniform(0.35, 0.8)
    table = tuple(np.clip(grey + rng.normal(0, 0.08, 3), 0, 1)) + (1.0,)
    smooth = textures[2::3]  # large-scale stripes on a 1.4 m table would read as shadows
    texture = int(smooth[rng.integers(len(smooth))]) if smooth and rng.random() < 0.5 else -1
    return Appearance(lighting, camera, table, texture)


def apply_table(client: int, table: int, appearance: Appearance) -> None:
    kw = {"physicsClientId": client}
    pb.changeVisualShape(
        table, -1, rgbaColor=list(appearance.table_rgba), textureUniqueId=appearance.table_texture, **kw
    )
