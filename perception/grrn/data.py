"""The twin dataset (perception.dataset.layout) as a torch Dataset for GrRN.

Each sample is resized to the config's input size, and in training colour-jittered and flipped
left-right. A flip mirrors the boxes; "rests on" is unchanged by a mirror, so the adjacency stays.
Augmentation draws from a generator seeded by (seed, epoch, index): the same sample gets the
same augmentation whatever the worker count or DDP rank that loads it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from perception.dataset.labels import SceneLabel
from perception.dataset.layout import DatasetIndex, ScenePaths


@dataclass
class Scene:
    """One scene's image and ground truth in full-image pixels; objects in label order."""

    scene_id: str
    rgb: np.ndarray  # (H, W, 3) uint8
    labels: np.ndarray  # (n,) int64 indices into the category list
    boxes_xyxy: np.ndarray  # (n, 4) float, clipped to the image
    adjacency: np.ndarray  # (n, n) int64, A[i, j] = 1: object i rests on object j


def read_image(path: Path) -> np.ndarray:
    """An RGB uint8 image; a missing or unreadable file is a ValueError naming it."""
    if not path.is_file():
        raise ValueError(f"{path}: image file is missing")
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"{path}: not a readable image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def read_scene(root: Path, scene_id: str, categories: list[str] | tuple[str, ...]) -> Scene:
    """Image and labels of one scene. Objects whose box lies outside the image are dropped, with
    their adjacency rows and columns: nothing could detect them."""
    paths = ScenePaths(Path(root), scene_id)
    rgb = read_image(paths.color)
    label = SceneLabel.load(paths.label)
    h, w = rgb.shape[:2]
    n = len(label.objects)
    try:
        adjacency = label.adjacency_array()
    except ValueError as e:
        raise ValueError(f"{paths.label}: field 'adjacency' is not {n}×{n} for {n} objects ({e})") from e
    keep, labels, boxes = [], [], []
    for k, obj in enumerate(label.objects):
        if obj.category not in categories:
            raise ValueError(
                f"{paths.label}: object {obj.index} has category {obj.category!r}, not in {list(categories)}"
            )
        if len(obj.box_xyxy) != 4 or not np.all(np.isfinite(obj.box_xyxy)):
            raise ValueError(
                f"{paths.label}: object {obj.index} field 'box_xyxy' is {obj.box_xyxy!r}, expected 4 numbers"
            )
        x1, y1, x2, y2 = obj.box_xyxy
        x1, x2 = np.clip([x1, x2], 0, w)
        y1, y2 = np.clip([y1, y2], 0, h)
        if x2 - x1 < 1 or y2 - y1 < 1:
            continue
        keep.append(k)
        labels.append(categories.index(obj.category))
        boxes.append([x1, y1, x2, y2])
    if not np.isin(adjacency, (0, 1)).all() or (n and np.diag(adjacency).any()):
        raise ValueError(f"{paths.label}: field 'adjacency' must hold 0/1 with a zero diagonal")
    return Scene(
        scene_id=scene_id,
        rgb=rgb,
        labels=np.asarray(labels, dtype=np.int64),
        boxes_xyxy=np.asarray(boxes, dtype=np.float64).reshape(-1, 4),
        adjacency=adjacency[np.ix_(keep, keep)],
    )


def load_index(root: Path) -> DatasetIndex:
    """DatasetIndex.load, with a malformed (not merely missing or non-JSON) index also a ValueError."""
    try:
        return DatasetIndex.load(root)
    except (KeyError, TypeError, AttributeError) as e:
        raise ValueError(f"{Path(root) / 'index.json'}: not a twin dataset index (bad or missing field {e})") from e


def color_jitter(img: np.ndarray, rng: np.random.Generator, strength: tuple[float, float, float, float]) -> np.ndarray:
    """Brightness, contrast, saturation and hue jitter of a float RGB image in [0, 1]."""
    b, c, s, hue = strength
    img = img * rng.uniform(1 - b, 1 + b)
    mean = img.mean()
    img = (img - mean) * rng.uniform(1 - c, 1 + c) + mean
    grey = img @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
    img = (img - grey[..., None]) * rng.uniform(1 - s, 1 + s) + grey[..., None]
    img = np.clip(img, 0, 1).astype(np.float32)
    if hue > 0:
        hsv = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)  # float input: H in [0, 360)
        hsv[..., 0] = (hsv[..., 0] + rng.uniform(-hue, hue) * 360.0) % 360.0
        img = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    return np.clip(img, 0, 1)


