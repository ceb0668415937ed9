"""Training options for CSL-YOLO, kept free of torch so the CLI can build its parsers quickly.

Also the names shared by the model and the CSL module: model sizes (YOLOv5's depth and width
multiples) and CSL window kinds.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

# depth multiple, width multiple (YOLOv5 v6.0)
SIZES: dict[str, tuple[float, float]] = {"n": (0.33, 0.25), "s": (0.33, 0.50), "m": (0.67, 0.75), "l": (1.0, 1.0)}
WINDOWS = ("gaussian", "triangle", "rectangular")

PAPER_LR = 1e-4  # §4.3: "Adam optimization at a learning rate of 0.0001"


@dataclass
class TrainArgs:
    data: str
    out: str
    size: str = "n"
    radius: float = 6.0
    window: str = "gaussian"
    epochs: int = 100
    img: int = 320
    batch: int = 16
    lr: float = PAPER_LR
    lr_final: float = 0.01  # cosine decay to lr · lr_final
    warmup_epochs: float = 3.0
    weight_decay: float = 5e-4
    seed: int = 0
    workers: int = 0
    checkpoint_dir: str = ""
    resume: bool = False
    init: str = ""  # start from these weights (a fine-tune); their config (anchors included) is kept
    anchors: str = "auto"  # "auto" (fit to the data) or "yolov5"
    augment: bool = True
    box_weight: float = 0.05
    obj_weight: float = 1.0
    angle_weight: float = 0.5
    max_steps: int = 0  # stop after this many optimiser steps in total (0 = no limit); for tests and timing
    progress: bool = True

    def validate(self) -> None:
        """Raise ValueError naming the option when a value is out of range."""
        if self.size not in SIZES:
            raise ValueError(f"--size: expected one of {', '.join(SIZES)}, got {self.size!r}")
        if self.window not in WINDOWS:
            raise ValueError(f"--window: expected one of {', '.join(WINDOWS)}, got {self.window!r}")
        if not self.radius > 0:
            raise ValueError(f"--radius: must be > 0, got {self.radius}")
        if self.img < 64 or self.img % 32:
            raise ValueError(f"--img: must be a multiple of 32 and at least 64, got {self.img}")
        for name in ("epochs", "batch"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}: must be at least 1, got {getattr(self, name)}")
        if not self.lr > 0:
            raise ValueError(f"--lr: must be > 0, got {self.lr}")
        if self.workers < 0 or self.max_steps < 0 or self.warmup_epochs < 0:
            raise ValueError("--workers, --max-steps and --warmup-epochs must not be negative")
        if self.anchors not in ("auto", "yolov5"):
            raise ValueError(f"--anchors: expected auto or yolov5, got {self.anchors!r}")
        if self.init and not self.init.endswith(".safetensors"):
            raise ValueError(f"--init: expected a FILE.safetensors path, got {self.init!r}")
        if not self.out.endswith(".safetensors"):
            raise ValueError(f"--out: expected a FILE.safetensors path, got {self.out!r}")

    def checkpoint_path(self) -> Path:
        if self.checkpoint_dir:
            return Path(self.checkpoint_dir) / "last.safetensors"
        return Path("checkpoints") / "csl-yolo" / Path(self.out).stem / "last.safetensors"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The training options (shared by this module's main and `executive train csl-yolo`)."""
    d = TrainArgs(data="", out="")
    parser.add_argument("--data", required=True, help="twin dataset directory (index.json, JPEGImages, Labels)")
    parser.add_argument("--out", required=True, help="where to write the weights, FILE.safetensors (+ FILE.json)")
    parser.add_argument("--size", default=d.size, help="model size: n | s | m | l (default n)")
    parser.add_argument("--radius", type=float, default=d.radius, help="CSL window radius r in degrees (default 6)")
    parser.add_argument("--window", default=d.window, help="CSL window: gaussian | triangle | rectangular")
    parser.add_argument("--epochs", type=int, default=d.epochs)
    parser.add_argument("--img", type=int, default=d.img, help="square input size in pixels (default 320)")
    parser.add_argument("--batch", type=int, default=d.batch, help="images per step and process")
    parser.add_argument("--lr", type=float, default=d.lr, help="Adam learning rate (paper: 1e-4)")
    parser.add_argument("--warmup-epochs", type=float, default=d.warmup_epochs)
    parser.add_argument("--seed", type=int, default=d.seed)
    parser.add_argument("--workers", type=int, default=d.workers, help="data-loading processes (default 0)")
    parser.add_argument("--checkpoint-dir", default="", help="default checkpoints/csl-yolo/<out stem>")
    parser.add_argument("--resume", action="store_true", help="continue from the last checkpoint if there is one")
    parser.add_argument("--init", default="", metavar="FILE.safetensors",
                        help="start from these weights (fine-tune, e.g. on relabelled data); ignored when resuming")
    parser.add_argument("--anchors", default=d.anchors, help="auto (k-means on the data) | yolov5")
    parser.add_argument("--no-augment", dest="augment", action="store_false")
    parser.add_argument("--box-weight", type=float, default=d.box_weight, help="λ_bbox of eq. 11")
    parser.add_argument("--obj-weight", type=float, default=d.obj_weight, help="λ_conf of eq. 11")
    parser.add_argument("--angle-weight", type=float, default=d.angle_weight, help="λ_θ of eq. 11")
    parser.add_argument("--max-steps", type=int, default=0, help="stop after N steps (0: train all epochs)")
    parser.add_argument("--quiet", dest="progress", action="store_false", help="no progress bar")


def args_from_namespace(ns: argparse.Namespace) -> TrainArgs:
    fields = TrainArgs.__dataclass_fields__
    args = TrainArgs(**{k: getattr(ns, k) for k in fields if hasattr(ns, k)})
    args.validate()
    return args
