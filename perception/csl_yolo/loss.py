"""CSL-YOLO loss (paper eq. 11): λ_bbox·CIoU + λ_conf·BCE(objectness) + λ_θ·BCE(angle logits, CSL).

No class loss: grasps have no category. The box term treats (cx, cy, w, h) as an axis-aligned
box (the angle is learned only by the CSL classification), as YOLOv5-based oriented detectors do.

Target assignment is YOLOv5's: on every scale, a ground truth goes to each anchor whose (w, h)
ratio to it is within `anchor_t` in both directions, in its own grid cell and the two nearest
neighbouring cells (offset 0.5); the objectness target is the (detached, clamped) CIoU of the
matched prediction. Objectness is balanced across scales by (4.0, 1.0, 0.4).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import torch
from torch import nn

from perception.csl_yolo import csl


@dataclass
class LossWeights:
    """Hyper-parameters of eq. 11 (YOLOv5's defaults for box and objectness)."""

    box: float = 0.05
    obj: float = 1.0
    angle: float = 0.5
    anchor_t: float = 4.0
    balance: tuple[float, float, float] = (4.0, 1.0, 0.4)

    def to_dict(self) -> dict:
        return asdict(self)


def bbox_ciou(b1: torch.Tensor, b2: torch.Tensor, eps: float = 1e-7) -> torch.Tensor:
    """Complete IoU of boxes (…, 4) given as (cx, cy, w, h)."""
    (x1, y1, w1, h1), (x2, y2, w2, h2) = b1.unbind(-1), b2.unbind(-1)
    b1x1, b1x2, b1y1, b1y2 = x1 - w1 / 2, x1 + w1 / 2, y1 - h1 / 2, y1 + h1 / 2
    b2x1, b2x2, b2y1, b2y2 = x2 - w2 / 2, x2 + w2 / 2, y2 - h2 / 2, y2 + h2 / 2
    inter = (torch.min(b1x2, b2x2) - torch.max(b1x1, b2x1)).clamp(0) * (
        torch.min(b1y2, b2y2) - torch.max(b1y1, b2y1)
    ).clamp(0)
    union = w1 * h1 + w2 * h2 - inter + eps
    iou = inter / union
    cw = torch.max(b1x2, b2x2) - torch.min(b1x1, b2x1)
    ch = torch.max(b1y2, b2y2) - torch.min(b1y1, b2y1)
    c2 = cw**2 + ch**2 + eps
    rho2 = (x2 - x1) ** 2 + (y2 - y1) ** 2
    v = (4 / math.pi**2) * (torch.atan(w2 / (h2 + eps)) - torch.atan(w1 / (h1 + eps))) ** 2
    with torch.no_grad():
        alpha = v / (v - iou + (1 + eps))
    return iou - (rho2 / c2 + v * alpha)


class CslYoloLoss:
    """Callable: (raw outputs per scale, targets (N, 6) [image, cx, cy, w, h, θ] in input pixels)
    → (total loss scaled by batch size as in YOLOv5, dict of detached parts)."""

    def __init__(self, anchors: torch.Tensor, strides: torch.Tensor, img_size: int, radius: float = 6.0,
                 window: str = "gaussian", weights: LossWeights | None = None):
        self.anchors = anchors.detach().float()  # (nl, na, 2) pixels
        self.strides = strides.detach().float()
        self.nl, self.na = self.anchors.shape[:2]
        self.radius, self.window = radius, window
        self.w = weights or LossWeights()
        self.obj_scale = (img_size / 640.0) ** 2 * 3 / self.nl  # fewer cells at small inputs
        self.bce = nn.BCEWithLogitsLoss()

    def build_targets(self, outputs: list[torch.Tensor], targets: torch.Tensor):
        nt = targets.shape[0]
        ai = torch.arange(self.na, dtype=targets.dtype).view(self.na, 1).repeat(1, nt)
        t_all = torch.cat((targets.repeat(self.na, 1, 1), ai[..., None]), 2)  # (na, nt, 7)
        g = 0.5
        off = torch.tensor([[0, 0], [1, 0], [0, 1], [-1, 0], [0, -1]], dtype=targets.dtype) * g
        result = []
        for i, p in enumerate(outputs):
            ny, nx = p.shape[2], p.shape[3]
            stride = float(self.strides[i])
            anchors = self.anchors[i] / stride  # grid units
            gain = torch.ones(7, dtype=targets.dtype)
            gain[1:5] = 1.0 / stride
            t = t_all * gain
            if nt:
                r = t[..., 3:5] / anchors[:, None]
                keep = torch.max(r, 1 / r).max(2)[0] < self.w.anchor_t
                t = t[keep]
                gxy = t[:, 1:3]
                gxi = torch.tensor([nx, ny], dtype=targets.dtype) - gxy
                j, k = ((gxy % 1 < g) & (gxy > 1)).T
                l, m = ((gxi % 1 < g) & (gxi > 1)).T
                sel = torch.stack((torch.ones_like(j), j, k, l, m))
                t = t.repeat((5, 1, 1))[sel]
                offsets = (torch.zeros_like(gxy)[None] + off[:, None])[sel]
            else:
                t = t_all[0]
                offsets = torch.zeros((0, 2), dtype=targets.dtype)
            b, a = t[:, 0].long(), t[:, 6].long()
            gxy, gwh = t[:, 1:3], t[:, 3:5]
            gij = (gxy - offsets).long()
            gi, gj = gij[:, 0].clamp(0, nx - 1), gij[:, 1].clamp(0, ny - 1)
            tbox = torch.cat((gxy - torch.stack((gi, gj), 1), gwh), 1)
            result.append(((b, a, gj, gi), tbox, anchors[a], t[:, 5]))
        return result

    def __call__(self, outputs: list[torch.Tensor], targets: torch.Tensor) -> tuple[torch.Tensor, dict]:
        targets = targets.detach().float()
        lbox = outputs[0].new_zeros(())
        lobj = outputs[0].new_zeros(())
        lang = outputs[0].new_zeros(())
        for i, (p, ((b, a, gj, gi), tbox, anch, theta)) in enumerate(zip(outputs, self.build_targets(outputs, targets),
                                                                           strict=True)):
            tobj = torch.zeros(p.shape[:4], dtype=p.dtype)
            if b.shape[0]:
                ps = p[b, a, gj, gi]
                pxy = ps[:, :2].sigmoid() * 2 - 0.5
                pwh = (ps[:, 2:4].sigmoid() * 2) ** 2 * anch
                iou = bbox_ciou(torch.cat((pxy, pwh), 1), tbox)
                lbox = lbox + (1.0 - iou).mean()
                tobj[b, a, gj, gi] = iou.detach().clamp(0).to(tobj.dtype)
                target_csl = csl.encode(theta, self.radius, self.window).to(ps.dtype)
                lang = lang + self.bce(ps[:, 5:], target_csl)
            lobj = lobj + self.bce(p[..., 4], tobj) * self.w.balance[i]
        lbox = lbox * self.w.box
        lobj = lobj * self.w.obj * self.obj_scale
        lang = lang * self.w.angle
        bs = outputs[0].shape[0]
        total = (lbox + lobj + lang) * bs
        return total, {"box": lbox.item(), "obj": lobj.item(), "angle": lang.item()}
