"""From an image grasp rectangle to a 3-D grasp: rectangle + depth + intrinsics + camera pose.

The depth frame becomes a height map of points in the base frame. The rectangle's centre pixel gives
the top surface under the grasp (where it lies on a side face the camera sees, the face's top edge:
`raised_onto_top_edge`); its closing axis, intersected with the horizontal plane through that
point, gives the closing direction and the opening. The points under each finger's footprint give the
floor the finger must stay above, which sets how deep the hand may go — the same rule the twin's
label generator uses, so a good rectangle gives a grasp that fits. The floor also covers the space each
pad sweeps while closing, from where it comes down in to the target's side as the depth image shows it
(`object_sides`), so a neighbour reaching in under the target's edge, or the rim of what the target lies
on, is not pinched as well.

Leaning grasps: where the top surface under the centre is flat and leans along the closing axis by
LEAN_MIN_DEG or more (a book lying across two mugs), pads coming straight down would press on faces that
lean as much and squeeze the object out of the hand. The hand then comes down the surface's normal, its
closing axis raised by the same angle, so the pads meet the faces square; the same floor rule runs in
that tilted frame.

The hand's body: the palm plate and the wrist above the pads (robot.gripper_geometry) come down with
them, over a wider footprint. Whatever stands under that footprint higher than where they stop (a tall
neighbour beside a short target) would be pressed down by the arm's full force; the grasp then goes
shallower until they clear it, or does not fit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from executive.depth_points import points_in_base
from executive.top_face import TopFace, top_face, top_face_mask
from perception.types import GraspRect
from robot.grasp_pose import leaning_grasp, top_down_grasp
from robot.gripper_geometry import KG2, GripperGeometry
from robot.types import Pose, RGBDFrame

GRASP_DEPTH_M = 0.02  # pads' reference point this far under the top surface when the floor allows
DEPTH_NOISE_ALLOWANCE_M = 0.002
FLOOR_RANK = 4  # points (at stride 2) that must rise to a height before it counts as the floor
SWEEP_MARGIN_M = 0.004  # the object's own side (and its depth edge pixels) lie inside this
# The rectangle's opening includes 10 mm of clearance per side; a few mm over the hand's 85 mm (pixel
# rounding, perspective) still closes on the object.
OPENING_TOLERANCE_M = 0.004
WIDEN_STEP_M = 0.005  # opening increments when a rectangle is widened to fit (see grasp_pose_from_rect)
TURN_MIN_OPENING_M = 0.02  # a turned closing axis (see grasp_pose_from_rect) is tried from this opening up
# Pads pressing on faces that lean more than this from vertical slip (the twin's grasp labels keep no such
# grasp, twin.grasps.MAX_CONTACT_TILT_RAD); a surface leaning this much along the closing axis gets a leaning grasp.
LEAN_MIN_DEG = 20.0
MAX_LEAN_DEG = 45.0  # the steepest lean a tree may ask for: past it the wrist comes down nearly sideways
LEAN_PATCH_M = 0.012  # the height profile along the closing axis that gives the lean: this far either side
LEAN_BIN_M = 0.001
LEAN_MIN_BINS = 6  # in each half of the profile
LEAN_LINE_RMS_M = 0.0015  # a half of the profile that a line fits this well is flat (depth noise ≤ 2 mm a pixel)
LEAN_FACE_M = 0.005  # in the leaning hand's frame, depth points this close to the top's height are the face
# A box leaning 35-40° with its lower edge on the table leaves a wedge under its downhill face that the
# downhill pad, 12 mm thick and parallel to the face, cannot reach the full min_pad_overlap_m into while
# staying clear of the table; flat on a flat face, a pad this far down still holds it (see `_leaning`).
LEAN_MIN_PAD_OVERLAP_M = 0.010
LEAN_BEND_DEG = 10.0  # two flat halves sloping this differently are a curved surface (a can's: ≈ 20-30°) ...
LEAN_EDGE_DEG = 45.0  # ... or, this differently, an edge between two faces (a box's: ≈ 90°)
# A closing axis this close to a box's side already closes flat on it: the face's axes, from the depth image,
# are no surer than that.
SQUARE_MIN_DEG = 2.0
MAX_SQUARE_DEG = 45.0  # the most a tree may ask for: a closing axis is never further than this from a side
MAX_SHIFT_M = 0.04  # the most a tree may move a centre along the pads: further is another spot than the rectangle's
MAX_RECENTRE_M = 0.05  # recentre's largest threshold: a book's or a bar's half length is 55-85 mm
ACROSS_DEG = 45.0  # recentre moves only a closing axis at least this far from the face's long side (closing across it)
# The object's surface under the pads' band, walked out from the centre in SIDE_BIN_M bins (each its highest
# point), ends where it steps down by more than SIDE_STEP_M from one bin to the next (the surface of what it
# rests on, or the table, beyond its side) or SIDE_GAP_BINS bins in a row show nothing (see `object_sides`).
SIDE_BIN_M = 0.004  # two depth pixels at 0.7 m and stride 2: every bin holds a point where the surface is seen
SIDE_STEP_M = 0.008  # as executive.top_face's FACE_BAND_M: a ball's or a lying can's flank falls less per bin
SIDE_GAP_BINS = 1
# Round a centre on a side face (`raised_onto_top_edge`), the points this near it in plan reach its top edge; they
# rise more than EDGE_STEP_M above the centre's depth only there (depth noise ≤ 2 mm, a 45° slope 4 mm).
EDGE_RADIUS_M = 0.004
EDGE_STEP_M = 0.006
BODY_CLEARANCE_M = 0.005  # the palm and the wrist stop at least this far above whatever stands under them
BODY_SIDE_MARGIN_M = 0.005  # their footprint, this much larger all round (the approach line's tolerance)


@dataclass(frozen=True)
class GraspPose3D:
    ok: bool
    reason: str  # why it does not fit; "ok", or how it was made to fit, when it does
    pose: Pose | None = None
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0
    opening_m: float = 0.0
    top_z: float = 0.0
    floor_z: float = 0.0  # under the fingers; for a leaning grasp, a height up its approach in its tilted frame
    widened: bool = False  # it fits only with a wider opening than the rectangle's
    turned_deg: float | None = None  # it fits only with the closing axis turned by this much (see turns_deg)
    lean_deg: float | None = None  # a leaning grasp: the closing axis raised by this much (see lean_max_deg)
    shifted_m: float = 0.0  # it fits only with the centre moved this far along the pads (see shifts_m)
    squared_deg: float = 0.0  # the rectangle's closing axis was turned this much onto a box's side (see square_deg)
    recentred_m: float = 0.0  # the centre was moved this far along an elongated box to its middle (see recentre_m)


def lean_patch(frame: RGBDFrame, rect: GraspRect, depth: float) -> np.ndarray:
    """Every depth pixel round the rectangle's centre, in the base frame, far enough out for `surface_lean`."""
    r = int(np.ceil(LEAN_PATCH_M * frame.intrinsics.fx / depth)) + 2
    u, v = int(round(rect.cx)), int(round(rect.cy))
    return points_in_base(frame, stride=1, window=(u - r, v - r, u + r + 1, v + r + 1))


