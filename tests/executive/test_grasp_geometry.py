"""executive.grasp_geometry: from a rectangle and the depth image to a grasp that fits."""

import numpy as np
import pytest

from executive.grasp_geometry import grasp_pose_from_rect, object_sides, raised_onto_top_edge
from perception.types import GraspRect
from robot.grasp_pose import approach_direction, closing_axis
from robot.types import RGBDFrame
from tests.executive.nodes.fake_world import CAMERA_HEIGHT, K, frame_with_boxes, pixel_box, top_down_camera


def _rect(box, width_m) -> GraspRect:
    """A rectangle across box (x, y, half_x, half_y, height), closing along base x, `width_m` wide."""
    x1, y1, x2, y2 = pixel_box(*box)
    return GraspRect((x1 + x2) / 2, (y1 + y2) / 2, 12, width_m * 600.0 / (CAMERA_HEIGHT - box[4]), 0.0)


@pytest.mark.parametrize("height", [0.0281, 0.0273, 0.05, 0.061])
def test_a_shallow_grasp_on_a_lone_object_fits_at_any_height(height):
    # At 28.1 and 27.3 mm the aim and the limit of a shallow grasp, written as two different sums, used to
    # differ in the last bit, and the grasp was refused with "fingers would land on something".
    box = (0.10, -0.45, 0.02, 0.02, height)
    g = grasp_pose_from_rect(_rect(box, 0.06), frame_with_boxes([box]), shallow=True)
    assert g.ok, g.reason
    # the pads reach the minimum overlap (15 mm) down the side, no deeper
    assert g.center[2] - 0.012 == pytest.approx(height - 0.015, abs=0.002)


def _frame_with_heights(height_at) -> RGBDFrame:
    """The fake top-down camera over a height field height_at(x, y) (base frame, m): each pixel's ray is
    followed to where it meets the field (fixed-point iteration; slopes up to ~45° converge)."""
    t = top_down_camera()
    v, u = np.mgrid[0 : K.height, 0 : K.width]
    d = np.full(u.shape, CAMERA_HEIGHT)
    for _ in range(40):
        x = t[0, 3] + (u - K.cx) / K.fx * d
        y = t[1, 3] - (v - K.cy) / K.fy * d
        d = CAMERA_HEIGHT - height_at(x, y)
    return RGBDFrame(np.zeros((K.height, K.width, 3), np.uint8), d.astype(np.float32), K, t, 1.0)


def _leaning_book(lean_deg, x0=0.0, y0=-0.5, width=0.05, length=0.16, mid_z=0.06):
    """The top face of a book leaning about the base y axis, falling towards +x: z = mid_z − tan(lean)·(x − x0)
    across its width (measured along the face), the table elsewhere."""
    slope, half = np.tan(np.radians(lean_deg)), width / 2 * np.cos(np.radians(lean_deg))

    def height_at(x, y):
        on = (np.abs(x - x0) <= half) & (np.abs(y - y0) <= length / 2)
        return np.where(on, mid_z - slope * (x - x0), 0.0)

    return height_at


def _rect_at(x, y, z, width_m, theta_deg=0.0) -> GraspRect:
    t = top_down_camera()
    d = CAMERA_HEIGHT - z
    u, v = (x - t[0, 3]) / d * K.fx + K.cx, -(y - t[1, 3]) / d * K.fy + K.cy
    return GraspRect(u, v, 12, width_m * K.fx / d, theta_deg)


@pytest.mark.parametrize("lean_deg", [25.0, 35.0])
def test_a_leaning_book_is_grasped_down_its_top_face_normal_and_across_its_faces(lean_deg):
    frame = _frame_with_heights(_leaning_book(lean_deg))
    # The rectangle's centre 10 mm off the face's middle, towards the high side, across the book (base x).
    x = -0.010 * np.cos(np.radians(lean_deg))
    rect = _rect_at(x, -0.5, 0.06 + 0.010 * np.sin(np.radians(lean_deg)), 0.07)
    g = grasp_pose_from_rect(rect, frame, lean_max_deg=40.0)
    assert g.ok, g.reason
    assert abs(g.lean_deg) == pytest.approx(lean_deg, abs=3.0)
    normal = np.array([np.sin(np.radians(lean_deg)), 0.0, np.cos(np.radians(lean_deg))])
    assert approach_direction(g.pose) @ -normal > np.cos(np.radians(3.0))  # down the top face's normal
    assert abs(closing_axis(g.pose) @ normal) < 0.06  # the pads square to the book's faces
    # the pads close on the middle of the face, reaching the minimum overlap (15 mm) down its sides: a
    # leaning object leans on something that may hide under its faces' lower edges
    face_middle = np.array([0.0, -0.5, 0.06])
    along_face = (np.asarray(g.center) - face_middle) @ closing_axis(g.pose)
    assert abs(along_face) < 0.004
    assert (face_middle - np.asarray(g.center)) @ normal + 0.012 == pytest.approx(0.015, abs=0.003)
    assert 0.05 <= g.opening_m <= 0.085


