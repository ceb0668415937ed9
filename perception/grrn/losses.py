"""GrRN's training loss, paper eq. 4–8, on Hungarian-matched queries.

    L_total = λ_class L_class + λ_l1 L_l1 + λ_GIoU L_GIoU + λ_adj L_adj          (eq. 8)

- L_class (eq. 4): `cls_loss = "ce"` is the paper's weighted cross-entropy over classes + "no
  object" (weight 0.01); `cls_loss = "focal"` is Deformable DETR's sigmoid focal loss (α 0.25,
  γ 2) / number of boxes, which converges faster when trained from scratch — twin-small uses it.
- L_l1 (eq. 5) on normalised cxcywh and L_GIoU (eq. 6) as 1 − GIoU, each / number of boxes.
- The three detection terms are applied to every decoder layer's output (auxiliary losses),
  each layer matched on its own.
- L_adj (eq. 7): binary cross-entropy between A_m — the rows and columns of A_p at the queries
  matched to ground-truth objects 1…n, in ground-truth order — and the ground-truth adjacency,
  averaged over the off-diagonal entries (an object never rests on itself, eq. 1).
"""

from __future__ import annotations

import torch
import torch.distributed as dist
import torch.nn.functional as F
from torch import nn

from perception.grrn.box_ops import box_cxcywh_to_xyxy, generalized_box_iou
from perception.grrn.config import GrrnConfig
from perception.grrn.matcher import HungarianMatcher, build_matcher


def sigmoid_focal_loss(logits: torch.Tensor, targets: torch.Tensor, num_boxes: float, alpha: float, gamma: float):
    """Σ focal loss over queries and classes / num_boxes (RetinaNet's form)."""
    p = logits.sigmoid()
    ce = F.binary_cross_entropy_with_logits(logits, targets, reduction="none")
    p_t = p * targets + (1 - p) * (1 - targets)
    loss = ce * (1 - p_t) ** gamma
    if alpha >= 0:
        loss = (alpha * targets + (1 - alpha) * (1 - targets)) * loss
    return loss.sum() / num_boxes


def adjacency_bce(adj_logits: torch.Tensor, indices: list, targets: list[dict]) -> torch.Tensor:
    """Eq. 7 on A_m = A_p[matched, matched], diagonal excluded, mean over the entries used.

    adj_logits (B, q, q) are the logits of A_p; targets[b]["adjacency"] is (n, n) with
    A[i, j] = 1 when object i rests on object j."""
    total = adj_logits.sum() * 0.0  # keeps the graph connected when no image has two objects
    count = 0
    for b, (q_idx, t_idx) in enumerate(indices):
        n = len(q_idx)
        if n < 2:
            continue
        a_gt = targets[b]["adjacency"][t_idx][:, t_idx].to(adj_logits.dtype)
        a_m = adj_logits[b][q_idx][:, q_idx]
        off_diagonal = ~torch.eye(n, dtype=torch.bool, device=adj_logits.device)
        total = total + F.binary_cross_entropy_with_logits(a_m[off_diagonal], a_gt[off_diagonal], reduction="sum")
        count += n * (n - 1)
    return total / max(count, 1)


class GrrnLoss(nn.Module):
    def __init__(self, cfg: GrrnConfig, matcher: HungarianMatcher | None = None):
        super().__init__()
        self.cfg = cfg
        self.matcher = matcher or build_matcher(cfg)
        if cfg.cls_loss == "ce":
            weight = torch.ones(cfg.num_classes + 1)
            weight[-1] = cfg.no_object_weight
            self.register_buffer("empty_weight", weight)

    def _num_boxes(self, targets: list[dict], device) -> float:
        n = torch.tensor([float(sum(len(t["labels"]) for t in targets))], device=device)
        if dist.is_available() and dist.is_initialized():
            dist.all_reduce(n)
            n = n / dist.get_world_size()
        return max(float(n.item()), 1.0)

    def class_loss(self, logits: torch.Tensor, indices: list, targets: list[dict], num_boxes: float) -> torch.Tensor:
        b_idx = torch.cat([torch.full_like(q, b) for b, (q, _) in enumerate(indices)])
        q_idx = torch.cat([q for q, _ in indices])
        matched_labels = torch.cat([t["labels"][ti] for t, (_, ti) in zip(targets, indices, strict=True)])
        if self.cfg.cls_loss == "focal":
            onehot = torch.zeros_like(logits)
            onehot[b_idx, q_idx, matched_labels] = 1.0
            return sigmoid_focal_loss(logits, onehot, num_boxes, self.cfg.focal_alpha, self.cfg.focal_gamma)
        classes = torch.full(logits.shape[:2], self.cfg.num_classes, dtype=torch.int64, device=logits.device)
        classes[b_idx, q_idx] = matched_labels
        return F.cross_entropy(logits.transpose(1, 2), classes, weight=self.empty_weight)

    def box_losses(self, boxes: torch.Tensor, indices: list, targets: list[dict], num_boxes: float):
        b_idx = torch.cat([torch.full_like(q, b) for b, (q, _) in enumerate(indices)])
        q_idx = torch.cat([q for q, _ in indices])
        if len(q_idx) == 0:
            zero = boxes.sum() * 0.0
            return zero, zero
        src = boxes[b_idx, q_idx]
        tgt = torch.cat([t["boxes"][ti] for t, (_, ti) in zip(targets, indices, strict=True)]).to(src.dtype)
        l1 = F.l1_loss(src, tgt, reduction="sum") / num_boxes
        giou = torch.diag(generalized_box_iou(box_cxcywh_to_xyxy(src), box_cxcywh_to_xyxy(tgt)))
        return l1, (1 - giou).sum() / num_boxes

    def forward(self, outputs: dict, targets: list[dict], with_adjacency: bool = True) -> dict:
        """The weighted total under "loss", its parts (last decoder layer, detached) for logging,
        and the last layer's matching under "indices"."""
        cfg = self.cfg
        num_boxes = self._num_boxes(targets, outputs["pred_logits"].device)
        layers = [*outputs.get("aux_outputs", []), outputs]
        total = outputs["pred_logits"].sum() * 0.0
        parts: dict = {}
        last_indices = None
        for k, layer in enumerate(layers):
            indices = self.matcher(layer, targets)
            cls = self.class_loss(layer["pred_logits"], indices, targets, num_boxes)
            l1, giou = self.box_losses(layer["pred_boxes"], indices, targets, num_boxes)
            total = total + cfg.loss_class * cls + cfg.loss_bbox * l1 + cfg.loss_giou * giou
            if k == len(layers) - 1:
                parts.update(cls=cls.detach(), l1=l1.detach(), giou=giou.detach())
                last_indices = indices
        if with_adjacency:
            adj = adjacency_bce(outputs["adj_logits"], last_indices, targets)
            total = total + cfg.loss_adj * adj
            parts["adj"] = adj.detach()
        parts["loss"] = total
        parts["indices"] = last_indices
        return parts