def surface_lean(patch: np.ndarray, top: np.ndarray, axis: np.ndarray) -> float | None:
    """How far (rad) the surface at `top` leans along the horizontal unit axis, positive when it faces
    towards +axis; None when the depth image does not show a flat face there.

    The height profile along the axis of the `patch` points (`lean_patch`) in the pads' band within
    LEAN_PATCH_M of the centre, as the median of each LEAN_BIN_M bin (a steep side past an edge fills few
    bins with many pixels, and must not outvote the face). A line is fitted to each half of the profile: a half that a
    line does not fit (LEAN_LINE_RMS_M) holds an edge, and the other half's slope is the face's; two halves
    that both fit but slope differently (LEAN_BEND_DEG) are a curved surface (a ball, a lying can), whose
    slope off its crest says nothing about where the pads will touch, unless they bend as sharply as an
    edge between two faces (LEAN_EDGE_DEG: the centre on a leaning box's upper edge), where the flatter
    one is the top face."""
    rel = patch[:, :2] - top[:2]
    along, across = rel @ axis[:2], rel @ np.array([-axis[1], axis[0]])
    near = (np.abs(along) < LEAN_PATCH_M) & (np.abs(across) <= KG2.pad_width_m / 2)
    index = np.floor((along[near] + LEAN_PATCH_M) / LEAN_BIN_M).astype(int)
    heights = patch[near, 2] - top[2]
    bins = [(k, hs) for k in np.unique(index) if len(hs := heights[index == k]) >= 3]
    x = np.array([(k + 0.5) * LEAN_BIN_M - LEAN_PATCH_M for k, _ in bins])
    h = np.array([np.median(hs) for _, hs in bins])
    halves = []
    for side in (x <= LEAN_BIN_M, x >= -LEAN_BIN_M):
        if side.sum() < LEAN_MIN_BINS:
            continue
        slope, offset = np.polyfit(x[side], h[side], 1)
        rms = float(np.sqrt(np.mean((slope * x[side] + offset - h[side]) ** 2)))
        if rms <= LEAN_LINE_RMS_M:
            halves.append(float(np.arctan(slope)))
    if not halves:
        return None
    if len(halves) == 2:
        bend = abs(halves[0] - halves[1])
        if bend > np.deg2rad(LEAN_EDGE_DEG):  # the centre on an edge: the top face is the flatter side
            halves = [min(halves, key=abs)]
        elif bend > np.deg2rad(LEAN_BEND_DEG):
            return None
    return -float(np.mean(halves))  # rising towards +axis: the surface faces −axis


