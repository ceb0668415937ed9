"""CSL-YOLO: the YOLOv5 v6.0 network with a 180-way angle classification per anchor (paper §3.3).

Backbone (Conv/C3/SPPF, strides 2…32), FPN top-down + PAN bottom-up neck, and a detection head
on three scales (strides 8, 16, 32) with 3 anchors each. Every anchor predicts
    4 box values (cx, cy, w, h as if the rectangle were axis-aligned, YOLOv5's parametrisation),
    1 objectness logit, and `num_angles` (180) angle logits, bin k ↔ θ = k − 90°.
The box's w runs along θ (the closing axis) and h across it, as in perception.types.GraspRect.

Sizes follow YOLOv5's depth/width multipliers; `build(size)` makes one.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import torch
from torch import nn

from perception.csl_yolo.common import C3, SPPF, Conv
from perception.csl_yolo.options import SIZES, WINDOWS

STRIDES = (8, 16, 32)
# YOLOv5's COCO anchors (w, h in pixels at 640 input); training usually replaces them with
# anchors fitted to the data (perception.csl_yolo.anchors).
YOLOV5_ANCHORS_640 = [
    [[10, 13], [16, 30], [33, 23]],
    [[30, 61], [62, 45], [59, 119]],
    [[116, 90], [156, 198], [373, 326]],
]


def default_anchors(img_size: int) -> list[list[list[float]]]:
    s = img_size / 640.0
    return [[[w * s, h * s] for w, h in level] for level in YOLOV5_ANCHORS_640]


@dataclass
class CslYoloConfig:
    """Everything needed to rebuild the network and interpret its outputs (stored with the weights)."""

    size: str = "n"
    img_size: int = 320
    num_angles: int = 180
    radius: float = 6.0
    window: str = "gaussian"
    anchors: list = field(default_factory=list)  # 3 levels × 3 × (w, h), pixels at img_size

    def __post_init__(self) -> None:
        if self.size not in SIZES:
            raise ValueError(f"size must be one of {sorted(SIZES)}, got {self.size!r}")
        if self.img_size < 64 or self.img_size % 32:
            raise ValueError(f"img_size must be a multiple of 32 and ≥ 64, got {self.img_size}")
        if self.num_angles != 180:
            raise ValueError(f"num_angles must be 180 (θ ∈ {{−90°, …, 89°}}), got {self.num_angles}")
        if not self.radius > 0:
            raise ValueError(f"radius must be > 0, got {self.radius}")
        if self.window not in WINDOWS:
            raise ValueError(f"window must be one of {WINDOWS}, got {self.window!r}")
        if not self.anchors:
            self.anchors = default_anchors(self.img_size)
        a = torch.as_tensor(self.anchors, dtype=torch.float64)
        if a.shape != (3, 3, 2) or not bool((a > 0).all()):
            raise ValueError(f"anchors must be 3 levels × 3 positive (w, h) pairs, got shape {tuple(a.shape)}")
        self.anchors = a.tolist()

    def to_dict(self) -> dict:
        return asdict(self)

    @staticmethod
    def from_dict(d: dict) -> CslYoloConfig:
        known = {"size", "img_size", "num_angles", "radius", "window", "anchors"}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown config fields {sorted(unknown)}")
        return CslYoloConfig(**d)


def _ch(c: int, width: float) -> int:
    """Channels after the width multiple, rounded up to a multiple of 8 (YOLOv5's make_divisible)."""
    return int(math.ceil(c * width / 8) * 8)


def _n(n: int, depth: float) -> int:
    return max(round(n * depth), 1)


class Detect(nn.Module):
    """One 1×1 conv per scale → (B, na, ny, nx, 5 + num_angles)."""

    def __init__(self, channels: tuple[int, int, int], anchors: torch.Tensor, num_angles: int):
        super().__init__()
        self.na = anchors.shape[1]
        self.no = 5 + num_angles
        self.register_buffer("anchors", anchors.clone().float())  # (nl, na, 2) pixels
        self.register_buffer("strides", torch.tensor(STRIDES, dtype=torch.float32))
        self.m = nn.ModuleList(nn.Conv2d(c, self.na * self.no, 1) for c in channels)
        self._init_biases()

    def _init_biases(self) -> None:
        # YOLOv5's priors: ~8 objects per 640² image for objectness, and a small prior for each
        # angle bin so 180 mostly-zero BCE targets do not swamp the first steps.
        for conv, s in zip(self.m, STRIDES, strict=True):
            b = conv.bias.view(self.na, -1)
            with torch.no_grad():
                b[:, 4] += math.log(8 / (640 / s) ** 2)
                b[:, 5:] += math.log(0.01 / 0.99)

    def forward(self, feats: list[torch.Tensor]) -> list[torch.Tensor]:
        out = []
        for conv, x in zip(self.m, feats, strict=True):
            b, _, ny, nx = x.shape
            out.append(conv(x).view(b, self.na, self.no, ny, nx).permute(0, 1, 3, 4, 2).contiguous())
        return out


class CslYolo(nn.Module):
    def __init__(self, config: CslYoloConfig):
        super().__init__()
        self.config = config
        depth, width = SIZES[config.size]
        c = {k: _ch(k, width) for k in (64, 128, 256, 512, 1024)}
        n3, n6, n9 = _n(3, depth), _n(6, depth), _n(9, depth)
        # backbone
        self.b0 = Conv(3, c[64], 6, 2, 2)  # P1/2
        self.b1 = Conv(c[64], c[128], 3, 2)  # P2/4
        self.b2 = C3(c[128], c[128], n3)
        self.b3 = Conv(c[128], c[256], 3, 2)  # P3/8
        self.b4 = C3(c[256], c[256], n6)
        self.b5 = Conv(c[256], c[512], 3, 2)  # P4/16
        self.b6 = C3(c[512], c[512], n9)
        self.b7 = Conv(c[512], c[1024], 3, 2)  # P5/32
        self.b8 = C3(c[1024], c[1024], n3)
        self.b9 = SPPF(c[1024], c[1024], 5)
        # FPN (top-down)
        self.h10 = Conv(c[1024], c[512], 1, 1)
        self.h13 = C3(c[512] * 2, c[512], n3, shortcut=False)
        self.h14 = Conv(c[512], c[256], 1, 1)
        self.h17 = C3(c[256] * 2, c[256], n3, shortcut=False)  # P3 out
        # PAN (bottom-up)
        self.h18 = Conv(c[256], c[256], 3, 2)
        self.h20 = C3(c[256] * 2, c[512], n3, shortcut=False)  # P4 out
        self.h21 = Conv(c[512], c[512], 3, 2)
        self.h23 = C3(c[512] * 2, c[1024], n3, shortcut=False)  # P5 out
        self.up = nn.Upsample(scale_factor=2, mode="nearest")
        anchors = torch.tensor(config.anchors, dtype=torch.float32)
        self.detect = Detect((c[256], c[512], c[1024]), anchors, config.num_angles)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        """x: (B, 3, S, S) in [0, 1] → raw outputs per scale, each (B, na, S/stride, S/stride, 185)."""
        x = self.b2(self.b1(self.b0(x)))
        p3 = self.b4(self.b3(x))
        p4 = self.b6(self.b5(p3))
        p5 = self.b9(self.b8(self.b7(p4)))
        t10 = self.h10(p5)
        t14 = self.h14(self.h13(torch.cat((self.up(t10), p4), 1)))
        o3 = self.h17(torch.cat((self.up(t14), p3), 1))
        o4 = self.h20(torch.cat((self.h18(o3), t14), 1))
        o5 = self.h23(torch.cat((self.h21(o4), t10), 1))
        return self.detect([o3, o4, o5])

    def decode(self, outputs: list[torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Raw outputs → (boxes (B, N, 4) cx, cy, w, h in input pixels, objectness logits (B, N),
        angle logits (B, N, 180)), all scales concatenated."""
        scales = [self.decode_scale(p, i) for i, p in enumerate(outputs)]
        b = outputs[0].shape[0]
        return tuple(torch.cat([part.reshape(b, -1, *part.shape[4:]) for part in parts], 1)
                     for parts in zip(*scales, strict=True))

    def decode_scale(self, p: torch.Tensor, i: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """One scale's raw output (B, na, ny, nx, 185) → its anchors' boxes (B, na, ny, nx, 4: cx, cy, w, h in input
        pixels), objectness logits (B, na, ny, nx) and angle logits (B, na, ny, nx, 180), on the anchor grid."""
        na, ny, nx = p.shape[1:4]
        yv, xv = torch.meshgrid(torch.arange(ny, device=p.device), torch.arange(nx, device=p.device), indexing="ij")
        grid = torch.stack((xv, yv), -1).view(1, 1, ny, nx, 2).float()
        stride = self.detect.strides[i]
        anchor = self.detect.anchors[i].view(1, na, 1, 1, 2)
        xy = (p[..., :2].sigmoid() * 2 - 0.5 + grid) * stride
        wh = (p[..., 2:4].sigmoid() * 2) ** 2 * anchor
        return torch.cat((xy, wh), -1), p[..., 4], p[..., 5:]

    def fuse(self) -> CslYolo:
        """Fold every BN into its conv (inference speed); returns self."""
        for m in self.modules():
            if isinstance(m, Conv):
                m.fuse()
        return self


def build(size: str = "n", **config) -> CslYolo:
    """A fresh CSL-YOLO of the given size ('n', 's', 'm', 'l'); extra keys go to CslYoloConfig."""
    return CslYolo(CslYoloConfig(size=size, **config))
