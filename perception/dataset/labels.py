"""The twin's per-scene ground truth, one JSON file per scene (`Labels/<id>.json`).

This is the single place that says what a label holds. A scene has objects with an `index`
(1-based, like VMRD's node ids), a category, a 2-D box, an optional instance mask (in
`Masks/<id>.png`, pixel value = object index, 0 = background), the adjacency matrix in object
order with A[i][j] = 1 when object i rests on object j, and grasp rectangles per object in the
grasp-side representation (perception.types.GraspRect).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from perception.types import GraspRect


@dataclass
class ObjectLabel:
    index: int  # 1-based node id, unique within the scene
    category: str
    box_xyxy: list[float]  # pixels, 0-based, x2/y2 exclusive
    instance: str = ""  # shape instance id (the object-wise split keeps instances apart)
    position: list[float] = field(default_factory=list)  # metres, robot base frame
    quaternion: list[float] = field(default_factory=list)  # x, y, z, w
    grasps: list[list[float]] = field(default_factory=list)  # [cx, cy, h, w, theta_deg]

    def grasp_rects(self) -> list[GraspRect]:
        return [GraspRect(*g[:5]) for g in self.grasps]


@dataclass
class SceneLabel:
    scene_id: str
    seed: int
    width: int
    height: int
    objects: list[ObjectLabel]
    adjacency: list[list[int]]  # A[i][j] = 1: objects[i] rests on objects[j]
    intrinsics: dict  # width, height, fx, fy, cx, cy
    T_base_camera: list[list[float]]
    depth_scale_m: float = 0.001  # metres per unit of the 16-bit depth PNG

    def adjacency_array(self) -> np.ndarray:
        return np.asarray(self.adjacency, dtype=np.int64).reshape(len(self.objects), len(self.objects))

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=1, sort_keys=True)

    @staticmethod
    def from_dict(d: dict) -> SceneLabel:
        objects = [ObjectLabel(**o) for o in d["objects"]]
        fields = {k: v for k, v in d.items() if k != "objects"}
        return SceneLabel(objects=objects, **fields)

    @staticmethod
    def load(path: str | Path) -> SceneLabel:
        path = Path(path)
        try:
            return SceneLabel.from_dict(json.loads(path.read_text()))
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise ValueError(f"{path}: not a scene label file ({e})") from e