def _ray_to_plane(frame: RGBDFrame, u: float, v: float, z_plane: float) -> np.ndarray | None:
    k = frame.intrinsics
    t = frame.T_base_camera
    d = t[:3, :3] @ np.array([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0])
    o = t[:3, 3]
    if abs(d[2]) < 1e-9:
        return None
    s = (z_plane - o[2]) / d[2]
    return o + s * d if s > 0 else None


def _center_depth(frame: RGBDFrame, u: float, v: float, radius: int = 2) -> float:
    h, w = frame.depth_m.shape
    ui, vi = int(round(u)), int(round(v))
    patch = frame.depth_m[max(0, vi - radius) : min(h, vi + radius + 1), max(0, ui - radius) : min(w, ui + radius + 1)]
    good = patch[patch > 0]
    return float(np.median(good)) if good.size else 0.0


def raised_onto_top_edge(cloud: np.ndarray, top: np.ndarray) -> np.ndarray:
    """`top` (the median depth at the centre, in the base frame) raised to the object's top edge where the
    centre lies on a side face the camera sees: the `cloud` points (base frame; points_in_base's stride 2) within
    EDGE_RADIUS_M of it in plan reach, FLOOR_RANK-th highest, more than EDGE_STEP_M above it.

    A steep face seen from the side collapses in plan, so the points round the centre run from the top edge
    down the face. On pile 3,300,099 CSL-YOLO's rectangle lay on a bar's front face; the median at its centre
    stood 15 mm below the bar's top, and the pads, their depth measured from there, went down past the bar's
    underside and closed on the rim of the mug under it (which the bar hid from the camera), carrying both.
    The point keeps its place in plan: the ray through the centre meets the top's height in front of the
    face, off the object."""
    rel = cloud[:, :2] - top[:2]
    z = cloud[np.einsum("ij,ij->i", rel, rel) <= EDGE_RADIUS_M**2, 2]
    if z.size < FLOOR_RANK:
        return top
    high = float(np.sort(z)[-FLOOR_RANK])
    return top if high - top[2] <= EDGE_STEP_M else np.array([top[0], top[1], high])


