"""Training and evaluation data from a twin dataset (perception.dataset.layout).

Each item: the colour image letterboxed to the model size (§3.3), then — when augmenting — one
random affine made of horizontal/vertical flips, a quarter turn, a small rotation, a scale and a
shift (mosaic is off, as in the paper). Labels move with the image by transforming each
rectangle's 4 corners with the same affine and re-deriving (cx, cy, h, w, θ)
(perception.grasp_convert.corners_to_rect), so θ follows every flip and rotation exactly
(a flip maps θ → −θ, a quarter turn θ → θ ± 90°, all modulo 180°).

Ground truth comes from `Labels/<id>.json`; for a dataset without it (real VMRD data laid out
the same way) the VMRD XML and grasp files are read instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from perception.csl_yolo.letterbox import letterbox
from perception.dataset.labels import SceneLabel
from perception.dataset.layout import DatasetIndex, ScenePaths
from perception.dataset.vmrd import read_vmrd_grasps, read_vmrd_xml
from perception.grasp_convert import corners_to_rect, rect_to_corners
from perception.types import GraspRect


@dataclass
class ObjectTruth:
    index: int
    box_xyxy: tuple[float, float, float, float]
    rects: list[GraspRect] = field(default_factory=list)
    category: str = ""


@dataclass
class SceneTruth:
    scene_id: str
    image: Path
    width: int
    height: int
    objects: list[ObjectTruth]

    def all_rects(self) -> list[GraspRect]:
        return [r for o in self.objects for r in o.rects]


def load_scene_truth(root: str | Path, scene_id: str) -> SceneTruth:
    """Objects with boxes and grasp rectangles (image pixels) of one scene; ValueError if unreadable."""
    paths = ScenePaths(Path(root), scene_id)
    if paths.label.exists():
        label = SceneLabel.load(paths.label)
        objects = [ObjectTruth(o.index, tuple(o.box_xyxy), o.grasp_rects(), o.category) for o in label.objects]
        width, height = label.width, label.height
    elif paths.vmrd_xml.exists() and paths.vmrd_grasps.exists():
        ann = read_vmrd_xml(paths.vmrd_xml)
        objects = [ObjectTruth(o.index, o.box_xyxy, category=o.name) for o in ann.objects]
        width, height = ann.width, ann.height
        by_index = {o.index: o for o in objects}
        for rect, idx in read_vmrd_grasps(paths.vmrd_grasps):
            if idx not in by_index:
                raise ValueError(f"{paths.vmrd_grasps}: grasp for object index {idx}, not in {paths.vmrd_xml}")
            by_index[idx].rects.append(rect)
    else:
        raise ValueError(f"{root}: scene {scene_id} has neither {paths.label} nor VMRD annotation + grasp files")
    return SceneTruth(scene_id, paths.color, int(width), int(height), objects)


def read_rgb(path: Path) -> np.ndarray:
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"{path}: cannot read the image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


@dataclass
class Augment:
    """Probabilities and ranges of the geometric and colour augmentation."""

    hflip: float = 0.5
    vflip: float = 0.5
    rot90: float = 0.5  # probability of a random quarter turn (1, 2 or 3)
    degrees: float = 10.0  # small rotation, uniform in ±degrees
    scale: float = 0.1  # uniform in 1 ± scale
    translate: float = 0.05  # uniform shift in ± translate · size
    hsv: tuple[float, float, float] = (0.015, 0.5, 0.3)  # YOLOv5-style hue, saturation, value gains


def flip_matrix(size: float, horizontal: bool) -> np.ndarray:
    """3×3 affine in continuous pixels: x → S − x (horizontal) or y → S − y."""
    return np.array([[-1, 0, size], [0, 1, 0], [0, 0, 1]], float) if horizontal else np.array(
        [[1, 0, 0], [0, -1, size], [0, 0, 1]], float)


def rotation_matrix(size: float, degrees: float, scale: float = 1.0,
                    shift: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """3×3 affine: rotate by `degrees` about the image centre, positive turning +x towards +y
    (clockwise on screen, the grasp-angle sense), scale, then shift. A rectangle's θ becomes θ + degrees."""
    t = math.radians(degrees)
    c, s = math.cos(t) * scale, math.sin(t) * scale
    half = size / 2.0
    tx = half - c * half + s * half + shift[0]
    ty = half - s * half - c * half + shift[1]
    return np.array([[c, -s, tx], [s, c, ty], [0.0, 0.0, 1.0]])


