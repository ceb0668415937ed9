"""Did anything rise with the object? The test-lift check, from two depth frames of the fixed camera.

GrRN misses some relations: in the thirteenth session's learned benchmark 11 of the 19 insecure picks
were of objects something rested on. Lifting such an object carries or tips what rests on it. So the
hand first lifts the gripped object a little (PlanPick's test_lift) and the camera looks again: a
neighbour that rests or leans on it has risen with it. Three frames of the fixed camera, compared
point by point along the same camera rays, in the base frame:

- `before`, the round's frame (the arm out of view), tells where the arm is in the other two: a pixel
  more than max_rise higher there than in `before` shows the arm in front of the pile, and is left out;
- pixels on the hand are left out too: those whose point at the test lift lies inside a box around the
  fingers, the palm and the wrist (the hand's pose from forward kinematics), reaching down past the
  fingertips by the test lift's height;
- pixels of the target are left out: its top face (flood-filled in `before` from the grasp's centre,
  level or leaning: `top_face_mask(sloped=True)`), grown by a margin for the few pixels it moves up the image as it
  rises, and every pixel whose point in `before` lies within FOOTPRINT_MARGIN_M of the face seen from
  above (its sides, a can's flanks below its crest). Not the whole detection box: a box holds what lies
  beside and under the target too, and GrRN's boxes often hold an object it did not detect. In the
  twentieth session's learned benchmark a bar lifted the book it lay on (pile 3,300,051), its box holding
  both, and the box-wide exclusion saw nothing rise. Without a top face (no depth at the grasp's centre)
  the detection box, grown by the margin, stands in;
- except what stands above the target's top face: a point higher in `before` than the face's highest point
  by ABOVE_FACE_M cannot be the target's (its sides fall away below its top face). Such a point is compared
  even inside the face's margin and footprint, and inside the hand's box too where it is not the hand: the
  `gripped` frame sees the same height there as `before` (the hand was not in front of it), outside the
  hand's silhouette in `gripped` swept along the test lift's way up the image. What lies on the target lies
  right there, between the fingers and under the palm: in the twenty-seventh session's learned benchmark a
  plate rode on a book to the tray (pile 3,300,107), its pixels all inside the hand's box or the face's margin;
- `gripped` (after the grip, before the test lift) against `lifted` (at the test lift): whatever else
  rose by min_rise … max_rise between them rose with the object. Comparing with `gripped` rather than
  `before` leaves out what the approach and the grip moved: that happened already, lifting did not do it;
- the largest 4-connected patch of such pixels decides: min_pixels or more means something rose;
- what sank between them by min_rise … max_rise, and is still above the table after it (SUNK_FLOOR_M), is
  measured the same way: a neighbour that leans on the target's side sinks and tips as its support rises out
  from under it. In the twenty-ninth session's learned benchmark two such neighbours (piles 3,300,016 and
  3,300,186) sank by 7–9 mm over 500–1,000 pixels at the test lift and fell during the lift that followed,
  while nothing rose. Pixels that sink to the table are left out: there the table comes into view where the
  target stood (a duck's head beyond its top face's footprint), which in the same benchmark's traced test
  lifts made patches of up to 390 pixels. A surface behind the target (or a lower part of the target's own
  body) coming into view as the target's silhouette moves up the image can also read as sunk, but by the
  height between the two surfaces: in that benchmark such patches sank 14–20 mm in the median, the two
  leaners 7–9 mm. So a patch counts only when its median sink is at most SUNK_MAX_MEDIAN_M (a neighbour
  that loses the support of a target rising 12 mm sinks less than that), and the caller takes a larger
  patch for "sank" than for "rose" (VerifyLiftedAlone's min_sunk_pixels).

All frames must come from the same camera pose: a camera that moved between them would make the whole
pile seem to move.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from executive.depth_points import camera_points_grid, to_base
from robot.gripper_geometry import KG2, GripperGeometry
from robot.types import RGBDFrame

# How far around the hand points count as the hand (m): the hand's links are not boxes, and a depth
# pixel at the hand's silhouette may land a little off it.
HAND_MARGIN_M = 0.015
# Below the fingertips the box reaches this much further: at the `gripped` frame the hand stood a test
# lift (≤ 20 mm) lower than at the pose the box is placed at.
HAND_BELOW_TIPS_M = 0.02
# The hand box reaches this far up the approach axis from the end-effector point: the wrist and the
# first part of the forearm (the rest of the arm is far above the pile, beyond max_rise).
HAND_REACH_UP_M = 0.30
# A point this close to the target's top face, seen from above, is the target's (its sides, the flanks of a
# lying can below the crest the face covers): a neighbour resting on the target or under it reaches further.
FOOTPRINT_MARGIN_M = 0.01
FOOTPRINT_CELL_M = 0.002  # the top-down grid the face's footprint is drawn on
# Higher than the target's top face by this much (m), a point is not the target's: something on it.
ABOVE_FACE_M = 0.01
# The hand's silhouette in `gripped` is swept this far along the test lift's way (m, the longest test lift)
# and grown by this many pixels, to cover where the hand is in `lifted`.
SILHOUETTE_MARGIN_PX = 3
# A point lower than this above the table (base z = 0) after sinking is the table coming into view, not a neighbour.
SUNK_FLOOR_M = 0.008
# A patch whose median sink is larger than this is a surface behind coming into view, not a neighbour sinking
# with its support: every tree's test lift is 12 mm, and what leans on the target sinks less than it rises.
SUNK_MAX_MEDIAN_M = 0.012


@dataclass(frozen=True)
class LiftCheck:
    """What the two frames show: the largest patch of pixels outside the hand and the target that rose by
    min_rise … max_rise, its size, centre (u, v) and highest rise (m); the same for the largest patch that
    sank (staying above the table), with its deepest sink (m); and the pixels compared."""

    patch_pixels: int
    patch_center_uv: tuple[int, int] | None
    patch_rise_m: float
    compared_pixels: int
    sunk_pixels: int = 0
    sunk_center_uv: tuple[int, int] | None = None
    sunk_m: float = 0.0

    def raised(self, min_pixels: int) -> bool:
        return self.patch_pixels >= min_pixels

    def sank(self, min_pixels: int) -> bool:
        return self.sunk_pixels >= min_pixels


def hand_mask(points_base: np.ndarray, T_base_ee: np.ndarray, geometry: GripperGeometry = KG2) -> np.ndarray:
    """Points (…, 3) that lie on (or within HAND_MARGIN_M of) the hand: a box in the end-effector frame
    (+z approach, +x closing axis) around the open fingers, the palm and the wrist."""
    local = (points_base - T_base_ee[:3, 3]) @ T_base_ee[:3, :3]
    half_x = max(geometry.palm_half_length_m, geometry.max_opening_m / 2 + geometry.pad_thickness_m) + HAND_MARGIN_M
    half_y = max(geometry.palm_half_width_m, geometry.wrist_radius_m, geometry.pad_width_m / 2) + HAND_MARGIN_M
    z_lo, z_hi = -HAND_REACH_UP_M, geometry.pad_below_ee_m + HAND_MARGIN_M + HAND_BELOW_TIPS_M
    return (np.abs(local[..., 0]) <= half_x) & (np.abs(local[..., 1]) <= half_y) & (local[..., 2] >= z_lo) & (
        local[..., 2] <= z_hi
    )


def near_footprint(
    points_base: np.ndarray, valid: np.ndarray, face: np.ndarray, margin_m: float, filled: bool = False
) -> np.ndarray:
    """The pixels whose points (H, W, 3, base frame) lie within margin_m of the face's points seen from above
    (horizontal distance, on a FOOTPRINT_CELL_M grid); filled: of the convex hull of those points instead, across the
    hole that what stands on the face leaves in it (executive/on_face.py)."""
    face_xy = points_base[face & valid][:, :2]
    near = np.zeros(face.shape, bool)
    if face_xy.size == 0:
        return near
    cells = int(np.ceil(margin_m / FOOTPRINT_CELL_M))
    origin = face_xy.min(axis=0) - (cells + 1) * FOOTPRINT_CELL_M
    ij = np.floor((face_xy - origin) / FOOTPRINT_CELL_M).astype(int)
    grid = np.zeros((ij[:, 1].max() + cells + 2, ij[:, 0].max() + cells + 2), np.uint8)
    grid[ij[:, 1], ij[:, 0]] = 1
    if filled:
        cv2.fillConvexPoly(grid, cv2.convexHull(ij.astype(np.int32).reshape(-1, 1, 2)), 1)
    grid = cv2.dilate(grid, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * cells + 1, 2 * cells + 1)))
    q = np.floor((points_base[..., :2] - origin) / FOOTPRINT_CELL_M).astype(int)
    inside = valid & (q[..., 0] >= 0) & (q[..., 0] < grid.shape[1]) & (q[..., 1] >= 0) & (q[..., 1] < grid.shape[0])
    near[inside] = grid[q[..., 1][inside], q[..., 0][inside]] > 0
    return near


def _pixel(frame: RGBDFrame, point_base: np.ndarray) -> np.ndarray:
    """Where a base-frame point lies in the image (u, v, pixels)."""
    t = frame.T_base_camera
    return np.array(frame.intrinsics.project((np.asarray(point_base) - t[:3, 3]) @ t[:3, :3]))


def swept(mask: np.ndarray, motion_uv: np.ndarray, margin_px: int) -> np.ndarray:
    """The mask moved along motion_uv (pixels) in one-pixel steps, every step kept, grown by margin_px."""
    steps = int(np.ceil(np.abs(motion_uv).max())) + 1
    m8, out = mask.astype(np.uint8), np.zeros(mask.shape, np.uint8)
    for k in range(steps + 1):
        du, dv = motion_uv * k / steps
        out |= cv2.warpAffine(m8, np.float32([[1, 0, du], [0, 1, dv]]), (mask.shape[1], mask.shape[0]),
                              flags=cv2.INTER_NEAREST)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * margin_px + 1, 2 * margin_px + 1))
    return cv2.dilate(out, kernel).astype(bool)


def hand_in_view(
    before: RGBDFrame, box: np.ndarray, p0: np.ndarray, p1: np.ndarray, valid: np.ndarray, T_base_ee: np.ndarray,
    unchanged_m: float,
) -> np.ndarray:
    """Of the pixels inside the hand's box at the test lift (`box`), those that may show the hand: all but where
    the `gripped` frame sees the same height as `before` (within unchanged_m) outside the hand's silhouette in
    `gripped`, swept up the image along the test lift's way."""
    changed = np.abs(p1[..., 2] - p0[..., 2]) >= unchanged_m
    silhouette = hand_mask(p1, T_base_ee) & changed & valid
    origin, approach = T_base_ee[:3, 3], T_base_ee[:3, 2]
    motion = _pixel(before, origin) - _pixel(before, origin + HAND_BELOW_TIPS_M * approach)
    return box & (changed | swept(silhouette, motion, SILHOUETTE_MARGIN_PX))


