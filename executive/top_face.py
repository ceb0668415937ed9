"""The top face under a pixel, from the depth image: how it is oriented on the table and how elongated it is.

Pads closing across a box (a bar, a book) at an angle to its sides first touch two diagonal corners;
squeezed, the box turns in the hand until its sides lie flat against the pads, and its ends sweep
whatever lies beside it. In three benchmark runs of the learned trees (eleventh and twelfth sessions,
picks repeated between runs counted once), a closing axis turned off CSL-YOLO's rectangle on an object
GrRN called a box, a book or a bar was insecure on 15 of 41 picks when turned ±30° or ±60°, and on 1 of
28 when turned 0° or 90°.
ComputeGraspPose uses this to keep a turned axis square to an elongated face, and (square) to turn a
rectangle's axis that is a little off a box's sides onto them: pads closing 13° off the sides of a book
standing on end touched it at two corners, held it with the friction at its limit and lost it on the way
to the tray (pile 3,300,043, seventeenth session).

The face is the region of the image connected to the pixel whose points stand within FACE_BAND_M of the
pixel's height (a box's flat top; the crest of a lying can, along its axis). Heights, not depths: seen at
an angle, a box's side wall joins its top to the table in small depth steps. Its points in the base frame,
seen from above, give the minimum-area rectangle whose sides are the face's axes. The test lift's check also
asks for the face as it leans (`sloped`: heights from a plane fitted to the face, refitted until it stops
growing): a bar with one end on the table has a level band only across its middle.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from executive.depth_points import camera_points_grid, to_base
from robot.types import RGBDFrame

FACE_BAND_M = 0.008  # points of the face stand this close to the pixel's height (depth noise ≤ 2 mm a pixel)
FACE_WINDOW_PX = 130  # the face is looked for this far around the pixel (≈ 14 cm at 0.7 m)
FACE_MIN_PIXELS = 40  # fewer: too little of it is seen to tell its shape
ELONGATED_ASPECT = 1.4  # a face whose long side is this much longer than its short side has a direction
SQUARE_TOLERANCE_DEG = 15.0  # a closing axis this close to one of the face's axes closes square on its sides
# A face that fills this much of its minimum-area rectangle (its convex hull's area) is a box's: its sides are
# the rectangle's. A disc fills π/4 ≈ 0.79 (a can's, a plate's top): its rectangle's axes mean nothing.
RECTANGULAR_FILL = 0.9
# A leaning face: the plane is fitted to the face and the face flooded again from it, at most SLOPE_REFITS times,
# until it grows by less than SLOPE_GROWTH (a band across a slope gives the slope short: it takes a few rounds).
SLOPE_REFITS = 8
SLOPE_GROWTH = 1.05


@dataclass(frozen=True)
class TopFace:
    long_axis: np.ndarray  # unit, horizontal (base frame), along the face's long side
    long_m: float
    short_m: float
    fill: float = 1.0  # the face's convex hull's area over its minimum-area rectangle's (seen from above)
    centre: np.ndarray | None = None  # (x, y) in the base frame: the middle of the face's minimum-area rectangle
    # The face's pixels: a mask of the window it was looked for in, and the window's top-left pixel (see covers).
    window_mask: np.ndarray | None = field(default=None, compare=False, repr=False)
    window_origin: tuple[int, int] = field(default=(0, 0), compare=False, repr=False)

    @property
    def aspect(self) -> float:
        return self.long_m / max(self.short_m, 1e-6)

    @property
    def elongated(self) -> bool:
        return self.aspect >= ELONGATED_ASPECT

    def off_square_deg(self, axis: np.ndarray) -> float:
        """How far (°, 0 to 45) the horizontal `axis` is from the nearer of the face's two axes."""
        return abs(self.turn_to_square(axis))

    @property
    def rectangular(self) -> bool:
        """The face is a box's: its minimum-area rectangle's sides are its own."""
        return self.fill >= RECTANGULAR_FILL

    def turn_to_square(self, axis: np.ndarray) -> float:
        """The signed turn (°, counter-clockwise seen from above, -45 to 45) that brings the horizontal `axis`
        onto the nearer of the face's two axes."""
        a = np.degrees(np.arctan2(axis[1], axis[0]) - np.arctan2(self.long_axis[1], self.long_axis[0])) % 90.0
        return float(-a if a <= 45.0 else 90.0 - a)

    def covers(self, u: float, v: float) -> bool:
        """Pixel (u, v) shows this face (False where the face was found without its pixels)."""
        if self.window_mask is None:
            return False
        ui, vi = int(round(u)) - self.window_origin[0], int(round(v)) - self.window_origin[1]
        h, w = self.window_mask.shape
        return 0 <= ui < w and 0 <= vi < h and bool(self.window_mask[vi, ui])

    def closes_askew(self, axis: np.ndarray) -> bool:
        """Pads closing along `axis` would meet this face's sides at an angle, and turn it in the hand."""
        return self.elongated and self.off_square_deg(axis) > SQUARE_TOLERANCE_DEG