def test_a_box_leaning_low_on_the_table_is_held_by_pads_reaching_less_far_down_its_faces():
    # Leaning 37° with its face's middle 38 mm above the table, the downhill pad cannot reach the full
    # 15 mm down the face and keep clear of the table (the wedge under the overhanging face): the pads go
    # as far down as the table allows, at least 10 mm. Lower still, nothing fits.
    lean = np.radians(37.0)
    normal = np.array([np.sin(lean), 0.0, np.cos(lean)])
    g = grasp_pose_from_rect(_rect_at(0.0, -0.5, 0.038, 0.07), _frame_with_heights(_leaning_book(37.0, mid_z=0.038)),
                             lean_max_deg=40.0)
    assert g.ok, g.reason
    assert approach_direction(g.pose) @ -normal > np.cos(np.radians(3.0))
    down_the_faces = (np.array([0.0, -0.5, 0.038]) - np.asarray(g.center)) @ normal + 0.012
    assert 0.010 - 1e-6 <= down_the_faces < 0.015
    assert f"pads {down_the_faces * 1000:.0f} mm down the faces" in g.reason
    high = grasp_pose_from_rect(_rect_at(0.0, -0.5, 0.05, 0.07), _frame_with_heights(_leaning_book(37.0, mid_z=0.05)),
                                lean_max_deg=40.0)
    assert high.ok and "down the faces" not in high.reason, high.reason  # the full overlap where it fits
    low = grasp_pose_from_rect(_rect_at(0.0, -0.5, 0.034, 0.07), _frame_with_heights(_leaning_book(37.0, mid_z=0.034)),
                               lean_max_deg=40.0)
    assert not low.ok and "no leaning grasp fits" in low.reason


def test_without_lean_the_book_is_grasped_straight_down():
    g = grasp_pose_from_rect(_rect_at(0.0, -0.5, 0.06, 0.08), _frame_with_heights(_leaning_book(30.0)))
    assert g.lean_deg is None
    assert g.ok, g.reason
    np.testing.assert_allclose(approach_direction(g.pose), [0, 0, -1], atol=1e-9)


def test_a_flat_or_curved_top_is_not_leaned_on():
    # A book lying flat: straight down even with lean on.
    flat = grasp_pose_from_rect(_rect_at(0.0, -0.5, 0.06, 0.07), _frame_with_heights(_leaning_book(0.0)),
                                lean_max_deg=40.0)
    assert flat.ok and flat.lean_deg is None, flat.reason
    # A can lying along y, 33 mm radius, the rectangle across it 14 mm off its ridge (slope there ≈ 25°):
    # the profile is curved, so the slope says nothing about where the pads touch.
    def can(x, y):
        inside = (np.abs(x) < 0.033) & (np.abs(y + 0.5) < 0.06)
        return np.where(inside, 0.033 + np.sqrt(np.clip(0.033**2 - x**2, 0, None)), 0.0)

    off = 0.014
    g = grasp_pose_from_rect(_rect_at(off, -0.5, 0.033 + np.sqrt(0.033**2 - off**2), 0.08), _frame_with_heights(can),
                             lean_max_deg=40.0)
    assert g.lean_deg is None


def test_a_rectangle_centred_on_a_leaning_books_upper_edge_leans_with_its_top_face():
    # The top face rises at 30° towards the edge; past it the book's side falls away at 60°. The flatter
    # side is the top face, and the pads close on the middle of the face, not on the edge.
    lean = np.radians(30.0)

    def ridge(x, y):
        on = (x > -0.05) & (x < 0.03) & (np.abs(y + 0.5) < 0.08)
        return np.where(on, np.where(x <= 0, 0.08 + np.tan(lean) * x, 0.08 - np.tan(np.pi / 2 - lean) * x), 0.0)

    g = grasp_pose_from_rect(_rect_at(0.0, -0.5, 0.08, 0.07), _frame_with_heights(ridge), lean_max_deg=40.0)
    assert g.ok, g.reason
    assert abs(g.lean_deg) == pytest.approx(30.0, abs=4.0)
    assert g.center[0] < -0.01  # moved down the face, off the edge


