"""Secure-grasp reasoning (paper §3.1, §4.5): which objects may be picked, and with which grasp.

The adjacency matrix holds P(i rests on j). An edge i→j is decided with the paper's rule:
P(i→j) > threshold and P(i→j) > P(j→i). Powers of the decided matrix find the objects at the top of
the stack: if A^n is all zero, the objects i with a 1 in row i of A^(n−1) sit at the top of the
longest chains and are safe to grasp; if A is all zero, every object is. An object is "uncovered"
when no decided edge points at it; the power rule's answer is always a subset of those.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from perception.grasp_association import claimed_by_other, grasp_object_overlap
from perception.types import Detection, GraspRect


def decide_edges(p: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """Binary adjacency from probabilities with the paper's decision rule; the diagonal is ignored."""
    p = np.asarray(p, dtype=np.float64)
    a = (p > threshold) & (p > p.T)
    np.fill_diagonal(a, False)
    return a.astype(np.int64)


def uncovered(a: np.ndarray) -> list[int]:
    """Objects nothing rests on (column j of A has no edge)."""
    a = np.asarray(a)
    return [j for j in range(len(a)) if not a[:, j].any()]


def power_rule_candidates(a: np.ndarray) -> list[int]:
    """The paper's rule: the tops of the longest chains, found with matrix powers."""
    a = np.asarray(a, dtype=np.int64)
    n = len(a)
    if n == 0:
        return []
    if not a.any():
        return list(range(n))
    prev = a.copy()
    for _ in range(n):
        nxt = np.minimum(prev @ a, 1)
        if not nxt.any():
            return [i for i in range(n) if prev[i].any()]
        prev = nxt
    # A cycle (impossible physically, possible in a prediction): fall back to the uncovered objects.
    return uncovered(a)


@dataclass(frozen=True)
class TargetChoice:
    """The chosen object and why: every candidate with its score and the reason it was (not) picked."""

    target: int | None
    candidates: list[int]
    scores: dict[int, float]
    reasons: dict[int, str]


def select_secure_target(
    detections: list[Detection],
    p: np.ndarray,
    edge_threshold: float = 0.5,
    cover_threshold: float = 0.5,
    rule: str = "power",
    exclude: tuple[int, ...] = (),
    heights: list[float] | None = None,
    rise_m: float = 0.0,
    rise_overlap: float = 0.25,
    rests_on: tuple[tuple[int, int], ...] = (),
) -> TargetChoice:
    """Pick an object nothing rests on.

    - `cover_threshold`: an object counts as covered when any P(k→i) exceeds it (≤ 0.5 is stricter than
      the paper's rule and trades clearing speed for safety).
    - `rule`: "power" ranks the tops of the longest chains first (paper §3.1), "uncovered" any uncovered
      object; ties are broken by the detection score, then by the index (deterministic).
    - `exclude`: objects already tried and failed this round.
    - `heights`: each object's top (m, e.g. from the depth image). When given, ties among the candidates
      are broken by height instead of score: a missed relation (an under-trained network's usual error)
      then costs less, because what lies highest in a pile is the least likely to carry anything.
    - `rise_m` (needs `heights`, so ranks by height too; 0: off): an object also counts as covered when
      another detection whose box overlaps its box by more than `rise_overlap` of the smaller box has a
      top more than rise_m higher.
      Whatever rests on an object overlaps it seen from above and stands higher, so this catches the
      relations the network missed, at the price of waiting for a taller neighbour to go first.
    - `rests_on`: pairs (upper, lower) the robot has seen for itself (upper rose when lower was lifted a
      little): they override the network's two probabilities for that pair, and lower does not count as
      standing over upper for `rise_m`.
    """
    if heights is not None and len(heights) != len(detections):
        raise ValueError(f"heights: expected one per detection ({len(detections)}), got {len(heights)}")
    if rise_m > 0 and heights is None:
        raise ValueError("rise_m: needs the objects' heights")
    n = len(detections)
    p = np.array(p, dtype=np.float64).reshape(n, n)
    for upper, lower in rests_on:
        if upper != lower and 0 <= upper < n and 0 <= lower < n:
            p[upper, lower], p[lower, upper] = 1.0, 0.0
    a = decide_edges(p, edge_threshold)
    p_cover = p.copy()
    np.fill_diagonal(p_cover, 0.0)
    covered_by = p_cover.max(axis=0) if n else np.zeros(0)
    tops = set(power_rule_candidates(a)) if rule == "power" else set(uncovered(a))
    reasons: dict[int, str] = {}
    scores: dict[int, float] = {}
    candidates: list[int] = []
    for i in range(n):
        scores[i] = float(detections[i].score * (1.0 - covered_by[i]))
        if i in exclude:
            reasons[i] = "tried already"
        elif a[:, i].any() or covered_by[i] > cover_threshold:
            on_top = [k for k in range(n) if a[k, i] or p_cover[k, i] > cover_threshold]
            reasons[i] = f"covered by {on_top} (max P={covered_by[i]:.2f})"
        elif rise_m > 0 and (
            above := [
                k
                for k in higher_overlapping(detections, heights, i, rise_m, rise_overlap)
                if (i, k) not in rests_on
            ]
        ):
            reasons[i] = f"under {above}: their boxes overlap it and their tops stand more than {rise_m:.3f} m higher"
        else:
            candidates.append(i)
            reasons[i] = "top of a chain" if i in tops else "uncovered"
            if lifted_with := [lower for upper, lower in rests_on if upper == i]:
                reasons[i] += f" (rose with {lifted_with} at a test lift: rests on it)"
    if heights is None:
        ranked = sorted(candidates, key=lambda i: (i not in tops, -detections[i].score, i))
    else:
        ranked = sorted(candidates, key=lambda i: (i not in tops, -heights[i], i))
        for i in candidates:
            reasons[i] += f", top at z={heights[i]:.3f} m"
    return TargetChoice(ranked[0] if ranked else None, ranked, scores, reasons)