def check_lift(
    before: RGBDFrame,
    gripped: RGBDFrame,
    lifted: RGBDFrame,
    T_base_ee: np.ndarray,
    target_box: tuple[float, float, float, float],
    target_face: np.ndarray | None = None,
    region_min: tuple[float, float] = (-0.3, -0.8),
    region_max: tuple[float, float] = (0.3, -0.2),
    min_rise: float = 0.004,
    max_rise: float = 0.04,
    margin_px: int = 20,
) -> LiftCheck:
    """Compare the frames after the grip and at the test lift (see the module docstring). T_base_ee is the
    hand's pose at the test lift, target_box the target's detection box (x1, y1, x2, y2, pixels) in
    `before` (left out only when there is no face), target_face (optional) a mask of its top face's pixels
    there. Raises ValueError when the frames do not come from the same camera pose and image size."""
    for name, frame in (("gripped", gripped), ("lifted", lifted)):
        if frame.depth_m.shape != before.depth_m.shape:
            raise ValueError(f"test-lift frames differ in size: before {before.depth_m.shape}, {name} "
                             f"{frame.depth_m.shape}")
        moved = np.abs(np.asarray(before.T_base_camera) - np.asarray(frame.T_base_camera)).max()
        if moved > 1e-3:
            raise ValueError(f"the camera moved between the frames (before and {name} differ by {moved:.4f}): the "
                             "test-lift check needs a camera fixed in the base frame")
    (cam0, valid0, _), (cam1, valid1, _), (cam2, valid2, _) = (
        camera_points_grid(f) for f in (before, gripped, lifted)
    )
    p0, p1, p2 = to_base(before, cam0), to_base(gripped, cam1), to_base(lifted, cam2)
    compared = valid0 & valid1 & valid2
    compared &= (p0[..., 0] >= region_min[0]) & (p0[..., 0] <= region_max[0])
    compared &= (p0[..., 1] >= region_min[1]) & (p0[..., 1] <= region_max[1])
    compared &= (p1[..., 2] - p0[..., 2] <= max_rise) & (p2[..., 2] - p0[..., 2] <= max_rise)  # the arm in front
    if target_face is not None and (target_face & valid0).any():
        face_top = float(np.percentile(p0[..., 2][target_face & valid0], 98))
        above = valid0 & (p0[..., 2] > face_top + ABOVE_FACE_M)
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * margin_px + 1, 2 * margin_px + 1))
        target = cv2.dilate(target_face.astype(np.uint8), kernel).astype(bool)
        target |= near_footprint(p0, valid0, target_face, FOOTPRINT_MARGIN_M)
        compared &= ~(target & ~above)
        box = hand_mask(p2, T_base_ee)
        compared &= ~(box & ~above)
        compared &= ~hand_in_view(before, box, p0, p1, valid0 & valid1, T_base_ee, min_rise)
    else:
        compared &= ~hand_mask(p2, T_base_ee)
        h, w = compared.shape
        x1, y1, x2, y2 = target_box
        u0, v0 = max(0, int(np.floor(x1)) - margin_px), max(0, int(np.floor(y1)) - margin_px)
        u1, v1 = min(w, int(np.ceil(x2)) + margin_px + 1), min(h, int(np.ceil(y2)) + margin_px + 1)
        compared[v0:v1, u0:u1] = False

    rise = p2[..., 2] - p1[..., 2]
    rose = compared & (rise >= min_rise) & (rise <= max_rise)
    sunk = compared & (-rise >= min_rise) & (-rise <= max_rise) & (p2[..., 2] >= SUNK_FLOOR_M)
    rose_px, rose_uv, rose_m = largest_patch(rose, rise)
    sunk_px, sunk_uv, sunk_m = largest_patch(sunk, -rise, max_median=SUNK_MAX_MEDIAN_M)
    return LiftCheck(
        patch_pixels=rose_px, patch_center_uv=rose_uv, patch_rise_m=rose_m, compared_pixels=int(compared.sum()),
        sunk_pixels=sunk_px, sunk_center_uv=sunk_uv, sunk_m=sunk_m,
    )


def largest_patch(
    mask: np.ndarray, amount: np.ndarray, max_median: float = np.inf
) -> tuple[int, tuple[int, int] | None, float]:
    """The largest 4-connected patch of the mask whose median amount is at most max_median: its size, centre
    (u, v) and the largest amount in it."""
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=4)
    sizes = stats[1:, cv2.CC_STAT_AREA].astype(float)
    if np.isfinite(max_median) and count > 1:
        medians = ndimage.median(amount, labels=labels, index=np.arange(1, count))
        sizes[np.asarray(medians) > max_median] = 0
    if count <= 1 or sizes.max() == 0:
        return 0, None, 0.0
    biggest = 1 + int(np.argmax(sizes))
    cu, cv = centroids[biggest]
    size, peak = int(stats[biggest, cv2.CC_STAT_AREA]), float(amount[labels == biggest].max())
    return size, (int(round(cu)), int(round(cv))), peak
