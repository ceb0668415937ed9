"""Faint detections that stand on a detected object: kept, because what GrRN misses is what makes a pick insecure.

An under-trained GrRN scores many real objects below the tree's threshold. On the first frames of the 200
development piles (seeds 3,300,000-199, thirty-eighth session) 45 of the 234 objects resting on another had no
detection scoring 0.3 (IoU >= 0.5, any label), and 27 of those had one scoring 0.1-0.3. Lowering the threshold for
every detection lets in phantoms and copies too (1.3 faint boxes a pile match no object), so only the faint
detections that show the one thing that matters are kept: a box overlapping a detected object's box and standing
higher than it in the depth image, where something may rest on that object. Kept, it is an object of the scene
with GrRN's own relations, and the depth rule (SelectTarget's rise) counts the object under it as covered.
"""

from __future__ import annotations

import numpy as np

from perception.metrics.relationship import iou_matrix
from perception.reasoning import higher_overlapping
from perception.types import StackGraph


def faint_on_top(
    graph: StackGraph,
    heights: list[float],
    score_threshold: float,
    rise_m: float,
    min_overlap: float = 0.25,
    copy_iou: float = 0.5,
) -> list[int]:
    """Indices of the detections to keep, in the graph's order: every one scoring >= score_threshold, and every
    fainter one that (a) overlaps a kept detection's box by more than min_overlap of the smaller box and has a
    top more than rise_m higher than that detection's (SelectTarget's rise rule, perception.reasoning), and (b) is
    no copy of a kept detection (box IoU <= copy_iou with each). The faint ones are taken best score first, so of
    two copies of one faint object only the better one stays. `heights`: each detection's top (m, base frame),
    e.g. from the depth image."""
    n = len(graph.detections)
    if len(heights) != n:
        raise ValueError(f"heights: expected one per detection ({n}), got {len(heights)}")
    if n == 0:
        return []
    boxes = np.array([d.box_xyxy for d in graph.detections], dtype=np.float64)
    iou = iou_matrix(boxes, boxes)
    kept = [i for i, d in enumerate(graph.detections) if d.score >= score_threshold]
    # Whatever stands on a bright (kept by score) detection, by the rise rule; faint ones on faint ones do not count.
    on_bright = {f for k in kept for f in higher_overlapping(graph.detections, heights, k, rise_m, min_overlap)}
    faint = sorted((i for i in range(n) if i not in kept), key=lambda i: (-graph.detections[i].score, i))
    for f in faint:
        if f in on_bright and not any(iou[f, k] > copy_iou for k in kept):
            kept.append(f)
    return sorted(kept)


def subgraph(graph: StackGraph, keep: list[int]) -> StackGraph:
    """The detections at `keep` with their rows and columns of the adjacency."""
    idx = np.asarray(keep, dtype=np.int64)
    return StackGraph([graph.detections[i] for i in keep], np.asarray(graph.adjacency)[np.ix_(idx, idx)])