# A 50 mm box, and a neighbour beyond where the pads sweep along the closing axis (base x) but under the
# palm plate, which reaches 59 mm either way (robot.gripper_geometry).
_BOX = (0.0, -0.5, 0.02, 0.02, 0.05)


def _neighbour(height):
    return (0.055, -0.5, 0.01, 0.03, height)


def test_a_neighbour_under_the_palm_but_clear_of_the_pads_leaves_a_low_one_alone():
    alone = grasp_pose_from_rect(_rect(_BOX, 0.06), frame_with_boxes([_BOX]))
    assert alone.ok, alone.reason
    assert alone.center[2] == pytest.approx(0.05 - 0.02, abs=0.002)  # the usual depth under the top
    low = grasp_pose_from_rect(_rect(_BOX, 0.06), frame_with_boxes([_BOX, _neighbour(0.06)]))
    assert low.ok and low.center[2] == pytest.approx(alone.center[2], abs=1e-6)


def test_a_tall_neighbour_under_the_palm_raises_the_grasp_until_the_palm_clears_it():
    g = grasp_pose_from_rect(_rect(_BOX, 0.06), frame_with_boxes([_BOX, _neighbour(0.08)]))
    assert g.ok, g.reason
    # the palm's underside (40 mm above the end-effector point) clears the 80 mm neighbour by 5 mm, less
    # the depth-noise allowance, and the pads still reach 15 mm down the box's side
    assert g.center[2] + 0.040 == pytest.approx(0.08 + 0.005 - 0.002, abs=0.001)
    assert g.center[2] - 0.012 <= 0.05 - 0.015 + 1e-6


def test_a_neighbour_too_tall_for_the_palm_refuses_the_axis_and_a_turned_one_runs_clear():
    frame = frame_with_boxes([_BOX, _neighbour(0.10)])
    g = grasp_pose_from_rect(_rect(_BOX, 0.06), frame)
    assert not g.ok and "palm" in g.reason, g.reason
    turned = grasp_pose_from_rect(_rect(_BOX, 0.06), frame, turns_deg=(0.0, 90.0))
    assert turned.ok and turned.turned_deg == 90.0, turned.reason


_LONG_BOX = (0.10, -0.50, 0.02, 0.05, 0.04)  # 40 × 100 mm, 40 mm high, long along base y
_TURNS = (0.0, 90.0, 30.0, -30.0, 60.0, -60.0)


def test_a_neighbour_beside_the_middle_is_passed_by_moving_the_centre_along_the_pads():
    # A post taller than the box stands where the +x pad would come down at the box's middle. Turning does not
    # help (askew to the elongated face, or 100 mm across): only a centre further along the box does.
    post = (0.135, -0.50, 0.008, 0.006, 0.06)
    frame = frame_with_boxes([_LONG_BOX, post])
    rect = _rect(_LONG_BOX, 0.06)
    stuck = grasp_pose_from_rect(rect, frame, turns_deg=_TURNS)
    assert not stuck.ok and "fingers would land on something 0.058 m high" in stuck.reason, stuck.reason
    moved = grasp_pose_from_rect(rect, frame, turns_deg=_TURNS, shifts_m=(0.01, 0.02))
    assert moved.ok and moved.shifted_m == 0.02, moved.reason  # 10 mm still puts a pad on the post
    assert moved.reason.startswith("centre moved 20 mm along the pads")
    assert abs(moved.center[0] - 0.10) < 0.003 and abs(abs(moved.center[1] + 0.50) - 0.02) < 0.003
    assert 0.04 - 0.02 - 0.001 <= moved.center[2] <= 0.04 - 0.015 + 0.012  # pads at least 15 mm down its sides


def test_a_centre_moved_off_the_top_face_is_not_tried():
    # The same post beside a box only 24 mm long: 10 or 20 mm along it leaves its top face, so nothing fits.
    short = (0.10, -0.50, 0.02, 0.012, 0.04)
    post = (0.135, -0.50, 0.008, 0.006, 0.06)
    g = grasp_pose_from_rect(_rect(short, 0.06), frame_with_boxes([short, post]), shifts_m=(0.01, 0.02))
    assert not g.ok and g.shifted_m == 0.0 and "fingers would land on something 0.058 m high" in g.reason, g.reason


