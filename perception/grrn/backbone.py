"""ResNet feature extractor (He et al.), written here: no torchvision, no downloaded weights.

Depth 18 / 34 use BasicBlock, 50 uses Bottleneck; `width` scales every stage's channels. The
network returns the maps of stages 2–4 (strides 8, 16, 32), which Deformable DETR's multi-scale
encoder consumes. Normalisation: "frozen_batch" (fixed statistics, what DETR uses on a pretrained
ResNet), "batch", or "group" (what we use when training from scratch with small per-process
batches, where batch statistics would be noisy and differ between DDP ranks).
"""

from __future__ import annotations

import torch
from torch import nn

_LAYERS = {18: (2, 2, 2, 2), 34: (3, 4, 6, 3), 50: (3, 4, 6, 3)}


class FrozenBatchNorm2d(nn.Module):
    """BatchNorm with fixed statistics and affine parameters (buffers, never trained)."""

    def __init__(self, channels: int, eps: float = 1e-5):
        super().__init__()
        self.eps = eps
        self.register_buffer("weight", torch.ones(channels))
        self.register_buffer("bias", torch.zeros(channels))
        self.register_buffer("running_mean", torch.zeros(channels))
        self.register_buffer("running_var", torch.ones(channels))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        scale = self.weight * (self.running_var + self.eps).rsqrt()
        shift = self.bias - self.running_mean * scale
        return x * scale[None, :, None, None] + shift[None, :, None, None]


def group_count(channels: int) -> int:
    """GroupNorm groups: 32 as usual, fewer for narrow layers so that each group has ≥ 4 channels."""
    g = min(32, max(1, channels // 4))
    while channels % g:
        g -= 1
    return g


def make_norm(kind: str, channels: int) -> nn.Module:
    if kind == "frozen_batch":
        return FrozenBatchNorm2d(channels)
    if kind == "batch":
        return nn.BatchNorm2d(channels)
    if kind == "group":
        return nn.GroupNorm(group_count(channels), channels)
    raise ValueError(f"unknown norm {kind!r}, expected 'frozen_batch', 'batch' or 'group'")


def _conv3x3(cin: int, cout: int, stride: int = 1) -> nn.Conv2d:
    return nn.Conv2d(cin, cout, 3, stride=stride, padding=1, bias=False)


def _conv1x1(cin: int, cout: int, stride: int = 1) -> nn.Conv2d:
    return nn.Conv2d(cin, cout, 1, stride=stride, bias=False)


class BasicBlock(nn.Module):
    expansion = 1

    def __init__(self, cin: int, planes: int, stride: int, norm: str):
        super().__init__()
        self.conv1 = _conv3x3(cin, planes, stride)
        self.bn1 = make_norm(norm, planes)
        self.conv2 = _conv3x3(planes, planes)
        self.bn2 = make_norm(norm, planes)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = _shortcut(cin, planes * self.expansion, stride, norm)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return self.relu(out + self.downsample(x))

    def last_norm(self) -> nn.Module:
        return self.bn2


class Bottleneck(nn.Module):
    expansion = 4

    def __init__(self, cin: int, planes: int, stride: int, norm: str):
        super().__init__()
        self.conv1 = _conv1x1(cin, planes)
        self.bn1 = make_norm(norm, planes)
        self.conv2 = _conv3x3(planes, planes, stride)  # stride on the 3×3, as in ResNet v1.5
        self.bn2 = make_norm(norm, planes)
        self.conv3 = _conv1x1(planes, planes * self.expansion)
        self.bn3 = make_norm(norm, planes * self.expansion)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = _shortcut(cin, planes * self.expansion, stride, norm)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.relu(self.bn2(self.conv2(out)))
        out = self.bn3(self.conv3(out))
        return self.relu(out + self.downsample(x))

    def last_norm(self) -> nn.Module:
        return self.bn3


def _shortcut(cin: int, cout: int, stride: int, norm: str) -> nn.Module:
    if stride == 1 and cin == cout:
        return nn.Identity()
    return nn.Sequential(_conv1x1(cin, cout, stride), make_norm(norm, cout))


class ResNet(nn.Module):
    """ResNet-18/34/50 trunk returning stages 2–4 (strides 8, 16, 32)."""

    def __init__(self, depth: int = 50, width: float = 1.0, norm: str = "frozen_batch"):
        super().__init__()
        if depth not in _LAYERS:
            raise ValueError(f"ResNet depth {depth} is not one of {sorted(_LAYERS)}")
        block = Bottleneck if depth >= 50 else BasicBlock
        planes = [max(8, int(round(c * width))) for c in (64, 128, 256, 512)]
        stem = planes[0]
        self.conv1 = nn.Conv2d(3, stem, 7, stride=2, padding=3, bias=False)
        self.bn1 = make_norm(norm, stem)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(3, stride=2, padding=1)
        cin = stem
        stages = []
        for i, (p, n) in enumerate(zip(planes, _LAYERS[depth], strict=True)):
            blocks = []
            for k in range(n):
                blocks.append(block(cin, p, 2 if (k == 0 and i > 0) else 1, norm))
                cin = p * block.expansion
            stages.append(nn.Sequential(*blocks))
        self.layer1, self.layer2, self.layer3, self.layer4 = stages
        self.num_channels = [p * block.expansion for p in planes[1:]]  # of the returned maps
        self.strides = [8, 16, 32]
        self._init_weights(norm)

    def _init_weights(self, norm: str) -> None:
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
        if norm != "frozen_batch":
            # Zero-γ on each residual branch's last norm: every block starts as the identity,
            # which is what lets a deep ResNet train from scratch at a high learning rate.
            for m in self.modules():
                if isinstance(m, BasicBlock | Bottleneck):
                    nn.init.zeros_(m.last_norm().weight)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
        c2 = self.layer1(x)
        c3 = self.layer2(c2)
        c4 = self.layer3(c3)
        c5 = self.layer4(c4)
        return [c3, c4, c5]


# ImageNet statistics: the input normalisation every ResNet recipe uses.
PIXEL_MEAN = (0.485, 0.456, 0.406)
PIXEL_STD = (0.229, 0.224, 0.225)