def grasp_pose_from_rect(
    rect: GraspRect,
    frame: RGBDFrame,
    cloud: np.ndarray | None = None,
    gripper: GripperGeometry = KG2,
    shallow: bool = False,
    widen_m: float = 0.0,
    turns_deg: tuple[float, ...] = (),
    lean_max_deg: float = 0.0,
    shifts_m: tuple[float, ...] = (),
    square_deg: float = 0.0,
    recentre_m: float = 0.0,
) -> GraspPose3D:
    """The top-down grasp pose for a rectangle, or ok=False with the reason it does not fit.

    recentre_m: where the top face under the centre is an elongated box's (a book's or a bar's top, seen from
    above: executive.top_face) and the rectangle closes across it more than this far from the face's middle
    along its length, the same search (squaring included) is first tried with the centre moved along the
    length onto the middle; the rectangle as detected only if nothing fits there. Lifted near one end, a
    heavy book swings down about the pads and sweeps whatever lies beside it. 0: off.

    square_deg: where the top face under the centre is a box's (executive.top_face: a rectangle seen from
    above) and the rectangle's closing axis is off its nearer side's normal by no more than this, the axis
    is turned onto it before anything else is tried, so the pads close flat on two sides rather than on
    two corners (a box held by its corners holds with the friction at its limit, and slips out on the
    way). 0: off.

    shallow: the object rests on another one, whose top may hide right under the object's sides where
    the depth image cannot see it (a plate on a plate of the same size); the pads then reach only the
    minimum overlap down the object's side instead of GRASP_DEPTH_M, so they close above what it rests on.

    widen_m: when the fingers would land on something too high at the rectangle's opening, try openings
    up to this much wider (in WIDEN_STEP_M steps, never past the hand's), keeping the centre and the
    closing axis. A learned detector's widths run short of the object more often than its centres and
    angles are wrong; each wider opening is checked by the same floor rule, so what fits is clear of
    everything under and beside the pads.

    turns_deg: when neither fits, search the closing axes turned by these angles about the centre (0:
    the rectangle's own axis), in order, each from TURN_MIN_OPENING_M up to the hand's opening in
    WIDEN_STEP_M steps. The first opening whose pads clear everything is the tightest that closes on the
    object along that axis, so the depth image, not the rectangle, gives the width. For the rectangles
    of a detector whose centres are good but whose angles or widths are not (an axis across a
    neighbour, a width past the hand's). An axis askew to an elongated top face under the centre is
    not tried (executive.top_face: the object would turn in the hand and sweep its neighbours).

    lean_max_deg: where the surface at the centre is flat and leans along a closing axis (the rectangle's or
    a turned one) by LEAN_MIN_DEG up to this many degrees, that axis gets a leaning grasp instead: the
    approach down the surface's normal, the closing axis raised by the lean, at the narrowest opening whose
    pads clear everything in that tilted frame. 0: off.

    shifts_m: when nothing above fits, the centre moved along the pads (across the closing axis) by these
    distances, each way, staying on the top face under the centre (executive.top_face), and everything
    above searched again there. Where one spot of an object is hemmed in (a lying mug's handle under a
    pad, the corner of a neighbour) the pads can often close a little further along it."""
    k = frame.intrinsics
    if not (0 <= rect.cx < k.width and 0 <= rect.cy < k.height):
        return GraspPose3D(False, f"rectangle centre ({rect.cx:.0f}, {rect.cy:.0f}) is outside the image")
    depth = _center_depth(frame, rect.cx, rect.cy)
    if depth <= 0:
        return GraspPose3D(False, "no depth reading at the rectangle centre")
    seen = frame.T_base_camera[:3, :3] @ k.deproject(rect.cx, rect.cy, depth) + frame.T_base_camera[:3, 3]
    cloud = points_in_base(frame) if cloud is None else cloud
    top = raised_onto_top_edge(cloud, seen)
    t = np.deg2rad(rect.theta_deg)
    du, dv = np.cos(t) * rect.w / 2, np.sin(t) * rect.w / 2
    a = _ray_to_plane(frame, rect.cx - du, rect.cy - dv, top[2])
    b = _ray_to_plane(frame, rect.cx + du, rect.cy + dv, top[2])
    if a is None or b is None:
        return GraspPose3D(False, "the closing axis does not meet the table plane")
    axis = b - a
    axis[2] = 0.0
    opening = float(np.linalg.norm(axis))
    if opening < 1e-4:
        return GraspPose3D(False, "degenerate rectangle (zero opening)")
    axis /= opening
    # The face under the centre, found once: recentring, squaring and the turned axes all read it.
    face = top_face(frame, rect.cx, rect.cy) if square_deg > 0 or recentre_m > 0 else None
    if recentre_m > 0:
        middle = _recentred(rect, frame, seen, face, axis, recentre_m)
        if middle is not None:
            moved, moved_m = middle
            fit = grasp_pose_from_rect(moved, frame, cloud=cloud, gripper=gripper, shallow=shallow, widen_m=widen_m,
                                       turns_deg=turns_deg, lean_max_deg=lean_max_deg, shifts_m=shifts_m,
                                       square_deg=square_deg)
            if fit.ok:
                return replace(fit, reason=f"centre moved {moved_m * 1000:.0f} mm along the object to its middle, "
                                           f"{fit.reason}", recentred_m=moved_m)
    squared = _turn_onto_box_side(face, axis, square_deg)
    axis = _rotated(axis, squared) if squared else axis
    rel = cloud[:, :2] - top[:2]  # every point's offset from the centre, for each closing axis tried
    # The points the hand's body can reach over, whichever way it turns: a few thousand of the cloud's ~77,000.
    m = BODY_SIDE_MARGIN_M
    palm_corner = np.hypot(gripper.palm_half_length_m + m, gripper.palm_half_width_m + m)
    body_reach = max(palm_corner, gripper.wrist_radius_m + m)
    near = np.einsum("ij,ij->i", rel, rel) <= body_reach**2
    near_rel, near_z = rel[near], cloud[near, 2]
    patch = lean_patch(frame, rect, depth) if lean_max_deg > 0 else None  # one patch for every axis tried
    lean = surface_lean(patch, top, axis) if patch is not None else None
    if _leans(lean, lean_max_deg):
        first = _leaning(top, axis, lean, cloud, gripper)
    elif opening > gripper.max_opening_m + OPENING_TOLERANCE_M:
        first = GraspPose3D(
            False, f"needs an opening of {opening * 1000:.0f} mm > {gripper.max_opening_m * 1000:.0f} mm"
        )
    else:
        band = _pad_band(rel, cloud[:, 2], axis, gripper)
        body = _body_floor_top_down(near_rel, near_z, axis, gripper)
        first = _fit(top, axis, opening, *band, gripper, shallow, body_floor=body)
        if not first.ok and widen_m > 0:
            first = _widened(top, axis, opening, band, gripper, shallow, widen_m, first, body)
    if not first.ok and turns_deg:
        face = face if square_deg > 0 or recentre_m > 0 else top_face(frame, rect.cx, rect.cy)
        first = _turned(face, top, axis, patch, first, rel, cloud, near_rel, near_z, gripper, shallow, turns_deg,
                        lean_max_deg)
    if not first.ok and shifts_m:
        first = _shifted(rect, frame, seen, axis, first, cloud, gripper, shallow, widen_m, turns_deg, lean_max_deg,
                         shifts_m, square_deg)
    if squared and first.ok and not first.squared_deg:
        return replace(first, reason=f"closing axis squared to the box's side by {squared:+.0f}°, {first.reason}",
                       squared_deg=squared)
    return first


