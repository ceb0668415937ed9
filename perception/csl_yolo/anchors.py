"""Anchors fitted to the training rectangles (YOLOv5's autoanchor idea, without its genetic step).

Grasp rectangles are small and elongated compared with COCO objects, so the 9 anchors are
k-means centres of the training (w, h) under the distance 1 − IoU of boxes sharing a centre,
sorted by area and split 3/3/3 over strides 8/16/32. Seeded, deterministic.
"""

from __future__ import annotations

import numpy as np


def _wh_iou(wh: np.ndarray, centres: np.ndarray) -> np.ndarray:
    inter = np.minimum(wh[:, None, 0], centres[None, :, 0]) * np.minimum(wh[:, None, 1], centres[None, :, 1])
    return inter / (wh[:, None].prod(-1) + centres[None].prod(-1) - inter)


def fit_anchors(wh: np.ndarray, n: int = 9, seed: int = 0, iters: int = 50) -> list[list[list[float]]]:
    """3 levels × 3 (w, h) anchors from (N, 2) rectangle sizes in model-input pixels."""
    wh = np.asarray(wh, dtype=np.float64).reshape(-1, 2)
    wh = wh[(wh > 1).all(1)]
    if len(wh) < n:
        raise ValueError(f"need at least {n} rectangles to fit anchors, got {len(wh)}")
    rng = np.random.default_rng(seed)
    centres = wh[rng.choice(len(wh), n, replace=False)]
    for _ in range(iters):
        assign = _wh_iou(wh, centres).argmax(1)
        new = np.array([np.median(wh[assign == k], 0) if np.any(assign == k) else centres[k] for k in range(n)])
        if np.allclose(new, centres):
            break
        centres = new
    centres = centres[np.argsort(centres.prod(1))]
    return [[[float(w), float(h)] for w, h in centres[3 * lvl : 3 * lvl + 3]] for lvl in range(3)]


def best_possible_recall(wh: np.ndarray, anchors: list, anchor_t: float = 4.0) -> float:
    """Share of rectangles some anchor can be assigned to (ratio within anchor_t both ways)."""
    wh = np.asarray(wh, dtype=np.float64).reshape(-1, 2)
    a = np.asarray(anchors, dtype=np.float64).reshape(-1, 2)
    r = wh[:, None] / a[None]
    worst = np.maximum(r, 1 / r).max(2)
    return float((worst.min(1) < anchor_t).mean()) if len(wh) else 0.0
