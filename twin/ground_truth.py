"""Exact ground truth of a twin scene: who rests on whom (from contacts), masks and boxes (from the
renderer's segmentation). Ground truth is for labels, scoring and the oracle tree only."""

from __future__ import annotations

import numpy as np
import pybullet as pb

# A contact counts as "resting on" when its normal from the lower body towards the upper one points
# up by more than this (cos 75°: leaning objects still load their support) and it carries load.
SUPPORT_NORMAL_Z = 0.25
SUPPORT_MIN_FORCE_N = 0.01


def support_adjacency(client: int, bodies: list[int]) -> np.ndarray:
    """A[i, j] = 1 when bodies[i] rests on bodies[j] (direct contact only, no transitivity).

    PyBullet's contact normal (field 7, `normalOnB`) points from B towards A, so with A = i and
    B = j an upward normal means i lies above j. Contacts are those of the last simulation step.
    """
    n = len(bodies)
    a = np.zeros((n, n), dtype=np.int64)
    for i, upper in enumerate(bodies):
        for j, lower in enumerate(bodies):
            if i == j:
                continue
            load = 0.0
            for cp in pb.getContactPoints(bodyA=upper, bodyB=lower, physicsClientId=client):
                if cp[7][2] > SUPPORT_NORMAL_Z:
                    load += cp[9] * cp[7][2]
            if load > SUPPORT_MIN_FORCE_N:
                a[i, j] = 1
    # Two bodies pressing along a near-horizontal normal can report up-normals both ways; keep the
    # direction whose body is higher.
    both = (a == 1) & (a.T == 1)
    if both.any():
        z = [pb.getBasePositionAndOrientation(b, physicsClientId=client)[0][2] for b in bodies]
        for i, j in zip(*np.nonzero(both), strict=True):
            if i < j:
                lower = i if z[i] < z[j] else j
                upper = j if lower == i else i
                a[lower, upper] = 0
    return a


def masks_and_boxes(segmentation: np.ndarray, bodies: list[int]) -> tuple[np.ndarray, list[tuple], list[int]]:
    """Instance mask (pixel = position in `bodies` + 1, 0 = other) and per-body box and pixel count.

    Boxes are (x1, y1, x2, y2) in pixels with x2/y2 exclusive, or None for an unseen body.
    """
    mask = np.zeros(segmentation.shape, dtype=np.uint8)
    boxes: list[tuple | None] = []
    counts: list[int] = []
    for k, body in enumerate(bodies):
        m = segmentation == body
        mask[m] = k + 1
        count = int(m.sum())
        counts.append(count)
        if count == 0:
            boxes.append(None)
            continue
        ys, xs = np.nonzero(m)
        boxes.append((float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)))
    return mask, boxes, counts