def test_object_sides_end_where_the_surface_steps_down_to_another():
    along = np.arange(-0.05, 0.05, 0.001)
    book_on_plate = np.where(np.abs(along) <= 0.025, 0.05, np.where(np.abs(along) <= 0.035, 0.02, 0.0))
    lo, hi = object_sides(along, book_on_plate, 0.05, 0.045)
    assert lo == pytest.approx(0.025, abs=0.004) and hi == pytest.approx(0.025, abs=0.004)
    # a ball's flank falls less than SIDE_STEP_M a bin until its equator: the surface runs out to its radius
    ball = np.sqrt(np.clip(0.03**2 - along**2, 0.0, None))
    lo, hi = object_sides(along, ball, 0.03, 0.045)
    assert 0.024 <= lo <= 0.032 and 0.024 <= hi <= 0.032, (lo, hi)
    # where the camera sees nothing (beyond +12 mm here) the surface is not followed on
    seen = along <= 0.012
    lo, hi = object_sides(along[seen], book_on_plate[seen], 0.05, 0.045)
    assert hi == pytest.approx(0.012, abs=0.004) and lo == pytest.approx(0.025, abs=0.004)
    # never further than reach
    assert object_sides(along, np.full_like(along, 0.05), 0.05, 0.03) == (0.03, 0.03)


def test_pads_wider_than_the_object_stay_above_what_it_rests_on_between_its_side_and_them():
    # A 50 mm book on a plate 70 mm across, under a rectangle 84 mm wide (a detector's, or one widened to fit):
    # the open pads come down beyond the plate's rim, which lies between them and the book's sides, and
    # would catch it as they close (pile 3,300,084). The pads stop above the plate instead.
    plate, book = (0.10, -0.45, 0.035, 0.035, 0.02), (0.10, -0.45, 0.025, 0.06, 0.05)
    g = grasp_pose_from_rect(_rect(book, 0.084), frame_with_boxes([plate, book]))
    assert g.ok, g.reason
    pads_bottom = g.center[2] - 0.012
    assert pads_bottom >= 0.02 + 0.004 - 0.002 - 1e-6  # the floor gap over the plate, less the noise allowance
    assert pads_bottom <= 0.05 - 0.015 + 1e-6  # still 15 mm down the book's sides
    # the book alone: the usual depth, 20 mm under its top
    alone = grasp_pose_from_rect(_rect(book, 0.084), frame_with_boxes([book]))
    assert alone.ok and alone.center[2] == pytest.approx(0.05 - 0.02, abs=0.002), alone.reason


def _grid(x, y, z):
    """Points at every combination of x and y (1-D), at height z (a scalar or a function of x)."""
    xx, yy = (a.ravel() for a in np.meshgrid(x, y))
    return np.column_stack([xx, yy, z(xx) if callable(z) else np.full(xx.shape, z)])


def test_a_centre_on_a_side_face_takes_its_top_from_the_faces_top_edge():
    # A bar's top face at 93 mm behind x = 0, its front face seen from the side in front of it (every 1 mm of
    # height, all within 1 mm of x = 0 in plan) and the table beyond: the centre's median depth lies 14 mm down
    # the face (pile 3,300,099: the pads, aiming from there, went past the bar onto the mug under it).
    y = np.arange(-0.01, 0.0101, 0.002)
    top_face = _grid(np.arange(-0.026, 0.0, 0.002), y, 0.093)
    front_face = np.vstack([_grid(np.array([0.0005]), y, z) for z in np.arange(0.066, 0.093, 0.001)])
    table = _grid(np.arange(0.002, 0.04, 0.002), y, 0.0)
    cloud = np.vstack([top_face, front_face, table])
    raised = raised_onto_top_edge(cloud, np.array([0.0005, 0.0, 0.079]))
    assert raised[2] == pytest.approx(0.093, abs=0.001)
    assert raised[:2] == pytest.approx([0.0005, 0.0])  # it keeps its place in plan


