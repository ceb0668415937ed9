"""Sine position encoding of a feature map (DETR / Deformable DETR), plus nothing learned.

Every image in a batch has the network's fixed input size, so there is no padding mask: the
encoding depends only on the map's height and width and is the same for every image.
"""

from __future__ import annotations

import math

import torch
from torch import nn


class PositionEmbeddingSine(nn.Module):
    """(B, C, H, W) → (B, 2·num_feats, H, W): sin/cos of normalised y then x at geometric frequencies."""

    def __init__(self, num_feats: int = 128, temperature: float = 10000.0, scale: float = 2 * math.pi):
        super().__init__()
        self.num_feats = num_feats
        self.temperature = temperature
        self.scale = scale

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, _, h, w = x.shape
        # Pixel centres normalised to (0, scale), Deformable DETR's "− 0.5" convention.
        y = (torch.arange(h, dtype=torch.float32, device=x.device) + 0.5) / h * self.scale
        xs = (torch.arange(w, dtype=torch.float32, device=x.device) + 0.5) / w * self.scale
        dim_t = torch.arange(self.num_feats, dtype=torch.float32, device=x.device)
        dim_t = self.temperature ** (2 * torch.div(dim_t, 2, rounding_mode="floor") / self.num_feats)
        pos_y = y[:, None] / dim_t  # (H, F)
        pos_x = xs[:, None] / dim_t  # (W, F)
        pos_y = torch.stack([pos_y[:, 0::2].sin(), pos_y[:, 1::2].cos()], dim=2).flatten(1)
        pos_x = torch.stack([pos_x[:, 0::2].sin(), pos_x[:, 1::2].cos()], dim=2).flatten(1)
        pos = torch.cat([pos_y[:, None, :].expand(h, w, -1), pos_x[None, :, :].expand(h, w, -1)], dim=2)  # (H, W, 2F)
        return pos.permute(2, 0, 1)[None].expand(b, -1, -1, -1).to(x.dtype)
