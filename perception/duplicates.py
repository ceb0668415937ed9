"""Merging duplicate detections: one object that an under-trained GrRN reports twice.

Two queries can land on the same object. The adjacency head then often says one copy rests on the other,
so each copy covers the other and the executive finds nothing it may pick (pile 3,300,000: a book seen
twice, P(copy 0 on copy 1) = 0.77). Dropping a copy (plain NMS) would also drop what it said about the
rest of the pile, so a merged object keeps the strongest relation of either copy: it rests on whatever
either copy rests on and is covered by whatever covers either copy — the cautious reading.

A real stack of two equal books seen almost exactly one above the other would be merged too; the merged
object is then picked by the grasps on the visible, upper book, which is the one to take first anyway.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from perception.metrics.relationship import iou_matrix
from perception.types import StackGraph

# Two detections whose boxes overlap by more than this IoU are taken for one object where a node has to tell a
# copy from a neighbour (SelectGrasp's duplicate_iou, the set-back object's copies in SelectTarget); an object
# lying on another, its box inside the other's, overlaps it less.
SAME_OBJECT_IOU = 0.7


def merge_duplicates(graph: StackGraph, iou: float) -> StackGraph:
    """Detections whose boxes overlap by IoU > iou (any labels) become one, the best-scoring copy's box and
    label; its adjacency row and column are the element-wise maxima over the copies, without the relations
    between the copies themselves. Order and numbering follow the best copies' scores."""
    if not 0.0 < iou <= 1.0:
        raise ValueError(f"duplicate IoU {iou}: expected a value in (0, 1]")
    n = len(graph.detections)
    if n < 2 or iou >= 1.0:
        return graph
    order = sorted(range(n), key=lambda k: -graph.detections[k].score)
    boxes = np.array([d.box_xyxy for d in graph.detections])
    overlap = iou_matrix(boxes, boxes)
    groups: list[list[int]] = []
    owner: dict[int, int] = {}
    for k in order:
        if k in owner:
            continue
        group = [k] + [j for j in order if j not in owner and j != k and overlap[k, j] > iou]
        for j in group:
            owner[j] = len(groups)
        groups.append(group)
    if len(groups) == n:
        return graph
    p = graph.adjacency
    merged = np.zeros((len(groups), len(groups)))
    for a, ga in enumerate(groups):
        for b, gb in enumerate(groups):
            if a != b:
                merged[a, b] = max(p[i, j] for i in ga for j in gb)
    detections = [replace(graph.detections[g[0]], object_id=k) for k, g in enumerate(groups)]
    return StackGraph(detections=detections, adjacency=merged)
