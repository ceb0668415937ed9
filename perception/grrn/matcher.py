"""Hungarian matching of queries to ground-truth objects (DETR), with Deformable DETR's costs.

cost = cost_class · C_class + cost_bbox · L1(cxcywh) − cost_giou · GIoU, minimised per image by
`scipy.optimize.linear_sum_assignment`. C_class is the focal form α(1−p)^γ(−log p) −
(1−α)p^γ(−log(1−p)) for sigmoid classifiers, −p(class) for the softmax (cross-entropy) one.
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment

from perception.grrn.box_ops import box_cxcywh_to_xyxy, generalized_box_iou


class HungarianMatcher:
    def __init__(
        self,
        cost_class: float = 2.0,
        cost_bbox: float = 5.0,
        cost_giou: float = 2.0,
        cls_loss: str = "focal",
        focal_alpha: float = 0.25,
        focal_gamma: float = 2.0,
    ):
        if cls_loss not in ("focal", "ce"):
            raise ValueError(f"cls_loss {cls_loss!r}: expected 'focal' or 'ce'")
        self.cost_class, self.cost_bbox, self.cost_giou = cost_class, cost_bbox, cost_giou
        self.cls_loss, self.alpha, self.gamma = cls_loss, focal_alpha, focal_gamma

    def class_cost(self, logits: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
        """(Q, C) logits, (T,) labels → (Q, T)."""
        if self.cls_loss == "focal":
            p = logits.sigmoid()
            neg = (1 - self.alpha) * p**self.gamma * (-(1 - p + 1e-8).log())
            pos = self.alpha * (1 - p) ** self.gamma * (-(p + 1e-8).log())
            return pos[:, labels] - neg[:, labels]
        return -logits.softmax(-1)[:, labels]

    @torch.no_grad()
    def __call__(self, outputs: dict, targets: list[dict]) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """outputs: pred_logits (B, Q, C), pred_boxes (B, Q, 4); targets: per image labels (T,), boxes (T, 4).

        Returns per image (query indices, target indices), sorted by target index, so that
        query_idx[k] is the query that predicts ground-truth object k."""
        result = []
        for b, tgt in enumerate(targets):
            labels, boxes = tgt["labels"], tgt["boxes"]
            if len(labels) == 0:
                empty = torch.zeros(0, dtype=torch.int64)
                result.append((empty, empty))
                continue
            logits = outputs["pred_logits"][b].float()
            pred = outputs["pred_boxes"][b].float()
            cost = (
                self.cost_bbox * torch.cdist(pred, boxes.float(), p=1)
                + self.cost_class * self.class_cost(logits, labels)
                - self.cost_giou * generalized_box_iou(box_cxcywh_to_xyxy(pred), box_cxcywh_to_xyxy(boxes.float()))
            )
            if len(labels) > cost.shape[0]:
                raise ValueError(f"image {b} has {len(labels)} objects but the model has only {cost.shape[0]} queries")
            rows, cols = linear_sum_assignment(cost.cpu().numpy())
            order = np.argsort(cols)
            result.append(
                (torch.as_tensor(rows[order], dtype=torch.int64), torch.as_tensor(cols[order], dtype=torch.int64))
            )
        return result


def build_matcher(cfg) -> HungarianMatcher:
    return HungarianMatcher(
        cfg.cost_class, cfg.cost_bbox, cfg.cost_giou, cfg.cls_loss, cfg.focal_alpha, cfg.focal_gamma
    )
