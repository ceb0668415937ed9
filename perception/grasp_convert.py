"""Grasp-rectangle conversions, in one place.

The representation everywhere inside the project is the paper's grasp-side form
`perception.types.GraspRect(cx, cy, h, w, theta_deg)` (pixels, y down):

- w: the opening between the fingers, measured along the closing axis;
- h: the length of the side the fingers close on (the finger-width direction);
- theta_deg: the angle of the closing axis against +x, positive towards +y (clockwise on
  screen), wrapped into [−90°, 90°) — a parallel grasp is the same after a half turn.

Datasets store 4 corners instead (VMRD `Grasps/*.txt`, Cornell `pcd*cpos.txt`). Their order,
kept here: edge 0→1 runs along the closing axis (length w), edge 1→2 along the fingers
(length h), i.e. the order `GraspRect.corners()` produces:

    p0 = c − (w/2)·u − (h/2)·v,   p1 = c + (w/2)·u − (h/2)·v,
    p2 = c + (w/2)·u + (h/2)·v,   p3 = c − (w/2)·u + (h/2)·v,
    u = (cos θ, sin θ),  v = (−sin θ, cos θ).

Hand-annotated corners are not exact rectangles, so `corners_to_rect` averages: w from edges
0→1 and 3→2, h from edges 1→2 and 0→3, θ from the mean direction of the two closing edges,
centre from the mean of the four corners. Wrapping θ by 180° re-labels the corners as
(p2, p3, p0, p1) — the same rectangle — so a corners→rect→corners round trip gives the same
point set, possibly shifted by two places.

Line formats (readers tolerate extra whitespace; writers are deterministic, 3 decimals):

- VMRD grasp line: `x1 y1 x2 y2 x3 y3 x4 y4 object_index [extra tokens ignored]`.
- Cornell `cpos`: 4 lines `x y` per rectangle; a rectangle with any NaN coordinate is skipped,
  as Cornell's own files contain such rows.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from perception.types import GraspRect, wrap_angle_deg

__all__ = [
    "angle_diff_deg",
    "corners_to_rect",
    "format_cornell_cpos",
    "format_vmrd_grasp_line",
    "parse_cornell_cpos",
    "parse_vmrd_grasp_line",
    "rect_from_list",
    "rect_to_corners",
    "rect_to_cv2",
    "rect_to_list",
    "wrap_angle_deg",
]

_FMT = "{:.3f}"


def angle_diff_deg(a_deg: float, b_deg: float) -> float:
    """Smallest difference between two grasp angles, modulo 180°, in [0°, 90°]."""
    d = abs((a_deg - b_deg) % 180.0)
    return float(min(d, 180.0 - d))


def rect_to_list(rect: GraspRect) -> list[float]:
    """[cx, cy, h, w, theta_deg]: the per-object grasp form of the twin's labels."""
    return [float(rect.cx), float(rect.cy), float(rect.h), float(rect.w), float(rect.theta_deg)]


def rect_from_list(values: Sequence[float], score: float = 1.0) -> GraspRect:
    """GraspRect from [cx, cy, h, w, theta_deg]; θ is wrapped into [−90°, 90°)."""
    if len(values) < 5:
        raise ValueError(f"a grasp needs 5 numbers [cx, cy, h, w, theta_deg], got {len(values)}")
    cx, cy, h, w, t = (float(v) for v in values[:5])
    return GraspRect(cx, cy, h, w, wrap_angle_deg(t), score)


def rect_to_corners(rect: GraspRect) -> np.ndarray:
    """The 4 corners (4, 2) float64, edge 0→1 along the closing axis (see the module docstring)."""
    return rect.corners().astype(np.float64)