def random_matrix(rng: np.random.Generator, size: int, aug: Augment) -> np.ndarray:
    m = np.eye(3)
    if rng.random() < aug.hflip:
        m = flip_matrix(size, True) @ m
    if rng.random() < aug.vflip:
        m = flip_matrix(size, False) @ m
    if rng.random() < aug.rot90:
        m = rotation_matrix(size, 90.0 * int(rng.integers(1, 4))) @ m
    deg = rng.uniform(-aug.degrees, aug.degrees)
    sc = rng.uniform(1 - aug.scale, 1 + aug.scale)
    shift = tuple(rng.uniform(-aug.translate, aug.translate, 2) * size)
    return rotation_matrix(size, deg, sc, shift) @ m


def warp_image(img: np.ndarray, m: np.ndarray, size: int) -> np.ndarray:
    """Apply a continuous-pixel affine with OpenCV (whose pixel centres are at integers)."""
    a = m[:2].copy()
    a[:, 2] += a[:, :2] @ np.array([0.5, 0.5]) - 0.5
    return cv2.warpAffine(img, a, (size, size), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def transform_rects(rects: list[GraspRect], m: np.ndarray) -> list[GraspRect]:
    """Move rectangles with a 3×3 affine (exact for any rotation, flip or uniform scale)."""
    out = []
    for r in rects:
        pts = np.c_[rect_to_corners(r), np.ones(4)] @ m[:2].T
        out.append(corners_to_rect(pts, r.score))
    return out


def jitter_hsv(img: np.ndarray, rng: np.random.Generator, gains: tuple[float, float, float]) -> np.ndarray:
    g = rng.uniform(-1, 1, 3) * np.asarray(gains) + 1
    hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)
    x = np.arange(256, dtype=np.float32)
    lut_h = ((x * g[0]) % 180).astype(np.uint8)
    lut_s = np.clip(x * g[1], 0, 255).astype(np.uint8)
    lut_v = np.clip(x * g[2], 0, 255).astype(np.uint8)
    hsv = cv2.merge((cv2.LUT(hsv[..., 0], lut_h), cv2.LUT(hsv[..., 1], lut_s), cv2.LUT(hsv[..., 2], lut_v)))
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)


def to_tensor(img: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1))).float().div_(255.0)


class GraspDataset(Dataset):
    """Items: (image (3, S, S) float in [0, 1], targets (n, 5) [cx, cy, w, h, θ] in input pixels).

    Augmentation is a pure function of (seed, epoch, item), so runs and resumed runs repeat.
    """

    def __init__(self, root: str | Path, img_size: int = 320, augment: Augment | None = None, seed: int = 0,
                 scene_ids: list[str] | None = None):
        self.root = Path(root)
        self.img_size = img_size
        self.augment = augment
        self.seed = seed
        self.epoch = 0
        self.scene_ids = list(scene_ids) if scene_ids is not None else DatasetIndex.load(self.root).scene_ids
        if not self.scene_ids:
            raise ValueError(f"{self.root}: the dataset has no scenes")

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return len(self.scene_ids)

    def rectangle_sizes(self) -> np.ndarray:
        """(N, 2) [w, h] of all rectangles in model pixels (un-augmented), for fitting anchors."""
        wh = []
        for sid in self.scene_ids:
            truth = load_scene_truth(self.root, sid)
            s = self.img_size / max(truth.width, truth.height)
            wh += [[r.w * s, r.h * s] for r in truth.all_rects()]
        return np.asarray(wh, dtype=np.float64).reshape(-1, 2)

    def __getitem__(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
        truth = load_scene_truth(self.root, self.scene_ids[i])
        img, lb = letterbox(read_rgb(truth.image), self.img_size)
        rects = [lb.to_model(r) for r in truth.all_rects()]
        if self.augment is not None:
            rng = np.random.default_rng([self.seed, self.epoch, i])
            m = random_matrix(rng, self.img_size, self.augment)
            img = warp_image(img, m, self.img_size)
            rects = transform_rects(rects, m)
            if any(self.augment.hsv):
                img = jitter_hsv(img, rng, self.augment.hsv)
        s = self.img_size
        rows = [[r.cx, r.cy, r.w, r.h, r.theta_deg] for r in rects if 0 <= r.cx < s and 0 <= r.cy < s and r.w >= 2
                and r.h >= 2]
        return to_tensor(img), torch.tensor(rows, dtype=torch.float32).reshape(-1, 5)


def collate(batch: list[tuple[torch.Tensor, torch.Tensor]]) -> tuple[torch.Tensor, torch.Tensor]:
    """Stack images; targets become (N, 6) [image index, cx, cy, w, h, θ]."""
    imgs = torch.stack([b[0] for b in batch])
    rows = [torch.cat((torch.full((t.shape[0], 1), float(k)), t), 1) for k, (_, t) in enumerate(batch)]
    return imgs, torch.cat(rows, 0) if rows else torch.zeros((0, 6))