def _rotated(axis: np.ndarray, deg: float) -> np.ndarray:
    """The horizontal `axis` turned by `deg` counter-clockwise, seen from above."""
    c, s = np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))
    return np.array([c * axis[0] - s * axis[1], s * axis[0] + c * axis[1], 0.0])


def _turn_onto_box_side(face: TopFace | None, axis: np.ndarray, square_deg: float) -> float:
    """The turn (°) that puts `axis` square to the top face under the rectangle's centre, when the face is a
    box's and the turn is no more than square_deg; 0 otherwise (see grasp_pose_from_rect)."""
    if face is None or not face.rectangular:
        return 0.0
    turn = face.turn_to_square(axis)
    return turn if SQUARE_MIN_DEG <= abs(turn) <= square_deg else 0.0


def _recentred(rect: GraspRect, frame: RGBDFrame, seen: np.ndarray, face: TopFace | None, axis: np.ndarray,
               recentre_m: float) -> tuple[GraspRect, float] | None:
    """The rectangle moved along the elongated box face under its centre onto the face's middle, and how far
    (see grasp_pose_from_rect's recentre_m); None where it is not to be moved: no such face, a closing axis
    along the face rather than across it, a centre already within recentre_m of the middle, or a middle
    that the image does not show on the same face (something stands on it or in front of it).

    The centre is moved from `seen`, the surface point the centre pixel sees (as _shifted does, for the
    same reason), so the move stays on the face's plane."""
    if face is None or face.centre is None or not (face.rectangular and face.elongated):
        return None
    if abs(float(np.dot(axis, face.long_axis))) > np.cos(np.deg2rad(ACROSS_DEG)):
        return None  # closing along the length: its middle is no better a place
    off = float(np.dot(seen[:2] - face.centre, face.long_axis[:2]))
    if abs(off) <= recentre_m:
        return None
    t = frame.T_base_camera
    u, v = frame.intrinsics.project(t[:3, :3].T @ (seen - off * face.long_axis - t[:3, 3]))
    if not face.covers(u, v):
        return None
    return replace(rect, cx=float(u), cy=float(v)), abs(off)


def _shifted(rect, frame, seen, axis, first: GraspPose3D, cloud, gripper, shallow, widen_m, turns_deg, lean_max_deg,
             shifts_m, square_deg) -> GraspPose3D:
    """grasp_pose_from_rect at centres moved along the pads by shifts_m either way (see there), on the top face.

    The moved centres are projected from `seen`, the surface point the rectangle's centre pixel sees, not from
    the top raised onto a side face's edge: a point raised above the surface projects to a pixel moved by the
    raise's perspective shift (up to ~10 mm at the twin camera's angle), not d along the pads."""
    face = top_face_mask(frame, rect.cx, rect.cy)
    if face is None:
        return first
    h, w = face.shape
    side = np.array([-axis[1], axis[0], 0.0])
    t = frame.T_base_camera
    for d in shifts_m:
        for sign in (1.0, -1.0):
            u, v = frame.intrinsics.project(t[:3, :3].T @ (seen + sign * d * side - t[:3, 3]))
            ui, vi = int(round(u)), int(round(v))
            if not (0 <= ui < w and 0 <= vi < h and face[vi, ui]):
                continue  # off the object's top face
            moved = replace(rect, cx=float(u), cy=float(v))
            fit = grasp_pose_from_rect(moved, frame, cloud=cloud, gripper=gripper, shallow=shallow, widen_m=widen_m,
                                       turns_deg=turns_deg, lean_max_deg=lean_max_deg, square_deg=square_deg)
            if fit.ok:
                return replace(fit, reason=f"centre moved {d * 1000:.0f} mm along the pads, {fit.reason} "
                                           f"({first.reason})", shifted_m=float(d))
    return first