def corners_to_rect(corners: np.ndarray | Sequence[Sequence[float]], score: float = 1.0) -> GraspRect:
    """GraspRect from 4 corners (4, 2) in Cornell/VMRD order (edge 0→1 = closing axis, length w)."""
    p = np.asarray(corners, dtype=np.float64).reshape(-1)
    if p.size != 8 or not np.all(np.isfinite(p)):
        raise ValueError(f"a grasp rectangle needs 4 finite corners, got {p.tolist()}")
    p = p.reshape(4, 2)
    close_a, close_b = p[1] - p[0], p[2] - p[3]
    side_a, side_b = p[2] - p[1], p[3] - p[0]
    w = 0.5 * (np.hypot(*close_a) + np.hypot(*close_b))
    h = 0.5 * (np.hypot(*side_a) + np.hypot(*side_b))
    direction = close_a + close_b
    if np.hypot(*direction) < 1e-12:
        raise ValueError(f"degenerate grasp rectangle (zero-length closing edges): {p.tolist()}")
    theta = math.degrees(math.atan2(direction[1], direction[0]))
    c = p.mean(axis=0)
    return GraspRect(float(c[0]), float(c[1]), float(h), float(w), wrap_angle_deg(theta), score)


def rect_to_cv2(rect: GraspRect) -> tuple[tuple[float, float], tuple[float, float], float]:
    """OpenCV RotatedRect ((cx, cy), (width, height), angle°): OpenCV's width runs along the angle,
    so width = w (closing axis) and height = h."""
    return ((float(rect.cx), float(rect.cy)), (float(rect.w), float(rect.h)), float(rect.theta_deg))


def format_vmrd_grasp_line(rect: GraspRect, object_index: int) -> str:
    """One VMRD grasp line: 8 corner coordinates then the object's index (no newline)."""
    coords = " ".join(_FMT.format(v) for v in rect_to_corners(rect).reshape(-1))
    return f"{coords} {int(object_index)}"


def parse_vmrd_grasp_line(line: str, where: str = "line") -> tuple[GraspRect, int]:
    """(rect, object_index) from one VMRD grasp line; `where` names the file and line in errors."""
    tokens = line.split()
    if len(tokens) < 9:
        raise ValueError(f"{where}: expected 'x1 y1 x2 y2 x3 y3 x4 y4 object-index', got {len(tokens)} fields")
    try:
        coords = [float(t) for t in tokens[:8]]
    except ValueError as e:
        raise ValueError(f"{where}: corner coordinates must be numbers ({e})") from e
    try:
        index = int(float(tokens[8]))
    except ValueError as e:
        raise ValueError(f"{where}: field 9 (object index) must be an integer, got {tokens[8]!r}") from e
    if float(tokens[8]) != index:
        raise ValueError(f"{where}: field 9 (object index) must be an integer, got {tokens[8]!r}")
    try:
        return corners_to_rect(coords), index
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from e


def format_cornell_cpos(rects: Iterable[GraspRect]) -> str:
    """Cornell `cpos` text: 4 lines "x y" per rectangle, newline-terminated."""
    lines = []
    for rect in rects:
        for x, y in rect_to_corners(rect):
            lines.append(f"{_FMT.format(x)} {_FMT.format(y)}")
    return "".join(line + "\n" for line in lines)


def parse_cornell_cpos(text: str, where: str = "cpos") -> list[GraspRect]:
    """Rectangles from Cornell `cpos`/`cneg` text; rectangles with NaN corners are skipped.

    Blank lines are ignored; each other line must be two numbers, and their count a multiple of 4.
    """
    points: list[tuple[int, float, float]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        tokens = raw.split()
        if len(tokens) != 2:
            raise ValueError(f"{where}:{lineno}: expected 'x y', got {len(tokens)} fields")
        try:
            points.append((lineno, float(tokens[0]), float(tokens[1])))
        except ValueError as e:
            raise ValueError(f"{where}:{lineno}: coordinates must be numbers ({e})") from e
    if len(points) % 4:
        raise ValueError(f"{where}: {len(points)} points is not a multiple of 4 (4 lines per rectangle)")
    rects = []
    for k in range(0, len(points), 4):
        block = np.array([[x, y] for _, x, y in points[k : k + 4]])
        if np.isnan(block).any():
            continue  # Cornell marks unusable rectangles with NaN rows
        try:
            rects.append(corners_to_rect(block))
        except ValueError as e:
            raise ValueError(f"{where}:{points[k][0]}: {e}") from e
    return rects