def resize_rgb(rgb: np.ndarray, width: int, height: int) -> np.ndarray:
    """Area interpolation when shrinking (no aliasing), linear when enlarging."""
    interp = cv2.INTER_AREA if rgb.shape[1] > width else cv2.INTER_LINEAR
    return cv2.resize(rgb, (width, height), interpolation=interp)


def to_tensor(rgb01: np.ndarray) -> torch.Tensor:
    """(H, W, 3) float in [0, 1] → (3, H, W) float32."""
    return torch.from_numpy(np.ascontiguousarray(rgb01.transpose(2, 0, 1), dtype=np.float32))


class TwinPiles(Dataset):
    """Samples (image (3, H, W) in [0, 1], target) at the config's input size.

    target: labels (n,) int64, boxes (n, 4) normalised cxcywh, adjacency (n, n) float,
    scene_id, orig_size (H, W)."""

    def __init__(
        self,
        root: str | Path,
        input_size: tuple[int, int],
        categories: list[str] | tuple[str, ...] | None = None,
        augment: bool = False,
        hflip: float = 0.5,
        jitter: tuple[float, float, float, float] = (0.2, 0.2, 0.2, 0.02),
        seed: int = 0,
    ):
        self.root = Path(root)
        self.index = load_index(self.root)
        self.categories = tuple(categories) if categories is not None else tuple(self.index.categories)
        missing = sorted(set(self.index.categories) - set(self.categories))
        if missing:
            raise ValueError(f"{self.root / 'index.json'}: categories {missing} are unknown to the model")
        if not self.index.scene_ids:
            raise ValueError(f"{self.root / 'index.json'}: field 'scenes' is empty")
        self.width, self.height = input_size
        self.augment, self.hflip, self.jitter, self.seed = augment, hflip, tuple(jitter), seed
        self.epoch = 0

    def __len__(self) -> int:
        return len(self.index.scene_ids)

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __getitem__(self, i: int) -> tuple[torch.Tensor, dict]:
        scene = read_scene(self.root, self.index.scene_ids[i], self.categories)
        h0, w0 = scene.rgb.shape[:2]
        img = resize_rgb(scene.rgb, self.width, self.height).astype(np.float32) / 255.0
        boxes = scene.boxes_xyxy / np.array([w0, h0, w0, h0], dtype=np.float64)  # normalised xyxy
        if self.augment:
            rng = np.random.default_rng([self.seed, self.epoch, i])
            if rng.random() < self.hflip:
                img = img[:, ::-1]
                boxes = np.stack([1 - boxes[:, 2], boxes[:, 1], 1 - boxes[:, 0], boxes[:, 3]], axis=1)
            img = color_jitter(img, rng, self.jitter)
        cxcywh = np.stack(
            [
                (boxes[:, 0] + boxes[:, 2]) / 2,
                (boxes[:, 1] + boxes[:, 3]) / 2,
                boxes[:, 2] - boxes[:, 0],
                boxes[:, 3] - boxes[:, 1],
            ],
            axis=1,
        ).reshape(-1, 4)
        target = {
            "labels": torch.as_tensor(scene.labels, dtype=torch.int64),
            "boxes": torch.as_tensor(cxcywh, dtype=torch.float32),
            "adjacency": torch.as_tensor(scene.adjacency, dtype=torch.float32),
            "scene_id": scene.scene_id,
            "orig_size": (h0, w0),
        }
        return to_tensor(img), target


def collate(batch: list[tuple[torch.Tensor, dict]]) -> tuple[torch.Tensor, list[dict]]:
    """All images share the input size, so they stack; targets stay a list."""
    return torch.stack([b[0] for b in batch]), [b[1] for b in batch]