def _turned(face: TopFace | None, top, axis, patch, first: GraspPose3D, rel, cloud, near_rel, near_z, gripper,
            shallow, turns_deg, lean_max_deg) -> GraspPose3D:
    """The closing axes turned by turns_deg about the centre (see grasp_pose_from_rect); `face` is the top
    face under the centre."""
    askew: list[str] = []
    for turn in turns_deg:
        turned = _rotated(axis, turn)
        if face is not None and face.closes_askew(turned):
            askew.append(f"{turn:g}°")  # the object would turn in the hand (executive.top_face)
            continue
        lean = surface_lean(patch, top, turned) if patch is not None else None
        if _leans(lean, lean_max_deg):
            fit = _leaning(top, turned, lean, cloud, gripper)
            if fit.ok:
                return replace(fit, reason=f"closing axis turned by {turn:g}°, {fit.reason} ({first.reason})",
                               turned_deg=float(turn))
            continue
        band = _pad_band(rel, cloud[:, 2], turned, gripper)
        body = _body_floor_top_down(near_rel, near_z, turned, gripper)
        for o in np.arange(TURN_MIN_OPENING_M, gripper.max_opening_m + 1e-9, WIDEN_STEP_M):
            fit = _fit(top, turned, float(o), *band, gripper, shallow, body_floor=body)
            if fit.ok:
                reason = f"closing axis turned by {turn:g}°, opening {o * 1000:.0f} mm ({first.reason})"
                return replace(fit, reason=reason, turned_deg=float(turn))
    if askew:
        return replace(first, reason=f"{first.reason}; turns {', '.join(askew)} not tried: askew to the "
                                     f"{face.aspect:.1f}:1 top face, it would turn in the hand")
    return first


def _pad_band(rel: np.ndarray, z: np.ndarray, axis: np.ndarray, gripper: GripperGeometry):
    """The points in the band the pads travel along (as wide as a pad, across the closing axis), from
    their offsets `rel` from the centre and heights `z`: their signed distance from the centre along the
    axis, and their height. The same for every opening."""
    side = np.array([-axis[1], axis[0]])
    band = np.abs(rel @ side) <= gripper.pad_width_m / 2 + 0.002
    return rel[band] @ axis[:2], z[band]


def _body_floor_top_down(rel: np.ndarray, z: np.ndarray, axis: np.ndarray, gripper: GripperGeometry) -> float:
    """`_body_floor` for a straight-down hand closing along the horizontal `axis`."""
    side = np.array([-axis[1], axis[0]])
    return _body_floor(rel @ axis[:2], rel @ side, z, gripper)


def _body_floor(along: np.ndarray, across: np.ndarray, height: np.ndarray, gripper: GripperGeometry) -> float:
    """The lowest the end-effector point may stop so that the palm and the wrist stay BODY_CLEARANCE_M above
    every point under their footprints: points given by their offsets along and across the closing axis
    from the grasp centre and their height up the approach. -inf when nothing is under them."""
    m = BODY_SIDE_MARGIN_M
    under_palm = (np.abs(along) <= gripper.palm_half_length_m + m) & (np.abs(across) <= gripper.palm_half_width_m + m)
    under_wrist = along**2 + across**2 <= (gripper.wrist_radius_m + m) ** 2
    floor = -np.inf
    for under, above_ee in ((under_palm, gripper.palm_above_ee_m), (under_wrist, gripper.wrist_above_ee_m)):
        if under.any():
            floor = max(floor, _obstacle_height(height[under]) - above_ee + BODY_CLEARANCE_M)
    return floor


def _obstacle_height(z: np.ndarray) -> float:
    """The height that the points `z` (not empty) raise an obstacle to: the k-th highest, less the depth
    noise. A few noisy pixels are no obstacle, but a neighbour's thin rim (a small share of the points)
    still is."""
    return float(np.sort(z)[-min(FLOOR_RANK, len(z))]) - DEPTH_NOISE_ALLOWANCE_M


def _widened(top, axis, opening, band, gripper, shallow, widen_m, first: GraspPose3D, body_floor: float) -> GraspPose3D:
    """The rectangle's axis at openings up to widen_m wider (WIDEN_STEP_M steps), or `first` if none fits."""
    widest = min(opening + widen_m, gripper.max_opening_m)
    tries = list(np.arange(opening + WIDEN_STEP_M, widest, WIDEN_STEP_M)) + [widest]
    for wider_opening in (float(o) for o in tries if o > opening):
        wider = _fit(top, axis, wider_opening, *band, gripper, shallow, body_floor=body_floor)
        if wider.ok:
            reason = f"opening widened from {opening * 1000:.0f} to {wider_opening * 1000:.0f} mm"
            return replace(wider, reason=reason, widened=True)
    return first


def _leans(lean: float | None, lean_max_deg: float) -> bool:
    """A surface leaning this much along the closing axis gets a leaning grasp. Steeper than lean_max_deg
    (the centre on a side wall, an edge), or curved, it is left to the straight-down grasp, as without
    leaning."""
    return lean is not None and np.deg2rad(LEAN_MIN_DEG) <= abs(lean) <= np.deg2rad(lean_max_deg)


