"""Exact rotated-rectangle geometry: polygon intersection, IoU, overlap with a box, rotated NMS.

Intersections are computed exactly (Sutherland–Hodgman clipping of one convex polygon by the
other, float64, shoelace area) — no rasterisation. The tests cross-check against OpenCV's
`cv2.rotatedRectangleIntersection`; our own clipper is used because it is float64 and has no
special cases for nearly coincident rectangles. Pure Python on 4-gons is a few microseconds
per pair, and NMS skips pairs whose bounding circles do not meet.

No torch here, so metrics and grasp association can import it cheaply.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from perception.types import GraspRect

Point = tuple[float, float]


def polygon_area(poly: Sequence[Point]) -> float:
    """Unsigned area of a simple polygon (shoelace)."""
    n = len(poly)
    if n < 3:
        return 0.0
    s = 0.0
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        s += x1 * y2 - x2 * y1
    return abs(s) * 0.5


def _orientation(poly: Sequence[Point]) -> float:
    s = 0.0
    for i in range(len(poly)):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % len(poly)]
        s += x1 * y2 - x2 * y1
    return 1.0 if s >= 0 else -1.0


def clip_convex(subject: Sequence[Point], clip: Sequence[Point]) -> list[Point]:
    """The part of polygon `subject` inside convex polygon `clip` (either winding)."""
    out = [(float(x), float(y)) for x, y in subject]
    sign = _orientation(clip)
    n = len(clip)
    for i in range(n):
        if not out:
            break
        ax, ay = clip[i]
        bx, by = clip[(i + 1) % n]
        ex, ey = bx - ax, by - ay

        def side(p: Point, ax=ax, ay=ay, ex=ex, ey=ey) -> float:
            return sign * (ex * (p[1] - ay) - ey * (p[0] - ax))

        inp, out = out, []
        prev = inp[-1]
        sp = side(prev)
        for cur in inp:
            sc = side(cur)
            if sc >= 0:
                if sp < 0:
                    t = sp / (sp - sc)
                    out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
                out.append(cur)
            elif sp >= 0:
                t = sp / (sp - sc)
                out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
            prev, sp = cur, sc
    return out


def intersection_area(a: Sequence[Point], b: Sequence[Point]) -> float:
    """Area of the intersection of two convex polygons."""
    return polygon_area(clip_convex(a, b))


def _poly(rect: GraspRect) -> list[Point]:
    return [(float(x), float(y)) for x, y in rect.corners()]


def rotated_iou(a: GraspRect, b: GraspRect) -> float:
    """Jaccard index |A ∩ B| / |A ∪ B| of two rotated rectangles, exact."""
    pa, pb = _poly(a), _poly(b)
    inter = intersection_area(pa, pb)
    union = polygon_area(pa) + polygon_area(pb) - inter
    return inter / union if union > 0 else 0.0


def box_rect_overlap(box_xyxy: Sequence[float], rect: GraspRect) -> float:
    """area(box ∩ rect) / area(rect): the share of the rectangle inside an axis-aligned box."""
    x1, y1, x2, y2 = (float(v) for v in box_xyxy)
    pr = _poly(rect)
    area = polygon_area(pr)
    if area <= 0 or x2 <= x1 or y2 <= y1:
        return 0.0
    return intersection_area(pr, [(x1, y1), (x2, y1), (x2, y2), (x1, y2)]) / area


def rotated_nms(rects: np.ndarray, scores: np.ndarray, iou_threshold: float, max_det: int = 300) -> np.ndarray:
    """Greedy NMS on rotated rectangles.

    rects: (N, 5) as [cx, cy, h, w, theta_deg]; scores: (N,). Returns the indices kept, best
    score first: a rectangle is dropped when its IoU with a kept, better-scoring one exceeds
    `iou_threshold`.
    """
    rects = np.asarray(rects, dtype=np.float64).reshape(-1, 5)
    scores = np.asarray(scores, dtype=np.float64).reshape(-1)
    if rects.shape[0] != scores.shape[0]:
        raise ValueError(f"{rects.shape[0]} rectangles but {scores.shape[0]} scores")
    order = np.argsort(-scores, kind="stable")
    polys = [_poly(GraspRect(*r)) for r in rects]
    areas = np.array([polygon_area(p) for p in polys])
    radius = 0.5 * np.hypot(rects[:, 2], rects[:, 3])
    alive = np.ones(len(order), dtype=bool)
    keep: list[int] = []
    for oi, i in enumerate(order):
        if not alive[oi]:
            continue
        keep.append(int(i))
        if len(keep) >= max_det:
            break
        rest = order[oi + 1 :]
        near = alive[oi + 1 :] & (np.hypot(*(rects[rest, :2] - rects[i, :2]).T) < radius[rest] + radius[i])
        for k in np.flatnonzero(near):
            j = rest[k]
            inter = intersection_area(polys[i], polys[j])
            union = areas[i] + areas[j] - inter
            if union > 0 and inter / union > iou_threshold:
                alive[oi + 1 + k] = False
    return np.array(keep, dtype=np.int64)
