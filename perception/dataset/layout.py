"""Where a twin dataset keeps its files. One place, so writers and readers agree.

    DIR/index.json                 what the dataset holds (split, seeds, categories, scene ids)
    DIR/JPEGImages/<id>.jpg        colour, 640×480 by default (VMRD's folder name)
    DIR/Depth/<id>.png             16-bit depth in millimetres (0 = no reading)
    DIR/Masks/<id>.png             8-bit instance mask, pixel = object index (1-based), 0 = none
    DIR/Annotations/<id>.xml       VMRD-style objects with index / father / children
    DIR/Grasps/<id>.txt            VMRD-style grasps: x1 y1 … x4 y4 object-index
    DIR/Cornell/pcd<id>cpos.txt    Cornell-style positive rectangles (4 lines of "x y" each)
    DIR/Labels/<id>.json           the full ground truth (perception.dataset.labels.SceneLabel)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

FORMAT = "twin-piles/1"


@dataclass
class DatasetIndex:
    split: str
    seed: int
    objects: tuple[int, int]
    categories: list[str]
    scene_ids: list[str]
    width: int = 640
    height: int = 480
    extra: dict = field(default_factory=dict)

    def save(self, root: Path) -> None:
        d = {
            "format": FORMAT,
            "split": self.split,
            "seed": self.seed,
            "objects": list(self.objects),
            "categories": self.categories,
            "width": self.width,
            "height": self.height,
            "scenes": self.scene_ids,
            "extra": self.extra,
        }
        (Path(root) / "index.json").write_text(json.dumps(d, indent=1))

    @staticmethod
    def load(root: str | Path) -> DatasetIndex:
        path = Path(root) / "index.json"
        try:
            d = json.loads(path.read_text())
        except OSError as e:
            raise ValueError(f"{path}: cannot read the dataset index ({e.strerror})") from e
        except ValueError as e:
            raise ValueError(f"{path}: not JSON ({e})") from e
        if not isinstance(d, dict):
            raise ValueError(f"{path}: expected a JSON object, got {type(d).__name__}")
        if d.get("format") != FORMAT:
            raise ValueError(f"{path}: field 'format' is {d.get('format')!r}, expected {FORMAT!r}")
        try:
            return DatasetIndex(
                split=str(d["split"]),
                seed=int(d["seed"]),
                objects=tuple(int(x) for x in d["objects"]),
                categories=[str(c) for c in d["categories"]],
                scene_ids=[str(s) for s in d["scenes"]],
                width=int(d.get("width", 640)),
                height=int(d.get("height", 480)),
                extra=dict(d.get("extra", {})),
            )
        except KeyError as e:
            raise ValueError(f"{path}: missing field {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise ValueError(f"{path}: malformed field ({e})") from None


@dataclass(frozen=True)
class ScenePaths:
    root: Path
    scene_id: str

    @property
    def color(self) -> Path:
        return self.root / "JPEGImages" / f"{self.scene_id}.jpg"

    @property
    def depth(self) -> Path:
        return self.root / "Depth" / f"{self.scene_id}.png"

    @property
    def mask(self) -> Path:
        return self.root / "Masks" / f"{self.scene_id}.png"

    @property
    def vmrd_xml(self) -> Path:
        return self.root / "Annotations" / f"{self.scene_id}.xml"

    @property
    def vmrd_grasps(self) -> Path:
        return self.root / "Grasps" / f"{self.scene_id}.txt"

    @property
    def cornell_cpos(self) -> Path:
        return self.root / "Cornell" / f"pcd{self.scene_id}cpos.txt"

    @property
    def label(self) -> Path:
        return self.root / "Labels" / f"{self.scene_id}.json"

    def make_dirs(self) -> None:
        for p in (self.color, self.depth, self.mask, self.vmrd_xml, self.vmrd_grasps, self.cornell_cpos, self.label):
            p.parent.mkdir(parents=True, exist_ok=True)
