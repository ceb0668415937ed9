"""Flip test-time averaging: CSL-YOLO run on the image and its three flips, its outputs averaged per anchor.

The network was trained with horizontal and vertical flips (perception.csl_yolo.data), so each flip of the
input is as likely an image to it. A flip maps the anchor grid onto itself (the input is square and a
whole number of cells wide), so every anchor of a flipped pass has one anchor of the image's own pass it
looked at: the cell mirrored, the same anchor shape. Each flipped pass is mapped back there — its cells
mirrored back, its boxes' centres x → S − x and / or y → S − y, its angle bins θ → −θ where one axis was
flipped (θ is measured in the image plane; both flips together are a half turn, which leaves θ
unchanged modulo 180°) — and the four are averaged: objectness and angle logits, and the boxes in pixels.

Averaging scores is what helps: on the validation piles the best-scoring rectangle of an object is right
more often (see the README's CSL-YOLO section). Quarter turns, also trained on, were measured too and
helped less: the network is less accurate on a turned image.
"""

from __future__ import annotations

import torch

from perception.csl_yolo.model import CslYolo

# (horizontal, vertical): the image itself first.
FLIPS = ((False, False), (True, False), (False, True), (True, True))


def _flip_input(x: torch.Tensor, horizontal: bool, vertical: bool) -> torch.Tensor:
    dims = [d for d, on in ((3, horizontal), (2, vertical)) if on]
    return x.flip(dims) if dims else x


def _angle_mirror(num_angles: int) -> torch.Tensor:
    """Index map of the angle bins under one mirror: bin k is θ = k − 90°, its mirror −θ is bin (180 − k) mod 180."""
    k = torch.arange(num_angles)
    return (num_angles - k) % num_angles


@torch.inference_mode()
def flip_averaged(model: CslYolo, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """x: (1, 3, S, S) in [0, 1] → (boxes (1, N, 4), objectness logits (1, N), angle logits (1, N, 180)) as
    CslYolo.decode gives them for x alone, each the mean over x and its three flips."""
    if x.shape[0] != 1:
        raise ValueError(f"flip_averaged takes one image, got a batch of {x.shape[0]}")
    size = x.shape[-1]
    if x.shape[-2] != size:
        raise ValueError(f"flip_averaged needs a square input, got {x.shape[-1]}×{x.shape[-2]}")
    outputs = model(torch.cat([_flip_input(x, h, v) for h, v in FLIPS]))  # one pass of 4 images
    mirror = _angle_mirror(model.config.num_angles).to(x.device)
    parts = []
    for i, p in enumerate(outputs):
        boxes, obj, ang = model.decode_scale(p, i)  # (4, na, ny, nx, …)
        if size != p.shape[3] * int(model.detect.strides[i]):
            raise ValueError(f"input side {size} is not a whole number of stride-{int(model.detect.strides[i])} cells")
        views = []
        for j, (h, v) in enumerate(FLIPS):
            b, o, a = boxes[j].clone(), obj[j], ang[j]
            if h:
                b[..., 0] = size - b[..., 0]
                b, o, a = b.flip(2), o.flip(2), a.flip(2)
            if v:
                b[..., 1] = size - b[..., 1]
                b, o, a = b.flip(1), o.flip(1), a.flip(1)
            if h != v:
                a = a[..., mirror]
            views.append((b, o, a))
        b, o, a = (torch.stack(z).mean(0) for z in zip(*views, strict=True))
        parts.append((b.reshape(1, -1, 4), o.reshape(1, -1), a.reshape(1, -1, a.shape[-1])))
    return tuple(torch.cat(z, 1) for z in zip(*parts, strict=True))