def _flood_face(
    frame: RGBDFrame, u: float, v: float, sloped: bool = False
) -> tuple[np.ndarray, np.ndarray, int, int] | None:
    """The face under pixel (u, v) in the window around it: its mask, the window's base-frame points, and
    the window's top-left pixel; None where there is no depth or too little of the face is seen. With
    sloped, the face may lean (a bar with one end on the table): a plane is fitted to the level band
    round the pixel and the face flooded again within FACE_BAND_M of that plane, refitted and flooded
    until it stops growing, so it follows the slope beyond the band level with the pixel; the level band
    is kept too (where the refitted plane goes astray, at an edge, it is all there is)."""
    h, w = frame.depth_m.shape
    ui, vi = int(round(u)), int(round(v))
    if not (0 <= ui < w and 0 <= vi < h) or frame.depth_m[vi, ui] <= 0:
        return None
    r = FACE_WINDOW_PX
    cam, valid, (x0, y0) = camera_points_grid(frame, window=(ui - r, vi - r, ui + r + 1, vi + r + 1))
    base = to_base(frame, cam)
    seed = (ui - x0, vi - y0)
    level = _flood(base[..., 2], valid, seed)
    if int(level.sum()) < FACE_MIN_PIXELS:
        return None
    if sloped:
        return level | _follow_slope(base, valid, seed, level), base, x0, y0
    return level, base, x0, y0


def _follow_slope(base: np.ndarray, valid: np.ndarray, seed: tuple[int, int], level: np.ndarray) -> np.ndarray:
    """The face flooded from `seed` within FACE_BAND_M of the plane fitted to it, refitted until it grows by
    less than SLOPE_GROWTH (at most SLOPE_REFITS times); nothing where a flood finds too little of it."""
    face = level
    for _ in range(SLOPE_REFITS):
        wider = _flood(base[..., 2] - _plane_through(base, face), valid, seed)
        if int(wider.sum()) < FACE_MIN_PIXELS:
            return np.zeros_like(level)
        grown = int(wider.sum()) > SLOPE_GROWTH * int(face.sum())
        face = wider
        if not grown:
            break
    return face


def _flood(height: np.ndarray, valid: np.ndarray, seed: tuple[int, int]) -> np.ndarray:
    """The region connected to pixel `seed` whose heights lie within FACE_BAND_M of the seed's."""
    height = np.where(valid, height, -1.0).astype(np.float32)  # no reading: never part of a face
    mask = np.zeros((height.shape[0] + 2, height.shape[1] + 2), np.uint8)
    flags = 4 | cv2.FLOODFILL_MASK_ONLY | cv2.FLOODFILL_FIXED_RANGE | (1 << 8)
    cv2.floodFill(height, mask, seed, 0, FACE_BAND_M, FACE_BAND_M, flags)
    return mask[1:-1, 1:-1] > 0


def _plane_through(base: np.ndarray, face: np.ndarray) -> np.ndarray:
    """The height (H, W) at every point of `base` of the plane fitted to the face's points."""
    pts = base[face]
    mean = pts.mean(axis=0)
    design = np.column_stack([pts[:, 0] - mean[0], pts[:, 1] - mean[1], np.ones(len(pts))])
    (a, b, c), *_ = np.linalg.lstsq(design, pts[:, 2], rcond=None)
    return a * (base[..., 0] - mean[0]) + b * (base[..., 1] - mean[1]) + c


def top_face_mask(frame: RGBDFrame, u: float, v: float, sloped: bool = False) -> np.ndarray | None:
    """The pixels (a mask the size of the image) of the face under pixel (u, v); None as for top_face.
    sloped: the face may lean, and is followed down its slope as well (see `_flood_face`)."""
    flooded = _flood_face(frame, u, v, sloped)
    if flooded is None:
        return None
    face, _, x0, y0 = flooded
    full = np.zeros(frame.depth_m.shape, bool)
    full[y0 : y0 + face.shape[0], x0 : x0 + face.shape[1]] = face
    return full


def top_face(frame: RGBDFrame, u: float, v: float) -> TopFace | None:
    """The face under pixel (u, v), or None where there is no depth or too little of the face is seen."""
    flooded = _flood_face(frame, u, v)
    if flooded is None:
        return None
    face, base, x0, y0 = flooded
    xy = base[face][:, :2].astype(np.float32)
    (mid_x, mid_y), (side_a, side_b), angle = cv2.minAreaRect(xy)
    middle = np.array([mid_x, mid_y])
    fill = float(cv2.contourArea(cv2.convexHull(xy))) / max(float(side_a * side_b), 1e-12)
    t = np.deg2rad(angle)
    along_a = np.array([np.cos(t), np.sin(t), 0.0])  # OpenCV's angle is that of the side of length side_a
    if side_a >= side_b:
        return TopFace(along_a, float(side_a), float(side_b), fill, middle, face, (x0, y0))
    return TopFace(np.array([-along_a[1], along_a[0], 0.0]), float(side_b), float(side_a), fill, middle, face, (x0, y0))
