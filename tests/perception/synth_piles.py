"""A tiny stand-in for the twin dataset, in its exact layout (perception.dataset.layout).

Each scene is a few drawn bars on a plain background; a bar drawn later that overlaps an earlier
one "rests on" it. Grasps cross each bar: closing axis perpendicular to the bar, opening a bit
wider than the bar, at several points along it. Deterministic for a given seed.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from perception.dataset.cornell import write_cornell_cpos
from perception.dataset.labels import ObjectLabel, SceneLabel
from perception.dataset.layout import DatasetIndex, ScenePaths
from perception.dataset.vmrd import write_vmrd_grasps, write_vmrd_xml
from perception.types import GraspRect, wrap_angle_deg


def _bar_polygon(cx: float, cy: float, length: float, thick: float, phi_deg: float) -> np.ndarray:
    return GraspRect(cx, cy, h=thick, w=length, theta_deg=phi_deg).corners()


def make_scene(scene_id: str, seed: int, width: int = 160, height: int = 120, n_objects: int = 3):
    rng = np.random.default_rng(seed)
    img = np.full((height, width, 3), (90, 110, 100), np.uint8)
    objects, polys = [], []
    for k in range(n_objects):
        length, thick = rng.uniform(0.35, 0.55) * min(width, height), rng.uniform(9, 14)
        phi = float(rng.integers(-90, 90))
        cx, cy = rng.uniform(0.3, 0.7) * width, rng.uniform(0.3, 0.7) * height
        poly = _bar_polygon(cx, cy, length, thick, phi)
        colour = tuple(int(c) for c in rng.integers(130, 255, 3))
        cv2.fillPoly(img, [np.round(poly).astype(np.int32)], colour, lineType=cv2.LINE_AA)
        u = np.array([math.cos(math.radians(phi)), math.sin(math.radians(phi))])
        grasps = []
        for s in np.linspace(-0.3, 0.3, 3) * length:
            gx, gy = np.array([cx, cy]) + s * u
            grasps.append([float(gx), float(gy), 6.0, float(thick + 8), wrap_angle_deg(phi + 90)])
        x1, y1 = np.floor(poly.min(axis=0)).clip(0)
        x2, y2 = np.ceil(poly.max(axis=0)).clip(max=[width, height])
        objects.append(ObjectLabel(index=k + 1, category="bar", box_xyxy=[float(x1), float(y1), float(x2), float(y2)],
                                   instance=f"bar{k}", grasps=grasps))
        polys.append(poly)
    n = len(objects)
    adjacency = [[0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i):
            inter, _ = cv2.intersectConvexConvex(polys[i].astype(np.float32), polys[j].astype(np.float32))
            if inter > 1.0:
                adjacency[i][j] = 1  # i was drawn later, on top of j
    label = SceneLabel(scene_id=scene_id, seed=seed, width=width, height=height, objects=objects,
                       adjacency=adjacency, intrinsics={"width": width, "height": height, "fx": 100.0, "fy": 100.0,
                                                        "cx": width / 2, "cy": height / 2},
                       T_base_camera=np.eye(4).tolist())
    return img, label


def make_dataset(root: Path, n_scenes: int = 4, seed: int = 0, width: int = 160, height: int = 120,
                 split: str = "train") -> Path:
    root = Path(root)
    ids = []
    for k in range(n_scenes):
        sid = f"{k:06d}"
        img, label = make_scene(sid, seed + k, width, height, n_objects=2 + k % 2)
        paths = ScenePaths(root, sid)
        paths.make_dirs()
        cv2.imwrite(str(paths.color), cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 95])
        paths.label.write_text(label.to_json())
        write_vmrd_xml(paths.vmrd_xml, label, paths.color.name)
        write_vmrd_grasps(paths.vmrd_grasps, label)
        write_cornell_cpos(paths.cornell_cpos, [r for o in label.objects for r in o.grasp_rects()])
        ids.append(sid)
    DatasetIndex(split=split, seed=seed, objects=(2, 3), categories=["bar"], scene_ids=ids, width=width,
                 height=height).save(root)
    return root
