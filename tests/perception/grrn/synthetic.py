"""A synthetic dataset in the twin's exact layout: coloured rectangles stacked on a textured table.

Rectangles are drawn in order; a later rectangle that overlaps an earlier one rests on it
(A[later][earlier] = 1), and covers it in the image, so the relation is visible. The box of each
object is its full rectangle. Used by the GrRN tests in place of the twin's renders.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from perception.dataset.labels import ObjectLabel, SceneLabel
from perception.dataset.layout import DatasetIndex, ScenePaths

CATEGORIES = ["red", "green", "blue", "yellow"]
COLOURS = {"red": (220, 40, 40), "green": (40, 190, 60), "blue": (50, 70, 220), "yellow": (230, 210, 40)}


def make_scene(rng: np.random.Generator, width: int, height: int, n_objects: int):
    img = rng.integers(90, 140, size=(height, width, 3), dtype=np.uint8)
    img = cv2.GaussianBlur(img, (0, 0), 3)
    objects, boxes = [], []
    for k in range(n_objects):
        w = int(rng.integers(width // 6, width // 3))
        h = int(rng.integers(height // 6, height // 3))
        if boxes and rng.random() < 0.7:  # stack on an earlier object: start near its centre
            bx = boxes[int(rng.integers(len(boxes)))]
            cx = (bx[0] + bx[2]) / 2 + rng.uniform(-0.4, 0.4) * (bx[2] - bx[0])
            cy = (bx[1] + bx[3]) / 2 + rng.uniform(-0.4, 0.4) * (bx[3] - bx[1])
        else:
            cx, cy = rng.uniform(w / 2, width - w / 2), rng.uniform(h / 2, height - h / 2)
        x1 = int(np.clip(cx - w / 2, 0, width - w))
        y1 = int(np.clip(cy - h / 2, 0, height - h))
        box = [x1, y1, x1 + w, y1 + h]
        category = CATEGORIES[int(rng.integers(len(CATEGORIES)))]
        cv2.rectangle(img, (box[0], box[1]), (box[2] - 1, box[3] - 1), COLOURS[category], thickness=-1)
        cv2.rectangle(img, (box[0], box[1]), (box[2] - 1, box[3] - 1), (20, 20, 20), thickness=3)
        boxes.append(box)
        objects.append(ObjectLabel(index=k + 1, category=category, box_xyxy=[float(v) for v in box]))
    n = len(objects)
    adjacency = [[0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i):
            a, b = boxes[i], boxes[j]
            if min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1]):
                adjacency[i][j] = 1  # i was drawn later, over j: i rests on j
    return img, objects, adjacency


def make_dataset(
    root: str | Path,
    scenes: int = 8,
    seed: int = 0,
    objects: tuple[int, int] = (2, 4),
    width: int = 640,
    height: int = 480,
) -> Path:
    """Write `scenes` scenes (index.json, JPEGImages/, Labels/) under root; returns root."""
    root = Path(root)
    ids = []
    for s in range(scenes):
        scene_seed = seed * 100000 + s
        rng = np.random.default_rng(scene_seed)
        img, objs, adjacency = make_scene(rng, width, height, int(rng.integers(objects[0], objects[1] + 1)))
        scene_id = f"{scene_seed:06d}"
        paths = ScenePaths(root, scene_id)
        paths.color.parent.mkdir(parents=True, exist_ok=True)
        paths.label.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(paths.color), cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 95])
        label = SceneLabel(
            scene_id=scene_id,
            seed=scene_seed,
            width=width,
            height=height,
            objects=objs,
            adjacency=adjacency,
            intrinsics={"width": width, "height": height, "fx": 600.0, "fy": 600.0, "cx": width / 2, "cy": height / 2},
            T_base_camera=np.eye(4).tolist(),
        )
        paths.label.write_text(label.to_json())
        ids.append(scene_id)
    DatasetIndex(
        split="synthetic",
        seed=seed,
        objects=objects,
        categories=list(CATEGORIES),
        scene_ids=ids,
        width=width,
        height=height,
    ).save(root)
    return root