def _leaning(top, axis, lean, cloud, gripper) -> GraspPose3D:
    """A leaning grasp along the horizontal `axis`, the surface at `top` leaning `lean` rad along it: the
    floor rule of `_fit` in the tilted hand frame (x the raised closing axis, height measured back up
    the approach from the surface), at the narrowest opening that fits. Always shallow: a leaning object
    leans on something, which may hide under its faces' lower edges where the camera cannot see."""
    deg = float(np.degrees(lean))
    yaw = float(np.arctan2(axis[1], axis[0]))
    hand = leaning_grasp(top, yaw, lean).matrix()[:3, :3]
    local = (cloud - top) @ hand  # along the closing axis, across it, down the approach
    band = np.abs(local[:, 1]) <= gripper.pad_width_m / 2 + 0.002
    along, height = local[band, 0], -local[band, 2]
    # The pads close on the middle of the face: the centre moves along the raised closing axis to the
    # middle of the surface's run through it (on a leaning object the rectangle's centre is rarely there,
    # and a pad far from its face would shove the object across before the other one touches).
    shift = _middle_of_run(along[np.abs(height) < LEAN_FACE_M], gripper.max_opening_m / 2)
    top = top + shift * hand[:, 0]
    along = along - shift
    body = _body_floor(local[:, 0] - shift, local[:, 1], -local[:, 2], gripper)
    last = None
    # The full overlap at any opening first; only where none fits, pads LEAN_MIN_PAD_OVERLAP_M down the faces.
    full = gripper.min_pad_overlap_m
    for overlap in (full,) if full <= LEAN_MIN_PAD_OVERLAP_M else (full, LEAN_MIN_PAD_OVERLAP_M):
        for o in np.arange(TURN_MIN_OPENING_M, gripper.max_opening_m + 1e-9, WIDEN_STEP_M):
            # The table's height in this frame where it is highest under a finger (the downhill finger's far edge).
            reach = o / 2 + gripper.pad_thickness_m
            table = -(top[2] - reach * abs(np.sin(lean))) / np.cos(lean)
            fit = _fit(np.zeros(3), np.array([1.0, 0.0, 0.0]), float(o), along, height, gripper, True, table, body,
                       overlap)
            if fit.ok:
                center = top - fit.center[2] * hand[:, 2]
                down_m = gripper.pad_below_ee_m - fit.center[2]  # how far down the faces the pads reach
                how = "" if overlap == full else f", pads {down_m * 1000:.0f} mm down the faces"
                return GraspPose3D(
                    True,
                    f"leaning {deg:.0f}° with the surface, opening {o * 1000:.0f} mm{how}",
                    leaning_grasp(center, yaw, lean),
                    (float(center[0]), float(center[1]), float(center[2])),
                    yaw,
                    float(o),
                    float(top[2]),
                    fit.floor_z,
                    lean_deg=deg,
                )
            if overlap == full:
                last = fit  # the full overlap's reason is the one to report
    return GraspPose3D(False, f"the surface leans {abs(deg):.0f}° along the closing axis and no leaning grasp fits "
                              f"({last.reason if last else 'no opening'})")


def _middle_of_run(xs: np.ndarray, limit: float, gap: float = 0.004) -> float:
    """The middle of the run of positions `xs` through 0 with no gap wider than `gap`, within ±limit."""
    xs = np.sort(xs[np.abs(xs) <= limit])
    if xs.size == 0:
        return 0.0
    k = int(np.argmin(np.abs(xs)))
    lo = hi = k
    while lo > 0 and xs[lo] - xs[lo - 1] <= gap:
        lo -= 1
    while hi < xs.size - 1 and xs[hi + 1] - xs[hi] <= gap:
        hi += 1
    return float((xs[lo] + xs[hi]) / 2)