@pytest.mark.parametrize("surface", ["flat and noisy", "45° slope", "beside a taller neighbour"])
def test_a_centre_on_a_top_surface_keeps_its_depth(surface):
    rng = np.random.default_rng(0)
    xs, y = np.arange(-0.02, 0.0201, 0.002), np.arange(-0.01, 0.0101, 0.002)
    if surface == "flat and noisy":  # the twin's depth noise, ±2 mm
        cloud = _grid(xs, y, 0.05)
        cloud[:, 2] += rng.uniform(-0.002, 0.002, len(cloud))
    elif surface == "45° slope":
        cloud = _grid(xs, y, lambda x: 0.05 + x)
    else:  # a face rising to 93 mm 6 mm away: the target's own top is what the centre is on
        cloud = np.vstack([_grid(xs[xs < 0.006], y, 0.05),
                           np.vstack([_grid(np.array([0.006]), y, z) for z in np.arange(0.05, 0.093, 0.001)])])
    top = np.array([0.0, 0.0, 0.05])
    assert raised_onto_top_edge(cloud, top)[2] == pytest.approx(0.05)


def test_centres_moved_along_the_pads_are_measured_from_the_surface_the_centre_sees(monkeypatch):
    # The post setup above, with a few cloud points 10 mm above the box's top right at the centre, as a side
    # face's top edge would be: the top is raised onto them, and the pads still land on the post. The centres
    # then tried further along the pads must be the same pixels as without the raise: projected from a point
    # raised above the surface, they would move along the closing axis by the raise's perspective shift.
    import executive.grasp_geometry as geometry
    from executive.depth_points import points_in_base

    post = (0.135, -0.50, 0.008, 0.006, 0.06)
    frame = frame_with_boxes([_LONG_BOX, post])
    rect = _rect(_LONG_BOX, 0.06)
    edge = _grid(np.array([0.099, 0.101]), np.array([-0.501, -0.499]), 0.05)
    tried: dict[str, list[tuple[float, float]]] = {"plain": [], "raised": []}
    inner = geometry.grasp_pose_from_rect
    for case, cloud in (("plain", points_in_base(frame)), ("raised", np.vstack([points_in_base(frame), edge]))):
        def record(moved, *args, _case=case, **kwargs):
            tried[_case].append((moved.cx, moved.cy))
            return inner(moved, *args, **kwargs)

        monkeypatch.setattr(geometry, "grasp_pose_from_rect", record)
        raised = raised_onto_top_edge(cloud, np.array([0.10, -0.50, 0.04]))[2]
        assert raised == pytest.approx(0.05 if case == "raised" else 0.04, abs=1e-4)
        g = inner(rect, frame, cloud=cloud, turns_deg=_TURNS, shifts_m=(0.01, 0.02))
        assert g.ok and g.shifted_m == 0.02, g.reason
    assert len(tried["raised"]) == len(tried["plain"]) == 3  # +10, −10 and +20 mm
    assert np.allclose(tried["raised"], tried["plain"], atol=0.01), tried


def test_defer_lean_fails_a_leaning_grasp_and_passes_a_level_one():
    from py_trees.common import Status

    from executive.bt.blackboard import Blackboard
    from executive.bt.loader import instantiate_node
    from executive.nodes.select_grasp import ComputeGraspPose
    from tests.executive.nodes.fake_world import context

    def tick(rect, frame, **ports):
        ctx, bb = context(), Blackboard()
        bb.root.set("grasp", rect)
        bb.root.set("frame", frame)
        attrs = {"grasp": "{grasp}", "frame": "{frame}", "grasp_pose": "{pose}", "lean": "40", **ports}
        node = instantiate_node(ComputeGraspPose, attrs, context=ctx, clock=ctx.backend.clock, blackboard=bb)
        node.tick_once()
        return node

    leaning = _frame_with_heights(_leaning_book(30.0))
    rect = _rect_at(0.0, -0.5, 0.06, 0.07)
    assert tick(rect, leaning).status == Status.SUCCESS
    deferred = tick(rect, leaning, defer_lean="true")
    assert deferred.status == Status.FAILURE
    assert "left for a later pass (defer_lean)" in deferred.feedback_message
    box = (0.10, -0.45, 0.02, 0.02, 0.05)
    assert tick(_rect(box, 0.06), frame_with_boxes([box]), defer_lean="true").status == Status.SUCCESS
    assert ComputeGraspPose.check_ports({"lean": 40.0, "defer_lean": True}, 0) == []
    assert ComputeGraspPose.check_ports({"defer_lean": True}, 0) == [
        "port 'defer_lean': defers leaning grasps, which only lean > 0 makes"
    ]
