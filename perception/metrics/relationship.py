"""The paper's stacking-relationship metrics (§4.2): OR, OP, RR, RP, IA and IA-x.

As VMRN's evaluation and the DETR-with-adjacency peers compute them:
1. Detections with score ≥ 0.5 are kept. Each, best score first, is matched to the unmatched
   ground-truth object of the same class with the highest IoU, if that IoU > 0.5.
2. OR = matched / ground-truth objects; OP = matched / detections.
3. Every unordered pair of objects has one relation: i on j, j on i, or none. A detected pair is
   a true positive when both detections are matched and its predicted relation equals the
   ground truth's for the matched pair, otherwise a false positive. The decision rule is the
   paper's: "i on j" when P(i→j) > 0.5 and P(i→j) > P(j→i); "none" when both are < 0.5 —
   anything else (a tie above 0.5, a probability of exactly 0.5) matches no relation.
4. RR = TP / ground-truth pairs, RP = TP / detected pairs, IA = share of images with no FP and
   every ground-truth pair found; IA-x counts images with x ground-truth objects.
A ratio with a zero denominator is reported as 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.types import StackGraph

I_ON_J, J_ON_I, NONE, UNDECIDED = 1, -1, 0, 2


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise IoU of xyxy boxes (N, 4) × (M, 4)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.clip(rb - lt, 0, None).prod(-1)
    area_a = np.clip(a[:, 2:] - a[:, :2], 0, None).prod(-1)
    area_b = np.clip(b[:, 2:] - b[:, :2], 0, None).prod(-1)
    union = area_a[:, None] + area_b[None, :] - inter
    return np.where(union > 0, inter / np.maximum(union, 1e-12), 0.0)


def match_detections(
    det_boxes: np.ndarray,
    det_labels: list[str],
    det_scores: np.ndarray,
    gt_boxes: np.ndarray,
    gt_labels: list[str],
    iou_threshold: float = 0.5,
) -> list[int]:
    """For each detection, the ground-truth index it is matched to, or −1 (step 1)."""
    iou = iou_matrix(det_boxes, gt_boxes)
    matched = [-1] * len(det_labels)
    taken = np.zeros(len(gt_labels), dtype=bool)
    for d in np.argsort(-np.asarray(det_scores, dtype=np.float64), kind="stable"):
        best, best_iou = -1, iou_threshold
        for g in range(len(gt_labels)):
            if not taken[g] and gt_labels[g] == det_labels[d] and iou[d, g] > best_iou:
                best, best_iou = g, iou[d, g]
        if best >= 0:
            matched[d] = best
            taken[best] = True
    return matched


def predicted_relation(p: np.ndarray, i: int, j: int) -> int:
    """The paper's decision rule on probabilities p[i, j] = P(i rests on j)."""
    pij, pji = float(p[i, j]), float(p[j, i])
    if pij > 0.5 and pij > pji:
        return I_ON_J
    if pji > 0.5 and pji > pij:
        return J_ON_I
    if pij < 0.5 and pji < 0.5:
        return NONE
    return UNDECIDED


def true_relation(a: np.ndarray, i: int, j: int) -> int:
    on, under = bool(a[i, j]), bool(a[j, i])
    if on and under:
        return UNDECIDED  # a 2-cycle is not a stack: no prediction can match it
    return I_ON_J if on else J_ON_I if under else NONE


@dataclass
class ImageResult:
    gt_objects: int
    detections: int
    matched: int
    gt_pairs: int
    detected_pairs: int
    tp: int

    @property
    def fp(self) -> int:
        return self.detected_pairs - self.tp

    @property
    def correct(self) -> bool:
        return self.fp == 0 and self.tp == self.gt_pairs


def evaluate_image(
    pred: StackGraph,
    gt_boxes: np.ndarray,
    gt_labels: list[str],
    gt_adjacency: np.ndarray,
    score_threshold: float = 0.5,
    iou_threshold: float = 0.5,
) -> ImageResult:
    """Score one image: pred.adjacency[i, j] = P(detection i rests on detection j);
    gt_adjacency[i, j] = 1 when ground-truth object i rests on object j."""
    n_gt = len(gt_labels)
    gt_adjacency = np.asarray(gt_adjacency).reshape(n_gt, n_gt)
    keep = [k for k, d in enumerate(pred.detections) if d.score >= score_threshold]
    dets = [pred.detections[k] for k in keep]
    probs = np.asarray(pred.adjacency, dtype=np.float64)[np.ix_(keep, keep)]
    matched = match_detections(
        np.array([d.box_xyxy for d in dets]).reshape(-1, 4),
        [d.label for d in dets],
        np.array([d.score for d in dets]),
        gt_boxes,
        gt_labels,
        iou_threshold,
    )
    tp = 0
    for a in range(len(dets)):
        for b in range(a + 1, len(dets)):
            ga, gb = matched[a], matched[b]
            if ga >= 0 and gb >= 0 and predicted_relation(probs, a, b) == true_relation(gt_adjacency, ga, gb):
                tp += 1
    return ImageResult(
        gt_objects=n_gt,
        detections=len(dets),
        matched=sum(m >= 0 for m in matched),
        gt_pairs=n_gt * (n_gt - 1) // 2,
        detected_pairs=len(dets) * (len(dets) - 1) // 2,
        tp=tp,
    )


def _ratio(a: int, b: int) -> float:
    return a / b if b else 0.0


@dataclass
class RelationshipMetrics:
    """Accumulates images; `summary()` gives the JSON of `executive eval grrn`."""

    results: list[ImageResult] = field(default_factory=list)

    def add(self, result: ImageResult) -> None:
        self.results.append(result)

    def summary(self) -> dict:
        r = self.results
        by_count: dict[int, list[int]] = {}
        for x in r:
            c = by_count.setdefault(x.gt_objects, [0, 0])
            c[0] += int(x.correct)
            c[1] += 1
        return {
            "OR": _ratio(sum(x.matched for x in r), sum(x.gt_objects for x in r)),
            "OP": _ratio(sum(x.matched for x in r), sum(x.detections for x in r)),
            "RR": _ratio(sum(x.tp for x in r), sum(x.gt_pairs for x in r)),
            "RP": _ratio(sum(x.tp for x in r), sum(x.detected_pairs for x in r)),
            "IA": _ratio(sum(x.correct for x in r), len(r)),
            "IA_by_count": {str(k): by_count[k] for k in sorted(by_count)},
            "images": len(r),
        }