def higher_overlapping(
    detections: list[Detection], heights: list[float], i: int, rise_m: float, min_overlap: float
) -> list[int]:
    """The detections whose boxes overlap i's by more than min_overlap of the smaller box and whose tops
    stand more than rise_m above i's."""
    x1, y1, x2, y2 = detections[i].box_xyxy
    area_i = max(0.0, x2 - x1) * max(0.0, y2 - y1)
    out = []
    for k, d in enumerate(detections):
        if k == i or not heights[k] > heights[i] + rise_m:
            continue
        a1, b1, a2, b2 = d.box_xyxy
        inter = max(0.0, min(x2, a2) - max(x1, a1)) * max(0.0, min(y2, b2) - max(y1, b1))
        smaller = min(area_i, max(0.0, a2 - a1) * max(0.0, b2 - b1))
        if smaller > 0 and inter / smaller > min_overlap:
            out.append(k)
    return out


@dataclass(frozen=True)
class GraspChoice:
    grasp: int | None
    ranked: list[int]  # associated grasps, best first
    overlaps: dict[int, float]
    distances: dict[int, float]
    claimed: dict[int, int] = field(default_factory=dict)  # rectangle → the rival box it belongs to instead


GRASP_RANKS = ("centre", "score")


def select_grasp(
    box_xyxy: tuple[float, float, float, float],
    grasps: list[GraspRect],
    min_overlap: float = 0.5,
    exclude: tuple[int, ...] = (),
    rivals: Sequence[Sequence[float]] = (),
    rank: str = "centre",
) -> GraspChoice:
    """§4.5: grasps with K(o, g) > min_overlap belong to the object; the one nearest its box centre wins
    (rank="centre", the paper's rule), or the best-scoring one (rank="score"; ties to the nearer).

    With `rivals` (the other objects' boxes), a rectangle that a smaller rival box holds as much of, or
    more (`claimed_by_other`), is not the target's: its fingers would close on the neighbour, which may be
    the very object something rests on."""
    if rank not in GRASP_RANKS:
        raise ValueError(f"rank {rank!r}: expected one of {', '.join(GRASP_RANKS)}")
    cx, cy = (box_xyxy[0] + box_xyxy[2]) / 2, (box_xyxy[1] + box_xyxy[3]) / 2
    overlaps = {k: grasp_object_overlap(box_xyxy, g) for k, g in enumerate(grasps)}
    distances = {k: float(np.hypot(g.cx - cx, g.cy - cy)) for k, g in enumerate(grasps)}
    associated = [k for k in overlaps if overlaps[k] > min_overlap and k not in exclude]
    owners = {k: claimed_by_other(box_xyxy, rivals, grasps[k], target_overlap=overlaps[k]) for k in associated}
    claimed = {k: rival for k, rival in owners.items() if rival is not None}
    by_centre = rank == "centre"
    ranked = sorted(
        (k for k in associated if k not in claimed),
        key=lambda k: (distances[k], -grasps[k].score, k) if by_centre else (-grasps[k].score, distances[k], k),
    )
    return GraspChoice(ranked[0] if ranked else None, ranked, overlaps, distances, claimed)
