"""Ground-truth grasp rectangles: top-down parallel-jaw grasps derived from each object's geometry.

For every object, candidate closing axes come from its shape (across the narrow side of a box, any
angle around a standing can or a ball, across a lying cylinder). A candidate is kept only when
- the object's section along the closing axis fits the open hand with its clearance,
- nothing covers the object at the grasp centre (a ray from above hits the object first),
- the two finger footprints, lowered to the grasp height, stay above whatever lies under them
  (neighbours, the table, a wider part of the object itself: rays from above find that floor) while the
  pads still overlap the object below its top;
- the pads also stay above any other object that reaches into the space they sweep while closing
  (horizontal rays find it: a wider plate under a plate), so a grasp never pinches two objects;
- the faces the vertical pads close on are near vertical (`contact_tilt_rad`): a book leaning at 35°
  pinched across its tilt is squeezed on two edges at different heights, turns in the hand and slips
  out onto the pile below.
The hand approaches pre-shaped to the rectangle's opening, which is what the footprints assume.
With `max_lean_rad` (the oracle's option, never the training labels'), a box whose gripped faces lean
more than those 20° but no more than max_lean_rad also gets rectangles, centred on its top face and as
wide as the box is thick across those faces: a leaning grasp (executive.grasp_geometry) comes down the
top face's normal and checks its own fit in the depth image.
The kept grasp is projected into the image as a grasp-side rectangle (x, y, h, w, θ) whose w is the
opening before closing and h the pad width. `GraspCandidate` keeps the 3-D grasp for the oracle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

from perception.types import GraspRect, wrap_angle_deg
from robot.gripper_geometry import KG2, GripperGeometry
from twin.camera import CameraModel
from twin.objects import MAX_GRASP_WIDTH_M, Shape

RAY_TOP_Z = 1.0
GRASP_DEPTH_M = 0.02  # how far below the top surface the pad centres go, when the floor allows
MAX_GRASPS_PER_OBJECT = 8
OFFSET_STEP_M = 0.015  # spacing of candidate grasps along an object
ROWS = 9  # heights of horizontal rays through the pads' band (≈ 4 mm apart)
MAX_CONTACT_TILT_RAD = np.deg2rad(20.0)  # how far a gripped face may lean from vertical


@dataclass(frozen=True)
class GraspCandidate:
    center: np.ndarray  # grasp point (base frame), at grasp height
    top_z: float  # top surface of the object at the centre
    closing_axis: np.ndarray  # unit, horizontal
    width_m: float  # the object's section along the closing axis
    rect: GraspRect


def _rotation(q: np.ndarray) -> np.ndarray:
    return np.asarray(pb.getMatrixFromQuaternion(list(q))).reshape(3, 3)


def _horizontal(v: np.ndarray) -> np.ndarray | None:
    h = np.array([v[0], v[1], 0.0])
    n = np.linalg.norm(h)
    return h / n if n > 1e-6 else None


def _section(half: np.ndarray, rot: np.ndarray, u: np.ndarray) -> float:
    """Width of the oriented box along direction u (support width)."""
    return float(2 * np.sum(half * np.abs(rot.T @ u)))


def contact_tilt_rad(shape: Shape, rot: np.ndarray, u: np.ndarray) -> float:
    """How far from vertical the object's surface is where pads closing along u touch it: the angle
    between the surface normal there and the horizontal. A box is touched on the face whose normal is
    its body axis nearest u; a cylinder (can, cup, mug, plate) on its side wall, whose normal is u
    without its component along the cylinder's axis, or, closing within 45° of that axis, on its ends.
    A ball and an irregular mesh count as vertical (a ball is gripped about its equator; a mesh has no
    face to speak of)."""
    if shape.kind == "box":
        k = int(np.argmax(np.abs(rot.T @ u)))
        n = rot[:, k]
    elif shape.kind in ("cylinder", "cup", "mug"):
        a = rot[:, 2]
        if abs(u @ a) > np.cos(np.pi / 4):
            # Closing nearer the axis than the side: the pads press on the flat ends. (u minus its axis
            # component is then a tiny vector, pointing anywhere, up included, for a lying can.)
            n = a
        else:
            n = u - (u @ a) * a
    else:
        return 0.0
    n = n / np.linalg.norm(n)
    return float(np.arcsin(min(1.0, abs(n[2]))))


def candidate_axes(
    shape: Shape, position: np.ndarray, quat: np.ndarray, aabb_center: np.ndarray | None = None
) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """(centre xy, closing axis u, offset range along v) candidates before any collision check."""
    rot = _rotation(quat)
    half = shape.obb_half_extents()
    center = np.array([position[0], position[1], 0.0])
    if shape.kind == "mesh" and aabb_center is not None:  # a mesh's origin need not be its middle
        center = np.array([aabb_center[0], aabb_center[1], 0.0])
    out: list[tuple[np.ndarray, np.ndarray, float]] = []
    upright = abs(rot[2, 2]) > 0.8
    if shape.kind == "sphere" or (shape.is_round and upright):
        base = 0.0
        if shape.kind == "mug":  # close across the body, away from the handle's axis
            hx = _horizontal(rot[:, 0])
            base = float(np.arctan2(hx[1], hx[0])) + np.pi / 2 if hx is not None else 0.0
            angles = [base + d for d in np.deg2rad([-30, 0, 30])]
        else:
            angles = [base + a for a in np.deg2rad(np.arange(0, 180, 30))]
        for a in angles:
            out.append((center, np.array([np.cos(a), np.sin(a), 0.0]), 0.0))
        return out
    axes = [(_horizontal(rot[:, k]), k) for k in range(3)]
    axes = [(u, k) for u, k in axes if u is not None]
    # The two most horizontal body axes span the grasp plane.
    axes.sort(key=lambda uk: -np.linalg.norm(rot[:2, uk[1]]))
    directions = [u for u, _ in axes[:2]]
    if shape.kind == "mesh" and directions:
        # An irregular mesh (a duck on its side) often has no graspable section along its body axes
        # but does have one in between: try the diagonals too; measured_section decides.
        a0 = float(np.arctan2(directions[0][1], directions[0][0]))
        directions += [np.array([np.cos(a0 + d), np.sin(a0 + d), 0.0]) for d in np.deg2rad([45.0, 135.0])]
    for u in directions:
        v = np.array([-u[1], u[0], 0.0])
        along = _section(half, rot, v)
        out.append((center, u, max(0.0, along / 2 - KG2.pad_width_m / 2 - 0.006)))
    return out


def _ray_hits(client: int, starts: np.ndarray, ends: np.ndarray) -> list[tuple[int, float]]:
    res = pb.rayTestBatch(starts.tolist(), ends.tolist(), physicsClientId=client)
    return [(r[0], r[3][2]) for r in res]


def _footprint_points(center: np.ndarray, u: np.ndarray, v: np.ndarray, g: GripperGeometry) -> np.ndarray:
    pts = []
    for a in (-0.45, 0.0, 0.45):
        for b in (-0.45, 0.0, 0.45):
            pts.append(center + u * a * g.pad_thickness_m + v * b * g.pad_width_m)
    return np.asarray(pts)


def grasps_for_object(
    client: int,
    body: int,
    shape: Shape,
    camera: CameraModel,
    table_body: int,
    rng: np.random.Generator,
    g: GripperGeometry = KG2,
    max_lean_rad: float = 0.0,
) -> list[GraspCandidate]:
    position, quat = (np.asarray(x) for x in pb.getBasePositionAndOrientation(body, physicsClientId=client))
    rot = _rotation(quat)
    half = shape.obb_half_extents()
    kept: list[GraspCandidate] = []
    lo, hi = pb.getAABB(body, physicsClientId=client)
    aabb_center = (np.asarray(lo) + np.asarray(hi)) / 2
    for center, u, offset_range in candidate_axes(shape, position, quat, aabb_center):
        tilt = contact_tilt_rad(shape, rot, u)
        if tilt > MAX_CONTACT_TILT_RAD:
            if shape.kind == "box" and tilt <= max_lean_rad:
                kept += _leaning_candidates(client, body, half, rot, position, u, offset_range, camera, g)
            continue
        bound = _section(half, rot, u)  # the bounding box's width along u: an upper bound of the section
        v = np.array([-u[1], u[0], 0.0])
        for off in _offsets(offset_range):
            c = center + v * off
            hit_body, top_z = _ray_hits(client, np.array([[c[0], c[1], RAY_TOP_Z]]), np.array([[c[0], c[1], -0.1]]))[0]
            if hit_body != body:
                continue  # something lies on the object here, or the section misses it
            # The section the pads can touch, measured with horizontal rays (a mug's handle, a duck's
            # tail or a tilt make the bounding box much wider than what the fingers close on).
            section = measured_section(client, body, c, u, v, top_z, bound, g)
            if section is None or section[0] > MAX_GRASP_WIDTH_M:
                continue
            width, intruder_z = section
            finger_offset = width / 2 + g.clearance_m + g.pad_thickness_m / 2
            # The floor under each finger: whatever the rays from above meet first there — a neighbour,
            # the table, or a wider lower part of the object itself (the finger then stops above it).
            floor = intruder_z
            for side in (-1.0, 1.0):
                pts = _footprint_points(c + side * finger_offset * u, u, v, g)
                starts = pts.copy()
                starts[:, 2] = RAY_TOP_Z
                ends = pts.copy()
                ends[:, 2] = -0.1
                for b, z in _ray_hits(client, starts, ends):
                    if b >= 0:
                        floor = max(floor, z)
            grasp_z = max(top_z - GRASP_DEPTH_M, floor + g.pad_below_ee_m + g.min_floor_gap_m)
            if grasp_z > top_z + g.pad_below_ee_m - g.min_pad_overlap_m or width + 2 * g.clearance_m > g.max_opening_m:
                continue
            rect = project_grasp(camera, np.array([c[0], c[1], top_z]), u, width + 2 * g.clearance_m, g.pad_width_m)
            if rect is None:
                continue
            kept.append(GraspCandidate(np.array([c[0], c[1], grasp_z]), float(top_z), u, float(width), rect))
    if len(kept) > MAX_GRASPS_PER_OBJECT:
        pick = rng.choice(len(kept), MAX_GRASPS_PER_OBJECT, replace=False)
        kept = [kept[i] for i in sorted(pick)]
    return kept


def _offsets(offset_range: float) -> np.ndarray | list[float]:
    """Grasp centres along a long object, one every OFFSET_STEP_M either side of the middle: a neighbour
    leaning on one end leaves the rest free."""
    steps = int(np.ceil(offset_range / OFFSET_STEP_M)) if offset_range >= 0.004 else 0
    return np.linspace(-offset_range, offset_range, 2 * steps + 1) if steps else [0.0]


def _leaning_candidates(client, body, half, rot, position, u, offset_range, camera, g) -> list[GraspCandidate]:
    """Rectangles across a leaning box's faces closest to u, where a ray from above meets the box first;
    the opening is its thickness there plus the clearance (the horizontal section of a leaning box is
    wider than what pads square to its faces close on)."""
    k = int(np.argmax(np.abs(rot.T @ u)))
    width = float(2 * half[k])
    if width + 2 * g.clearance_m > g.max_opening_m:
        return []
    # Centred under the middle of the top face (seen from above, the box's middle lies off it, to the low side).
    up = int(np.argmax(np.abs(rot[2, :])))
    face = position + rot[:, up] * half[up] * np.sign(rot[2, up])
    center = np.array([face[0], face[1], 0.0])
    v = np.array([-u[1], u[0], 0.0])
    out = []
    for off in _offsets(offset_range):
        c = center + v * off
        hit_body, top_z = _ray_hits(client, np.array([[c[0], c[1], RAY_TOP_Z]]), np.array([[c[0], c[1], -0.1]]))[0]
        if hit_body != body:
            continue
        rect = project_grasp(camera, np.array([c[0], c[1], top_z]), u, width + 2 * g.clearance_m, g.pad_width_m)
        if rect is not None:
            out.append(GraspCandidate(np.array([c[0], c[1], top_z - GRASP_DEPTH_M]), float(top_z), u, width, rect))
    return out


def measured_section(
    client: int,
    body: int,
    c: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    top_z: float,
    bound: float,
    g: GripperGeometry = KG2,
) -> tuple[float, float] | None:
    """(width, intruder_z): the object's width along u through c, in the band the pads reach below its
    top, and the height of the highest place where another object reaches into the space the closing pads
    sweep (a wider book under the target, a plate under a plate; -inf if none): the pads must stay above
    it or they would pinch that object too and lift both. None if the rays miss the object."""
    z_lo = max(0.002, top_z - GRASP_DEPTH_M - g.pad_below_ee_m)
    reach = bound / 2 + 0.05
    starts, ends, mids = [], [], []
    for z in np.linspace(z_lo, top_z - 0.002, ROWS):
        for b in (-0.4, 0.0, 0.4):
            mid = np.array([c[0], c[1], z]) + v * b * g.pad_width_m
            for side in (-1.0, 1.0):
                starts.append(mid + side * u * reach)
                ends.append(mid)
                mids.append(mid)
    res = pb.rayTestBatch(starts, ends, physicsClientId=client)
    width = None
    for k in range(0, len(res), 2):
        a, b = res[k], res[k + 1]
        if a[0] == body and b[0] == body:
            span = float(abs((np.asarray(b[3]) - np.asarray(a[3])) @ u))
            width = span if width is None else max(width, span)
    if width is None:
        return None
    # Between the open pads' inner faces: anything but the target that a horizontal ray meets first.
    sweep = width / 2 + g.clearance_m + g.pad_thickness_m
    intruder_z = -np.inf
    for r, mid in zip(res, mids, strict=True):
        if r[0] >= 0 and r[0] != body and abs((np.asarray(r[3]) - mid) @ u) < sweep:
            intruder_z = max(intruder_z, float(mid[2]) + (top_z - 0.002 - z_lo) / (ROWS - 1))  # to the next row
    return width, intruder_z


def project_grasp(
    camera: CameraModel, top: np.ndarray, u: np.ndarray, opening: float, pad_width: float
) -> GraspRect | None:
    """Project a 3-D grasp (centre on the top surface, closing axis u) into a grasp-side rectangle."""
    t_cb = np.linalg.inv(camera.T_base_camera())
    k = camera.intrinsics
    v = np.array([-u[1], u[0], 0.0])

    def px(p: np.ndarray) -> np.ndarray:
        q = t_cb[:3, :3] @ p + t_cb[:3, 3]
        return np.array(k.project(q))

    c = px(top)
    a, b = px(top - u * opening / 2), px(top + u * opening / 2)
    s1, s2 = px(top - v * pad_width / 2), px(top + v * pad_width / 2)
    if not (0 <= c[0] < k.width and 0 <= c[1] < k.height):
        return None
    d = b - a
    theta = wrap_angle_deg(float(np.degrees(np.arctan2(d[1], d[0]))))
    return GraspRect(float(c[0]), float(c[1]), float(np.linalg.norm(s2 - s1)), float(np.linalg.norm(d)), theta)


def visible_at_center(rect: GraspRect, segmentation: np.ndarray, body: int) -> bool:
    """The camera sees the object at the rectangle's centre (an oblique view can hide it behind another)."""
    u, v = int(round(rect.cx)), int(round(rect.cy))
    h, w = segmentation.shape
    return 0 <= u < w and 0 <= v < h and int(segmentation[v, u]) == body