def object_sides(along: np.ndarray, band_z: np.ndarray, top_z: float, reach: float) -> tuple[float, float]:
    """How far the object's surface runs from the grasp centre along the closing axis, towards − and towards +
    (m, each at most `reach`), from the pads' band's points (`along`, their signed distance along the axis,
    `band_z`, their height; `top_z` the centre's).

    The band's points in SIDE_BIN_M bins, each bin its highest point, are walked out from the centre while
    each bin stands no more than SIDE_STEP_M below the one before: where it steps down further, the surface
    beyond is another one (what the object rests on, the table), and where more than SIDE_GAP_BINS bins in a
    row hold no point the camera does not see on. A rectangle wider than its object (or one widened to fit)
    puts its pads' ends well outside the object's side, and what lies between the side and the open pads is
    in their way as they close. In the learned benchmark of the thirty-first and thirty-second sessions the
    pads of a widened grasp came down beside a book, past the rim of the plate it lay on (which GrRN had not
    seen), closed on the plate and carried both to the tray (pile 3,300,084); widened grasps were insecure
    2.5 times as often as grasps at the rectangle's own width (11 of 372 against 6 of 511, on 200 piles)."""
    near = np.abs(along) <= reach
    n = int(np.ceil(reach / SIDE_BIN_M))
    index = np.clip(np.floor(along[near] / SIDE_BIN_M).astype(int) + n, 0, 2 * n)
    highest = np.full(2 * n + 1, -np.inf)  # bin k holds [(k - n)·bin, (k - n + 1)·bin)
    np.maximum.at(highest, index, band_z[near])
    sides = []
    for step, first in ((-1, n - 1), (1, n)):
        last, side, empty, k = top_z, 0.0, 0, first
        while 0 <= k <= 2 * n:
            if not np.isfinite(highest[k]):
                empty += 1
                if empty > SIDE_GAP_BINS:
                    break
            elif last - highest[k] > SIDE_STEP_M:
                break
            else:
                last, empty = highest[k], 0
                side = (k - n + 1 if step > 0 else n - k) * SIDE_BIN_M  # the bin's outer edge
            k += step
        sides.append(min(side, reach))
    return sides[0], sides[1]


def _fit(
    top: np.ndarray,
    axis: np.ndarray,
    opening: float,
    along: np.ndarray,
    band_z: np.ndarray,
    gripper: GripperGeometry,
    shallow: bool,
    table_z: float = 0.0,
    body_floor: float = -np.inf,
    min_overlap_m: float | None = None,
) -> GraspPose3D:
    """The pose for this centre, closing axis and opening, or why the fingers cannot go down there.
    `along`, `band_z`: the pads' band's points, their signed distance along the axis and their height;
    `table_z`: the table's height, the lowest the floor can be; `body_floor`: the lowest the end-effector
    point may stop for the palm and the wrist to clear what stands under them (`_body_floor`); `min_overlap_m`:
    how far down the object's side the pads must reach (default: the gripper's min_pad_overlap_m)."""
    floor = -np.inf
    # Under each finger, and in the space its pad sweeps while closing onto the object (from the open
    # pad's outer face in to a few mm outside the object's side): a neighbour reaching in there would be
    # pinched too, so the pads stay above it. The side lies `clearance` inside the rectangle's end, or
    # nearer the centre where the depth image shows the object's surface ending sooner (`object_sides`).
    inner = opening / 2 - gripper.clearance_m + SWEEP_MARGIN_M
    outer = opening / 2 + gripper.pad_thickness_m + 0.002
    for sign, side in zip((-1.0, 1.0), object_sides(along, band_z, top[2], outer), strict=True):
        d = sign * along
        under = band_z[(d >= min(inner, side + SWEEP_MARGIN_M)) & (d <= outer)]
        if under.size:
            floor = max(floor, _obstacle_height(under))
    floor = max(floor, table_z)
    # The highest the hand may stop with the pads still reaching min_pad_overlap_m down the object's side;
    # a shallow grasp aims exactly there, so both use this one number (two ways of writing the same sum
    # differ in the last bit, and refused about one shallow grasp in sixteen).
    full_z = top[2] + gripper.pad_below_ee_m - gripper.min_pad_overlap_m
    # With a smaller overlap allowed, a shallow grasp still aims at the full one and stops higher only as
    # far as the floor makes it.
    highest_z = full_z if min_overlap_m is None else top[2] + gripper.pad_below_ee_m - min_overlap_m
    aim_z = full_z if shallow else top[2] - GRASP_DEPTH_M
    pads_z = floor + gripper.pad_below_ee_m + gripper.min_floor_gap_m
    grasp_z = max(aim_z, pads_z, body_floor)
    yaw = float(np.arctan2(axis[1], axis[0]))
    center = (float(top[0]), float(top[1]), float(grasp_z))
    if grasp_z > highest_z:
        if body_floor > pads_z:
            short = (body_floor - highest_z) * 1000
            reason = (f"the palm or wrist would hit something under them: they need the hand {short:.0f} mm "
                      f"higher than the pads can still reach the object from (top {top[2]:.3f} m)")
        else:
            reason = f"fingers would land on something {floor:.3f} m high, too close to the top ({top[2]:.3f} m)"
        return GraspPose3D(
            False,
            reason,
            center=center,
            yaw_rad=yaw,
            opening_m=opening,
            top_z=float(top[2]),
            floor_z=floor,
        )
    return GraspPose3D(True, "ok", top_down_grasp(center, yaw), center, yaw, opening, float(top[2]), floor)
